/*
 * The simulated camera as ideal parallel pinholes, for the vision tests and
 * the vision bench: the default rig of sim/render.h with both cameras
 * looking straight down and no lens distortion.  Its rectified rig is then
 * the render rig itself, so no calibration stands between the renderer and
 * the pipeline.
 */
#ifndef HX_TEST_IDEAL_RIG_H
#define HX_TEST_IDEAL_RIG_H

#include "render.h"

#include "hexavis/stereo.h"

#include <string.h>

static inline hx_render_stereo ideal_rig(void)
{
    hx_render_stereo rig = hx_render_default_stereo();
    /* camera x along {O}'s x, camera y and z against {O}'s: looking down */
    const double down[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    for (int s = 0; s < 2; s++) {
        memcpy(rig.cam[s].R_o_cam, down, sizeof down);
        memset(rig.cam[s].dist, 0, sizeof rig.cam[s].dist);
    }
    return rig;
}

/* A renderer of rig in style, with the lens model off. */
static inline int ideal_renderer(const hx_render_stereo *rig, hx_render_marker_style style,
                                 hx_render **out)
{
    hx_render_config rc = hx_render_default_config();
    rc.style = style;
    rc.distortion = 0;
    return hx_render_create(&rc, rig, out);
}

/* The rectified rig of an ideal_rig(): the cameras' own intrinsics and the
 * distance between them. */
static inline hx_stereo_rig ideal_stereo_rig(const hx_render_stereo *rig)
{
    hx_stereo_rig r;
    r.baseline_mm = (float)(rig->cam[1].t_o_cam_mm[0] - rig->cam[0].t_o_cam_mm[0]);
    r.fx_px = (float)rig->cam[0].fx_px;
    r.fy_px = (float)rig->cam[0].fy_px;
    r.cx_px = (float)rig->cam[0].cx_px;
    r.cy_px = (float)rig->cam[0].cy_px;
    r.cx_right_px = (float)rig->cam[1].cx_px;
    return r;
}

#endif
