/*
 * The host camera drivers (apps/vision/camera.h) on inputs written here:
 * PNG files from a minimal encoder of our own (stored deflate blocks, so no
 * codec of OpenCV's is in the truth), each pixel encoding the frame index,
 * the side and its own position.  PNG holds RGB; the drivers must hand BGR
 * back, so the byte order is checked too.
 *
 * The VideoCapture driver (hx_camera_cv) is exercised on what this machine
 * has, which is no camera: its error paths always, and its grab path on two
 * PNG sequences opened by VideoCapture's image-sequence reader
 * ("dir/img_%03d.png").  The driver documents V4L2 devices only and opens
 * every source with cv::CAP_V4L2, which refuses files; that pair test then
 * skips, saying so, and runs in full once the driver accepts files (or with
 * HX_CAMERA_CV_LEFT/HX_CAMERA_CV_RIGHT naming real devices, where only the
 * device-independent checks apply).
 */
#include "camera.h"

#include "hx_test.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define W 37 /* odd, and not the height: catches swapped or padded dimensions */
#define H 23
#define NSEQ 5

/* --------------------------------------------------------------- PNG writer */

static uint32_t crc_table[256];

static void crc_init(void)
{
    for (uint32_t n = 0; n < 256u; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++)
            c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc32_of(uint32_t crc, const uint8_t *p, size_t n)
{
    crc = ~crc;
    for (size_t i = 0; i < n; i++)
        crc = crc_table[(crc ^ p[i]) & 0xffu] ^ (crc >> 8);
    return ~crc;
}

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

static void chunk(FILE *f, const char type[4], const uint8_t *data, uint32_t n)
{
    uint8_t hdr[8];
    put32(hdr, n);
    memcpy(hdr + 4, type, 4);
    uint32_t crc = crc32_of(0, hdr + 4, 4);
    crc = crc32_of(crc, data, n);
    uint8_t tail[4];
    put32(tail, crc);
    fwrite(hdr, 1, 8, f);
    if (n > 0u)
        fwrite(data, 1, n, f);
    fwrite(tail, 1, 4, f);
}

/* An 8-bit RGB PNG of w x h from rgb (packed rows, R G B). */
static void png_write(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h)
{
    const size_t raw_n = (size_t)h * (1u + 3u * w);
    uint8_t *raw = malloc(raw_n);
    assert_non_null(raw);
    for (uint32_t y = 0; y < h; y++) {
        raw[y * (1u + 3u * w)] = 0; /* filter: none */
        memcpy(&raw[y * (1u + 3u * w) + 1u], &rgb[y * 3u * w], 3u * w);
    }
    /* zlib stream of stored blocks (RFC 1950/1951) */
    const size_t nblk = raw_n / 65535u + 1u;
    uint8_t *z = malloc(2u + raw_n + 5u * nblk + 4u);
    assert_non_null(z);
    size_t zn = 0, off = 0;
    z[zn++] = 0x78, z[zn++] = 0x01;
    do {
        size_t len = raw_n - off > 65535u ? 65535u : raw_n - off;
        z[zn++] = off + len == raw_n ? 1u : 0u;
        z[zn++] = (uint8_t)len, z[zn++] = (uint8_t)(len >> 8);
        z[zn++] = (uint8_t)~len, z[zn++] = (uint8_t)(~len >> 8);
        memcpy(&z[zn], &raw[off], len);
        zn += len, off += len;
    } while (off < raw_n);
    uint32_t a = 1, b = 0;
    for (size_t i = 0; i < raw_n; i++)
        a = (a + raw[i]) % 65521u, b = (b + a) % 65521u;
    put32(&z[zn], (b << 16) | a);
    zn += 4;

    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    fwrite(sig, 1, 8, f);
    uint8_t ihdr[13];
    put32(ihdr, w);
    put32(ihdr + 4, h);
    ihdr[8] = 8, ihdr[9] = 2, ihdr[10] = 0, ihdr[11] = 0, ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    chunk(f, "IDAT", z, (uint32_t)zn);
    chunk(f, "IEND", NULL, 0);
    assert_int_equal(fclose(f), 0);
    free(z);
    free(raw);
}

/* ------------------------------------------------------------ frame content */

/* The colour of pixel (x, y) of frame `idx` of side `side` (0 left, 1 right):
 * every pixel of every frame differs from its neighbours and from the same
 * pixel of any other frame or side (idx < 40). */
static void px_rgb(int idx, int side, uint32_t x, uint32_t y, uint8_t rgb[3])
{
    rgb[0] = (uint8_t)(idx * 6 + side * 3 + 1); /* R: frame and side */
    rgb[1] = (uint8_t)(x * 5 + 7);              /* G: column */
    rgb[2] = (uint8_t)(y * 9 + 11);             /* B: row */
}

/* Write frame (idx, side) of w x h to path. */
static void write_frame(const char *path, int idx, int side, uint32_t w, uint32_t h)
{
    uint8_t *rgb = malloc((size_t)w * h * 3u);
    assert_non_null(rgb);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            px_rgb(idx, side, x, y, &rgb[3u * (y * w + x)]);
    png_write(path, rgb, w, h);
    free(rgb);
}

/* The image must be frame (idx, side), BGR, W x H; returns the first
 * mismatching pixel's description in a failure. */
static void check_frame(const hx_image *img, int idx, int side)
{
    assert_non_null(img->data);
    assert_int_equal(img->width_px, W);
    assert_int_equal(img->height_px, H);
    assert_int_equal(img->format, HX_PIXEL_BGR8);
    assert_true(img->stride_bytes >= 3u * W);
    if (img->owner == HX_IMAGE_CALLER)
        assert_int_equal(img->stride_bytes, 3u * W);
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            uint8_t rgb[3];
            px_rgb(idx, side, x, y, rgb);
            const uint8_t *p = img->data + (size_t)y * img->stride_bytes + 3u * x;
            if (p[0] != rgb[2] || p[1] != rgb[1] || p[2] != rgb[0])
                fail_msg("frame %d side %d pixel (%u, %u): BGR %u %u %u, expected %u %u %u", idx, side,
                         x, y, p[0], p[1], p[2], rgb[2], rgb[1], rgb[0]);
        }
}

/* ------------------------------------------------------------ scratch dirs */

static char g_root[64];

static void path_of(char *out, size_t n, const char *rel)
{
    snprintf(out, n, "%s/%s", g_root, rel);
}

static int setup(void **state)
{
    (void)state;
    crc_init();
    snprintf(g_root, sizeof g_root, "/tmp/hx-test-camera-XXXXXX");
    return mkdtemp(g_root) != NULL ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    /* the scratch tree is ours alone: mkdtemp made it */
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_root);
    return system(cmd) == 0 ? 0 : -1;
}

static void mkdir_rel(const char *rel)
{
    char p[160];
    path_of(p, sizeof p, rel);
    assert_int_equal(mkdir(p, 0755), 0);
}

static void write_rel(const char *rel, int idx, int side, uint32_t w, uint32_t h)
{
    char p[160];
    path_of(p, sizeof p, rel);
    write_frame(p, idx, side, w, h);
}

static void write_bytes_rel(const char *rel, const char *bytes)
{
    char p[160];
    path_of(p, sizeof p, rel);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    fputs(bytes, f);
    assert_int_equal(fclose(f), 0);
}

static void assert_error_names(hx_camera *dev, const char *what)
{
    char text[512];
    assert_int_equal(hx_camera_last_error(dev, text, sizeof text), 0);
    printf("# last_error: %s\n", text);
    if (strstr(text, what) == NULL)
        fail_msg("last_error \"%s\" does not name \"%s\"", text, what);
}

/* ------------------------------------------------------------- image files */

static void files_pair(void **state)
{
    (void)state;
    mkdir_rel("pair");
    write_rel("pair/l.png", 3, 0, W, H);
    write_rel("pair/r.png", 3, 1, W, H);
    char l[160], r[160];
    path_of(l, sizeof l, "pair/l.png");
    path_of(r, sizeof r, "pair/r.png");

    hx_camera_files cam;
    hx_camera_files_init(&cam);
    hx_camera *dev = &cam.dev;
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    hx_camera_format fmt;
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_get_format(dev, &fmt), -EBADF);
    assert_int_equal(hx_camera_open(dev, l, ""), -EINVAL);

    assert_int_equal(hx_camera_open(dev, l, r), 0);
    assert_int_equal(hx_camera_open(dev, l, r), -EALREADY);
    assert_int_equal(hx_camera_files_count(&cam), 1);
    assert_int_equal(hx_camera_get_format(dev, &fmt), 0);
    assert_int_equal(fmt.width_px, W);
    assert_int_equal(fmt.height_px, H);
    assert_int_equal(fmt.format, HX_PIXEL_BGR8);

    /* caller buffers: one byte short, then exact */
    static uint8_t lbuf[W * H * 3], rbuf[W * H * 3];
    hx_stereo_frame c = HX_STEREO_FRAME_DRIVER;
    c.left.owner = c.right.owner = HX_IMAGE_CALLER;
    c.left.data = lbuf, c.left.capacity_bytes = sizeof lbuf - 1u;
    c.right.data = rbuf, c.right.capacity_bytes = sizeof rbuf;
    assert_int_equal(hx_camera_grab(dev, &c, 0), -ENOSPC);
    c.left.capacity_bytes = sizeof lbuf;
    assert_int_equal(hx_camera_grab(dev, &c, 0), 0);
    assert_int_equal(c.sequence, 0);
    check_frame(&c.left, 3, 0);
    check_frame(&c.right, 3, 1);
    assert_true(c.left.timestamp_ns > 0u);
    assert_true(c.left.timestamp_ns <= c.right.timestamp_ns);

    assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);
    assert_int_equal(hx_camera_close(dev), 0);
    assert_int_equal(hx_camera_close(dev), 0);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_files_count(&cam), 0);
}

static void files_dirs_sorted(void **state)
{
    (void)state;
    /* Names created out of order; strcmp order is "10" < "9" < "A" < "b" <
     * "c" (upper case sorts first), with the extension's case ignored. */
    static const char *const names[NSEQ] = {"b.jpeg.png", "9.png", "c.PNG", "10.png", "A.png"};
    static const int sorted_idx[NSEQ] = {3, 1, 4, 0, 2};
    mkdir_rel("L");
    mkdir_rel("R");
    for (int i = 0; i < NSEQ; i++) {
        char rel[64];
        snprintf(rel, sizeof rel, "L/%s", names[i]);
        write_rel(rel, sorted_idx[i], 0, W, H);
        snprintf(rel, sizeof rel, "R/%s", names[i]);
        write_rel(rel, sorted_idx[i], 1, W, H);
    }
    /* neither a non-image file nor a directory named like an image counts */
    write_bytes_rel("L/notes.txt", "not an image");
    mkdir_rel("R/0.png");

    char l[160], r[160];
    path_of(l, sizeof l, "L");
    path_of(r, sizeof r, "R");
    hx_camera_files cam;
    hx_camera_files_init(&cam);
    hx_camera *dev = &cam.dev;
    assert_int_equal(hx_camera_open(dev, l, r), 0);
    assert_int_equal(hx_camera_files_count(&cam), NSEQ);
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    uint64_t last = 0;
    for (int i = 0; i < NSEQ; i++) {
        assert_int_equal(hx_camera_grab(dev, &f, HX_CAMERA_FOREVER), 0);
        assert_int_equal(f.sequence, (uint64_t)i);
        check_frame(&f.left, i, 0);
        check_frame(&f.right, i, 1);
        assert_true(f.left.timestamp_ns >= last);
        assert_true(f.left.timestamp_ns <= f.right.timestamp_ns);
        last = f.right.timestamp_ns;
        /* the frame's own files, for a message about it */
        const char *ln = NULL, *rn = NULL;
        int j = 0;
        while (sorted_idx[j] != i)
            j++;
        char want[2][200];
        snprintf(want[0], sizeof want[0], "%s/%s", l, names[j]);
        snprintf(want[1], sizeof want[1], "%s/%s", r, names[j]);
        assert_int_equal(hx_camera_files_names(&cam, f.sequence, &ln, &rn), 0);
        assert_string_equal(ln, want[0]);
        assert_string_equal(rn, want[1]);
    }
    assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);
    const char *ln, *rn;
    assert_int_equal(hx_camera_files_names(&cam, NSEQ, &ln, &rn), -ERANGE);
    assert_int_equal(hx_camera_close(dev), 0);
    assert_int_equal(hx_camera_files_names(&cam, 0, &ln, &rn), -EBADF);
}

static void files_errors(void **state)
{
    (void)state;
    hx_camera_files cam;
    hx_camera_files_init(&cam);
    hx_camera *dev = &cam.dev;
    char l[160], r[160];
    mkdir_rel("E");
    write_rel("E/good_l.png", 0, 0, W, H);
    write_rel("E/good_r.png", 0, 1, W, H);
    write_rel("E/small.png", 0, 1, W - 1u, H);
    write_bytes_rel("E/broken.png", "\x89PNG\r\n\x1a\n this is no PNG");

    /* nonexistent */
    path_of(l, sizeof l, "E/good_l.png");
    path_of(r, sizeof r, "E/missing.png");
    assert_int_equal(hx_camera_open(dev, l, r), -ENOENT);
    assert_error_names(dev, "E/missing.png");
    assert_int_equal(hx_camera_close(dev), 0);

    /* does not decode */
    path_of(r, sizeof r, "E/broken.png");
    assert_int_equal(hx_camera_open(dev, l, r), -EIO);
    assert_error_names(dev, "E/broken.png");
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_close(dev), 0);

    /* sizes differ */
    path_of(r, sizeof r, "E/small.png");
    assert_int_equal(hx_camera_open(dev, l, r), -EPROTO);
    assert_error_names(dev, "E/small.png");
    assert_int_equal(hx_camera_close(dev), 0);

    /* empty directory; directories of different lengths */
    mkdir_rel("E0");
    mkdir_rel("E1");
    mkdir_rel("E2");
    write_rel("E1/a.png", 0, 0, W, H);
    write_rel("E2/a.png", 0, 1, W, H);
    write_rel("E2/b.png", 1, 1, W, H);
    path_of(l, sizeof l, "E0");
    path_of(r, sizeof r, "E2");
    assert_int_equal(hx_camera_open(dev, l, r), -ENOENT);
    assert_error_names(dev, "/E0");
    assert_int_equal(hx_camera_close(dev), 0);
    path_of(l, sizeof l, "E1");
    assert_int_equal(hx_camera_open(dev, l, r), -EPROTO);
    assert_int_equal(hx_camera_close(dev), 0);

    /* mid-sequence: a pair that does not decode, one that vanished after
     * open, one of another size; each failure leaves the sequence where it
     * was and names the file */
    mkdir_rel("SL");
    mkdir_rel("SR");
    write_rel("SL/0.png", 0, 0, W, H);
    write_rel("SR/0.png", 0, 1, W, H);
    write_rel("SL/1.png", 1, 0, W, H);
    write_bytes_rel("SR/1.png", "garbage");
    write_rel("SL/2.png", 2, 0, W, H);
    write_rel("SR/2.png", 2, 1, W, H);
    write_rel("SL/3.png", 3, 0, W, H + 1u);
    write_rel("SR/3.png", 3, 1, W, H + 1u);
    path_of(l, sizeof l, "SL");
    path_of(r, sizeof r, "SR");
    assert_int_equal(hx_camera_open(dev, l, r), 0);
    assert_int_equal(hx_camera_files_count(&cam), 4);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    check_frame(&f.left, 0, 0);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EIO);
    assert_error_names(dev, "SR/1.png");
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EIO); /* still pair 1 */
    write_rel("SR/1.png", 1, 1, W, H);                   /* repaired */
    char gone[160];
    path_of(gone, sizeof gone, "SL/2.png");
    assert_int_equal(unlink(gone), 0);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_int_equal(f.sequence, 1);
    check_frame(&f.left, 1, 0);
    check_frame(&f.right, 1, 1);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EIO);
    assert_error_names(dev, "SL/2.png");
    write_rel("SL/2.png", 2, 0, W, H);
    assert_int_equal(hx_camera_grab(dev, &f, 0), 0);
    assert_int_equal(f.sequence, 2);
    check_frame(&f.right, 2, 1);
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EPROTO);
    assert_error_names(dev, "SL/3.png");
    assert_int_equal(hx_camera_close(dev), 0);
}

/* ------------------------------------------------------------ VideoCapture */

static void cv_bad_sources(void **state)
{
    (void)state;
    hx_camera_cv cam;
    hx_camera_cv_init(&cam, NULL);
    hx_camera *dev = &cam.dev;
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    hx_camera_format fmt;
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_get_format(dev, &fmt), -EBADF);
    assert_int_equal(hx_camera_open(dev, "", "0"), -EINVAL);

    /* a device node that does not exist: -ENOENT, named */
    assert_int_equal(hx_camera_open(dev, "/dev/hx-no-such-video", "/dev/hx-no-such-video2"), -ENOENT);
    assert_error_names(dev, "/dev/hx-no-such-video");
    assert_int_equal(hx_camera_grab(dev, &f, 0), -EBADF);
    assert_int_equal(hx_camera_close(dev), 0);

    /* an index with no device behind it: exists as a name, opens as nothing */
    assert_int_equal(hx_camera_open(dev, "63", "62"), -ENODEV);
    assert_error_names(dev, "63");
    assert_int_equal(hx_camera_close(dev), 0);

    /* an existing file that is no capture device (nor a video or image,
     * so the answer holds should the driver come to accept files) */
    mkdir_rel("V");
    write_bytes_rel("V/not-a-camera", "\x01\x02 no device, no video");
    char p[160];
    path_of(p, sizeof p, "V/not-a-camera");
    assert_int_equal(hx_camera_open(dev, p, p), -ENODEV);
    assert_error_names(dev, "V/not-a-camera");
    assert_int_equal(hx_camera_close(dev), 0);
}

static void cv_sequence_pairs(void **state)
{
    (void)state;
    char l[160], r[160];
    const char *el = getenv("HX_CAMERA_CV_LEFT"), *er = getenv("HX_CAMERA_CV_RIGHT");
    const bool devices = el != NULL && er != NULL && el[0] != '\0' && er[0] != '\0';
    if (devices) {
        snprintf(l, sizeof l, "%s", el);
        snprintf(r, sizeof r, "%s", er);
    } else {
        mkdir_rel("CL");
        mkdir_rel("CR");
        for (int i = 0; i < NSEQ; i++) {
            char rel[64];
            snprintf(rel, sizeof rel, "CL/img_%03d.png", i);
            write_rel(rel, i, 0, W, H);
            snprintf(rel, sizeof rel, "CR/img_%03d.png", i);
            write_rel(rel, i, 1, W, H);
        }
        path_of(l, sizeof l, "CL/img_%03d.png");
        path_of(r, sizeof r, "CR/img_%03d.png");
    }

    hx_camera_cv cam;
    hx_camera_cv_init(&cam, NULL);
    hx_camera *dev = &cam.dev;
    int rc = hx_camera_open(dev, l, r);
    if (!devices && (rc == -ENOENT || rc == -ENODEV)) {
        char text[512];
        hx_camera_last_error(dev, text, sizeof text);
        printf("# SKIP: hx_camera_cv does not open image sequences (%d: %s); it forces cv::CAP_V4L2\n",
               rc, text);
        hx_camera_close(dev);
        skip();
    }
    assert_int_equal(rc, 0);
    hx_camera_format fmt;
    assert_int_equal(hx_camera_get_format(dev, &fmt), 0);
    assert_int_equal(fmt.format, HX_PIXEL_BGR8);
    if (!devices) {
        assert_int_equal(fmt.width_px, W);
        assert_int_equal(fmt.height_px, H);
    }
    hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
    uint64_t last = 0;
    const int n = devices ? 10 : NSEQ;
    for (int i = 0; i < n; i++) {
        assert_int_equal(hx_camera_grab(dev, &f, HX_CAMERA_FOREVER), 0);
        assert_int_equal(f.sequence, (uint64_t)i);
        assert_int_equal(f.left.width_px, fmt.width_px);
        assert_int_equal(f.right.height_px, fmt.height_px);
        if (!devices) {
            check_frame(&f.left, i, 0); /* both sides from frame i: in step */
            check_frame(&f.right, i, 1);
        }
        /* the driver grabs left then right, stamping each as it returns */
        assert_true(f.left.timestamp_ns > last);
        assert_true(f.left.timestamp_ns <= f.right.timestamp_ns);
        last = f.right.timestamp_ns;
    }
    if (!devices) {
        /* hal/camera.h: -ENODATA for "a capture that ended" */
        assert_int_equal(hx_camera_grab(dev, &f, 0), -ENODATA);
    }
    assert_int_equal(hx_camera_close(dev), 0);
}

/* hal/camera.h's caller image: its sizes worked by hand, and a width
 * whose row cannot be told in stride_bytes (3 x 0x55555556 is 2^32 + 2) is
 * an image without data, which a grab refuses, not one with a wrapped
 * stride of 2. */
static void caller_image_sizes(void **state)
{
    (void)state;
    static uint8_t px[4];
    hx_image im = hx_image_caller_bgr8(px, 640, 480);
    assert_ptr_equal(im.data, px);
    assert_int_equal(im.stride_bytes, 1920);
    assert_int_equal(im.capacity_bytes, 921600);
    assert_int_equal(im.owner, HX_IMAGE_CALLER);
    im = hx_image_caller_bgr8(px, 0x55555555u, 1);
    assert_ptr_equal(im.data, px);
    assert_int_equal(im.stride_bytes, 0xFFFFFFFFu);
    im = hx_image_caller_bgr8(px, 0x55555556u, 1);
    assert_null(im.data);

    hx_camera_files cam;
    hx_camera_files_init(&cam);
    char l[160], r[160];
    mkdir_rel("S");
    write_rel("S/l.png", 0, 0, W, H);
    write_rel("S/r.png", 0, 1, W, H);
    path_of(l, sizeof l, "S/l.png");
    path_of(r, sizeof r, "S/r.png");
    assert_int_equal(hx_camera_open(&cam.dev, l, r), 0);
    static uint8_t buf[W * H * 3];
    hx_stereo_frame c = {im, hx_image_caller_bgr8(buf, W, H), 0};
    assert_int_equal(hx_camera_grab(&cam.dev, &c, 0), -EINVAL);
    assert_int_equal(hx_camera_close(&cam.dev), 0);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(files_pair),
        cmocka_unit_test(files_dirs_sorted),
        cmocka_unit_test(files_errors),
        cmocka_unit_test(caller_image_sizes),
        cmocka_unit_test(cv_bad_sources),
        cmocka_unit_test(cv_sequence_pairs),
    };
    const char *filter = argc > 1 ? argv[1] : getenv("HX_TEST_FILTER");
    if (filter != NULL && filter[0] != '\0')
        cmocka_set_test_filter(filter);
    return cmocka_run_group_tests_name("vision_camera", tests, setup, teardown);
}
