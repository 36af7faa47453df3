/**
 * @file camera_sim.h
 * @brief The simulated camera's calibration: the TRUE stereo parameters of a
 *        hx_render_stereo rig, a "calibrated" set that is off by configured
 *        amounts (what a real calibration would hand the app), and thin
 *        OpenCV checks (projectPoints, findChessboardCorners) for the tests
 *        (host code, OpenCV behind a C API).
 *
 * Conventions are OpenCV's stereo ones: camera 1 is the left camera, a point
 * goes from the left to the right camera frame as x_r = R x_l + T (T in mm),
 * and R1 R2 P1 P2 Q come from cv::stereoRectify with CALIB_ZERO_DISPARITY
 * and alpha 0 at the image size: the fields of apps/vision/calib.h's
 * hx_vision_calib, through whose hx_vision_calib_write() hx-render writes
 * these sets as the files hx-calib writes.
 */
#ifndef HX_SIM_CAMERA_SIM_H
#define HX_SIM_CAMERA_SIM_H

#include "render.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** A stereo calibration in OpenCV's terms; matrices row-major. */
typedef struct hx_camsim_calib {
    int image_width, image_height; /**< px */
    double square_mm;   /**< board square of the file (lengths are mm); default board's 25 */
    double K[2][9];     /**< K1, K2 */
    double D[2][5];     /**< D1, D2: k1 k2 p1 p2 k3 */
    double R[9];        /**< left -> right rotation */
    double T[3];        /**< left -> right translation, mm */
    double E[9], F[9];  /**< essential and fundamental matrices, x_rᵀ F x_l = 0 (pixels) */
    double Rr[2][9];    /**< R1, R2 */
    double P[2][12];    /**< P1, P2 (3x4) */
    double Q[16];       /**< 4x4 */
} hx_camsim_calib;

/** How far the "calibrated" set is off; every amount is a magnitude, the
 *  seed draws its sign or direction. */
typedef struct hx_camsim_error_config {
    double baseline_mm;   /**< |T_cal| - |T_true| = ±baseline_mm (T keeps its direction); default 0.5 */
    double focal_px;      /**< each of fx, fy of each camera off by ±focal_px; default 3 */
    double principal_px;  /**< each camera's (cx, cy) moved by a vector of this length; default 2 */
    /** R_cal = Rodrigues(ω) R_true with |ω| = rotation_rad about a seeded
     *  axis (the right camera turned relative to the left); default 1 mrad */
    double rotation_rad;
    double k1_delta;      /**< added to k1 of both cameras, signed, not seeded; default 0 */
    uint64_t seed;        /**< default 7 */
} hx_camsim_error_config;

hx_camsim_error_config hx_camsim_default_error_config(void);

/** The offsets actually applied: calibrated minus true. */
typedef struct hx_camsim_error {
    double baseline_mm;
    double fx_px[2], fy_px[2], cx_px[2], cy_px[2];
    double rot_vec_rad[3]; /**< ω */
} hx_camsim_error;

/**
 * @brief The true calibration of a rig (K and D from the cameras, R and T
 *        from their poses, E, F and the rectification computed).
 * @retval HX_OK          out written
 * @retval HX_EINVAL      a pointer is NULL, or the two images differ in size
 * @retval HX_EDEGENERATE the cameras coincide (no baseline)
 */
int hx_camsim_true_calib(const hx_render_stereo *rig, hx_camsim_calib *out);

/**
 * @brief The true calibration put off by err, then rectified again.
 * @param applied NULL, or receives the offsets drawn
 * @return as hx_camsim_true_calib(); HX_EINVAL also for a negative amount or a
 *         baseline error that would leave no baseline
 */
int hx_camsim_calibrated(const hx_render_stereo *rig, const hx_camsim_error_config *err,
                         hx_camsim_calib *out, hx_camsim_error *applied);

/**
 * @brief cv::projectPoints for points of {O} seen by one camera (a peer of
 *        hx_render_project for the tests).
 * @retval HX_OK, HX_EINVAL
 */
int hx_camsim_cv_project(const hx_render_camera *cam, int distort, const double *p_o_mm,
                         size_t n, double *uv_px);

/**
 * @brief cv::findChessboardCorners, then cv::cornerSubPix (11x11 window), on
 *        a BGR8 image.
 * @param corners_px receives cols*rows (u, v) pairs in OpenCV's order
 * @retval HX_OK         found
 * @retval HX_EINVAL     a pointer is NULL or a size is not positive
 * @retval HX_EDEGENERATE the board was not found
 */
int hx_camsim_cv_find_chessboard(const uint8_t *bgr, int width, int height, int cols,
                                 int rows, double *corners_px);

/**
 * @brief Write a BGR8 image (row-major, no padding) as PNG.
 * @retval HX_OK, HX_EINVAL, HX_EPROTO (OpenCV could not write it)
 */
int hx_camsim_write_png(const char *path, const uint8_t *bgr, int width, int height);

#ifdef __cplusplus
}
#endif
#endif
