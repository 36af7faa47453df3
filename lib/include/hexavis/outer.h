/**
 * @file outer.h
 * @brief The outer loop of the hybrid controller (paper Section 2, Figure 2):
 *        the reference handed to inverse kinematics is corrected by what the
 *        cameras measure, so that disturbances behind the motor encoders
 *        (gearbox backlash and compliance, gravity sag, transmission error)
 *        are taken out.
 *
 * The reference is the desired pose plus an offset c, x_r = x_d + c.  After
 * each accepted measurement x_c of the plate:
 *
 *     e = x_d − x_c                         (angles wrapped to [−π, π))
 *     converged  ⇔  |e_xyz| ≤ tol_mm  and  |e_α|, |e_β|, |e_γ| ≤ tol_rad
 *     otherwise  Δ = K e,  |Δ_xyz| ≤ max_step_mm (the vector is scaled),
 *                          |Δ_angle| ≤ max_step_rad (each is clipped)
 *                c ← c + Δ, |c_xyz| ≤ max_offset_mm, |c_angle| ≤ max_offset_rad
 *
 * A converged measurement leaves c alone, so noise inside the tolerance is
 * not chased.  The steps and the offset are bounded so that one bad
 * measurement (or a wrong calibration) can move the plate only a known
 * amount.  Position and angle offsets add component-wise: the corrections
 * are a few millimetres and tenths of a degree, where Z-Y-X Euler angles add
 * like a rotation vector to first order.
 *
 * Iterations: the caller moves to a target, waits for the plate to settle,
 * measures and updates, and repeats until hx_outer_update() reports
 * converged or exhausted (max_iterations updates since hx_outer_target()).
 * The offset is kept from one target to the next: the bias varies slowly
 * over the workspace, so the last one is the best first guess.
 */
#ifndef HEXAVIS_OUTER_H
#define HEXAVIS_OUTER_H

#include "hexavis/pose.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Settings; hx_outer_default_config() fills them. */
typedef struct hx_outer_config {
    float gain;            /**< K, 0 < K <= 1, unitless; default 0.6 */
    float max_step_mm;     /**< per update, mm, > 0; default 2 */
    float max_step_rad;    /**< per update and angle, rad, > 0; default 0.5° */
    float max_offset_mm;   /**< |c_xyz| bound, mm, > 0; default 5 */
    float max_offset_rad;  /**< per angle of c, rad, > 0; default 2° */
    float tol_mm;          /**< convergence, position, mm, >= 0; default 0.05 */
    float tol_rad;         /**< convergence, per angle, rad, >= 0; default 0.06° */
    int max_iterations;    /**< updates per target, >= 1; default 4 */
} hx_outer_config;

/** @brief The defaults documented in hx_outer_config. */
hx_outer_config hx_outer_default_config(void);

/** One outer loop; caller-owned, no internals beyond these. */
typedef struct hx_outer {
    hx_outer_config cfg;
    hx_pose offset;        /**< c, mm and rad */
    int iterations;        /**< updates since hx_outer_target() */
} hx_outer;

/** What one update did. */
typedef struct hx_outer_step {
    hx_pose error;         /**< e = x_d − x_c, mm and rad */
    float error_mm;        /**< |e_xyz| */
    float error_rad;       /**< max |e_angle| */
    bool converged;        /**< e within tolerance: c unchanged */
    bool step_clipped;     /**< Δ was limited by max_step_* */
    bool offset_clipped;   /**< c was limited by max_offset_* */
    bool exhausted;        /**< not converged and max_iterations reached */
} hx_outer_step;

/**
 * @brief Check the settings and start with a zero offset.
 * @retval HX_OK         ready
 * @retval HX_EINVAL     NULL, or a setting outside its range
 * @retval HX_ENONFINITE a setting is NaN or infinite
 */
int hx_outer_init(hx_outer *o, const hx_outer_config *cfg);

/** @brief Offset back to zero and the iteration count too. */
void hx_outer_reset(hx_outer *o);

/** @brief A new target: the iteration count restarts, the offset stays. */
void hx_outer_target(hx_outer *o);

/**
 * @brief Take one measurement into the offset.
 * @param desired  x_d at the time the images were taken
 * @param measured x_c from the cameras
 * @param step     NULL, or receives what was done
 * @retval HX_OK         offset updated (or left, when converged)
 * @retval HX_EINVAL     a pointer other than step is NULL, or the poses are
 *                       too far apart for a float to hold their difference
 *                       (a coordinate, an angle or |e_xyz| beyond FLT_MAX,
 *                       ~3.4e38): nothing changed, step not written
 * @retval HX_ENONFINITE a pose holds NaN or an infinity: nothing changed,
 *                       step not written
 */
int hx_outer_update(hx_outer *o, const hx_pose *desired, const hx_pose *measured,
                    hx_outer_step *step);

/** @brief x_r = x_d + c. */
void hx_outer_reference(const hx_outer *o, const hx_pose *desired, hx_pose *reference);

/** @brief x_r = x_d + offset, for an offset other than the loop's own (one
 *         being blended in, say); hx_outer_reference() is this with o->offset. */
void hx_outer_reference_with(const hx_pose *offset, const hx_pose *desired,
                             hx_pose *reference);

#ifdef __cplusplus
}
#endif
#endif
