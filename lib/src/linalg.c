#include "hexavis/linalg.h"

#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>

/* Sweeps of cyclic Jacobi: convergence is quadratic, so a 12 x 12 matrix is
 * diagonal to float precision after 6-8 sweeps; 50 is only a safety cap. */
#define JACOBI_MAX_SWEEPS 50

/* Horn's rotation is unique when the top eigenvalue of his 4x4 matrix is
 * simple; float Jacobi resolves eigenvalues to ~1e-7 of the largest, so a
 * gap below 1e-5 of it is rounding rather than geometry. */
#define RIGID_FIT_MIN_GAP 1e-5f

/* A power of two that scales every float exactly (away from the
 * subnormals): Jacobi and Horn's fit commute with it, so a problem scaled by
 * it has exactly the scaled answer.  This is 1 when amax is in [lo, hi],
 * which keeps ordinary inputs on the unscaled path, bit for bit and at no
 * cost, and otherwise the 2^-e that brings amax to [0.5, 1), with e kept to
 * [-125, 126] so that 2^-e and its inverse are normal floats. */
static float pow2_scale(float amax, float lo, float hi)
{
    if (amax >= lo && amax <= hi)
        return 1.0f;
    int e;
    (void)frexpf(amax, &e); /* amax = m 2^e, 0.5 <= m < 1 (e = 0 for 0) */
    if (e > 126)
        e = 126;
    if (e < -125)
        e = -125;
    return ldexpf(1.0f, -e);
}

int hx_linalg_cholesky(const float *a, float *l, size_t n)
{
    if (a == NULL || l == NULL || n == 0)
        return HX_EINVAL;
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j <= i; j++)
            if (!isfinite(a[i * n + j]))
                return HX_ENONFINITE;
    const float rel_floor = (float)n * FLT_EPSILON;
    for (size_t j = 0; j < n; j++) {
        float ajj = a[j * n + j];
        float d = ajj;
        for (size_t k = 0; k < j; k++)
            d -= l[j * n + k] * l[j * n + k];
        /* A pivot within rounding of zero would "succeed" with a factor that
         * is pure noise, so it counts as singular. */
        if (!(d > 0.0f) || d <= rel_floor * ajj)
            return HX_EDEGENERATE;
        float ljj = sqrtf(d);
        l[j * n + j] = ljj;
        float inv = 1.0f / ljj;
        for (size_t i = j + 1; i < n; i++) {
            float s = a[i * n + j];
            for (size_t k = 0; k < j; k++)
                s -= l[i * n + k] * l[j * n + k];
            l[i * n + j] = s * inv;
        }
    }
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++)
            l[i * n + j] = 0.0f;
    return HX_OK;
}

int hx_linalg_cholesky_solve(const float *l, const float *b, float *x, size_t n)
{
    if (l == NULL || b == NULL || x == NULL || n == 0)
        return HX_EINVAL;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(b[i]))
            return HX_ENONFINITE;
    for (size_t i = 0; i < n; i++) {
        float s = b[i];
        for (size_t k = 0; k < i; k++)
            s -= l[i * n + k] * x[k];
        x[i] = s / l[i * n + i];
    }
    bool finite = true;
    for (size_t i = n; i-- > 0;) {
        float s = x[i];
        for (size_t k = i + 1; k < n; k++)
            s -= l[k * n + i] * x[k];
        x[i] = s / l[i * n + i];
        finite = finite && isfinite(x[i]);
    }
    /* An ill-conditioned factor can take a finite b beyond FLT_MAX. */
    return finite ? HX_OK : HX_ENONFINITE;
}

int hx_linalg_spd_solve(float *a, const float *b, float *x, size_t n)
{
    if (b == NULL || x == NULL)
        return HX_EINVAL;
    int rc = hx_linalg_cholesky(a, a, n);
    if (rc != HX_OK)
        return rc;
    return hx_linalg_cholesky_solve(a, b, x, n);
}

int hx_linalg_spd_inverse(const float *a, float *inv, size_t n)
{
    int rc = hx_linalg_cholesky(a, inv, n);
    if (rc != HX_OK)
        return rc;
    float *m = inv;
    /* L⁻¹ in place, column by column: entry (i, j) needs L's row i from
     * column j on (not yet overwritten) and L⁻¹'s column j above row i
     * (already done). */
    for (size_t j = 0; j < n; j++) {
        float djj = 1.0f / m[j * n + j];
        m[j * n + j] = djj;
        for (size_t i = j + 1; i < n; i++) {
            float s = m[i * n + j] * djj;
            for (size_t k = j + 1; k < i; k++)
                s += m[i * n + k] * m[k * n + j];
            m[i * n + j] = -s / m[i * n + i];
        }
    }
    /* A⁻¹ = L⁻ᵀ L⁻¹ into the upper triangle row by row: (i, j >= i) needs
     * L⁻¹ at rows >= j only, and its own diagonal slot (i, i) is last read
     * by the (i, i) entry itself, which is computed first. */
    for (size_t i = 0; i < n; i++) {
        for (size_t j = i; j < n; j++) {
            float s = 0.0f;
            for (size_t k = j; k < n; k++)
                s += m[k * n + i] * m[k * n + j];
            m[i * n + j] = s;
        }
    }
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < i; j++)
            m[i * n + j] = m[j * n + i];
    return HX_OK;
}

/* One Jacobi rotation zeroing a[p][q] (p < q), applied to a and to the
 * eigenvector columns. */
static void jacobi_rotate(float *a, size_t n, size_t p, size_t q, float *v)
{
    float apq = a[p * n + q];
    float theta = (a[q * n + q] - a[p * n + p]) / (2.0f * apq);
    /* t = tan of the rotation angle, the smaller root of t^2 + 2 t theta = 1,
     * which keeps the rotation below 45 degrees (the stable choice). */
    float t;
    if (fabsf(theta) > 1e18f)
        t = 0.5f / theta; /* theta^2 would overflow */
    else
        t = 1.0f / (fabsf(theta) + sqrtf(theta * theta + 1.0f));
    if (theta < 0.0f)
        t = -t;
    float c = 1.0f / sqrtf(t * t + 1.0f), s = t * c;
    a[p * n + p] -= t * apq;
    a[q * n + q] += t * apq;
    a[p * n + q] = 0.0f;
    a[q * n + p] = 0.0f;
    for (size_t r = 0; r < n; r++) {
        if (r == p || r == q)
            continue;
        float arp = a[r * n + p], arq = a[r * n + q];
        float nrp = c * arp - s * arq, nrq = s * arp + c * arq;
        a[r * n + p] = nrp;
        a[p * n + r] = nrp;
        a[r * n + q] = nrq;
        a[q * n + r] = nrq;
    }
    if (v != NULL) {
        for (size_t r = 0; r < n; r++) {
            float vrp = v[r * n + p], vrq = v[r * n + q];
            v[r * n + p] = c * vrp - s * vrq;
            v[r * n + q] = s * vrp + c * vrq;
        }
    }
}

int hx_linalg_sym_eigen(float *a, size_t n, float *eigval, float *eigvec)
{
    if (a == NULL || eigval == NULL || n == 0)
        return HX_EINVAL;
    float amax = 0.0f;
    for (size_t i = 0; i < n * n; i++) {
        if (!isfinite(a[i]))
            return HX_ENONFINITE;
        amax = fmaxf(amax, fabsf(a[i]));
    }
    /* Past ~1e19 the squares below overflow (and the off-diagonals would
     * all be dropped as below an infinite floor); near FLT_MAX even the
     * averaging and the rotations do; far below 1 they lose precision as
     * subnormals.  So such a matrix is brought to entries near 1.  Within
     * 2^+-32 nothing overflows for any n (the diagonal stays below n amax,
     * Σ a² below n² 2^64), and tiny entries that scaling would flush, the
     * diagonal's included, are kept. */
    const float scale = pow2_scale(amax, 0x1p-32f, 0x1p32f);
    if (scale != 1.0f) {
        for (size_t i = 0; i < n * n; i++)
            a[i] *= scale;
        amax *= scale;
    }
    for (size_t i = 0; i < n; i++) {
        for (size_t j = i + 1; j < n; j++) {
            float x = a[i * n + j], y = a[j * n + i];
            if (fabsf(x - y) > 1e-5f * amax)
                return HX_EINVAL;
            float m = 0.5f * (x + y);
            a[i * n + j] = m;
            a[j * n + i] = m;
        }
    }
    if (eigvec != NULL)
        for (size_t i = 0; i < n; i++)
            for (size_t j = 0; j < n; j++)
                eigvec[i * n + j] = i == j ? 1.0f : 0.0f;

    /* An off-diagonal entry below this moves no eigenvalue by more than a
     * thousandth of an ulp of the largest one, so it is simply dropped. */
    float fro2 = 0.0f;
    for (size_t i = 0; i < n * n; i++)
        fro2 += a[i] * a[i];
    const float abs_floor = 1e-3f * FLT_EPSILON * sqrtf(fro2);

    int sweep = 0;
    for (;; sweep++) {
        int active = 0;
        for (size_t p = 0; p < n; p++) {
            for (size_t q = p + 1; q < n; q++) {
                float apq = a[p * n + q];
                if (apq == 0.0f)
                    continue;
                /* Also drop it when it is below an ulp of both diagonal
                 * entries: rotating would change neither. */
                float g = 100.0f * fabsf(apq);
                float app = fabsf(a[p * n + p]), aqq = fabsf(a[q * n + q]);
                if (fabsf(apq) <= abs_floor || (app + g == app && aqq + g == aqq)) {
                    a[p * n + q] = 0.0f;
                    a[q * n + p] = 0.0f;
                    continue;
                }
                jacobi_rotate(a, n, p, q, eigvec);
                active = 1;
            }
        }
        if (!active)
            break;
        if (sweep + 1 >= JACOBI_MAX_SWEEPS)
            return HX_ENOCONVERGE;
    }

    for (size_t i = 0; i < n; i++)
        eigval[i] = a[i * n + i];
    if (scale != 1.0f) {
        const float unscale = 1.0f / scale;
        for (size_t i = 0; i < n; i++) {
            eigval[i] *= unscale;
            if (!isfinite(eigval[i]))
                return HX_EINVAL; /* |eigenvalue| > FLT_MAX: no float answer */
        }
    }
    /* Selection sort, descending, carrying the eigenvector columns along. */
    for (size_t i = 0; i < n; i++) {
        size_t best = i;
        for (size_t j = i + 1; j < n; j++)
            if (eigval[j] > eigval[best])
                best = j;
        if (best != i) {
            float tmp = eigval[i];
            eigval[i] = eigval[best];
            eigval[best] = tmp;
            if (eigvec != NULL)
                for (size_t r = 0; r < n; r++) {
                    tmp = eigvec[r * n + i];
                    eigvec[r * n + i] = eigvec[r * n + best];
                    eigvec[r * n + best] = tmp;
                }
        }
    }
    if (eigvec != NULL) {
        for (size_t k = 0; k < n; k++) {
            size_t big = 0;
            for (size_t r = 1; r < n; r++)
                if (fabsf(eigvec[r * n + k]) > fabsf(eigvec[big * n + k]))
                    big = r;
            if (eigvec[big * n + k] < 0.0f)
                for (size_t r = 0; r < n; r++)
                    eigvec[r * n + k] = -eigvec[r * n + k];
        }
    }
    return HX_OK;
}

hx_mat3 hx_linalg_rotvec_to_mat3(hx_vec3 w_rad)
{
    float th2 = hx_vec3_dot(w_rad, w_rad);
    float th = sqrtf(th2);
    /* R = I + A [w]x + B [w]x^2 with A = sin(th)/th, B = (1 - cos th)/th^2;
     * B is written with the half angle to avoid the cancellation in
     * 1 - cos th, and both use their series where th^2 is negligible. */
    float A, B;
    if (th < 1e-4f) {
        A = 1.0f - th2 / 6.0f;
        B = 0.5f - th2 / 24.0f;
    } else {
        float sh = sinf(0.5f * th) / (0.5f * th);
        A = sinf(th) / th;
        B = 0.5f * sh * sh;
    }
    float x = w_rad.x, y = w_rad.y, z = w_rad.z;
    hx_mat3 R = {{{1.0f - B * (y * y + z * z), B * x * y - A * z, B * x * z + A * y},
                  {B * x * y + A * z, 1.0f - B * (x * x + z * z), B * y * z - A * x},
                  {B * x * z - A * y, B * y * z + A * x, 1.0f - B * (x * x + y * y)}}};
    return R;
}

hx_vec3 hx_linalg_mat3_to_rotvec(const hx_mat3 *R)
{
    const float (*m)[3] = R->m;
    /* v = sin(th) * axis, from the antisymmetric part. */
    /* Halves first: the same values (halving is exact but for subnormals),
     * and no overflow for a finite matrix that is no rotation. */
    hx_vec3 v = hx_vec3_make(0.5f * m[2][1] - 0.5f * m[1][2], 0.5f * m[0][2] - 0.5f * m[2][0],
                             0.5f * m[1][0] - 0.5f * m[0][1]);
    float c = 0.5f * (m[0][0] + m[1][1] + m[2][2] - 1.0f);
    c = fminf(1.0f, fmaxf(-1.0f, c));
    float s = hx_vec3_norm(v);
    float th = atan2f(s, c);
    if (c > 0.0f) {
        /* Away from pi, v's direction is accurate; th/sin(th) -> 1 at 0. */
        float k = s > 1e-7f ? th / s : 1.0f;
        return hx_vec3_scale(v, k);
    }
    /* Near pi, sin(th) is small and v's direction is noise: take the axis
     * from the symmetric part, (R + Rᵀ)/2 - c I = (1 - c) a aᵀ, using its
     * column of largest diagonal, and v only for the sign. */
    float d[3];
    for (int i = 0; i < 3; i++)
        d[i] = m[i][i] - c;
    int i = 0;
    if (d[1] > d[i])
        i = 1;
    if (d[2] > d[i])
        i = 2;
    float col[3];
    for (int r = 0; r < 3; r++)
        col[r] = (0.5f * m[r][i] + 0.5f * m[i][r]) - (r == i ? c : 0.0f);
    hx_vec3 a = hx_vec3_make(col[0], col[1], col[2]);
    float na = hx_vec3_norm(a);
    if (!(na > 0.0f))
        return hx_vec3_make(0.0f, 0.0f, 0.0f); /* not a rotation */
    a = hx_vec3_scale(a, 1.0f / na);
    if (hx_vec3_dot(a, v) < 0.0f)
        a = hx_vec3_scale(a, -1.0f);
    return hx_vec3_scale(a, th);
}

/* max(m, |v.x|, |v.y|, |v.z|) for finite values, as plain comparisons (a
 * single instruction each, where fmaxf may be a libm call). */
static float abs_max(hx_vec3 v, float m)
{
    float x = fabsf(v.x), y = fabsf(v.y), z = fabsf(v.z);
    m = x > m ? x : m;
    m = y > m ? y : m;
    return z > m ? z : m;
}

int hx_linalg_rigid_fit(const hx_vec3 *src, const hx_vec3 *dst, const float *weight,
                        size_t n, hx_xform *out)
{
    if (src == NULL || dst == NULL || out == NULL)
        return HX_EINVAL;
    size_t used = 0;
    float wmax = 0.0f, cmax = 0.0f;
    for (size_t i = 0; i < n; i++) {
        float w = weight != NULL ? weight[i] : 1.0f;
        if (!isfinite(w) || !hx_vec3_isfinite(src[i]) || !hx_vec3_isfinite(dst[i]))
            return HX_ENONFINITE;
        if (w < 0.0f)
            return HX_EINVAL;
        if (w > 0.0f) {
            used++;
            wmax = w > wmax ? w : wmax;
            cmax = abs_max(dst[i], abs_max(src[i], cmax));
        }
    }
    if (used < 3)
        return HX_EDEGENERATE;
    /* Only the weights' ratios matter, and the rotation does not depend on
     * the unit of length, so both may be scaled by powers of two.  Unscaled,
     * the sums of w p q below overflow with weights of 1e16 or a set that
     * spans 1e10 mm (and are subnormal with tiny ones).  Weights within
     * 2^+-32 and coordinates within 2^+-16 mm are left alone: each term is
     * then below 2^32 (2^17)^2 and no n that fits in memory overflows the
     * sums.  Others are brought to [0.5, 1). */
    const float ws = pow2_scale(wmax, 0x1p-32f, 0x1p32f);
    const float cscale = pow2_scale(cmax, 0x1p-16f, 0x1p16f);
    float wsum = 0.0f;
    hx_vec3 cs = hx_vec3_make(0.0f, 0.0f, 0.0f), cd = cs;
    for (size_t i = 0; i < n; i++) {
        /* A weight of 0 (or one that underflows) may go with coordinates
         * that the scaling would overflow. */
        float w = (weight != NULL ? weight[i] : 1.0f) * ws;
        if (w == 0.0f)
            continue;
        wsum += w;
        cs = hx_vec3_add(cs, hx_vec3_scale(hx_vec3_scale(src[i], cscale), w));
        cd = hx_vec3_add(cd, hx_vec3_scale(hx_vec3_scale(dst[i], cscale), w));
    }
    cs = hx_vec3_scale(cs, 1.0f / wsum);
    cd = hx_vec3_scale(cd, 1.0f / wsum);

    /* Weighted cross-covariance S[a][b] = sum w (src - cs)_a (dst - cd)_b. */
    float S[3][3] = {{0.0f}};
    for (size_t i = 0; i < n; i++) {
        float w = (weight != NULL ? weight[i] : 1.0f) * ws;
        if (w == 0.0f)
            continue;
        hx_vec3 p = hx_vec3_sub(hx_vec3_scale(src[i], cscale), cs),
                q = hx_vec3_sub(hx_vec3_scale(dst[i], cscale), cd);
        float pa[3] = {p.x, p.y, p.z}, qa[3] = {q.x, q.y, q.z};
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                S[r][c] += w * pa[r] * qa[c];
    }
    float sxx = S[0][0], sxy = S[0][1], sxz = S[0][2];
    float syx = S[1][0], syy = S[1][1], syz = S[1][2];
    float szx = S[2][0], szy = S[2][1], szz = S[2][2];
    /* Horn (1987): the unit quaternion of the best rotation is the
     * eigenvector of N's largest eigenvalue. */
    float N[16] = {sxx + syy + szz, syz - szy,        szx - sxz,        sxy - syx,
                   syz - szy,       sxx - syy - szz,  sxy + syx,        szx + sxz,
                   szx - sxz,       sxy + syx,        -sxx + syy - szz, syz + szy,
                   sxy - syx,       szx + sxz,        syz + szy,        -sxx - syy + szz};
    float lambda[4], V[16];
    int rc = hx_linalg_sym_eigen(N, 4, lambda, V);
    if (rc != HX_OK)
        return rc == HX_ENONFINITE ? HX_ENONFINITE : HX_EDEGENERATE;
    if (!(lambda[0] > 0.0f) || !(lambda[0] - lambda[1] > RIGID_FIT_MIN_GAP * lambda[0]))
        return HX_EDEGENERATE;
    float q0 = V[0], qx = V[4], qy = V[8], qz = V[12];
    float inv = 1.0f / sqrtf(q0 * q0 + qx * qx + qy * qy + qz * qz);
    q0 *= inv;
    qx *= inv;
    qy *= inv;
    qz *= inv;
    hx_mat3 R = {{{q0 * q0 + qx * qx - qy * qy - qz * qz, 2.0f * (qx * qy - q0 * qz),
                   2.0f * (qx * qz + q0 * qy)},
                  {2.0f * (qy * qx + q0 * qz), q0 * q0 - qx * qx + qy * qy - qz * qz,
                   2.0f * (qy * qz - q0 * qx)},
                  {2.0f * (qz * qx - q0 * qy), 2.0f * (qz * qy + q0 * qx),
                   q0 * q0 - qx * qx - qy * qy + qz * qz}}};
    hx_vec3 t = hx_vec3_scale(hx_vec3_sub(cd, hx_mat3_mul_vec(&R, cs)), 1.0f / cscale);
    if (!hx_vec3_isfinite(t))
        return HX_EINVAL; /* |t| > FLT_MAX: no float answer */
    out->R = R;
    out->t = t;
    return HX_OK;
}
