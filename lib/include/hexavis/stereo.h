/**
 * @file stereo.h
 * @brief Rectified-stereo triangulation (paper eqs. 3, 4 and 9) and its inverse.
 *
 * Coordinates are those of the rectified left camera: x right, y down, z
 * along the optical axis, in mm.  The right camera sits at +baseline on x.
 * A point (X, Y, Z) projects to
 *
 *     u_l = fx X / Z + cx        v_l = fy Y / Z + cy
 *     u_r = fx (X - D_c) / Z + cx_right
 *
 * so the disparity (u_l - cx) - (u_r - cx_right) is fx D_c / Z.  With the
 * usual zero-disparity rectification cx_right equals cx and this is the
 * paper's u_l - u_r.
 */
#ifndef HEXAVIS_STEREO_H
#define HEXAVIS_STEREO_H

#include "hexavis/vec.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Rectified stereo parameters (OpenCV's P1/P2 after stereoRectify). */
typedef struct hx_stereo_rig {
    float baseline_mm; /**< D_c: distance between the optical centres, mm, > 0 */
    float fx_px;       /**< rectified focal length along u, px, > 0 */
    float fy_px;       /**< rectified focal length along v, px, > 0 */
    float cx_px;       /**< rectified principal point of the left camera, px */
    float cy_px;       /**< rectified principal point of the left camera, px */
    float cx_right_px; /**< rectified principal point u of the right camera, px */
} hx_stereo_rig;

/**
 * A marker seen by both cameras: the three image coordinates the paper uses,
 * in px of the rectified images (v_r equals v_l after rectification).  The
 * same type carries a correction (δu_l, δv_l, δu_r) of eq. (9).
 */
typedef struct hx_stereo_obs {
    float ul_px;
    float vl_px;
    float ur_px;
} hx_stereo_obs;

/** The paper's example rig (D_c = 120 mm, f = 700 px) for a 640x480 image. */
hx_stereo_rig hx_stereo_default_rig(void);

/**
 * @brief Check a rig before use.
 * @retval HX_OK         the rig can be used
 * @retval HX_EINVAL     rig is NULL, or baseline or a focal length is not positive
 * @retval HX_ENONFINITE a field is NaN or infinite
 */
int hx_stereo_check_rig(const hx_stereo_rig *rig);

/**
 * @brief Triangulate one marker, eq. (3).
 * @param rig    a rig that passed hx_stereo_check_rig()
 * @param obs    image coordinates, px
 * @param out_mm the point in the left rectified camera frame, mm
 * @retval HX_OK         out_mm written
 * @retval HX_EINVAL     a pointer is NULL
 * @retval HX_ENONFINITE an image coordinate is NaN or infinite
 * @retval HX_EDISPARITY the disparity is zero or negative (point at or behind
 *                       infinity), or the point has no float coordinates:
 *                       the disparity overflows (image coordinates ~1e38 px
 *                       apart), or is so small that the depth or x, y
 *                       overflow; out_mm is left untouched
 */
int hx_stereo_triangulate(const hx_stereo_rig *rig, const hx_stereo_obs *obs,
                          hx_vec3 *out_mm);

/**
 * @brief Triangulate a marker whose image coordinates are shifted by a
 *        correction, eq. (9): the observation used is obs + delta.
 * @param delta the correction in px; NULL means none
 * @return as hx_stereo_triangulate(), with HX_ENONFINITE also for a NaN or
 *         infinite delta, and HX_EDISPARITY also when obs + delta overflows
 */
int hx_stereo_triangulate_corrected(const hx_stereo_rig *rig,
                                    const hx_stereo_obs *obs,
                                    const hx_stereo_obs *delta,
                                    hx_vec3 *out_mm);

/**
 * @brief Project a point into both rectified images (the inverse of eq. 3),
 *        optionally with the 3x3 Jacobian d(u_l, v_l, u_r)/d(X, Y, Z).
 * @param p_mm      a point in the left rectified camera frame, mm
 * @param out       its image coordinates, px
 * @param jac       NULL, or receives the Jacobian, px/mm, row-major
 * @retval HX_OK         out (and jac) written
 * @retval HX_EINVAL     rig, p_mm or out is NULL
 * @retval HX_ENONFINITE p_mm has a NaN or infinite coordinate
 * @retval HX_EDEGENERATE the point is not in front of the cameras (Z <= 0),
 *                       or is so close to their plane (or so far off-axis)
 *                       that an image coordinate, or with jac an entry of
 *                       the Jacobian, overflows float (for X and Y of a
 *                       few hundred mm: Z below ~1e-34 mm, or with jac
 *                       ~1e-17 mm); out and jac are left untouched
 */
int hx_stereo_project(const hx_stereo_rig *rig, const hx_vec3 *p_mm,
                      hx_stereo_obs *out, float jac[3][3]);

#ifdef __cplusplus
}
#endif
#endif
