/*
 * The simulated stereo camera (sim/render.h, sim/camera_sim.h).
 *
 * Expected values come from elsewhere than the renderer: marker centres are
 * measured in the images with a colour feature computed here, the camera
 * model is written out again here and checked against cv::projectPoints,
 * the projected disc's area centroid is the shoelace centroid of its
 * boundary projected here, tags are found by libapriltag's detector and
 * checkerboards by cv::findChessboardCorners, and the default rig's R and T
 * are worked by hand.
 */
#include "hx_test.h"
#include "../support/geom.h"

#include "camera_sim.h"
#include "render.h"

#include "hexavis/markers.h"
#include "hexavis/status.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* ---- the camera model again, from OpenCV's documentation ---- */

static void rot_zyx(double a, double b, double g, double R[3][3])
{
    const double Rz[3][3] = {{cos(a), -sin(a), 0}, {sin(a), cos(a), 0}, {0, 0, 1}};
    const double Ry[3][3] = {{cos(b), 0, sin(b)}, {0, 1, 0}, {-sin(b), 0, cos(b)}};
    const double Rx[3][3] = {{1, 0, 0}, {0, cos(g), -sin(g)}, {0, sin(g), cos(g)}};
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            t[i][j] = 0;
            for (int k = 0; k < 3; k++)
                t[i][j] += Ry[i][k] * Rx[k][j];
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            R[i][j] = 0;
            for (int k = 0; k < 3; k++)
                R[i][j] += Rz[i][k] * t[k][j];
        }
}

/* a point of the plate frame into {O} */
static void plate_to_o(const hx_pose *p, double qx, double qy, double qz, double out[3])
{
    double R[3][3];
    rot_zyx(p->alpha_rad, p->beta_rad, p->gamma_rad, R);
    const double q[3] = {qx, qy, qz}, t[3] = {p->x_mm, p->y_mm, p->z_mm};
    for (int i = 0; i < 3; i++)
        out[i] = t[i] + R[i][0] * q[0] + R[i][1] * q[1] + R[i][2] * q[2];
}

static void my_project(const hx_render_camera *c, int distort, const double p[3], double uv[2],
                       double *depth)
{
    double d[3], pc[3];
    for (int i = 0; i < 3; i++)
        d[i] = p[i] - c->t_o_cam_mm[i];
    for (int i = 0; i < 3; i++) /* Rᵀ d */
        pc[i] = c->R_o_cam[0 + i] * d[0] + c->R_o_cam[3 + i] * d[1] + c->R_o_cam[6 + i] * d[2];
    double x = pc[0] / pc[2], y = pc[1] / pc[2];
    if (distort) {
        double xd, yd;
        geom_distort(c->dist, x, y, &xd, &yd);
        x = xd;
        y = yd;
    }
    uv[0] = c->fx_px * x + c->cx_px;
    uv[1] = c->fy_px * y + c->cy_px;
    if (depth)
        *depth = pc[2];
}

/* Area centroid of the projected disc boundary (shoelace over n vertices). */
static void disc_area_centroid(const hx_render_camera *c, int distort, const hx_pose *pose,
                               double mx, double my, double r, double out[2])
{
    enum { n = 4096 };
    static double uv[n][2];
    for (int k = 0; k < n; k++) {
        const double t = 2 * PI * k / n;
        double p[3];
        plate_to_o(pose, mx + r * cos(t), my + r * sin(t), 0, p);
        my_project(c, distort, p, uv[k], NULL);
    }
    double a = 0, cx = 0, cy = 0;
    for (int k = 0; k < n; k++) {
        const double *p0 = uv[k], *p1 = uv[(k + 1) % n];
        const double cr = p0[0] * p1[1] - p1[0] * p0[1];
        a += cr;
        cx += (p0[0] + p1[0]) * cr;
        cy += (p0[1] + p1[1]) * cr;
    }
    out[0] = cx / (3 * a);
    out[1] = cy / (3 * a);
}

/* ---- measuring the images ---- */

/* How much of marker m's colour a BGR pixel shows: linear in the mix of the
 * marker colour with neutral grey, zero on grey. */
static double colour_feature(const uint8_t *px, int m)
{
    const double b = px[0], g = px[1], r = px[2];
    switch (m) {
    case HX_MARKER_BLUE: return b - 0.5 * (g + r);
    case HX_MARKER_RED: return r - 0.5 * (g + b);
    case HX_MARKER_YELLOW: return 0.5 * (r + g) - b;
    default: return g - 0.5 * (r + b);
    }
}

/* Intensity-weighted centroid of marker m's colour in a window of radius
 * win_px round (u0, v0), after subtracting the mean feature of the ring
 * between 1 and 1.25 window radii (the plate's own level). */
static int colour_centroid(const uint8_t *img, int W, int H, int m, double u0, double v0,
                           double win_px, double out[2])
{
    double ring = 0;
    int nring = 0;
    const int R = (int)ceil(win_px * 1.25) + 1;
    for (int pass = 0; pass < 2; pass++) {
        double sw = 0, su = 0, sv = 0;
        for (int j = (int)floor(v0) - R; j <= (int)ceil(v0) + R; j++)
            for (int i = (int)floor(u0) - R; i <= (int)ceil(u0) + R; i++) {
                if (i < 0 || j < 0 || i >= W || j >= H)
                    return -1;
                const double d = hypot(i - u0, j - v0);
                const double f = colour_feature(img + 3 * ((size_t)j * W + i), m);
                if (pass == 0 && d > win_px && d <= 1.25 * win_px) {
                    ring += f;
                    nring++;
                } else if (pass == 1 && d <= win_px) {
                    const double w = f - ring > 0 ? f - ring : 0;
                    sw += w;
                    su += w * i;
                    sv += w * j;
                }
            }
        if (pass == 0) {
            ring = nring ? ring / nring : 0;
        } else {
            if (!(sw > 0))
                return -1;
            out[0] = su / sw;
            out[1] = sv / sw;
        }
    }
    return 0;
}

static uint8_t *img_alloc(const hx_render *r)
{
    uint8_t *p = malloc(hx_render_image_size(r, 0));
    assert_non_null(p);
    return p;
}

static const hx_pose test_poses[] = {
    {0, 0, 220, 0, 0, 0},
    {30, -20, 180, 0.30f, 0.15f, -0.10f},
    {-40, 25, 260, -0.50f, -0.20f, 0.25f},
    {15, 35, 160, 0.70f, 0.30f, 0.30f},
    {-25, -30, 280, 1.2f, -0.35f, -0.30f},
};
#define N_POSES (sizeof test_poses / sizeof test_poses[0])

/* ---- tests ---- */

static void same_seed_same_images(void **state)
{
    (void)state;
    const hx_render_config cfg = hx_render_default_config();
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_render *a, *b;
    assert_int_equal(hx_render_create(&cfg, &rig, &a), HX_OK);
    assert_int_equal(hx_render_create(&cfg, &rig, &b), HX_OK);
    uint8_t *l1 = img_alloc(a), *r1 = img_alloc(a), *l2 = img_alloc(a), *r2 = img_alloc(a);
    const size_t n = hx_render_image_size(a, 0);
    assert_int_equal(hx_render_pair(a, &test_poses[1], 5, l1, r1, NULL), HX_OK);
    assert_int_equal(hx_render_pair(b, &test_poses[1], 5, l2, r2, NULL), HX_OK);
    assert_int_equal(memcmp(l1, l2, n), 0);
    assert_int_equal(memcmp(r1, r2, n), 0);
    /* another frame: other lighting and noise */
    assert_int_equal(hx_render_pair(b, &test_poses[1], 6, l2, r2, NULL), HX_OK);
    assert_int_not_equal(memcmp(l1, l2, n), 0);
    /* another seed */
    hx_render_config c2 = cfg;
    c2.seed = 2;
    hx_render *c;
    assert_int_equal(hx_render_create(&c2, &rig, &c), HX_OK);
    assert_int_equal(hx_render_pair(c, &test_poses[1], 5, l2, r2, NULL), HX_OK);
    assert_int_not_equal(memcmp(l1, l2, n), 0);
    /* the left and right noise are not the same stream */
    assert_int_not_equal(memcmp(l1, r1, n), 0);
    hx_render_destroy(a);
    hx_render_destroy(b);
    hx_render_destroy(c);
    free(l1);
    free(r1);
    free(l2);
    free(r2);
}

/* A pair renders its two views side by side, each view alone splits its
 * rows over the threads: the bytes must not depend on which. */
static void one_view_or_both_same_bytes(void **state)
{
    (void)state;
    const hx_render_config cfg = hx_render_default_config();
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_render *r;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    const size_t n = hx_render_image_size(r, 0);
    uint8_t *both[2] = {img_alloc(r), img_alloc(r)}, *one = img_alloc(r);
    assert_int_equal(hx_render_pair(r, &test_poses[3], 9, both[0], both[1], NULL), HX_OK);
    assert_int_equal(hx_render_pair(r, &test_poses[3], 9, one, NULL, NULL), HX_OK);
    assert_int_equal(memcmp(one, both[0], n), 0);
    assert_int_equal(hx_render_pair(r, &test_poses[3], 9, NULL, one, NULL), HX_OK);
    assert_int_equal(memcmp(one, both[1], n), 0);
    hx_render_destroy(r);
    free(both[0]);
    free(both[1]);
    free(one);
}

static void projection_matches_opencv(void **state)
{
    (void)state;
    const hx_render_stereo rig = hx_render_default_stereo();
    double pts[3 * 60];
    int n = 0;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 5; j++)
            for (int k = 0; k < 2; k++) {
                pts[3 * n] = -150 + 60 * i;
                pts[3 * n + 1] = -110 + 55 * j;
                pts[3 * n + 2] = 140 + 150 * k;
                n++;
            }
    double max_err = 0;
    for (int side = 0; side < 2; side++)
        for (int dist = 0; dist < 2; dist++) {
            double cv_uv[2 * 60];
            assert_int_equal(hx_camsim_cv_project(&rig.cam[side], dist, pts, (size_t)n, cv_uv),
                             HX_OK);
            for (int i = 0; i < n; i++) {
                double uv[2], mine[2];
                assert_int_equal(hx_render_project(&rig.cam[side], dist, &pts[3 * i], uv), HX_OK);
                my_project(&rig.cam[side], dist, &pts[3 * i], mine, NULL);
                for (int k = 0; k < 2; k++) {
                    hx_assert_near(uv[k], cv_uv[2 * i + k], 1e-6);
                    hx_assert_near(mine[k], cv_uv[2 * i + k], 1e-6);
                    max_err = fmax(max_err, fabs(uv[k] - cv_uv[2 * i + k]));
                }
                /* undistortion inverts the distortion */
                double xy[2], back[2];
                assert_int_equal(hx_render_undistort(&rig.cam[side], uv, xy), HX_OK);
                const hx_render_camera *c = &rig.cam[side];
                if (dist) {
                    const double r2 = xy[0] * xy[0] + xy[1] * xy[1];
                    const double rad = 1 + c->dist[0] * r2 + c->dist[1] * r2 * r2 +
                                       c->dist[4] * r2 * r2 * r2;
                    back[0] = xy[0] * rad + 2 * c->dist[2] * xy[0] * xy[1] +
                              c->dist[3] * (r2 + 2 * xy[0] * xy[0]);
                    back[1] = xy[1] * rad + c->dist[2] * (r2 + 2 * xy[1] * xy[1]) +
                              2 * c->dist[3] * xy[0] * xy[1];
                    hx_assert_near(c->fx_px * back[0] + c->cx_px, uv[0], 1e-7);
                    hx_assert_near(c->fy_px * back[1] + c->cy_px, uv[1], 1e-7);
                }
            }
        }
    print_message("projection: max |hx_render_project - cv::projectPoints| = %.2e px\n", max_err);
}

/* The default rig as described in render.h, worked by hand. */
static void default_rig_geometry(void **state)
{
    (void)state;
    const hx_render_stereo rig = hx_render_default_stereo();
    const double a = 2.0 * PI / 180.0;
    for (int s = 0; s < 2; s++) {
        const hx_render_camera *c = &rig.cam[s];
        assert_int_equal(c->width_px, 640);
        assert_int_equal(c->height_px, 480);
        /* optical axis: down, leaning 2° towards the other camera */
        const double sign = s == HX_RENDER_LEFT ? 1 : -1;
        hx_assert_near(c->R_o_cam[2], sign * sin(a), 1e-12);
        hx_assert_near(c->R_o_cam[8], -cos(a), 1e-12);
        /* image x along +X_O, image y along -Y_O */
        hx_assert_near(c->R_o_cam[0], cos(a), 1e-12);
        hx_assert_near(c->R_o_cam[4], -1, 1e-12);
        hx_assert_near(c->t_o_cam_mm[0], sign * -60, 1e-12);
        hx_assert_near(c->t_o_cam_mm[2], 700, 1e-12);
    }
    /* the base centre appears in the left image right of centre, in the
     * right image left of it, at the same row */
    const double o[3] = {0, 0, 0};
    double ul[2], ur[2];
    my_project(&rig.cam[0], 0, o, ul, NULL);
    my_project(&rig.cam[1], 0, o, ur, NULL);
    /* u = cx + f tan(atan(60/700) - 2°) */
    hx_assert_near(ul[0], 319.5 + 700 * tan(atan(60.0 / 700) - a), 1e-9);
    hx_assert_near(ur[0], 319.5 - 700 * tan(atan(60.0 / 700) - a), 1e-9);
    hx_assert_near(ul[1], 239.5, 1e-9);
}

/* The rendered discs' colour centroids against the projection of the marker
 * centres and against the area centroid of the projected discs. */
static void disc_centroids_near_projection(void **state)
{
    (void)state;
    const hx_render_config cfg = hx_render_default_config();
    const hx_render_stereo rig = hx_render_default_stereo();
    const hx_marker_layout lay = hx_marker_default_layout();
    hx_render *r;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    uint8_t *img[2] = {img_alloc(r), img_alloc(r)};
    double max_centre = 0, max_area = 0, max_bias = 0, sum_centre = 0;
    int count = 0;
    for (size_t p = 0; p < N_POSES; p++) {
        hx_render_truth truth;
        assert_int_equal(hx_render_pair(r, &test_poses[p], p, img[0], img[1], &truth), HX_OK);
        for (int s = 0; s < 2; s++)
            for (int m = 0; m < HX_MARKER_COUNT; m++) {
                const hx_render_camera *c = &rig.cam[s];
                double po[3], uv[2], depth;
                plate_to_o(&test_poses[p], lay.p_plate_mm[m].x, lay.p_plate_mm[m].y, 0, po);
                my_project(c, 1, po, uv, &depth);
                /* the truth the renderer reports is the projection */
                hx_assert_near(truth.view[s].centre_px[m][0], uv[0], 1e-4);
                hx_assert_near(truth.view[s].centre_px[m][1], uv[1], 1e-4);
                assert_true(truth.view[s].visible[m]);
                const double rpx = c->fx_px * 0.5 * cfg.marker_diameter_mm / depth;
                double got[2], area[2];
                assert_int_equal(colour_centroid(img[s], c->width_px, c->height_px, m, uv[0],
                                                 uv[1], 1.6 * rpx + 2, got),
                                 0);
                disc_area_centroid(c, 1, &test_poses[p], lay.p_plate_mm[m].x,
                                   lay.p_plate_mm[m].y, 0.5 * cfg.marker_diameter_mm, area);
                const double e_centre = hypot(got[0] - uv[0], got[1] - uv[1]);
                const double e_area = hypot(got[0] - area[0], got[1] - area[1]);
                const double bias = hypot(area[0] - uv[0], area[1] - uv[1]);
                max_centre = fmax(max_centre, e_centre);
                max_area = fmax(max_area, e_area);
                max_bias = fmax(max_bias, bias);
                sum_centre += e_centre;
                count++;
                if (e_centre > 0.2 || e_area > 0.08)
                    fail_msg("pose %zu cam %d marker %d: centroid (%.3f, %.3f), centre "
                             "(%.3f, %.3f), area centroid (%.3f, %.3f)",
                             p, s, m, got[0], got[1], uv[0], uv[1], area[0], area[1]);
            }
    }
    print_message("discs: |centroid - projected centre| max %.3f mean %.3f px; "
                  "|centroid - area centroid| max %.3f px; perspective bias max %.3f px\n",
                  max_centre, sum_centre / count, max_area, max_bias);
    hx_render_destroy(r);
    free(img[0]);
    free(img[1]);
}

/* Distortion on vs off moves each disc by what the lens model predicts. */
static void distortion_moves_points_as_modelled(void **state)
{
    (void)state;
    hx_render_config cfg = hx_render_default_config();
    hx_render_stereo rig = hx_render_default_stereo();
    /* stronger than the default lens, so the shift is several pixels */
    for (int s = 0; s < 2; s++) {
        rig.cam[s].dist[0] = -0.25;
        rig.cam[s].dist[1] = 0.12;
        rig.cam[s].dist[2] = 0.002;
        rig.cam[s].dist[3] = -0.0015;
    }
    const hx_marker_layout lay = hx_marker_default_layout();
    hx_render *on, *off;
    assert_int_equal(hx_render_create(&cfg, &rig, &on), HX_OK);
    cfg.distortion = 0;
    assert_int_equal(hx_render_create(&cfg, &rig, &off), HX_OK);
    uint8_t *a = img_alloc(on), *b = img_alloc(on);
    const hx_pose pose = {-45, 30, 250, 0.4f, 0.2f, -0.15f};
    double max_err = 0, max_shift = 0;
    for (int s = 0; s < 2; s++) {
        assert_int_equal(hx_render_pair(on, &pose, 3, s == 0 ? a : NULL, s == 1 ? a : NULL, NULL),
                         HX_OK);
        assert_int_equal(hx_render_pair(off, &pose, 3, s == 0 ? b : NULL, s == 1 ? b : NULL, NULL),
                         HX_OK);
        const hx_render_camera *c = &rig.cam[s];
        for (int m = 0; m < HX_MARKER_COUNT; m++) {
            double po[3], u_on[2], u_off[2], depth, g_on[2], g_off[2], ar_on[2], ar_off[2];
            plate_to_o(&pose, lay.p_plate_mm[m].x, lay.p_plate_mm[m].y, 0, po);
            my_project(c, 1, po, u_on, &depth);
            my_project(c, 0, po, u_off, NULL);
            const double win = 1.6 * c->fx_px * 6.0 / depth + 2;
            assert_int_equal(colour_centroid(a, c->width_px, c->height_px, m, u_on[0], u_on[1],
                                             win, g_on), 0);
            assert_int_equal(colour_centroid(b, c->width_px, c->height_px, m, u_off[0],
                                             u_off[1], win, g_off), 0);
            disc_area_centroid(c, 1, &pose, lay.p_plate_mm[m].x, lay.p_plate_mm[m].y, 6, ar_on);
            disc_area_centroid(c, 0, &pose, lay.p_plate_mm[m].x, lay.p_plate_mm[m].y, 6, ar_off);
            for (int k = 0; k < 2; k++) {
                const double measured = g_on[k] - g_off[k];
                const double predicted = ar_on[k] - ar_off[k];
                max_err = fmax(max_err, fabs(measured - predicted));
                hx_assert_near(measured, predicted, 0.1);
            }
            max_shift = fmax(max_shift, hypot(u_on[0] - u_off[0], u_on[1] - u_off[1]));
        }
    }
    assert_true(max_shift > 3.0); /* the test would be empty otherwise */
    print_message("distortion: shifts up to %.2f px reproduced within %.3f px\n", max_shift,
                  max_err);
    hx_render_destroy(on);
    hx_render_destroy(off);
    free(a);
    free(b);
}

static double det3(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* angle of A Bᵀ */
static double rot_angle_between(const double A[9], const double B[9])
{
    double tr = 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            tr += A[3 * i + k] * B[3 * i + k];
    double c = 0.5 * (tr - 1);
    c = c > 1 ? 1 : (c < -1 ? -1 : c);
    return acos(c);
}

static void calibration_offsets_as_configured(void **state)
{
    (void)state;
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_camsim_calib t, c;
    assert_int_equal(hx_camsim_true_calib(&rig, &t), HX_OK);
    /* by hand: R = Ry(-2°)ᵀ Ry(2°) = Ry(4°) in the camera frame,
     * T = Ry(2°) (-120, 0, 0) = (-120 cos 2°, 0, 120 sin 2°) */
    const double a = 2.0 * PI / 180.0;
    const double R_hand[9] = {cos(2 * a), 0, sin(2 * a), 0, 1, 0, -sin(2 * a), 0, cos(2 * a)};
    for (int i = 0; i < 9; i++)
        hx_assert_near(t.R[i], R_hand[i], 1e-12);
    hx_assert_near(t.T[0], -120 * cos(a), 1e-9);
    hx_assert_near(t.T[1], 0, 1e-9);
    hx_assert_near(t.T[2], 120 * sin(a), 1e-9);
    hx_assert_near(t.K[0][0], 700, 0);
    hx_assert_near(t.K[1][2], 319.5, 0);
    /* rectified with zero disparity: same cx, baseline -P2[0][3] / P2[0][0] */
    hx_assert_near(t.P[0][2], t.P[1][2], 1e-9);
    hx_assert_near(-t.P[1][3] / t.P[1][0], 120, 1e-6);
    hx_assert_near(det3(t.Rr[0]), 1, 1e-9);
    /* x_rᵀ F x_l = 0 for a point seen by both (undistorted pixels) */
    {
        const double p[3] = {12, -30, 230};
        double ul[2], ur[2];
        my_project(&rig.cam[0], 0, p, ul, NULL);
        my_project(&rig.cam[1], 0, p, ur, NULL);
        const double xl[3] = {ul[0], ul[1], 1}, xr[3] = {ur[0], ur[1], 1};
        double e = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                e += xr[i] * t.F[3 * i + j] * xl[j];
        hx_assert_near(e, 0, 1e-9);
    }

    hx_camsim_error_config ec = hx_camsim_default_error_config();
    ec.baseline_mm = 0.8;
    ec.focal_px = 4.0;
    ec.principal_px = 2.5;
    ec.rotation_rad = 2e-3;
    ec.seed = 11;
    hx_camsim_error ap;
    assert_int_equal(hx_camsim_calibrated(&rig, &ec, &c, &ap), HX_OK);
    const double bt = sqrt(t.T[0] * t.T[0] + t.T[1] * t.T[1] + t.T[2] * t.T[2]);
    const double bc = sqrt(c.T[0] * c.T[0] + c.T[1] * c.T[1] + c.T[2] * c.T[2]);
    hx_assert_near(fabs(bc - bt), 0.8, 1e-9);
    hx_assert_near(bc - bt, ap.baseline_mm, 1e-9);
    /* T keeps its direction */
    for (int i = 0; i < 3; i++)
        hx_assert_near(c.T[i] / bc, t.T[i] / bt, 1e-12);
    for (int s = 0; s < 2; s++) {
        hx_assert_near(fabs(c.K[s][0] - t.K[s][0]), 4.0, 1e-9);
        hx_assert_near(fabs(c.K[s][4] - t.K[s][4]), 4.0, 1e-9);
        hx_assert_near(hypot(c.K[s][2] - t.K[s][2], c.K[s][5] - t.K[s][5]), 2.5, 1e-9);
        hx_assert_near(c.K[s][0] - t.K[s][0], ap.fx_px[s], 1e-9);
        hx_assert_near(c.K[s][5] - t.K[s][5], ap.cy_px[s], 1e-9);
        for (int k = 0; k < 5; k++)
            hx_assert_near(c.D[s][k], t.D[s][k], 0);
    }
    hx_assert_near(rot_angle_between(c.R, t.R), 2e-3, 1e-9);
    hx_assert_near(-c.P[1][3] / c.P[1][0], bc, 1e-6);
    /* seeded: the same seed gives the same set, another seed another */
    hx_camsim_calib c2;
    assert_int_equal(hx_camsim_calibrated(&rig, &ec, &c2, NULL), HX_OK);
    assert_int_equal(memcmp(&c, &c2, sizeof c), 0);
    ec.seed = 12;
    assert_int_equal(hx_camsim_calibrated(&rig, &ec, &c2, NULL), HX_OK);
    assert_int_not_equal(memcmp(c.K, c2.K, sizeof c.K), 0);

}

/* A board whose centre sits at (cx, cy, cz) in {O}, tilted. */
static hx_pose board_pose(const hx_render_board *b, double cx, double cy, double cz, double yaw,
                          double pitch, double roll)
{
    double R[3][3];
    rot_zyx(yaw, pitch, roll, R);
    const double mx = 0.5 * (b->cols - 1) * b->square_mm, my = 0.5 * (b->rows - 1) * b->square_mm;
    hx_pose p;
    p.x_mm = (float)(cx - R[0][0] * mx - R[0][1] * my);
    p.y_mm = (float)(cy - R[1][0] * mx - R[1][1] * my);
    p.z_mm = (float)(cz - R[2][0] * mx - R[2][1] * my);
    p.alpha_rad = (float)yaw;
    p.beta_rad = (float)pitch;
    p.gamma_rad = (float)roll;
    return p;
}

static void checkerboard_found_at_projection(void **state)
{
    (void)state;
    const hx_render_config cfg = hx_render_default_config();
    const hx_render_stereo rig = hx_render_default_stereo();
    const hx_render_board b = hx_render_default_board();
    hx_render *r;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    uint8_t *img[2] = {img_alloc(r), img_alloc(r)};
    const double views[][6] = {
        {0, 0, 200, 0, 0, 0},
        {5, -10, 220, 0.2, 0.25, -0.1},
        {-5, 10, 180, -0.15, -0.2, 0.25},
        {0, 5, 150, 0.05, 0.1, 0.3},
    };
    const int nc = b.cols * b.rows;
    double *truth = malloc(sizeof(double) * 2 * 2 * nc);
    double *found = malloc(sizeof(double) * 2 * nc);
    double max_err = 0, sum2 = 0;
    int count = 0;
    for (size_t v = 0; v < sizeof views / sizeof views[0]; v++) {
        const hx_pose p = board_pose(&b, views[v][0], views[v][1], views[v][2], views[v][3],
                                     views[v][4], views[v][5]);
        int vis[2];
        assert_int_equal(hx_render_board_pair(r, &b, &p, v, img[0], img[1], truth, vis), HX_OK);
        for (int s = 0; s < 2; s++) {
            assert_true(vis[s]);
            if (hx_camsim_cv_find_chessboard(img[s], 640, 480, b.cols, b.rows, found) != HX_OK)
                fail_msg("view %zu camera %d: board not found", v, s);
            for (int k = 0; k < nc; k++) {
                /* OpenCV may start at either end: match the nearest
                 * corner projected here */
                double best = 1e9;
                for (int j = 0; j < b.rows; j++)
                    for (int i = 0; i < b.cols; i++) {
                        double po[3], uv[2];
                        const double pr[3] = {i * b.square_mm, j * b.square_mm, 0};
                        plate_to_o(&p, pr[0], pr[1], pr[2], po);
                        my_project(&rig.cam[s], 1, po, uv, NULL);
                        const double *tr = &truth[2 * ((size_t)s * nc + j * b.cols + i)];
                        hx_assert_near(tr[0], uv[0], 1e-4);
                        best = fmin(best, hypot(found[2 * k] - uv[0], found[2 * k + 1] - uv[1]));
                    }
                max_err = fmax(max_err, best);
                sum2 += best * best;
                count++;
                if (best > 0.3)
                    fail_msg("view %zu camera %d corner %d: %.3f px off", v, s, k, best);
            }
        }
    }
    print_message("checkerboard: corners max %.3f px, rms %.3f px off their projections\n",
                  max_err, sqrt(sum2 / count));
    hx_render_destroy(r);
    free(truth);
    free(found);
    free(img[0]);
    free(img[1]);
}

static void apriltags_detected_with_ids_and_corners(void **state)
{
    (void)state;
    hx_render_config cfg = hx_render_default_config();
    cfg.style = HX_RENDER_APRILTAGS;
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_render *r;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    uint8_t *img = img_alloc(r);
    const int W = 640, H = 480;
    /* libapriltag exports no image constructor: wrap a buffer of our own */
    uint8_t *grey_buf = malloc((size_t)W * H);
    assert_non_null(grey_buf);
    image_u8_t grey_img = {.width = W, .height = H, .stride = W, .buf = grey_buf};
    image_u8_t *grey = &grey_img;
    apriltag_family_t *tf = tag36h11_create();
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, tf);
    td->quad_decimate = 1.0f;
    td->nthreads = 1;
    double max_corner = 0, max_centre = 0;
    for (size_t p = 0; p < 3; p++) {
        hx_render_truth truth;
        for (int s = 0; s < 2; s++) {
            assert_int_equal(hx_render_pair(r, &test_poses[p], p, s == 0 ? img : NULL,
                                            s == 1 ? img : NULL, &truth),
                             HX_OK);
            for (int j = 0; j < H; j++)
                for (int i = 0; i < W; i++) {
                    const uint8_t *px = img + 3 * ((size_t)j * W + i);
                    grey->buf[j * grey->stride + i] =
                        (uint8_t)((29 * px[0] + 150 * px[1] + 77 * px[2] + 128) >> 8);
                }
            zarray_t *dets = apriltag_detector_detect(td, grey);
            int seen[HX_MARKER_COUNT] = {0};
            for (int k = 0; k < zarray_size(dets); k++) {
                apriltag_detection_t *d;
                zarray_get(dets, k, &d);
                assert_true(d->id >= 0 && d->id < HX_MARKER_COUNT);
                assert_int_equal(d->hamming, 0); /* every bit drawn right */
                seen[d->id]++;
                const hx_render_view_truth *v = &truth.view[s];
                for (int c = 0; c < 4; c++) {
                    /* libapriltag puts pixel centres at +0.5, OpenCV at 0 */
                    const double e = hypot(d->p[c][0] - 0.5 - v->tag_corner_px[d->id][c][0],
                                           d->p[c][1] - 0.5 - v->tag_corner_px[d->id][c][1]);
                    max_corner = fmax(max_corner, e);
                    if (e > 0.4)
                        fail_msg("pose %zu cam %d tag %d corner %d: %.3f px off", p, s, d->id,
                                 c, e);
                }
                max_centre = fmax(max_centre, hypot(d->c[0] - 0.5 - v->centre_px[d->id][0],
                                                    d->c[1] - 0.5 - v->centre_px[d->id][1]));
            }
            apriltag_detections_destroy(dets);
            for (int m = 0; m < HX_MARKER_COUNT; m++)
                if (seen[m] != 1)
                    fail_msg("pose %zu cam %d: tag %d seen %d times", p, s, m, seen[m]);
        }
    }
    print_message("apriltags: corners within %.3f px, centres within %.3f px of the truth\n",
                  max_corner, max_centre);
    apriltag_detector_destroy(td);
    tag36h11_destroy(tf);
    free(grey_buf);
    hx_render_destroy(r);
    free(img);
}

/* The sensor noise: with the lighting jitter off, two frames of one pose
 * differ by the noise alone, d = n1 - n2 + (q1 - q2) with n ~ N(0, s^2) per
 * pixel and channel and q the rounding to 8 bits, uniform on (-1/2, 1/2)
 * for s >> 1.  So d has mean 0, variance 2 s^2 + 1/6, the normal's
 * kurtosis 3 and tail P(|d| > 3 sd) = 0.0027 (to 1e-5 here), and no
 * correlation between neighbouring pixels, rows (each row has its own
 * stream), channels or the two cameras. */
static void sensor_noise_is_white_gaussian(void **state)
{
    (void)state;
    hx_render_config cfg = hx_render_default_config();
    cfg.gain_jitter = 0;
    cfg.offset_jitter_dn = 0;
    cfg.gradient = 0;
    cfg.noise_sigma_dn = 6.0;
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_render *r;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    const int W = 640, H = 480;
    uint8_t *a[2] = {img_alloc(r), img_alloc(r)}, *b[2] = {img_alloc(r), img_alloc(r)};
    assert_int_equal(hx_render_pair(r, &test_poses[1], 11, a[0], a[1], NULL), HX_OK);
    assert_int_equal(hx_render_pair(r, &test_poses[1], 12, b[0], b[1], NULL), HX_OK);
    hx_render_destroy(r);
    /* d at (side, row, byte of the row), NAN where either frame clipped */
    float *d = malloc(sizeof(float) * 2 * H * 3 * W);
    assert_non_null(d);
    double s1 = 0, s2 = 0, s4 = 0;
    long n = 0;
    for (int side = 0; side < 2; side++)
        for (size_t k = 0; k < (size_t)H * W * 3; k++) {
            const int x = a[side][k], y = b[side][k];
            float *dk = &d[(size_t)side * H * W * 3 + k];
            *dk = (x == 0 || x == 255 || y == 0 || y == 255) ? NAN : (float)(x - y);
            if (isnan(*dk))
                continue;
            s1 += *dk;
            s2 += (double)*dk * *dk;
            n++;
        }
    assert_true(n > 2 * H * W * 3 * 99L / 100); /* hardly anything clipped */
    const double mean = s1 / n, var = s2 / n - mean * mean, sd = sqrt(var);
    long tail = 0;
    for (long k = 0; k < 2L * H * W * 3; k++)
        if (!isnan(d[k])) {
            const double z = d[k] - mean;
            s4 += z * z * z * z;
            tail += fabs(z) > 3 * sd;
        }
    const double kurt = s4 / n / (var * var), p_tail = (double)tail / n;
    /* correlation of d with d shifted by offs[c] values */
    double corr[4];
    /* the next pixel, channel, row; the other camera */
    const size_t offs[4] = {3, 1, (size_t)3 * W, (size_t)H * W * 3};
    for (int c = 0; c < 4; c++) {
        double sxy = 0;
        long m = 0;
        for (size_t k = 0; k + offs[c] < (size_t)2 * H * W * 3; k++)
            if (!isnan(d[k]) && !isnan(d[k + offs[c]])) {
                sxy += (d[k] - mean) * (d[k + offs[c]] - mean);
                m++;
            }
        corr[c] = sxy / m / var;
    }
    print_message("noise: d mean %.4f, var %.3f (%.3f), kurtosis %.4f, P(|d| > 3 sd) %.5f; "
                  "correlations pixel %.4f channel %.4f row %.4f camera %.4f\n",
                  mean, var, 2 * 36.0 + 1.0 / 6, kurt, p_tail, corr[0], corr[1], corr[2], corr[3]);
    /* standard errors: mean 0.006, var 0.08, kurtosis 0.004, tail 4e-5, corr 0.001 */
    hx_assert_near(mean, 0, 0.03);
    hx_assert_near(var, 2 * 36.0 + 1.0 / 6, 0.5);
    hx_assert_near(kurt, 3, 0.02);
    hx_assert_near(p_tail, 0.0027, 0.0003);
    for (int c = 0; c < 4; c++)
        hx_assert_near(corr[c], 0, 0.006);
    free(d);
    for (int k = 0; k < 2; k++) {
        free(a[k]);
        free(b[k]);
    }
}

static void bad_arguments_rejected(void **state)
{
    (void)state;
    hx_render_config cfg = hx_render_default_config();
    hx_render_stereo rig = hx_render_default_stereo();
    hx_render *r = NULL;
    assert_int_equal(hx_render_create(NULL, &rig, &r), HX_EINVAL);
    cfg.supersample = 0;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_EINVAL);
    cfg = hx_render_default_config();
    rig.cam[1].fx_px = NAN;
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_ENONFINITE);
    rig = hx_render_default_stereo();
    assert_int_equal(hx_render_create(&cfg, &rig, &r), HX_OK);
    hx_pose p = test_poses[0];
    p.beta_rad = INFINITY;
    assert_int_equal(hx_render_pair(r, &p, 0, NULL, NULL, NULL), HX_ENONFINITE);
    /* a point behind the camera */
    const double up[3] = {0, 0, 900};
    double uv[2];
    assert_int_equal(hx_render_project(&rig.cam[0], 1, up, uv), HX_EDEGENERATE);
    hx_render_destroy(r);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(same_seed_same_images),
    cmocka_unit_test(one_view_or_both_same_bytes),
    cmocka_unit_test(projection_matches_opencv),
    cmocka_unit_test(default_rig_geometry),
    cmocka_unit_test(disc_centroids_near_projection),
    cmocka_unit_test(distortion_moves_points_as_modelled),
    cmocka_unit_test(calibration_offsets_as_configured),
    cmocka_unit_test(checkerboard_found_at_projection),
    cmocka_unit_test(apriltags_detected_with_ids_and_corners),
    cmocka_unit_test(sensor_noise_is_white_gaussian),
    cmocka_unit_test(bad_arguments_rejected),
};

HX_TEST_MAIN("sim_render", tests)
