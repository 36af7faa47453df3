/*
 * Stereo calibration (calib.h): which pairs are used, the checks on the
 * result, the epipolar error, the rig for lib/stereo, the atomic save, and
 * the camera->robot fit.  The OpenCV calls are in calib_cv.cpp.
 */
#include "calib.h"
#include "calib_cv.h"

#include "hexavis/linalg.h"
#include "hexavis/status.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void say(char *err, size_t err_size, const char *fmt, ...)
{
    if (err == NULL || err_size == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, err_size, fmt, ap);
    va_end(ap);
}

static void note(const hx_vision_calib_config *cfg, const char *fmt, ...)
{
    if (cfg->note == NULL)
        return;
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    cfg->note(cfg->note_ctx, line);
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s != NULL ? s + 1 : path;
}

/*
 * findChessboardCorners may start a non-square board at either end, i.e.
 * the two cameras' lists may be 180 degrees apart.  For cameras side by
 * side, looking the same way, the first-to-last corner direction agrees in
 * both images when the order does.
 */
static int same_way_round(const float *l, const float *r, size_t per)
{
    const double dl[2] = {l[2 * per - 2] - l[0], l[2 * per - 1] - l[1]};
    const double dr[2] = {r[2 * per - 2] - r[0], r[2 * per - 1] - r[1]};
    return dl[0] * dr[0] + dl[1] * dr[1] > 0.0;
}

static void reverse_corners(float *c, size_t per)
{
    for (size_t i = 0, j = per - 1; i < j; i++, j--)
        for (int k = 0; k < 2; k++) {
            float t = c[2 * i + (size_t)k];
            c[2 * i + (size_t)k] = c[2 * j + (size_t)k];
            c[2 * j + (size_t)k] = t;
        }
}

hx_vision_calib_config hx_vision_calib_default_config(void)
{
    hx_vision_calib_config c;
    memset(&c, 0, sizeof c);
    c.board_cols = 9;
    c.board_rows = 6;
    c.square_mm = 0.0;
    c.alpha = 0.0;
    c.fix_k3 = 1;
    c.fix_intrinsic = 0;
    c.max_rms_px = 1.0;
    c.max_epipolar_px = 1.0;
    return c;
}

/*
 * Each image once, by device and inode, so that two names of one file
 * (a/./b.jpg and a/b.jpg, a link) are one: the same view twice weighs the
 * fit towards it and counts towards HX_VISION_MIN_PAIRS as if it were
 * another (three copies of one pair fit a baseline three times too long),
 * and one camera's image given as the other's is a pairing error.  Every
 * name is stat()ed first, so a missing image is named before minutes of
 * corner detection.
 */
static int check_images(const char *const *left, const char *const *right, size_t n,
                        char *err, size_t err_size)
{
    struct stat *st = malloc((2 * n + 1) * sizeof *st);
    if (st == NULL) {
        say(err, err_size, "calibrate: out of memory");
        return HX_ENOSPC;
    }
    static const char *const side[2] = {"left", "right"};
    int rc = HX_OK;
    for (size_t i = 0; i < 2 * n && rc == HX_OK; i++) {
        const char *name = i < n ? left[i] : right[i - n];
        if (stat(name, &st[i]) != 0) {
            say(err, err_size, "%s: cannot read: %s", name, strerror(errno));
            rc = HX_CALIB_EIO;
        }
        for (size_t j = 0; j < i && rc == HX_OK; j++)
            if (st[j].st_dev == st[i].st_dev && st[j].st_ino == st[i].st_ino) {
                say(err, err_size,
                    "%s: listed twice, as the %s image of pair %zu (%s) and the %s image of "
                    "pair %zu: each view may be used once",
                    name, side[j >= n], j % n + 1, j < n ? left[j] : right[j - n],
                    side[i >= n], i % n + 1);
                rc = HX_EINVAL;
            }
    }
    free(st);
    return rc;
}

/*
 * Whether each camera matrix is one of a camera that sees its image: focal
 * lengths positive and finite, the principal point inside the image.  Views
 * paired wrongly can be fitted with one that is not (cx 934 px in a 640 px
 * image), and a file holding one fails every frame later with no word of
 * why.  The message starts with where ("FILE: key ", or "calibration
 * refused: ").  0, or -1 with the message.
 */
static int check_cameras(const hx_vision_calib *c, const char *where, char *err,
                         size_t err_size)
{
    const int size[2] = {c->image_width, c->image_height};
    for (int s = 0; s < 2; s++)
        for (int a = 0; a < 2; a++) { /* x: fx K[0][0], cx K[0][2]; y: fy K[1][1], cy K[1][2] */
            const double f = c->K[s][4 * a], p = c->K[s][3 * a + 2];
            if (!(f >= 1.0) || !isfinite(f)) {
                say(err, err_size,
                    "%s'K%d' entry [%d][%d] (f%c) is %g px, not a focal length (at least 1 px)",
                    where, s + 1, a, a, "xy"[a], f);
                return -1;
            }
            if (!(p >= 0.0 && p <= size[a])) {
                say(err, err_size, "%s'K%d' entry [%d][2] (c%c) is %g px, outside the %dx%d image",
                    where, s + 1, a, "xy"[a], p, c->image_width, c->image_height);
                return -1;
            }
        }
    return 0;
}

/*
 * Whether the rectification is one: R1 and R2 rotations (R Rᵀ = I to 1e-6,
 * det +1), P1 and P2 projections with the last row [0 0 1 0] and a focal
 * length of at least 1 px.  A file edited by hand, or written by another
 * tool, that breaks one makes every frame's coordinates NaN or infinite,
 * reported then as a wrong match.  0, or -1 with the message.
 */
static int check_rectification(const hx_vision_calib *c, const char *where, char *err,
                               size_t err_size)
{
    for (int s = 0; s < 2; s++) {
        const double *r = c->Rr[s], *p = c->P[s];
        double worst = 0.0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double dot = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] +
                             r[3 * i + 2] * r[3 * j + 2];
                worst = fmax(worst, fabs(dot - (i == j ? 1.0 : 0.0)));
            }
        double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
        if (!(worst <= 1e-6) || !(det > 0.0)) {
            say(err, err_size, "%s'R%d' is not a rotation (R R^T differs from I by %g, det %g)",
                where, s + 1, worst, det);
            return -1;
        }
        if (!(p[8] == 0.0 && p[9] == 0.0 && p[10] == 1.0 && p[11] == 0.0)) {
            say(err, err_size, "%s'P%d' row [2] is [%g %g %g %g], not a projection's [0 0 1 0]",
                where, s + 1, p[8], p[9], p[10], p[11]);
            return -1;
        }
        if (!(p[0] >= 1.0 && p[5] >= 1.0)) {
            say(err, err_size, "%s'P%d' focal lengths are %g and %g px, not at least 1 px", where,
                s + 1, p[0], p[5]);
            return -1;
        }
    }
    return 0;
}

/* HX_OK when v is within bound, else HX_CALIB_EREFUSED with the message. */
static int within(const char *what, double v, double bound, const char *option, const char *hint,
                  char *err, size_t err_size)
{
    if (v <= bound)
        return HX_OK;
    say(err, err_size, "calibration refused: %s %.4g px is above its bound of %g px (%s): %s",
        what, v, bound, option, hint);
    return HX_CALIB_EREFUSED;
}

double hx_vision_epipolar_error(const double F[9], const double *left_px,
                                const double *right_px, size_t n)
{
    if (F == NULL || left_px == NULL || right_px == NULL || n == 0)
        return NAN;
    double sum = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double xl[3] = {left_px[2 * i], left_px[2 * i + 1], 1.0};
        const double xr[3] = {right_px[2 * i], right_px[2 * i + 1], 1.0};
        double lr[3], ll[3]; /* lr = F xl (line in the right image), ll = Fᵀ xr */
        for (int r = 0; r < 3; r++) {
            lr[r] = F[3 * r] * xl[0] + F[3 * r + 1] * xl[1] + F[3 * r + 2] * xl[2];
            ll[r] = F[r] * xr[0] + F[3 + r] * xr[1] + F[6 + r] * xr[2];
        }
        const double nr = hypot(lr[0], lr[1]), nl = hypot(ll[0], ll[1]);
        if (!(nr > 0.0) || !(nl > 0.0))
            return NAN;
        const double dr = fabs(xr[0] * lr[0] + xr[1] * lr[1] + lr[2]) / nr;
        const double dl = fabs(xl[0] * ll[0] + xl[1] * ll[1] + ll[2]) / nl;
        sum += 0.5 * (dr + dl);
    }
    return sum / (double)n;
}

static int check_points(const hx_vision_calib *calib, hx_vision_side side, const float *in_px,
                        size_t n, const float *out_px)
{
    if (calib == NULL || (n > 0 && (in_px == NULL || out_px == NULL)) ||
        (side != HX_VISION_LEFT && side != HX_VISION_RIGHT))
        return HX_EINVAL;
    for (size_t i = 0; i < 2 * n; i++)
        if (!isfinite(in_px[i]))
            return HX_ENONFINITE;
    return HX_OK;
}

int hx_vision_undistort_points(const hx_vision_calib *calib, hx_vision_side side,
                               const float *in_px, size_t n, float *out_px)
{
    int rc = check_points(calib, side, in_px, n, out_px);
    if (rc != HX_OK)
        return rc;
    return hx_calib_cv_undistort(calib->K[side], calib->D[side], calib->n_dist[side], NULL,
                                 NULL, in_px, n, out_px);
}

int hx_vision_rectify_points(const hx_vision_calib *calib, hx_vision_side side,
                             const float *in_px, size_t n, float *out_px)
{
    int rc = check_points(calib, side, in_px, n, out_px);
    if (rc != HX_OK)
        return rc;
    return hx_calib_cv_undistort(calib->K[side], calib->D[side], calib->n_dist[side],
                                 calib->Rr[side], calib->P[side], in_px, n, out_px);
}

int hx_vision_calib_rig(const hx_vision_calib *calib, hx_stereo_rig *rig)
{
    if (calib == NULL || rig == NULL)
        return HX_EINVAL;
    const double *P1 = calib->P[0], *P2 = calib->P[1];
    /* A horizontal rectified rig: same f, same row centre, the right camera
     * displaced along x only (P2[0][3] = -fx * baseline, P2[1][3] = 0). */
    if (!(P2[0] != 0.0))
        return HX_EDEGENERATE;
    hx_stereo_rig r;
    r.fx_px = (float)P1[0];
    r.fy_px = (float)P1[5];
    r.cx_px = (float)P1[2];
    r.cy_px = (float)P1[6];
    r.cx_right_px = (float)P2[2];
    r.baseline_mm = (float)(-P2[3] / P2[0]);
    if (fabs(P2[7]) > 1e-6 * fabs(P2[3]) || fabs(P1[5] - P2[5]) > 1e-9 * fabs(P1[5]) ||
        fabs(P1[6] - P2[6]) > 1e-6)
        return HX_EDEGENERATE; /* vertical rig, or rows that do not line up */
    int rc = hx_stereo_check_rig(&r);
    if (rc != HX_OK)
        return rc;
    *rig = r;
    return HX_OK;
}

int hx_vision_calibrate_stereo(const hx_vision_calib_config *cfg,
                               const char *const *left, const char *const *right,
                               size_t n, hx_vision_calib *out, unsigned char *used,
                               char *err, size_t err_size)
{
    if (cfg == NULL || left == NULL || right == NULL || out == NULL) {
        say(err, err_size, "calibrate: bad arguments");
        return HX_EINVAL;
    }
    if (cfg->board_cols < 2 || cfg->board_rows < 2 || cfg->board_cols == cfg->board_rows ||
        !(cfg->square_mm == 0.0 || (cfg->square_mm >= HX_VISION_SQUARE_MM_MIN &&
                                    cfg->square_mm <= HX_VISION_SQUARE_MM_MAX)) ||
        !(cfg->alpha == -1.0 || (cfg->alpha >= 0.0 && cfg->alpha <= 1.0)) ||
        !(cfg->max_rms_px > 0.0) || !(cfg->max_epipolar_px > 0.0)) {
        /* A square board (cols == rows) has no unique corner order, so the
         * views of the two cameras could be matched rotated by 90 degrees. */
        say(err, err_size,
            "calibrate: bad settings (board %dx%d must be at least 2x2 and not square, "
            "square size %g must be %g to %g mm or 0 if unknown, alpha %g must be -1 or in "
            "[0, 1], the bounds %g and %g px must be > 0)",
            cfg->board_cols, cfg->board_rows, cfg->square_mm, HX_VISION_SQUARE_MM_MIN,
            HX_VISION_SQUARE_MM_MAX, cfg->alpha, cfg->max_rms_px, cfg->max_epipolar_px);
        return HX_EINVAL;
    }
    int rc = check_images(left, right, n, err, err_size);
    if (rc != HX_OK)
        return rc;
    const size_t per = (size_t)cfg->board_cols * (size_t)cfg->board_rows;
    float *cl = malloc((n + 1) * per * 2 * sizeof *cl);
    float *cr = malloc((n + 1) * per * 2 * sizeof *cr);
    if (cl == NULL || cr == NULL) {
        free(cl);
        free(cr);
        say(err, err_size, "calibrate: out of memory");
        return HX_ENOSPC;
    }
    int w0 = 0, h0 = 0;
    size_t k = 0;
    for (size_t i = 0; i < n && rc == HX_OK; i++) {
        const char *name[2] = {left[i], right[i]};
        float *dst[2] = {cl + k * per * 2, cr + k * per * 2};
        int found[2];
        for (int s = 0; s < 2; s++) {
            int w = 0, h = 0;
            char msg[1024];
            found[s] = hx_vision_find_board(name[s], cfg->board_cols, cfg->board_rows, dst[s],
                                            &w, &h, msg, sizeof msg);
            if (found[s] != HX_OK && found[s] != HX_CALIB_ENOBOARD) {
                say(err, err_size, "%s", msg);
                rc = found[s];
                break;
            }
            if (w0 == 0) {
                w0 = w;
                h0 = h;
            } else if (w != w0 || h != h0) {
                say(err, err_size, "%s: image is %dx%d, the first one was %dx%d", name[s], w,
                    h, w0, h0);
                rc = HX_CALIB_ESIZE;
                break;
            }
        }
        if (rc != HX_OK)
            break;
        const int ok = found[0] == HX_OK && found[1] == HX_OK;
        if (ok && same_way_round(dst[0], dst[1], per) == 0) {
            reverse_corners(dst[1], per);
            note(cfg, "%s: corners found in the opposite order to %s's, reversed",
                 base_name(name[1]), base_name(name[0]));
        }
        if (used != NULL)
            used[i] = (unsigned char)ok;
        if (ok) {
            k++;
            note(cfg, "%s + %s: board found", base_name(name[0]), base_name(name[1]));
        } else {
            note(cfg, "%s + %s: no %dx%d board in %s%s%s, pair skipped", base_name(name[0]),
                 base_name(name[1]), cfg->board_cols, cfg->board_rows,
                 found[0] != HX_OK ? base_name(name[0]) : "",
                 found[0] != HX_OK && found[1] != HX_OK ? " and " : "",
                 found[1] != HX_OK ? base_name(name[1]) : "");
        }
    }
    if (rc == HX_OK && k < HX_VISION_MIN_PAIRS) {
        say(err, err_size,
            "only %zu of %zu pairs show a %dx%d board in both images, at least %d needed "
            "(is --board right? it counts inner corners)",
            k, n, cfg->board_cols, cfg->board_rows, HX_VISION_MIN_PAIRS);
        rc = HX_CALIB_ENOBOARD;
    }
    if (rc == HX_OK) {
        memset(out, 0, sizeof *out);
        /* a square of unknown size is the unit of length */
        hx_vision_calib_config board = *cfg;
        if (cfg->square_mm == 0.0)
            board.square_mm = 1.0;
        out->length_unit = cfg->square_mm > 0.0 ? HX_VISION_LENGTH_MM : HX_VISION_LENGTH_SQUARES;
        rc = hx_calib_cv_calibrate(&board, cl, cr, k, w0, h0, out, err, err_size);
    }
    /* What views paired wrongly or the wrong board size give, before the
     * epipolar error, which needs a usable lens model to undistort with. */
    if (rc == HX_OK)
        rc = within("the RMS reprojection error", out->rms_px, cfg->max_rms_px, "--max-rms-px",
                    "are the left and right images paired view by view, and is --board right?",
                    err, err_size);
    if (rc == HX_OK && check_cameras(out, "calibration refused: ", err, err_size) != 0)
        rc = HX_CALIB_EREFUSED;
    if (rc == HX_OK) {
        /* The epipolar error on the lens-corrected corners, from F alone. */
        const size_t m = k * per;
        double *ul = calloc(m * 2 + 1, sizeof *ul), *ur = calloc(m * 2 + 1, sizeof *ur);
        if (ul == NULL || ur == NULL) {
            say(err, err_size, "calibrate: out of memory");
            rc = HX_ENOSPC;
        } else {
            rc = hx_vision_undistort_points(out, HX_VISION_LEFT, cl, m, cl);
            if (rc == HX_OK)
                rc = hx_vision_undistort_points(out, HX_VISION_RIGHT, cr, m, cr);
            for (size_t i = 0; i < 2 * m; i++) {
                ul[i] = cl[i];
                ur[i] = cr[i];
            }
            out->epipolar_px = hx_vision_epipolar_error(out->F, ul, ur, m);
            if (rc == HX_OK)
                rc = within("the mean epipolar error", out->epipolar_px, cfg->max_epipolar_px,
                            "--max-epipolar-px",
                            "are the left and right images paired view by view?", err,
                            err_size);
            else
                say(err, err_size, "calibrate: undistorting the corners failed");
            if (rc == HX_OK) {
                rc = hx_vision_calib_rig(out, &out->rig);
                if (rc != HX_OK)
                    say(err, err_size,
                        "calibration gives no horizontal rectified rig (%s): are left "
                        "and right swapped, or the cameras one above the other?",
                        hx_status_str(rc));
            }
        }
        free(ul);
        free(ur);
    }
    free(cl);
    free(cr);
    return rc;
}

int hx_vision_calib_write(hx_host_out *o, const hx_vision_calib *calib, char *err,
                          size_t err_size)
{
    if (o == NULL || calib == NULL) {
        say(err, err_size, "write: bad arguments");
        return HX_EINVAL;
    }
    char *text;
    int rc = hx_calib_cv_yaml(calib, &text, err, err_size);
    if (rc != HX_OK)
        return rc;
    hx_host_out_printf(o, "%s", text);
    free(text);
    return HX_OK;
}

int hx_vision_calib_save(const char *path, const hx_vision_calib *calib, char *err,
                         size_t err_size)
{
    if (path == NULL || calib == NULL || path[0] == '\0') {
        say(err, err_size, "save: bad arguments");
        return HX_EINVAL;
    }
    /* Written beside path and renamed over it when whole (a device such as
     * /dev/null is written in place). */
    hx_host_out o;
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    if (hx_host_out_open(&o, path, NULL, msg, sizeof msg) != 0) {
        say(err, err_size, "%s: not written: %s", path, msg);
        return HX_CALIB_EIO;
    }
    int rc = hx_vision_calib_write(&o, calib, msg, sizeof msg);
    if (rc == HX_OK && hx_host_out_commit(&o, msg, sizeof msg) != 0)
        rc = HX_CALIB_EIO;
    if (rc != HX_OK) {
        hx_host_out_discard(&o);
        say(err, err_size, "%s: not written: %s", path, msg);
    }
    return rc;
}

int hx_vision_calib_load(const char *path, hx_vision_calib *out, char *err, size_t err_size)
{
    if (path == NULL || out == NULL) {
        say(err, err_size, "load: bad arguments");
        return HX_EINVAL;
    }
    hx_vision_calib c;
    memset(&c, 0, sizeof c);
    bool unit_given = false;
    int rc = hx_calib_cv_read(path, &c, &unit_given, err, err_size);
    if (rc != HX_OK)
        return rc;
    /* Before length_unit, hx-calib's help said "--square-mm 1 if unknown". */
    if (!unit_given)
        c.length_unit = c.square_mm == 1.0 ? HX_VISION_LENGTH_SQUARES : HX_VISION_LENGTH_MM;
    char where[HX_HOST_OUT_PATH_MAX + 16];
    snprintf(where, sizeof where, "%s: key ", path);
    if (check_cameras(&c, where, err, err_size) != 0 ||
        check_rectification(&c, where, err, err_size) != 0)
        return HX_CALIB_EVALUE;
    rc = hx_vision_calib_rig(&c, &c.rig);
    if (rc != HX_OK) {
        say(err, err_size,
            "%s: P1/P2 are not a horizontal rectified rig with a positive baseline "
            "(P2[0][3] = -fx * baseline, P2[1][3] = 0, same fy and cy): %s",
            path, hx_status_str(rc));
        return HX_EDEGENERATE;
    }
    *out = c;
    return HX_OK;
}

int hx_vision_calib_load_mm(const char *path, hx_vision_calib *out, char *err, size_t err_size)
{
    hx_vision_calib c;
    int rc = hx_vision_calib_load(path, &c, err, err_size);
    if (rc != HX_OK)
        return rc;
    if (c.length_unit != HX_VISION_LENGTH_MM) {
        say(err, err_size,
            "%s: lengths are in board squares, not mm: calibrate again with hx-calib "
            "--square-mm S (the square's side, mm)",
            path);
        return HX_CALIB_EUNIT;
    }
    *out = c;
    return HX_OK;
}

int hx_vision_robot_from_cam(const hx_vec3 *robot_mm, const hx_vec3 *cam_mm,
                             const float *weight, size_t n, hx_xform *out, float *rms_mm)
{
    if (robot_mm == NULL || cam_mm == NULL || out == NULL)
        return HX_EINVAL;
    hx_xform T;
    int rc = hx_linalg_rigid_fit(cam_mm, robot_mm, weight, n, &T);
    if (rc != HX_OK)
        return rc;
    if (rms_mm != NULL) {
        double sum = 0.0, wsum = 0.0;
        for (size_t i = 0; i < n; i++) {
            const double w = weight != NULL ? (double)weight[i] : 1.0;
            const hx_vec3 d = hx_vec3_sub(robot_mm[i], hx_xform_apply(&T, cam_mm[i]));
            sum += w * (double)hx_vec3_dot(d, d);
            wsum += w;
        }
        *rms_mm = (float)sqrt(sum / wsum);
    }
    *out = T;
    return HX_OK;
}

int hx_vision_robot_from_cam_poses(const hx_pose *poses_robot,
                                   const hx_marker_set *markers_cam, size_t n,
                                   const hx_marker_layout *layout, hx_xform *out,
                                   float *rms_mm)
{
    if (poses_robot == NULL || markers_cam == NULL || layout == NULL || out == NULL)
        return HX_EINVAL;
    const size_t m = n * HX_MARKER_COUNT;
    hx_vec3 *rob = malloc((m + 1) * sizeof *rob), *cam = malloc((m + 1) * sizeof *cam);
    if (rob == NULL || cam == NULL) {
        free(rob);
        free(cam);
        return HX_ENOSPC;
    }
    for (size_t i = 0; i < n; i++) {
        const hx_pose *p = &poses_robot[i];
        const hx_mat3 R = hx_rot_from_zyx(p->alpha_rad, p->beta_rad, p->gamma_rad);
        const hx_vec3 pos = hx_vec3_make(p->x_mm, p->y_mm, p->z_mm);
        for (size_t j = 0; j < HX_MARKER_COUNT; j++) {
            rob[i * HX_MARKER_COUNT + j] =
                hx_vec3_add(hx_mat3_mul_vec(&R, layout->p_plate_mm[j]), pos);
            cam[i * HX_MARKER_COUNT + j] = markers_cam[i].p_mm[j];
        }
    }
    int rc = hx_vision_robot_from_cam(rob, cam, NULL, m, out, rms_mm);
    free(rob);
    free(cam);
    return rc;
}
