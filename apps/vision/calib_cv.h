/*
 * The OpenCV side of calib.h (calib_cv.cpp), behind a C API that only
 * calib.c uses: what needs cv:: types stays there, the logic stays in C.
 */
#ifndef HEXAVIS_VISION_CALIB_CV_H
#define HEXAVIS_VISION_CALIB_CV_H

#include "calib.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Per-camera calibrateCamera, then stereoCalibrate and stereoRectify, on n
 * pairs of corner sets (cols*rows (u, v) each, pair i at offset
 * i*cols*rows*2).  Fills every field of out but epipolar_px and rig.
 */
int hx_calib_cv_calibrate(const hx_vision_calib_config *cfg, const float *corners_l,
                          const float *corners_r, size_t n, int width, int height,
                          hx_vision_calib *out, char *err, size_t err_size);

/*
 * undistortPoints with K, D and optionally R (3x3) and P (3x4, or NULL for
 * normalised coordinates times K: the undistorted pixel frame).
 */
int hx_calib_cv_undistort(const double K[9], const double *D, int n_dist,
                          const double *R, const double *P, const float *in_px,
                          size_t n, float *out_px);

/* The FileStorage YAML of a calibration, in a new NUL-terminated heap
 * buffer (the caller frees it), and its read (without the rig; *unit_given
 * says whether the file had length_unit, calib->length_unit is set only
 * then). */
int hx_calib_cv_yaml(const hx_vision_calib *calib, char **text, char *err, size_t err_size);
int hx_calib_cv_read(const char *path, hx_vision_calib *calib, bool *unit_given, char *err,
                     size_t err_size);

#ifdef __cplusplus
}
#endif
#endif
