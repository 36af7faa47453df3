/**
 * @file detect.h
 * @brief Marker detection in one BGR8 image: the paper's four coloured
 *        planar markers (HSV thresholds, shape, colour and area filters,
 *        sub-pixel centres; Section 3, Figure 4), or four AprilTag tag36h11
 *        tags with IDs 0..3 = blue, red, yellow, green.
 *
 * Coordinates: OpenCV's, u to the right and v down in px, the centre of the
 * top-left pixel at (0, 0).  They are those of the image as given
 * (distorted, unrectified); the pipeline rectifies them.
 *
 * A marker is reported with a status and never guessed: MISSING when no
 * candidate passed the filters, DUPLICATE when more than one did, AMBIGUOUS
 * when the only one is not trustworthy (see hx_detect_status); only an
 * HX_DETECT_OK marker has a centre.
 *
 * Colour markers, step by step (detect_cv.cpp):
 *  1. BGR -> HSV (OpenCV: H 0..179, S and V 0..255); per colour the pixels
 *     inside its hx_hsv_range form a mask (a range with h_min > h_max wraps
 *     through 0, for red);
 *  2. morphology: an opening (removes speckle) then a closing (fills
 *     specular holes) with an elliptical kernel of open_kernel_px;
 *  3. the outer contours of the mask are the candidates; each must pass,
 *     in this order: area (min_area_px..max_area_px, the contour's area),
 *     not touching the image border (border_margin_px), circularity
 *     4 pi A / P^2 >= min_circularity, and a fitted ellipse with minor/major
 *     >= min_axis_ratio whose area matches the contour's within
 *     max_fill_error (a disc seen at any angle is an ellipse, filled);
 *  4. a candidate is ambiguous when more than max_colour_overlap of its
 *     pixels also lie in another colour's (unfiltered) mask;
 *  5. centre: an intensity-weighted centroid over the candidate's mask
 *     dilated by 3 px (so that the anti-aliased rim outside the HSV range
 *     counts too), with weights the soft membership
 *         w = clamp(((p - b) . c) / ((f - b) . c), 0, 1),
 *     p the pixel's BGR, f the marker's mean colour (mask eroded by 2 px),
 *     b the background's (a ring 4..6 px outside the mask) and c the
 *     chromatic part of f - b (f - b minus its grey component (1,1,1) mean;
 *     f - b itself when that part is under half of it).  Under the linear
 *     mixing of an anti-aliased or defocused edge w is the fraction of the
 *     pixel the marker covers, so the centroid is the centre of the
 *     marker's area without the pixel-grid bias a binary mask has; and a
 *     grey texture, shading or gradient of the background adds nothing to
 *     w.  The saturation or value channel would not serve: S is not linear
 *     in the mixing, and V does not separate a bright marker from a bright
 *     background.  The centre of the area is not the projection of the
 *     disc's centre under perspective (a few 0.01 px for the plate's
 *     discs; see sim/render.h).
 *
 * Tags: AprilTag 3 on the grey image; a detection counts when its ID is one
 * of tag_id[], its Hamming distance <= max_hamming and its decision margin
 * >= min_decision_margin (below that the decoded ID is not trusted:
 * AMBIGUOUS).  The centre is the intersection of the diagonals of the four
 * detected corners (the image of the tag centre under the tag's
 * homography, exact under perspective).
 */
#ifndef HEXAVIS_VISION_DETECT_H
#define HEXAVIS_VISION_DETECT_H

#include "hexavis/hal/camera.h"
#include "hexavis/ini.h"
#include "hexavis/markers.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** What was found for one marker. */
typedef enum hx_detect_status {
    HX_DETECT_OK = 0,        /**< exactly one trustworthy candidate: the centre is valid */
    HX_DETECT_MISSING = 1,   /**< no candidate passed the filters */
    HX_DETECT_DUPLICATE = 2, /**< two or more candidates passed */
    HX_DETECT_AMBIGUOUS = 3  /**< one candidate, but its colour overlaps another
                                  marker's range, or (tag) its decode is weak */
} hx_detect_status;

/** @brief "ok", "missing", "duplicate", "ambiguous". */
const char *hx_detect_status_str(hx_detect_status status);

/** @brief "blue", "red", "yellow", "green" (or "?"). */
const char *hx_marker_name(int id);

/** Marker kind. */
typedef enum hx_detect_kind {
    HX_DETECT_COLOUR = 0,  /**< coloured discs */
    HX_DETECT_APRILTAG = 1 /**< tag36h11 tags */
} hx_detect_kind;

/** An HSV box; OpenCV's ranges: H 0..179, S and V 0..255, bounds inclusive. */
typedef struct hx_hsv_range {
    uint8_t h_min, h_max; /**< h_min > h_max: the range wraps through 0 */
    uint8_t s_min, s_max;
    uint8_t v_min, v_max;
} hx_hsv_range;

/** Detection settings. */
typedef struct hx_detect_config {
    hx_detect_kind kind;              /**< default HX_DETECT_COLOUR */
    /** per marker, hx_marker_id order; defaults blue H 100..130, red 170..10,
     *  yellow 20..35, green 45..85, all S 100..255, V 60..255 */
    hx_hsv_range hsv[HX_MARKER_COUNT];
    float min_area_px;        /**< px^2, default 20 (a 5 px diameter disc) */
    float max_area_px;        /**< px^2, default 40000 */
    float min_circularity;    /**< 4 pi A / P^2 of the contour, default 0.6 (a
                                   pixel-traced disc scores 0.8..0.9, a
                                   disc tilted to axis ratio 0.5 ~0.75) */
    float min_axis_ratio;     /**< minor/major of the fitted ellipse, default 0.3 */
    float max_fill_error;     /**< |contour area / ellipse area - 1|, default 0.2 */
    float max_colour_overlap; /**< fraction of a candidate in another colour's mask, default 0.3 */
    float border_margin_px;   /**< a candidate this near the border is rejected, px, default 1 */
    int open_kernel_px;       /**< morphology kernel size, px, odd, 0 = none; default 3 */
    /** tags: the tag36h11 ID of each marker, hx_marker_id order, each its
     *  own; default 0..3 */
    int tag_id[HX_MARKER_COUNT];
    int max_hamming;           /**< bits corrected, 0..2, default 1 */
    float min_decision_margin; /**< AprilTag's decision margin, default 30 */
    float quad_decimate;       /**< AprilTag quad_decimate, >= 1, default 1 (2 is
                                    ~3x faster and loses small tags) */
    int threads;               /**< AprilTag threads, >= 1, default 1 */
} hx_detect_config;

/** @brief The defaults documented in hx_detect_config. */
hx_detect_config hx_detect_default_config(void);

/** One marker in one image. */
typedef struct hx_detect_marker {
    hx_detect_status status;
    float u_px, v_px;    /**< centre (valid only for HX_DETECT_OK), px */
    /** quality, of the best (or only) candidate; 0 when there is none */
    float area_px;       /**< colour: sum of the soft weights; tag: the quad's area, px^2 */
    float circularity;   /**< 4 pi A / P^2 (a square tag: pi/4) */
    float axis_ratio;    /**< minor/major of the fitted ellipse (tag: shorter/longer diagonal) */
    float contrast;      /**< colour: |f - b| in BGR units (0..441); tag: decision margin */
    unsigned candidates; /**< candidates that passed every filter */
    unsigned rejected;   /**< blobs or decodes of this marker that failed one */
    char reason[96];     /**< why not OK (or "" when OK), for the user */
} hx_detect_marker;

/** All four markers of one image, hx_marker_id order. */
typedef struct hx_detect_result {
    hx_detect_marker m[HX_MARKER_COUNT];
} hx_detect_result;

/** A detector: the settings and reusable buffers (one thread at a time). */
typedef struct hx_detector hx_detector;

/**
 * @brief Make a detector.
 * @retval HX_OK     *out set; free it with hx_detector_destroy()
 * @retval HX_EINVAL a pointer is NULL, a setting is out of its range, or
 *                   settings cannot go together (hx_detect_config_check())
 * @retval HX_ENONFINITE a float setting is NaN or infinite
 * @retval HX_ENOSPC out of memory
 */
int hx_detector_create(const hx_detect_config *cfg, hx_detector **out);

/** @brief Free a detector (NULL is fine). */
void hx_detector_destroy(hx_detector *det);

/**
 * @brief How many threads OpenCV may use for the whole process (its
 *        cv::setNumThreads): 1 keeps detection and the simulated camera on
 *        the calling thread, for a program that must leave the other cores
 *        to a control loop.  0 or less: OpenCV's default.
 */
void hx_vision_set_threads(int n);

/**
 * @brief Find the four markers in one image.
 * @retval HX_OK     out written for every marker (each with its own status;
 *                   HX_OK does not mean all four were found)
 * @retval HX_EINVAL a pointer is NULL, the image is not BGR8, empty, or has
 *                   a stride below 3 width
 */
int hx_detect(hx_detector *det, const hx_image *img, hx_detect_result *out);

/**
 * @brief Apply one INI key of the detection settings.  Sections and keys:
 *
 *     [marker.blue]        ; also red, yellow, green
 *     h_min = 100          ; h_max, s_min, s_max, v_min, v_max: 0..255 (H 0..179)
 *     tag_id = 0
 *     [detect]
 *     kind = colour        ; or apriltag
 *     min_area_px = 20     ; max_area_px, min_circularity, min_axis_ratio,
 *                          ; max_fill_error, max_colour_overlap,
 *                          ; border_margin_px, open_kernel_px, max_hamming,
 *                          ; min_decision_margin, quad_decimate, threads
 *
 * @param why receives a static text for a rejected value, may be NULL
 * @retval HX_OK     the key was applied
 * @retval 1         the section is not a detection section (left alone)
 * @retval HX_EINVAL an unknown key in a detection section, or a bad value
 */
int hx_detect_config_set(hx_detect_config *cfg, const char *section, const char *key,
                         const char *value, const char **why);

/**
 * @brief Read detection settings from INI text (hx_ini_parse()): every
 *        section must be a detection section.  cfg is changed key by key,
 *        so start from hx_detect_default_config().
 * @param name   the file name used in msg
 * @param msg    receives "name:line: reason" on failure, may be NULL
 * @retval HX_OK     every key applied
 * @retval HX_EINVAL an unknown section or key, or a bad value, or values
 *                   each in range that cannot go together
 *                   (hx_detect_config_check())
 * @retval HX_EPROTO a line that is not INI
 * @retval HX_ENOSPC a line longer than 1000 characters
 */
int hx_detect_config_load(hx_detect_config *cfg, const char *text, size_t len,
                          const char *name, char *msg, size_t msg_size);

/**
 * @brief The settings that are each in range but cannot go together, as
 *        hx_detector_create() refuses them, named: min_area_px above
 *        max_area_px, an even open_kernel_px, an empty s or v range, two
 *        markers with one tag_id (whatever the kind: --markers may change it).
 * @param name the file name used in msg ("name: [detect] ...")
 * @retval HX_OK     none
 * @retval HX_EINVAL one, named in msg
 */
int hx_detect_config_check(const hx_detect_config *cfg, const char *name, char *msg,
                           size_t msg_size);

/** @brief A settings setter for hx_vision_ini_load(): returns as
 *         hx_detect_config_set() (1 for a section it does not own). */
typedef int (*hx_vision_ini_setter)(void *cfg, const char *section, const char *key,
                                    const char *value, const char **why);

/**
 * @brief The INI reading behind hx_detect_config_load() and
 *        hx_vision_config_load(): every key of text through set(cfg, ...),
 *        then hx_detect_config_check() of detect, naming the line of a
 *        tag_id that clashes ("name:line: [marker.red] tag_id = 0 is
 *        [marker.blue]'s too ...").
 * @param detect the detection settings within cfg
 * @param unknown_section the reason put in msg for a section set() returns 1 for
 * @return as hx_detect_config_load() (HX_EINVAL also for a NULL set, cfg or detect)
 */
int hx_vision_ini_load(hx_vision_ini_setter set, void *cfg, const hx_detect_config *detect,
                       const char *unknown_section, const char *text, size_t len,
                       const char *name, char *msg, size_t msg_size);

#ifdef __cplusplus
}
#endif
#endif
