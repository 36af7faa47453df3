/**
 * @file rigid.h
 * @brief The rigid-model adjustment: a stereo pose estimate of the active
 *        plate that fits the whole known marker layout to the pixels.
 *
 * The paper's adjustment (Section 4, eq. 11) moves the twelve image
 * coordinates until the triangulated markers satisfy the distance and
 * coplanarity constraints; those constrain only the shape, so any rigid
 * motion of the four points leaves J unchanged.  This method uses all that
 * is known instead: the four marker positions in the plate frame (all six
 * pairwise distances, and planarity) define a rigid body with six degrees of
 * freedom, and its pose is chosen to minimise the sum of squared differences
 * between the twelve observed coordinates (u_l, v_l, u_r per marker) and
 * those of the layout projected through the rig:
 *
 *     min over (R, t) of  sum_i |obs_i - project(R q_i + t)|^2   (px^2)
 *
 * started from Horn's fit of the layout to the triangulated raw points.  The
 * minimiser is a damped Newton method: Levenberg-Marquardt damping on the
 * exact Hessian of the squared residuals, with a Gauss-Newton step (JᵀJ)
 * where that Hessian is not positive definite or its step fails.  Gauss-
 * Newton alone converges worse here: the tilt of a plate facing the
 * cameras changes its image little to first order, so the second-order
 * term Gauss-Newton drops is as large as the one it keeps.  Measured on the
 * default scenes of tests/support (1000, as in bench_rigid), this solver
 * with its Newton step taken out needs 5.7 iterations on average where it
 * converges and leaves 5 % unconverged after 20; as it is, 3.9 and none.
 * With Gaussian pixel noise of equal
 * deviation on every coordinate the answer is the maximum-likelihood pose,
 * and the adjusted markers have exactly the layout's shape (J = 0 up to float
 * rounding).
 *
 * What it cannot do: it fits in the rig it is given, so a calibration error
 * (baseline, focal length, principal point) biases the pose much as it biases
 * raw triangulation.  On the synthetic scenes of tests/support (400-800 mm,
 * 0.3 px, 1 % baseline and focal errors, 2 px principal point) it cuts the
 * mean marker error caused by pixel noise alone to ~0.6 of raw triangulation
 * (the plate position to ~0.45), but the error caused by calibration alone
 * only to ~0.95, so ~0.9 with both (4.6 -> 4.2 mm).
 */
#ifndef HEXAVIS_RIGID_H
#define HEXAVIS_RIGID_H

#include "hexavis/markers.h"
#include "hexavis/stereo.h"
#include "hexavis/vec.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Settings of hx_rigid_solve(). */
typedef struct hx_rigid_config {
    /** Cap on iterations, >= 1.  Each tries a Newton step and, if that
     *  fails (an indefinite Hessian, or a step that raises the cost), a
     *  Gauss-Newton one; taken or not, it counts.  Default 20; a solve takes
     *  3 to 5 (the last confirms convergence), rarely up to 13. */
    int max_iterations;
    /** Converged when a step moves no marker by more than this, mm, > 0.
     *  Default 1e-3 mm: float rounding of the pixel coordinates alone
     *  moves a marker at 800 mm by a few 1e-4 mm in depth, so a tighter
     *  tolerance only spends iterations on noise. */
    float step_tol_mm;
    /** Initial Levenberg-Marquardt damping λ, relative to diag(JᵀJ)
     *  (Marquardt's scaling), unitless, >= 0; default 1e-3.  It damps both
     *  steps an iteration tries (Newton's on the exact Hessian, then Gauss-
     *  Newton's), falls tenfold after an iteration that takes a step and
     *  rises tenfold after one that takes none (from 0 it becomes 1e-3).  0 is
     *  not Gauss-Newton: the first iteration tries the undamped Newton
     *  step, then the undamped Gauss-Newton one, and it converges as fast
     *  as the default (3.9 iterations on average either way). */
    float lm_lambda;
    /** How σ in the covariance σ² (JᵀJ)⁻¹ is chosen.  false (default): σ is
     *  pixel_sigma_px, the detector's known noise, which gives a covariance
     *  that does not itself fluctuate.  true: σ is estimated from the
     *  residual, σ² = sum r² / (12 - 6); unbiased, but with only 6 degrees of
     *  freedom a single estimate is off by ±58 % in σ² (1 standard
     *  deviation), and it also absorbs calibration error. */
    bool sigma_from_residual;
    /** The standard deviation of one image coordinate, px, > 0 when
     *  sigma_from_residual is false (else unused).  Default 0.3 px, a
     *  sub-pixel blob detector's centroid noise. */
    float pixel_sigma_px;
} hx_rigid_config;

/** The defaults documented field by field in hx_rigid_config. */
hx_rigid_config hx_rigid_default_config(void);

/** The outcome of hx_rigid_solve(). */
typedef struct hx_rigid_result {
    /** The plate pose in the rectified left camera frame:
     *  p_cam = R p_plate + t, t in mm (t is where the plate origin is). */
    hx_xform plate_in_cam;
    /** The layout's markers through plate_in_cam, camera frame, mm: the
     *  adjusted marker coordinates. */
    hx_marker_set markers;
    /** Covariance of the pose as the 6-vector (w_x, w_y, w_z, t_x, t_y,
     *  t_z): w is a small rotation vector in rad, in the camera frame,
     *  applied on the left about the plate origin (R_true = exp([w]x) R),
     *  t the translation in mm.  Units rad^2, rad mm and mm^2. */
    float cov[6][6];
    /** σ used for cov, px (configured or estimated). */
    float sigma_px;
    /** Root mean square of the 12 residuals at the solution, px. */
    float rms_px;
    /** Levenberg-Marquardt iterations spent. */
    int iterations;
    /** true when the step tolerance was met (false only with
     *  HX_ENOCONVERGE). */
    bool converged;
} hx_rigid_result;

/**
 * @brief Fit the rigid marker layout to one stereo observation of the four
 *        markers.
 *
 * @param cfg    settings from hx_rigid_default_config(), possibly changed
 * @param rig    the (calibrated) rig the pixels are interpreted in
 * @param layout the marker positions on the plate, plate frame, mm
 * @param obs    the four observations, indexed by hx_marker_id, px
 * @param out    receives the result
 * @retval HX_OK          out written, out->converged is true
 * @retval HX_EINVAL      a pointer is NULL, a cfg field is out of range, or
 *                        the rig has a non-positive baseline or focal length
 * @retval HX_ENONFINITE  an observation, layout, rig or cfg value is NaN or
 *                        infinite
 * @retval HX_EDISPARITY  a marker's disparity is zero or negative, so the
 *                        starting point cannot be triangulated
 * @retval HX_EDEGENERATE the layout (or the triangulated points) is
 *                        coincident or collinear, the pose is not
 *                        observable (singular JᵀJ), or the fit put a marker
 *                        behind the cameras
 * @retval HX_ENOCONVERGE max_iterations passed without meeting step_tol_mm;
 *                        out then holds the last accepted pose, with its
 *                        covariance, and converged = false
 */
int hx_rigid_solve(const hx_rigid_config *cfg, const hx_stereo_rig *rig,
                   const hx_marker_layout *layout,
                   const hx_stereo_obs obs[HX_MARKER_COUNT], hx_rigid_result *out);

#ifdef __cplusplus
}
#endif
#endif
