/*
 * The whole vision step per 640x480 stereo pair (apps/vision/pipeline.h):
 * detection in both images, rectification and triangulation, adjustment
 * (rigid, BFO, none) and pose, on pairs of the simulated camera
 * (sim/render.h, ideal parallel pinholes), colour discs and AprilTags.
 * Median and 90th percentile over the frames, one thread.
 * Target: 5 ms median for the colour + rigid path.
 */
#include "pipeline.h"
#include "render.h"
#include "../support/ideal_rig.h"

#include "hexavis/status.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define FRAMES 60
#define W 640
#define H 480

static uint8_t g_px[FRAMES][2][W * H * 3];

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static uint64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static int run(hx_render_marker_style style)
{
    const hx_render_stereo rig = ideal_rig();
    hx_render *ren;
    if (ideal_renderer(&rig, style, &ren) != HX_OK)
        return 1;
    for (int f = 0; f < FRAMES; f++) {
        hx_pose p = {-30.0f + f, 20.0f - 0.7f * f, 60.0f + 2.0f * f, 0.05f * f - 1.5f,
                     0.1f * (float)((f % 5) - 2) / 2.0f, 0.08f * (float)((f % 3) - 1)};
        if (hx_render_pair(ren, &p, (uint64_t)f, g_px[f][0], g_px[f][1], NULL) != HX_OK)
            return 1;
    }
    hx_render_destroy(ren);

    const hx_vision_method methods[3] = {HX_VISION_METHOD_RIGID, HX_VISION_METHOD_BFO,
                                         HX_VISION_METHOD_NONE};
    for (int k = 0; k < 3; k++) {
        hx_vision_config cfg = hx_vision_default_config();
        cfg.detect.kind = style == HX_RENDER_APRILTAGS ? HX_DETECT_APRILTAG : HX_DETECT_COLOUR;
        cfg.method = methods[k];
        if (getenv("HX_BENCH_KERNEL") != NULL)
            cfg.detect.open_kernel_px = atoi(getenv("HX_BENCH_KERNEL"));
        cfg.rig = ideal_stereo_rig(&rig);
        hx_vision *v;
        if (hx_vision_create(&cfg, &v) != HX_OK)
            return 1;
        static uint64_t total[FRAMES], det[FRAMES], adj[FRAMES], rest[FRAMES];
        static hx_vision_result res;
        for (int f = 0; f < FRAMES; f++) {
            hx_image l = hx_image_caller_bgr8(g_px[f][0], W, H), r = hx_image_caller_bgr8(g_px[f][1], W, H);
            uint64_t t0 = now_ns();
            int e = hx_vision_process(v, &l, &r, &res);
            total[f] = now_ns() - t0;
            if (e != HX_OK) {
                fprintf(stderr, "bench_vision: frame %d: %s\n", f, res.reason);
                return 1;
            }
            det[f] = res.t_detect_ns;
            adj[f] = res.t_adjust_ns;
            rest[f] = res.t_triangulate_ns + res.t_pose_ns;
        }
        qsort(total, FRAMES, sizeof total[0], cmp_u64);
        qsort(det, FRAMES, sizeof det[0], cmp_u64);
        qsort(adj, FRAMES, sizeof adj[0], cmp_u64);
        qsort(rest, FRAMES, sizeof rest[0], cmp_u64);
        printf("vision %-8s %-5s: median %7.3f ms (p90 %7.3f)  detect %7.3f  adjust %7.3f  "
               "triangulate+pose %6.3f ms\n",
               style == HX_RENDER_APRILTAGS ? "apriltag" : "colour", hx_vision_method_str(methods[k]),
               total[FRAMES / 2] / 1e6, total[FRAMES * 9 / 10] / 1e6, det[FRAMES / 2] / 1e6,
               adj[FRAMES / 2] / 1e6, rest[FRAMES / 2] / 1e6);
        if (style == HX_RENDER_DISCS && methods[k] == HX_VISION_METHOD_RIGID &&
            total[FRAMES / 2] > 5000000u)
            printf("vision: colour + rigid median above the 5 ms target\n");
        hx_vision_destroy(v);
    }
    return 0;
}

int main(void)
{
    if (run(HX_RENDER_DISCS) != 0 || run(HX_RENDER_APRILTAGS) != 0)
        return 1;
    return 0;
}
