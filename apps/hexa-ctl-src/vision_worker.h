/*
 * hexa-ctl's vision thread: the outer loop's measurements, taken beside the
 * inner loop so that a grab or a BFO run never delays a SYNC.
 *
 * The control loop submits a job (what it wants measured, and when) and
 * later polls for the reply; neither call waits for the worker: both only
 * try the mutex, which the worker holds just to copy a job in or a reply
 * out.  One job at a time: a submit while one is in flight is refused.
 */
#ifndef HEXA_CTL_VISION_WORKER_H
#define HEXA_CTL_VISION_WORKER_H

#include "config.h"

#include "hexavis/pose.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct ctl_vision_job {
    uint64_t cycle;      /* controller cycle when the images were asked for */
    int point;           /* validation position, -1 outside a sweep */
    int iteration;       /* outer-loop iteration at this target, from 0 */
    hx_pose desired;     /* x_d at that cycle */
} ctl_vision_job;

typedef struct ctl_vision_reply {
    ctl_vision_job job;
    uint64_t grab_cycle; /* controller cycle when the pair was exposed (the grab began) */
    int status;          /* 0, or the failing call's negative code */
    char reason[240];    /* "" on success: else the stage, the marker and why */
    hx_pose raw;         /* plate pose from raw triangulation, robot frame */
    hx_pose measured;    /* after the adjustment: x_c */
    float j_raw, j_adj;  /* the paper's J (eq. 11) before / after */
    bool accepted;       /* BFO acceptance, or the rigid fit converged */
    double t_adjust_ms;  /* the adjustment alone */
    double t_total_ms;   /* grab to pose */
} ctl_vision_reply;

typedef struct ctl_vision ctl_vision;

enum { CTL_VISION_ECAMERA = -1, CTL_VISION_ECONFIG = -2 };

/*
 * The worker lives in a plugin, hexa-ctl-vision.so beside the program, with
 * OpenCV, AprilTag and the simulated camera: ~250 shared libraries that a
 * PID-only run (and the drives' bring-up) would otherwise load at every
 * start.  The program loads it only for a hybrid run (vision_plugin.c).
 */
typedef struct ctl_vision_ops {
    int (*begin)(ctl_vision *v, char *msg, size_t msg_size);
    bool (*submit)(ctl_vision *v, const ctl_vision_job *job);
    bool (*poll)(ctl_vision *v, ctl_vision_reply *out);
    void (*set_cycle)(ctl_vision *v, uint64_t cycle);
    bool (*busy)(const ctl_vision *v);
    int (*stop)(ctl_vision *v, char *msg, size_t msg_size);
} ctl_vision_ops;

/* The head of the worker's own state. */
struct ctl_vision {
    const ctl_vision_ops *ops;
};

/* What the plugin exports, as CTL_VISION_PLUGIN_SYMBOL.  The sizes let
 * the program refuse a plugin built from other headers. */
typedef struct ctl_vision_plugin {
    uint32_t abi;             /* CTL_VISION_ABI */
    uint32_t config_size;     /* sizeof(ctl_config) */
    uint32_t reply_size;      /* sizeof(ctl_vision_reply) */
    uint32_t ops_size;        /* sizeof(ctl_vision_ops) */
    int (*start)(const ctl_config *cfg, ctl_vision **out, char *msg, size_t msg_size);
} ctl_vision_plugin;

#define CTL_VISION_ABI 1u
#define CTL_VISION_PLUGIN_FILE "hexa-ctl-vision.so"
#define CTL_VISION_PLUGIN_SYMBOL "ctl_vision_entry"

/*
 * Load the plugin, then load the pipeline settings and the calibration
 * and create the pipeline, check that the video (when
 * configured) can be created, then open the camera and check the
 * calibration's image size against it.  The files come first, so that a
 * wrong one is reported whether or not the camera opens.  Returns 0;
 * CTL_VISION_ECONFIG when the plugin cannot be loaded or is not this
 * program's, or a settings, calibration or video file is wrong;
 * CTL_VISION_ECAMERA when the camera cannot be used (the loop can run
 * PID-only).  msg says what failed and where.  Nothing is written and no
 * thread runs until ctl_vision_begin().
 */
int ctl_vision_start(const ctl_config *cfg, ctl_vision **out, char *msg, size_t msg_size);

/*
 * When the run begins (the drives are up): create the video, when
 * configured, and start the thread.  Returns 0, CTL_VISION_ECONFIG when the
 * video cannot be created, CTL_VISION_ECAMERA when the thread cannot start;
 * on failure the caller still stops v.
 */
static inline int ctl_vision_begin(ctl_vision *v, char *msg, size_t msg_size)
{
    return v->ops->begin(v, msg, msg_size);
}

/* Hand a job to the worker; false if one is still in flight. */
static inline bool ctl_vision_submit(ctl_vision *v, const ctl_vision_job *job)
{
    return v->ops->submit(v, job);
}

/* The reply of the last job, once, if it is done; never waits. */
static inline bool ctl_vision_poll(ctl_vision *v, ctl_vision_reply *out)
{
    return v->ops->poll(v, out);
}

/* The control loop's cycle count, read by the worker when a pair arrives
 * (so that a measurement is matched to x_d at the time it was taken). */
static inline void ctl_vision_set_cycle(ctl_vision *v, uint64_t cycle)
{
    v->ops->set_cycle(v, cycle);
}

/* True while a submitted job has not been polled back. */
static inline bool ctl_vision_busy(const ctl_vision *v) { return v->ops->busy(v); }

/* Stop the thread (after the job in hand), finish the video (renamed to its
 * name: video.h) and close everything; v may be NULL.  Non-zero, with msg,
 * when the video could not be finished. */
static inline int ctl_vision_stop(ctl_vision *v, char *msg, size_t msg_size)
{
    return v == NULL ? 0 : v->ops->stop(v, msg, msg_size);
}

#endif
