/* Pose from markers on constructed rotations.  Rotations are built here in
 * double precision from elementary matrices, independently of lib/. */
#include "hx_test.h"

#include "hexavis/pose.h"
#include "hexavis/prng.h"
#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <string.h>

typedef struct { double m[3][3]; } dmat;

static dmat dmul(dmat a, dmat b)
{
    dmat r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
    return r;
}

/* Elementary rotation about axis 0 (x), 1 (y) or 2 (z). */
static dmat drot(int axis, double a)
{
    dmat r;
    memset(&r, 0, sizeof r);
    int i = (axis + 1) % 3, j = (axis + 2) % 3;
    r.m[axis][axis] = 1.0;
    r.m[i][i] = cos(a);
    r.m[j][j] = cos(a);
    r.m[j][i] = sin(a);
    r.m[i][j] = -sin(a);
    return r;
}

static dmat zyx(double a, double b, double g)
{
    return dmul(dmul(drot(2, a), drot(1, b)), drot(0, g));
}

static hx_vec3 dapply(dmat R, hx_vec3 t, hx_vec3 p)
{
    return hx_vec3_make((float)(R.m[0][0] * p.x + R.m[0][1] * p.y + R.m[0][2] * p.z + t.x),
                        (float)(R.m[1][0] * p.x + R.m[1][1] * p.y + R.m[1][2] * p.z + t.y),
                        (float)(R.m[2][0] * p.x + R.m[2][1] * p.y + R.m[2][2] * p.z + t.z));
}

static hx_marker_set place(const hx_marker_layout *l, dmat R, hx_vec3 t)
{
    hx_marker_set s;
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        s.p_mm[i] = dapply(R, t, l->p_plate_mm[i]);
    return s;
}

static void level_plate(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    hx_marker_set s = place(&cfg.layout, zyx(0, 0, 0), hx_vec3_make(5, -7, 300));
    hx_pose_result r;
    assert_int_equal(hx_pose_from_markers(&cfg, &s, &r), HX_OK);
    hx_assert_near(r.pose.x_mm, 5.0, 1e-4);
    hx_assert_near(r.pose.y_mm, -7.0, 1e-4);
    hx_assert_near(r.pose.z_mm, 300.0, 1e-4);
    hx_assert_near(r.pose.alpha_rad, 0.0, 1e-6);
    hx_assert_near(r.pose.beta_rad, 0.0, 1e-6);
    hx_assert_near(r.pose.gamma_rad, 0.0, 1e-6);
    hx_assert_near(r.quat_wxyz[0], 1.0, 1e-6);
}

static void constructed_rotations(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    hx_prng rng;
    hx_prng_seed(&rng, 3);
    for (int k = 0; k < 500; k++) {
        double a = hx_prng_range(&rng, -3.1f, 3.1f);
        double b = hx_prng_range(&rng, -0.5f, 0.5f);
        double g = hx_prng_range(&rng, -0.5f, 0.5f);
        hx_vec3 t = hx_vec3_make(hx_prng_range(&rng, -100, 100),
                                 hx_prng_range(&rng, -100, 100),
                                 hx_prng_range(&rng, 200, 500));
        dmat R = zyx(a, b, g);
        hx_marker_set s = place(&cfg.layout, R, t);
        hx_pose_result r;
        assert_int_equal(hx_pose_from_markers(&cfg, &s, &r), HX_OK);
        /* float marker coordinates of ~500 mm carry ~3e-5 mm of rounding
         * over a 40 mm lever: ~1e-6 rad; allow 2e-5. */
        hx_assert_near(r.pose.alpha_rad, a, 2e-5);
        hx_assert_near(r.pose.beta_rad, b, 2e-5);
        hx_assert_near(r.pose.gamma_rad, g, 2e-5);
        hx_assert_near(r.pose.x_mm, t.x, 1e-3);
        hx_assert_near(r.pose.z_mm, t.z, 1e-3);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                hx_assert_near(r.R.m[i][j], R.m[i][j], 2e-5);
    }
}

/* Section 5 literally: α from the blue->red line projected on OXY; β, γ
 * from the normal of Π after turning it back by -α about z. */
static void matches_paper_geometric_definitions(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    dmat R = zyx(0.7, -0.21, 0.13);
    hx_marker_set s = place(&cfg.layout, R, hx_vec3_make(30, 40, 420));
    const hx_vec3 *p = s.p_mm;
    double dx = p[HX_MARKER_RED].x - p[HX_MARKER_BLUE].x;
    double dy = p[HX_MARKER_RED].y - p[HX_MARKER_BLUE].y;
    double alpha = atan2(dy, dx);
    double u[3] = {p[2].x - p[1].x, p[2].y - p[1].y, p[2].z - p[1].z};
    double v[3] = {p[3].x - p[1].x, p[3].y - p[1].y, p[3].z - p[1].z};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                   u[0] * v[1] - u[1] * v[0]};
    double nx = cos(alpha) * n[0] + sin(alpha) * n[1];
    double ny = -sin(alpha) * n[0] + cos(alpha) * n[1];
    double beta = atan2(nx, n[2]);
    double gamma = atan2(-ny, sqrt(nx * nx + n[2] * n[2]));
    hx_pose_result r;
    assert_int_equal(hx_pose_from_markers(&cfg, &s, &r), HX_OK);
    hx_assert_near(r.pose.alpha_rad, alpha, 2e-5);
    hx_assert_near(r.pose.beta_rad, beta, 2e-5);
    hx_assert_near(r.pose.gamma_rad, gamma, 2e-5);
    hx_assert_near(alpha, 0.7, 2e-5);
    hx_assert_near(beta, -0.21, 2e-5);
    hx_assert_near(gamma, 0.13, 2e-5);
}

static void camera_to_robot_transform(void **state)
{
    (void)state;
    /* Camera 900 mm above the base, looking down: camera x = robot x,
     * camera y = -robot y, camera z = -robot z. */
    hx_pose_config cfg = hx_pose_default_config();
    cfg.robot_from_cam.R = hx_rot_from_zyx(0.0f, 0.0f, 3.14159265f);
    cfg.robot_from_cam.t = hx_vec3_make(0, 0, 900);
    dmat R = zyx(-0.4, 0.05, 0.1);
    hx_vec3 t = hx_vec3_make(12, -30, 350);
    hx_marker_set robot = place(&cfg.layout, R, t), cam;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_vec3 q = robot.p_mm[i];
        cam.p_mm[i] = hx_vec3_make(q.x, -q.y, 900.0f - q.z);
    }
    hx_pose_result r;
    assert_int_equal(hx_pose_from_markers(&cfg, &cam, &r), HX_OK);
    hx_assert_near(r.pose.x_mm, 12.0, 2e-3);
    hx_assert_near(r.pose.y_mm, -30.0, 2e-3);
    hx_assert_near(r.pose.z_mm, 350.0, 2e-3);
    hx_assert_near(r.pose.alpha_rad, -0.4, 3e-5);
    hx_assert_near(r.pose.beta_rad, 0.05, 3e-5);
    hx_assert_near(r.pose.gamma_rad, 0.1, 3e-5);
}

static void quaternion_matches_rotation(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    /* Include a half-turn, where the trace is negative and another branch
     * of the conversion runs. */
    const double angles[][3] = {{0.3, 0.2, -0.1}, {3.0, 0.1, 0.2}, {-2.5, -0.4, 0.45}};
    for (int k = 0; k < 3; k++) {
        dmat R = zyx(angles[k][0], angles[k][1], angles[k][2]);
        hx_marker_set s = place(&cfg.layout, R, hx_vec3_make(0, 0, 400));
        hx_pose_result r;
        assert_int_equal(hx_pose_from_markers(&cfg, &s, &r), HX_OK);
        double w = r.quat_wxyz[0], x = r.quat_wxyz[1], y = r.quat_wxyz[2], z = r.quat_wxyz[3];
        assert_true(w >= 0.0);
        hx_assert_near(w * w + x * x + y * y + z * z, 1.0, 1e-6);
        /* The textbook quaternion -> matrix formula. */
        double Q[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                hx_assert_near(Q[i][j], R.m[i][j], 5e-5);
    }
}

/* R = cos θ I + sin θ [n]x + (1 - cos θ) n nᵀ (Rodrigues), in double. */
static hx_mat3 axis_angle(const double n[3], double th)
{
    const double c = cos(th), s = sin(th);
    const double cross[3][3] = {{0, -n[2], n[1]}, {n[2], 0, -n[0]}, {-n[1], n[0], 0}};
    hx_mat3 R;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R.m[i][j] = (float)((i == j ? c : 0.0) + s * cross[i][j] + (1.0 - c) * n[i] * n[j]);
    return R;
}

/* The quaternion of θ about the unit axis n is (cos θ/2, sin θ/2 n), by
 * definition.  The cases pick each of the four divisors of the conversion:
 * the trace for small angles; for 120° (trace 0) the largest diagonal
 * entry cos θ + n_i² (1 - cos θ) = -1/2 + 3/2 n_i², i.e. the axis component
 * largest in magnitude, here ±6/7 along x, y or z in turn (negative, the
 * divisor's sign makes w negative until the result is flipped to w >= 0);
 * the same near a half turn (179°); and the half turns about x, y and z
 * themselves, diag(1, -1, -1) and its permutations.  The axes (6, 2, 3)/7
 * and the like are unit exactly, and their off-diagonal sums m_ij + m_ji =
 * 2 n_i n_j (1 - cos θ) differ from the differences m_ij - m_ji =
 * ±2 n_k sin θ, so a sum taken for a difference shows. */
static void quaternion_every_branch(void **state)
{
    (void)state;
    const double pi = 3.14159265358979323846;
    const struct {
        double n[3], th;
    } cases[] = {
        {{2.0 / 7, 3.0 / 7, 6.0 / 7}, pi / 3},
        {{6.0 / 7, 2.0 / 7, 3.0 / 7}, 2 * pi / 3},
        {{2.0 / 7, 6.0 / 7, 3.0 / 7}, 2 * pi / 3},
        {{2.0 / 7, 3.0 / 7, 6.0 / 7}, 2 * pi / 3},
        {{-6.0 / 7, 2.0 / 7, 3.0 / 7}, 2 * pi / 3},
        {{2.0 / 7, -6.0 / 7, 3.0 / 7}, 2 * pi / 3},
        {{3.0 / 7, 2.0 / 7, -6.0 / 7}, 2 * pi / 3},
        {{6.0 / 7, -3.0 / 7, 2.0 / 7}, 179.0 * pi / 180},
        {{-3.0 / 7, 6.0 / 7, 2.0 / 7}, 179.0 * pi / 180},
        {{2.0 / 7, -3.0 / 7, 6.0 / 7}, 179.0 * pi / 180},
        {{1, 0, 0}, pi},
        {{0, 1, 0}, pi},
        {{0, 0, 1}, pi},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const double *n = cases[k].n, th = cases[k].th;
        double want[4] = {cos(th / 2), sin(th / 2) * n[0], sin(th / 2) * n[1], sin(th / 2) * n[2]};
        hx_mat3 R = axis_angle(n, th);
        float q[4];
        hx_rot_to_quat(&R, q);
        assert_true(q[0] >= 0.0f);
        /* At a half turn w = 0 and q, -q both have w >= 0. */
        double dot = 0.0;
        for (int i = 0; i < 4; i++)
            dot += q[i] * want[i];
        double sign = fabs(want[0]) < 1e-12 && dot < 0.0 ? -1.0 : 1.0;
        for (int i = 0; i < 4; i++)
            hx_assert_near(q[i], sign * want[i], 1e-6);
    }
}

/* At β = ±π/2 only one combination of α and γ is defined; the header sets
 * γ = 0.  By hand, with cos β = 0: Rz(α) Ry(π/2) Rx(γ) has m01 = sin(γ - α)
 * and m11 = cos(γ - α), so it is Rz(α - γ) Ry(π/2); Ry(-π/2) gives
 * m01 = -sin(α + γ), m11 = cos(α + γ): Rz(α + γ) Ry(-π/2).  A step
 * (1e-4 rad) off the lock the three angles are still all determined, and
 * float keeps them to ~1e-7 there (cos β = 1e-4 is stored to 24 bits). */
static void euler_at_and_near_gimbal_lock(void **state)
{
    (void)state;
    const double half_pi = 1.57079632679489662;
    const double a = 0.7, g = 0.3;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        dmat D = zyx(a, sgn * half_pi, g);
        hx_mat3 R;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                R.m[i][j] = (float)D.m[i][j];
        float a2, b2, g2;
        hx_rot_to_zyx(&R, &a2, &b2, &g2);
        hx_assert_near(b2, sgn * half_pi, 1e-6);
        hx_assert_near(g2, 0.0, 0.0);
        hx_assert_near(a2, sgn > 0 ? a - g : a + g, 1e-6);

        D = zyx(a, sgn * (half_pi - 1e-4), g);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                R.m[i][j] = (float)D.m[i][j];
        hx_rot_to_zyx(&R, &a2, &b2, &g2);
        hx_assert_near(a2, a, 1e-5);
        hx_assert_near(b2, sgn * (half_pi - 1e-4), 1e-5);
        hx_assert_near(g2, g, 1e-5);
    }
}

/* [-π, π): both ends map to -π (the float nearest π, as lib/ uses), and
 * whole turns are removed. */
static void angle_wrap_range(void **state)
{
    (void)state;
    const float pi = 3.14159265358979f;
    assert_true(hx_angle_wrap_pi(-pi) == -pi);
    assert_true(hx_angle_wrap_pi(pi) == -pi);
    assert_true(hx_angle_wrap_pi(0.0f) == 0.0f);
    hx_assert_near(hx_angle_wrap_pi(0.5f + 2.0f * pi), 0.5, 1e-6);
    hx_assert_near(hx_angle_wrap_pi(-0.5f - 4.0f * pi), -0.5, 2e-6);
    hx_assert_near(hx_angle_wrap_pi(3.0f), 3.0, 0.0);
    hx_assert_near(hx_angle_wrap_pi(3.5f), 3.5 - 2.0 * (double)pi, 1e-6);
    assert_true(isnan(hx_angle_wrap_pi(NAN)));
    assert_true(isnan(hx_angle_wrap_pi(INFINITY)));
}

/* Large angles stay in [-π, π) and are the remainder modulo the float 2π,
 * here computed in double (exact: both are floats, and fmod is exact); for
 * a moderate one, within |a| 2.8e-8 of the true angle as the header says. */
static void angle_wrap_large(void **state)
{
    (void)state;
    const float pi = 3.14159265358979f;
    const double two_pi_f = 2.0 * (double)pi;
    const float big[] = {3e4f, -3e4f, 12345.678f, 3e7f, -3e7f, 1e30f, -1e30f, FLT_MAX, -FLT_MAX};
    for (size_t k = 0; k < sizeof big / sizeof big[0]; k++) {
        float w = hx_angle_wrap_pi(big[k]);
        assert_true(w >= -pi && w < pi);
        double ref = fmod((double)big[k], two_pi_f);
        if (ref >= (double)pi)
            ref -= two_pi_f;
        else if (ref < -(double)pi)
            ref += two_pi_f;
        hx_assert_near(w, ref, 1e-6);
    }
    const double true_pi = 3.14159265358979323846;
    double truth = fmod(3e4, 2.0 * true_pi);
    truth -= truth >= true_pi ? 2.0 * true_pi : 0.0;
    hx_assert_near(hx_angle_wrap_pi(3e4f), truth, 3e4 * 2.8e-8 + 1e-6);
}

static void off_centre_blue_marker(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        cfg.layout.p_plate_mm[i].x += 15.0f; /* everything 15 mm along +x of {P} */
    dmat R = zyx(1.5707963, 0, 0); /* plate x along robot y */
    hx_marker_set s = place(&cfg.layout, R, hx_vec3_make(100, 0, 300));
    hx_pose_result r;
    assert_int_equal(hx_pose_from_markers(&cfg, &s, &r), HX_OK);
    /* The plate origin, not the blue marker (which is at (100, 15, 300)). */
    hx_assert_near(r.pose.x_mm, 100.0, 1e-3);
    hx_assert_near(r.pose.y_mm, 0.0, 1e-3);
    hx_assert_near(r.markers.p_mm[HX_MARKER_BLUE].y, 15.0, 1e-3);
}

static void degenerate_and_bad_input(void **state)
{
    (void)state;
    hx_pose_config cfg = hx_pose_default_config();
    hx_marker_set s = place(&cfg.layout, zyx(0, 0, 0), hx_vec3_make(0, 0, 300));
    hx_pose_result r;
    hx_marker_set collinear = s;
    collinear.p_mm[HX_MARKER_GREEN] = hx_vec3_make(80, 0, 300);
    collinear.p_mm[HX_MARKER_YELLOW] = hx_vec3_make(60, 0, 300); /* R, Y, G on y = 0 */
    assert_int_equal(hx_pose_from_markers(&cfg, &collinear, &r), HX_EDEGENERATE);
    /* Blue 10 mm straight below red: blue->red is the plane's normal, so it
     * has no direction within Π to take x from; likewise in the layout. */
    hx_marker_set upright = s;
    upright.p_mm[HX_MARKER_BLUE] = hx_vec3_sub(s.p_mm[HX_MARKER_RED], hx_vec3_make(0, 0, 10));
    assert_int_equal(hx_pose_from_markers(&cfg, &upright, &r), HX_EDEGENERATE);
    hx_pose_config upright_layout = cfg;
    upright_layout.layout.p_plate_mm[HX_MARKER_BLUE] =
        hx_vec3_add(cfg.layout.p_plate_mm[HX_MARKER_RED], hx_vec3_make(0, 0, 5));
    assert_int_equal(hx_pose_from_markers(&upright_layout, &s, &r), HX_EDEGENERATE);
    hx_marker_set nan_set = s;
    nan_set.p_mm[HX_MARKER_RED].z = NAN;
    assert_int_equal(hx_pose_from_markers(&cfg, &nan_set, &r), HX_ENONFINITE);
    assert_int_equal(hx_pose_from_markers(NULL, &s, &r), HX_EINVAL);
}

static void euler_round_trip(void **state)
{
    (void)state;
    hx_prng rng;
    hx_prng_seed(&rng, 5);
    for (int k = 0; k < 1000; k++) {
        float a = hx_prng_range(&rng, -3.1f, 3.1f), b = hx_prng_range(&rng, -1.5f, 1.5f),
              g = hx_prng_range(&rng, -3.1f, 3.1f);
        hx_mat3 R = hx_rot_from_zyx(a, b, g);
        dmat D = zyx(a, b, g);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                hx_assert_near(R.m[i][j], D.m[i][j], 1e-6);
        float a2, b2, g2;
        hx_rot_to_zyx(&R, &a2, &b2, &g2);
        hx_assert_near(a2, a, 1e-4);
        hx_assert_near(b2, b, 1e-4);
        hx_assert_near(g2, g, 1e-4);
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(level_plate),
    cmocka_unit_test(constructed_rotations),
    cmocka_unit_test(matches_paper_geometric_definitions),
    cmocka_unit_test(camera_to_robot_transform),
    cmocka_unit_test(quaternion_matches_rotation),
    cmocka_unit_test(quaternion_every_branch),
    cmocka_unit_test(euler_at_and_near_gimbal_lock),
    cmocka_unit_test(angle_wrap_range),
    cmocka_unit_test(angle_wrap_large),
    cmocka_unit_test(off_centre_blue_marker),
    cmocka_unit_test(degenerate_and_bad_input),
    cmocka_unit_test(euler_round_trip),
};

HX_TEST_MAIN("pose", tests)
