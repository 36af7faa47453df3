/**
 * @file pose.h
 * @brief The pose of the active plate from its four markers (paper Section 5).
 *
 * The markers, measured in the camera frame, are carried into the robot's
 * base frame {O} by a rigid camera->robot transform.  Then, as in the paper:
 *  - the position is the blue marker's (more precisely the plate origin,
 *    which is the blue marker for the default layout: blue at the centre);
 *  - α (about z) is the angle between the x axis and the line blue->red;
 *  - β (about y) and γ (about x) are the tilts of the plane Π through red,
 *    yellow and green.
 * The paper gives these as geometric angles; taken literally, "the angle
 * between Π and the OYZ plane" is 90° for a level plate.  hexavis reads
 * them as the Z-Y-X Euler angles of the plate, R = Rz(α) Ry(β) Rx(γ),
 * computed from the orthonormal frame {x: blue->red in Π, z: normal of Π}.
 * For the default layout that is exactly the paper's construction: the
 * projection of blue->red on OXY makes the angle α with x, and the normal of
 * Π, turned back by -α about z, leans by β in the OXZ plane and by γ out of
 * it.  The unit test checks the two against each other.
 */
#ifndef HEXAVIS_POSE_H
#define HEXAVIS_POSE_H

#include "hexavis/markers.h"
#include "hexavis/vec.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** A plate pose in {O}: the paper's x = (X, Y, Z, α, β, γ). */
typedef struct hx_pose {
    float x_mm, y_mm, z_mm;
    float alpha_rad; /**< about z, applied first from {O} (yaw) */
    float beta_rad;  /**< about the once-turned y (pitch) */
    float gamma_rad; /**< about the twice-turned x (roll) */
} hx_pose;

typedef struct hx_pose_config {
    hx_xform robot_from_cam;  /**< p_O = R p_cam + t, t in mm; identity by default */
    hx_marker_layout layout;  /**< marker positions in {P}; hx_marker_default_layout() */
} hx_pose_config;

hx_pose_config hx_pose_default_config(void);

/** @return true when all six fields of p are finite. */
bool hx_pose_is_finite(const hx_pose *p);

typedef struct hx_pose_result {
    hx_pose pose;
    hx_mat3 R;              /**< plate orientation in {O}: p_O = R p_P + position */
    float quat_wxyz[4];     /**< the same rotation as a unit quaternion, w >= 0 */
    hx_marker_set markers;  /**< the markers in {O}, mm */
} hx_pose_result;

/**
 * @brief The plate pose from measured marker centres.
 * @param cfg        camera->robot transform and marker layout
 * @param markers_cam marker centres in the camera frame, mm (raw or adjusted)
 * @param out        the pose, its rotation matrix and quaternion
 * @retval HX_OK          out written
 * @retval HX_EINVAL      a pointer is NULL
 * @retval HX_ENONFINITE  a marker coordinate is NaN or infinite
 * @retval HX_EDEGENERATE red, yellow and green are collinear, or blue->red is
 *                        perpendicular to Π, in the measurement or the layout
 */
int hx_pose_from_markers(const hx_pose_config *cfg, const hx_marker_set *markers_cam,
                         hx_pose_result *out);

/** @brief R = Rz(α) Ry(β) Rx(γ). */
hx_mat3 hx_rot_from_zyx(float alpha_rad, float beta_rad, float gamma_rad);

/**
 * @brief The Z-Y-X Euler angles of a rotation matrix, β in [-π/2, π/2].
 *        At β = ±π/2 (never reached by a plate) γ is set to 0.
 */
void hx_rot_to_zyx(const hx_mat3 *R, float *alpha_rad, float *beta_rad, float *gamma_rad);

/** @brief The unit quaternion (w, x, y, z), w >= 0, of a rotation matrix. */
void hx_rot_to_quat(const hx_mat3 *R, float quat_wxyz[4]);

/**
 * @brief An angle taken to [−π, π), for differences of Euler angles; NaN
 *        stays NaN and ±∞ gives NaN.
 *
 * Exact (a itself) inside the range and for |a| < 3π a - 2π rounded once.
 * Larger angles are reduced by 2π rounded to a float, which is 2.8e-8 of
 * itself off: the result then drifts from the true angle by |a| 2.8e-8 rad,
 * but stays in the range for every finite a.
 */
float hx_angle_wrap_pi(float a_rad);

#ifdef __cplusplus
}
#endif
#endif
