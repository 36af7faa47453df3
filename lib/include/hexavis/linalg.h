/**
 * @file linalg.h
 * @brief Small dense linear algebra on caller-owned arrays: Cholesky
 *        factorisation, solve and SPD inverse, the symmetric Jacobi
 *        eigen-decomposition, rotation-vector maps and Horn's weighted
 *        absolute orientation (best-fit rigid transform).
 *
 * Matrices are row-major float arrays, a[i * n + j] is row i, column j, with
 * the size n passed in.  Nothing here allocates or needs a workspace; every
 * routine is O(n^3) or better and is meant for n up to a dozen or so (normal
 * equations of pose and kinematics problems), where a plain triple loop is
 * both the fastest and the most accurate choice in single precision.
 */
#ifndef HEXAVIS_LINALG_H
#define HEXAVIS_LINALG_H

#include "hexavis/vec.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Cholesky factorisation A = L Lᵀ of a symmetric positive definite
 *        matrix.
 *
 * Only the lower triangle of a (diagonal included) is read, so the upper one
 * may hold anything.  l receives L in its lower triangle and zeros above the
 * diagonal.  l may equal a (in place); otherwise they must not overlap.
 *
 * @param a n x n, row-major
 * @param l n x n, row-major, receives L
 * @param n the order, >= 1
 * @retval HX_OK          l written
 * @retval HX_EINVAL      a pointer is NULL or n is 0
 * @retval HX_ENONFINITE  an entry of the lower triangle is NaN or infinite
 * @retval HX_EDEGENERATE a pivot is not positive enough: it is below
 *                        n * FLT_EPSILON of its diagonal entry, i.e. A is
 *                        not positive definite or so near singular that the
 *                        pivot is nothing but rounding; l is then partly
 *                        written
 */
int hx_linalg_cholesky(const float *a, float *l, size_t n);

/**
 * @brief Solve L Lᵀ x = b, given the factor from hx_linalg_cholesky().
 * @param l n x n factor (only the lower triangle is read)
 * @param b right-hand side, n
 * @param x solution, n; may equal b
 * @param n the order, >= 1
 * @retval HX_OK         x written
 * @retval HX_EINVAL     a pointer is NULL or n is 0
 * @retval HX_ENONFINITE b holds a NaN or an infinity (x untouched), or the
 *                       solution overflows (x then holds it, partly inf)
 */
int hx_linalg_cholesky_solve(const float *l, const float *b, float *x, size_t n);

/**
 * @brief Solve A x = b for a symmetric positive definite A, factorising it
 *        in place.
 * @param a n x n; overwritten by its Cholesky factor
 * @param b right-hand side, n
 * @param x solution, n; may equal b
 * @param n the order, >= 1
 * @return as hx_linalg_cholesky(), then as hx_linalg_cholesky_solve()
 */
int hx_linalg_spd_solve(float *a, const float *b, float *x, size_t n);

/**
 * @brief Inverse of a symmetric positive definite matrix, through its
 *        Cholesky factor (A⁻¹ = L⁻ᵀ L⁻¹); the result is exactly symmetric.
 *
 * Only the lower triangle of a is read.  inv may equal a (in place);
 * otherwise they must not overlap.
 * @param a   n x n, row-major
 * @param inv n x n, receives A⁻¹ (both triangles)
 * @param n   the order, >= 1
 * @return as hx_linalg_cholesky()
 */
int hx_linalg_spd_inverse(const float *a, float *inv, size_t n);

/**
 * @brief Eigenvalues and eigenvectors of a symmetric matrix by cyclic Jacobi
 *        rotations.
 *
 * Accurate to a few float ulps of the largest |eigenvalue|, repeated
 * eigenvalues included, for entries of any finite size (a matrix whose
 * largest |entry| is beyond 2^+-32 is worked on scaled by a power of two);
 * eigenvectors of a repeated eigenvalue are an arbitrary orthonormal basis
 * of its eigenspace.  Each eigenvector's sign is chosen so that its
 * component of largest magnitude is positive.
 *
 * @param a      n x n symmetric, row-major; destroyed (used as the work
 *               matrix, it ends close to diagonal).  Both triangles are read
 *               and must agree.
 * @param n      the order, >= 1
 * @param eigval receives the n eigenvalues in descending order
 * @param eigvec NULL, or n x n receiving the unit eigenvectors as columns:
 *               column k (eigvec[i * n + k], i = 0..n-1) goes with eigval[k]
 * @retval HX_OK          eigval (and eigvec) written
 * @retval HX_EINVAL      a or eigval is NULL, n is 0, a is not symmetric
 *                        (a mirrored pair differs by more than 1e-5 of the
 *                        largest |entry|; smaller differences are averaged),
 *                        or an eigenvalue is beyond FLT_MAX in magnitude, so
 *                        that no float holds it (possible only with entries
 *                        within a factor n of FLT_MAX); eigval and eigvec
 *                        are then partly written
 * @retval HX_ENONFINITE  an entry is NaN or infinite
 * @retval HX_ENOCONVERGE 50 sweeps did not diagonalise a (not seen in
 *                        practice: each sweep squares the off-diagonal norm)
 */
int hx_linalg_sym_eigen(float *a, size_t n, float *eigval, float *eigvec);

/**
 * @brief The rotation matrix of a rotation vector (axis times angle, rad),
 *        by Rodrigues' formula; exact to float rounding for every angle.
 */
hx_mat3 hx_linalg_rotvec_to_mat3(hx_vec3 w_rad);

/**
 * @brief The rotation vector of a rotation matrix: axis times angle, with
 *        the angle in [0, pi] rad.
 *
 * At an angle of exactly pi either axis sign is correct; one is returned.
 * @param R a rotation matrix (orthonormal, det +1, to float accuracy);
 *          any other finite matrix gives an unspecified but finite answer
 */
hx_vec3 hx_linalg_mat3_to_rotvec(const hx_mat3 *R);

/**
 * @brief Weighted least-squares rigid transform between two point sets
 *        (Horn's closed-form absolute orientation with unit quaternions).
 *
 * Finds the rotation R (a proper one, det +1, never a reflection) and
 * translation t that minimise sum_i w_i |dst_i - (R src_i + t)|^2, so that
 * hx_xform_apply(out, src_i) is close to dst_i.  Weights and coordinates
 * may have any finite size: both are scaled internally by powers of two,
 * which changes nothing in the answer but keeps the sums from overflowing.
 *
 * @param src     n points, mm
 * @param dst     n points, mm
 * @param weight  n weights >= 0 (unitless; only their ratios matter), or
 *                NULL for all 1
 * @param n       the number of points
 * @param out     receives the transform; untouched on error
 * @retval HX_OK          out written
 * @retval HX_EINVAL      src, dst or out is NULL, a weight is negative, or
 *                        a coordinate of the translation is beyond FLT_MAX
 *                        in magnitude, so that no float holds it (possible
 *                        only with coordinates near FLT_MAX)
 * @retval HX_ENONFINITE  a coordinate or weight is NaN or infinite
 * @retval HX_EDEGENERATE the rotation is not unique: fewer than 3 points of
 *                        positive weight, the points of either set are
 *                        coincident or collinear, or (for a dst that is a
 *                        mirror image of src) two proper rotations fit
 *                        equally well.  The test is on the gap
 *                        between the two largest eigenvalues of Horn's 4x4
 *                        matrix, which must exceed 1e-5 of the largest: for
 *                        a straight-ish set, the spread off its best line
 *                        must be above roughly 2e-3 of its extent.
 */
int hx_linalg_rigid_fit(const hx_vec3 *src, const hx_vec3 *dst, const float *weight,
                        size_t n, hx_xform *out);

#ifdef __cplusplus
}
#endif
#endif
