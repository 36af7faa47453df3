/**
 * @file camera.h
 * @brief The host camera drivers of hal/camera.h: image files and OpenCV
 *        VideoCapture (apps/vision/camera_cv.cpp).
 *
 * Both device structs are the caller's memory; their C++ state is allocated
 * by open and freed by close (call hx_camera_close() before the struct goes
 * away).  Images are BGR8; a grey or 4-channel source is converted.
 */
#ifndef HEXAVIS_VISION_CAMERA_H
#define HEXAVIS_VISION_CAMERA_H

#include "hexavis/hal/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Image files.  hx_camera_open(dev, left, right) takes either two image
 * files (PNG, JPEG or anything OpenCV's imread decodes: a sequence of one
 * pair) or two directories, whose *.png, *.jpg and *.jpeg files (case
 * insensitive) are paired in sorted (strcmp) name order.  Open fails with
 * -ENOENT when a path does not exist or a directory holds no image, -EPROTO
 * when the two directories hold different numbers of images, -EIO when the
 * first pair does not decode, -EPROTO when its two images differ in size.
 * A grab decodes the next pair (-ENODATA after the last one); every image
 * of the sequence must have the first pair's size (-EPROTO otherwise).
 * timestamp_ns is the monotonic time at which the image was decoded: files
 * carry no exposure time.  hx_camera_last_error() names the file at fault.
 */
typedef struct hx_camera_files {
    hx_camera dev; /**< first member: the handle */
    void *impl;    /**< the driver's state, NULL when closed */
} hx_camera_files;

/** @brief Prepare dev (closed); never fails. */
void hx_camera_files_init(hx_camera_files *dev);

/** @brief Number of pairs of the open sequence, 0 when closed. */
size_t hx_camera_files_count(const hx_camera_files *dev);

/**
 * @brief The two files of pair sequence (the hx_stereo_frame.sequence of a
 *        grab), for a message about that frame; valid until close.
 * @retval 0       *left and *right set
 * @retval -EBADF  closed (or a failed open)
 * @retval -ERANGE no such pair
 */
int hx_camera_files_names(const hx_camera_files *dev, uint64_t sequence, const char **left,
                          const char **right);

/** @brief Settings of the VideoCapture driver. */
typedef struct hx_camera_cv_config {
    uint32_t width_px;  /**< requested frame width, 0 = the device's default */
    uint32_t height_px; /**< requested frame height, 0 = the device's default */
    float fps;          /**< requested frame rate, Hz, 0 = the device's default */
} hx_camera_cv_config;

/**
 * OpenCV VideoCapture on V4L2.  hx_camera_open(dev, left, right) takes two
 * device paths ("/dev/video0") or indices ("0"); -ENODEV when one does not
 * open, -EPROTO when the two report different frame sizes.  A grab calls
 * grab() on both devices back to back, each image stamped right after its
 * grab() returns (so the stamp is the end of the buffer dequeue, within
 * one frame period after the exposure; the two stamps differ by the time
 * the second dequeue took), then retrieve() on both.  The cameras are not
 * hardware-triggered: the pair is as synchronised as two free-running
 * devices at the same rate can be (up to one frame period apart in the
 * worst case).  VideoCapture has no read timeout: timeout_us is ignored and
 * the call blocks for at most the device's frame period.  -EIO when a
 * device stops delivering.
 */
typedef struct hx_camera_cv {
    hx_camera dev; /**< first member: the handle */
    hx_camera_cv_config cfg;
    void *impl;    /**< the driver's state, NULL when closed */
} hx_camera_cv;

/** @brief Prepare dev (closed); cfg NULL means all defaults (0). */
void hx_camera_cv_init(hx_camera_cv *dev, const hx_camera_cv_config *cfg);

/**
 * @brief Read one image file into a freshly allocated BGR8 image (owner
 *        HX_IMAGE_CALLER, packed rows); release it with
 *        hx_vision_image_free().
 * @retval 0 img written
 * @retval -EINVAL a pointer is NULL
 * @retval -ENOENT the file does not exist
 * @retval -EIO the file does not decode as an image
 * @retval -ENOMEM no memory
 */
int hx_vision_image_read(const char *path, hx_image *img);

/** @brief Free what hx_vision_image_read() allocated; img may be zeroed. */
void hx_vision_image_free(hx_image *img);

#ifdef __cplusplus
}
#endif
#endif
