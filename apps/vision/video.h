/**
 * @file video.h
 * @brief A video of what the cameras saw: the left image of each
 *        measurement with its detected markers and a caption, as Motion
 *        JPEG in an AVI file (apps/vision/video_cv.cpp, OpenCV's own MJPEG
 *        writer: no FFmpeg or GStreamer needed).
 *
 *     hx_video *v;
 *     if (hx_video_open("left.avi", 640, 480, 10.0, &v) == HX_OK) {
 *         hx_video_add(v, &frame.left, &result.det[0], "hybrid-rigid  point 12  err 0.08 mm");
 *         ...
 *         hx_video_close(v);
 *     }
 *
 * Each frame is a copy of the image with, for every marker detected
 * (HX_DETECT_OK), a circle of the marker's colour round its sub-pixel
 * centre and its name beside it, the caption on a dark band along the top,
 * and the markers not found ("yellow missing") on a band along the bottom.
 * The caller's image is not changed.
 *
 * PATH must end in ".avi" (OpenCV's writer picks the container by the
 * name).  The file is written as NAME.part.avi and renamed to PATH = NAME.avi
 * by hx_video_close(): an AVI is only complete (frame count, index) once
 * closed, so PATH never names a half-written video; a process that dies
 * leaves NAME.part.avi.  OpenCV's writer does not report a failed write (a
 * full disk, a file size limit), so hx_video_close() reads the finished
 * file's header back: a video that lost a write is removed, never renamed.
 */
#ifndef HEXAVIS_VISION_VIDEO_H
#define HEXAVIS_VISION_VIDEO_H

#include "detect.h"

#include "hexavis/hal/camera.h"
#include "hexavis/status.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Failures beyond lib/'s hx_status codes (below lib/'s and calib.h's ranges). */
enum hx_video_status {
    HX_VIDEO_EIO = -72 /**< the file cannot be created, written or renamed */
};

/** @brief hx_status_str() of lib/'s codes, and "video file error" for HX_VIDEO_EIO. */
const char *hx_video_status_str(int status);

typedef struct hx_video hx_video;

/**
 * @brief Start a video of width_px x height_px frames at fps frames per
 *        second (the rate the player shows them at; the frames are whatever
 *        hx_video_add() is given, whenever).
 * @retval HX_OK         *out set; finish with hx_video_close()
 * @retval HX_EINVAL     path or out is NULL, path does not end in ".avi" after
 *                       a name, a size is 0 or above 8192, or fps is not in
 *                       (0, 1000]
 * @retval HX_ENONFINITE fps is NaN or infinite
 * @retval HX_VIDEO_EIO  NAME.part.avi cannot be created (no such directory,
 *                       no permission, or no MJPEG writer in this OpenCV)
 * @retval HX_ENOSPC     out of memory
 */
int hx_video_open(const char *path, uint32_t width_px, uint32_t height_px, double fps,
                  hx_video **out);

/**
 * @brief Draw the markers of det_left and the caption on a copy of left and
 *        append it as the next frame.
 * @param det_left the detection in left (its coordinates), or NULL: none drawn
 * @param caption  one line of text (ASCII; longer than the frame is cut), or NULL
 * @retval HX_OK     the frame is written
 * @retval HX_EINVAL v or left is NULL, left is not BGR8 of the size given to
 *                   hx_video_open(), its data is NULL or its stride below
 *                   3 width (nothing written)
 * @retval HX_ENOSPC out of memory (nothing written)
 * @retval HX_VIDEO_EIO OpenCV's writer threw on the frame (a write to the
 *                   file that fails shows only at hx_video_close())
 */
int hx_video_add(hx_video *v, const hx_image *left, const hx_detect_result *det_left,
                 const char *caption);

/** @brief Frames written so far. */
uint64_t hx_video_frames(const hx_video *v);

/**
 * @brief Finish the file and rename NAME.part.avi to PATH; v is freed in
 *        any case (NULL is fine).
 * @retval HX_OK        PATH is complete; or no frame was added, and then no
 *                      video is made (an AVI of none has no index) and PATH
 *                      is left as it was
 * @retval HX_VIDEO_EIO a write failed (the finished file's RIFF size is not
 *                      its length, or its header does not count every
 *                      frame added), or the rename failed; NAME.part.avi is
 *                      removed and PATH left as it was
 */
int hx_video_close(hx_video *v);

#ifdef __cplusplus
}
#endif
#endif
