/* hexa-ctl settings: see config.h and apps/hexa-ctl.ini. */
#include "config.h"

#include "hexavis/drivers/host_file.h"
#include "hexavis/ini.h"
#include "hexavis/status.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const float DEG = 0.017453292519943295f;

void ctl_config_default(ctl_config *c)
{
    memset(c, 0, sizeof *c);
    strcpy(c->iface, "vcan0");
    for (int i = 0; i < CTL_ARMS; i++) {
        c->nodes[i] = (uint8_t)(i + 1);
        c->joint[i] = (ctl_joint){2.0f, 30.0f, 0.02f, 0.004f, 0.96f, 0.5f};
    }
    c->rated_torque_nm = 0.32f;
    c->counts_per_arm_rev = 163840;
    c->heartbeat_ms = 100;
    c->heartbeat_timeout_ms = 150;
    c->bootup_timeout_ms = 2000;
    c->sdo_timeout_ms = 500;
    c->pdo_deadline_us = 1500;
    c->pdo_miss_limit = 5;
    c->rate_hz = 500.0f;
    c->enable_timeout_ms = 2000;
    c->stop_timeout_ms = 100;
    c->following_error_deg = 5.0f;
    c->geom = hx_kin_default_geometry();
    c->mode = CTL_MODE_P2P;
    c->target = c->geom.home;
    c->duration_s = 2.0f;
    c->settle_s = 1.0f;
    c->sweep_half_mm = 45.0f;
    c->sweep_count = 60;
    c->sweep_move_s = 0.3f;
    c->sweep_dwell_s = 0.2f;
    c->helix_s = 16.0f;
    c->helix_radius_mm = 40.0f;
    c->helix_height_mm = 60.0f;
    c->helix_turns = 2.0f;
    c->control = CTL_CONTROL_PID;
    c->outer = hx_outer_default_config();
    c->outer_settle_s = 0.3f;
    c->outer_correction_s = 0.1f;
    c->vision_timeout_ms = 5000;
    c->dloop_ki_per_s = 5.0f;
    c->dloop_limit_deg = 1.0f;
    c->camera = CTL_CAMERA_SIM;
    strcpy(c->camera_left, "/hexavis-truth");
    strcpy(c->camera_right, "/hexavis-truth");
    c->video_every = 1;
}

static const char *const CONTROL_NAME[] = {"pid", "double-pid", "hybrid-bfo", "hybrid-rigid"};

const char *ctl_control_str(ctl_control c)
{
    return (unsigned)c < sizeof CONTROL_NAME / sizeof CONTROL_NAME[0] ? CONTROL_NAME[c] : "?";
}

int ctl_parse_control(const char *s, ctl_control *out)
{
    for (unsigned i = 0; i < sizeof CONTROL_NAME / sizeof CONTROL_NAME[0]; i++)
        if (strcmp(s, CONTROL_NAME[i]) == 0) {
            *out = (ctl_control)i;
            return 0;
        }
    return -1;
}

bool ctl_control_is_hybrid(ctl_control c)
{
    return c == CTL_CONTROL_HYBRID_BFO || c == CTL_CONTROL_HYBRID_RIGID;
}

const char *ctl_mode_str(ctl_mode m)
{
    switch (m) {
    case CTL_MODE_HOLD: return "hold";
    case CTL_MODE_P2P: return "p2p";
    case CTL_MODE_SWEEP: return "sweep";
    case CTL_MODE_HELIX: return "helix";
    }
    return "?";
}

int ctl_parse_mode(const char *s, ctl_mode *out)
{
    if (strcmp(s, "hold") == 0) *out = CTL_MODE_HOLD;
    else if (strcmp(s, "p2p") == 0) *out = CTL_MODE_P2P;
    else if (strcmp(s, "sweep") == 0) *out = CTL_MODE_SWEEP;
    else if (strcmp(s, "helix") == 0) *out = CTL_MODE_HELIX;
    else return -1;
    return 0;
}

int ctl_parse_pose(const char *s, hx_pose *out)
{
    float v[6];
    char buf[160];
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    char *p = buf;
    for (int i = 0; i < 6; i++) {
        char *comma = strchr(p, ',');
        if ((comma == NULL) != (i == 5))
            return -1;
        if (comma != NULL)
            *comma = '\0';
        while (*p == ' ' || *p == '\t')
            p++;
        size_t n = strlen(p);
        while (n > 0 && (p[n - 1] == ' ' || p[n - 1] == '\t'))
            p[--n] = '\0';
        if (hx_ini_parse_float(p, &v[i]) != HX_OK)
            return -1;
        p = comma + 1;
    }
    *out = (hx_pose){v[0], v[1], v[2], v[3] * DEG, v[4] * DEG, v[5] * DEG};
    return 0;
}

typedef struct load_ctx {
    ctl_config *c;
    char why[160];
    /* [pid] applies to every joint not given its own value in [jointN] */
    unsigned joint_set[CTL_ARMS];
} load_ctx;

static int bad(load_ctx *x, const char *fmt, const char *a, const char *b)
{
    snprintf(x->why, sizeof x->why, fmt, a, b);
    return HX_EINVAL;
}

static int get_float(load_ctx *x, const char *key, const char *v, float lo, float hi, float *out)
{
    float f;
    if (hx_ini_parse_float(v, &f) != HX_OK)
        return bad(x, "%s: '%s' is not a number", key, v);
    if (!(f >= lo && f <= hi)) {
        snprintf(x->why, sizeof x->why, "%s: %s is outside %g..%g", key, v, (double)lo,
                 (double)hi);
        return HX_EINVAL;
    }
    *out = f;
    return HX_OK;
}

static int get_int(load_ctx *x, const char *key, const char *v, int32_t lo, int32_t hi,
                   int32_t *out)
{
    int32_t n;
    if (hx_ini_parse_int(v, &n) != HX_OK)
        return bad(x, "%s: '%s' is not a whole number", key, v);
    if (n < lo || n > hi) {
        snprintf(x->why, sizeof x->why, "%s: %s is outside %ld..%ld", key, v, (long)lo,
                 (long)hi);
        return HX_EINVAL;
    }
    *out = n;
    return HX_OK;
}

static const char *const JOINT_KEYS[] = {"kp", "ki_per_s", "kd_s", "tau_s", "torque_limit_nm",
                                         "integral_limit_nm"};

static int joint_key(load_ctx *x, int arm, const char *key, const char *v)
{
    for (unsigned k = 0; k < sizeof JOINT_KEYS / sizeof JOINT_KEYS[0]; k++) {
        if (strcmp(key, JOINT_KEYS[k]) != 0)
            continue;
        float f;
        float hi = k == 0 ? 1000.0f : k == 1 ? 10000.0f : k == 2 ? 100.0f : k == 3 ? 1.0f : 100.0f;
        float lo = (k == 4) ? 1e-6f : 0.0f;
        int rc = get_float(x, key, v, lo, hi, &f);
        if (rc != HX_OK)
            return rc;
        for (int i = 0; i < CTL_ARMS; i++) {
            if (arm >= 0 ? i != arm : (x->joint_set[i] & (1u << k)) != 0)
                continue;
            float *field = &x->c->joint[i].kp + k;
            *field = f;
            if (arm >= 0)
                x->joint_set[i] |= 1u << k;
        }
        return HX_OK;
    }
    return bad(x, "unknown key '%s' in [%s]", key, arm >= 0 ? "jointN" : "pid");
}

static int on_key(void *ctx, const char *sec, const char *key, const char *v, unsigned line)
{
    load_ctx *x = ctx;
    ctl_config *c = x->c;
    int32_t n;
    int rc;
    if (strcmp(sec, "bus") == 0) {
        if (strcmp(key, "iface") == 0) {
            if (v[0] == '\0' || strlen(v) > 15)
                return bad(x, "iface: '%s' must be 1..15 characters%s", v, "");
            strcpy(c->iface, v);
            return HX_OK;
        }
        if (strcmp(key, "nodes") == 0) {
            char buf[64];
            if (strlen(v) >= sizeof buf)
                return bad(x, "nodes: '%s' is too long%s", v, "");
            strcpy(buf, v);
            int k = 0;
            for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
                while (*tok == ' ')
                    tok++;
                if (k == CTL_ARMS || hx_ini_parse_int(tok, &n) != HX_OK || n < 1 || n > 127)
                    return bad(x, "nodes: '%s' is not six node-IDs 1..127%s", v, "");
                for (int j = 0; j < k; j++)
                    if (c->nodes[j] == n)
                        return bad(x, "nodes: '%s' names node %s twice", v, tok);
                c->nodes[k++] = (uint8_t)n;
            }
            if (k != CTL_ARMS)
                return bad(x, "nodes: '%s' is not six node-IDs 1..127%s", v, "");
            return HX_OK;
        }
        if (strcmp(key, "rated_torque_nm") == 0)
            return get_float(x, key, v, 1e-6f, 1000.0f, &c->rated_torque_nm);
        if (strcmp(key, "counts_per_arm_rev") == 0)
            return get_int(x, key, v, 1, 1 << 30, &c->counts_per_arm_rev);
        if (strcmp(key, "heartbeat_ms") == 0) {
            rc = get_int(x, key, v, 1, 65535, &n);
            c->heartbeat_ms = (uint16_t)n;
            return rc;
        }
        if (strcmp(key, "heartbeat_timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 65535, &n);
            c->heartbeat_timeout_ms = (uint16_t)n;
            return rc;
        }
        if (strcmp(key, "bootup_timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 600000, &n);
            c->bootup_timeout_ms = (uint32_t)n;
            return rc;
        }
        if (strcmp(key, "sdo_timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 60000, &n);
            c->sdo_timeout_ms = (uint32_t)n;
            return rc;
        }
        if (strcmp(key, "pdo_deadline_us") == 0) {
            rc = get_int(x, key, v, 1, 1000000, &n);
            c->pdo_deadline_us = (uint32_t)n;
            return rc;
        }
        if (strcmp(key, "pdo_miss_limit") == 0)
            return get_int(x, key, v, 0, 100000, &c->pdo_miss_limit);
    } else if (strcmp(sec, "loop") == 0) {
        if (strcmp(key, "rate_hz") == 0)
            return get_float(x, key, v, 1.0f, 10000.0f, &c->rate_hz);
        if (strcmp(key, "enable_timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 600000, &n);
            c->enable_timeout_ms = (uint32_t)n;
            return rc;
        }
        if (strcmp(key, "tpdo_wait_ms") == 0) {
            rc = get_int(x, key, v, 0, 10000, &n);
            c->tpdo_wait_ms = (uint32_t)n;
            return rc;
        }
        if (strcmp(key, "stop_timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 600000, &n);
            c->stop_timeout_ms = (uint32_t)n;
            return rc;
        }
    } else if (strcmp(sec, "pid") == 0) {
        return joint_key(x, -1, key, v);
    } else if (strncmp(sec, "joint", 5) == 0 && sec[5] >= '1' && sec[5] <= '6' && sec[6] == 0) {
        return joint_key(x, sec[5] - '1', key, v);
    } else if (strcmp(sec, "safety") == 0) {
        if (strcmp(key, "following_error_deg") == 0)
            return get_float(x, key, v, 0.0f, 360.0f, &c->following_error_deg);
    } else if (strcmp(sec, "trajectory") == 0) {
        if (strcmp(key, "mode") == 0) {
            if (ctl_parse_mode(v, &c->mode) != 0)
                return bad(x, "mode: '%s' is not hold, p2p, sweep or helix%s", v, "");
            return HX_OK;
        }
        if (strcmp(key, "target") == 0) {
            if (ctl_parse_pose(v, &c->target) != 0)
                return bad(x, "target: '%s' is not X,Y,Z,ALPHA,BETA,GAMMA (mm, deg)%s", v, "");
            c->target_line = line;
            return HX_OK;
        }
        if (strcmp(key, "duration_s") == 0)
            return get_float(x, key, v, 0.001f, 3600.0f, &c->duration_s);
        if (strcmp(key, "settle_s") == 0)
            return get_float(x, key, v, 0.0f, 3600.0f, &c->settle_s);
        if (strcmp(key, "sweep_half_mm") == 0)
            return get_float(x, key, v, 0.0f, 1000.0f, &c->sweep_half_mm);
        if (strcmp(key, "sweep_count") == 0)
            return get_int(x, key, v, 2, 100000, &c->sweep_count);
        if (strcmp(key, "sweep_move_s") == 0)
            return get_float(x, key, v, 0.001f, 3600.0f, &c->sweep_move_s);
        if (strcmp(key, "sweep_dwell_s") == 0)
            return get_float(x, key, v, 0.0f, 3600.0f, &c->sweep_dwell_s);
        if (strcmp(key, "helix_s") == 0)
            return get_float(x, key, v, 0.1f, 3600.0f, &c->helix_s);
        if (strcmp(key, "helix_radius_mm") == 0)
            return get_float(x, key, v, 0.0f, 1000.0f, &c->helix_radius_mm);
        if (strcmp(key, "helix_height_mm") == 0)
            return get_float(x, key, v, 0.0f, 1000.0f, &c->helix_height_mm);
        if (strcmp(key, "helix_turns") == 0)
            return get_float(x, key, v, 0.0f, 100.0f, &c->helix_turns);
    } else if (strcmp(sec, "control") == 0) {
        if (strcmp(key, "mode") == 0) {
            if (ctl_parse_control(v, &c->control) != 0)
                return bad(x, "mode: '%s' is not pid, double-pid, hybrid-bfo or hybrid-rigid%s",
                           v, "");
            return HX_OK;
        }
    } else if (strcmp(sec, "outer") == 0) {
        hx_outer_config *o = &c->outer;
        float deg;
        if (strcmp(key, "gain") == 0)
            return get_float(x, key, v, 1e-3f, 1.0f, &o->gain);
        if (strcmp(key, "max_step_mm") == 0)
            return get_float(x, key, v, 1e-3f, 100.0f, &o->max_step_mm);
        if (strcmp(key, "max_offset_mm") == 0)
            return get_float(x, key, v, 1e-3f, 100.0f, &o->max_offset_mm);
        if (strcmp(key, "tol_mm") == 0)
            return get_float(x, key, v, 0.0f, 100.0f, &o->tol_mm);
        float *rad = strcmp(key, "max_step_deg") == 0     ? &o->max_step_rad
                     : strcmp(key, "max_offset_deg") == 0 ? &o->max_offset_rad
                     : strcmp(key, "tol_deg") == 0        ? &o->tol_rad
                                                          : NULL;
        if (rad != NULL) {
            rc = get_float(x, key, v, strcmp(key, "tol_deg") == 0 ? 0.0f : 1e-4f, 30.0f, &deg);
            *rad = deg * DEG;
            return rc;
        }
        if (strcmp(key, "max_iterations") == 0)
            return get_int(x, key, v, 1, 1000, &o->max_iterations);
        if (strcmp(key, "settle_s") == 0)
            return get_float(x, key, v, 0.0f, 60.0f, &c->outer_settle_s);
        if (strcmp(key, "correction_s") == 0)
            return get_float(x, key, v, 0.001f, 60.0f, &c->outer_correction_s);
        if (strcmp(key, "timeout_ms") == 0) {
            rc = get_int(x, key, v, 1, 600000, &n);
            c->vision_timeout_ms = (uint32_t)n;
            return rc;
        }
    } else if (strcmp(sec, "double_loop") == 0) {
        if (strcmp(key, "ki_per_s") == 0)
            return get_float(x, key, v, 0.0f, 1000.0f, &c->dloop_ki_per_s);
        if (strcmp(key, "limit_deg") == 0)
            return get_float(x, key, v, 0.0f, 30.0f, &c->dloop_limit_deg);
    } else if (strcmp(sec, "vision") == 0) {
        if (strcmp(key, "camera") == 0) {
            if (strcmp(v, "sim") == 0)
                c->camera = CTL_CAMERA_SIM;
            else if (strcmp(v, "files") == 0)
                c->camera = CTL_CAMERA_FILES;
            else if (strcmp(v, "device") == 0)
                c->camera = CTL_CAMERA_DEVICE;
            else
                return bad(x, "camera: '%s' is not sim, files or device%s", v, "");
            return HX_OK;
        }
        char *path = strcmp(key, "left") == 0     ? c->camera_left
                     : strcmp(key, "right") == 0  ? c->camera_right
                     : strcmp(key, "calib") == 0  ? c->calib_path
                     : strcmp(key, "config") == 0 ? c->vision_config_path
                     : strcmp(key, "video") == 0  ? c->video_path
                                                  : NULL;
        if (path != NULL) {
            if (strlen(v) >= CTL_PATH_MAX)
                return bad(x, "%s: longer than 255 characters%s", key, "");
            strcpy(path, v);
            return HX_OK;
        }
        if (strcmp(key, "video_every") == 0)
            return get_int(x, key, v, 1, 100000, &c->video_every);
    } else if (strcmp(sec, "geometry") == 0) {
        rc = hx_kin_geometry_set(&c->geom, key, v);
        if (rc != HX_OK)
            return bad(x, "geometry: unknown key or bad value '%s = %s'", key, v);
        if (strcmp(key, "home_z_mm") == 0 && c->target_line == 0)
            c->target = c->geom.home;
        return HX_OK;
    } else {
        return bad(x, "unknown section [%s]%s", sec, "");
    }
    return bad(x, "unknown key '%s' in [%s]", key, sec);
}

int ctl_config_load(ctl_config *c, const char *path, char *msg, size_t msg_size)
{
    const size_t max_bytes = 1u << 16;
    char *text;
    size_t len;
    int rd = hx_host_read_file(path, max_bytes, &text, &len);
    if (rd == -EFBIG) {
        snprintf(msg, msg_size, "%s: larger than %zu bytes", path, max_bytes);
        return -1;
    }
    if (rd != 0) {
        snprintf(msg, msg_size, "%s: cannot open", path);
        return -1;
    }
    char scratch[512];
    load_ctx x;
    memset(&x, 0, sizeof x);
    x.c = c;
    hx_ini_error err = {0, NULL};
    int rc = hx_ini_parse(text, len, scratch, sizeof scratch, on_key, &x, &err);
    free(text);
    if (rc != HX_OK) {
        const char *why = x.why[0] != '\0' ? x.why : err.what != NULL ? err.what
                                                                        : hx_status_str(rc);
        snprintf(msg, msg_size, "%s:%u: %s", path, err.line, why);
        return -1;
    }
    return 0;
}

int ctl_config_finish(ctl_config *c, char *msg, size_t msg_size)
{
    int rc = hx_kin_center_sockets(&c->geom);
    if (rc == HX_OK)
        rc = hx_kin_check_geometry(&c->geom);
    if (rc != HX_OK) {
        snprintf(msg, msg_size, "[geometry] is not a usable robot: %s", hx_status_str(rc));
        return -1;
    }
    hx_outer probe;
    if (hx_outer_init(&probe, &c->outer) != HX_OK) {
        snprintf(msg, msg_size, "[outer] settings rejected (gain 0..1, positive steps and bounds)");
        return -1;
    }
    if ((float)c->pdo_deadline_us * 1e-6f >= 1.0f / c->rate_hz) {
        snprintf(msg, msg_size, "pdo_deadline_us %u is not shorter than the %g Hz cycle",
                 (unsigned)c->pdo_deadline_us, (double)c->rate_hz);
        return -1;
    }
    if (c->heartbeat_timeout_ms <= c->heartbeat_ms) {
        snprintf(msg, msg_size, "heartbeat_timeout_ms %u must exceed heartbeat_ms %u",
                 c->heartbeat_timeout_ms, c->heartbeat_ms);
        return -1;
    }
    return 0;
}
