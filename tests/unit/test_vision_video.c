/*
 * The annotated video (apps/vision/video.h).  Frames of a grey image with
 * three markers detected (the blue one moving frame by frame) and one
 * missing are written, then checked two independent ways: the AVI file is
 * parsed here (RIFF chunks: the main and stream headers' size, rate, codec
 * and frame count, one JPEG per frame in 'movi', the index), and the
 * frames are decoded back through the VideoCapture camera driver
 * (camera.h, FFmpeg's decoder, not the writer's code) and looked at: each
 * marker's ring in its colour where that frame put it, its centre left
 * alone, the caption and missing-marker bands, nothing yellow.  A video
 * whose writes fail (a file size limit) or that has no frame leaves no file.
 */
#include "camera.h"
#include "video.h"

#include "hx_test.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define W 320
#define H 240
#define NFRAMES 5
#define FPS 10.0
#define GREY 128

static char g_dir[64];

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/hx-test-video-XXXXXX");
    return mkdtemp(g_dir) != NULL ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir); /* ours alone: mkdtemp made it */
    return system(cmd) == 0 ? 0 : -1;
}

static void path_of(char *buf, size_t size, const char *name)
{
    snprintf(buf, size, "%s/%s", g_dir, name);
}

static bool exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Frame i: blue at (60 + 40 i, 100), red at (250, 60), green at (160, 180), yellow missing. */
static void blue_at(int i, double *u, double *v)
{
    *u = 60.0 + 40.0 * i;
    *v = 100.0;
}

static hx_detect_result detections(int i)
{
    hx_detect_result d;
    memset(&d, 0, sizeof d);
    double u, v;
    blue_at(i, &u, &v);
    d.m[HX_MARKER_BLUE] = (hx_detect_marker){.status = HX_DETECT_OK, .u_px = (float)u, .v_px = (float)v};
    d.m[HX_MARKER_RED] = (hx_detect_marker){.status = HX_DETECT_OK, .u_px = 250.0f, .v_px = 60.0f};
    d.m[HX_MARKER_GREEN] = (hx_detect_marker){.status = HX_DETECT_OK, .u_px = 160.0f, .v_px = 180.0f};
    d.m[HX_MARKER_YELLOW].status = HX_DETECT_MISSING;
    return d;
}

static void write_video(const char *path)
{
    static uint8_t px[W * H * 3];
    memset(px, GREY, sizeof px);
    hx_image img = hx_image_caller_bgr8(px, W, H);
    hx_video *v = NULL;
    assert_int_equal(hx_video_open(path, W, H, FPS, &v), HX_OK);
    assert_non_null(v);
    char part[128];
    snprintf(part, sizeof part, "%.*s.part.avi", (int)strlen(path) - 4, path);
    for (int i = 0; i < NFRAMES; i++) {
        hx_detect_result d = detections(i);
        char caption[64];
        snprintf(caption, sizeof caption, "hybrid-rigid  point %d  err 0.08 mm", i);
        assert_int_equal(hx_video_add(v, &img, &d, caption), HX_OK);
        assert_int_equal(hx_video_frames(v), (uint64_t)(i + 1));
    }
    /* the caller's image is not drawn on */
    for (size_t k = 0; k < sizeof px; k++)
        if (px[k] != GREY)
            fail_msg("input pixel byte %zu changed to %u", k, px[k]);
    /* a half-written video never has the final name */
    assert_true(exists(part));
    assert_false(exists(path));
    assert_int_equal(hx_video_close(v), HX_OK);
    assert_true(exists(path));
    assert_false(exists(part));
}

/* ------------------------------------------------------------ RIFF parsing */

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

typedef struct avi_info {
    const uint8_t *avih, *strh, *strf;
    uint32_t avih_n, strh_n, strf_n;
    int frames, jpeg_frames, idx_entries;
} avi_info;

/* Walk the chunks in [p, end); LIST chunks are entered. */
static void walk(const uint8_t *p, const uint8_t *end, bool in_movi, avi_info *a)
{
    while (end - p >= 8) {
        uint32_t n = le32(p + 4);
        const uint8_t *data = p + 8;
        assert_true((size_t)(end - data) >= n);
        if (memcmp(p, "LIST", 4) == 0) {
            assert_true(n >= 4);
            walk(data + 4, data + n, memcmp(data, "movi", 4) == 0, a);
        } else if (memcmp(p, "avih", 4) == 0) {
            a->avih = data, a->avih_n = n;
        } else if (memcmp(p, "strh", 4) == 0) {
            a->strh = data, a->strh_n = n;
        } else if (memcmp(p, "strf", 4) == 0) {
            a->strf = data, a->strf_n = n;
        } else if (memcmp(p, "idx1", 4) == 0) {
            a->idx_entries = (int)(n / 16u);
        } else if (in_movi && memcmp(p, "00dc", 4) == 0) {
            a->frames++;
            if (n >= 4 && data[0] == 0xFF && data[1] == 0xD8) /* JPEG SOI */
                a->jpeg_frames++;
        }
        p = data + n + (n & 1u); /* chunks are padded to an even size */
    }
}

static void avi_header(void **state)
{
    (void)state;
    char path[128];
    path_of(path, sizeof path, "header.avi");
    write_video(path);

    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static uint8_t buf[4 << 20];
    size_t n = fread(buf, 1, sizeof buf, f);
    assert_true(feof(f));
    fclose(f);
    assert_true(n > 12);
    assert_memory_equal(buf, "RIFF", 4);
    assert_int_equal(le32(buf + 4), n - 8);
    assert_memory_equal(buf + 8, "AVI ", 4);

    avi_info a;
    memset(&a, 0, sizeof a);
    walk(buf + 12, buf + n, false, &a);
    /* MainAVIHeader: dwMicroSecPerFrame, ..., dwTotalFrames @16, dwWidth @32, dwHeight @36 */
    assert_non_null(a.avih);
    assert_true(a.avih_n >= 40);
    assert_int_equal(le32(a.avih), 100000); /* 1e6 / 10 fps */
    assert_int_equal(le32(a.avih + 16), NFRAMES);
    assert_int_equal(le32(a.avih + 32), W);
    assert_int_equal(le32(a.avih + 36), H);
    /* AVIStreamHeader: fccType, fccHandler, ..., dwScale @20, dwRate @24, dwLength @32 */
    assert_non_null(a.strh);
    assert_true(a.strh_n >= 36);
    assert_memory_equal(a.strh, "vids", 4);
    assert_memory_equal(a.strh + 4, "MJPG", 4);
    assert_true(le32(a.strh + 20) > 0);
    hx_assert_near((double)le32(a.strh + 24) / le32(a.strh + 20), FPS, 1e-9);
    assert_int_equal(le32(a.strh + 32), NFRAMES);
    /* BITMAPINFOHEADER: biWidth @4, biHeight @8, biBitCount @14, biCompression @16 */
    assert_non_null(a.strf);
    assert_true(a.strf_n >= 20);
    assert_int_equal(le32(a.strf + 4), W);
    assert_int_equal(le32(a.strf + 8), H);
    assert_int_equal(a.strf[14], 24);
    assert_memory_equal(a.strf + 16, "MJPG", 4);
    /* one JPEG per frame, each indexed */
    assert_int_equal(a.frames, NFRAMES);
    assert_int_equal(a.jpeg_frames, NFRAMES);
    assert_int_equal(a.idx_entries, NFRAMES);
}

/* ---------------------------------------------------------- decoded frames */

static const uint8_t *pixel(const hx_image *im, int u, int v)
{
    return im->data + (size_t)v * im->stride_bytes + 3u * (size_t)u;
}

/* The ring of radius 9 px round (u, v) has colour bgr (each channel within
 * 70 of it, for JPEG and anti-aliasing) at its four extremes. */
static bool ring(const hx_image *im, double u, double v, const int bgr[3])
{
    static const int off[4][2] = {{9, 0}, {-9, 0}, {0, 9}, {0, -9}};
    for (int k = 0; k < 4; k++) {
        const uint8_t *p = pixel(im, (int)u + off[k][0], (int)v + off[k][1]);
        for (int c = 0; c < 3; c++)
            if (abs((int)p[c] - bgr[c]) > 70)
                return false;
    }
    return true;
}

static bool grey_at(const hx_image *im, int u, int v)
{
    const uint8_t *p = pixel(im, u, v);
    return abs(p[0] - GREY) < 12 && abs(p[1] - GREY) < 12 && abs(p[2] - GREY) < 12;
}

static void decoded_frames(void **state)
{
    (void)state;
    char path[128];
    path_of(path, sizeof path, "frames.avi");
    write_video(path);

    hx_camera_cv cam;
    hx_camera_cv_init(&cam, NULL);
    hx_camera *dev = &cam.dev;
    assert_int_equal(hx_camera_open(dev, path, path), 0);
    static const int blue[3] = {255, 64, 0}, red[3] = {0, 0, 255}, green[3] = {0, 200, 0};
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    for (int i = 0; i < NFRAMES; i++) {
        assert_int_equal(hx_camera_grab(dev, &f, HX_CAMERA_FOREVER), 0);
        const hx_image *im = &f.left;
        assert_int_equal(im->width_px, W);
        assert_int_equal(im->height_px, H);
        for (int j = 0; j < NFRAMES; j++) {
            double u, v;
            blue_at(j, &u, &v);
            if (j == i) {
                assert_true(ring(im, u, v, blue));
                assert_true(grey_at(im, (int)u, (int)v)); /* a circle, not a disc */
            } else {
                assert_false(ring(im, u, v, blue)); /* frames in order, each its own */
            }
        }
        assert_true(ring(im, 250, 60, red));
        assert_true(ring(im, 160, 180, green));
        assert_true(grey_at(im, W / 2, H / 2 + 30));
        /* caption band on top and missing-marker band at the bottom: dark,
         * with white text somewhere in them */
        int top_white = 0, bottom_white = 0, yellow = 0;
        for (int v = 0; v < H; v++)
            for (int u = 0; u < W; u++) {
                const uint8_t *p = pixel(im, u, v);
                bool white = p[0] > 200 && p[1] > 200 && p[2] > 200;
                top_white += white && v < 16;
                bottom_white += white && v >= H - 16;
                yellow += p[2] > 160 && p[1] > 160 && p[0] < 90;
            }
        assert_true(pixel(im, 2, 2)[1] < 60);
        assert_true(pixel(im, 2, H - 3)[1] < 60);
        assert_true(top_white > 20);
        assert_true(bottom_white > 20);
        assert_int_equal(yellow, 0); /* the missing marker is not drawn */
    }
    assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);
    assert_int_equal(hx_camera_close(dev), 0);
}

/* ------------------------------------------------------------- lost writes */

/* NFRAMES frames of write_video's into path; hx_video_close()'s status
 * (no cmocka here: this runs in a forked child too). */
static int plain_video(const char *path)
{
    static uint8_t px[W * H * 3];
    memset(px, GREY, sizeof px);
    hx_image img = hx_image_caller_bgr8(px, W, H);
    hx_video *v = NULL;
    int rc = hx_video_open(path, W, H, FPS, &v);
    for (int i = 0; rc == HX_OK && i < NFRAMES; i++) {
        hx_detect_result d = detections(i);
        rc = hx_video_add(v, &img, &d, "caption");
    }
    int closed = hx_video_close(v);
    return rc != HX_OK ? rc : closed;
}

/* A file that cannot grow past limit bytes (a full disk; SIGXFSZ ignored,
 * so a write fails with EFBIG): OpenCV's writer says nothing, but close must
 * fail and leave neither the video nor its part file. */
static void lost_writes(void **state)
{
    (void)state;
    char whole[128], path[128], part[128];
    path_of(whole, sizeof whole, "whole.avi");
    path_of(path, sizeof path, "cut.avi");
    path_of(part, sizeof part, "cut.part.avi");
    assert_int_equal(plain_video(whole), HX_OK);
    struct stat st;
    assert_int_equal(stat(whole, &st), 0);
    /* half of it, and all but the last byte of the index */
    const rlim_t limits[] = {(rlim_t)st.st_size / 2, (rlim_t)st.st_size - 1};
    for (size_t k = 0; k < sizeof limits / sizeof limits[0]; k++) {
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            signal(SIGXFSZ, SIG_IGN);
            struct rlimit rl = {limits[k], limits[k]};
            if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
                _exit(100);
            _exit(plain_video(path) == HX_VIDEO_EIO ? 0 : 1);
        }
        int ws = 0;
        assert_int_equal(waitpid(pid, &ws, 0), pid);
        assert_true(WIFEXITED(ws));
        if (WEXITSTATUS(ws) != 0)
            fail_msg("limit %ld of %ld bytes: close did not report HX_VIDEO_EIO",
                     (long)limits[k], (long)st.st_size);
        assert_false(exists(path));
        assert_false(exists(part));
    }
    /* the same video without the limit is whole */
    assert_int_equal(plain_video(path), HX_OK);
    assert_true(exists(path));
}

/* OpenCV's writer makes no AVI of no frame: nothing is left behind. */
static void no_frames(void **state)
{
    (void)state;
    char path[128], part[128];
    path_of(path, sizeof path, "empty.avi");
    path_of(part, sizeof part, "empty.part.avi");
    hx_video *v = NULL;
    assert_int_equal(hx_video_open(path, W, H, FPS, &v), HX_OK);
    assert_true(exists(part));
    assert_int_equal(hx_video_close(v), HX_OK);
    assert_false(exists(path));
    assert_false(exists(part));
}

/* ------------------------------------------------------------------ errors */

static void errors(void **state)
{
    (void)state;
    char path[128], nodir[128];
    path_of(path, sizeof path, "errors.avi");
    path_of(nodir, sizeof nodir, "no-such-dir/e.avi");
    hx_video *v = (hx_video *)&v; /* must be set to NULL on failure */
    assert_int_equal(hx_video_open(NULL, W, H, FPS, &v), HX_EINVAL);
    assert_null(v);
    assert_int_equal(hx_video_open(path, W, H, FPS, NULL), HX_EINVAL);
    assert_int_equal(hx_video_open("", W, H, FPS, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(".avi", W, H, FPS, &v), HX_EINVAL);
    char mp4[128];
    path_of(mp4, sizeof mp4, "left.mp4");
    assert_int_equal(hx_video_open(mp4, W, H, FPS, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, 0, H, FPS, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, W, 0, FPS, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, 8193, H, FPS, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, W, H, 0.0, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, W, H, -5.0, &v), HX_EINVAL);
    assert_int_equal(hx_video_open(path, W, H, NAN, &v), HX_ENONFINITE);
    assert_int_equal(hx_video_open(path, W, H, INFINITY, &v), HX_ENONFINITE);
    assert_int_equal(hx_video_open(nodir, W, H, FPS, &v), HX_VIDEO_EIO);
    assert_null(v);
    assert_false(exists(path));
    assert_string_equal(hx_video_status_str(HX_VIDEO_EIO), "video file error");
    assert_string_equal(hx_video_status_str(HX_EINVAL), "invalid argument");

    assert_int_equal(hx_video_open(path, W, H, FPS, &v), HX_OK);
    static uint8_t small[(W - 2) * H * 3], right[W * H * 3];
    hx_image wrong = hx_image_caller_bgr8(small, W - 2, H);
    hx_image ok = hx_image_caller_bgr8(right, W, H);
    assert_int_equal(hx_video_add(v, &wrong, NULL, NULL), HX_EINVAL);
    hx_image bad_stride = ok;
    bad_stride.stride_bytes = 3 * W - 1;
    assert_int_equal(hx_video_add(v, &bad_stride, NULL, NULL), HX_EINVAL);
    hx_image no_data = ok;
    no_data.data = NULL;
    assert_int_equal(hx_video_add(v, &no_data, NULL, NULL), HX_EINVAL);
    assert_int_equal(hx_video_add(NULL, &ok, NULL, NULL), HX_EINVAL);
    assert_int_equal(hx_video_add(v, NULL, NULL, NULL), HX_EINVAL);
    assert_int_equal(hx_video_frames(v), 0);
    assert_int_equal(hx_video_add(v, &ok, NULL, NULL), HX_OK); /* no markers, no caption */
    assert_int_equal(hx_video_frames(v), 1);
    assert_int_equal(hx_video_close(v), HX_OK);
    assert_true(exists(path));
    assert_int_equal(hx_video_close(NULL), HX_OK);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(avi_header),
        cmocka_unit_test(decoded_frames),
        cmocka_unit_test(lost_writes),
        cmocka_unit_test(no_frames),
        cmocka_unit_test(errors),
    };
    const char *filter = argc > 1 ? argv[1] : getenv("HX_TEST_FILTER");
    if (filter != NULL && filter[0] != '\0')
        cmocka_set_test_filter(filter);
    return cmocka_run_group_tests_name("vision_video", tests, setup, teardown);
}
