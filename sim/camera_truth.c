/*
 * The simulated stereo camera behind hal/camera.h (camera_truth.h): the
 * simulator's true plate pose from shared memory, rendered by render.h.
 */
#include "camera_truth.h"

#include "hexavis/drivers/clock_posix.h"
#include "hexavis/status.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static hx_camera_truth *truth_cam(hx_camera *dev)
{
    return (hx_camera_truth *)(void *)dev;
}

static int fail(hx_camera_truth *c, int rc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->error, sizeof c->error, fmt, ap);
    va_end(ap);
    return rc;
}

static void release(hx_camera_truth *c)
{
    for (int k = 0; k < 2; k++) {
        free(c->image[k]);
        c->image[k] = NULL;
    }
    hx_render_destroy(c->render);
    c->render = NULL;
    hx_truth_reader_close(&c->reader);
}

static int truth_open(hx_camera *dev, const char *left, const char *right)
{
    hx_camera_truth *c = truth_cam(dev);
    if (c->render != NULL)
        return -EALREADY;
    c->error[0] = '\0';
    if (strcmp(left, right) != 0)
        return fail(c, -EPROTO,
                    "left '%s' and right '%s' differ: both cameras see the one truth object "
                    "the simulator publishes", left, right);
    const hx_render_camera *cam = c->cfg.rig.cam;
    if (cam[0].width_px != cam[1].width_px || cam[0].height_px != cam[1].height_px)
        return fail(c, -EPROTO, "the rig's cameras differ in image size (%dx%d and %dx%d)",
                    cam[0].width_px, cam[0].height_px, cam[1].width_px, cam[1].height_px);
    int rc = hx_truth_reader_open(&c->reader, left);
    if (rc == -ENOENT)
        return fail(c, rc, "%s: no simulator has published its truth there (is hexa-sim running?)",
                    left);
    if (rc == -EPROTO)
        return fail(c, rc, "%s: not a truth object of version %u (magic, version or size)", left,
                    HX_TRUTH_VERSION);
    if (rc != 0)
        return fail(c, rc, "%s: cannot map the truth object: %s", left, strerror(-rc));
    rc = hx_render_create(&c->cfg.render, &c->cfg.rig, &c->render);
    if (rc != HX_OK) {
        hx_truth_reader_close(&c->reader);
        return fail(c, rc == HX_ENOSPC ? -ENOMEM : rc == HX_EPROTO ? -EPROTO : -EINVAL,
                    "the renderer refuses its settings: %s", hx_status_str(rc));
    }
    c->image_bytes = hx_render_image_size(c->render, HX_RENDER_LEFT);
    for (int k = 0; k < 2; k++) {
        c->image[k] = malloc(c->image_bytes);
        if (c->image[k] == NULL) {
            release(c);
            return fail(c, -ENOMEM, "out of memory for two %zu-byte images", c->image_bytes);
        }
    }
    c->sequence = 0;
    return 0;
}

static int truth_close(hx_camera *dev)
{
    hx_camera_truth *c = truth_cam(dev);
    release(c);
    c->error[0] = '\0';
    return 0;
}

/* Where image k is rendered: the caller's buffer or the driver's. */
static int target(hx_camera_truth *c, const hx_image *img, int k, uint8_t **out)
{
    if (img->owner == HX_IMAGE_CALLER) {
        if (img->data == NULL)
            return fail(c, -EINVAL, "the %s caller image has no buffer", k ? "right" : "left");
        if (img->capacity_bytes < c->image_bytes)
            return fail(c, -ENOSPC, "the %s caller image holds %zu bytes, the image %zu",
                        k ? "right" : "left", img->capacity_bytes, c->image_bytes);
        *out = img->data;
    } else {
        *out = c->image[k];
    }
    return 0;
}

static int truth_grab(hx_camera *dev, hx_stereo_frame *frame, int64_t timeout_us)
{
    (void)timeout_us;
    hx_camera_truth *c = truth_cam(dev);
    if (c->render == NULL)
        return fail(c, -EBADF, "the camera is not open");
    hx_image *img[2] = {&frame->left, &frame->right};
    uint8_t *out[2];
    for (int k = 0; k < 2; k++) {
        int rc = target(c, img[k], k, &out[k]);
        if (rc != 0)
            return rc;
    }
    hx_truth_sample s;
    int rc = hx_truth_read(&c->reader, &s);
    uint64_t t_ns = 0;
    hx_clock_now_ns(hx_clock_posix(), &t_ns); /* CLOCK_MONOTONIC cannot fail */
    if (rc == -ENODATA)
        return fail(c, rc, "the simulator has published no sample yet");
    if (rc == -EAGAIN)
        return fail(c, rc, "the simulator was inside an update on every read (call again)");
    if (rc != 0)
        return fail(c, rc, "cannot read the truth: %s", strerror(-rc));
    if (s.pose_valid == 0)
        return fail(c, -EIO, "no valid plate pose at step %llu (the simulator's forward "
                             "kinematics failed)", (unsigned long long)s.step);
    rc = hx_render_pair(c->render, &s.plate, s.step, out[0], out[1], NULL);
    if (rc != HX_OK)
        return fail(c, -EIO, "cannot render the pose of step %llu: %s",
                    (unsigned long long)s.step, hx_status_str(rc));
    const hx_render_camera *cam = &c->cfg.rig.cam[HX_RENDER_LEFT];
    for (int k = 0; k < 2; k++) {
        if (img[k]->owner != HX_IMAGE_CALLER) {
            img[k]->data = out[k];
            img[k]->capacity_bytes = 0;
        }
        img[k]->width_px = (uint32_t)cam->width_px;
        img[k]->height_px = (uint32_t)cam->height_px;
        img[k]->stride_bytes = 3u * (uint32_t)cam->width_px;
        img[k]->format = HX_PIXEL_BGR8;
        img[k]->timestamp_ns = t_ns;
    }
    frame->sequence = c->sequence++;
    c->error[0] = '\0';
    return 0;
}

static int truth_format(hx_camera *dev, hx_camera_format *fmt)
{
    hx_camera_truth *c = truth_cam(dev);
    if (c->render == NULL)
        return -EBADF;
    fmt->width_px = (uint32_t)c->cfg.rig.cam[HX_RENDER_LEFT].width_px;
    fmt->height_px = (uint32_t)c->cfg.rig.cam[HX_RENDER_LEFT].height_px;
    fmt->format = HX_PIXEL_BGR8;
    return 0;
}

static int truth_last_error(hx_camera *dev, char *text, size_t size)
{
    snprintf(text, size, "%s", truth_cam(dev)->error);
    return 0;
}

static const hx_camera_ops truth_ops = {
    .open = truth_open,
    .close = truth_close,
    .grab = truth_grab,
    .get_format = truth_format,
    .last_error = truth_last_error,
};

hx_camera_truth_config hx_camera_truth_default_config(void)
{
    hx_camera_truth_config cfg;
    cfg.render = hx_render_default_config();
    cfg.rig = hx_render_default_stereo();
    return cfg;
}

void hx_camera_truth_init(hx_camera_truth *cam, const hx_camera_truth_config *cfg)
{
    memset(cam, 0, sizeof *cam);
    cam->dev.ops = &truth_ops;
    cam->cfg = cfg != NULL ? *cfg : hx_camera_truth_default_config();
}
