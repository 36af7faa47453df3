/**
 * @file pipeline.h
 * @brief The host vision step of the outer loop (paper Figure 4): detect the
 *        four markers in both images, undistort and rectify their centres
 *        with the calibration, check the rows agree, triangulate, adjust
 *        (none, the paper's BFO, or the rigid layout fit) and compute the
 *        plate pose in the robot frame of pose.robot_from_cam (by default
 *        the identity: then it is the left rectified camera frame).
 *
 * Every failure is reported with its stage, the marker and image at fault
 * and a sentence for the user; nothing is guessed (a marker missing in one
 * image fails the frame).
 */
#ifndef HEXAVIS_VISION_PIPELINE_H
#define HEXAVIS_VISION_PIPELINE_H

#include "calib.h"
#include "detect.h"

#include "hexavis/adjust.h"
#include "hexavis/pose.h"
#include "hexavis/rigid.h"
#include "hexavis/stereo.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The adjustment after triangulation. */
typedef enum hx_vision_method {
    HX_VISION_METHOD_NONE = 0,  /**< raw triangulation, eq. (4) */
    HX_VISION_METHOD_BFO = 1,   /**< the paper's BFO on J (hx_adjust_solve) */
    HX_VISION_METHOD_RIGID = 2  /**< the rigid layout fit (hx_rigid_solve) */
} hx_vision_method;

/** @brief "none", "bfo", "rigid". */
const char *hx_vision_method_str(hx_vision_method m);

/** Settings of the whole step. */
typedef struct hx_vision_config {
    hx_detect_config detect;     /**< hx_detect_default_config() */
    /** The calibration, in mm (not copied: must outlive the pipeline), or
     *  NULL when the images are already undistorted and rectified: then the
     *  centres are used as found and rig is the rectified rig. */
    const hx_vision_calib *calib;
    hx_stereo_rig rig;           /**< used when calib is NULL; hx_stereo_default_rig() */
    hx_vision_method method;     /**< default HX_VISION_METHOD_RIGID */
    /** Largest |v_l - v_r| of a marker after rectification, px, > 0;
     *  default 2 (a good calibration leaves < 0.5; more means a wrong
     *  match or a stale calibration). */
    float max_row_diff_px;
    /** hx_adjust_default_config(&pose.layout) */
    hx_adjust_config adjust;
    hx_rigid_config rigid;       /**< hx_rigid_default_config() */
    /** camera->robot transform (identity by default) and the marker layout
     *  (hx_marker_default_layout()), also the rigid fit's layout */
    hx_pose_config pose;
} hx_vision_config;

/** @brief The defaults documented in hx_vision_config. */
hx_vision_config hx_vision_default_config(void);

/** Where a frame failed. */
typedef enum hx_vision_stage {
    HX_VISION_STAGE_NONE = 0,   /**< no failure */
    HX_VISION_STAGE_DETECT,     /**< a marker missing, duplicated or ambiguous */
    HX_VISION_STAGE_RECTIFY,    /**< a centre could not be rectified */
    HX_VISION_STAGE_ROWS,       /**< |v_l - v_r| above max_row_diff_px */
    HX_VISION_STAGE_TRIANGULATE,/**< a disparity <= 0 */
    HX_VISION_STAGE_ADJUST,     /**< the adjustment failed */
    HX_VISION_STAGE_POSE        /**< the markers give no pose */
} hx_vision_stage;

/** Everything one frame produced. */
typedef struct hx_vision_result {
    hx_detect_result det[2];        /**< [0] left, [1] right, raw image coordinates */
    hx_stereo_obs obs[HX_MARKER_COUNT]; /**< rectified (u_l, v_l, u_r), px */
    float v_right_px[HX_MARKER_COUNT];  /**< rectified v_r, px */
    hx_marker_set raw;              /**< eq. (4), left rectified camera frame, mm */
    hx_marker_set adjusted;         /**< after the method (= raw for none), mm */
    hx_pose_result pose_raw;        /**< pose from raw */
    hx_pose_result pose;            /**< pose from adjusted: the answer */
    hx_markers_errors shape_raw;    /**< ε^j, δ, J of raw */
    hx_markers_errors shape;        /**< ε^j, δ, J of adjusted */
    bool adjust_accepted;           /**< BFO: the paper's acceptance; rigid: converged */
    float rigid_rms_px;             /**< rigid: residual RMS, px (else 0) */
    /** stage durations, ns: detection (both images), rectification and
     *  triangulation, adjustment, pose */
    uint64_t t_detect_ns, t_triangulate_ns, t_adjust_ns, t_pose_ns;
    hx_vision_stage failed_stage;   /**< HX_VISION_STAGE_NONE on success */
    int failed_marker;              /**< hx_marker_id at fault, -1 if none */
    int failed_side;                /**< 0 left, 1 right, -1 both or none */
    char reason[200];               /**< "" on success */
} hx_vision_result;

typedef struct hx_vision hx_vision;

/**
 * @brief Make a pipeline (allocates the detector and the BFO workspace).
 * @retval HX_OK      *out set; free with hx_vision_destroy()
 * @retval HX_EINVAL  a pointer is NULL, a setting is out of range, calib's
 *                    lengths are not mm (hx_vision_calib_load_mm() says so
 *                    to the user), or the rig (calib->rig when calib is set)
 *                    fails hx_stereo_check_rig()
 * @retval HX_ENONFINITE a setting is NaN or infinite
 * @retval HX_ENOSPC  out of memory
 */
int hx_vision_create(const hx_vision_config *cfg, hx_vision **out);

void hx_vision_destroy(hx_vision *v);

/**
 * @brief Run the whole step on one stereo pair.
 * @retval HX_OK          out written in full, out->pose is the plate pose
 * @retval HX_EINVAL      a pointer is NULL or an image is not BGR8
 * @retval HX_EDEGENERATE detection (a marker missing, duplicated or
 *                        ambiguous in one image), the row check, or the pose
 *                        failed: out->failed_stage, failed_marker,
 *                        failed_side and reason say which and why
 * @retval other          the negative hx_status of the failing stage
 *                        (HX_EDISPARITY from triangulation, HX_ENOCONVERGE
 *                        from the adjustment, ...), also explained in out
 */
int hx_vision_process(hx_vision *v, const hx_image *left, const hx_image *right,
                      hx_vision_result *out);

/**
 * @brief The step after detection: out->det[0] and out->det[1] set by the
 *        caller (for tests and benchmarks that bypass the images).
 * @return as hx_vision_process()
 */
int hx_vision_process_detections(hx_vision *v, hx_vision_result *out);

/**
 * @brief Apply one INI key: [detect] and [marker.*] go to
 *        hx_detect_config_set(); besides
 *
 *     [pipeline]
 *     method = rigid             ; none | bfo | rigid
 *     max_row_diff_px = 2
 *     [pose]
 *     robot_from_cam_zyx_deg = 0 0 180   ; α β γ of R = Rz(α) Ry(β) Rx(γ)
 *     robot_from_cam_t_mm = 0 0 700      ; t of p_O = R p_cam + t
 *
 * The [pose] keys (hx-calib robot prints them; default: the identity) take
 * three numbers separated by blanks or commas: angles within ±360 degrees
 * and lengths within ±10000 mm, each.  10 m is beyond any rig here, and
 * there a float still holds the markers taken to the robot frame to ~1 µm;
 * far beyond it rounding swallows their few cm apart and every frame's pose
 * fails as degenerate.
 *
 * @retval HX_OK, 1 (not a section of the pipeline's), HX_EINVAL (bad key or
 *         value; *why names the key of a [pose] value), HX_ENOSPC (out of
 *         memory for a [pose] value)
 */
int hx_vision_config_set(hx_vision_config *cfg, const char *section, const char *key,
                         const char *value, const char **why);

/**
 * @brief Read settings from INI text; every section must be known.
 * @param name file name used in msg ("name:line: reason")
 * @return as hx_detect_config_load()
 */
int hx_vision_config_load(hx_vision_config *cfg, const char *text, size_t len,
                          const char *name, char *msg, size_t msg_size);

#ifdef __cplusplus
}
#endif
#endif
