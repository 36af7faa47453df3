#include "hexavis/rigid.h"

#include "hexavis/linalg.h"
#include "hexavis/status.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define NPAR 6
#define NRES (3 * HX_MARKER_COUNT)
/* Steps up to this many step tolerances skip the cost test (see below). */
#define NEWTON_ZONE 10.0f

hx_rigid_config hx_rigid_default_config(void)
{
    hx_rigid_config c;
    c.max_iterations = 20;
    c.step_tol_mm = 1e-3f;
    c.lm_lambda = 1e-3f;
    c.sigma_from_residual = false;
    c.pixel_sigma_px = 0.3f;
    return c;
}

/* The local model of the cost at one pose, for r = obs - predicted and
 * x = (w, t): the cost sum r², g = Jᵀr, the Gauss-Newton matrix JᵀJ and the
 * full Hessian of cost/2, JᵀJ - sum r ∇²(predicted).
 *
 * The second-order term matters here.  Tilting a plate that faces the
 * cameras moves its image only through the markers' small depth changes
 * (about 10 px/rad at 600 mm), while the foreshortening it causes is
 * second order but with the plate's whole image size (~50 px) behind it;
 * with 0.3 px residuals the neglected term is comparable to JᵀJ in the tilt
 * directions, and measured Gauss-Newton overshoots and oscillates there
 * (this solver without its Newton step: 5.7 iterations on average on the
 * default scenes, 5 % still unconverged after 20).  With the exact Hessian
 * the method converges quadratically (3.9, none). */
typedef struct local_model {
    float jtj[NPAR * NPAR];
    float hess[NPAR * NPAR];
    float g[NPAR];
    float cost_px2;
} local_model;

static int evaluate(const hx_stereo_rig *rig, const hx_marker_layout *layout,
                    const hx_xform *T, const hx_stereo_obs *obs, local_model *lm)
{
    memset(lm, 0, sizeof *lm);
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_vec3 a = hx_mat3_mul_vec(&T->R, layout->p_plate_mm[i]);
        hx_vec3 p = hx_vec3_add(a, T->t);
        hx_stereo_obs pred;
        float jp[3][3];
        int rc = hx_stereo_project(rig, &p, &pred, jp);
        if (rc != HX_OK)
            return rc;
        float r[3] = {obs[i].ul_px - pred.ul_px, obs[i].vl_px - pred.vl_px,
                      obs[i].ur_px - pred.ur_px};
        /* dp/dx = [-[a]x | I]: exp([w]x) R q + t moves by w x a. */
        const float dp[3][NPAR] = {{0.0f, a.z, -a.y, 1.0f, 0.0f, 0.0f},
                                   {-a.z, 0.0f, a.x, 0.0f, 1.0f, 0.0f},
                                   {a.y, -a.x, 0.0f, 0.0f, 0.0f, 1.0f}};
        for (int k = 0; k < 3; k++) {
            float row[NPAR];
            for (int c = 0; c < NPAR; c++)
                row[c] = jp[k][0] * dp[0][c] + jp[k][1] * dp[1][c] + jp[k][2] * dp[2][c];
            for (int u = 0; u < NPAR; u++) {
                lm->g[u] += row[u] * r[k];
                for (int v = 0; v <= u; v++)
                    lm->jtj[u * NPAR + v] += row[u] * row[v];
            }
            lm->cost_px2 += r[k] * r[k];
        }
        /* M = sum_k r_k ∇²_p predicted_k: only the XZ, YZ and ZZ second
         * derivatives of f X / Z are non-zero. */
        float iz = 1.0f / p.z, iz2 = iz * iz;
        float mxz = -(r[0] + r[2]) * rig->fx_px * iz2;
        float myz = -r[1] * rig->fy_px * iz2;
        float mzz = 2.0f * iz2 * iz *
                    (rig->fx_px * (r[0] * p.x + r[2] * (p.x - rig->baseline_mm)) +
                     rig->fy_px * r[1] * p.y);
        const float M[3][3] = {{0.0f, 0.0f, mxz}, {0.0f, 0.0f, myz}, {mxz, myz, mzz}};
        float Mdp[3][NPAR];
        for (int j = 0; j < 3; j++)
            for (int c = 0; c < NPAR; c++)
                Mdp[j][c] = M[j][0] * dp[0][c] + M[j][1] * dp[1][c] + M[j][2] * dp[2][c];
        /* and exp's own curvature: ∂²p/∂w_m∂w_n = (e_m a_n + e_n a_m)/2 -
         * δ_mn a, contracted with c = Jpᵀ r. */
        float cv[3], aa[3] = {a.x, a.y, a.z};
        for (int j = 0; j < 3; j++)
            cv[j] = jp[0][j] * r[0] + jp[1][j] * r[1] + jp[2][j] * r[2];
        float ca = cv[0] * aa[0] + cv[1] * aa[1] + cv[2] * aa[2];
        for (int u = 0; u < NPAR; u++) {
            for (int v = 0; v <= u; v++) {
                float s = dp[0][u] * Mdp[0][v] + dp[1][u] * Mdp[1][v] + dp[2][u] * Mdp[2][v];
                if (u < 3)
                    s += 0.5f * (cv[u] * aa[v] + cv[v] * aa[u]) - (u == v ? ca : 0.0f);
                lm->hess[u * NPAR + v] -= s;
            }
        }
    }
    for (int u = 0; u < NPAR; u++) {
        for (int v = 0; v <= u; v++) {
            lm->hess[u * NPAR + v] += lm->jtj[u * NPAR + v];
            lm->hess[v * NPAR + u] = lm->hess[u * NPAR + v];
            lm->jtj[v * NPAR + u] = lm->jtj[u * NPAR + v];
        }
    }
    return HX_OK;
}

/* One damped step from T: solve (M + lambda diag(JᵀJ)) d = g, with M the
 * Hessian or JᵀJ (Marquardt's scaling uses JᵀJ's diagonal, which unlike the
 * Hessian's is never negative), and try T' = (exp([dw]x) R, t + dt).
 * Returns whether the step is taken, with the new pose, its model and a
 * bound on how far it moved a marker. */
static bool try_step(const hx_stereo_rig *rig, const hx_marker_layout *layout,
                     const hx_stereo_obs *obs, const float *M, const local_model *cur,
                     float lambda, float reach_mm, float zone_mm, const hx_xform *T,
                     hx_xform *Tn, local_model *trial, float *move_mm)
{
    float A[NPAR * NPAR], step[NPAR];
    memcpy(A, M, sizeof A);
    for (int k = 0; k < NPAR; k++)
        A[k * NPAR + k] += lambda * cur->jtj[k * NPAR + k];
    if (hx_linalg_spd_solve(A, cur->g, step, NPAR) != HX_OK)
        return false;
    hx_vec3 dw = hx_vec3_make(step[0], step[1], step[2]);
    hx_vec3 dt = hx_vec3_make(step[3], step[4], step[5]);
    *move_mm = hx_vec3_norm(dt) + hx_vec3_norm(dw) * reach_mm;
    hx_mat3 dR = hx_linalg_rotvec_to_mat3(dw);
    Tn->R = hx_mat3_mul(&dR, &T->R);
    Tn->t = hx_vec3_add(T->t, dt);
    if (evaluate(rig, layout, Tn, obs, trial) != HX_OK)
        return false;
    /* Near the answer the cost comparison is worthless before the step
     * is: rounding of the twelve residuals (~3e-5 px each) moves the float
     * cost by ~1e-4 px², while the tilt is so weakly seen that a 5e-5 rad
     * error in it costs only ~1e-6 px².  So a step too short to do harm
     * (zone_mm) is taken on the model's word; longer ones must lower the
     * cost. */
    return trial->cost_px2 <= cur->cost_px2 || *move_mm <= zone_mm;
}

static int check_inputs(const hx_rigid_config *cfg, const hx_stereo_rig *rig,
                        const hx_marker_layout *layout, const hx_stereo_obs *obs)
{
    if (!isfinite(cfg->step_tol_mm) || !isfinite(cfg->lm_lambda) ||
        (!cfg->sigma_from_residual && !isfinite(cfg->pixel_sigma_px)))
        return HX_ENONFINITE;
    if (cfg->max_iterations < 1 || !(cfg->step_tol_mm > 0.0f) ||
        !(cfg->lm_lambda >= 0.0f) ||
        (!cfg->sigma_from_residual && !(cfg->pixel_sigma_px > 0.0f)))
        return HX_EINVAL;
    int rc = hx_stereo_check_rig(rig);
    if (rc != HX_OK)
        return rc;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        if (!hx_vec3_isfinite(layout->p_plate_mm[i]) || !isfinite(obs[i].ul_px) ||
            !isfinite(obs[i].vl_px) || !isfinite(obs[i].ur_px))
            return HX_ENONFINITE;
    }
    return HX_OK;
}

int hx_rigid_solve(const hx_rigid_config *cfg, const hx_stereo_rig *rig,
                   const hx_marker_layout *layout,
                   const hx_stereo_obs obs[HX_MARKER_COUNT], hx_rigid_result *out)
{
    if (cfg == NULL || rig == NULL || layout == NULL || obs == NULL || out == NULL)
        return HX_EINVAL;
    int rc = check_inputs(cfg, rig, layout, obs);
    if (rc != HX_OK)
        return rc;

    hx_vec3 raw[HX_MARKER_COUNT];
    float reach_mm = 0.0f; /* how far a marker is from the rotation centre */
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        rc = hx_stereo_triangulate(rig, &obs[i], &raw[i]);
        if (rc != HX_OK)
            return rc;
        reach_mm = fmaxf(reach_mm, hx_vec3_norm(layout->p_plate_mm[i]));
    }
    hx_xform T;
    rc = hx_linalg_rigid_fit(layout->p_plate_mm, raw, NULL, HX_MARKER_COUNT, &T);
    if (rc != HX_OK)
        return rc;

    local_model ne, trial;
    if (evaluate(rig, layout, &T, obs, &ne) != HX_OK)
        return HX_EDEGENERATE; /* a wild fit put a marker behind the rig */

    float lambda = cfg->lm_lambda;
    const float zone_mm = NEWTON_ZONE * cfg->step_tol_mm;
    bool converged = false;
    int iter = 0;
    while (iter < cfg->max_iterations && !converged) {
        iter++;
        hx_xform Tn;
        float move_mm;
        /* Newton first; where its Hessian is indefinite or its step fails
         * (far from the answer, where the tilt's cost is not convex), the
         * Gauss-Newton step, which always points downhill. */
        if (try_step(rig, layout, obs, ne.hess, &ne, lambda, reach_mm, zone_mm, &T, &Tn,
                     &trial, &move_mm) ||
            try_step(rig, layout, obs, ne.jtj, &ne, lambda, reach_mm, zone_mm, &T, &Tn,
                     &trial, &move_mm)) {
            T = Tn;
            ne = trial;
            lambda *= 0.1f;
            if (move_mm <= cfg->step_tol_mm)
                converged = true;
        } else {
            lambda = lambda > 0.0f ? 10.0f * lambda : 1e-3f;
        }
    }

    float sigma = cfg->sigma_from_residual
                      ? sqrtf(ne.cost_px2 / (float)(NRES - NPAR))
                      : cfg->pixel_sigma_px;
    float inv[NPAR * NPAR];
    if (hx_linalg_spd_inverse(ne.jtj, inv, NPAR) != HX_OK)
        return HX_EDEGENERATE;
    for (int u = 0; u < NPAR; u++)
        for (int v = 0; v < NPAR; v++)
            out->cov[u][v] = sigma * sigma * inv[u * NPAR + v];
    out->plate_in_cam = T;
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        out->markers.p_mm[i] = hx_xform_apply(&T, layout->p_plate_mm[i]);
    out->sigma_px = sigma;
    out->rms_px = sqrtf(ne.cost_px2 / (float)NRES);
    out->iterations = iter;
    out->converged = converged;
    return converged ? HX_OK : HX_ENOCONVERGE;
}
