/* Tests of lib/src/linalg.c against values worked by hand or checked by an
 * independent route (multiplying back, A v = λ v, duplicating points). */
#include "hx_test.h"

#include "hexavis/linalg.h"
#include "hexavis/prng.h"
#include "hexavis/status.h"

#include "hexavis/pose.h"

#include <math.h>
#include <string.h>

#define PI_F 3.14159265f

/* A = [[4,2,2],[2,5,3],[2,3,6]] = L Lᵀ with L = [[2,0,0],[1,2,0],[1,1,2]]
 * (worked by hand: l11 = 2, l21 = l31 = 1, l22 = sqrt(5-1), l32 = (3-1)/2,
 * l33 = sqrt(6-1-1)).  det A = 64 and its cofactors give
 * A⁻¹ = [[21,-6,-4],[-6,20,-8],[-4,-8,16]] / 64. */
static const float A3[9] = {4, 2, 2, 2, 5, 3, 2, 3, 6};
static const float L3[9] = {2, 0, 0, 1, 2, 0, 1, 1, 2};
static const float INV3_64[9] = {21, -6, -4, -6, 20, -8, -4, -8, 16};

static void cholesky_3x3_by_hand(void **state)
{
    (void)state;
    float a[9], l[9];
    memcpy(a, A3, sizeof a);
    a[1] = a[2] = a[5] = 999.0f; /* the upper triangle is never read */
    memset(l, 0x7f, sizeof l);
    assert_int_equal(hx_linalg_cholesky(a, l, 3), HX_OK);
    for (int i = 0; i < 9; i++)
        hx_assert_near(l[i], L3[i], 1e-6);
    /* In place gives the same factor. */
    assert_int_equal(hx_linalg_cholesky(a, a, 3), HX_OK);
    for (int i = 0; i < 9; i++)
        hx_assert_near(a[i], L3[i], 1e-6);
}

static void cholesky_solve_3x3(void **state)
{
    (void)state;
    /* A (1, -1, 2) = (6, 3, 11) by hand. */
    float l[9], x[3], b[3] = {6, 3, 11};
    assert_int_equal(hx_linalg_cholesky(A3, l, 3), HX_OK);
    assert_int_equal(hx_linalg_cholesky_solve(l, b, x, 3), HX_OK);
    hx_assert_near(x[0], 1.0, 1e-6);
    hx_assert_near(x[1], -1.0, 1e-6);
    hx_assert_near(x[2], 2.0, 1e-6);
    /* spd_solve, with the answer written over b. */
    float a[9];
    memcpy(a, A3, sizeof a);
    assert_int_equal(hx_linalg_spd_solve(a, b, b, 3), HX_OK);
    hx_assert_near(b[0], 1.0, 1e-6);
    hx_assert_near(b[1], -1.0, 1e-6);
    hx_assert_near(b[2], 2.0, 1e-6);
}

static void spd_inverse_3x3_by_hand(void **state)
{
    (void)state;
    float inv[9];
    assert_int_equal(hx_linalg_spd_inverse(A3, inv, 3), HX_OK);
    for (int i = 0; i < 9; i++)
        hx_assert_near(inv[i], INV3_64[i] / 64.0f, 1e-6);
    float a[9];
    memcpy(a, A3, sizeof a);
    assert_int_equal(hx_linalg_spd_inverse(a, a, 3), HX_OK);
    for (int i = 0; i < 9; i++)
        hx_assert_near(a[i], INV3_64[i] / 64.0f, 1e-6);
    /* 1 x 1 */
    float one = 4.0f;
    assert_int_equal(hx_linalg_spd_inverse(&one, &one, 1), HX_OK);
    hx_assert_near(one, 0.25, 1e-7);
}

static void cholesky_rejects_non_spd(void **state)
{
    (void)state;
    float l[9];
    const float indefinite[4] = {1, 2, 2, 1}; /* eigenvalues 3 and -1 */
    assert_int_equal(hx_linalg_cholesky(indefinite, l, 2), HX_EDEGENERATE);
    const float singular[4] = {1, 1, 1, 1}; /* second pivot exactly 0 */
    assert_int_equal(hx_linalg_cholesky(singular, l, 2), HX_EDEGENERATE);
    /* Singular up to 1e-8, below float's resolution of the pivot. */
    const float nearly[4] = {1, 1, 1, 1.00000001f};
    assert_int_equal(hx_linalg_cholesky(nearly, l, 2), HX_EDEGENERATE);
    const float negative[1] = {-1};
    assert_int_equal(hx_linalg_cholesky(negative, l, 1), HX_EDEGENERATE);
    const float zero[9] = {0};
    assert_int_equal(hx_linalg_spd_inverse(zero, l, 3), HX_EDEGENERATE);
    /* Rank 2 of 3: rows 0 + 1 = row 2. */
    const float rank2[9] = {2, 1, 3, 1, 2, 3, 3, 3, 6};
    assert_int_equal(hx_linalg_spd_inverse(rank2, l, 3), HX_EDEGENERATE);
    /* But a well-conditioned small pivot is fine: diag(1, 1e-3). */
    const float small[4] = {1, 0, 0, 1e-3f};
    assert_int_equal(hx_linalg_spd_inverse(small, l, 2), HX_OK);
    hx_assert_near(l[3], 1000.0, 1e-3);
}

static void cholesky_rejects_bad_arguments(void **state)
{
    (void)state;
    float l[9], x[3], b[3] = {0};
    assert_int_equal(hx_linalg_cholesky(NULL, l, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_cholesky(A3, NULL, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_cholesky(A3, l, 0), HX_EINVAL);
    assert_int_equal(hx_linalg_cholesky_solve(NULL, b, x, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_cholesky_solve(L3, NULL, x, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_cholesky_solve(L3, b, NULL, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_spd_solve(NULL, b, x, 3), HX_EINVAL);
    assert_int_equal(hx_linalg_spd_inverse(A3, NULL, 3), HX_EINVAL);
    float a[9];
    memcpy(a, A3, sizeof a);
    a[3] = NAN; /* lower triangle */
    assert_int_equal(hx_linalg_cholesky(a, l, 3), HX_ENONFINITE);
    memcpy(a, A3, sizeof a);
    a[1] = INFINITY; /* upper triangle: not read */
    assert_int_equal(hx_linalg_cholesky(a, l, 3), HX_OK);

    /* A non-finite right-hand side, x left as it was. */
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (size_t k = 0; k < 3; k++) {
        float bb[3] = {1, bad[k], 1}, xx[3] = {7, 7, 7};
        assert_int_equal(hx_linalg_cholesky_solve(L3, bb, xx, 3), HX_ENONFINITE);
        assert_true(xx[0] == 7 && xx[1] == 7 && xx[2] == 7);
        memcpy(a, A3, sizeof a);
        assert_int_equal(hx_linalg_spd_solve(a, bb, xx, 3), HX_ENONFINITE);
    }
    /* A finite b the solve takes beyond FLT_MAX: L = diag(1e-20, 1), so
     * x0 = b0 / (1e-20)² = 1e40. */
    const float tiny[4] = {1e-20f, 0, 0, 1};
    float b2[2] = {1, 1}, x2[2];
    assert_int_equal(hx_linalg_cholesky_solve(tiny, b2, x2, 2), HX_ENONFINITE);
}

/* A 12 x 12 SPD matrix B Bᵀ + I; the inverse and the solve are checked by
 * multiplying back in double. */
static void spd_inverse_12x12_multiplies_back(void **state)
{
    (void)state;
    enum { N = 12 };
    hx_prng rng;
    hx_prng_seed(&rng, 42);
    for (int trial = 0; trial < 20; trial++) {
        float B[N * N], A[N * N], inv[N * N], l[N * N], x[N], b[N];
        for (int i = 0; i < N * N; i++)
            B[i] = hx_prng_range(&rng, -1.0f, 1.0f);
        for (int i = 0; i < N; i++) {
            for (int j = 0; j < N; j++) {
                double s = i == j ? 1.0 : 0.0;
                for (int k = 0; k < N; k++)
                    s += (double)B[i * N + k] * B[j * N + k];
                A[i * N + j] = (float)s;
            }
            b[i] = hx_prng_range(&rng, -10.0f, 10.0f);
        }
        assert_int_equal(hx_linalg_spd_inverse(A, inv, N), HX_OK);
        for (int i = 0; i < N; i++) {
            for (int j = 0; j < N; j++) {
                double s = 0.0;
                for (int k = 0; k < N; k++)
                    s += (double)A[i * N + k] * inv[k * N + j];
                /* cond(A) <= 1 + 4 N / ... stays in the hundreds: 1e-4 is
                 * ~ cond * eps with margin. */
                hx_assert_near(s, i == j ? 1.0 : 0.0, 1e-4);
                assert_true(inv[i * N + j] == inv[j * N + i]);
            }
        }
        assert_int_equal(hx_linalg_cholesky(A, l, N), HX_OK);
        assert_int_equal(hx_linalg_cholesky_solve(l, b, x, N), HX_OK);
        for (int i = 0; i < N; i++) {
            double s = 0.0;
            for (int k = 0; k < N; k++)
                s += (double)A[i * N + k] * x[k];
            hx_assert_near(s, b[i], 1e-3);
        }
    }
}

/* A = Q diag(d) Qᵀ for an orthogonal Q built independently. */
static void make_sym(const float *Q, const float *d, int n, float *A)
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int k = 0; k < n; k++)
                s += (double)Q[i * n + k] * d[k] * Q[j * n + k];
            A[i * n + j] = (float)s;
        }
}

static void eigen_3x3_constructed(void **state)
{
    (void)state;
    hx_mat3 Q = hx_rot_from_zyx(0.4f, -0.3f, 1.1f);
    const float d[3] = {2.0f, -1.0f, 5.0f}; /* deliberately unsorted */
    float A[9], lam[3], V[9];
    make_sym(&Q.m[0][0], d, 3, A);
    assert_int_equal(hx_linalg_sym_eigen(A, 3, lam, V), HX_OK);
    hx_assert_near(lam[0], 5.0, 5e-6);
    hx_assert_near(lam[1], 2.0, 5e-6);
    hx_assert_near(lam[2], -1.0, 5e-6);
    const int src_col[3] = {2, 0, 1}; /* eigenvalue k is d[src_col[k]] */
    for (int k = 0; k < 3; k++) {
        double dot = 0.0;
        for (int r = 0; r < 3; r++)
            dot += (double)V[r * 3 + k] * Q.m[r][src_col[k]];
        hx_assert_near(fabs(dot), 1.0, 1e-6);
    }
}

static void eigen_2x2_by_hand(void **state)
{
    (void)state;
    /* [[2,1],[1,2]]: eigenvalues 3 and 1, vectors (1,1)/√2 and (1,-1)/√2. */
    float A[4] = {2, 1, 1, 2}, lam[2], V[4];
    assert_int_equal(hx_linalg_sym_eigen(A, 2, lam, V), HX_OK);
    hx_assert_near(lam[0], 3.0, 1e-6);
    hx_assert_near(lam[1], 1.0, 1e-6);
    hx_assert_near(V[0], 0.70710678, 1e-6);
    hx_assert_near(V[2], 0.70710678, 1e-6);
    hx_assert_near(fabs(V[1]), 0.70710678, 1e-6);
    hx_assert_near(V[1] + V[3], 0.0, 1e-6);
    /* Eigenvectors are optional. */
    float B[4] = {2, 1, 1, 2};
    assert_int_equal(hx_linalg_sym_eigen(B, 2, lam, NULL), HX_OK);
    hx_assert_near(lam[0], 3.0, 1e-6);
    hx_assert_near(lam[1], 1.0, 1e-6);
}

static void eigen_diagonal_sorted_and_signed(void **state)
{
    (void)state;
    float A[9] = {1, 0, 0, 0, 3, 0, 0, 0, 2}, lam[3], V[9];
    assert_int_equal(hx_linalg_sym_eigen(A, 3, lam, V), HX_OK);
    const float want_lam[3] = {3, 2, 1};
    const float want_V[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0};
    for (int i = 0; i < 3; i++)
        assert_true(lam[i] == want_lam[i]);
    for (int i = 0; i < 9; i++)
        assert_true(V[i] == want_V[i]);
    float one = -7.0f, l1, v1;
    assert_int_equal(hx_linalg_sym_eigen(&one, 1, &l1, &v1), HX_OK);
    assert_true(l1 == -7.0f && v1 == 1.0f);
}

/* 6 x 6 with a repeated eigenvalue, Q a product of two Householder
 * reflections: any orthonormal basis of the repeated eigenspace is right,
 * so check A v = λ v, VᵀV = I and the eigenvalues. */
static void eigen_6x6_repeated(void **state)
{
    (void)state;
    enum { N = 6 };
    const float u[N] = {1, -2, 0.5f, 3, -1, 2}, w[N] = {0.3f, 1, -1, 0.2f, 2, -0.5f};
    double H1[N * N], H2[N * N];
    double uu = 0, ww = 0;
    for (int i = 0; i < N; i++) {
        uu += (double)u[i] * u[i];
        ww += (double)w[i] * w[i];
    }
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            H1[i * N + j] = (i == j) - 2.0 * u[i] * u[j] / uu;
            H2[i * N + j] = (i == j) - 2.0 * w[i] * w[j] / ww;
        }
    float Q[N * N];
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            double s = 0;
            for (int k = 0; k < N; k++)
                s += H1[i * N + k] * H2[k * N + j];
            Q[i * N + j] = (float)s;
        }
    const float d[N] = {0.01f, 3.0f, -2.0f, 3.0f, 10.0f, 0.5f};
    const float sorted[N] = {10.0f, 3.0f, 3.0f, 0.5f, 0.01f, -2.0f};
    float A[N * N], A0[N * N], lam[N], V[N * N];
    make_sym(Q, d, N, A);
    memcpy(A0, A, sizeof A);
    assert_int_equal(hx_linalg_sym_eigen(A, N, lam, V), HX_OK);
    for (int k = 0; k < N; k++) {
        hx_assert_near(lam[k], sorted[k], 1e-5);
        for (int i = 0; i < N; i++) {
            double av = 0;
            for (int j = 0; j < N; j++)
                av += (double)A0[i * N + j] * V[j * N + k];
            hx_assert_near(av, (double)lam[k] * V[i * N + k], 1e-5);
        }
        for (int m = 0; m < N; m++) {
            double dot = 0;
            for (int i = 0; i < N; i++)
                dot += (double)V[i * N + k] * V[i * N + m];
            hx_assert_near(dot, k == m ? 1.0 : 0.0, 1e-6);
        }
    }
}

/* Far from 1 in scale, where Σ a² overflows (entries past ~1.3e19) or the
 * entries are tiny: the spectrum scales with the matrix, so the expected
 * values are the hand-worked ones scaled. */
static void eigen_any_finite_scale(void **state)
{
    (void)state;
    /* [[0,b],[b,0]]: eigenvalues ±b, vectors (1,1)/√2 and (1,-1)/√2. */
    const float bs[4] = {2e19f, 1e30f, 1e-30f, 1e-40f};
    for (int k = 0; k < 4; k++) {
        float b = bs[k], A[4] = {0, b, b, 0}, lam[2], V[4];
        assert_int_equal(hx_linalg_sym_eigen(A, 2, lam, V), HX_OK);
        hx_assert_near(lam[0] / b, 1.0, 1e-6);
        hx_assert_near(lam[1] / b, -1.0, 1e-6);
        hx_assert_near(V[0], 0.70710678, 1e-6);
        hx_assert_near(V[2], 0.70710678, 1e-6);
        hx_assert_near(V[1], 0.70710678, 1e-6);
        hx_assert_near(V[3], -0.70710678, 1e-6);
    }
    /* [[a,b],[b,a]] has a ± b: 3e38 still fits in a float ... */
    float near_max[4] = {1e38f, 2e38f, 2e38f, 1e38f}, lam[3], V[9];
    assert_int_equal(hx_linalg_sym_eigen(near_max, 2, lam, V), HX_OK);
    hx_assert_near(lam[0] / 3e38, 1.0, 1e-6);
    hx_assert_near(lam[1] / 1e38, -1.0, 1e-6);
    /* ... 4e38 does not. */
    float over[4] = {2e38f, 2e38f, 2e38f, 2e38f};
    assert_int_equal(hx_linalg_sym_eigen(over, 2, lam, V), HX_EINVAL);
    /* The 3 x 3 of eigen_3x3_constructed, scaled up and down. */
    hx_mat3 Q = hx_rot_from_zyx(0.4f, -0.3f, 1.1f);
    const float d[3] = {2.0f, -1.0f, 5.0f};
    const float scales[3] = {1e36f, 3e20f, 1e-35f};
    for (int k = 0; k < 3; k++) {
        float ds[3] = {d[0] * scales[k], d[1] * scales[k], d[2] * scales[k]}, A[9];
        make_sym(&Q.m[0][0], ds, 3, A);
        assert_int_equal(hx_linalg_sym_eigen(A, 3, lam, V), HX_OK);
        hx_assert_near(lam[0] / scales[k], 5.0, 5e-6);
        hx_assert_near(lam[1] / scales[k], 2.0, 5e-6);
        hx_assert_near(lam[2] / scales[k], -1.0, 5e-6);
        const int src_col[3] = {2, 0, 1};
        for (int c = 0; c < 3; c++) {
            double dot = 0.0;
            for (int r = 0; r < 3; r++)
                dot += (double)V[r * 3 + c] * Q.m[r][src_col[c]];
            hx_assert_near(fabs(dot), 1.0, 1e-6);
        }
    }
}

static void eigen_rejects_bad_input(void **state)
{
    (void)state;
    float lam[2], V[4];
    float asym[4] = {1, 2, 0, 1};
    assert_int_equal(hx_linalg_sym_eigen(asym, 2, lam, V), HX_EINVAL);
    float nan_m[4] = {1, NAN, NAN, 1};
    assert_int_equal(hx_linalg_sym_eigen(nan_m, 2, lam, V), HX_ENONFINITE);
    float ok[4] = {1, 0, 0, 1};
    assert_int_equal(hx_linalg_sym_eigen(NULL, 2, lam, V), HX_EINVAL);
    assert_int_equal(hx_linalg_sym_eigen(ok, 2, NULL, V), HX_EINVAL);
    assert_int_equal(hx_linalg_sym_eigen(ok, 0, lam, V), HX_EINVAL);
}

static void assert_mat3_near(const hx_mat3 *a, const float want[3][3], double tol)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            hx_assert_near(a->m[i][j], want[i][j], tol);
}

static void rotvec_maps_by_hand(void **state)
{
    (void)state;
    /* A quarter turn about z. */
    hx_mat3 R = hx_linalg_rotvec_to_mat3(hx_vec3_make(0, 0, 0.5f * PI_F));
    const float rz90[3][3] = {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}};
    assert_mat3_near(&R, rz90, 1e-6);
    /* A third of a turn about (1,1,1) sends x to y, y to z, z to x. */
    float k = (2.0f * PI_F / 3.0f) / sqrtf(3.0f);
    R = hx_linalg_rotvec_to_mat3(hx_vec3_make(k, k, k));
    const float cyc[3][3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
    assert_mat3_near(&R, cyc, 1e-6);
    /* Zero and a tiny vector: I + [w]x. */
    R = hx_linalg_rotvec_to_mat3(hx_vec3_make(0, 0, 0));
    const float eye[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    assert_mat3_near(&R, eye, 0.0);
    R = hx_linalg_rotvec_to_mat3(hx_vec3_make(1e-6f, -2e-6f, 3e-6f));
    const float small[3][3] = {{1, -3e-6f, -2e-6f}, {3e-6f, 1, -1e-6f}, {2e-6f, 1e-6f, 1}};
    assert_mat3_near(&R, small, 1e-9);
    /* Half a turn about x. */
    R = hx_linalg_rotvec_to_mat3(hx_vec3_make(PI_F, 0, 0));
    const float rx180[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    assert_mat3_near(&R, rx180, 1e-6);

    /* Back: Rz(a) from the Euler helper has rotation vector (0, 0, a). */
    hx_mat3 Rz = hx_rot_from_zyx(1.2f, 0, 0);
    hx_vec3 w = hx_linalg_mat3_to_rotvec(&Rz);
    hx_assert_near(w.x, 0.0, 1e-6);
    hx_assert_near(w.y, 0.0, 1e-6);
    hx_assert_near(w.z, 1.2, 1e-6);
    hx_vec3 w180 = hx_linalg_mat3_to_rotvec(&R);
    hx_assert_near(fabsf(w180.x), PI_F, 1e-6);
    hx_assert_near(w180.y, 0.0, 1e-6);
    hx_assert_near(w180.z, 0.0, 1e-6);
    hx_mat3 I = hx_mat3_identity();
    hx_vec3 w0 = hx_linalg_mat3_to_rotvec(&I);
    assert_true(w0.x == 0.0f && w0.y == 0.0f && w0.z == 0.0f);

    /* Finite matrices that are no rotation: the answer is finite, even
     * where differences and sums of the entries overflow and the trace is
     * inf - inf. */
    const float big = 3e38f;
    const hx_mat3 odd[] = {
        {{{big, -big, big}, {big, -big, -big}, {-big, big, big}}},
        {{{-big, big, -big}, {-big, -big, big}, {big, -big, -big}}},
        {{{big, big, big}, {big, big, big}, {big, big, big}}},
        {{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}},
    };
    for (size_t k = 0; k < sizeof odd / sizeof odd[0]; k++) {
        hx_vec3 v = hx_linalg_mat3_to_rotvec(&odd[k]);
        assert_true(isfinite(v.x) && isfinite(v.y) && isfinite(v.z));
    }
}

/* Measured over 2e5 draws: the round trip is good to 3.1e-7 of the angle at
 * worst (near 5e-3 rad and near pi), and RᵀR to 1.3e-6 (11 float ulps,
 * from the second-order terms near pi); the tolerances give 3x margin. */
#define ROUND_TRIP_TOL(th) (1e-6 * (th))
#define ORTHO_TOL 4e-6

static void rotvec_round_trip(void **state)
{
    (void)state;
    hx_prng rng;
    hx_prng_seed(&rng, 7);
    for (int i = 0; i < 2000; i++) {
        hx_vec3 axis = hx_vec3_make(hx_prng_normal(&rng), hx_prng_normal(&rng),
                                    hx_prng_normal(&rng));
        axis = hx_vec3_scale(axis, 1.0f / hx_vec3_norm(axis));
        /* Angles from 1e-7 rad to just short of pi, log-spread near both ends. */
        float th;
        if (i % 3 == 0)
            th = powf(10.0f, hx_prng_range(&rng, -7.0f, -1.0f));
        else if (i % 3 == 1)
            th = PI_F - powf(10.0f, hx_prng_range(&rng, -3.0f, 0.0f));
        else
            th = hx_prng_range(&rng, 0.0f, PI_F);
        hx_vec3 w = hx_vec3_scale(axis, th);
        hx_mat3 R = hx_linalg_rotvec_to_mat3(w);
        /* R is orthonormal ... */
        hx_mat3 Rt = hx_mat3_transpose(&R);
        hx_mat3 RtR = hx_mat3_mul(&Rt, &R);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                hx_assert_near(RtR.m[r][c], r == c, ORTHO_TOL);
        /* ... rotates by th about the axis (R a = a) ... */
        hx_vec3 ra = hx_mat3_mul_vec(&R, axis);
        hx_assert_near(hx_vec3_dist(ra, axis), 0.0, 1e-6);
        /* ... and comes back.  Near pi the axis is conditioned by
         * 1/(pi - th), so the tolerance is absolute on w. */
        hx_vec3 back = hx_linalg_mat3_to_rotvec(&R);
        hx_assert_near(hx_vec3_dist(back, w), 0.0, ROUND_TRIP_TOL(th));
    }
}

/* Non-coplanar points, in mm. */
static const hx_vec3 CLOUD[6] = {{10, -20, 5},  {-35, 12, 40}, {50, 30, -25},
                                 {0, 0, 0},     {-15, -45, -10}, {25, 60, 15}};

static hx_xform test_xform(float a, float b, float c, hx_vec3 t)
{
    hx_xform T;
    T.R = hx_rot_from_zyx(a, b, c);
    T.t = t;
    return T;
}

static void assert_xform_near(const hx_xform *got, const hx_xform *want, double tol_r,
                              double tol_mm)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            hx_assert_near(got->R.m[i][j], want->R.m[i][j], tol_r);
    hx_assert_near(got->t.x, want->t.x, tol_mm);
    hx_assert_near(got->t.y, want->t.y, tol_mm);
    hx_assert_near(got->t.z, want->t.z, tol_mm);
}

/* Float holds 600 mm to 3e-5 mm and a rotation entry to 6e-8, so the exact
 * fit is checked to 1e-5 (rotation) and 1e-3 mm (translation): a few tens
 * of ulps through the centroid, the 4x4 eigenproblem and R cs. */
static void rigid_fit_recovers_exact_transform(void **state)
{
    (void)state;
    const hx_xform cases[4] = {
        test_xform(0.7f, -0.4f, 0.25f, hx_vec3_make(15, -30, 600)),
        test_xform(-2.9f, 0.1f, 3.0f, hx_vec3_make(-200, 5, 450)),
        test_xform(0.0f, 0.0f, 0.0f, hx_vec3_make(0, 0, 0)),
        /* a half turn, quaternion (0, 1, 0, 0): the scene's camera flip */
        test_xform(0.0f, 0.0f, PI_F, hx_vec3_make(60, 0, 700)),
    };
    hx_marker_layout lay = hx_marker_default_layout();
    for (int c = 0; c < 4; c++) {
        hx_vec3 dst[6];
        for (int i = 0; i < 6; i++)
            dst[i] = hx_xform_apply(&cases[c], CLOUD[i]);
        hx_xform got;
        assert_int_equal(hx_linalg_rigid_fit(CLOUD, dst, NULL, 6, &got), HX_OK);
        assert_xform_near(&got, &cases[c], 1e-5, 1e-3);
        /* The coplanar marker layout, three and four points. */
        for (int i = 0; i < 4; i++)
            dst[i] = hx_xform_apply(&cases[c], lay.p_plate_mm[i]);
        assert_int_equal(hx_linalg_rigid_fit(lay.p_plate_mm, dst, NULL, 4, &got), HX_OK);
        assert_xform_near(&got, &cases[c], 1e-5, 1e-3);
        assert_int_equal(hx_linalg_rigid_fit(lay.p_plate_mm + 1, dst + 1, NULL, 3, &got),
                         HX_OK);
        assert_xform_near(&got, &cases[c], 1e-5, 1e-3);
    }
}

static double wcost(const hx_xform *T, const hx_vec3 *src, const hx_vec3 *dst,
                    const float *w, int n)
{
    double s = 0;
    for (int i = 0; i < n; i++) {
        hx_vec3 p = hx_xform_apply(T, src[i]);
        double dx = (double)p.x - dst[i].x, dy = (double)p.y - dst[i].y,
               dz = (double)p.z - dst[i].z;
        s += (w != NULL ? w[i] : 1.0) * (dx * dx + dy * dy + dz * dz);
    }
    return s;
}

static void rigid_fit_weights(void **state)
{
    (void)state;
    hx_xform T = test_xform(0.3f, 0.2f, -0.6f, hx_vec3_make(40, -10, 550));
    hx_vec3 src[7], dst[7];
    memcpy(src, CLOUD, sizeof CLOUD);
    for (int i = 0; i < 6; i++)
        dst[i] = hx_xform_apply(&T, src[i]);
    /* A gross outlier with weight 0 changes nothing. */
    src[6] = hx_vec3_make(5, 5, 5);
    dst[6] = hx_vec3_make(1000, -1000, 0);
    const float w0[7] = {1, 1, 1, 1, 1, 1, 0};
    hx_xform got;
    assert_int_equal(hx_linalg_rigid_fit(src, dst, w0, 7, &got), HX_OK);
    assert_xform_near(&got, &T, 1e-5, 1e-3);

    /* With noise, a weight of 2 is the same as listing the point twice. */
    hx_prng rng;
    hx_prng_seed(&rng, 3);
    for (int i = 0; i < 6; i++)
        dst[i] = hx_vec3_add(dst[i], hx_vec3_make(hx_prng_normal(&rng), hx_prng_normal(&rng),
                                                  hx_prng_normal(&rng)));
    const float w2[6] = {1, 2, 1, 1, 1, 1};
    hx_vec3 src_d[7], dst_d[7];
    memcpy(src_d, src, 6 * sizeof src[0]);
    memcpy(dst_d, dst, 6 * sizeof dst[0]);
    src_d[6] = src[1];
    dst_d[6] = dst[1];
    hx_xform a, b;
    assert_int_equal(hx_linalg_rigid_fit(src, dst, w2, 6, &a), HX_OK);
    assert_int_equal(hx_linalg_rigid_fit(src_d, dst_d, NULL, 7, &b), HX_OK);
    assert_xform_near(&a, &b, 1e-5, 1e-3);
    /* And it is a minimum: no small rotation or shift lowers the cost. */
    double c0 = wcost(&a, src, dst, w2, 6);
    for (int k = 0; k < 6; k++) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            hx_xform p = a;
            float d[6] = {0};
            d[k] = (float)sgn * (k < 3 ? 1e-3f : 0.05f);
            hx_mat3 dR = hx_linalg_rotvec_to_mat3(hx_vec3_make(d[0], d[1], d[2]));
            p.R = hx_mat3_mul(&dR, &a.R);
            p.t = hx_vec3_add(a.t, hx_vec3_make(d[3], d[4], d[5]));
            assert_true(wcost(&p, src, dst, w2, 6) >= c0 - 1e-6 * c0);
        }
    }
}

static void rigid_fit_always_proper(void **state)
{
    (void)state;
    /* dst is the mirror image of src: the best proper rotation, not the
     * reflection, must come back. */
    hx_vec3 dst[6];
    for (int i = 0; i < 6; i++)
        dst[i] = hx_vec3_make(-CLOUD[i].x, CLOUD[i].y, CLOUD[i].z);
    hx_xform got;
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, dst, NULL, 6, &got), HX_OK);
    float (*m)[3] = got.R.m;
    double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                 m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                 m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    hx_assert_near(det, 1.0, 1e-5);
}

static void rigid_fit_degenerate(void **state)
{
    (void)state;
    hx_xform got;
    hx_vec3 line[4] = {{0, 0, 0}, {10, 10, 10}, {20, 20, 20}, {-5, -5, -5}};
    hx_vec3 moved[4];
    hx_xform T = test_xform(0.3f, 0.2f, -0.6f, hx_vec3_make(40, -10, 550));
    for (int i = 0; i < 4; i++)
        moved[i] = hx_xform_apply(&T, line[i]);
    assert_int_equal(hx_linalg_rigid_fit(line, moved, NULL, 4, &got), HX_EDEGENERATE);
    /* Only two points. */
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, CLOUD, NULL, 2, &got), HX_EDEGENERATE);
    /* Three points but one has weight 0. */
    const float w[3] = {1, 0, 1};
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, CLOUD, w, 3, &got), HX_EDEGENERATE);
    /* A good source onto a single point. */
    hx_vec3 same[6];
    for (int i = 0; i < 6; i++)
        same[i] = hx_vec3_make(1, 2, 3);
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, same, NULL, 6, &got), HX_EDEGENERATE);
    assert_int_equal(hx_linalg_rigid_fit(same, CLOUD, NULL, 6, &got), HX_EDEGENERATE);
    /* Nearly collinear: 1e-4 of the extent off the line is below the limit. */
    hx_vec3 bent[3] = {{0, 0, 0}, {50, 0.005f, 0}, {100, 0, 0}};
    assert_int_equal(hx_linalg_rigid_fit(bent, bent, NULL, 3, &got), HX_EDEGENERATE);
    /* ... 1e-2 off it is well determined. */
    hx_vec3 bent2[3] = {{0, 0, 0}, {50, 1.0f, 0}, {100, 0, 0}};
    assert_int_equal(hx_linalg_rigid_fit(bent2, bent2, NULL, 3, &got), HX_OK);
    const hx_xform I = hx_xform_identity();
    assert_xform_near(&got, &I, 1e-5, 1e-3);
}

/* Only the weights' ratios matter and the rotation does not depend on the
 * unit of length: weights and sets of any finite size give the transform
 * the points were made with (unscaled, the sums overflow from weights of
 * ~1e16 or extents of ~1e10 mm, and underflow for tiny ones). */
static void rigid_fit_any_finite_scale(void **state)
{
    (void)state;
    const hx_xform T = test_xform(0.7f, -0.4f, 0.25f, hx_vec3_make(15, -30, 600));
    hx_vec3 dst[7];
    for (int i = 0; i < 6; i++)
        dst[i] = hx_xform_apply(&T, CLOUD[i]);
    const float ws[5] = {1e16f, 1e17f, 1e38f, 1e-30f, 1e-44f};
    for (int k = 0; k < 5; k++) {
        const float w[6] = {ws[k], ws[k], 2.0f * ws[k], ws[k], ws[k], ws[k]};
        hx_xform got;
        assert_int_equal(hx_linalg_rigid_fit(CLOUD, dst, w, 6, &got), HX_OK);
        assert_xform_near(&got, &T, 1e-5, 1e-3);
    }
    /* The cloud and the translation scaled by f: the same rotation and f
     * times the translation, to the tolerances above relative to f. */
    const float fs[4] = {1e8f, 1e34f, 1e-20f, 1e-33f};
    for (int k = 0; k < 4; k++) {
        float f = fs[k];
        hx_xform Tf = T;
        Tf.t = hx_vec3_scale(T.t, f);
        hx_vec3 src[7];
        for (int i = 0; i < 6; i++) {
            src[i] = hx_vec3_scale(CLOUD[i], f);
            dst[i] = hx_xform_apply(&Tf, src[i]);
        }
        /* A weight-0 point stays out, even one of a size the scaling of
         * the others would overflow. */
        src[6] = hx_vec3_make(3e38f, -3e38f, 3e38f);
        dst[6] = hx_vec3_make(-3e38f, 3e38f, 1.0f);
        const float w[7] = {1, 1, 1, 1, 1, 1, 0};
        hx_xform got;
        assert_int_equal(hx_linalg_rigid_fit(src, dst, NULL, 6, &got), HX_OK);
        Tf.t = hx_vec3_scale(Tf.t, 1.0f / f);
        got.t = hx_vec3_scale(got.t, 1.0f / f);
        assert_xform_near(&got, &Tf, 1e-5, 1e-3);
        assert_int_equal(hx_linalg_rigid_fit(src, dst, w, 7, &got), HX_OK);
        got.t = hx_vec3_scale(got.t, 1.0f / f);
        assert_xform_near(&got, &Tf, 1e-5, 1e-3);
    }
    /* A translation of 4e38 mm along x has no float: the points about
     * x = -3e38 go to about x = 1e38, unrotated. */
    hx_vec3 src[6];
    for (int i = 0; i < 6; i++) {
        hx_vec3 o = hx_vec3_scale(CLOUD[i], 1e35f);
        src[i] = hx_vec3_add(hx_vec3_make(-3e38f, 0, 0), o);
        dst[i] = hx_vec3_add(hx_vec3_make(1e38f, 0, 0), o);
    }
    hx_xform got = hx_xform_identity();
    assert_int_equal(hx_linalg_rigid_fit(src, dst, NULL, 6, &got), HX_EINVAL);
    const hx_xform I = hx_xform_identity();
    assert_xform_near(&got, &I, 0.0, 0.0); /* untouched */
}

static void rigid_fit_rejects_bad_arguments(void **state)
{
    (void)state;
    hx_xform got;
    assert_int_equal(hx_linalg_rigid_fit(NULL, CLOUD, NULL, 6, &got), HX_EINVAL);
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, NULL, NULL, 6, &got), HX_EINVAL);
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, CLOUD, NULL, 6, NULL), HX_EINVAL);
    const float neg[6] = {1, 1, 1, -1, 1, 1};
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, CLOUD, neg, 6, &got), HX_EINVAL);
    const float nanw[6] = {1, 1, NAN, 1, 1, 1};
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, CLOUD, nanw, 6, &got), HX_ENONFINITE);
    hx_vec3 bad[6];
    memcpy(bad, CLOUD, sizeof bad);
    bad[4].y = INFINITY;
    assert_int_equal(hx_linalg_rigid_fit(CLOUD, bad, NULL, 6, &got), HX_ENONFINITE);
    assert_int_equal(hx_linalg_rigid_fit(bad, CLOUD, NULL, 6, &got), HX_ENONFINITE);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(cholesky_3x3_by_hand),
    cmocka_unit_test(cholesky_solve_3x3),
    cmocka_unit_test(spd_inverse_3x3_by_hand),
    cmocka_unit_test(cholesky_rejects_non_spd),
    cmocka_unit_test(cholesky_rejects_bad_arguments),
    cmocka_unit_test(spd_inverse_12x12_multiplies_back),
    cmocka_unit_test(eigen_3x3_constructed),
    cmocka_unit_test(eigen_2x2_by_hand),
    cmocka_unit_test(eigen_diagonal_sorted_and_signed),
    cmocka_unit_test(eigen_6x6_repeated),
    cmocka_unit_test(eigen_any_finite_scale),
    cmocka_unit_test(eigen_rejects_bad_input),
    cmocka_unit_test(rotvec_maps_by_hand),
    cmocka_unit_test(rotvec_round_trip),
    cmocka_unit_test(rigid_fit_recovers_exact_transform),
    cmocka_unit_test(rigid_fit_weights),
    cmocka_unit_test(rigid_fit_always_proper),
    cmocka_unit_test(rigid_fit_degenerate),
    cmocka_unit_test(rigid_fit_any_finite_scale),
    cmocka_unit_test(rigid_fit_rejects_bad_arguments),
};

HX_TEST_MAIN("linalg", tests)
