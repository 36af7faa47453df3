/* hexa-ctl's trajectory sequencer (apps/hexa-ctl-src/sequencer.h) driven
 * cycle by cycle as the control loop drives it, with a fake camera: a plant
 * that lands every reference off by a fixed bias.  Checked against what the
 * settings imply, worked out here: the times at which measurements are
 * asked for, the offset that cancels the bias, the point order of the
 * validation sweep, the helix end, PID-only after a failed camera, a
 * reply after its timeout left alone, and no camera asked for once per
 * target. */
#include "hx_test.h"

#include "../../apps/hexa-ctl-src/sequencer.h"

#include "hexavis/status.h"

#include <math.h>
#include <string.h>

static const double DT = 0.002; /* 500 Hz */

static ctl_config config(ctl_mode mode)
{
    ctl_config c;
    ctl_config_default(&c);
    c.mode = mode;
    c.outer.gain = 0.8f; /* the arithmetic below is worked out for this gain */
    char msg[200];
    assert_int_equal(ctl_config_finish(&c, msg, sizeof msg), 0);
    return c;
}

/* The biased plant: what the camera would see for a reference r. */
static hx_pose plant(const hx_pose *r)
{
    hx_pose m = *r;
    m.x_mm += 0.6f;
    m.z_mm -= 0.8f;
    m.beta_rad += 0.002f;
    return m;
}

typedef struct run_log {
    int measurements;
    double first_request_s;
    int points_seen;
    int last_point;
    bool points_in_order;
    double done_s;
    hx_pose last_reference;
} run_log;

/* Runs the sequencer to its end; the camera answers after `latency`
 * cycles, or fails every time when `camera_fails`. */
static run_log run(ctl_seq *s, int latency, bool camera_fails)
{
    run_log lg;
    memset(&lg, 0, sizeof lg);
    lg.first_request_s = -1.0;
    lg.last_point = -2;
    lg.points_in_order = true;
    int pending = -1;
    hx_pose job_desired = {0, 0, 0, 0, 0, 0}, job_reference = job_desired;
    ctl_seq_out o;
    for (long k = 0; k < 200000; k++) {
        double t = (double)k * DT;
        if (pending == 0) {
            hx_pose m = plant(&job_reference);
            ctl_seq_update up;
            ctl_seq_measured(s, t, !camera_fails, &job_desired, &m, &up);
            lg.measurements++;
        }
        if (pending >= 0)
            pending--;
        ctl_seq_advance(s, t, &o);
        if (o.point != lg.last_point) {
            if (o.point != lg.last_point + 1 && !(lg.last_point == -2 && o.point <= 0))
                lg.points_in_order = false;
            lg.last_point = o.point;
            lg.points_seen++;
        }
        if (o.want_measurement && pending < 0) {
            if (lg.first_request_s < 0.0)
                lg.first_request_s = t;
            job_desired = o.desired;
            job_reference = o.reference;
            ctl_seq_submitted(s);
            pending = latency;
        }
        lg.last_reference = o.reference;
        if (o.done) {
            lg.done_s = t;
            return lg;
        }
    }
    fail_msg("the sequencer never finished");
    return lg;
}

/* A sequencer started at the home pose (with or without a camera), run to
 * its end. */
static run_log start_and_run(ctl_seq *s, const ctl_config *c, bool vision, int latency,
                             bool camera_fails)
{
    hx_pose start = c->geom.home;
    assert_int_equal(ctl_seq_init(s, c, &start, vision, 0.0), HX_OK);
    return run(s, latency, camera_fails);
}

static void p2p_without_vision_is_move_then_settle(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_P2P);
    c.target.x_mm = 10.0f;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, false, 5, false);
    assert_int_equal(lg.measurements, 0);
    hx_assert_near(lg.done_s, c.duration_s + c.settle_s, 2 * DT);
    hx_assert_near(lg.last_reference.x_mm, 10.0, 1e-5); /* no offset without vision */
}

static void p2p_hybrid_cancels_the_bias(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_P2P);
    c.target.x_mm = 10.0f;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, true, 20, false);
    /* first request: after the move and the settle time */
    hx_assert_near(lg.first_request_s, c.duration_s + c.outer_settle_s, 2 * DT);
    /* bias |(0.6, 0, -0.8)| = 1 mm, K 0.8: residuals 0.2, 0.04 mm: the third
     * measurement finds it within 0.05 mm (the angle 0.115 deg -> 0.023 ->
     * 0.0046 deg is within 0.06 deg by then too) */
    assert_int_equal(lg.measurements, 3);
    hx_assert_near(s.outer.offset.x_mm, -0.6 * (1 - 0.04), 1e-4);
    hx_assert_near(s.outer.offset.z_mm, 0.8 * (1 - 0.04), 1e-4);
    hx_assert_near(lg.last_reference.x_mm, 10.0 - 0.6 * 0.96, 1e-4);
    /* each measurement takes 20 cycles in the camera plus one to hand it
     * over and one to hand it back; two corrections of correction_s +
     * settle_s; then settle_s of hold */
    double expect = c.duration_s + c.outer_settle_s + 3 * (20 + 2) * DT +
                    2 * (c.outer_correction_s + c.outer_settle_s) + c.settle_s;
    hx_assert_near(lg.done_s, expect, 2 * DT);
}

static void sweep_visits_every_point_in_order(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_SWEEP);
    c.sweep_count = 5;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, true, 3, false);
    assert_true(lg.points_in_order);
    assert_int_equal(lg.points_seen, 5);
    assert_int_equal(lg.last_point, 4);
    /* the offset carries over: after the first point every point converges
     * on its first measurement, as the bias is the same everywhere */
    assert_int_equal(lg.measurements, 3 + 4);
}

static void failed_camera_leaves_each_target_pid_only(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_SWEEP);
    c.sweep_count = 4;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, true, 3, true);
    assert_int_equal(lg.measurements, 4); /* one try per point, then on */
    hx_assert_near(s.outer.offset.x_mm, 0.0, 0.0);
    assert_int_equal(lg.last_point, 3);
}

static void helix_runs_its_time_and_ends_at_its_top(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_HELIX);
    c.helix_s = 2.0f;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, false, 3, false);
    hx_assert_near(lg.done_s, c.duration_s + c.helix_s + c.settle_s, 2 * DT);
    hx_pose top;
    assert_int_equal(hx_traj_helix(&s.traj, 1.0f, &top), HX_OK);
    hx_assert_near(lg.last_reference.z_mm, c.geom.home.z_mm + 30.0, 1e-3);
    hx_assert_near(lg.last_reference.x_mm, top.x_mm, 1e-4);
}

static void helix_hybrid_measures_while_moving(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_HELIX);
    c.helix_s = 2.0f;
    ctl_seq s;
    run_log lg = start_and_run(&s, &c, true, 50, false);
    /* 3 at the start (as p2p), then one per 50 cycles over the 1000 cycles of
     * the helix */
    assert_in_range(lg.measurements, 3 + 1000 / 51 - 1, 3 + 1000 / 51 + 1);
    /* the bias is cancelled to within the tolerance (then left alone) */
    hx_assert_near(s.outer.offset.x_mm, -0.6, c.outer.tol_mm);
    hx_assert_near(s.outer.offset.z_mm, 0.8, c.outer.tol_mm);
}

/* Advance cycle by cycle from t until the sequencer wants a measurement;
 * returns the time it does. */
static double until_wanted(ctl_seq *s, double t, ctl_seq_out *o)
{
    for (long k = 0; k < 200000; k++, t += DT) {
        ctl_seq_advance(s, t, o);
        if (o->want_measurement)
            return t;
    }
    fail_msg("no measurement was ever wanted");
    return t;
}

/* A measurement that timed out (given up as failed) and comes back later is
 * late: it is not taken, whatever it says.  So is one the helix ended
 * before. */
static void late_reply_is_not_taken(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_P2P);
    ctl_seq s;
    ctl_seq_out o;
    ctl_seq_update up;
    assert_int_equal(ctl_seq_init(&s, &c, &c.geom.home, true, 0.0), HX_OK);
    double t = until_wanted(&s, 0.0, &o);
    hx_pose asked = o.desired, m = plant(&o.reference);
    ctl_seq_submitted(&s);
    assert_true(ctl_seq_measured(&s, t + 1.0, false, &asked, &asked, &up)); /* the timeout */
    assert_int_equal(s.state, CTL_SEQ_HOLD);
    assert_false(ctl_seq_measured(&s, t + 2.0, true, &asked, &m, &up)); /* its reply */
    assert_int_equal(s.state, CTL_SEQ_HOLD);
    assert_int_equal(s.iteration, 1);
    hx_assert_near(s.outer.offset.x_mm, 0.0, 0.0);
    assert_false(up.step.converged);

    c = config(CTL_MODE_HELIX);
    c.helix_s = 1.0f;
    assert_int_equal(ctl_seq_init(&s, &c, &c.geom.home, true, 0.0), HX_OK);
    t = until_wanted(&s, 0.0, &o); /* the helix's start */
    ctl_seq_submitted(&s);
    assert_true(ctl_seq_measured(&s, t, false, &o.desired, &o.desired, &up));
    assert_int_equal(s.state, CTL_SEQ_HELIX);
    t = until_wanted(&s, t + DT, &o);
    ctl_seq_submitted(&s);
    for (; s.state == CTL_SEQ_HELIX; t += DT)
        ctl_seq_advance(&s, t, &o);
    m = plant(&o.reference);
    assert_false(ctl_seq_measured(&s, t, true, &o.desired, &m, &up));
    hx_assert_near(s.outer.offset.x_mm, 0.0, 0.0);
}

/* Without a camera each target is given up once; the helix is one target:
 * it asks once, not every cycle of it. */
static void no_camera_is_one_try_per_target(void **state)
{
    (void)state;
    ctl_config c = config(CTL_MODE_HELIX);
    c.helix_s = 2.0f;
    ctl_seq s;
    ctl_seq_out o;
    assert_int_equal(ctl_seq_init(&s, &c, &c.geom.home, true, 0.0), HX_OK);
    int asked = 0, on_helix = 0;
    double t = 0.0;
    for (long k = 0; k < 200000; k++, t += DT) {
        ctl_seq_advance(&s, t, &o);
        if (o.done)
            break;
        if (o.want_measurement) {
            asked++;
            on_helix += s.state == CTL_SEQ_HELIX;
            ctl_seq_no_camera(&s, t);
        }
    }
    assert_true(o.done);
    assert_int_equal(asked, 2); /* the helix's start, then the helix */
    assert_int_equal(on_helix, 1);
    /* the move, its settle time before the (wanted) first measurement, the
     * helix, its hold: nothing waited for a camera (each of the four may end
     * a cycle after its time, which sums of DT reach a little late) */
    hx_assert_near(t, c.duration_s + c.outer_settle_s + c.helix_s + c.settle_s, 4 * DT);

    c = config(CTL_MODE_SWEEP);
    c.sweep_count = 4;
    assert_int_equal(ctl_seq_init(&s, &c, &c.geom.home, true, 0.0), HX_OK);
    asked = 0;
    o.done = false;
    t = 0.0;
    for (long k = 0; k < 200000 && !o.done; k++, t += DT) {
        ctl_seq_advance(&s, t, &o);
        if (o.want_measurement) {
            asked++;
            ctl_seq_no_camera(&s, t);
        }
    }
    assert_true(o.done);
    assert_int_equal(asked, 4);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(p2p_without_vision_is_move_then_settle),
    cmocka_unit_test(p2p_hybrid_cancels_the_bias),
    cmocka_unit_test(sweep_visits_every_point_in_order),
    cmocka_unit_test(failed_camera_leaves_each_target_pid_only),
    cmocka_unit_test(helix_runs_its_time_and_ends_at_its_top),
    cmocka_unit_test(helix_hybrid_measures_while_moving),
    cmocka_unit_test(late_reply_is_not_taken),
    cmocka_unit_test(no_camera_is_one_try_per_target),
};

HX_TEST_MAIN("ctl_seq", tests)
