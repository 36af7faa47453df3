/* The outer-loop law against hand-computed steps, and as a loop closed
 * around a plant with a fixed unknown bias (the disturbance the encoders
 * cannot see): it must converge to the desired pose in the number of
 * iterations the gain predicts. */
#include "hx_test.h"

#include "hexavis/outer.h"
#include "hexavis/status.h"

#include <math.h>
#include <string.h>

static const double DEG = 0.017453292519943295;

static hx_pose pose(float x, float y, float z, double a_deg, double b_deg, double g_deg)
{
    hx_pose p = {x, y, z, (float)(a_deg * DEG), (float)(b_deg * DEG), (float)(g_deg * DEG)};
    return p;
}

static hx_outer make(float gain)
{
    hx_outer_config c = hx_outer_default_config();
    c.gain = gain;
    hx_outer o;
    assert_int_equal(hx_outer_init(&o, &c), HX_OK);
    return o;
}

static void step_is_gain_times_error(void **state)
{
    (void)state;
    hx_outer o = make(0.5f);
    hx_pose d = pose(10, -5, 200, 5, 0, 0), m = pose(10.4f, -5.3f, 199.0f, 5.2, -0.1, 0.05);
    hx_outer_step s;
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    hx_assert_near(s.error.x_mm, -0.4, 1e-5);
    hx_assert_near(s.error_mm, sqrt(0.16 + 0.09 + 1.0), 1e-5);
    hx_assert_near(s.error_rad, 0.2 * DEG, 1e-6);
    assert_false(s.converged);
    assert_false(s.step_clipped);
    assert_false(s.exhausted);
    hx_assert_near(o.offset.x_mm, -0.2, 1e-5);
    hx_assert_near(o.offset.y_mm, 0.15, 1e-5);
    hx_assert_near(o.offset.z_mm, 0.5, 1e-5);
    hx_assert_near(o.offset.alpha_rad, -0.1 * DEG, 1e-7);
    hx_assert_near(o.offset.beta_rad, 0.05 * DEG, 1e-7);
    hx_assert_near(o.offset.gamma_rad, -0.025 * DEG, 1e-7);
    hx_pose r;
    hx_outer_reference(&o, &d, &r);
    hx_assert_near(r.x_mm, 9.8, 1e-4);
    hx_assert_near(r.z_mm, 200.5, 1e-4);
    hx_assert_near(r.alpha_rad, 4.9 * DEG, 1e-6);
    assert_int_equal(o.iterations, 1);
    /* Any other offset, the loop's own left alone. */
    hx_pose c = pose(1.0f, -2.0f, 0.5f, 0.0, 0.3, -0.2);
    hx_outer_reference_with(&c, &d, &r);
    hx_assert_near(r.x_mm, 11.0, 1e-4);
    hx_assert_near(r.y_mm, -7.0, 1e-4);
    hx_assert_near(r.z_mm, 200.5, 1e-4);
    hx_assert_near(r.alpha_rad, 5.0 * DEG, 1e-6);
    hx_assert_near(r.beta_rad, 0.3 * DEG, 1e-6);
    hx_assert_near(r.gamma_rad, -0.2 * DEG, 1e-6);
    hx_assert_near(o.offset.x_mm, -0.2, 1e-5);
}

static void steps_and_offset_are_bounded(void **state)
{
    (void)state;
    hx_outer o = make(1.0f); /* max step 2 mm and 0.5 deg, offset 5 mm and 2 deg */
    hx_pose d = pose(0, 0, 220, 0, 0, 0), m = pose(-3, -4, 220, -1, 0, 0);
    hx_outer_step s;
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    assert_true(s.step_clipped);
    /* (3, 4, 0) scaled to length 2: (1.2, 1.6, 0); 1 deg clipped to 0.5 deg */
    hx_assert_near(o.offset.x_mm, 1.2, 1e-5);
    hx_assert_near(o.offset.y_mm, 1.6, 1e-5);
    hx_assert_near(o.offset.alpha_rad, 0.5 * DEG, 1e-7);
    for (int i = 0; i < 10; i++)
        assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    assert_true(s.offset_clipped);
    hx_assert_near(hypot(o.offset.x_mm, o.offset.y_mm), 5.0, 1e-4);
    hx_assert_near(o.offset.alpha_rad, 2.0 * DEG, 1e-7);
    assert_true(s.exhausted); /* 11 updates against a cap of 4 */
}

static void within_tolerance_leaves_offset(void **state)
{
    (void)state;
    hx_outer o = make(0.8f);
    hx_pose d = pose(0, 0, 220, 0, 0, 0), m = pose(0.03f, -0.02f, 220.02f, 0.02, 0, 0);
    hx_outer_step s;
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    assert_true(s.converged);
    assert_false(s.exhausted);
    hx_assert_near(o.offset.x_mm, 0.0, 0.0);
    assert_int_equal(o.iterations, 0);
}

static void angle_errors_wrap(void **state)
{
    (void)state;
    hx_outer o = make(1.0f);
    hx_pose d = pose(0, 0, 220, 179.9, 0, 0), m = pose(0, 0, 220, -179.9, 0, 0);
    hx_outer_step s;
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    hx_assert_near(s.error.alpha_rad, -0.2 * DEG, 1e-5);
}

/* A plant that lands biased by a fixed b: x_c = x_r + b.  With gain K the
 * residual after n updates is (1 - K)^n |b|, so 0.8 reaches 0.05 mm from
 * 1.5 mm in ceil(log(1.5/0.05)/log(5)) = 3 updates. */
static void converges_on_a_biased_plant(void **state)
{
    (void)state;
    hx_outer o = make(0.8f);
    hx_pose d = pose(5, 5, 200, 2, 1, 0), b = pose(-0.9f, 1.2f, 0.0f, 0.02, -0.015, 0.01);
    int updates = 0;
    hx_outer_step s;
    hx_outer_target(&o);
    for (;;) {
        hx_pose r, m;
        hx_outer_reference(&o, &d, &r);
        m = pose(r.x_mm + b.x_mm, r.y_mm + b.y_mm, r.z_mm + b.z_mm, 0, 0, 0);
        m.alpha_rad = r.alpha_rad + b.alpha_rad;
        m.beta_rad = r.beta_rad + b.beta_rad;
        m.gamma_rad = r.gamma_rad + b.gamma_rad;
        assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
        if (s.converged || s.exhausted)
            break;
        updates++;
    }
    assert_true(s.converged);
    assert_int_equal(updates, 3);
    hx_assert_near(o.offset.x_mm, 0.9, 0.05);
    hx_assert_near(o.offset.y_mm, -1.2, 0.05);
}

/* max_iterations (4 by default) counts updates since hx_outer_target():
 * the fourth unconverged one is the last, and a new target starts again. */
static void iterations_count_per_target(void **state)
{
    (void)state;
    hx_outer o = make(0.1f); /* a small gain: 1 mm stays far outside 0.05 */
    hx_pose d = pose(0, 0, 220, 0, 0, 0), m = pose(1, 0, 220, 0, 0, 0);
    hx_outer_step s;
    for (int k = 1; k <= 4; k++) {
        assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
        assert_int_equal(o.iterations, k);
        assert_int_equal(s.exhausted, k == 4);
    }
    hx_outer_target(&o);
    assert_int_equal(o.iterations, 0);
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    assert_false(s.exhausted);
    /* the offset was kept across the target: five steps of 0.1 x -1 mm */
    hx_assert_near(o.offset.x_mm, -0.5, 1e-5);
}

/* Each angle on its own: 0.1 deg (tolerance 0.06) is not converged even
 * with the position exact; a 1 deg error steps 0.5 deg (max_step_rad) and
 * the offset stops at 2 deg (max_offset_rad), for every angle. */
static void every_angle_has_its_tolerance_and_bounds(void **state)
{
    (void)state;
    const hx_pose d = pose(0, 0, 220, 0, 0, 0);
    for (int axis = 0; axis < 3; axis++) {
        hx_outer o = make(1.0f);
        hx_pose m = d;
        float *angle = axis == 0 ? &m.alpha_rad : axis == 1 ? &m.beta_rad : &m.gamma_rad;
        const float *off = axis == 0   ? &o.offset.alpha_rad
                           : axis == 1 ? &o.offset.beta_rad
                                       : &o.offset.gamma_rad;
        hx_outer_step s;
        *angle = (float)(0.1 * DEG);
        assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
        assert_false(s.converged);
        hx_assert_near(s.error_rad, 0.1 * DEG, 1e-7);
        hx_assert_near(*off, -0.1 * DEG, 1e-7);
        hx_outer_reset(&o);
        *angle = (float)(-1.0 * DEG);
        assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
        assert_true(s.step_clipped);
        hx_assert_near(*off, 0.5 * DEG, 1e-7);
        for (int i = 0; i < 6; i++)
            assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
        assert_true(s.offset_clipped);
        hx_assert_near(*off, 2.0 * DEG, 1e-7);
    }
}

static void bad_input_changes_nothing(void **state)
{
    (void)state;
    hx_outer o = make(0.8f);
    hx_pose d = pose(0, 0, 220, 0, 0, 0), m = pose(1, 0, 220, 0, 0, 0);
    m.z_mm = NAN;
    assert_int_equal(hx_outer_update(&o, &d, &m, NULL), HX_ENONFINITE);
    assert_int_equal(hx_outer_update(&o, NULL, &m, NULL), HX_EINVAL);
    hx_assert_near(o.offset.x_mm, 0.0, 0.0);
    assert_int_equal(o.iterations, 0);
    hx_outer_config c = hx_outer_default_config();
    c.gain = 1.5f;
    assert_int_equal(hx_outer_init(&o, &c), HX_EINVAL);
    c = hx_outer_default_config();
    c.max_iterations = 0;
    assert_int_equal(hx_outer_init(&o, &c), HX_EINVAL);
    c = hx_outer_default_config();
    c.tol_mm = INFINITY;
    assert_int_equal(hx_outer_init(&o, &c), HX_ENONFINITE);
}

/* Errors whose squares overflow a float are still measured and stepped
 * along: |(3e19, -4e19, 0)| = 5e19 by hand, and the step is that direction
 * at max_step_mm = 2, (1.2, -1.6, 0). */
static void huge_error_is_clipped_not_lost(void **state)
{
    (void)state;
    hx_outer o = make(0.6f);
    hx_pose d = pose(3e19f, -4e19f, 220, 0, 0, 0), m = pose(0, 0, 220, 0, 0, 0);
    hx_outer_step s;
    assert_int_equal(hx_outer_update(&o, &d, &m, &s), HX_OK);
    hx_assert_near(s.error_mm / 5e19, 1.0, 1e-6);
    assert_true(s.step_clipped);
    hx_assert_near(o.offset.x_mm, 1.2, 1e-5);
    hx_assert_near(o.offset.y_mm, -1.6, 1e-5);
    hx_assert_near(o.offset.z_mm, 0.0, 0.0);
}

/* Finite poses whose difference a float cannot hold are refused, and the
 * loop is left as it was. */
static void unrepresentable_error_changes_nothing(void **state)
{
    (void)state;
    hx_outer o = make(0.6f);
    hx_pose d0 = pose(0, 0, 220, 0, 0, 0), m0 = pose(1, 0, 220, 0, 0, 0);
    assert_int_equal(hx_outer_update(&o, &d0, &m0, NULL), HX_OK);
    const hx_outer before = o;
    hx_pose d[3] = {pose(3e38f, 0, 220, 0, 0, 0), pose(0, 0, 220, 0, 0, 0),
                    pose(2.5e38f, 2.5e38f, 0, 0, 0, 0)};
    hx_pose m[3] = {pose(-3e38f, 0, 220, 0, 0, 0), pose(0, 0, 220, 0, 0, 0),
                    pose(0, 0, 0, 0, 0, 0)};
    d[1].beta_rad = 3e38f; /* and an angle difference past FLT_MAX */
    m[1].beta_rad = -3e38f;
    for (int k = 0; k < 3; k++) {
        hx_outer_step s;
        s.error_mm = -1.0f;
        assert_int_equal(hx_outer_update(&o, &d[k], &m[k], &s), HX_EINVAL);
        assert_true(s.error_mm == -1.0f); /* not written */
        assert_true(memcmp(&o, &before, sizeof o) == 0);
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(step_is_gain_times_error),
    cmocka_unit_test(steps_and_offset_are_bounded),
    cmocka_unit_test(within_tolerance_leaves_offset),
    cmocka_unit_test(angle_errors_wrap),
    cmocka_unit_test(converges_on_a_biased_plant),
    cmocka_unit_test(iterations_count_per_target),
    cmocka_unit_test(every_angle_has_its_tolerance_and_bounds),
    cmocka_unit_test(bad_input_changes_nothing),
    cmocka_unit_test(huge_error_is_clipped_not_lost),
    cmocka_unit_test(unrepresentable_error_changes_nothing),
};

HX_TEST_MAIN("outer", tests)
