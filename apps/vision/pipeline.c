/* The vision step of pipeline.h. */
#include "pipeline.h"

#include "hexavis/status.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct hx_vision {
    hx_vision_config cfg;
    hx_stereo_rig rig;
    hx_detector *det;
    void *ws;
    size_t ws_size;
};

static uint64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

const char *hx_vision_method_str(hx_vision_method m)
{
    switch (m) {
    case HX_VISION_METHOD_NONE: return "none";
    case HX_VISION_METHOD_BFO: return "bfo";
    case HX_VISION_METHOD_RIGID: return "rigid";
    }
    return "?";
}

hx_vision_config hx_vision_default_config(void)
{
    hx_vision_config c;
    memset(&c, 0, sizeof c);
    c.detect = hx_detect_default_config();
    c.calib = NULL;
    c.rig = hx_stereo_default_rig();
    c.method = HX_VISION_METHOD_RIGID;
    c.max_row_diff_px = 2.0f;
    c.pose = hx_pose_default_config();
    c.adjust = hx_adjust_default_config(&c.pose.layout);
    c.rigid = hx_rigid_default_config();
    return c;
}

int hx_vision_create(const hx_vision_config *cfg, hx_vision **out)
{
    if (cfg == NULL || out == NULL)
        return HX_EINVAL;
    if (!isfinite(cfg->max_row_diff_px))
        return HX_ENONFINITE;
    /* every length downstream (layout, rigid fit, pose) is in mm */
    if (!(cfg->max_row_diff_px > 0.0f) || (int)cfg->method < 0 || cfg->method > HX_VISION_METHOD_RIGID ||
        (cfg->calib != NULL && cfg->calib->length_unit != HX_VISION_LENGTH_MM))
        return HX_EINVAL;
    hx_stereo_rig rig = cfg->calib != NULL ? cfg->calib->rig : cfg->rig;
    int rc = hx_stereo_check_rig(&rig);
    if (rc != HX_OK)
        return rc;
    hx_vision *v = calloc(1, sizeof *v);
    if (v == NULL)
        return HX_ENOSPC;
    v->cfg = *cfg;
    v->rig = rig;
    rc = hx_detector_create(&cfg->detect, &v->det);
    if (rc == HX_OK && cfg->method == HX_VISION_METHOD_BFO) {
        v->ws_size = hx_adjust_workspace_size(&cfg->adjust);
        if (v->ws_size == 0u)
            rc = HX_EINVAL;
        else if ((v->ws = malloc(v->ws_size)) == NULL)
            rc = HX_ENOSPC;
    }
    if (rc != HX_OK) {
        hx_vision_destroy(v);
        return rc;
    }
    *out = v;
    return HX_OK;
}

void hx_vision_destroy(hx_vision *v)
{
    if (v == NULL)
        return;
    hx_detector_destroy(v->det);
    free(v->ws);
    free(v);
}

static int fail(hx_vision_result *out, hx_vision_stage stage, int marker, int side, int rc)
{
    out->failed_stage = stage;
    out->failed_marker = marker;
    out->failed_side = side;
    return rc;
}

int hx_vision_process_detections(hx_vision *v, hx_vision_result *out)
{
    static const char *const side_name[2] = {"left", "right"};
    if (v == NULL || out == NULL)
        return HX_EINVAL;
    out->failed_stage = HX_VISION_STAGE_NONE;
    out->failed_marker = -1;
    out->failed_side = -1;
    out->reason[0] = '\0';
    out->adjust_accepted = false;
    out->rigid_rms_px = 0.0f;
    out->t_triangulate_ns = out->t_adjust_ns = out->t_pose_ns = 0u;

    for (int s = 0; s < 2; s++)
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            const hx_detect_marker *m = &out->det[s].m[i];
            if (m->status != HX_DETECT_OK) {
                snprintf(out->reason, sizeof out->reason, "%s image: %s marker %s: %s", side_name[s],
                         hx_marker_name(i), hx_detect_status_str(m->status), m->reason);
                return fail(out, HX_VISION_STAGE_DETECT, i, s, HX_EDEGENERATE);
            }
        }

    uint64_t t0 = now_ns();
    float uv[2][2 * HX_MARKER_COUNT];
    for (int s = 0; s < 2; s++) {
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            uv[s][2 * i] = out->det[s].m[i].u_px;
            uv[s][2 * i + 1] = out->det[s].m[i].v_px;
        }
        if (v->cfg.calib != NULL) {
            int rc = hx_vision_rectify_points(v->cfg.calib, s == 0 ? HX_VISION_LEFT : HX_VISION_RIGHT,
                                              uv[s], HX_MARKER_COUNT, uv[s]);
            if (rc != HX_OK) {
                snprintf(out->reason, sizeof out->reason, "%s image: rectifying the centres failed: %s",
                         side_name[s], hx_status_str(rc));
                return fail(out, HX_VISION_STAGE_RECTIFY, -1, s, rc);
            }
        }
    }
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        out->obs[i].ul_px = uv[0][2 * i];
        out->obs[i].vl_px = uv[0][2 * i + 1];
        out->obs[i].ur_px = uv[1][2 * i];
        out->v_right_px[i] = uv[1][2 * i + 1];
    }
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        const float dv = out->obs[i].vl_px - out->v_right_px[i];
        if (!(fabsf(dv) <= v->cfg.max_row_diff_px)) {
            snprintf(out->reason, sizeof out->reason,
                     "%s marker: rectified rows differ by %.2f px (left v = %.2f, right v = %.2f; "
                     "limit %.2f px): a wrong match or a stale calibration",
                     hx_marker_name(i), (double)dv, (double)out->obs[i].vl_px,
                     (double)out->v_right_px[i], (double)v->cfg.max_row_diff_px);
            return fail(out, HX_VISION_STAGE_ROWS, i, -1, HX_EDEGENERATE);
        }
    }
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        int rc = hx_stereo_triangulate(&v->rig, &out->obs[i], &out->raw.p_mm[i]);
        if (rc != HX_OK) {
            snprintf(out->reason, sizeof out->reason, "%s marker: triangulation failed: %s (u_l = %.2f, u_r = %.2f)",
                     hx_marker_name(i), hx_status_str(rc), (double)out->obs[i].ul_px,
                     (double)out->obs[i].ur_px);
            return fail(out, HX_VISION_STAGE_TRIANGULATE, i, -1, rc);
        }
    }
    uint64_t t1 = now_ns();
    out->t_triangulate_ns = t1 - t0;

    int rc = HX_OK;
    switch (v->cfg.method) {
    case HX_VISION_METHOD_NONE:
        out->adjusted = out->raw;
        out->adjust_accepted = true;
        break;
    case HX_VISION_METHOD_BFO: {
        hx_adjust_result ar;
        rc = hx_adjust_solve(&v->cfg.adjust, &v->rig, out->obs, v->ws, v->ws_size, &ar);
        if (rc == HX_OK) {
            out->adjusted = ar.adjusted;
            out->adjust_accepted = ar.accepted;
        }
        break;
    }
    case HX_VISION_METHOD_RIGID: {
        hx_rigid_result rr;
        rc = hx_rigid_solve(&v->cfg.rigid, &v->rig, &v->cfg.pose.layout, out->obs, &rr);
        if (rc == HX_OK) {
            out->adjusted = rr.markers;
            out->adjust_accepted = rr.converged;
            out->rigid_rms_px = rr.rms_px;
        }
        break;
    }
    }
    uint64_t t2 = now_ns();
    out->t_adjust_ns = t2 - t1;
    if (rc != HX_OK) {
        snprintf(out->reason, sizeof out->reason, "adjustment (%s) failed: %s",
                 hx_vision_method_str(v->cfg.method), hx_status_str(rc));
        return fail(out, HX_VISION_STAGE_ADJUST, -1, -1, rc);
    }

    const hx_marker_set *sets[2] = {&out->raw, &out->adjusted};
    hx_pose_result *poses[2] = {&out->pose_raw, &out->pose};
    for (int k = 0; k < 2; k++) {
        rc = hx_pose_from_markers(&v->cfg.pose, sets[k], poses[k]);
        if (rc != HX_OK) {
            snprintf(out->reason, sizeof out->reason, "pose from the %s markers failed: %s",
                     k == 0 ? "raw" : "adjusted", hx_status_str(rc));
            return fail(out, HX_VISION_STAGE_POSE, -1, -1, rc);
        }
    }
    hx_markers_evaluate(&v->cfg.adjust.cost, &out->raw, &out->shape_raw);
    hx_markers_evaluate(&v->cfg.adjust.cost, &out->adjusted, &out->shape);
    out->t_pose_ns = now_ns() - t2;
    return HX_OK;
}

int hx_vision_process(hx_vision *v, const hx_image *left, const hx_image *right,
                      hx_vision_result *out)
{
    if (v == NULL || left == NULL || right == NULL || out == NULL)
        return HX_EINVAL;
    uint64_t t0 = now_ns();
    int rc = hx_detect(v->det, left, &out->det[0]);
    if (rc == HX_OK)
        rc = hx_detect(v->det, right, &out->det[1]);
    out->t_detect_ns = now_ns() - t0;
    if (rc != HX_OK) {
        out->failed_stage = HX_VISION_STAGE_DETECT;
        out->failed_marker = -1;
        out->failed_side = -1;
        snprintf(out->reason, sizeof out->reason, "detection rejected the image: %s", hx_status_str(rc));
        return rc;
    }
    return hx_vision_process_detections(v, out);
}

/* The n numbers of s, separated by blanks or commas, each within
 * [-limit, limit].  Each token is parsed whole from a copy that can hold all
 * of s (hx_ini_parse_float reads up to a NUL): a fixed token buffer would
 * split one long spelling of a number into two numbers. */
static int parse_floats(const char *s, float *out, int n, float limit)
{
    const size_t len = strlen(s);
    char *buf = malloc(len + 1u);
    if (buf == NULL)
        return HX_ENOSPC;
    memcpy(buf, s, len + 1u);
    int rc = HX_OK;
    char *p = buf;
    for (int i = 0; i < n && rc == HX_OK; i++) {
        p += strspn(p, " \t,");
        char *end = p + strcspn(p, " \t,");
        const char sep = *end;
        *end = '\0';
        if (end == p || hx_ini_parse_float(p, &out[i]) != HX_OK || !(fabsf(out[i]) <= limit))
            rc = HX_EINVAL;
        *end = sep;
        p = end;
    }
    if (rc == HX_OK && p[strspn(p, " \t")] != '\0')
        rc = HX_EINVAL;
    free(buf);
    return rc;
}

int hx_vision_config_set(hx_vision_config *cfg, const char *section, const char *key,
                         const char *value, const char **why)
{
    const char *dummy;
    if (why == NULL)
        why = &dummy;
    if (cfg == NULL || section == NULL || key == NULL || value == NULL)
        return HX_EINVAL;
    int rc = hx_detect_config_set(&cfg->detect, section, key, value, why);
    if (rc != 1)
        return rc;
    *why = NULL;
    if (strcmp(section, "pipeline") == 0) {
        if (strcmp(key, "method") == 0) {
            if (strcmp(value, "none") == 0) cfg->method = HX_VISION_METHOD_NONE;
            else if (strcmp(value, "bfo") == 0) cfg->method = HX_VISION_METHOD_BFO;
            else if (strcmp(value, "rigid") == 0) cfg->method = HX_VISION_METHOD_RIGID;
            else {
                *why = "expected none, bfo or rigid";
                return HX_EINVAL;
            }
            return HX_OK;
        }
        if (strcmp(key, "max_row_diff_px") == 0) {
            float f;
            if (hx_ini_parse_float(value, &f) != HX_OK || !(f > 0.0f)) {
                *why = "expected a positive number of px";
                return HX_EINVAL;
            }
            cfg->max_row_diff_px = f;
            return HX_OK;
        }
        *why = "unknown key in [pipeline]";
        return HX_EINVAL;
    }
    if (strcmp(section, "pose") == 0) {
        float f[3];
        if (strcmp(key, "robot_from_cam_zyx_deg") == 0) {
            rc = parse_floats(value, f, 3, 360.0f);
            if (rc != HX_OK) {
                *why = rc == HX_ENOSPC ? "out of memory"
                                       : "expected three angles in degrees, alpha beta "
                                         "gamma, each within -360..360";
                return rc;
            }
            const float k = 3.14159265f / 180.0f;
            cfg->pose.robot_from_cam.R = hx_rot_from_zyx(f[0] * k, f[1] * k, f[2] * k);
            return HX_OK;
        }
        if (strcmp(key, "robot_from_cam_t_mm") == 0) {
            rc = parse_floats(value, f, 3, 10000.0f);
            if (rc != HX_OK) {
                *why = rc == HX_ENOSPC ? "out of memory"
                                       : "expected three lengths in mm, x y z, each "
                                         "within -10000..10000 (10 m)";
                return rc;
            }
            cfg->pose.robot_from_cam.t = hx_vec3_make(f[0], f[1], f[2]);
            return HX_OK;
        }
        *why = "unknown key in [pose]";
        return HX_EINVAL;
    }
    return 1;
}

static int set_vision(void *cfg, const char *section, const char *key, const char *value,
                      const char **why)
{
    return hx_vision_config_set(cfg, section, key, value, why);
}

int hx_vision_config_load(hx_vision_config *cfg, const char *text, size_t len,
                          const char *name, char *msg, size_t msg_size)
{
    if (cfg == NULL)
        return HX_EINVAL;
    return hx_vision_ini_load(
        set_vision, cfg, &cfg->detect,
        "unknown section: expected [pipeline], [pose], [detect] or [marker.<colour>]", text, len,
        name, msg, msg_size);
}
