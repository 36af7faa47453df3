/* Tests of the rigid-model adjustment (lib/src/rigid.c) on synthetic scenes
 * whose truth is known: exact recovery without noise, error against the
 * truth before and after on many noisy, miscalibrated scenes, optimality
 * checked by finite differences, and the covariance against the spread over
 * repeated noise draws. */
#include "hx_test.h"

#include "hexavis/linalg.h"
#include "hexavis/markers.h"
#include "hexavis/rigid.h"
#include "hexavis/status.h"

#include "../support/scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Draw scene number `seed` (seeds start at 1, as in the bench). */
static void draw_scene(const scene_config *sc, const hx_marker_layout *lay, uint64_t seed,
                       scene *out)
{
    hx_prng rng;
    hx_prng_seed(&rng, seed);
    while (scene_make(sc, lay, &rng, out) != 0) {
    }
}

static scene_config exact_config(float noise_px)
{
    scene_config c = scene_default_config();
    c.pixel_noise_px = noise_px;
    c.baseline_err_frac = 0.0f;
    c.focal_err_frac = 0.0f;
    c.principal_err_px = 0.0f;
    return c;
}

/* Angle of R_a R_bᵀ, rad. */
static double rot_err_rad(const hx_mat3 *a, const hx_mat3 *b)
{
    hx_mat3 bt = hx_mat3_transpose(b);
    hx_mat3 d = hx_mat3_mul(a, &bt);
    return hx_vec3_norm(hx_linalg_mat3_to_rotvec(&d));
}

static void default_config_is_documented(void **state)
{
    (void)state;
    hx_rigid_config c = hx_rigid_default_config();
    assert_int_equal(c.max_iterations, 20);
    assert_true(c.step_tol_mm == 1e-3f);
    assert_true(c.lm_lambda == 1e-3f);
    assert_false(c.sigma_from_residual);
    assert_true(c.pixel_sigma_px == 0.3f);
}

/* With exact pixels and calibration the truth is the minimum (cost 0).
 * The tolerance: float holds 800 mm to 6e-5 mm and a pixel coordinate near
 * 600 to 6e-5 px; 6e-5 px of disparity is 3e-4 mm of depth at 800 mm
 * (dZ = Z² / (f B) d), so 1e-3 mm leaves a 3x margin for the rounding of
 * the scene's own projection and of the fit. */
static void exact_recovery_without_noise(void **state)
{
    (void)state;
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = exact_config(0.0f);
    hx_rigid_config cfg = hx_rigid_default_config();
    double worst_mm = 0, worst_rad = 0;
    for (uint64_t seed = 1; seed <= 100; seed++) {
        scene s;
        draw_scene(&sc, &lay, seed, &s);
        hx_rigid_result r;
        assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, s.obs, &r), HX_OK);
        assert_true(r.converged);
        assert_true(r.iterations >= 1 && r.iterations <= cfg.max_iterations);
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            double e = hx_vec3_dist(r.markers.p_mm[i], s.truth.p_mm[i]);
            worst_mm = fmax(worst_mm, e);
            hx_assert_near(e, 0.0, 1e-3);
        }
        hx_assert_near(hx_vec3_dist(r.plate_in_cam.t, s.plate_in_cam.t), 0.0, 1e-3);
        /* 1e-3 mm at the 40 mm marker radius is 2.5e-5 rad. */
        double er = rot_err_rad(&r.plate_in_cam.R, &s.plate_in_cam.R);
        worst_rad = fmax(worst_rad, er);
        hx_assert_near(er, 0.0, 2.5e-5);
        hx_assert_near(r.rms_px, 0.0, 1e-3);
    }
    printf("exact: worst marker error %.2e mm, worst rotation error %.2e rad\n", worst_mm,
           worst_rad);
}

/* A layout that is neither centred nor planar: the method is general. */
static void exact_recovery_general_layout(void **state)
{
    (void)state;
    hx_marker_layout lay = {{{10, 5, 0}, {45, -10, 8}, {-20, 30, -5}, {-15, -35, 12}}};
    scene_config sc = exact_config(0.0f);
    hx_rigid_config cfg = hx_rigid_default_config();
    for (uint64_t seed = 1; seed <= 20; seed++) {
        scene s;
        draw_scene(&sc, &lay, seed, &s);
        hx_rigid_result r;
        assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, s.obs, &r), HX_OK);
        for (int i = 0; i < HX_MARKER_COUNT; i++)
            hx_assert_near(hx_vec3_dist(r.markers.p_mm[i], s.truth.p_mm[i]), 0.0, 1e-3);
        hx_assert_near(hx_vec3_dist(r.plate_in_cam.t, s.plate_in_cam.t), 0.0, 1e-3);
    }
}

/* The default scenes (400-800 mm, 0.3 px, 1 % baseline and focal errors,
 * 2 px principal point), then each error source alone, seeds 1..300.
 * Measured ratios fitted / raw (printed): default 0.91 (markers) and 0.89
 * (plate position); pixel noise alone 0.62 and 0.47; calibration error
 * alone 0.94 and 0.94.  The rigid model averages pixel noise but removes
 * little of a calibration error.  Bounds leave a margin of 0.04-0.08. */
typedef struct error_stats {
    double raw_mm, fit_mm, raw_blue_mm, fit_blue_mm, raw_j, fit_j;
    double mean_iterations;
    int max_iterations;
} error_stats;

static error_stats scene_errors(const scene_config *sc, int n)
{
    hx_marker_layout lay = hx_marker_default_layout();
    hx_markers_cost_config jc = hx_markers_default_cost_config(&lay);
    hx_rigid_config cfg = hx_rigid_default_config();
    error_stats st = {0};
    for (uint64_t seed = 1; seed <= (uint64_t)n; seed++) {
        scene s;
        draw_scene(sc, &lay, seed, &s);
        hx_marker_set raw;
        for (int i = 0; i < HX_MARKER_COUNT; i++)
            assert_int_equal(hx_stereo_triangulate(&s.calib_rig, &s.obs[i], &raw.p_mm[i]), HX_OK);
        hx_rigid_result r;
        assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, s.obs, &r), HX_OK);
        st.raw_mm += scene_mean_error_mm(&raw, &s.truth);
        st.fit_mm += scene_mean_error_mm(&r.markers, &s.truth);
        st.raw_blue_mm += hx_vec3_dist(raw.p_mm[HX_MARKER_BLUE], s.truth.p_mm[HX_MARKER_BLUE]);
        st.fit_blue_mm += hx_vec3_dist(r.plate_in_cam.t, s.plate_in_cam.t);
        /* The adjusted set has the layout's exact shape: J ~ 0, up to the
         * rounding of coordinates near 800 mm (ulp 6e-5 mm) in its four
         * terms. */
        hx_markers_errors je, jr;
        assert_int_equal(hx_markers_evaluate(&jc, &r.markers, &je), HX_OK);
        assert_int_equal(hx_markers_evaluate(&jc, &raw, &jr), HX_OK);
        hx_assert_near(je.cost, 0.0, 5e-4);
        st.fit_j += je.cost;
        st.raw_j += jr.cost;
        st.mean_iterations += r.iterations;
        if (r.iterations > st.max_iterations)
            st.max_iterations = r.iterations;
    }
    st.mean_iterations /= n;
    st.raw_mm /= n;
    st.fit_mm /= n;
    st.raw_blue_mm /= n;
    st.fit_blue_mm /= n;
    st.raw_j /= n;
    st.fit_j /= n;
    return st;
}

static void print_stats(const char *name, const error_stats *st)
{
    printf("%s: mean marker error %.3f -> %.3f mm (x%.2f), blue %.3f -> %.3f mm (x%.2f), "
           "J %.3f -> %.1e, iterations %.2f (max %d)\n",
           name, st->raw_mm, st->fit_mm, st->fit_mm / st->raw_mm, st->raw_blue_mm,
           st->fit_blue_mm, st->fit_blue_mm / st->raw_blue_mm, st->raw_j, st->fit_j,
           st->mean_iterations, st->max_iterations);
}

static void reduces_error_on_default_scenes(void **state)
{
    (void)state;
    scene_config sc = scene_default_config();
    error_stats st = scene_errors(&sc, 300);
    print_stats("default scenes", &st);
    assert_true(st.fit_mm < 0.95 * st.raw_mm);
    assert_true(st.fit_blue_mm < 0.95 * st.raw_blue_mm);
    /* Newton converges in ~4 (measured 3.9, at most 13); Gauss-Newton (the
     * solver without its Newton step) needs 5.7 where it converges and
     * leaves 5 % unconverged after 20. */
    assert_true(st.mean_iterations < 5.0);
}

/* lm_lambda = 0 is undamped Newton, not Gauss-Newton: on the default
 * scenes it converges everywhere, about as fast as the default damping
 * (measured 3.9 iterations on average either way; Gauss-Newton alone 5.7,
 * with 5 % unconverged after 20), and to the same minimum. */
static void undamped_start_is_newton(void **state)
{
    (void)state;
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = scene_default_config();
    hx_rigid_config def = hx_rigid_default_config(), zero = def;
    zero.lm_lambda = 0.0f;
    double iterations = 0.0;
    const int n = 300;
    for (uint64_t seed = 1; seed <= (uint64_t)n; seed++) {
        scene s;
        draw_scene(&sc, &lay, seed, &s);
        hx_rigid_result a, b;
        assert_int_equal(hx_rigid_solve(&def, &s.calib_rig, &lay, s.obs, &a), HX_OK);
        assert_int_equal(hx_rigid_solve(&zero, &s.calib_rig, &lay, s.obs, &b), HX_OK);
        iterations += b.iterations;
        /* Both stop within a few step tolerances of the minimum. */
        for (int i = 0; i < HX_MARKER_COUNT; i++)
            hx_assert_near(hx_vec3_dist(a.markers.p_mm[i], b.markers.p_mm[i]), 0.0, 1e-2);
    }
    printf("lm_lambda = 0: iterations %.2f\n", iterations / n);
    assert_true(iterations / n < 5.0);
}

static void averages_pixel_noise(void **state)
{
    (void)state;
    scene_config sc = exact_config(0.3f);
    error_stats st = scene_errors(&sc, 300);
    print_stats("pixel noise only", &st);
    assert_true(st.fit_mm < 0.7 * st.raw_mm);
    assert_true(st.fit_blue_mm < 0.55 * st.raw_blue_mm);
}

static void cannot_remove_calibration_error(void **state)
{
    (void)state;
    scene_config sc = scene_default_config();
    sc.pixel_noise_px = 0.0f;
    error_stats st = scene_errors(&sc, 300);
    print_stats("calibration error only", &st);
    /* Honest bounds both ways: a little better than raw, far from zero. */
    assert_true(st.fit_mm < st.raw_mm);
    assert_true(st.fit_mm > 0.8 * st.raw_mm);
}

/* Independent of the solver's derivatives: at the answer, moving the pose a
 * little along any of its six coordinates does not lower the pixel cost
 * (computed here in double), and the cost's slope there is small next to
 * its curvature. */
static double pixel_cost(const hx_stereo_rig *rig, const hx_marker_layout *lay,
                         const hx_xform *T, const hx_stereo_obs *obs)
{
    double c = 0;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_vec3 p = hx_xform_apply(T, lay->p_plate_mm[i]);
        double X = p.x, Y = p.y, Z = p.z;
        double ul = rig->fx_px * X / Z + rig->cx_px, vl = rig->fy_px * Y / Z + rig->cy_px;
        double ur = rig->fx_px * (X - rig->baseline_mm) / Z + rig->cx_right_px;
        c += (obs[i].ul_px - ul) * (obs[i].ul_px - ul) + (obs[i].vl_px - vl) * (obs[i].vl_px - vl) +
             (obs[i].ur_px - ur) * (obs[i].ur_px - ur);
    }
    return c;
}

static void answer_is_a_minimum(void **state)
{
    (void)state;
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = scene_default_config();
    hx_rigid_config cfg = hx_rigid_default_config();
    double worst[6] = {0};
    for (uint64_t seed = 1; seed <= 50; seed++) {
        scene s;
        draw_scene(&sc, &lay, seed, &s);
        hx_rigid_result r;
        assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, s.obs, &r), HX_OK);
        double c0 = pixel_cost(&s.calib_rig, &lay, &r.plate_in_cam, s.obs);
        hx_assert_near(sqrt(c0 / 12.0), r.rms_px, 1e-4);
        for (int k = 0; k < 6; k++) {
            double c[2];
            for (int j = 0; j < 2; j++) {
                float d[6] = {0};
                /* A third of a standard deviation or less, so that the
                 * cost's cubic term (large in the tilt) stays small, yet a
                 * cost change far above float's rounding of the pose. */
                static const float step[6] = {0.005f, 0.005f, 0.005f, 0.03f, 0.03f, 0.3f};
                d[k] = (j ? 1.0f : -1.0f) * step[k];
                hx_xform T = r.plate_in_cam;
                hx_mat3 dR = hx_linalg_rotvec_to_mat3(hx_vec3_make(d[0], d[1], d[2]));
                T.R = hx_mat3_mul(&dR, &T.R);
                T.t = hx_vec3_add(T.t, hx_vec3_make(d[3], d[4], d[5]));
                c[j] = pixel_cost(&s.calib_rig, &lay, &T, s.obs);
                assert_true(c[j] > c0);
            }
            /* The parabola through the three has its vertex within 3 % of
             * the step from the answer (1.5e-4 rad in the tilt, under 1 %
             * of its standard deviation; Gauss-Newton stopped early is off
             * by ten times that).  Measured worst: 0.03. */
            double curv = c[0] + c[1] - 2.0 * c0, slope = c[1] - c[0];
            worst[k] = fmax(worst[k], fabs(slope) / curv);
            assert_true(fabs(slope) <= 0.06 * curv);
        }
    }
    printf("minimum: worst |slope| / curvature %.3g %.3g %.3g (w) %.3g %.3g %.3g (t)\n",
           worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]);
}

/* Exact calibration, known 0.3 px noise: σ² (JᵀJ)⁻¹ must predict the spread
 * of the answer over noise draws.  With 1500 draws the sample standard
 * deviation is itself good to ~2 %, so 0.85-1.15 (tighter than the 0.7-1.4
 * asked for) leaves room only for the problem's non-linearity; measured
 * 0.98-1.05 on all six coordinates of three poses. */
static void covariance_predicts_spread(void **state)
{
    (void)state;
    enum { DRAWS = 1500 };
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = exact_config(0.0f);
    hx_rigid_config cfg = hx_rigid_default_config();
    const float sigma = 0.3f;
    cfg.pixel_sigma_px = sigma;
    hx_rigid_config cfg_est = cfg;
    cfg_est.sigma_from_residual = true;
    const uint64_t seeds[3] = {1, 2, 5};
    for (int sidx = 0; sidx < 3; sidx++) {
        scene s;
        draw_scene(&sc, &lay, seeds[sidx], &s);
        hx_prng rng;
        hx_prng_seed(&rng, 1000 + seeds[sidx]);
        double sum[6] = {0}, sum2[6] = {0}, pred_var[6] = {0}, sigma2_est = 0;
        for (int d = 0; d < DRAWS; d++) {
            hx_stereo_obs obs[HX_MARKER_COUNT];
            for (int i = 0; i < HX_MARKER_COUNT; i++) {
                obs[i] = s.obs[i];
                obs[i].ul_px += sigma * hx_prng_normal(&rng);
                obs[i].vl_px += sigma * hx_prng_normal(&rng);
                obs[i].ur_px += sigma * hx_prng_normal(&rng);
            }
            hx_rigid_result r, re;
            assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, obs, &r), HX_OK);
            assert_int_equal(hx_rigid_solve(&cfg_est, &s.calib_rig, &lay, obs, &re), HX_OK);
            sigma2_est += (double)re.sigma_px * re.sigma_px;
            /* Error as (rotation vector of R Rtrueᵀ, t - t_true), the
             * covariance's own coordinates. */
            hx_mat3 rt = hx_mat3_transpose(&s.plate_in_cam.R);
            hx_mat3 dR = hx_mat3_mul(&r.plate_in_cam.R, &rt);
            hx_vec3 w = hx_linalg_mat3_to_rotvec(&dR);
            hx_vec3 dt = hx_vec3_sub(r.plate_in_cam.t, s.plate_in_cam.t);
            double e[6] = {w.x, w.y, w.z, dt.x, dt.y, dt.z};
            for (int k = 0; k < 6; k++) {
                sum[k] += e[k];
                sum2[k] += e[k] * e[k];
                pred_var[k] += r.cov[k][k];
            }
        }
        printf("pose at z = %.0f mm:\n", s.plate_in_cam.t.z);
        for (int k = 0; k < 6; k++) {
            double mean = sum[k] / DRAWS;
            double emp = sqrt(sum2[k] / DRAWS - mean * mean);
            double pred = sqrt(pred_var[k] / DRAWS);
            printf("  %s%c: predicted sd %.4g, empirical sd %.4g (x%.3f), bias %.3g %s\n",
                   k < 3 ? "w" : "t", "xyzxyz"[k], pred, emp, emp / pred, mean,
                   k < 3 ? "rad" : "mm");
            /* Translation as the brief asks; rotation as well, where the
             * tilt's non-linearity is largest. */
            assert_true(emp / pred > 0.85 && emp / pred < 1.15);
            /* The ML estimate is nearly unbiased: measured at most 0.09 of a
             * standard deviation (the mean's own scatter is 1/sqrt(1500) =
             * 0.026 of one). */
            assert_true(fabs(mean) < 0.15 * pred);
        }
        /* σ² from the residual, 12 - 6 degrees of freedom, is unbiased:
         * its mean over the draws matches 0.09 px² (its own scatter is
         * sqrt(2/6)/sqrt(1500) = 1.5 %). */
        printf("  sigma^2 from residual: mean %.4f px^2 (true %.4f)\n", sigma2_est / DRAWS,
               (double)sigma * sigma);
        hx_assert_near(sigma2_est / DRAWS, (double)sigma * sigma, 0.06 * sigma * sigma);
    }
}

static void rejects_bad_input(void **state)
{
    (void)state;
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = scene_default_config();
    scene s;
    draw_scene(&sc, &lay, 1, &s);
    hx_rigid_config cfg = hx_rigid_default_config();
    hx_rigid_result r;
    const hx_stereo_rig *rig = &s.calib_rig;
    assert_int_equal(hx_rigid_solve(NULL, rig, &lay, s.obs, &r), HX_EINVAL);
    assert_int_equal(hx_rigid_solve(&cfg, NULL, &lay, s.obs, &r), HX_EINVAL);
    assert_int_equal(hx_rigid_solve(&cfg, rig, NULL, s.obs, &r), HX_EINVAL);
    assert_int_equal(hx_rigid_solve(&cfg, rig, &lay, NULL, &r), HX_EINVAL);
    assert_int_equal(hx_rigid_solve(&cfg, rig, &lay, s.obs, NULL), HX_EINVAL);

    hx_rigid_config c = cfg;
    c.max_iterations = 0;
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_EINVAL);
    c = cfg;
    c.step_tol_mm = 0.0f;
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_EINVAL);
    c = cfg;
    c.lm_lambda = -1.0f;
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_EINVAL);
    c = cfg;
    c.pixel_sigma_px = 0.0f;
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_EINVAL);
    c.sigma_from_residual = true; /* then pixel_sigma_px is unused */
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_OK);
    c = cfg;
    c.step_tol_mm = NAN;
    assert_int_equal(hx_rigid_solve(&c, rig, &lay, s.obs, &r), HX_ENONFINITE);

    hx_stereo_rig bad_rig = *rig;
    bad_rig.baseline_mm = 0.0f;
    assert_int_equal(hx_rigid_solve(&cfg, &bad_rig, &lay, s.obs, &r), HX_EINVAL);
    bad_rig = *rig;
    bad_rig.cy_px = INFINITY;
    assert_int_equal(hx_rigid_solve(&cfg, &bad_rig, &lay, s.obs, &r), HX_ENONFINITE);

    hx_stereo_obs obs[HX_MARKER_COUNT];
    memcpy(obs, s.obs, sizeof obs);
    obs[2].vl_px = NAN;
    assert_int_equal(hx_rigid_solve(&cfg, rig, &lay, obs, &r), HX_ENONFINITE);
    memcpy(obs, s.obs, sizeof obs);
    obs[3].ur_px = obs[3].ul_px + 1.0f; /* negative disparity */
    assert_int_equal(hx_rigid_solve(&cfg, rig, &lay, obs, &r), HX_EDISPARITY);
    obs[3].ur_px = obs[3].ul_px; /* zero disparity */
    assert_int_equal(hx_rigid_solve(&cfg, rig, &lay, obs, &r), HX_EDISPARITY);

    hx_marker_layout l = lay;
    l.p_plate_mm[1].x = INFINITY;
    assert_int_equal(hx_rigid_solve(&cfg, rig, &l, s.obs, &r), HX_ENONFINITE);
    /* Collinear markers: the rotation about their line is unobservable. */
    hx_marker_layout line = {{{0, 0, 0}, {40, 0, 0}, {-20, 0, 0}, {20, 0, 0}}};
    assert_int_equal(hx_rigid_solve(&cfg, rig, &line, s.obs, &r), HX_EDEGENERATE);
}

static void reports_no_convergence(void **state)
{
    (void)state;
    hx_marker_layout lay = hx_marker_default_layout();
    scene_config sc = scene_default_config();
    scene s;
    draw_scene(&sc, &lay, 1, &s);
    hx_rigid_config cfg = hx_rigid_default_config();
    cfg.max_iterations = 1; /* the start is millimetres off: one step is not enough */
    hx_rigid_result r;
    memset(&r, 0, sizeof r);
    r.converged = true;
    assert_int_equal(hx_rigid_solve(&cfg, &s.calib_rig, &lay, s.obs, &r), HX_ENOCONVERGE);
    assert_false(r.converged);
    assert_int_equal(r.iterations, 1);
    /* The last pose is still reported, with its covariance. */
    assert_true(hx_vec3_isfinite(r.plate_in_cam.t));
    assert_true(r.cov[5][5] > 0.0f);
    hx_assert_near(hx_vec3_dist(r.plate_in_cam.t, s.plate_in_cam.t), 0.0, 20.0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(default_config_is_documented),
    cmocka_unit_test(exact_recovery_without_noise),
    cmocka_unit_test(exact_recovery_general_layout),
    cmocka_unit_test(reduces_error_on_default_scenes),
    cmocka_unit_test(undamped_start_is_newton),
    cmocka_unit_test(averages_pixel_noise),
    cmocka_unit_test(cannot_remove_calibration_error),
    cmocka_unit_test(answer_is_a_minimum),
    cmocka_unit_test(covariance_predicts_spread),
    cmocka_unit_test(rejects_bad_input),
    cmocka_unit_test(reports_no_convergence),
};

HX_TEST_MAIN("rigid", tests)
