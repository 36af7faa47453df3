/*
 * Marker detection (apps/vision/detect.h) on images drawn here with a known
 * truth: anti-aliased discs whose pixel values are their exact area coverage
 * (16x16 samples per pixel, so the centre is known to ~1e-3 px), and
 * tag36h11 tags from libapriltag's own codes warped through a homography
 * whose image of the tag centre is the truth.  Drawn in C rather than with
 * cv::circle: OpenCV's LINE_AA coverage is approximate and would put its own
 * bias into the truth.
 */
#include "detect.h"

#include "hexavis/prng.h"
#include "hexavis/status.h"

#include "hx_test.h"
#include "../support/geom.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#define W 640
#define H 480

typedef struct canvas {
    uint8_t px[W * H * 3];
    hx_image img;
} canvas;

static canvas g_canvas;

static const uint8_t colours[HX_MARKER_COUNT][3] = {
    {220, 70, 30},  /* blue (BGR): OpenCV hue 113 */
    {30, 30, 210},  /* red: hue 0 */
    {30, 210, 220}, /* yellow: hue 28 */
    {40, 180, 40},  /* green: hue 60 */
};

/* A grey textured background: sines and a hashed speckle, no saturation. */
static canvas *canvas_new(int base, int texture)
{
    canvas *c = &g_canvas;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint32_t h = (uint32_t)(x * 73856093u) ^ (uint32_t)(y * 19349663u);
            h = (h ^ (h >> 13)) * 0x5bd1e995u;
            double t = sin(x * 0.11) * sin(y * 0.07 + 1.0) + ((h >> 24) / 255.0 - 0.5);
            int v = base + (int)lround(texture * t);
            uint8_t g = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
            memset(&c->px[3 * (y * W + x)], g, 3);
        }
    c->img.data = c->px;
    c->img.capacity_bytes = sizeof c->px;
    c->img.width_px = W;
    c->img.height_px = H;
    c->img.stride_bytes = 3 * W;
    c->img.format = HX_PIXEL_BGR8;
    c->img.owner = HX_IMAGE_CALLER;
    c->img.timestamp_ns = 0;
    return c;
}

/* Pixel (i, j) covers [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5) (OpenCV's
 * convention); its value is the linear mix by the covered fraction. */
static void draw_ellipse(canvas *c, double cx, double cy, double a, double b, double ang,
                         const uint8_t bgr[3])
{
    const int n = 16;
    const double ca = cos(ang), sa = sin(ang), r = a > b ? a : b;
    for (int y = (int)floor(cy - r - 1); y <= (int)ceil(cy + r + 1); y++)
        for (int x = (int)floor(cx - r - 1); x <= (int)ceil(cx + r + 1); x++) {
            int in = 0;
            for (int sy = 0; sy < n; sy++)
                for (int sx = 0; sx < n; sx++) {
                    double dx = x - 0.5 + (sx + 0.5) / n - cx, dy = y - 0.5 + (sy + 0.5) / n - cy;
                    double u = ca * dx + sa * dy, v = -sa * dx + ca * dy;
                    in += (u * u) / (a * a) + (v * v) / (b * b) < 1.0;
                }
            if (in == 0)
                continue;
            double f = (double)in / (n * n);
            uint8_t *p = &c->px[3 * (y * W + x)];
            for (int k = 0; k < 3; k++)
                p[k] = (uint8_t)lround((1.0 - f) * p[k] + f * bgr[k]);
        }
}

static void add_noise(canvas *c, float sigma, uint64_t seed)
{
    hx_prng rng;
    hx_prng_seed(&rng, seed);
    for (size_t i = 0; i < sizeof c->px; i++) {
        long v = lround(c->px[i] + sigma * hx_prng_normal(&rng));
        c->px[i] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
    }
}

static hx_detector *make_detector(const hx_detect_config *cfg)
{
    hx_detector *d = NULL;
    assert_int_equal(hx_detector_create(cfg, &d), HX_OK);
    return d;
}

/* Four discs at random sub-pixel centres, radius 5..12 px, some squashed to
 * ellipses (a tilted disc); returns the worst centre error over `trials`. */
static double disc_trials(int trials, float noise, int texture, double *rms)
{
    hx_detect_config cfg = hx_detect_default_config();
    hx_detector *d = make_detector(&cfg);
    hx_prng rng;
    hx_prng_seed(&rng, 7);
    double worst = 0.0, sum2 = 0.0;
    int n = 0;
    for (int t = 0; t < trials; t++) {
        canvas *c = canvas_new(110, texture);
        double truth[HX_MARKER_COUNT][2];
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            double a = hx_prng_range(&rng, 5.0f, 12.0f);
            double b = a * hx_prng_range(&rng, 0.6f, 1.0f);
            truth[i][0] = 80.0 + 150.0 * i + hx_prng_range(&rng, -20.0f, 20.0f);
            truth[i][1] = 240.0 + hx_prng_range(&rng, -150.0f, 150.0f);
            draw_ellipse(c, truth[i][0], truth[i][1], a, b, hx_prng_range(&rng, 0.0f, 3.1f), colours[i]);
        }
        if (noise > 0.0f)
            add_noise(c, noise, 100u + (uint64_t)t);
        hx_detect_result r;
        assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            if (r.m[i].status != HX_DETECT_OK)
                fail_msg("trial %d %s: %s (%s)", t, hx_marker_name(i),
                         hx_detect_status_str(r.m[i].status), r.m[i].reason);
            double e = hypot(r.m[i].u_px - truth[i][0], r.m[i].v_px - truth[i][1]);
            worst = e > worst ? e : worst;
            sum2 += e * e;
            n++;
            assert_true(r.m[i].contrast > 100.0f);
            assert_true(r.m[i].circularity > 0.6f);
        }
    }
    hx_detector_destroy(d);
    *rms = sqrt(sum2 / n);
    return worst;
}

static void discs_clean(void **state)
{
    (void)state;
    double rms, worst = disc_trials(25, 0.0f, 0, &rms);
    printf("# discs, flat background, no noise: worst %.4f px, rms %.4f px\n", worst, rms);
    assert_true(worst <= 0.02);
}

static void discs_textured(void **state)
{
    (void)state;
    double rms, worst = disc_trials(25, 0.0f, 20, &rms);
    printf("# discs, textured background (+-20 DN), no noise: worst %.4f px, rms %.4f px\n", worst, rms);
    /* the weights ignore a grey texture (detect.h, step 5): as flat */
    assert_true(worst <= 0.02);
}

static void discs_noise(void **state)
{
    (void)state;
    double rms, worst = disc_trials(25, 4.0f, 20, &rms);
    printf("# discs, textured background, noise 4 DN: worst %.4f px, rms %.4f px\n", worst, rms);
    /* measured 0.04 worst, 0.017 rms over 100 markers: 2.5x margin */
    assert_true(worst <= 0.1);
}

static void area_is_soft_area(void **state)
{
    (void)state;
    hx_detect_config cfg = hx_detect_default_config();
    hx_detector *d = make_detector(&cfg);
    canvas *c = canvas_new(110, 0);
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        draw_ellipse(c, 100.3 + 140 * i, 200.6, 8.0, 8.0, 0.0, colours[i]);
    hx_detect_result r;
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        assert_int_equal(r.m[i].status, HX_DETECT_OK);
        /* pi r^2 = 201.06 px^2; 8-bit rounding of the rim costs < 1 % */
        hx_assert_near(r.m[i].area_px, 201.06, 2.0);
        assert_string_equal(r.m[i].reason, "");
    }
    hx_detector_destroy(d);
}

static void missing_duplicate_ambiguous(void **state)
{
    (void)state;
    hx_detect_config cfg = hx_detect_default_config();
    hx_detector *d = make_detector(&cfg);
    canvas *c = canvas_new(110, 15);
    draw_ellipse(c, 100.0, 100.0, 9.0, 9.0, 0.0, colours[HX_MARKER_BLUE]);
    draw_ellipse(c, 250.0, 100.0, 9.0, 9.0, 0.0, colours[HX_MARKER_RED]);
    draw_ellipse(c, 400.0, 300.0, 9.0, 9.0, 0.0, colours[HX_MARKER_RED]); /* second red */
    /* yellow: only a thin bar (axis ratio 0.1), no disc; green: nothing */
    for (int y = 200; y < 204; y++)
        for (int x = 300; x < 340; x++)
            memcpy(&c->px[3 * (y * W + x)], colours[HX_MARKER_YELLOW], 3);
    hx_detect_result r;
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    assert_int_equal(r.m[HX_MARKER_BLUE].status, HX_DETECT_OK);
    assert_int_equal(r.m[HX_MARKER_RED].status, HX_DETECT_DUPLICATE);
    assert_int_equal(r.m[HX_MARKER_RED].candidates, 2);
    assert_int_equal(r.m[HX_MARKER_YELLOW].status, HX_DETECT_MISSING);
    assert_int_equal(r.m[HX_MARKER_YELLOW].rejected, 1);
    assert_non_null(strstr(r.m[HX_MARKER_YELLOW].reason, "rejected"));
    assert_int_equal(r.m[HX_MARKER_GREEN].status, HX_DETECT_MISSING);
    assert_string_equal(r.m[HX_MARKER_GREEN].reason, "no pixel in its HSV range");
    printf("# red: %s\n# yellow: %s\n", r.m[HX_MARKER_RED].reason, r.m[HX_MARKER_YELLOW].reason);

    /* a grey image (a camera in grey mode), and a dark one: said so.  By
     * hand: grey 110 has saturation 0; BGR (0, 0, 12) saturation 255, value
     * 12, below every marker's v_min */
    char want[96];
    c = canvas_new(110, 15);
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    snprintf(want, sizeof want, "no pixel in its HSV range: image saturation at most 0 < s_min %d (grey?)",
             cfg.hsv[HX_MARKER_BLUE].s_min);
    assert_string_equal(r.m[HX_MARKER_BLUE].reason, want);
    for (int k = 0; k < W * H; k++) {
        c->px[3 * k] = c->px[3 * k + 1] = 0;
        c->px[3 * k + 2] = 12;
    }
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    assert_true(cfg.hsv[HX_MARKER_GREEN].v_min > 12);
    snprintf(want, sizeof want, "no pixel in its HSV range: image value at most 12 < v_min %d (dark?)",
             cfg.hsv[HX_MARKER_GREEN].v_min);
    assert_string_equal(r.m[HX_MARKER_GREEN].reason, want);
    hx_detector_destroy(d);

    /* Ranges that overlap: an orange disc (hue 9) is both red and yellow. */
    cfg.hsv[HX_MARKER_YELLOW].h_min = 8;
    d = make_detector(&cfg);
    c = canvas_new(110, 0);
    const uint8_t orange[3] = {30, 87, 220};
    draw_ellipse(c, 300.0, 240.0, 10.0, 10.0, 0.0, orange);
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    assert_int_equal(r.m[HX_MARKER_RED].status, HX_DETECT_AMBIGUOUS);
    assert_int_equal(r.m[HX_MARKER_YELLOW].status, HX_DETECT_AMBIGUOUS);
    assert_true(r.m[HX_MARKER_RED].u_px == 0.0f);
    hx_detector_destroy(d);
}

static void border_and_bad_image(void **state)
{
    (void)state;
    hx_detect_config cfg = hx_detect_default_config();
    hx_detector *d = make_detector(&cfg);
    canvas *c = canvas_new(110, 0);
    draw_ellipse(c, 3.0, 240.0, 9.0, 9.0, 0.0, colours[HX_MARKER_BLUE]); /* cut by the edge */
    hx_detect_result r;
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    assert_int_equal(r.m[HX_MARKER_BLUE].status, HX_DETECT_MISSING);
    assert_non_null(strstr(r.m[HX_MARKER_BLUE].reason, "border"));
    hx_image bad = c->img;
    bad.stride_bytes = 10;
    assert_int_equal(hx_detect(d, &bad, &r), HX_EINVAL);
    hx_detector_destroy(d);
    cfg.open_kernel_px = 4;
    assert_int_equal(hx_detector_create(&cfg, &d), HX_EINVAL);
}

static void thresholds_ini(void **state)
{
    (void)state;
    hx_detect_config cfg = hx_detect_default_config();
    char msg[160];
    const char good[] = "; thresholds\n[marker.blue]\nh_min = 95\nh_max = 125 ; inline\n"
                        "[detect]\nmin_area_px = 30\nkind = apriltag\n";
    assert_int_equal(hx_detect_config_load(&cfg, good, strlen(good), "thr.ini", msg, sizeof msg), HX_OK);
    assert_int_equal(cfg.hsv[HX_MARKER_BLUE].h_min, 95);
    assert_int_equal(cfg.hsv[HX_MARKER_BLUE].h_max, 125);
    hx_assert_near(cfg.min_area_px, 30.0, 0.0);
    assert_int_equal(cfg.kind, HX_DETECT_APRILTAG);

    const char range[] = "[marker.red]\ns_min = 100\n\nh_max = 200\n";
    assert_int_equal(hx_detect_config_load(&cfg, range, strlen(range), "thr.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "thr.ini:4: [marker.red] h_max = 200: expected a whole number "
                             "0..179 (OpenCV hue)");
    /* each key's range, with the key and the value refused */
    const char frange[] = "[detect]\nmin_circularity = 2\n";
    assert_int_equal(hx_detect_config_load(&cfg, frange, strlen(frange), "t.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "t.ini:2: [detect] min_circularity = 2: expected a number 0..1");
    const char irange[] = "[detect]\nthreads = 0\n";
    assert_int_equal(hx_detect_config_load(&cfg, irange, strlen(irange), "t.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "t.ini:2: [detect] threads = 0: expected a whole number 1..64");
    /* an editor's byte-order mark is no part of the first line */
    const char bom[] = "\xEF\xBB\xBF[detect]\nthreads = 2\n";
    assert_int_equal(hx_detect_config_load(&cfg, bom, strlen(bom), "t.ini", msg, sizeof msg), HX_OK);
    assert_int_equal(cfg.threads, 2);

    const char syntax[] = "[marker.green]\nh_min 40\n";
    assert_int_equal(hx_detect_config_load(&cfg, syntax, strlen(syntax), "t.ini", msg, sizeof msg),
                     HX_EPROTO);
    assert_string_equal(msg, "t.ini:2: expected 'key = value'");

    const char colour[] = "[marker.purple]\nh_min = 1\n";
    assert_int_equal(hx_detect_config_load(&cfg, colour, strlen(colour), "t.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_non_null(strstr(msg, "t.ini:2: [marker.purple] h_min = 1: unknown marker"));

    const char section[] = "[detect]\nthreads = 2\n[camera]\nx = 1\n";
    assert_int_equal(hx_detect_config_load(&cfg, section, strlen(section), "t.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_non_null(strstr(msg, "t.ini:4: [camera] x = 1: unknown section"));
}

/* One tag for two markers would go to one of them, the other "missing":
 * refused, with the line of the second, whatever the order of the keys. */
static void duplicate_tag_ids(void **state)
{
    (void)state;
    char msg[200];
    hx_detect_config cfg = hx_detect_default_config();
    const char two[] = "[marker.blue]\ntag_id = 7\n[marker.red]\n; the same\ntag_id = 7\n";
    assert_int_equal(hx_detect_config_load(&cfg, two, strlen(two), "d.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "d.ini:5: [marker.red] tag_id = 7 is [marker.blue]'s too: each "
                             "marker needs a tag of its own");
    cfg = hx_detect_default_config();
    const char dflt[] = "[detect]\nkind = apriltag\n[marker.green]\ntag_id = 0\n";
    assert_int_equal(hx_detect_config_load(&cfg, dflt, strlen(dflt), "d.ini", msg, sizeof msg),
                     HX_EINVAL);
    assert_string_equal(msg, "d.ini:4: [marker.green] tag_id = 0 is [marker.blue]'s too (its "
                             "default): each marker needs a tag of its own");
    /* blue and red swapped: equal only half way through */
    cfg = hx_detect_default_config();
    const char swap[] = "[marker.blue]\ntag_id = 1\n[marker.red]\ntag_id = 0\n";
    assert_int_equal(hx_detect_config_load(&cfg, swap, strlen(swap), "d.ini", msg, sizeof msg),
                     HX_OK);
    assert_int_equal(cfg.tag_id[HX_MARKER_BLUE], 1);
    assert_int_equal(cfg.tag_id[HX_MARKER_RED], 0);

    /* settings made in code: no line to name; the detector refuses them too,
     * coloured markers included */
    cfg = hx_detect_default_config();
    cfg.tag_id[HX_MARKER_YELLOW] = cfg.tag_id[HX_MARKER_BLUE];
    assert_int_equal(hx_detect_config_check(&cfg, "code", msg, sizeof msg), HX_EINVAL);
    assert_string_equal(msg, "code: [marker.blue] and [marker.yellow] have the same tag_id 0: "
                             "each marker needs a tag of its own");
    hx_detector *d = NULL;
    assert_int_equal(hx_detector_create(&cfg, &d), HX_EINVAL);
    cfg.kind = HX_DETECT_APRILTAG;
    assert_int_equal(hx_detector_create(&cfg, &d), HX_EINVAL);
    assert_null(d);
}

/* ------------------------------------------------------------- AprilTags */

/* The homography mapping (0,0) (1,0) (1,1) (0,1) ... : solve the 8x8 DLT
 * system for src -> dst by Gaussian elimination. */
static void homography(double src[4][2], double dst[4][2], double Hm[9])
{
    double A[8][9];
    for (int i = 0; i < 4; i++) {
        double x = src[i][0], y = src[i][1], u = dst[i][0], v = dst[i][1];
        double r1[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, u};
        double r2[9] = {0, 0, 0, x, y, 1, -v * x, -v * y, v};
        memcpy(A[2 * i], r1, sizeof r1);
        memcpy(A[2 * i + 1], r2, sizeof r2);
    }
    for (int k = 0; k < 8; k++) {
        int p = k;
        for (int i = k + 1; i < 8; i++)
            if (fabs(A[i][k]) > fabs(A[p][k]))
                p = i;
        for (int j = 0; j < 9; j++) {
            double t = A[k][j];
            A[k][j] = A[p][j];
            A[p][j] = t;
        }
        for (int i = 0; i < 8; i++) {
            if (i == k)
                continue;
            double f = A[i][k] / A[k][k];
            for (int j = 0; j < 9; j++)
                A[i][j] -= f * A[k][j];
        }
    }
    for (int i = 0; i < 8; i++)
        Hm[i] = A[i][8] / A[i][i];
    Hm[8] = 1.0;
}

static void apply_h(const double Hm[9], double x, double y, double *u, double *v)
{
    double w = Hm[6] * x + Hm[7] * y + Hm[8];
    *u = (Hm[0] * x + Hm[1] * y + Hm[2]) / w;
    *v = (Hm[3] * x + Hm[4] * y + Hm[5]) / w;
}

/* Warp tag `id` so that its black border's corners (tag cells 1 and 9 of
 * 10) land on `corners`; returns the image of the tag centre (5, 5). */
static void draw_tag(canvas *c, apriltag_family_t *tf, int id, double corners[4][2],
                     double centre[2])
{
    image_u8_t *tag = apriltag_to_image(tf, id);
    const int tw = tag->width;
    double src[4][2] = {{1, 1}, {tw - 1, 1}, {tw - 1, tw - 1}, {1, tw - 1}};
    double Hm[9], Hi[9];
    homography(src, corners, Hm);
    geom_inv3(Hm, Hi);
    apply_h(Hm, tw / 2.0, tw / 2.0, &centre[0], &centre[1]);
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (int k = 0; k < 4; k++) {
        double u, v;
        apply_h(Hm, (k == 1 || k == 2) ? tw : 0, k >= 2 ? tw : 0, &u, &v);
        lo[0] = fmin(lo[0], u), lo[1] = fmin(lo[1], v), hi[0] = fmax(hi[0], u), hi[1] = fmax(hi[1], v);
    }
    const int n = 8;
    for (int y = (int)floor(lo[1]) - 1; y <= (int)ceil(hi[1]) + 1; y++)
        for (int x = (int)floor(lo[0]) - 1; x <= (int)ceil(hi[0]) + 1; x++) {
            double acc = 0.0;
            int inside = 0;
            for (int sy = 0; sy < n; sy++)
                for (int sx = 0; sx < n; sx++) {
                    double tx, ty;
                    apply_h(Hi, x - 0.5 + (sx + 0.5) / n, y - 0.5 + (sy + 0.5) / n, &tx, &ty);
                    if (tx < 0 || ty < 0 || tx >= tw || ty >= tw)
                        continue;
                    inside++;
                    acc += tag->buf[(int)ty * tag->stride + (int)tx] / 255.0 * 230.0 + 15.0;
                }
            if (inside == 0)
                continue;
            uint8_t *p = &c->px[3 * (y * W + x)];
            double f = (double)inside / (n * n);
            for (int k = 0; k < 3; k++)
                p[k] = (uint8_t)lround((1.0 - f) * p[k] + acc / (n * n));
        }
    /* image_u8_destroy() is not exported by the Debian libapriltag: it frees both */
    free(tag->buf);
    free(tag);
}

static void tags(void **state)
{
    (void)state;
    apriltag_family_t *tf = tag36h11_create();
    hx_detect_config cfg = hx_detect_default_config();
    cfg.kind = HX_DETECT_APRILTAG;
    hx_detector *d = make_detector(&cfg);
    hx_prng rng;
    hx_prng_seed(&rng, 3);
    double worst = 0.0, sum2 = 0.0;
    int count = 0;
    for (int t = 0; t < 6; t++) {
        canvas *c = canvas_new(170, 10);
        double truth[HX_MARKER_COUNT][2];
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            /* a 40..60 px square, turned, with a perspective squeeze */
            double cx = 100.0 + 145.0 * i + hx_prng_range(&rng, -10.0f, 10.0f);
            double cy = 240.0 + hx_prng_range(&rng, -120.0f, 120.0f);
            double s = hx_prng_range(&rng, 20.0f, 30.0f), a = hx_prng_range(&rng, 0.0f, 6.28f);
            double squeeze = hx_prng_range(&rng, 0.8f, 1.0f);
            double k[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}, corners[4][2];
            for (int q = 0; q < 4; q++) {
                double x = k[q][0] * s * (k[q][1] < 0 ? squeeze : 1.0), y = k[q][1] * s;
                corners[q][0] = cx + cos(a) * x - sin(a) * y;
                corners[q][1] = cy + sin(a) * x + cos(a) * y;
            }
            draw_tag(c, tf, i, corners, truth[i]);
        }
        if (t % 2 == 1)
            add_noise(c, 3.0f, 50u + (uint64_t)t);
        hx_detect_result r;
        assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            if (r.m[i].status != HX_DETECT_OK)
                fail_msg("trial %d tag %d: %s (%s)", t, i, hx_detect_status_str(r.m[i].status), r.m[i].reason);
            double e = hypot(r.m[i].u_px - truth[i][0], r.m[i].v_px - truth[i][1]);
            if (getenv("HX_VERBOSE"))
                printf("#  tag %d: du %+.3f dv %+.3f\n", i, r.m[i].u_px - truth[i][0], r.m[i].v_px - truth[i][1]);
            worst = e > worst ? e : worst;
            sum2 += e * e;
            count++;
        }
    }
    printf("# tags: worst centre error %.4f px, rms %.4f px\n", worst, sqrt(sum2 / count));
    assert_true(worst <= 0.15);

    /* duplicate ID 1, ID 3 missing */
    canvas *c = canvas_new(170, 0);
    double ctr[2];
    double q0[4][2] = {{60, 60}, {110, 60}, {110, 110}, {60, 110}};
    double q1[4][2] = {{200, 60}, {250, 60}, {250, 110}, {200, 110}};
    double q2[4][2] = {{340, 60}, {390, 60}, {390, 110}, {340, 110}};
    double q3[4][2] = {{200, 300}, {250, 300}, {250, 350}, {200, 350}};
    draw_tag(c, tf, 0, q0, ctr);
    draw_tag(c, tf, 1, q1, ctr);
    draw_tag(c, tf, 2, q2, ctr);
    draw_tag(c, tf, 1, q3, ctr);
    hx_detect_result r;
    assert_int_equal(hx_detect(d, &c->img, &r), HX_OK);
    assert_int_equal(r.m[0].status, HX_DETECT_OK);
    assert_int_equal(r.m[1].status, HX_DETECT_DUPLICATE);
    assert_int_equal(r.m[1].candidates, 2);
    assert_int_equal(r.m[2].status, HX_DETECT_OK);
    assert_int_equal(r.m[3].status, HX_DETECT_MISSING);
    assert_string_equal(r.m[3].reason, "no tag36h11 tag with ID 3");
    /* the 50 px square: centre (85, 85), area 2500 px^2 */
    hx_assert_near(r.m[0].u_px, 85.0, 0.1);
    hx_assert_near(r.m[0].v_px, 85.0, 0.1);
    hx_assert_near(r.m[0].area_px, 2500.0, 25.0);

    /* images too small to hold a tag (libapriltag reads out of bounds on
     * one 2 px high, ASan sees it): every tag missing, the size named */
    static uint8_t px[640 * 7 * 3];
    static const uint32_t sizes[][2] = {{640, 1}, {1, 2}, {2, 2}, {1, 1}, {7, 640 / 7}, {640, 7}};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        hx_image small = hx_image_caller_bgr8(px, sizes[k][0], sizes[k][1]);
        assert_int_equal(hx_detect(d, &small, &r), HX_OK);
        char want[120];
        snprintf(want, sizeof want, "the image (%u x %u px) is smaller than a tag can be (8 px a side)",
                 (unsigned)sizes[k][0], (unsigned)sizes[k][1]);
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            assert_int_equal(r.m[i].status, HX_DETECT_MISSING);
            assert_string_equal(r.m[i].reason, want);
        }
    }
    hx_image smallest = hx_image_caller_bgr8(px, 8, 8); /* goes to libapriltag */
    assert_int_equal(hx_detect(d, &smallest, &r), HX_OK);
    assert_string_equal(r.m[0].reason, "no tag36h11 tag with ID 0");
    hx_detector_destroy(d);
    tag36h11_destroy(tf);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(discs_clean),
    cmocka_unit_test(discs_textured),
    cmocka_unit_test(discs_noise),
    cmocka_unit_test(area_is_soft_area),
    cmocka_unit_test(missing_duplicate_ambiguous),
    cmocka_unit_test(border_and_bad_image),
    cmocka_unit_test(thresholds_ini),
    cmocka_unit_test(duplicate_tag_ids),
    cmocka_unit_test(tags),
};

HX_TEST_MAIN("vision_detect", tests)
