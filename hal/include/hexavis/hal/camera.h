/**
 * @file camera.h
 * @brief Stereo camera interface: open a pair of sources by name, grab a
 *        synchronised stereo pair with a timestamp per image, query the
 *        image size and pixel format.
 *
 * A camera device is any struct whose first member is an hx_camera; the
 * driver's struct is the caller's memory, as for hal/can.h.  The drivers of
 * the host vision pipeline (apps/vision/camera.h) are:
 *  - image files: a pair of PNG/JPEG paths, or two directories read as
 *    sequences in sorted file-name order;
 *  - OpenCV VideoCapture: two V4L2 device paths ("/dev/video0") or indices
 *    ("0"), synchronised by grabbing both before retrieving either.
 *
 *     hx_camera_cv cam;                 // apps/vision/camera.h
 *     hx_camera_cv_init(&cam, NULL);
 *     hx_camera *dev = &cam.dev;
 *     int err = hx_camera_open(dev, "/dev/video0", "/dev/video2");
 *     hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;  // driver-owned buffers
 *     while (hx_camera_grab(dev, &f, HX_CAMERA_FOREVER) == 0) { ... }
 *
 * Every call returns 0 or a negative errno (the codes are the interface,
 * hence <errno.h>).  An op left NULL makes its wrapper return -ENOSYS.  One
 * device is used by one thread at a time.
 *
 * Frame buffers.  An hx_image either points into the driver's memory or into
 * the caller's, as its `owner` says:
 *  - HX_IMAGE_DRIVER: hx_camera_grab() sets data, stride and size to the
 *    driver's buffer; the pixels stay valid and unchanged until the next
 *    hx_camera_grab() or hx_camera_close() on the same device.  No copy.
 *  - HX_IMAGE_CALLER: the caller sets data and capacity_bytes before the
 *    call; the driver copies the pixels in (rows packed: stride = 3 width)
 *    and fails with -ENOSPC, leaving the buffer's contents unspecified, when
 *    capacity_bytes is too small.  The caller keeps the pixels as long as it
 *    likes.
 *
 * Times: hx_image.timestamp_ns is on the monotonic clock (the one of
 * hx_clock_now_ns() for the POSIX clock), taken per image as close to the
 * exposure as the driver can (see each driver for what it measures).
 */
#ifndef HEXAVIS_HAL_CAMERA_H
#define HEXAVIS_HAL_CAMERA_H

#include <errno.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** timeout_us value: wait as long as it takes. */
#define HX_CAMERA_FOREVER (-1)

/** Pixel formats.  Only BGR8 exists so far: what OpenCV decodes and captures. */
typedef enum hx_pixel_format {
    HX_PIXEL_BGR8 = 1 /**< 3 bytes per pixel, blue, green, red; rows top to bottom */
} hx_pixel_format;

/** Who owns an hx_image's pixels (see the file comment). */
typedef enum hx_image_owner {
    HX_IMAGE_DRIVER = 0, /**< the driver's buffer, valid until the next grab or close */
    HX_IMAGE_CALLER = 1  /**< the caller's buffer of capacity_bytes; the driver copies into it */
} hx_image_owner;

/** One image. */
typedef struct hx_image {
    uint8_t *data;           /**< first pixel of the top row */
    size_t capacity_bytes;   /**< HX_IMAGE_CALLER: size of data, set by the caller */
    uint32_t width_px;       /**< columns */
    uint32_t height_px;      /**< rows */
    uint32_t stride_bytes;   /**< bytes from one row to the next, >= 3 width_px */
    hx_pixel_format format;  /**< HX_PIXEL_BGR8 */
    hx_image_owner owner;    /**< who owns data */
    uint64_t timestamp_ns;   /**< monotonic time of this image, ns */
} hx_image;

/**
 * @brief A caller-owned, tightly packed BGR8 image over @p data, which
 *        holds width_px * height_px * 3 bytes.  A size whose row (3
 *        width_px) does not fit stride_bytes, or whose bytes do not fit a
 *        size_t, gives an image with data NULL, which hx_camera_grab()
 *        refuses (-EINVAL).
 */
static inline hx_image hx_image_caller_bgr8(uint8_t *data, uint32_t width_px,
                                            uint32_t height_px)
{
    hx_image im;
    bool fits = width_px <= UINT32_MAX / 3u &&
                (height_px == 0u || (size_t)width_px * 3u <= SIZE_MAX / height_px);
    im.data = fits ? data : NULL;
    im.capacity_bytes = (size_t)width_px * height_px * 3u;
    im.width_px = width_px;
    im.height_px = height_px;
    im.stride_bytes = 3u * width_px;
    im.format = HX_PIXEL_BGR8;
    im.owner = HX_IMAGE_CALLER;
    im.timestamp_ns = 0;
    return im;
}

/** A synchronised stereo pair. */
typedef struct hx_stereo_frame {
    hx_image left;
    hx_image right;
    uint64_t sequence; /**< 0 for the first pair after open, then +1 per pair */
} hx_stereo_frame;

/** An hx_stereo_frame whose images will point at the driver's buffers. */
#define HX_STEREO_FRAME_DRIVER \
    { { NULL, 0, 0, 0, 0, HX_PIXEL_BGR8, HX_IMAGE_DRIVER, 0 }, \
      { NULL, 0, 0, 0, 0, HX_PIXEL_BGR8, HX_IMAGE_DRIVER, 0 }, 0 }

/** What an open camera delivers. */
typedef struct hx_camera_format {
    uint32_t width_px;      /**< of each image */
    uint32_t height_px;
    hx_pixel_format format; /**< HX_PIXEL_BGR8 */
} hx_camera_format;

typedef struct hx_camera hx_camera;

/** Operations of a camera driver; see the wrappers below for their contracts. */
typedef struct hx_camera_ops {
    int (*open)(hx_camera *dev, const char *left, const char *right);
    int (*close)(hx_camera *dev);
    int (*grab)(hx_camera *dev, hx_stereo_frame *frame, int64_t timeout_us);
    int (*get_format)(hx_camera *dev, hx_camera_format *fmt);
    int (*last_error)(hx_camera *dev, char *text, size_t size);
} hx_camera_ops;

/** The handle: the first member of every driver's device struct. */
struct hx_camera {
    const hx_camera_ops *ops;
};

/**
 * @brief Attach the device to its two sources.
 * @param dev   the device, initialised by its driver's init function
 * @param left  the left source, driver-specific (a file, a directory, a
 *              device path or index)
 * @param right the right source, of the same kind
 * @retval 0 success
 * @retval -EINVAL dev, left or right is NULL or empty
 * @retval -EALREADY the device is already open
 * @retval -ENOENT a source does not exist
 * @retval -ENODEV a source exists but cannot be opened as a camera or image
 * @retval -EIO a source cannot be read (an image file that does not decode)
 * @retval -EPROTO the two sources disagree (image sizes, sequence lengths)
 * @retval -ENOSYS the driver has no open op
 * @retval other a negative errno from the driver (see the driver)
 */
static inline int hx_camera_open(hx_camera *dev, const char *left, const char *right)
{
    if (dev == NULL || dev->ops == NULL || left == NULL || right == NULL ||
        left[0] == '\0' || right[0] == '\0')
        return -EINVAL;
    if (dev->ops->open == NULL)
        return -ENOSYS;
    return dev->ops->open(dev, left, right);
}

/**
 * @brief Detach the device; driver-owned frames become invalid.
 * @retval 0 success, also when the device was not open
 * @retval -EINVAL dev is NULL
 * @retval -ENOSYS the driver has no close op
 */
static inline int hx_camera_close(hx_camera *dev)
{
    if (dev == NULL || dev->ops == NULL)
        return -EINVAL;
    if (dev->ops->close == NULL)
        return -ENOSYS;
    return dev->ops->close(dev);
}

/**
 * @brief Take the next synchronised stereo pair.
 * @param dev        the device
 * @param frame      receives the pair; each image's owner (and, for
 *                   HX_IMAGE_CALLER, data and capacity_bytes) set by the
 *                   caller beforehand
 * @param timeout_us how long to wait for a pair: 0 not at all,
 *                   HX_CAMERA_FOREVER without limit (files never wait)
 * @retval 0 frame written
 * @retval -EINVAL dev or frame is NULL, or a caller image has data NULL
 * @retval -EBADF the device is not open
 * @retval -ENODATA the sequence is over (file driver; a capture that ended)
 * @retval -EAGAIN no pair within timeout_us
 * @retval -EIO an image could not be read or decoded (hx_camera_last_error()
 *         names it)
 * @retval -EPROTO the two images of the pair differ in size, or differ from
 *         hx_camera_get_format()
 * @retval -ENOSPC a caller buffer is smaller than the image
 * @retval -ENOSYS the driver has no grab op
 */
static inline int hx_camera_grab(hx_camera *dev, hx_stereo_frame *frame, int64_t timeout_us)
{
    if (dev == NULL || dev->ops == NULL || frame == NULL)
        return -EINVAL;
    if (dev->ops->grab == NULL)
        return -ENOSYS;
    return dev->ops->grab(dev, frame, timeout_us);
}

/**
 * @brief The size and format of the images an open device delivers.
 * @retval 0 fmt written
 * @retval -EINVAL dev or fmt is NULL
 * @retval -EBADF the device is not open
 * @retval -ENOSYS the driver has no get_format op
 */
static inline int hx_camera_get_format(hx_camera *dev, hx_camera_format *fmt)
{
    if (dev == NULL || dev->ops == NULL || fmt == NULL)
        return -EINVAL;
    if (dev->ops->get_format == NULL)
        return -ENOSYS;
    return dev->ops->get_format(dev, fmt);
}

/**
 * @brief A human-readable description of the last failure of open or grab
 *        ("cannot decode right/000012.png"), for the user's edge.
 * @param text receives a NUL-terminated string, truncated to size
 * @retval 0 text written (empty when nothing failed)
 * @retval -EINVAL dev or text is NULL, or size is 0
 * @retval -ENOSYS the driver keeps no error text
 */
static inline int hx_camera_last_error(hx_camera *dev, char *text, size_t size)
{
    if (dev == NULL || dev->ops == NULL || text == NULL || size == 0u)
        return -EINVAL;
    if (dev->ops->last_error == NULL)
        return -ENOSYS;
    return dev->ops->last_error(dev, text, size);
}

#ifdef __cplusplus
}
#endif
#endif
