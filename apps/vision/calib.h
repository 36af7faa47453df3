/**
 * @file calib.h
 * @brief Stereo calibration of the camera pair from checkerboard image pairs,
 *        its YAML file, rectification of image points, and the
 *        camera->robot transform (host code, OpenCV behind a C API).
 *
 * The calibration follows OpenCV's usual path: corners per image
 * (findChessboardCorners, then cornerSubPix), calibrateCamera per camera,
 * stereoCalibrate from those intrinsics, stereoRectify with
 * CALIB_ZERO_DISPARITY so that both rectified principal points share one u
 * (the paper's disparity u_l - u_r).  The result is stored as one OpenCV
 * FileStorage YAML file with the keys image_width image_height square_mm
 * length_unit K1 D1 K2 D2 R T E F R1 R2 P1 P2 Q rms_px epipolar_px (see
 * hx_vision_calib_load() for which are required).  The names follow OpenCV's
 * stereo_calib sample where it has them, but its files are not read as they
 * are: it writes two (intrinsics.yml with M1 D1 M2 D2, extrinsics.yml with
 * R T R1 R2 P1 P2 Q), calls the camera matrices M1 M2, and has no E, F or
 * image size.
 *
 * Lengths (T, the baseline, P2, Q) are in mm when the board's square size
 * was given in mm, else in board squares (length_unit, hx_vision_length_unit);
 * a program that measures in mm loads with hx_vision_calib_load_mm(), which
 * refuses the latter.  Pixels are px.  Matrices are row-major doubles.
 * Functions that can fail return HX_OK or a negative hx_status and, when
 * err is not NULL, write a message into err that names the file, the image
 * or the key at fault.
 */
#ifndef HEXAVIS_VISION_CALIB_H
#define HEXAVIS_VISION_CALIB_H

#include "hexavis/drivers/host_out.h"
#include "hexavis/stereo.h"
#include "hexavis/vec.h"
#include "hexavis/markers.h"
#include "hexavis/pose.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Failures of this module beyond lib/'s hx_status codes (which it also
 * returns: HX_EINVAL, HX_EDEGENERATE, ...).  They sit well below lib/'s range.
 */
enum hx_vision_calib_status {
    HX_CALIB_EIO = -64,     /**< a file cannot be read, parsed or written */
    HX_CALIB_ENOBOARD = -65,/**< the board is not in an image, or too few pairs show it */
    HX_CALIB_EKEY = -66,    /**< a key is missing from a calibration file */
    HX_CALIB_ESIZE = -67,   /**< images of different sizes, or a matrix of the wrong size */
    HX_CALIB_EUNIT = -68,   /**< the lengths are in board squares where mm are needed */
    HX_CALIB_EVALUE = -69,  /**< a value in a calibration file is out of its range */
    HX_CALIB_EREFUSED = -70 /**< a calibration's result fails its checks (see hx_vision_calibrate_stereo) */
};

/** What a calibration's lengths are measured in. */
typedef enum hx_vision_length_unit {
    HX_VISION_LENGTH_MM = 0,     /**< mm: the board's square size was given in mm */
    HX_VISION_LENGTH_SQUARES = 1 /**< board squares: the square size was not known */
} hx_vision_length_unit;

/** Most distortion coefficients OpenCV uses (k1 k2 p1 p2 k3 k4 k5 k6 s1..s4 tx ty). */
#define HX_VISION_MAX_DIST 14

/** Which camera a point comes from. */
typedef enum hx_vision_side {
    HX_VISION_LEFT = 0,
    HX_VISION_RIGHT = 1
} hx_vision_side;

/** A calibrated stereo pair, as stored in the YAML file. */
typedef struct hx_vision_calib {
    int image_width, image_height; /**< px */
    double square_mm;     /**< side of the board square, mm; 1 with HX_VISION_LENGTH_SQUARES */
    hx_vision_length_unit length_unit; /**< the unit of T, the baseline, P2 and Q */
    double K[2][9];       /**< camera matrices, [HX_VISION_LEFT] is K1 */
    double D[2][HX_VISION_MAX_DIST]; /**< distortion, OpenCV order */
    int n_dist[2];        /**< how many of D are used: 4, 5, 8, 12 or 14 */
    double R[9];          /**< rotation left camera -> right camera: x_r = R x_l + T */
    double T[3];          /**< translation, length_unit */
    double E[9], F[9];    /**< essential and fundamental matrices (x_rᵀ F x_l = 0) */
    double Rr[2][9];      /**< rectifying rotations R1, R2 */
    double P[2][12];      /**< rectified projections P1, P2 (3x4) */
    double Q[16];         /**< disparity-to-depth matrix (4x4) */
    double rms_px;        /**< stereoCalibrate's RMS reprojection error, px */
    double epipolar_px;   /**< mean distance to the epipolar line, px (see hx_vision_epipolar_error) */
    hx_stereo_rig rig;    /**< the rectified rig for lib/stereo, from P1 and P2 */
} hx_vision_calib;

/** Settings of hx_vision_calibrate_stereo(). */
typedef struct hx_vision_calib_config {
    int board_cols;      /**< inner corners along a row; default 9 */
    int board_rows;      /**< inner corners along a column; default 6 */
    /** side of one square, mm, HX_VISION_SQUARE_MM_MIN to _MAX; 0 (the
     *  default) when it is not known: the board is then measured in
     *  squares, and so is the result (HX_VISION_LENGTH_SQUARES) */
    double square_mm;
    /** stereoRectify's free scaling: 0 keeps only valid pixels (zoomed in),
     *  1 keeps every source pixel (black borders), -1 OpenCV's default.
     *  Default 0: the tracked plate is in the middle of the image, and no
     *  rectified pixel should be invented.  Only P1, P2 and Q depend on it. */
    double alpha;
    /** Fix k3 (the 6th-order radial term) at 0 in both stages.  Default 1:
     *  with a dozen views of one board k3 trades off against k1/k2 and the
     *  focal length, and the lens model stays well conditioned without it. */
    int fix_k3;
    /** Keep the per-camera intrinsics fixed in stereoCalibrate
     *  (CALIB_FIX_INTRINSIC) instead of refining them jointly
     *  (CALIB_USE_INTRINSIC_GUESS, the default 0). */
    int fix_intrinsic;
    /** Bounds on the result, px: a calibration whose RMS reprojection error
     *  or mean epipolar error (hx_vision_epipolar_error) is above them is
     *  refused.  Default 1 px each: good corners on real images give about
     *  0.2 and 0.1 px (OpenCV's 13 sample pairs), rendered boards less, and
     *  images paired wrongly or a board of the wrong size give several px
     *  or more. */
    double max_rms_px;
    double max_epipolar_px;
    /** Called with a line of progress ("left07.jpg: board not found, pair
     *  skipped"); NULL for silence. */
    void (*note)(void *ctx, const char *line);
    void *note_ctx;
} hx_vision_calib_config;

hx_vision_calib_config hx_vision_calib_default_config(void);

/** The least number of usable pairs hx_vision_calibrate_stereo() accepts. */
#define HX_VISION_MIN_PAIRS 3

/** The range of hx_vision_calib_config.square_mm when the size is known, mm:
 *  a 10 um to a 10 m square, the lengths a float board model carries with
 *  room to spare on either side. */
#define HX_VISION_SQUARE_MM_MIN 0.01
#define HX_VISION_SQUARE_MM_MAX 10000.0

/**
 * @brief Find the inner checkerboard corners in one image file.
 * @param path      image file (anything imread reads)
 * @param cols,rows inner corners
 * @param corners_px receives cols*rows (u, v) pairs, row by row, refined to
 *                   sub-pixel; OpenCV's order (it may start at either end)
 * @param width,height receive the image size, px (may be NULL)
 * @retval HX_OK          corners written
 * @retval HX_EINVAL      a pointer is NULL or the board has fewer than 2x2 corners
 * @retval HX_CALIB_EIO   the file cannot be read as an image
 * @retval HX_CALIB_ENOBOARD the board is not in the image
 */
int hx_vision_find_board(const char *path, int cols, int rows, float *corners_px,
                         int *width, int *height, char *err, size_t err_size);

/**
 * @brief Calibrate the stereo pair from n pairs of image files.
 *
 * A pair where either image shows no board is reported through cfg->note
 * by name and skipped; used (if not NULL) receives 1 for each pair kept.
 * findChessboardCorners may number a board from either end; for cameras
 * side by side looking the same way, a right image numbered the other way
 * round from its left one is reversed (and noted).  Flags: calibrateCamera
 * with CALIB_FIX_K3 (cfg->fix_k3), then stereoCalibrate with
 * CALIB_USE_INTRINSIC_GUESS (or CALIB_FIX_INTRINSIC, cfg->fix_intrinsic)
 * and CALIB_FIX_K3, then stereoRectify with CALIB_ZERO_DISPARITY and
 * cfg->alpha.  epipolar_px is computed on the lens-corrected corners.
 * An image listed twice (the same file by device and inode, in either
 * list: one view counted twice, or one camera's image given as the
 * other's), an unreadable image, images of different sizes, or fewer than
 * HX_VISION_MIN_PAIRS usable pairs are errors; the names are all checked
 * before any image is decoded.  The result is refused when its RMS
 * reprojection error or epipolar error is above cfg's bound, or a camera
 * matrix has a focal length that is not a positive number or a principal
 * point outside the image (err names the measure, its value and the bound).
 * @retval HX_OK        out written
 * @retval HX_EINVAL    bad arguments or settings, or an image listed twice
 *                      (err names it and both places)
 * @retval HX_CALIB_EIO an image cannot be read (err names it)
 * @retval HX_CALIB_ESIZE the images do not all have the same size
 * @retval HX_CALIB_ENOBOARD fewer than HX_VISION_MIN_PAIRS pairs show the board
 * @retval HX_EDEGENERATE OpenCV failed to calibrate (err has its message), or
 *                       the result is no horizontal rectified rig
 * @retval HX_CALIB_EREFUSED the result fails a check above
 * @retval HX_ENOSPC    out of memory
 */
int hx_vision_calibrate_stereo(const hx_vision_calib_config *cfg,
                               const char *const *left, const char *const *right,
                               size_t n, hx_vision_calib *out, unsigned char *used,
                               char *err, size_t err_size);

/**
 * @brief Mean symmetric distance of corresponding points to their epipolar
 *        lines, px: for each pair, the distance of x_r to the line F x_l and
 *        of x_l to the line Fᵀ x_r, averaged over both and over all pairs.
 *        Computed directly from F, independently of the calibration's RMS.
 *        OpenCV's stereo_calib sample prints the sum of the two distances,
 *        i.e. twice this value.
 * @param F        fundamental matrix, x_rᵀ F x_l = 0
 * @param left_px  n undistorted points of the left image (u, v)
 * @param right_px n undistorted points of the right image
 * @return the mean distance, px; NaN if n is 0 or a line is degenerate
 */
double hx_vision_epipolar_error(const double F[9], const double *left_px,
                                const double *right_px, size_t n);

/**
 * @brief Undistort image points of one camera (lens distortion removed, still
 *        in that camera's pixel frame K): the coordinates F relates.
 */
int hx_vision_undistort_points(const hx_vision_calib *calib, hx_vision_side side,
                               const float *in_px, size_t n, float *out_px);

/**
 * @brief Undistort and rectify image points of one camera into the rectified
 *        image (the frame of calib->rig), OpenCV's undistortPoints with R and P.
 * @param in_px  n (u, v) pairs of the raw image, px
 * @param out_px n (u, v) pairs of the rectified image, px; may equal in_px
 * @retval HX_OK         out_px written
 * @retval HX_EINVAL     a pointer is NULL or side is not left/right
 * @retval HX_ENONFINITE an input coordinate is NaN or infinite
 */
int hx_vision_rectify_points(const hx_vision_calib *calib, hx_vision_side side,
                             const float *in_px, size_t n, float *out_px);

/**
 * @brief The rig of lib/stereo from P1 and P2: fx fy cx cy from P1,
 *        cx_right from P2, baseline -P2[0][3]/P2[0][0] (in calib->length_unit).
 * @retval HX_OK, or as hx_stereo_check_rig() when P1/P2 are not a rectified rig
 */
int hx_vision_calib_rig(const hx_vision_calib *calib, hx_stereo_rig *rig);

/**
 * @brief Write a calibration as OpenCV FileStorage YAML.  The file is
 *        written beside path under a temporary name and renamed into place,
 *        so path holds either the old file or the whole new one.
 * @retval HX_OK, HX_EINVAL, or HX_CALIB_EIO (err names the file)
 */
int hx_vision_calib_save(const char *path, const hx_vision_calib *calib,
                         char *err, size_t err_size);

/**
 * @brief The YAML of hx_vision_calib_save() into an opened output, for a
 *        caller that commits it with others as a set.  A failed write is
 *        kept in o->err and reported by the commit.
 * @retval HX_OK, HX_EINVAL, or HX_CALIB_EIO / HX_ENOSPC when the YAML could
 *         not be made (err says why)
 */
int hx_vision_calib_write(hx_host_out *o, const hx_vision_calib *calib, char *err,
                          size_t err_size);

/**
 * @brief Read a calibration written by hx_vision_calib_save(), and derive
 *        calib->rig from it.
 *
 * Required: image_width image_height K1 D1 K2 D2 R T E F R1 R2 P1 P2 Q, each
 * matrix of the shape hx_vision_calib_save() writes (D1, D2 a row or a
 * column of 4, 5, 8, 12 or 14).  Optional: rms_px and epipolar_px (NaN when
 * absent), square_mm (1), and length_unit, "mm" or "squares".  Every matrix
 * entry and number must be finite (rms_px and epipolar_px may be .nan,
 * unknown, else >= 0), the image size whole numbers of px from 1 to 999999,
 * square_mm positive, and each camera matrix a camera's: focal lengths
 * positive, the principal point inside the image.  A file
 * without length_unit (hx-calib before it wrote one, when "--square-mm 1"
 * stood for an unknown square size) is taken as in squares if its
 * square_mm is 1 or absent, as in mm otherwise.
 * @retval HX_OK        out written
 * @retval HX_EINVAL    a pointer is NULL
 * @retval HX_CALIB_EIO  the file cannot be opened or parsed, or a value is
 *                       not of its kind (err names the file and the key)
 * @retval HX_CALIB_EKEY a key is missing (err names the file and the key)
 * @retval HX_CALIB_ESIZE a matrix has the wrong size (err names it)
 * @retval HX_CALIB_EVALUE a number is out of its range (err names the file,
 *                       the key and, in a matrix, the entry)
 * @retval HX_EDEGENERATE P1/P2 do not describe a usable rectified rig
 */
int hx_vision_calib_load(const char *path, hx_vision_calib *out,
                         char *err, size_t err_size);

/**
 * @brief hx_vision_calib_load() for a program that measures in mm (hx-pose,
 *        hexa-ctl): a calibration in board squares is refused, err naming
 *        the file and saying how to make one in mm.
 * @retval as hx_vision_calib_load(), or HX_CALIB_EUNIT
 */
int hx_vision_calib_load_mm(const char *path, hx_vision_calib *out,
                            char *err, size_t err_size);

/**
 * @brief The camera->robot transform from points known in both frames:
 *        robot_mm[i] ≈ R cam_mm[i] + t, by Horn's weighted rigid fit.
 * @param robot_mm points in the robot base frame {O}, mm
 * @param cam_mm   the same points measured in the (left rectified) camera frame, mm
 * @param weight   n weights, or NULL for all 1
 * @param out      receives robot_from_cam (hx_pose_config.robot_from_cam)
 * @param rms_mm   NULL, or receives sqrt(mean |robot - (R cam + t)|²), mm
 * @return as hx_linalg_rigid_fit()
 */
int hx_vision_robot_from_cam(const hx_vec3 *robot_mm, const hx_vec3 *cam_mm,
                             const float *weight, size_t n, hx_xform *out,
                             float *rms_mm);

/**
 * @brief The same from plate poses commanded on the robot and the marker
 *        sets measured by the cameras at those poses: each pose places the
 *        layout's markers in {O} (p_O = R(pose) p_P + position), and all
 *        n * HX_MARKER_COUNT points go into hx_vision_robot_from_cam().
 * @param poses_robot n plate poses in {O}
 * @param markers_cam the n marker sets measured in the camera frame, mm
 * @param layout      marker layout in {P}
 * @return as hx_vision_robot_from_cam()
 */
int hx_vision_robot_from_cam_poses(const hx_pose *poses_robot,
                                   const hx_marker_set *markers_cam, size_t n,
                                   const hx_marker_layout *layout, hx_xform *out,
                                   float *rms_mm);

/**
 * @brief The "imagelist" sequence of an OpenCV FileStorage file (XML, YAML
 *        or JSON), as in OpenCV's stereo_calib.xml (left, right, left, ...).
 * @param names receives a malloc'ed array of n malloc'ed strings; the
 *              caller frees each and the array
 * @retval HX_OK, HX_ENOSPC, HX_CALIB_EIO (not readable), HX_CALIB_EKEY (no
 *         'imagelist' sequence); err names the file
 */
int hx_vision_read_imagelist(const char *path, char ***names, size_t *n, char *err,
                             size_t err_size);

/** Everything hx_vision_render_board() needs to draw one camera's view. */
typedef struct hx_vision_render_view {
    int width, height;    /**< px */
    double K[9];          /**< camera matrix */
    double D[5];          /**< k1 k2 p1 p2 k3 */
    double R[9];          /**< board -> camera rotation: p_cam = R p_board + t */
    double t[3];          /**< board origin in the camera frame, square units */
} hx_vision_render_view;

/**
 * @brief Draw a synthetic checkerboard photo (test and self-check use): a
 *        white page with (cols+1) x (rows+1) black-and-white squares, each
 *        square's edges projected through K and D as many short segments so
 *        that distorted edges curve as they would in a real image,
 *        anti-aliased and slightly blurred, written to path (PNG).  Inner
 *        corner (i, j) is the board point (i*square, j*square, 0).
 * @retval HX_OK, HX_EINVAL, or HX_CALIB_EIO (err names the file)
 */
int hx_vision_render_board(const char *path, const hx_vision_render_view *view,
                           int cols, int rows, double square, char *err,
                           size_t err_size);

#ifdef __cplusplus
}
#endif
#endif
