/*
 * The whole vision step (apps/vision/pipeline.h) on stereo pairs with a
 * known plate pose:
 *  - discs drawn here at the projections of the layout's markers through a
 *    rectified rig (identity calibration: the images are the rectified
 *    ones), so the only error is the detector's;
 *  - the simulated camera of sim/render.h (parallel ideal pinholes, so that
 *    rectification is the identity), discs and AprilTags, with its
 *    lighting, blur and noise, whose truth is the commanded pose.
 */
#include "pipeline.h"

#include "render.h"
#include "../support/ideal_rig.h"

#include "hexavis/status.h"

#include "hx_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 640
#define H 480
#define DEG (3.14159265358979 / 180.0)

static uint8_t g_px[2][W * H * 3];

static const uint8_t colours[HX_MARKER_COUNT][3] = {
    {220, 70, 30}, {30, 30, 210}, {30, 210, 220}, {40, 180, 40}};

/* A filled disc of exact area coverage (16x16 samples per pixel). */
static void draw_disc(uint8_t *px, double cx, double cy, double r, const uint8_t bgr[3])
{
    const int n = 16;
    for (int y = (int)floor(cy - r - 1); y <= (int)ceil(cy + r + 1); y++)
        for (int x = (int)floor(cx - r - 1); x <= (int)ceil(cx + r + 1); x++) {
            int in = 0;
            for (int sy = 0; sy < n; sy++)
                for (int sx = 0; sx < n; sx++) {
                    double dx = x - 0.5 + (sx + 0.5) / n - cx, dy = y - 0.5 + (sy + 0.5) / n - cy;
                    in += dx * dx + dy * dy < r * r;
                }
            double f = (double)in / (n * n);
            uint8_t *p = &px[3 * (y * W + x)];
            for (int k = 0; k < 3; k++)
                p[k] = (uint8_t)lround((1.0 - f) * p[k] + f * bgr[k]);
        }
}

static hx_xform plate_xform(float a, float b, float g, float x, float y, float z)
{
    hx_xform T;
    T.R = hx_rot_from_zyx(a, b, g);
    T.t = hx_vec3_make(x, y, z);
    return T;
}

static void pose_near(const hx_pose *got, const hx_pose *want, double tol_mm, double tol_deg)
{
    hx_assert_near(got->x_mm, want->x_mm, tol_mm);
    hx_assert_near(got->y_mm, want->y_mm, tol_mm);
    hx_assert_near(got->z_mm, want->z_mm, tol_mm);
    hx_assert_near(got->alpha_rad / DEG, want->alpha_rad / DEG, tol_deg);
    hx_assert_near(got->beta_rad / DEG, want->beta_rad / DEG, tol_deg);
    hx_assert_near(got->gamma_rad / DEG, want->gamma_rad / DEG, tol_deg);
}

/* Drawn discs, identity calibration, every method. */
static void drawn_pair(void **state)
{
    (void)state;
    const hx_vision_method methods[3] = {HX_VISION_METHOD_NONE, HX_VISION_METHOD_RIGID,
                                         HX_VISION_METHOD_BFO};
    const hx_marker_layout layout = hx_marker_default_layout();
    /* camera frame: the plate 600 mm away, turned 30 deg, tilted 10 and -5 */
    const hx_xform T = plate_xform(30.0f * (float)DEG, 10.0f * (float)DEG, -5.0f * (float)DEG,
                                   20.0f, -10.0f, 600.0f);
    hx_stereo_rig rig = hx_stereo_default_rig();
    memset(g_px, 110, sizeof g_px);
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_vec3 p = hx_xform_apply(&T, layout.p_plate_mm[i]);
        hx_stereo_obs o;
        assert_int_equal(hx_stereo_project(&rig, &p, &o, NULL), HX_OK);
        /* a 12 mm disc: 7 px radius at 600 mm */
        draw_disc(g_px[0], o.ul_px, o.vl_px, 7.0, colours[i]);
        draw_disc(g_px[1], o.ur_px, o.vl_px, 7.0, colours[i]);
    }
    hx_image l = hx_image_caller_bgr8(g_px[0], W, H), r = hx_image_caller_bgr8(g_px[1], W, H);
    /* the truth: the pose of that transform (identity camera->robot) */
    hx_pose want;
    want.x_mm = T.t.x, want.y_mm = T.t.y, want.z_mm = T.t.z;
    hx_rot_to_zyx(&T.R, &want.alpha_rad, &want.beta_rad, &want.gamma_rad);
    for (int k = 0; k < 3; k++) {
        hx_vision_config cfg = hx_vision_default_config();
        cfg.method = methods[k];
        hx_vision *v;
        assert_int_equal(hx_vision_create(&cfg, &v), HX_OK);
        static hx_vision_result res;
        int rc = hx_vision_process(v, &l, &r, &res);
        if (rc != HX_OK)
            fail_msg("%s: %s", hx_vision_method_str(methods[k]), res.reason);
        const hx_pose *p = &res.pose.pose;
        printf("# drawn, %-5s: pos err %.3f %.3f %.3f mm, angles err %.3f %.3f %.3f deg\n",
               hx_vision_method_str(methods[k]), (double)(p->x_mm - want.x_mm),
               (double)(p->y_mm - want.y_mm), (double)(p->z_mm - want.z_mm),
               (p->alpha_rad - want.alpha_rad) / DEG, (p->beta_rad - want.beta_rad) / DEG,
               (p->gamma_rad - want.gamma_rad) / DEG);
        /* 0.01 px of centre error is ~0.05 mm of depth at 600 mm; the
         * tilt of a 40 mm layout ~0.1 deg.  BFO moves exact observations by
         * ~3 mm (adjust.h), so it gets the loose bound. */
        if (methods[k] == HX_VISION_METHOD_BFO)
            pose_near(p, &want, 6.0, 15.0);
        else
            pose_near(p, &want, 0.2, 0.3);
        for (int i = 0; i < HX_MARKER_COUNT; i++)
            hx_assert_near(res.obs[i].vl_px, res.v_right_px[i], 0.05);
        hx_vision_destroy(v);
    }

    /* The transform at the edges of its ranges (pipeline.h) still measures:
     * +-360 deg about each axis is no turn, so the pose is the camera
     * frame's moved by t. */
    {
        hx_vision_config cfg = hx_vision_default_config();
        char msg[200];
        const char edge[] = "[pose]\nrobot_from_cam_zyx_deg = 360 -360 360\n"
                            "robot_from_cam_t_mm = -10000 10000 10000\n";
        assert_int_equal(hx_vision_config_load(&cfg, edge, strlen(edge), "v.ini", msg, sizeof msg),
                         HX_OK);
        hx_vision *v;
        assert_int_equal(hx_vision_create(&cfg, &v), HX_OK);
        static hx_vision_result res;
        int rc = hx_vision_process(v, &l, &r, &res);
        if (rc != HX_OK)
            fail_msg("t at 10 m: %s", res.reason);
        hx_pose moved = want;
        moved.x_mm -= 10000.0f, moved.y_mm += 10000.0f, moved.z_mm += 10000.0f;
        /* the 0.2 mm of the exact-transform case, plus ~1 um of float at 10 m */
        pose_near(&res.pose.pose, &moved, 0.2, 0.3);
        hx_vision_destroy(v);
    }

    /* rows that disagree: the right image shifted down by 3 px */
    memmove(g_px[1] + 3 * 3 * W, g_px[1], sizeof g_px[1] - 3 * 3 * W);
    hx_vision_config cfg = hx_vision_default_config();
    hx_vision *v;
    assert_int_equal(hx_vision_create(&cfg, &v), HX_OK);
    static hx_vision_result res;
    assert_int_equal(hx_vision_process(v, &l, &r, &res), HX_EDEGENERATE);
    assert_int_equal(res.failed_stage, HX_VISION_STAGE_ROWS);
    assert_int_equal(res.failed_marker, HX_MARKER_BLUE);
    assert_non_null(strstr(res.reason, "blue marker: rectified rows differ by -3.0"));
    /* a marker gone from the right image */
    memset(g_px[1], 110, sizeof g_px[1]);
    assert_int_equal(hx_vision_process(v, &l, &r, &res), HX_EDEGENERATE);
    assert_int_equal(res.failed_stage, HX_VISION_STAGE_DETECT);
    assert_int_equal(res.failed_side, 1);
    /* grey everywhere (110, 110, 110): saturation 0 */
    char grey[160];
    snprintf(grey, sizeof grey, "right image: blue marker missing: no pixel in its HSV range: "
             "image saturation at most 0 < s_min %d (grey?)", cfg.detect.hsv[HX_MARKER_BLUE].s_min);
    assert_string_equal(res.reason, grey);
    hx_vision_destroy(v);
}

static void config_ini(void **state)
{
    (void)state;
    hx_vision_config cfg = hx_vision_default_config();
    char msg[200];
    const char ok[] = "[pipeline]\nmethod = bfo\nmax_row_diff_px = 1.5\n[pose]\n"
                      "robot_from_cam_zyx_deg = 90 0 180\nrobot_from_cam_t_mm = 1 2 700\n"
                      "[marker.red]\nh_max = 8\n";
    assert_int_equal(hx_vision_config_load(&cfg, ok, strlen(ok), "v.ini", msg, sizeof msg), HX_OK);
    assert_int_equal(cfg.method, HX_VISION_METHOD_BFO);
    hx_assert_near(cfg.max_row_diff_px, 1.5, 0.0);
    hx_assert_near(cfg.pose.robot_from_cam.t.z, 700.0, 0.0);
    /* Rz(90) Rx(180): x -> y, y -> z flipped: R = [[0,1,0],[1,0,0],[0,0,-1]] */
    hx_assert_near(cfg.pose.robot_from_cam.R.m[0][1], 1.0, 1e-6);
    hx_assert_near(cfg.pose.robot_from_cam.R.m[1][0], 1.0, 1e-6);
    hx_assert_near(cfg.pose.robot_from_cam.R.m[2][2], -1.0, 1e-6);
    assert_int_equal(cfg.detect.hsv[HX_MARKER_RED].h_max, 8);
    const char bad[] = "[pose]\nrobot_from_cam_t_mm = 1 2\n";
    assert_int_equal(hx_vision_config_load(&cfg, bad, strlen(bad), "v.ini", msg, sizeof msg), HX_EINVAL);
    assert_string_equal(msg, "v.ini:2: [pose] robot_from_cam_t_mm = 1 2: expected three lengths "
                             "in mm, x y z, each within -10000..10000 (10 m)");
    /* each in range, together impossible: named (hexa-ctl and hx-pose
     * both read their vision settings through this) */
    hx_vision_config fresh = hx_vision_default_config();
    const char area[] = "[detect]\nmin_area_px = 5000\nmax_area_px = 10\n";
    assert_int_equal(hx_vision_config_load(&fresh, area, strlen(area), "v.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_non_null(strstr(msg, "v.ini: [detect] min_area_px (5000) is above max_area_px (10)"));
    fresh = hx_vision_default_config();
    const char kernel[] = "[detect]\nopen_kernel_px = 4\n";
    assert_int_equal(hx_vision_config_load(&fresh, kernel, strlen(kernel), "v.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_non_null(strstr(msg, "open_kernel_px = 4"));
    fresh = hx_vision_default_config();
    const char tags[] = "[pipeline]\nmethod = none\n[marker.yellow]\ntag_id = 3\n";
    assert_int_equal(hx_vision_config_load(&fresh, tags, strlen(tags), "v.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "v.ini:4: [marker.yellow] tag_id = 3 is [marker.green]'s too (its "
                             "default): each marker needs a tag of its own");
}

/* The [pose] values: three numbers, each token read whole however long its
 * spelling, each within its documented range (pipeline.h). */
static void config_pose_values(void **state)
{
    (void)state;
    char msg[200];
    /* 1 + 10^-49 is 1 in float; 51 characters, one number */
    const char *const one = "1.0000000000000000000000000000000000000000000000001";
    char text[160];
    snprintf(text, sizeof text, "[pose]\nrobot_from_cam_t_mm = %s 2 3\n", one);
    hx_vision_config cfg = hx_vision_default_config();
    assert_int_equal(hx_vision_config_load(&cfg, text, strlen(text), "v.ini", msg, sizeof msg), HX_OK);
    hx_assert_near(cfg.pose.robot_from_cam.t.x, 1.0, 0.0);
    hx_assert_near(cfg.pose.robot_from_cam.t.y, 2.0, 0.0);
    hx_assert_near(cfg.pose.robot_from_cam.t.z, 3.0, 0.0);
    /* two numbers are not three, however long the first */
    snprintf(text, sizeof text, "[pose]\nrobot_from_cam_t_mm = %s 2\n", one);
    cfg = hx_vision_default_config();
    assert_int_equal(hx_vision_config_load(&cfg, text, strlen(text), "v.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_non_null(strstr(msg, "v.ini:2: [pose] robot_from_cam_t_mm = "));
    /* commas separate too; one after the third number is a fourth, empty */
    const char commas[] = "[pose]\nrobot_from_cam_t_mm = -4, 5,6\n";
    assert_int_equal(hx_vision_config_load(&cfg, commas, strlen(commas), "v.ini", msg, sizeof msg),
                     HX_OK);
    hx_assert_near(cfg.pose.robot_from_cam.t.x, -4.0, 0.0);
    hx_assert_near(cfg.pose.robot_from_cam.t.z, 6.0, 0.0);
    const char trailing[] = "[pose]\nrobot_from_cam_t_mm = 4 5 6,\n";
    assert_int_equal(hx_vision_config_load(&cfg, trailing, strlen(trailing), "v.ini", msg, sizeof msg),
                     HX_EINVAL);
    /* out of range, each refused at its line with its key */
    static const struct {
        const char *text, *want;
    } out[] = {
        {"[pose]\nrobot_from_cam_t_mm = 1e38 1e38 1e38\n", "v.ini:2: [pose] robot_from_cam_t_mm = "},
        {"[pose]\n\nrobot_from_cam_t_mm = 0 0 10000.01\n", "v.ini:3: [pose] robot_from_cam_t_mm = "},
        {"[pose]\nrobot_from_cam_t_mm = -10001 0 0\n", "v.ini:2: [pose] robot_from_cam_t_mm = "},
        {"[pose]\nrobot_from_cam_zyx_deg = 0 0 361\n", "v.ini:2: [pose] robot_from_cam_zyx_deg = "},
        {"[pose]\nrobot_from_cam_zyx_deg = -1e30 0 0\n", "v.ini:2: [pose] robot_from_cam_zyx_deg = "},
    };
    for (size_t i = 0; i < sizeof out / sizeof out[0]; i++) {
        cfg = hx_vision_default_config();
        int rc = hx_vision_config_load(&cfg, out[i].text, strlen(out[i].text), "v.ini", msg, sizeof msg);
        if (rc != HX_EINVAL || strstr(msg, out[i].want) == NULL)
            fail_msg("%s: rc %d, '%s'", out[i].text, rc, msg);
    }
}

/* The simulated camera with parallel ideal pinholes: the rectified rig is
 * the render rig itself, and camera->robot is the left camera's pose. */
static void rendered(hx_render_marker_style style)
{
    const hx_render_stereo rig = ideal_rig();
    hx_render *ren;
    assert_int_equal(ideal_renderer(&rig, style, &ren), HX_OK);

    hx_vision_config cfg = hx_vision_default_config();
    cfg.detect.kind = style == HX_RENDER_APRILTAGS ? HX_DETECT_APRILTAG : HX_DETECT_COLOUR;
    cfg.rig = ideal_stereo_rig(&rig);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            cfg.pose.robot_from_cam.R.m[i][j] = (float)rig.cam[0].R_o_cam[3 * i + j];
    }
    cfg.pose.robot_from_cam.t = hx_vec3_make((float)rig.cam[0].t_o_cam_mm[0],
                                             (float)rig.cam[0].t_o_cam_mm[1],
                                             (float)rig.cam[0].t_o_cam_mm[2]);
    const hx_vision_method methods[3] = {HX_VISION_METHOD_NONE, HX_VISION_METHOD_RIGID,
                                         HX_VISION_METHOD_BFO};
    hx_vision *v[3];
    for (int k = 0; k < 3; k++) {
        cfg.method = methods[k];
        assert_int_equal(hx_vision_create(&cfg, &v[k]), HX_OK);
    }
    double pos2[3] = {0}, ang2[3] = {0};
    const int frames = 8;
    for (int f = 0; f < frames; f++) {
        hx_pose want;
        want.x_mm = -20.0f + 6.0f * f;
        want.y_mm = 15.0f - 4.0f * f;
        want.z_mm = 80.0f + 15.0f * f; /* 500..620 mm below the cameras */
        want.alpha_rad = (float)((-40.0 + 11.0 * f) * DEG);
        want.beta_rad = (float)((f % 3 - 1) * 6.0 * DEG);
        want.gamma_rad = (float)((f % 2 ? 5.0 : -4.0) * DEG);
        assert_int_equal(hx_render_pair(ren, &want, (uint64_t)f, g_px[0], g_px[1], NULL), HX_OK);
        hx_image l = hx_image_caller_bgr8(g_px[0], W, H), r = hx_image_caller_bgr8(g_px[1], W, H);
        for (int k = 0; k < 3; k++) {
            static hx_vision_result res;
            int e = hx_vision_process(v[k], &l, &r, &res);
            if (e != HX_OK)
                fail_msg("frame %d %s: %s", f, hx_vision_method_str(methods[k]), res.reason);
            const hx_pose *p = &res.pose.pose;
            double dp = sqrt(pow(p->x_mm - want.x_mm, 2) + pow(p->y_mm - want.y_mm, 2) +
                             pow(p->z_mm - want.z_mm, 2));
            double da = fmax(fabs(p->alpha_rad - want.alpha_rad),
                             fmax(fabs(p->beta_rad - want.beta_rad), fabs(p->gamma_rad - want.gamma_rad))) / DEG;
            pos2[k] += dp * dp;
            ang2[k] += da * da;
        }
    }
    double rms_p[3], rms_a[3];
    for (int k = 0; k < 3; k++) {
        rms_p[k] = sqrt(pos2[k] / frames);
        rms_a[k] = sqrt(ang2[k] / frames);
        printf("# rendered %s, %-5s: position error rms %.3f mm, worst-angle error rms %.3f deg\n",
               style == HX_RENDER_APRILTAGS ? "tags " : "discs", hx_vision_method_str(methods[k]),
               rms_p[k], rms_a[k]);
        hx_vision_destroy(v[k]);
    }
    /* Exact rig: the errors are the detector's (measured: discs 0.06 mm
     * and 0.10 deg raw, 0.03 mm and 0.07 deg rigid; tags 0.15/0.14 raw,
     * 0.06/0.16 rigid).  Bounds ~3x the worse of the two styles. */
    assert_true(rms_p[0] < 0.5 && rms_a[0] < 0.5);
    assert_true(rms_p[1] < 0.2 && rms_a[1] < 0.5);
    assert_true(rms_p[1] <= rms_p[0] * 1.2);
    assert_true(rms_p[2] < 8.0);
    hx_render_destroy(ren);
}

static void rendered_discs(void **state)
{
    (void)state;
    rendered(HX_RENDER_DISCS);
}

static void rendered_tags(void **state)
{
    (void)state;
    rendered(HX_RENDER_APRILTAGS);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(drawn_pair),
    cmocka_unit_test(config_ini),
    cmocka_unit_test(config_pose_values),
    cmocka_unit_test(rendered_discs),
    cmocka_unit_test(rendered_tags),
};

HX_TEST_MAIN("vision_pipeline", tests)
