#include "hexavis/kinematics.h"

#include "hexavis/ini.h"

#include "hexavis/pose.h"
#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#define N HX_KIN_ARMS
#define PI_F 3.14159265358979f

/* Where the pairs sit: base pair k (arms 2k+1, 2k+2) is centred on azimuth
 * 120° k, plate pair m (joints C_{2m+2}, C_{2m+3}) on 60° + 120° m. */
static float pair_azimuth(int k)
{
    return (2.0f * PI_F / 3.0f) * (float)k;
}

/* Everything about arm i that does not depend on the pose. */
typedef struct arm_fixed {
    hx_vec3 a;  /* A_i, {O} */
    hx_vec3 w;  /* horizontal direction of the arm at θ = 0 */
    hx_vec3 u;  /* rotation axis, w × z */
    hx_vec3 c;  /* C_i in {P} */
} arm_fixed;

/* All six at once, so that the pair angles are worked out once per call. */
static void arms_setup(const hx_kin_geometry *g, arm_fixed f[N])
{
    /* A_i: sign -1 for the first arm of a pair, +1 for the second.  C_i:
     * arm 2k+1 (i = 2k) leans towards the plate pair before its base pair,
     * arm 2k+2 towards the one after, so C1 and C2 straddle +X_P at
     * ±(60° - half-spacing angle). */
    float base_half = asinf(0.5f * g->base_pair_spacing_mm / g->base_radius_mm);
    float plate_off =
        PI_F / 3.0f - asinf(0.5f * g->plate_pair_spacing_mm / g->plate_radius_mm);
    for (int i = 0; i < N; i++) {
        float ab = pair_azimuth(i / 2) + ((i & 1) ? base_half : -base_half);
        float ap = pair_azimuth(i / 2) + ((i & 1) ? plate_off : -plate_off);
        float aw = g->arm_azimuth_rad[i];
        f[i].a = hx_vec3_make(g->base_radius_mm * cosf(ab), g->base_radius_mm * sinf(ab), 0.0f);
        f[i].w = hx_vec3_make(cosf(aw), sinf(aw), 0.0f);
        f[i].u = hx_vec3_make(f[i].w.y, -f[i].w.x, 0.0f);
        f[i].c = hx_vec3_make(g->plate_radius_mm * cosf(ap), g->plate_radius_mm * sinf(ap), 0.0f);
    }
}

/* Arm direction a(θ) = cos θ w + sin θ z and its derivative n(θ) = u × a. */
static hx_vec3 arm_dir(const arm_fixed *f, float ct, float st)
{
    return hx_vec3_make(ct * f->w.x, ct * f->w.y, st);
}
static hx_vec3 arm_normal(const arm_fixed *f, float ct, float st)
{
    return hx_vec3_make(-st * f->w.x, -st * f->w.y, ct);
}

/* Angle between two unit vectors, accurate at 0 as well (acos is not). */
static float unit_angle(hx_vec3 a, hx_vec3 b)
{
    return atan2f(hx_vec3_norm(hx_vec3_cross(a, b)), hx_vec3_dot(a, b));
}

int hx_kin_check_geometry(const hx_kin_geometry *g)
{
    if (g == NULL)
        return HX_EINVAL;
    const float scalars[] = {g->base_radius_mm, g->base_pair_spacing_mm, g->plate_radius_mm,
                             g->plate_pair_spacing_mm, g->arm_mm, g->rod_mm,
                             g->rod_cone_max_rad};
    for (size_t k = 0; k < sizeof scalars / sizeof scalars[0]; k++)
        if (!isfinite(scalars[k]))
            return HX_ENONFINITE;
    if (!hx_pose_is_finite(&g->home))
        return HX_ENONFINITE;
    for (int i = 0; i < N; i++) {
        if (!isfinite(g->arm_azimuth_rad[i]) || !isfinite(g->theta_min_rad[i]) ||
            !isfinite(g->theta_max_rad[i]) || !hx_vec3_isfinite(g->plate_socket_dir[i]) ||
            !hx_vec3_isfinite(g->arm_socket_dir[i]))
            return HX_ENONFINITE;
    }
    if (!(g->base_radius_mm > 0.0f) || !(g->plate_radius_mm > 0.0f) || !(g->arm_mm > 0.0f) ||
        !(g->rod_mm > 0.0f))
        return HX_EINVAL;
    if (!(g->base_pair_spacing_mm >= 0.0f) ||
        !(g->base_pair_spacing_mm < 2.0f * g->base_radius_mm) ||
        !(g->plate_pair_spacing_mm >= 0.0f) ||
        !(g->plate_pair_spacing_mm < 2.0f * g->plate_radius_mm))
        return HX_EINVAL;
    if (!(g->rod_cone_max_rad > 0.0f) || !(g->rod_cone_max_rad <= PI_F))
        return HX_EINVAL;
    for (int i = 0; i < N; i++) {
        if (!(g->theta_min_rad[i] < g->theta_max_rad[i]) || g->theta_min_rad[i] < -PI_F ||
            g->theta_max_rad[i] > PI_F)
            return HX_EINVAL;
        float np = hx_vec3_norm(g->plate_socket_dir[i]), na = hx_vec3_norm(g->arm_socket_dir[i]);
        if (fabsf(np - 1.0f) > 1e-3f || fabsf(na - 1.0f) > 1e-3f)
            return HX_EINVAL;
    }
    return HX_OK;
}

/* A 6x6 matrix factored in place as P A = L U by Gaussian elimination with
 * partial pivoting: U on and above the diagonal, the multipliers of L
 * below it, and the row swapped with row k at step k in perm[k].  Factored
 * once, it solves for any number of right-hand sides. */
typedef struct lu6 {
    float a[N][N];
    int perm[N];
} lu6;

/* HX_EDEGENERATE when a pivot falls below 1e-6 of the largest entry
 * (condition number beyond ~1e6: the answer would be noise in float). */
static int lu_factor(lu6 *lu)
{
    float (*a)[N] = lu->a;
    float scale = 0.0f;
    for (int r = 0; r < N; r++)
        for (int c = 0; c < N; c++) {
            float v = fabsf(a[r][c]);
            if (v > scale)  /* fmaxf's result, NaN skipped alike, without a call */
                scale = v;
        }
    if (!(scale > 0.0f) || !isfinite(scale))
        return HX_EDEGENERATE;
    for (int k = 0; k < N; k++) {
        int p = k;
        float colmax = 0.0f;
        for (int r = k; r < N; r++) {
            float v = fabsf(a[r][k]);
            if (v > colmax) {
                colmax = v;
                p = r;
            }
        }
        if (!(colmax > 1e-6f * scale))
            return HX_EDEGENERATE;
        lu->perm[k] = p;
        if (p != k) {
            for (int c = 0; c < N; c++) {
                float t = a[k][c];
                a[k][c] = a[p][c];
                a[p][c] = t;
            }
        }
        for (int r = k + 1; r < N; r++) {
            float m = a[r][k] / a[k][k];
            for (int c = k + 1; c < N; c++)
                a[r][c] -= m * a[k][c];
            a[r][k] = m;
        }
    }
    return HX_OK;
}

/* x = A⁻¹ b from the factors, for b already in the factors' row order
 * (P b); b is destroyed.  b[0..first-1] must be zero: the forward pass
 * would only subtract zeros there.  HX_EDEGENERATE on a non-finite x. */
static int lu_substitute(const lu6 *lu, float b[N], float x[N], int first)
{
    const float (*a)[N] = lu->a;
    /* row by row, the same subtractions in the same order as column by
     * column, with the sum kept in a register */
    for (int r = first + 1; r < N; r++) {
        float s = b[r];
        for (int k = first; k < r; k++)
            s -= a[r][k] * b[k];
        b[r] = s;
    }
    for (int k = N - 1; k >= 0; k--) {
        float s = b[k];
        for (int c = k + 1; c < N; c++)
            s -= a[k][c] * x[c];
        x[k] = s / a[k][k];
        if (!isfinite(x[k]))
            return HX_EDEGENERATE;
    }
    return HX_OK;
}

/* Solve A x = b once; lu->a is A on entry, b is destroyed. */
static int lu_solve(lu6 *lu, float b[N], float x[N])
{
    int rc = lu_factor(lu);
    if (rc != HX_OK)
        return rc;
    /* the swaps in order: L is stored in the final row order */
    for (int k = 0; k < N; k++) {
        int p = lu->perm[k];
        float t = b[k];
        b[k] = b[p];
        b[p] = t;
    }
    return lu_substitute(lu, b, x, 0);
}

/* inv = A⁻¹ column by column from one factorisation (a is not changed);
 * HX_EDEGENERATE when A is singular to float. */
static int mat6_inverse(float a[N][N], float inv[N][N])
{
    lu6 lu;
    memcpy(lu.a, a, sizeof lu.a);
    int rc = lu_factor(&lu);
    for (int col = 0; col < N && rc == HX_OK; col++) {
        /* P e_col: follow the 1 through the swaps */
        int one = col;
        for (int k = 0; k < N; k++)
            one = one == k ? lu.perm[k] : one == lu.perm[k] ? k : one;
        float e[N] = {0.0f}, x[N];
        e[one] = 1.0f;
        rc = lu_substitute(&lu, e, x, one);
        if (rc == HX_OK)
            for (int r = 0; r < N; r++)
                inv[r][col] = x[r];
    }
    return rc;
}

static float mat6_norm1(float a[N][N])
{
    float best = 0.0f;
    for (int c = 0; c < N; c++) {
        float s = 0.0f;
        for (int r = 0; r < N; r++)
            s += fabsf(a[r][c]);
        if (s > best)
            best = s;
    }
    return best;
}

/* The arm angle, the rod and everything the limits and the Jacobian need,
 * for one arm at one plate placement. */
typedef struct arm_state {
    hx_kin_arm_diag d;
    hx_vec3 rod_unit;  /* (C - B) / |C - B| */
    hx_vec3 rc;        /* R c_i, {O} */
    hx_vec3 tip_vel;   /* dB/dθ, mm/rad */
} arm_state;

/* cones: whether to work out the rod's angles to its sockets (left 0
 * otherwise, so that the cone check passes). */
static void solve_arm(const hx_kin_geometry *g, const arm_fixed *f, const hx_mat3 *R,
                      hx_vec3 p, int i, bool cones, arm_state *s)
{
    memset(s, 0, sizeof *s);
    s->rc = hx_mat3_mul_vec(R, f->c);
    hx_vec3 cpt = hx_vec3_add(p, s->rc);
    hx_vec3 d = hx_vec3_sub(cpt, f->a);
    float L = g->arm_mm, l = g->rod_mm;
    /* |d - L a(θ)|² = l²  <=>  e cos θ + f sin θ = gg (paper eq. 1's H). */
    float e = 2.0f * L * hx_vec3_dot(d, f->w);
    float ff = 2.0f * L * d.z;
    float gg = hx_vec3_dot(d, d) + (L - l) * (L + l);
    float rho = sqrtf(e * e + ff * ff);
    s->d.theta_rad = NAN;
    s->d.reach_margin = rho > 0.0f ? 1.0f - fabsf(gg) / rho : -INFINITY;
    if (!(s->d.reach_margin >= 0.0f)) {
        s->d.reason = HX_KIN_NO_SOLUTION;
        return;
    }
    float cr = gg / rho;
    if (cr > 1.0f)
        cr = 1.0f;
    else if (cr < -1.0f)
        cr = -1.0f;
    /* Of the two elbow positions, the one with the arm below the line
     * A->C, i.e. the tip out and down as in a Delta. */
    float th = atan2f(ff, e) - acosf(cr);
    if (th <= -PI_F)
        th += 2.0f * PI_F;
    else if (th > PI_F)
        th -= 2.0f * PI_F;
    s->d.theta_rad = th;

    float ct = cosf(th), st = sinf(th);
    hx_vec3 ad = arm_dir(f, ct, st), an = arm_normal(f, ct, st);
    hx_vec3 b = hx_vec3_add(f->a, hx_vec3_scale(ad, L));
    hx_vec3 r = hx_vec3_sub(cpt, b);
    float rn = hx_vec3_norm(r);
    s->rod_unit = hx_vec3_scale(r, 1.0f / rn);
    s->tip_vel = hx_vec3_scale(an, L);
    s->d.transmission = fabsf(hx_vec3_dot(s->rod_unit, an));

    s->d.limit_margin_rad = fminf(th - g->theta_min_rad[i], g->theta_max_rad[i] - th);
    if (cones) {
        hx_vec3 sp = hx_mat3_mul_vec(R, g->plate_socket_dir[i]);
        hx_vec3 sa = g->arm_socket_dir[i];
        hx_vec3 sa_o = hx_vec3_add(hx_vec3_add(hx_vec3_scale(ad, sa.x), hx_vec3_scale(an, sa.y)),
                                   hx_vec3_scale(f->u, sa.z));
        s->d.cone_plate_rad =
            unit_angle(s->rod_unit, hx_vec3_scale(sp, 1.0f / hx_vec3_norm(sp)));
        s->d.cone_arm_rad =
            unit_angle(s->rod_unit, hx_vec3_scale(sa_o, 1.0f / hx_vec3_norm(sa_o)));
        s->d.cone_margin_rad =
            g->rod_cone_max_rad - fmaxf(s->d.cone_plate_rad, s->d.cone_arm_rad);
    }
    if (s->d.limit_margin_rad < 0.0f)
        s->d.reason = HX_KIN_JOINT_LIMIT;
    else if (s->d.cone_margin_rad < 0.0f)
        s->d.reason = HX_KIN_ROD_CONE;
    else
        s->d.reason = HX_KIN_OK;
}

/* Rows of the inverse Jacobian, θ̇_i = (r̂·v + ((R c_i) × r̂)·ω) / (r̂·dB/dθ). */
static int inverse_jacobian(const arm_state st[N], float jinv[N][N])
{
    for (int i = 0; i < N; i++) {
        float den = hx_vec3_dot(st[i].rod_unit, st[i].tip_vel);
        if (!(fabsf(den) > 0.0f))
            return HX_EDEGENERATE;
        hx_vec3 m = hx_vec3_cross(st[i].rc, st[i].rod_unit);
        float k = 1.0f / den;
        jinv[i][0] = st[i].rod_unit.x * k;
        jinv[i][1] = st[i].rod_unit.y * k;
        jinv[i][2] = st[i].rod_unit.z * k;
        jinv[i][3] = m.x * k;
        jinv[i][4] = m.y * k;
        jinv[i][5] = m.z * k;
    }
    return HX_OK;
}

/* The rod line matrix S, rows [r̂ᵀ, (ρ × r̂)ᵀ / R_p] (R_p the plate radius,
 * so both halves are unitless and of order 1), and S⁻¹.  J⁻¹ is S with row
 * i divided by r̂·n and columns 3-5 multiplied by R_p, so one factorisation
 * of S gives both the conditioning and J.  HX_EDEGENERATE when S is
 * singular to float. */
static int line_matrix(const hx_kin_geometry *g, const arm_state st[N], float s[N][N],
                       float si[N][N])
{
    for (int r = 0; r < N; r++) {
        hx_vec3 m = hx_vec3_scale(hx_vec3_cross(st[r].rc, st[r].rod_unit),
                                  1.0f / g->plate_radius_mm);
        s[r][0] = st[r].rod_unit.x;
        s[r][1] = st[r].rod_unit.y;
        s[r][2] = st[r].rod_unit.z;
        s[r][3] = m.x;
        s[r][4] = m.y;
        s[r][5] = m.z;
    }
    return mat6_inverse(s, si);
}

/* 1 / (‖S‖₁ ‖S⁻¹‖₁).  J⁻¹'s own condition number would not see the six
 * arms stretching together, which scales every row alike, so the serial
 * side is left to the transmissions. */
static float inverse_condition(float s[N][N], float si[N][N])
{
    float k = mat6_norm1(s) * mat6_norm1(si);
    return isfinite(k) && k > 0.0f ? 1.0f / k : 0.0f;
}

/* J = (J⁻¹)⁻¹ from S⁻¹, in place: column i times r̂_i·n_i, rows 3-5 over
 * R_p.  HX_EDEGENERATE at a serial singularity (some r̂_i·n_i = 0). */
static int jacobian_from_line(const hx_kin_geometry *g, const arm_state st[N],
                              float si_to_jac[N][N])
{
    for (int c = 0; c < N; c++) {
        float den = hx_vec3_dot(st[c].rod_unit, st[c].tip_vel);
        if (!(fabsf(den) > 0.0f))
            return HX_EDEGENERATE;
        float rot = den / g->plate_radius_mm;
        for (int r = 0; r < N; r++)
            si_to_jac[r][c] *= r < 3 ? den : rot;
    }
    return HX_OK;
}

/* Checks the geometry and the pose, then solves every arm; *all_solved
 * says whether every arm has a solution. */
static int solve_all(const hx_kin_geometry *g, const hx_pose *pose, arm_state st[N],
                     hx_kin_diag *diag, bool *all_solved)
{
    *all_solved = false;
    int rc = hx_kin_check_geometry(g);
    if (rc != HX_OK)
        return rc;
    if (!hx_pose_is_finite(pose))
        return HX_ENONFINITE;
    hx_mat3 R = hx_rot_from_zyx(pose->alpha_rad, pose->beta_rad, pose->gamma_rad);
    hx_vec3 p = hx_vec3_make(pose->x_mm, pose->y_mm, pose->z_mm);
    arm_fixed f[N];
    arms_setup(g, f);
    /* A cone of π admits every rod direction (no angle exceeds it): then the
     * angles, two atan2f per arm, are only worth it to be reported. */
    bool cones = diag != NULL || g->rod_cone_max_rad < PI_F;
    int first = -1;
    bool solved = true;
    unsigned failed = 0;
    for (int i = 0; i < N; i++) {
        solve_arm(g, &f[i], &R, p, i, cones, &st[i]);
        if (st[i].d.reason != HX_KIN_OK) {
            failed |= 1u << i;
            if (first < 0)
                first = i;
        }
        if (st[i].d.reason == HX_KIN_NO_SOLUTION)
            solved = false;
        if (diag == NULL && first >= 0)
            return HX_EUNREACHABLE;
    }
    if (diag != NULL) {
        diag->failed_arms = failed;
        diag->first_arm = first;
        diag->reason = first >= 0 ? st[first].d.reason : HX_KIN_OK;
        diag->inv_cond = 0.0f;
        diag->min_transmission = INFINITY;
        for (int i = 0; i < N; i++) {
            diag->arm[i] = st[i].d;
            if (st[i].d.reason != HX_KIN_NO_SOLUTION &&
                st[i].d.transmission < diag->min_transmission)
                diag->min_transmission = st[i].d.transmission;
        }
        if (!solved)
            diag->min_transmission = 0.0f;
    }
    *all_solved = solved;
    return first >= 0 ? HX_EUNREACHABLE : HX_OK;
}

/* What hx_kin_inverse(), hx_kin_jacobian() and hx_kin_inverse_jacobian()
 * give, from one pass over the arms; NULL outputs are skipped.  diag is
 * filled whatever the result (its inv_cond whenever every arm has a
 * solution), the others on HX_OK only. */
static int inverse_and_jacobian(const hx_kin_geometry *g, const hx_pose *pose, float theta[N],
                                hx_kin_diag *diag, float *inv_cond, float jac_inv[N][N],
                                float jac[N][N])
{
    arm_state st[N];
    bool all_solved;
    int rc = solve_all(g, pose, st, diag, &all_solved);
    bool diag_cond = diag != NULL && all_solved;
    if (rc != HX_OK && !diag_cond)
        return rc;
    float s[N][N], si[N][N], cond = 0.0f;
    int line_rc = HX_EDEGENERATE;
    if (diag_cond || (rc == HX_OK && (inv_cond != NULL || jac != NULL))) {
        line_rc = line_matrix(g, st, s, si);
        if (line_rc == HX_OK)
            cond = inverse_condition(s, si);
    }
    if (diag_cond)
        diag->inv_cond = cond;
    if (rc != HX_OK)
        return rc;
    float ji[N][N];
    if (jac_inv != NULL) {
        rc = inverse_jacobian(st, ji);
        if (rc != HX_OK)
            return rc;
    }
    if (jac != NULL) {
        rc = line_rc != HX_OK ? line_rc : jacobian_from_line(g, st, si);
        if (rc != HX_OK)
            return rc;
        memcpy(jac, si, sizeof si);
    }
    if (jac_inv != NULL)
        memcpy(jac_inv, ji, sizeof ji);
    if (inv_cond != NULL)
        *inv_cond = cond;
    if (theta != NULL)
        for (int i = 0; i < N; i++)
            theta[i] = st[i].d.theta_rad;
    return HX_OK;
}

int hx_kin_inverse(const hx_kin_geometry *g, const hx_pose *pose, float theta_rad[HX_KIN_ARMS],
                   hx_kin_diag *diag)
{
    if (g == NULL || pose == NULL || theta_rad == NULL)
        return HX_EINVAL;
    return inverse_and_jacobian(g, pose, theta_rad, diag, NULL, NULL, NULL);
}

int hx_kin_jacobian(const hx_kin_geometry *g, const hx_pose *pose,
                    float jac_inv[HX_KIN_ARMS][HX_KIN_ARMS], float jac[HX_KIN_ARMS][HX_KIN_ARMS])
{
    if (g == NULL || pose == NULL || (jac_inv == NULL && jac == NULL))
        return HX_EINVAL;
    return inverse_and_jacobian(g, pose, NULL, NULL, NULL, jac_inv, jac);
}

int hx_kin_inverse_jacobian(const hx_kin_geometry *g, const hx_pose *pose,
                            float theta_rad[HX_KIN_ARMS], float *inv_cond,
                            float jac_inv[HX_KIN_ARMS][HX_KIN_ARMS],
                            float jac[HX_KIN_ARMS][HX_KIN_ARMS])
{
    if (g == NULL || pose == NULL)
        return HX_EINVAL;
    return inverse_and_jacobian(g, pose, theta_rad, NULL, inv_cond, jac_inv, jac);
}

int hx_kin_torques(const hx_kin_geometry *g, const hx_pose *pose,
                   const float wrench[HX_KIN_ARMS], float tau_nmm[HX_KIN_ARMS])
{
    if (g == NULL || pose == NULL || wrench == NULL || tau_nmm == NULL)
        return HX_EINVAL;
    for (int k = 0; k < N; k++)
        if (!isfinite(wrench[k]))
            return HX_ENONFINITE;
    float ji[N][N];
    int rc = hx_kin_jacobian(g, pose, ji, NULL);
    if (rc != HX_OK)
        return rc;
    /* τ = Jᵀ w = (J⁻¹)⁻ᵀ w: solve (J⁻¹)ᵀ τ = w rather than invert. */
    lu6 lu;
    float b[N];
    for (int r = 0; r < N; r++) {
        b[r] = wrench[r];
        for (int c = 0; c < N; c++)
            lu.a[r][c] = ji[c][r];
    }
    float t[N];
    rc = lu_solve(&lu, b, t);
    if (rc != HX_OK)
        return rc;
    memcpy(tau_nmm, t, sizeof t);
    return HX_OK;
}

hx_kin_config hx_kin_default_config(void)
{
    hx_kin_config c;
    c.max_iterations = 30;
    c.theta_tol_rad = 1e-5f;
    c.step_tol_mm = 1e-3f;
    c.step_tol_rad = 1e-5f;
    return c;
}

/* Rod-length residuals φ_i = |C_i - B_i| - l of a pose q = (x, y, z, α, β,
 * γ) for the given arm angles, their θ equivalents φ_i / (r̂·dB/dθ) and the
 * analytic Jacobian dφ/dq, and R(q) (kept for the answer's Euler angles).
 * Returns the largest |θ residual|, or +inf if the placement is not
 * finite. */
typedef struct fk_arm {
    hx_vec3 c;        /* C_i in {P} */
    hx_vec3 b;        /* B_i, fixed by θ_i */
    hx_vec3 tip_vel;  /* dB/dθ */
} fk_arm;

static float fk_eval(const hx_kin_geometry *g, const fk_arm arm[N], const float q[N],
                     float phi[N], float jq[N][N], hx_mat3 *rot)
{
    hx_mat3 R = hx_rot_from_zyx(q[3], q[4], q[5]);
    *rot = R;
    /* ω = E(α, β) (α̇, β̇, γ̇) for R = Rz(α) Ry(β) Rx(γ): the columns are z,
     * Rz(α) y and Rz(α) Ry(β) x. */
    float ca = cosf(q[3]), sa = sinf(q[3]), cb = cosf(q[4]), sb = sinf(q[4]);
    hx_vec3 e0 = hx_vec3_make(0.0f, 0.0f, 1.0f);
    hx_vec3 e1 = hx_vec3_make(-sa, ca, 0.0f);
    hx_vec3 e2 = hx_vec3_make(ca * cb, sa * cb, -sb);
    hx_vec3 p = hx_vec3_make(q[0], q[1], q[2]);
    float worst = 0.0f;
    for (int i = 0; i < N; i++) {
        hx_vec3 rc = hx_mat3_mul_vec(&R, arm[i].c);
        hx_vec3 r = hx_vec3_sub(hx_vec3_add(p, rc), arm[i].b);
        float rn = hx_vec3_norm(r);
        if (!isfinite(rn) || !(rn > 0.0f))
            return INFINITY;
        hx_vec3 ru = hx_vec3_scale(r, 1.0f / rn);
        phi[i] = rn - g->rod_mm;
        hx_vec3 m = hx_vec3_cross(rc, ru);
        jq[i][0] = ru.x;
        jq[i][1] = ru.y;
        jq[i][2] = ru.z;
        jq[i][3] = hx_vec3_dot(m, e0);
        jq[i][4] = hx_vec3_dot(m, e1);
        jq[i][5] = hx_vec3_dot(m, e2);
        float den = fabsf(hx_vec3_dot(ru, arm[i].tip_vel));
        float res = den > 0.0f ? fabsf(phi[i]) / den : INFINITY;
        if (!(res <= worst))
            worst = res;
    }
    return worst;
}

static float sumsq(const float v[N])
{
    float s = 0.0f;
    for (int i = 0; i < N; i++)
        s += v[i] * v[i];
    return s;
}

int hx_kin_forward(const hx_kin_geometry *g, const hx_kin_config *cfg,
                   const float theta_rad[HX_KIN_ARMS], const hx_pose *guess, hx_pose *out,
                   hx_kin_fk_result *result)
{
    if (g == NULL || cfg == NULL || theta_rad == NULL || out == NULL)
        return HX_EINVAL;
    int rc = hx_kin_check_geometry(g);
    if (rc != HX_OK)
        return rc;
    if (!isfinite(cfg->theta_tol_rad) || !isfinite(cfg->step_tol_mm) ||
        !isfinite(cfg->step_tol_rad))
        return HX_ENONFINITE;
    if (cfg->max_iterations < 1 || !(cfg->theta_tol_rad > 0.0f) || !(cfg->step_tol_mm > 0.0f) ||
        !(cfg->step_tol_rad > 0.0f))
        return HX_EINVAL;
    if (guess == NULL)
        guess = &g->home;
    if (!hx_pose_is_finite(guess))
        return HX_ENONFINITE;
    for (int i = 0; i < N; i++)
        if (!isfinite(theta_rad[i]))
            return HX_ENONFINITE;

    arm_fixed f[N];
    arms_setup(g, f);
    fk_arm arm[N];
    for (int i = 0; i < N; i++) {
        float ct = cosf(theta_rad[i]), st = sinf(theta_rad[i]);
        arm[i].c = f[i].c;
        arm[i].b = hx_vec3_add(f[i].a, hx_vec3_scale(arm_dir(&f[i], ct, st), g->arm_mm));
        arm[i].tip_vel = hx_vec3_scale(arm_normal(&f[i], ct, st), g->arm_mm);
    }
    float q[N] = {guess->x_mm,      guess->y_mm,     guess->z_mm,
                  guess->alpha_rad, guess->beta_rad, guess->gamma_rad};
    float phi[N], jq[N][N];
    hx_mat3 R;
    float res = fk_eval(g, arm, q, phi, jq, &R);
    hx_kin_fk_result r = {0, res, INFINITY, INFINITY, false};
    rc = HX_ENOCONVERGE;
    if (isfinite(res)) {
        for (int it = 0; it < cfg->max_iterations; it++) {
            float rhs[N], dq[N];
            for (int k = 0; k < N; k++)
                rhs[k] = -phi[k];
            lu6 lu;
            memcpy(lu.a, jq, sizeof lu.a);
            if (lu_solve(&lu, rhs, dq) != HX_OK) {
                rc = HX_EDEGENERATE;
                break;
            }
            r.iterations = it + 1;
            r.step_mm = sqrtf(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2]);
            r.step_rad = fmaxf(fmaxf(fabsf(dq[3]), fabsf(dq[4])), fabsf(dq[5]));
            int small = r.step_mm <= cfg->step_tol_mm && r.step_rad <= cfg->step_tol_rad;
            /* Newton's step, halved until the rod-length error drops (the
             * full step almost always does; halving only guards a far
             * start against overshooting into another assembly). */
            float cur = sumsq(phi), t = 1.0f;
            int accepted = 0;
            for (int h = 0; h < 12 && !accepted; h++, t *= 0.5f) {
                float qn[N], phin[N], jqn[N][N];
                hx_mat3 Rn;
                for (int k = 0; k < N; k++)
                    qn[k] = q[k] + t * dq[k];
                float resn = fk_eval(g, arm, qn, phin, jqn, &Rn);
                if (isfinite(resn) && (sumsq(phin) < cur || resn <= cfg->theta_tol_rad || small)) {
                    memcpy(q, qn, sizeof q);
                    memcpy(phi, phin, sizeof phi);
                    memcpy(jq, jqn, sizeof jq);
                    R = Rn;
                    res = resn;
                    accepted = 1;
                }
            }
            r.residual_rad = res;
            if (!accepted)
                break;
            if (small && res <= cfg->theta_tol_rad) {
                r.converged = true;
                rc = HX_OK;
                break;
            }
        }
    }
    out->x_mm = q[0];
    out->y_mm = q[1];
    out->z_mm = q[2];
    hx_rot_to_zyx(&R, &out->alpha_rad, &out->beta_rad, &out->gamma_rad);
    if (result != NULL)
        *result = r;
    return rc;
}

int hx_kin_center_sockets(hx_kin_geometry *g)
{
    if (g == NULL)
        return HX_EINVAL;
    /* Validate everything but the sockets, which are about to be set. */
    hx_kin_geometry t = *g;
    for (int i = 0; i < N; i++) {
        t.plate_socket_dir[i] = hx_vec3_make(0.0f, 0.0f, 1.0f);
        t.arm_socket_dir[i] = hx_vec3_make(0.0f, 0.0f, 1.0f);
    }
    int rc = hx_kin_check_geometry(&t);
    if (rc != HX_OK)
        return rc;
    hx_mat3 R = hx_rot_from_zyx(t.home.alpha_rad, t.home.beta_rad, t.home.gamma_rad);
    hx_vec3 p = hx_vec3_make(t.home.x_mm, t.home.y_mm, t.home.z_mm);
    arm_fixed f[N];
    arms_setup(&t, f);
    for (int i = 0; i < N; i++) {
        arm_state st;
        solve_arm(&t, &f[i], &R, p, i, false, &st);
        if (st.d.reason == HX_KIN_NO_SOLUTION)
            return HX_EUNREACHABLE;
        float ct = cosf(st.d.theta_rad), sn = sinf(st.d.theta_rad);
        hx_vec3 ad = arm_dir(&f[i], ct, sn), an = arm_normal(&f[i], ct, sn), ru = st.rod_unit;
        t.plate_socket_dir[i] = hx_mat3_tmul_vec(&R, ru);
        t.arm_socket_dir[i] =
            hx_vec3_make(hx_vec3_dot(ru, ad), hx_vec3_dot(ru, an), hx_vec3_dot(ru, f[i].u));
    }
    memcpy(g->plate_socket_dir, t.plate_socket_dir, sizeof g->plate_socket_dir);
    memcpy(g->arm_socket_dir, t.arm_socket_dir, sizeof g->arm_socket_dir);
    return HX_OK;
}

hx_kin_geometry hx_kin_default_geometry(void)
{
    hx_kin_geometry g;
    memset(&g, 0, sizeof g);
    g.base_radius_mm = HX_KIN_DEFAULT_BASE_RADIUS_MM;
    g.base_pair_spacing_mm = HX_KIN_DEFAULT_BASE_PAIR_SPACING_MM;
    g.plate_radius_mm = HX_KIN_DEFAULT_PLATE_RADIUS_MM;
    g.plate_pair_spacing_mm = HX_KIN_DEFAULT_PLATE_PAIR_SPACING_MM;
    g.arm_mm = HX_KIN_DEFAULT_ARM_MM;
    g.rod_mm = HX_KIN_DEFAULT_ROD_MM;
    g.rod_cone_max_rad = HX_KIN_DEFAULT_ROD_CONE_DEG * (PI_F / 180.0f);
    for (int i = 0; i < N; i++) {
        g.arm_azimuth_rad[i] = pair_azimuth(i / 2);
        g.theta_min_rad[i] = HX_KIN_DEFAULT_THETA_MIN_DEG * (PI_F / 180.0f);
        g.theta_max_rad[i] = HX_KIN_DEFAULT_THETA_MAX_DEG * (PI_F / 180.0f);
    }
    g.home.z_mm = HX_KIN_DEFAULT_HOME_Z_MM;
    (void)hx_kin_center_sockets(&g);
    return g;
}

int hx_kin_geometry_set(hx_kin_geometry *g, const char *key, const char *value)
{
    static const struct {
        const char *key;
        size_t offset;
        float scale; /* from the config's unit to the field's */
    } scalars[] = {
        {"base_radius_mm", offsetof(hx_kin_geometry, base_radius_mm), 1.0f},
        {"base_pair_spacing_mm", offsetof(hx_kin_geometry, base_pair_spacing_mm), 1.0f},
        {"plate_radius_mm", offsetof(hx_kin_geometry, plate_radius_mm), 1.0f},
        {"plate_pair_spacing_mm", offsetof(hx_kin_geometry, plate_pair_spacing_mm), 1.0f},
        {"arm_mm", offsetof(hx_kin_geometry, arm_mm), 1.0f},
        {"rod_mm", offsetof(hx_kin_geometry, rod_mm), 1.0f},
        {"rod_cone_deg", offsetof(hx_kin_geometry, rod_cone_max_rad), 0.017453292519943f},
        {"home_z_mm", offsetof(hx_kin_geometry, home) + offsetof(hx_pose, z_mm), 1.0f},
    };
    if (g == NULL || key == NULL || value == NULL)
        return HX_EINVAL;
    float v;
    int rc = hx_ini_parse_float(value, &v);
    if (rc != HX_OK)
        return rc;
    for (size_t i = 0; i < sizeof scalars / sizeof scalars[0]; i++)
        if (strcmp(key, scalars[i].key) == 0) {
            float f = v * scalars[i].scale;
            memcpy((char *)g + scalars[i].offset, &f, sizeof f);
            return HX_OK;
        }
    bool is_min = strcmp(key, "theta_min_deg") == 0;
    if (!is_min && strcmp(key, "theta_max_deg") != 0)
        return HX_EINVAL;
    float *limits = is_min ? g->theta_min_rad : g->theta_max_rad;
    for (int i = 0; i < HX_KIN_ARMS; i++)
        limits[i] = v * 0.017453292519943f;
    return HX_OK;
}
