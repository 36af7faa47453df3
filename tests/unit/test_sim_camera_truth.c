/* The simulated camera driver (sim/camera_truth.h): this test plays the
 * simulator, publishing samples with hx_truth_writer_* under a name of its
 * own, and checks each grab against a renderer of its own: the pair must be
 * the bytes hx_render_pair() gives for the published pose with the frame
 * number = the sample's step.  Then the sequence, format and timestamps, the
 * caller-buffer path and every error code the driver documents. */
#include "hx_test.h"

#include "camera_truth.h"
#include "render.h"
#include "truth.h"

#include "hexavis/hal/camera.h"
#include "hexavis/status.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

static void unique_name(char *buf, size_t n, const char *what)
{
    snprintf(buf, n, "/hx-camtruth-test-%ld-%s", (long)getpid(), what);
}

/* A failed assertion skips the test's own cleanup: remove its objects here. */
static int unlink_objects(void **state)
{
    (void)state;
    static const char *const what[] = {"pose", "open", "other", "grab"};
    for (size_t i = 0; i < sizeof what / sizeof what[0]; i++) {
        char name[64];
        unique_name(name, sizeof name, what[i]);
        shm_unlink(name);
    }
    return 0;
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static hx_truth_sample sample_at(uint64_t step, hx_pose plate)
{
    hx_truth_sample s;
    memset(&s, 0, sizeof s);
    s.sim_time_ns = step * 1000000u;
    s.step = step;
    s.plate = plate;
    s.pose_valid = 1;
    return s;
}

/* The reference pair: a renderer of the test's own with the same settings. */
typedef struct reference {
    hx_render *r;
    size_t n;
    uint8_t *img[2];
} reference;

static void reference_make(reference *ref, const hx_camera_truth_config *cfg)
{
    assert_int_equal(hx_render_create(&cfg->render, &cfg->rig, &ref->r), HX_OK);
    ref->n = hx_render_image_size(ref->r, HX_RENDER_LEFT);
    for (int k = 0; k < 2; k++) {
        ref->img[k] = malloc(ref->n);
        assert_non_null(ref->img[k]);
    }
}

static void reference_render(reference *ref, const hx_pose *p, uint64_t frame)
{
    assert_int_equal(hx_render_pair(ref->r, p, frame, ref->img[0], ref->img[1], NULL), HX_OK);
}

static void reference_free(reference *ref)
{
    hx_render_destroy(ref->r);
    free(ref->img[0]);
    free(ref->img[1]);
}

static bool frame_is(const hx_stereo_frame *f, const reference *ref)
{
    return memcmp(f->left.data, ref->img[0], ref->n) == 0 &&
           memcmp(f->right.data, ref->img[1], ref->n) == 0;
}

/* A small rig, for the cases where the pixels are not the point. */
static hx_camera_truth_config small_config(void)
{
    hx_camera_truth_config cfg = hx_camera_truth_default_config();
    for (int k = 0; k < 2; k++) {
        hx_render_camera *c = &cfg.rig.cam[k];
        c->width_px = 160;
        c->height_px = 120;
        c->fx_px = c->fy_px = 175.0;
        c->cx_px = 79.5;
        c->cy_px = 59.5;
    }
    return cfg;
}

static void grabs_render_the_published_pose(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "pose");
    hx_truth_writer w;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    const hx_pose p1 = {30, -20, 180, 0.30f, 0.15f, -0.10f};
    hx_truth_sample s = sample_at(617, p1);
    hx_truth_publish(&w, &s);

    const hx_camera_truth_config cfg = hx_camera_truth_default_config();
    hx_camera_truth cam;
    hx_camera_truth_init(&cam, &cfg);
    hx_camera *dev = &cam.dev;
    assert_int_equal(hx_camera_open(dev, name, name), 0);
    hx_camera_format fmt;
    assert_int_equal(hx_camera_get_format(dev, &fmt), 0);
    assert_int_equal(fmt.width_px, 640); /* the default rig, render.h */
    assert_int_equal(fmt.height_px, 480);
    assert_int_equal(fmt.format, HX_PIXEL_BGR8);

    reference ref;
    reference_make(&ref, &cfg);
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    const uint64_t t0 = mono_ns();
    assert_int_equal(hx_camera_grab(dev, &f, HX_CAMERA_FOREVER), 0);
    const uint64_t t1 = mono_ns();
    reference_render(&ref, &p1, 617);
    assert_true(frame_is(&f, &ref));
    assert_true(f.sequence == 0);
    const hx_image *im[2] = {&f.left, &f.right};
    for (int k = 0; k < 2; k++) {
        assert_int_equal(im[k]->width_px, 640);
        assert_int_equal(im[k]->height_px, 480);
        assert_int_equal(im[k]->stride_bytes, 3 * 640);
        assert_int_equal(im[k]->format, HX_PIXEL_BGR8);
        assert_int_equal(im[k]->owner, HX_IMAGE_DRIVER);
        assert_true(im[k]->timestamp_ns >= t0 && im[k]->timestamp_ns <= t1);
    }
    assert_true(f.left.timestamp_ns == f.right.timestamp_ns); /* one exposure */
    char err[200];
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_string_equal(err, "");

    /* The frame number is the step: the same pose one step on is another
     * lighting and noise draw, and the driver shows that one. */
    s = sample_at(618, p1);
    hx_truth_publish(&w, &s);
    const uint64_t t_prev = f.left.timestamp_ns;
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 1);
    assert_true(f.left.timestamp_ns >= t_prev);
    assert_false(frame_is(&f, &ref)); /* still step 617's pair in ref */
    reference_render(&ref, &p1, 618);
    assert_true(frame_is(&f, &ref));

    /* No new sample: the same bytes again, the next sequence number. */
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 2);
    assert_true(frame_is(&f, &ref));

    /* The plate moves: the driver follows. */
    const hx_pose p2 = {-40, 25, 260, -0.50f, -0.20f, 0.25f};
    s = sample_at(900, p2);
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 3);
    assert_false(frame_is(&f, &ref));
    reference_render(&ref, &p2, 900);
    assert_true(frame_is(&f, &ref));

    /* Caller buffers: the same pixels, copied in. */
    uint8_t *buf[2] = {malloc(ref.n), malloc(ref.n)};
    assert_non_null(buf[0]);
    assert_non_null(buf[1]);
    hx_stereo_frame fc = {hx_image_caller_bgr8(buf[0], 640, 480),
                          hx_image_caller_bgr8(buf[1], 640, 480), 0};
    assert_int_equal(hx_camera_grab(dev, &fc, 0), 0);
    assert_ptr_equal(fc.left.data, buf[0]);
    assert_ptr_equal(fc.right.data, buf[1]);
    assert_true(fc.sequence == 4);
    assert_true(frame_is(&fc, &ref));
    assert_int_equal(fc.left.stride_bytes, 3 * 640);
    /* one byte short on the right, then no buffer at all */
    fc.right.capacity_bytes = ref.n - 1;
    assert_int_equal(hx_camera_grab(dev, &fc, 0), -ENOSPC);
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_non_null(strstr(err, "right"));
    fc.right.capacity_bytes = ref.n;
    fc.left.data = NULL;
    assert_int_equal(hx_camera_grab(dev, &fc, 0), -EINVAL);
    /* failed grabs deliver nothing: the sequence goes on from 5 */
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 5);

    assert_int_equal(hx_camera_open(dev, name, name), -EALREADY);
    assert_int_equal(hx_camera_close(dev), 0);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_get_format(dev, &fmt), -EBADF);
    /* reopened, the sequence starts again */
    assert_int_equal(hx_camera_open(dev, name, name), 0);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 0);
    assert_true(frame_is(&f, &ref));
    assert_int_equal(hx_camera_close(dev), 0);
    assert_int_equal(hx_camera_close(dev), 0); /* closing a closed device is fine */

    free(buf[0]);
    free(buf[1]);
    reference_free(&ref);
    hx_truth_writer_close(&w);
}

static void open_refuses_what_is_not_one_simulator(void **state)
{
    (void)state;
    const hx_camera_truth_config cfg = small_config();
    hx_camera_truth cam;
    hx_camera_truth_init(&cam, &cfg);
    hx_camera *dev = &cam.dev;
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    hx_camera_format fmt;
    char err[200];
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF); /* never opened */
    assert_int_equal(hx_camera_get_format(dev, &fmt), -EBADF);

    char name[64], other[64];
    unique_name(name, sizeof name, "open");
    unique_name(other, sizeof other, "other");
    /* no simulator has published anything under that name */
    assert_int_equal(hx_camera_open(dev, name, name), -ENOENT);
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_non_null(strstr(err, name));
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF); /* a failed open is not open */

    hx_truth_writer w;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    /* two names: two simulators, or a typo */
    assert_int_equal(hx_camera_open(dev, name, other), -EPROTO);
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_non_null(strstr(err, name));
    assert_non_null(strstr(err, other));

    /* the rig's two cameras must agree on the size */
    hx_camera_truth_config odd = cfg;
    odd.rig.cam[HX_RENDER_RIGHT].width_px = 200;
    hx_camera_truth odd_cam;
    hx_camera_truth_init(&odd_cam, &odd);
    assert_int_equal(hx_camera_open(&odd_cam.dev, name, name), -EPROTO);
    /* settings the renderer refuses */
    odd = cfg;
    odd.render.supersample = 0;
    hx_camera_truth_init(&odd_cam, &odd);
    assert_int_equal(hx_camera_open(&odd_cam.dev, name, name), -EINVAL);
    assert_int_equal(hx_camera_last_error(&odd_cam.dev, err, sizeof err), 0);
    assert_true(err[0] != '\0');

    /* after all that, the right names open */
    assert_int_equal(hx_camera_open(dev, name, name), 0);
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_string_equal(err, "");
    assert_int_equal(hx_camera_get_format(dev, &fmt), 0);
    assert_int_equal(fmt.width_px, 160);
    assert_int_equal(fmt.height_px, 120);
    assert_int_equal(hx_camera_close(dev), 0);
    hx_truth_writer_close(&w);
}

static void grab_passes_on_what_the_truth_says(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "grab");
    hx_truth_writer w;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    const hx_camera_truth_config cfg = small_config();
    hx_camera_truth cam;
    hx_camera_truth_init(&cam, &cfg);
    hx_camera *dev = &cam.dev;
    assert_int_equal(hx_camera_open(dev, name, name), 0);
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    char err[200];

    /* the simulator is up but has not published its first sample */
    assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);

    /* forward kinematics failed at this step: no pose to render */
    const hx_pose p = {0, 0, 220, 0, 0, 0};
    hx_truth_sample s = sample_at(41, p);
    s.pose_valid = 0;
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EIO);
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_non_null(strstr(err, "step 41"));

    /* a pose that is not finite */
    s = sample_at(42, p);
    s.plate.beta_rad = NAN;
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EIO);

    /* a writer stuck inside an update (odd sequence, as a killed simulator
     * leaves it): -EAGAIN, then the next complete sample is taken */
    const uint32_t even = w.shm->seq;
    w.shm->seq = even + 1u;
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EAGAIN);
    w.shm->seq = even;
    s = sample_at(43, p);
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_true(f.sequence == 0); /* the first pair delivered */
    assert_int_equal(hx_camera_last_error(dev, err, sizeof err), 0);
    assert_string_equal(err, "");
    reference ref;
    reference_make(&ref, &cfg);
    reference_render(&ref, &p, 43);
    assert_true(frame_is(&f, &ref));
    reference_free(&ref);

    assert_int_equal(hx_camera_close(dev), 0);
    hx_truth_writer_close(&w);
    /* the object is gone with the writer */
    assert_int_equal(hx_camera_open(dev, name, name), -ENOENT);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_teardown(grabs_render_the_published_pose, unlink_objects),
    cmocka_unit_test_teardown(open_refuses_what_is_not_one_simulator, unlink_objects),
    cmocka_unit_test_teardown(grab_passes_on_what_the_truth_says, unlink_objects),
};

HX_TEST_MAIN("sim_camera_truth", tests)
