/*
 * PID tests.  Expected values come from hand working (dyadic numbers, so
 * many comparisons are exact) or from closed-form solutions of the
 * difference equations in pid.h evaluated in double precision: geometric
 * sequences for the filtered derivative and for back-calculation, and a
 * pole-placement design whose closed-loop step response is 1 + A p1^k + B p2^k.
 */
#include "hx_test.h"

#include "hexavis/pid.h"
#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <string.h>

static hx_pid_config plain_config(void)
{
    hx_pid_config cfg = hx_pid_default_config();
    cfg.kp = 0.0f;
    cfg.ki_per_s = 0.0f;
    cfg.kd_s = 0.0f;
    cfg.tau_s = 0.0f;
    return cfg;
}

static float step_ok(hx_pid *pid, float r, float y, float ff)
{
    float u = NAN;
    assert_int_equal(hx_pid_step(pid, r, y, ff, &u), HX_OK);
    return u;
}

/* The anti-windup scenario: Kp e = 0.375 and Ki h e = 0.375 for e = 1.5,
 * output limit 1, every value dyadic so the expected outputs are exact. */
static hx_pid_config windup_config(enum hx_pid_antiwindup aw)
{
    hx_pid_config cfg = plain_config();
    cfg.kp = 0.25f;
    cfg.ki_per_s = 16.0f;
    cfg.dt_s = 1.0f / 64.0f;
    cfg.output_min = -1.0f;
    cfg.output_max = 1.0f;
    cfg.antiwindup = aw;
    cfg.kt_per_s = 32.0f; /* c = Kt h = 0.5 */
    return cfg;
}

static void default_config_is_valid(void **state)
{
    (void)state;
    hx_pid_config cfg = hx_pid_default_config();
    assert_true(cfg.kp == 1.0f);
    assert_true(cfg.ki_per_s == 0.0f);
    assert_true(cfg.kd_s == 0.0f);
    assert_true(cfg.dt_s == 0.002f);
    assert_true(cfg.tau_s == 0.004f);
    assert_true(cfg.output_min == -FLT_MAX && cfg.output_max == FLT_MAX);
    assert_true(cfg.integral_min == -FLT_MAX && cfg.integral_max == FLT_MAX);
    assert_int_equal(cfg.antiwindup, HX_PID_ANTIWINDUP_CONDITIONAL);
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    /* Kp = 1, nothing else: u = e. */
    assert_true(step_ok(&pid, 0.75f, 0.25f, 0.0f) == 0.5f);
}

static void invalid_config_rejected(void **state)
{
    (void)state;
    hx_pid pid;
    hx_pid_config good = hx_pid_default_config();
    assert_int_equal(hx_pid_init(NULL, &good), HX_EINVAL);
    assert_int_equal(hx_pid_init(&pid, NULL), HX_EINVAL);

    struct {
        float *field;
        float value;
        int expect;
    } cases[16];
    hx_pid_config cfg;
    size_t n = 0;
#define CASE(f, v, rc) cases[n].field = &cfg.f, cases[n].value = (v), cases[n++].expect = (rc)
    CASE(kp, -0.1f, HX_EINVAL);
    CASE(ki_per_s, -1.0f, HX_EINVAL);
    CASE(kd_s, -1e-3f, HX_EINVAL);
    CASE(dt_s, 0.0f, HX_EINVAL);
    CASE(dt_s, -0.001f, HX_EINVAL);
    CASE(tau_s, -0.001f, HX_EINVAL);
    CASE(kt_per_s, -1.0f, HX_EINVAL);
    CASE(output_min, FLT_MAX, HX_EINVAL);  /* min == max */
    CASE(output_max, -FLT_MAX, HX_EINVAL); /* max == min */
    CASE(integral_min, 0.5f, HX_EINVAL);   /* zero not in range */
    CASE(integral_max, -0.5f, HX_EINVAL);
    CASE(kp, NAN, HX_ENONFINITE);
    CASE(dt_s, INFINITY, HX_ENONFINITE);
    CASE(output_max, INFINITY, HX_ENONFINITE);
    CASE(integral_min, -INFINITY, HX_ENONFINITE);
    CASE(tau_s, NAN, HX_ENONFINITE);
#undef CASE
    for (size_t i = 0; i < n; i++) {
        cfg = good;
        *cases[i].field = cases[i].value;
        memset(&pid, 0xA5, sizeof pid);
        hx_pid before = pid;
        assert_int_equal(hx_pid_init(&pid, &cfg), cases[i].expect);
        assert_memory_equal(&pid, &before, sizeof pid);
    }

    cfg = good;
    cfg.output_min = 1.0f;
    cfg.output_max = -1.0f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_EINVAL);
    cfg = good;
    cfg.antiwindup = (enum hx_pid_antiwindup)7;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_EINVAL);
    cfg = good;
    cfg.antiwindup = HX_PID_ANTIWINDUP_BACK_CALC;
    cfg.kt_per_s = 0.0f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_EINVAL);
    /* kt_per_s = 0 is fine when back-calculation is not used. */
    cfg.antiwindup = HX_PID_ANTIWINDUP_CONDITIONAL;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    /* Integral limits of exactly 0 are allowed (<= 0, >= 0): no integral
     * action whatever Ki, so u = Kp e = 0.75 for e = 0.75. */
    cfg = good;
    cfg.ki_per_s = 10.0f;
    cfg.integral_min = 0.0f;
    cfg.integral_max = 0.0f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 3; k++)
        assert_true(step_ok(&pid, 1.0f, 0.25f, 0.0f) == 0.75f);
    /* Kd / (T + h) overflows a float. */
    cfg = good;
    cfg.kd_s = 1e30f;
    cfg.tau_s = 0.0f;
    cfg.dt_s = 1e-10f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_EINVAL);
    /* T / (T + h) rounds to 1: the filter would never forget. */
    cfg = good;
    cfg.tau_s = 1e6f;
    cfg.dt_s = 1e-3f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_EINVAL);
}

/* Open loop, constant error: u[k] = Kp e + Ki h e (k + 1). */
static void pi_open_loop_step(void **state)
{
    (void)state;
    hx_pid_config cfg = plain_config();
    cfg.kp = 2.0f;
    cfg.ki_per_s = 5.0f;
    cfg.dt_s = 0.01f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    const double e = 0.3;
    for (int k = 0; k < 500; k++) {
        float u = step_ok(&pid, 0.5f, 0.2f, 0.0f);
        double expect = 2.0 * e + 5.0 * 0.01 * e * (k + 1);
        hx_assert_near(u, expect, 5e-5); /* 500 float additions */
    }
}

/*
 * PI on the zero-order-hold model of K / (T s + 1):
 * y[k+1] = a y[k] + b u[k].  With C(z) = (c0 - c1 z^-1) / (1 - z^-1),
 * c0 = Kp + Ki h, c1 = Kp, the closed loop has the characteristic polynomial
 * z^2 - (1 + a - b c0) z + (a - b c1); choosing its roots p1, p2 gives Kp and
 * Ki, and the step response is 1 + A p1^k + B p2^k with y[0] = 0 and
 * y[1] = b c0.
 */
static void pi_closed_loop_matches_pole_placement(void **state)
{
    (void)state;
    const double h = 0.001, plant_tau = 0.05, plant_gain = 2.0;
    const double a = exp(-h / plant_tau), b = plant_gain * (1.0 - a);
    const double p1 = 0.97, p2 = 0.95;
    const double kp = (a - p1 * p2) / b;
    const double c0 = (1.0 + a - p1 - p2) / b;
    const double ki = (c0 - kp) / h;
    const double A = (b * c0 - 1.0 + p2) / (p1 - p2), B = -1.0 - A;

    hx_pid_config cfg = plain_config();
    cfg.kp = (float)kp;
    cfg.ki_per_s = (float)ki;
    cfg.dt_s = (float)h;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);

    double y = 0.0;
    for (int k = 0; k < 400; k++) {
        double expect = 1.0 + A * pow(p1, k) + B * pow(p2, k);
        hx_assert_near(y, expect, 2e-5);
        float u = step_ok(&pid, 1.0f, (float)y, 0.0f);
        y = a * y + b * u;
    }
    hx_assert_near(y, 1.0, 1e-4); /* integral action: no steady-state error */
}

/* A measurement step S with r = 0: u[n] = -Kp S - g S a^n,
 * a = T / (T + h), g = Kd / (T + h); and sum(D) h = -Kd S, the area of the
 * continuous kick -Kd S / T e^(-t/T), whatever the discretisation. */
static void derivative_kick_on_measurement_step(void **state)
{
    (void)state;
    const double kp = 0.5, kd = 0.05, tau = 0.01, h = 0.001, S = 0.2;
    hx_pid_config cfg = plain_config();
    cfg.kp = (float)kp;
    cfg.kd_s = (float)kd;
    cfg.tau_s = (float)tau;
    cfg.dt_s = (float)h;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 0.0f, 0.0f, 0.0f) == 0.0f);

    const double pole = tau / (tau + h), gain = kd / (tau + h);
    double area = 0.0;
    for (int n = 0; n < 400; n++) {
        float u = step_ok(&pid, 0.0f, (float)S, 0.0f);
        double d_expect = -gain * S * pow(pole, n);
        hx_assert_near(u, -kp * S + d_expect, 1e-6);
        area += (u + kp * S) * h;
        if (n == 0) /* by hand: -0.1 - 0.01 / 0.011 */
            hx_assert_near(u, -0.1 - 0.9090909091, 1e-6);
    }
    /* 400 steps is 36 time constants: the tail is below 1e-15. */
    hx_assert_near(area, -kd * S, 1e-6);
}

/* A measurement ramp of slope m: D settles at -Kd m (the derivative of the
 * measurement times Kd), independent of the filter. */
static void derivative_of_ramp_settles_at_kd_slope(void **state)
{
    (void)state;
    hx_pid_config cfg = plain_config();
    cfg.kd_s = 0.2f;
    cfg.tau_s = 0.005f;
    cfg.dt_s = 0.001f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    const double slope = 3.0; /* rad/s */
    float u = 0.0f;
    for (int k = 0; k < 200; k++)
        u = step_ok(&pid, 0.0f, (float)(slope * 0.001 * k), 0.0f);
    /* The transient decays as a^k = (5/6)^k: gone after 200 steps. */
    hx_assert_near(u, -0.2 * slope, 1e-4);
}

/* Setpoint step with Kd large: the output jumps by Kp dr only. */
static void no_derivative_kick_on_setpoint_step(void **state)
{
    (void)state;
    hx_pid_config cfg = plain_config();
    cfg.kp = 1.5f;
    cfg.kd_s = 0.05f;
    cfg.tau_s = 0.01f;
    cfg.dt_s = 0.001f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 5; k++)
        assert_true(step_ok(&pid, 0.25f, 0.25f, 0.0f) == 0.0f);
    for (int k = 0; k < 5; k++)
        assert_true(step_ok(&pid, 1.25f, 0.25f, 0.0f) == 1.5f);
}

/* The first step sees the measurement jump from nothing to 5 rad; it must
 * not be taken as a step of 5 (which would give -Kd 5 / (T + h) = -250). */
static void first_step_has_no_derivative_spike(void **state)
{
    (void)state;
    hx_pid_config cfg = plain_config();
    cfg.kd_s = 0.5f;
    cfg.tau_s = 0.009f;
    cfg.dt_s = 0.001f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 5.0f, 5.0f, 0.0f) == 0.0f);
    /* A real change afterwards does kick: -0.5 * 0.1 / 0.01. */
    hx_assert_near(step_ok(&pid, 5.0f, 5.1f, 0.0f), -5.0, 1e-4);
    hx_pid_reset(&pid);
    assert_true(step_ok(&pid, -3.0f, -3.0f, 0.0f) == 0.0f);
}

/* Conditional integration: hand-worked with the exact dyadic numbers of
 * windup_config().  e = 1.5: I = 0.375, u = 0.75; then I' = 0.75 would give
 * v' = 1.125, so I stops at 1 - 0.375 = 0.625 and stays there.  When the
 * error turns to -0.5: I' = 0.5, u = -0.125 + 0.5 = 0.375, off the limit at
 * once. */
static void conditional_antiwindup_leaves_limit_at_once(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_CONDITIONAL);
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 0.75f);
    for (int k = 0; k < 1000; k++)
        assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 1.0f);
    assert_true(pid.integral == 0.625f);
    assert_true(step_ok(&pid, 1.5f, 2.0f, 0.0f) == 0.375f);
    /* and keeps integrating down by 0.125 a step */
    assert_true(step_ok(&pid, 1.5f, 2.0f, 0.0f) == 0.25f);
}

/* Mirror image at the lower limit: e = -1.5, I = -0.375, then stops at
 * -1 + 0.375 = -0.625; e = +0.5 then gives 0.125 - 0.5 = -0.375. */
static void conditional_antiwindup_lower_limit(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_CONDITIONAL);
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -0.75f);
    for (int k = 0; k < 1000; k++)
        assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -1.0f);
    assert_true(step_ok(&pid, 0.0f, -0.5f, 0.0f) == -0.375f);
}

/* Both limits, by symmetry: s = +1 is the upper, s = -1 the lower one, and
 * every output and integral below is mirrored with it.  e = 1.5 s: I =
 * 0.375 s, then held at 0.625 s as above.  The error doubles to 3 s (P =
 * 0.75 s, Ki h e = 0.75 s): I' = 1.375 s would overshoot, and the limit
 * would be reached at I = 1 - 0.75 = 0.25 s, which lies BACK from the held
 * 0.625 s; max(I[k-1], output_max - q) keeps 0.625 s, since taking 0.25 s
 * would unwind the integral merely because the error grew.  With the error
 * gone u = I = 0.625 s. */
static void conditional_antiwindup_holds_integral_when_error_grows(void **state)
{
    (void)state;
    for (float s = 1.0f; s >= -1.0f; s -= 2.0f) {
        hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_CONDITIONAL);
        hx_pid pid;
        assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
        assert_true(step_ok(&pid, 1.5f * s, 0.0f, 0.0f) == 0.75f * s);
        assert_true(step_ok(&pid, 1.5f * s, 0.0f, 0.0f) == s);
        assert_true(pid.integral == 0.625f * s);
        for (int k = 0; k < 3; k++) {
            assert_true(step_ok(&pid, 3.0f * s, 0.0f, 0.0f) == s);
            assert_true(pid.integral == 0.625f * s);
        }
        assert_true(step_ok(&pid, 0.0f, 0.0f, 0.0f) == 0.625f * s);
    }
}

/* Saturated by the feed-forward while the error pulls the other way:
 * ff = 2 s, e = -0.5 s gives q = 2 s - 0.125 s = 1.875 s and Ki h e =
 * -0.125 s.  v' lies past the limit but I' moves away from it, so the
 * integral must follow I' (only integration INTO a limit is stopped):
 * I = -0.125 s k, v' = (1.875 - 0.125 k) s, so u = s up to k = 7 (v' = s
 * exactly), then 0.875 s and 0.75 s.  Holding I at 0 would keep u at the
 * limit for good. */
static void conditional_antiwindup_integrates_back_from_limit(void **state)
{
    (void)state;
    for (float s = 1.0f; s >= -1.0f; s -= 2.0f) {
        hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_CONDITIONAL);
        hx_pid pid;
        assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
        for (int k = 1; k <= 7; k++) {
            assert_true(step_ok(&pid, 0.0f, 0.5f * s, 2.0f * s) == s);
            assert_true(pid.integral == -0.125f * s * (float)k);
        }
        assert_true(step_ok(&pid, 0.0f, 0.5f * s, 2.0f * s) == 0.875f * s);
        assert_true(step_ok(&pid, 0.0f, 0.5f * s, 2.0f * s) == 0.75f * s);
    }
}

/* The same run with a naive integrator: after 1001 steps at e = 1.5,
 * I = 0.375 * 1001 = 375.375.  With e = -0.5 each step removes 0.125 and
 * P = -0.125, so the n-th such step has v = 375.25 - 0.125 n: the output
 * stays at the limit up to n = 2994 (v = 1 exactly) and is 0.875 at
 * n = 2995, 0.75 at n = 2996. */
static void naive_integrator_winds_up(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_NONE);
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 1001; k++)
        (void)step_ok(&pid, 1.5f, 0.0f, 0.0f);
    assert_true(pid.integral == 375.375f);
    int n = 1;
    float u;
    while ((u = step_ok(&pid, 1.5f, 2.0f, 0.0f)) == 1.0f)
        n++;
    assert_int_equal(n, 2995);
    assert_true(u == 0.875f);
    assert_true(step_ok(&pid, 1.5f, 2.0f, 0.0f) == 0.75f);
}

/* Integral clamp: I limited to [-0.25, 0.5], output unlimited.
 * e = 1.5: I = 0.375, then 0.5 for good: u = 0.75, 0.875, 0.875, ...
 * e = -1.5 from there: I = 0.125, -0.25, -0.25: u = -0.25, -0.625, ... */
static void integral_clamp_bounds_integral_term(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_NONE);
    cfg.output_min = -FLT_MAX;
    cfg.output_max = FLT_MAX;
    cfg.integral_min = -0.25f;
    cfg.integral_max = 0.5f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 0.75f);
    for (int k = 0; k < 100; k++)
        assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 0.875f);
    assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -0.25f);
    for (int k = 0; k < 100; k++)
        assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -0.625f);
}

/*
 * Back-calculation, c = Kt h = 0.5, q = Kp e = 0.375:
 * step 1: I = 0.375, u = 0.75.  Then saturated: I[k] = (I[k-1] + 0.375 +
 * 0.5 (1 - 0.375)) / 1.5, whose fixed point is I* = 1 - q + Ki e / Kt
 * = 0.625 + 0.75 = 1.375, approached as I[k] - I* = (I[1] - I*) (2/3)^(k-1).
 * From I* with e = -0.5 (q = -0.125): I' = 1.25, v' = 1.125, I = (1.25 +
 * 0.5 * 1.125) / 1.5 = 1.208333, u = 1 still; next I' = 1.083333, v' =
 * 0.958333 < 1, so u = 0.958333: back-calculation leaves the limit one step
 * later than conditional integration here, as Ki e / Kt predicts.
 */
static void back_calculation_tracks_limit(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_BACK_CALC);
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 0.75f);
    const double i_star = 1.375;
    for (int k = 2; k < 80; k++) {
        assert_true(step_ok(&pid, 1.5f, 0.0f, 0.0f) == 1.0f);
        double expect = i_star + (0.375 - i_star) * pow(2.0 / 3.0, k - 1);
        hx_assert_near(pid.integral, expect, 1e-6);
    }
    hx_assert_near(pid.integral, i_star, 1e-6);
    assert_true(step_ok(&pid, 1.5f, 2.0f, 0.0f) == 1.0f);
    hx_assert_near(pid.integral, 1.8125 / 1.5, 1e-6);
    hx_assert_near(step_ok(&pid, 1.5f, 2.0f, 0.0f), 1.8125 / 1.5 - 0.25, 1e-6);
}

/* Back-calculation at the lower limit, with c = Kt h = 1 so that every
 * value is dyadic: e = -1.5, q = -0.375.  Step 1: I = -0.375, u = -0.75.
 * Then v' = I[k-1] - 0.75 < -1 and I[k] = (I[k-1] - 0.375 + (-1 + 0.375))
 * / 2 = (I[k-1] - 1) / 2, so I[k] = -1 + 0.625 / 2^(k-1): the fixed point
 * I* = -1 is the header's output_min - q + Ki e / Kt = -1 + 0.375 - 0.375.
 * Then e = +0.5 (q = 0.125): I' = -0.875, v' = -0.75 is inside the limits,
 * and u = -0.75 at once. */
static void back_calculation_lower_limit(void **state)
{
    (void)state;
    hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_BACK_CALC);
    cfg.kt_per_s = 64.0f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -0.75f);
    assert_true(pid.integral == -0.375f);
    for (int k = 2; k <= 20; k++) {
        assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -1.0f);
        assert_true(pid.integral == -1.0f + 0.625f * ldexpf(1.0f, 1 - k));
    }
    for (int k = 0; k < 40; k++) /* to I* = -1 within float */
        assert_true(step_ok(&pid, 0.0f, 1.5f, 0.0f) == -1.0f);
    assert_true(pid.integral == -1.0f);
    assert_true(step_ok(&pid, 0.0f, -0.5f, 0.0f) == -0.75f);
    assert_true(pid.integral == -0.875f);
}

/* Back-calculation stays within the integral limits.  Kp = 1, e = 1.5 s
 * (s = +1, then mirrored), c = 1, integral limits +-0.0625: P = 1.5 s alone
 * is past the output limit, so tracking pulls I towards output_max - q =
 * -0.5 s.  At every step I' = clamp(I[k-1] + 0.375 s) = 0.0625 s, v' =
 * 1.5625 s, and (I' + c (output_max - q)) / (1 + c) = (0.0625 - 0.5) s / 2
 * = -0.21875 s lies beyond the other integral limit: I = -0.0625 s.  With
 * the error gone, u = I. */
static void back_calculation_respects_integral_limits(void **state)
{
    (void)state;
    for (float s = 1.0f; s >= -1.0f; s -= 2.0f) {
        hx_pid_config cfg = windup_config(HX_PID_ANTIWINDUP_BACK_CALC);
        cfg.kp = 1.0f;
        cfg.kt_per_s = 64.0f;
        cfg.integral_min = -0.0625f;
        cfg.integral_max = 0.0625f;
        hx_pid pid;
        assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
        for (int k = 0; k < 50; k++) {
            assert_true(step_ok(&pid, 1.5f * s, 0.0f, 0.0f) == s);
            assert_true(pid.integral == -0.0625f * s);
        }
        assert_true(step_ok(&pid, 0.0f, 0.0f, 0.0f) == -0.0625f * s);
    }
}

/* Feed-forward is added before the clamp and counts for anti-windup:
 * ff = 0.9, e = 0.2, Kp = 1: q = 1.1 > 1 already, so I stays 0 however long;
 * with ff gone the output is 0.2 + Ki h e = 0.2 + 0.02. */
static void feedforward_counts_for_saturation(void **state)
{
    (void)state;
    hx_pid_config cfg = plain_config();
    cfg.kp = 1.0f;
    cfg.ki_per_s = 10.0f;
    cfg.dt_s = 0.01f;
    cfg.output_min = -1.0f;
    cfg.output_max = 1.0f;
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 100; k++)
        assert_true(step_ok(&pid, 0.2f, 0.0f, 0.9f) == 1.0f);
    hx_assert_near(step_ok(&pid, 0.2f, 0.0f, 0.0f), 0.22, 1e-6);
    hx_assert_near(step_ok(&pid, 0.2f, 0.0f, -0.5f), 0.24 - 0.5, 1e-6);
}

static hx_pid_config bumpless_config(void)
{
    hx_pid_config cfg = plain_config();
    cfg.kp = 2.0f;
    cfg.ki_per_s = 5.0f;
    cfg.kd_s = 0.1f;
    cfg.tau_s = 0.01f;
    cfg.dt_s = 0.001f;
    cfg.output_min = -3.0f;
    cfg.output_max = 3.0f;
    return cfg;
}

/* u0 = 1.2 N m applied by another controller, r = 0.5, y = 0.4, ff = 0.3:
 * the first step returns 1.2, the next one 1.2 + Ki h e = 1.2005, and a
 * measurement change then kicks by -Kd dy / (T + h) as usual. */
static void bumpless_transfer_continues_output(void **state)
{
    (void)state;
    hx_pid_config cfg = bumpless_config();
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 50; k++) /* some unrelated history */
        (void)step_ok(&pid, 1.0f, -1.0f, 0.0f);
    assert_int_equal(hx_pid_bumpless(&pid, 1.2f, 0.5f, 0.4f, 0.3f), HX_OK);
    hx_assert_near(step_ok(&pid, 0.5f, 0.4f, 0.3f), 1.2, 1e-6);
    hx_assert_near(step_ok(&pid, 0.5f, 0.4f, 0.3f), 1.2005, 1e-6);
    /* y 0.4 -> 0.41: P -0.02, I +0.00045, D -0.1 * 0.01 / 0.011 */
    hx_assert_near(step_ok(&pid, 0.5f, 0.41f, 0.3f),
                   1.2005 - 0.02 + 0.00045 - 0.001 / 0.011, 1e-5);
}

static void bumpless_transfer_limits(void **state)
{
    (void)state;
    hx_pid_config cfg = bumpless_config();
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    /* An output beyond the clamp continues from the clamp. */
    assert_int_equal(hx_pid_bumpless(&pid, 7.0f, 0.5f, 0.4f, 0.0f), HX_OK);
    hx_assert_near(step_ok(&pid, 0.5f, 0.4f, 0.0f), 3.0, 1e-6);
    /* ... and its integral is the one that holds the clamp, not one wound up
     * towards 7: I[k-1] = 3 - Kp e - Ki h e = 2.7995, so I = 2.8 after the
     * step, and with the error gone (y held, D = 0) u = I = 2.8.  From 7
     * it would be I = 6.8 and u would stay at 3. */
    hx_assert_near(pid.integral, 2.8, 1e-6);
    hx_assert_near(step_ok(&pid, 0.4f, 0.4f, 0.0f), 2.8, 1e-6);
    assert_int_equal(hx_pid_bumpless(&pid, -7.0f, 0.5f, 0.4f, 0.0f), HX_OK);
    hx_assert_near(step_ok(&pid, 0.5f, 0.4f, 0.0f), -3.0, 1e-6);
    hx_assert_near(pid.integral, -3.2, 1e-6); /* -3 - 0.2 */

    /* The integral this needs, 1.2 - 0.3 - 0.2 - 0.0005 = 0.6995, exceeds
     * integral_max = 0.5: the first output is 0.3 + 0.2 + 0.5 = 1.0. */
    cfg.integral_max = 0.5f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    assert_int_equal(hx_pid_bumpless(&pid, 1.2f, 0.5f, 0.4f, 0.3f), HX_OK);
    hx_assert_near(step_ok(&pid, 0.5f, 0.4f, 0.3f), 1.0, 1e-6);

    hx_pid before = pid;
    assert_int_equal(hx_pid_bumpless(&pid, NAN, 0.5f, 0.4f, 0.3f), HX_ENONFINITE);
    assert_int_equal(hx_pid_bumpless(&pid, 1.0f, INFINITY, 0.4f, 0.3f), HX_ENONFINITE);
    assert_int_equal(hx_pid_bumpless(&pid, 1.0f, 0.5f, -INFINITY, 0.3f), HX_ENONFINITE);
    assert_int_equal(hx_pid_bumpless(&pid, 1.0f, 0.5f, 0.4f, NAN), HX_ENONFINITE);
    /* finite, but e = 3e38 - (-3e38) is past FLT_MAX */
    assert_int_equal(hx_pid_bumpless(&pid, 1.0f, 3e38f, -3e38f, 0.3f), HX_ENONFINITE);
    assert_memory_equal(&pid, &before, sizeof pid);
    assert_int_equal(hx_pid_bumpless(NULL, 1.0f, 0.5f, 0.4f, 0.3f), HX_EINVAL);
}

/* After windup and a derivative transient, reset gives the response of a
 * fresh controller: first output Kp e + Ki h e, no derivative from the old
 * measurement. */
static void reset_forgets_history(void **state)
{
    (void)state;
    hx_pid_config cfg = bumpless_config();
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    for (int k = 0; k < 200; k++)
        (void)step_ok(&pid, 2.0f, (float)k * 0.01f, 0.0f);
    hx_pid_reset(&pid);
    /* e = 0.1 at y = -7 (far from the last y = 1.99) */
    hx_assert_near(step_ok(&pid, -6.9f, -7.0f, 0.0f), 2.0 * 0.1 + 0.005 * 0.1, 1e-6);
    /* D still 0 on the next step: only I moves. */
    hx_assert_near(step_ok(&pid, -6.9f, -7.0f, 0.0f), 2.0 * 0.1 + 0.010 * 0.1, 1e-6);
}

static void nonfinite_inputs_leave_state_unchanged(void **state)
{
    (void)state;
    hx_pid_config cfg = bumpless_config();
    hx_pid pid;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    (void)step_ok(&pid, 0.5f, 0.1f, 0.0f);
    (void)step_ok(&pid, 0.5f, 0.2f, 0.0f);
    hx_pid before;
    memcpy(&before, &pid, sizeof pid);
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (size_t i = 0; i < 3; i++) {
        float u = 42.0f;
        assert_int_equal(hx_pid_step(&pid, bad[i], 0.2f, 0.0f, &u), HX_ENONFINITE);
        assert_int_equal(hx_pid_step(&pid, 0.5f, bad[i], 0.0f, &u), HX_ENONFINITE);
        assert_int_equal(hx_pid_step(&pid, 0.5f, 0.2f, bad[i], &u), HX_ENONFINITE);
        assert_true(u == 42.0f);
        assert_memory_equal(&pid, &before, sizeof pid);
    }
    /* The next good step is the one that would have followed: y = 0.2 held,
     * so D decays by a = 10/11 and I grows by Ki h e = 0.0015. */
    float u_ref;
    hx_pid twin = before;
    assert_int_equal(hx_pid_step(&twin, 0.5f, 0.2f, 0.0f, &u_ref), HX_OK);
    assert_true(step_ok(&pid, 0.5f, 0.2f, 0.0f) == u_ref);

    /* Finite inputs that overflow: Kp e = 1e30 * 1e9. */
    cfg = plain_config();
    cfg.kp = 1e30f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    memcpy(&before, &pid, sizeof pid);
    float u = 42.0f;
    assert_int_equal(hx_pid_step(&pid, 1e9f, 0.0f, 0.0f, &u), HX_ENONFINITE);
    assert_true(u == 42.0f);
    assert_memory_equal(&pid, &before, sizeof pid);

    /* Ki h e overflows where nothing else does (Kp = 0): Ki h = 1e4 / s *
     * 2 ms = 20, e = 3e38; the integral clamp must not hide it. */
    cfg = plain_config();
    cfg.ki_per_s = 1e4f;
    cfg.dt_s = 0.002f;
    assert_int_equal(hx_pid_init(&pid, &cfg), HX_OK);
    memcpy(&before, &pid, sizeof pid);
    assert_int_equal(hx_pid_step(&pid, 3e38f, 0.0f, 0.0f, &u), HX_ENONFINITE);
    assert_true(u == 42.0f);
    assert_memory_equal(&pid, &before, sizeof pid);

    assert_int_equal(hx_pid_step(&pid, 0.0f, 0.0f, 0.0f, NULL), HX_EINVAL);
    assert_int_equal(hx_pid_step(NULL, 0.0f, 0.0f, 0.0f, &u), HX_EINVAL);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(default_config_is_valid),
    cmocka_unit_test(invalid_config_rejected),
    cmocka_unit_test(pi_open_loop_step),
    cmocka_unit_test(pi_closed_loop_matches_pole_placement),
    cmocka_unit_test(derivative_kick_on_measurement_step),
    cmocka_unit_test(derivative_of_ramp_settles_at_kd_slope),
    cmocka_unit_test(no_derivative_kick_on_setpoint_step),
    cmocka_unit_test(first_step_has_no_derivative_spike),
    cmocka_unit_test(conditional_antiwindup_leaves_limit_at_once),
    cmocka_unit_test(conditional_antiwindup_lower_limit),
    cmocka_unit_test(conditional_antiwindup_holds_integral_when_error_grows),
    cmocka_unit_test(conditional_antiwindup_integrates_back_from_limit),
    cmocka_unit_test(naive_integrator_winds_up),
    cmocka_unit_test(integral_clamp_bounds_integral_term),
    cmocka_unit_test(back_calculation_tracks_limit),
    cmocka_unit_test(back_calculation_lower_limit),
    cmocka_unit_test(back_calculation_respects_integral_limits),
    cmocka_unit_test(feedforward_counts_for_saturation),
    cmocka_unit_test(bumpless_transfer_continues_output),
    cmocka_unit_test(bumpless_transfer_limits),
    cmocka_unit_test(reset_forgets_history),
    cmocka_unit_test(nonfinite_inputs_leave_state_unchanged),
};

HX_TEST_MAIN("pid", tests)
