/**
 * @file camera_truth.h
 * @brief The simulated stereo camera as a driver of hal/camera.h: every grab
 *        reads the true plate pose the simulator publishes in shared memory
 *        (truth.h) and renders the pair the two cameras see at that pose
 *        (render.h).  Host code.
 *
 *     hx_camera_truth cam;
 *     hx_camera_truth_config cfg = hx_camera_truth_default_config();
 *     hx_camera_truth_init(&cam, &cfg);
 *     int err = hx_camera_open(&cam.dev, HX_TRUTH_DEFAULT_NAME, HX_TRUTH_DEFAULT_NAME);
 *     hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
 *     while (hx_camera_grab(&cam.dev, &f, HX_CAMERA_FOREVER) == 0) { ... }
 *     hx_camera_close(&cam.dev);
 *
 * hx_camera_open(dev, left, right): left and right both name the shared
 * object (HX_TRUTH_DEFAULT_NAME, "/hexavis-truth", unless hexa-sim runs with
 * --truth NAME), since one simulator publishes one pose for both cameras.
 * Open maps it, makes the renderer (textures, undistortion maps) and the two
 * image buffers; close frees them.
 *   @retval 0         open
 *   @retval -EINVAL   a name is NULL or empty (the wrapper), or the renderer
 *                     refuses the settings or the rig
 *   @retval -EALREADY the device is open
 *   @retval -EPROTO   left and right differ; the object is not a truth object
 *                     of this version (truth.h); the rig's two cameras differ
 *                     in image size (hx_camera_format has one size); the
 *                     AprilTag style without a usable tag36h11 family
 *   @retval -ENOENT   no simulator has created the object
 *   @retval -ENOMEM   out of memory
 *   @retval other     a negative errno of shm_open() or mmap()
 *
 * hx_camera_grab(dev, frame, timeout_us) copies one consistent sample
 * (hx_truth_read) and renders it with hx_render_pair() at the true plate
 * pose, frame number = the sample's `step`, so the lighting jitter and the
 * sensor noise change from one physics step to the next and two grabs of
 * the same sample give the same bytes.  It never waits: timeout_us is
 * ignored, and the pair shows the latest sample whether or not the
 * simulator has moved on since the last grab.  Both images carry one
 * timestamp, the monotonic clock (hx_clock_posix()) right after the sample
 * was read: the instant the scene was "exposed".  HX_IMAGE_DRIVER images
 * point at the driver's buffers until the next grab or close;
 * HX_IMAGE_CALLER images are rendered straight into the caller's buffer
 * (packed rows).  frame->sequence counts the pairs delivered since open.
 *   @retval 0         frame written
 *   @retval -EINVAL   dev or frame is NULL (the wrapper), or a caller image
 *                     has data NULL
 *   @retval -EBADF    the device is not open
 *   @retval -ENOSPC   a caller image's capacity_bytes is below width * height * 3
 *   @retval -ENODATA  the simulator has published no sample yet
 *   @retval -EAGAIN   the simulator was inside an update on every attempt of
 *                     hx_truth_read() (call again)
 *   @retval -EIO      the sample has pose_valid == 0 (forward kinematics
 *                     failed) or a pose that is not finite
 *
 * hx_camera_get_format(): the rig's image size and HX_PIXEL_BGR8; -EBADF
 * when closed.  hx_camera_close() always returns 0.  hx_camera_last_error()
 * says what failed last in open or grab (which names, which step), "" after
 * a successful one.
 *
 * The device struct is the caller's memory; its members after `cfg` are
 * private.  One device is used by one thread at a time.
 */
#ifndef HX_SIM_CAMERA_TRUTH_H
#define HX_SIM_CAMERA_TRUTH_H

#include "render.h"
#include "truth.h"

#include "hexavis/hal/camera.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Settings of the simulated camera. */
typedef struct hx_camera_truth_config {
    /** what the cameras see and how (units per field in render.h);
     *  default hx_render_default_config() */
    hx_render_config render;
    /** the two cameras: image size in px, intrinsics in px, poses in {O}
     *  in mm (render.h); default hx_render_default_stereo() */
    hx_render_stereo rig;
} hx_camera_truth_config;

/** @brief The defaults named in hx_camera_truth_config. */
hx_camera_truth_config hx_camera_truth_default_config(void);

/** The device; `dev` is its hx_camera handle. */
typedef struct hx_camera_truth {
    hx_camera dev;              /**< first member: the handle */
    hx_camera_truth_config cfg; /**< copied by hx_camera_truth_init() */
    /* private */
    hx_truth_reader reader;
    hx_render *render;          /**< NULL when closed */
    uint8_t *image[2];          /**< the driver's buffers, left and right */
    size_t image_bytes;         /**< of each buffer */
    uint64_t sequence;          /**< of the next pair */
    char error[200];
} hx_camera_truth;

/**
 * @brief Make cam a closed simulated camera; then hx_camera_open(&cam->dev,
 *        name, name).  Never fails: the settings are checked by open.
 * @param cam the device
 * @param cfg settings, copied; NULL for hx_camera_truth_default_config()
 */
void hx_camera_truth_init(hx_camera_truth *cam, const hx_camera_truth_config *cfg);

#ifdef __cplusplus
}
#endif
#endif
