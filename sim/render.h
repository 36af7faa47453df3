/**
 * @file render.h
 * @brief The simulated stereo camera: a synchronised pair of 8-bit BGR
 *        images of the active plate (four coloured discs or four tag36h11
 *        AprilTags) or of a checkerboard, rendered through pinhole cameras
 *        with OpenCV's lens distortion (host code, OpenCV behind a C API).
 *
 * ## Camera model
 * Each camera has its pose in {O} (p_O = R_o_cam p_cam + t_o_cam_mm, camera
 * frame x right, y down, z along the optical axis) and OpenCV's intrinsics:
 * a point p_cam = (X, Y, Z) goes to x = X/Z, y = Y/Z, then with r² = x² + y²
 *
 *     x' = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2 x²)
 *     y' = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2 y²) + 2 p2 x y
 *     u = fx x' + cx,  v = fy y' + cy
 *
 * (cv::projectPoints' model with dist = (k1, k2, p1, p2, k3)).  Pixel (i, j)
 * covers [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5): integer coordinates are
 * pixel centres, as in OpenCV.
 *
 * ## Default rig (hx_render_default_stereo)
 * 640x480, fx = fy = 700 px, (cx, cy) = (319.5, 239.5), distortion
 * (k1, k2, p1, p2, k3) = (-0.06, 0.04, 4e-4, -3e-4, 0).  Optical centres at
 * (-60, 0, 700) mm (left) and (+60, 0, 700) mm (right) in {O}: baseline
 * 120 mm along X_O.  Both look straight down with image x along +X_O and
 * image y along -Y_O, then each is turned by 2° about its own y axis
 * towards the other (toe-in: the optical axes meet 60 / tan 2° ≈ 1718 mm
 * below the cameras, so the pair converges gently and still needs
 * rectifying).  So
 *
 *     R_o_cam(left)  = diag(1, -1, -1) Ry(+2°)
 *     R_o_cam(right) = diag(1, -1, -1) Ry(-2°)
 *
 * where Ry(a) = [[cos a, 0, sin a], [0, 1, 0], [-sin a, 0, cos a]] acts in
 * the camera frame (so the left camera's axis leans towards +X_O).
 *
 * ## Scene
 * The table plane Z_O = 0 (the top of the robot base) carries the base (a
 * dark disc of base_radius_mm round the origin, with a lighter ring) on a
 * light textured table.  The plate is a thin flat disc or hexagon in its
 * plane z_P = 0, grey with a seeded noise texture, and the markers lie in
 * that plane at cfg.layout; the arms and rods are not drawn.  Every pixel is
 * sampled on a supersample x supersample grid inside it (fewer where all four
 * pixel corners see the same surface region), each sample traced exactly:
 * the pixel is undistorted to a ray, intersected with the plate plane or the
 * table, and shaded there; the mean is the pixel's albedo.  So disc edges are
 * the exact projections of the circles, distortion included.  Then per frame:
 * Lambert shading of the plate, a global gain and offset with seeded jitter,
 * a soft linear gradient in a seeded direction, an optional Gaussian blur, and
 * Gaussian sensor noise, rounded to 8 bits.  Textures depend on cfg.seed
 * only; lighting and noise on (cfg.seed, frame).  Same inputs, same bytes.
 *
 * ## Speed
 * hx_render_create() renders the empty table once per camera, by the same
 * rule, and bounds the rays of each 16 x 16 tile of pixels by a cone.  A
 * frame traces only the tiles whose cone meets the sphere round the plate
 * (or board); the others take the stored table, which is what tracing them
 * would give.  The noise comes from a ziggurat on one seeded stream per image
 * row, so the bytes do not depend on how many threads render them; the two
 * images of a pair are rendered side by side on OpenCV's threads
 * (cv::setNumThreads() sets how many).
 *
 * ## Perspective bias
 * The centroid of a projected disc is not the projection of its centre:
 * for a disc of radius r at depth Z tilted by θ the offset is about
 * f (r/Z)² tan θ / 4 plus an off-axis term of the same order, a few
 * hundredths of a pixel here (tests/unit/test_sim_render.c measures it).
 */
#ifndef HX_SIM_RENDER_H
#define HX_SIM_RENDER_H

#include "hexavis/markers.h"
#include "hexavis/pose.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Index of the left and right camera in hx_render_stereo.cam. */
#define HX_RENDER_LEFT 0
#define HX_RENDER_RIGHT 1

/** One pinhole camera with lens distortion and its pose in {O}. */
typedef struct hx_render_camera {
    int width_px, height_px;   /**< image size, px; default 640 x 480 */
    double fx_px, fy_px;       /**< focal lengths, px; default 700 */
    double cx_px, cy_px;       /**< principal point, px; default (319.5, 239.5) */
    double dist[5];            /**< k1 k2 p1 p2 k3 (OpenCV order), unitless */
    double R_o_cam[9];         /**< camera axes in {O}, row-major: p_O = R p_cam + t */
    double t_o_cam_mm[3];      /**< optical centre in {O}, mm */
} hx_render_camera;

/** A stereo pair of cameras: cam[HX_RENDER_LEFT], cam[HX_RENDER_RIGHT]. */
typedef struct hx_render_stereo {
    hx_render_camera cam[2];
} hx_render_stereo;

/** The default rig described in the file comment. */
hx_render_stereo hx_render_default_stereo(void);

typedef enum hx_render_marker_style {
    HX_RENDER_DISCS = 0,     /**< coloured discs: blue, red, yellow, green */
    HX_RENDER_APRILTAGS = 1  /**< tag36h11 IDs 0..3 at blue, red, yellow, green */
} hx_render_marker_style;

typedef enum hx_render_plate_shape {
    HX_RENDER_PLATE_DISC = 0,
    HX_RENDER_PLATE_HEXAGON = 1 /**< corners at 0°, 60°, ... of {P}, circumradius plate_radius_mm */
} hx_render_plate_shape;

/** Settings of the renderer; hx_render_default_config() fills them. */
typedef struct hx_render_config {
    /** marker centres in {P}; hx_marker_default_layout().  They are drawn in
     *  the plate's plane z_P = 0; a z in the layout moves only the truth */
    hx_marker_layout layout;
    hx_render_marker_style style;   /**< default HX_RENDER_DISCS */
    double marker_diameter_mm;      /**< disc diameter, mm; default 12 */
    /** tag edge along its black border (8 of tag36h11's 10 cells; the white
     *  border is drawn round it), mm; default 20 */
    double tag_size_mm;
    hx_render_plate_shape plate_shape; /**< default HX_RENDER_PLATE_DISC */
    double plate_radius_mm;         /**< default 60 */
    double base_radius_mm;          /**< the dark robot base on the table; default 160 */
    int supersample;                /**< samples per pixel along each axis, 1..16; default 4 */
    int distortion;                 /**< 1: apply the lens distortion (default); 0: ideal pinholes */
    double gain;                    /**< nominal global gain on the albedo, unitless; default 1 */
    double offset_dn;               /**< nominal global offset, 8-bit levels (DN); default 0 */
    double gain_jitter;             /**< per-frame deviation of the gain (Gaussian), unitless; default 0.03 */
    double offset_jitter_dn;        /**< per-frame deviation of the offset, DN; default 2 */
    /** peak-to-peak of a soft linear light gradient across the image
     *  diagonal, as a fraction of the gain, seeded direction per frame;
     *  default 0.12 */
    double gradient;
    double light_dir_o[3];          /**< direction towards the light in {O} (normalised on use); default (0.2, -0.3, 1) */
    double ambient;                 /**< ambient share of the plate shading, 0..1; default 0.6 */
    double blur_sigma_px;           /**< Gaussian optical blur, px; 0 for none; default 0.5 */
    double noise_sigma_dn;          /**< Gaussian sensor noise per pixel and channel, DN; default 1.5 */
    uint64_t seed;                  /**< textures, lighting jitter and noise; default 1 */
} hx_render_config;

hx_render_config hx_render_default_config(void);

/** Where the markers truly are in one image. */
typedef struct hx_render_view_truth {
    /** projection of each marker centre through the camera model (with the
     *  distortion when cfg.distortion), px; index hx_marker_id */
    double centre_px[HX_MARKER_COUNT][2];
    /** 1 when the centre is in front of the camera and inside the image */
    int visible[HX_MARKER_COUNT];
    /** AprilTag style: the projected corners of each tag's black border in
     *  libapriltag's order, tag coordinates (-1, 1), (1, 1), (1, -1), (-1, -1)
     *  (x right, y down in the tag's own image).  A tag lies on the plate with
     *  its image x along +x_P and its image y along -y_P, so these are the
     *  plate offsets (-s, -s), (s, -s), (s, s), (-s, s) times tag_size_mm / 2
     *  from the marker centre, px */
    double tag_corner_px[HX_MARKER_COUNT][4][2];
    /** the marker centres in this camera's frame, mm */
    double centre_cam_mm[HX_MARKER_COUNT][3];
} hx_render_view_truth;

typedef struct hx_render_truth {
    hx_render_view_truth view[2];
    hx_marker_set markers_o; /**< marker centres in {O}, mm */
} hx_render_truth;

/** An opaque renderer: the rig, the settings, the textures and undistortion maps. */
typedef struct hx_render hx_render;

/**
 * @brief Make a renderer (allocates; host code).
 * @retval HX_OK          *out set
 * @retval HX_EINVAL      a pointer is NULL, or a setting or camera is out of
 *                        its domain (size, focal length, supersample)
 * @retval HX_ENONFINITE  a camera or setting field is NaN or infinite
 * @retval HX_ENOSPC      out of memory
 * @retval HX_EPROTO      the AprilTag style was asked for and libapriltag's
 *                        tag36h11 family has fewer than 4 codes
 */
int hx_render_create(const hx_render_config *cfg, const hx_render_stereo *rig,
                     hx_render **out);

void hx_render_destroy(hx_render *r);

/** @brief Size of one image buffer, bytes (width * height * 3). */
size_t hx_render_image_size(const hx_render *r, int side);

/**
 * @brief Render the plate at a pose as a synchronised stereo pair.
 * @param plate  the plate pose in {O} (the origin of {P}), mm and rad
 * @param frame  frame number: selects the lighting jitter and the noise
 * @param left_bgr,right_bgr  hx_render_image_size() bytes each, BGR8,
 *                            row-major without padding; either may be NULL
 * @param truth  NULL, or receives where the markers are
 * @retval HX_OK          images written
 * @retval HX_EINVAL      r or plate is NULL
 * @retval HX_ENONFINITE  a pose field is NaN or infinite
 */
int hx_render_pair(hx_render *r, const hx_pose *plate, uint64_t frame,
                   uint8_t *left_bgr, uint8_t *right_bgr, hx_render_truth *truth);

/** A checkerboard: cols x rows inner corners, a white margin round it. */
typedef struct hx_render_board {
    int cols;          /**< inner corners along the board's x; default 9 */
    int rows;          /**< inner corners along the board's y; default 6 */
    double square_mm;  /**< default 25 */
    double margin_mm;  /**< white paper beyond the outer squares; default 20 */
} hx_render_board;

hx_render_board hx_render_default_board(void);

/**
 * @brief Render a checkerboard pair.  Inner corner (i, j), i < cols, j <
 *        rows, is the board point (i*square, j*square, 0), p_O = R(pose) p_B +
 *        position (the pose as for the plate, without the plate or markers).
 *        The square touching corner 0 at (+x, +y) is black.
 * @param corners_px NULL, or receives [2][rows][cols][2] doubles: the
 *                   projected inner corners, left then right, px
 * @param visible    NULL, or receives [2] flags: every corner is in front of
 *                   the camera and at least 2 px inside the image
 * @return as hx_render_pair()
 */
int hx_render_board_pair(hx_render *r, const hx_render_board *board,
                         const hx_pose *board_pose, uint64_t frame,
                         uint8_t *left_bgr, uint8_t *right_bgr,
                         double *corners_px, int visible[2]);

/**
 * @brief Project a point of {O} into one camera.
 * @param distort 1 to apply the lens distortion, 0 for the ideal pinhole
 * @retval HX_OK          uv_px written
 * @retval HX_EINVAL      a pointer is NULL
 * @retval HX_EDEGENERATE the point is not in front of the camera
 */
int hx_render_project(const hx_render_camera *cam, int distort, const double p_o_mm[3],
                      double uv_px[2]);

/**
 * @brief The inverse of the distortion: the ideal normalised coordinates
 *        (x, y) = (X/Z, Y/Z) of a pixel (Newton's method to 1e-12).
 * @retval HX_OK, HX_EINVAL, or HX_ENOCONVERGE (far outside the lens' range)
 */
int hx_render_undistort(const hx_render_camera *cam, const double uv_px[2], double xy[2]);

/** @brief R(pose) as doubles, row-major (the same matrix as hx_rot_from_zyx). */
void hx_render_pose_rot(const hx_pose *pose, double R[9]);

#ifdef __cplusplus
}
#endif
#endif
