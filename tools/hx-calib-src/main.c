/*
 * hx-calib: stereo calibration of the camera pair from checkerboard image
 * pairs, and the camera->robot transform from points known in both frames.
 * See usage() for the command line; the work is in apps/vision/calib.h.
 */
#include "calib.h"

#include "hexavis/drivers/host_args.h"
#include "hexavis/drivers/host_out.h"
#include "hexavis/linalg.h"
#include "hexavis/pose.h"
#include "hexavis/status.h"

#include <ctype.h>
#include <errno.h>
#include <glob.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RAD_TO_DEG 57.29577951308232

static void usage(FILE *f)
{
    fputs(
        "usage: hx-calib [stereo] --board CxR (--square-mm S | --squares) --out calib.yaml\n"
        "                (--left 'GLOB' --right 'GLOB' | --list FILE)\n"
        "                [--alpha A] [--free-k3] [--fix-intrinsic] [--max-rms-px E]\n"
        "                [--max-epipolar-px E] [--quiet]\n"
        "       hx-calib robot --pairs points.csv [--out robot.yaml]\n"
        "       hx-calib show calib.yaml\n"
        "       hx-calib -h | --help\n"
        "\n"
        "stereo: calibrate the camera pair from checkerboard image pairs.\n"
        "  --board CxR      inner corners per row x per column (OpenCV's sample: 9x6)\n"
        "  --square-mm S    side of one square, 0.01 to 10000 mm: lengths in mm\n"
        "  --squares        the square size is not known: lengths in board squares\n"
        "                   (length_unit: squares), for checking a rig only: hx-pose\n"
        "                   and hexa-ctl measure in mm and refuse such a file\n"
        "  --left, --right  shell patterns of the left and right images, quoted; both\n"
        "                   sorted by name and paired in that order\n"
        "  --list FILE      the pairs from a file: an OpenCV image list (.xml, .yaml,\n"
        "                   .yml, .json; key 'imagelist', left and right alternating,\n"
        "                   as stereo_calib.xml), or text with 'LEFT RIGHT' per line\n"
        "                   (# comments, at most 8190 characters a line); relative\n"
        "                   names are taken from FILE's folder\n"
        "  --alpha A        stereoRectify's free scaling: 0 (default) crops to valid\n"
        "                   pixels, 1 keeps every source pixel, -1 OpenCV's choice\n"
        "  --free-k3        estimate k3 as well (default: fixed at 0)\n"
        "  --fix-intrinsic  keep each camera's own calibration in stereoCalibrate\n"
        "                   (default: refine it jointly, CALIB_USE_INTRINSIC_GUESS)\n"
        "  --max-rms-px E   refuse a calibration whose RMS reprojection error is above\n"
        "                   E px (default 1; good corners give about 0.2, images paired\n"
        "                   wrongly or a wrong --board several px or more)\n"
        "  --max-epipolar-px E  the same for the mean epipolar error (default 1 px;\n"
        "                   about 0.1 px on good pairs)\n"
        "  --out FILE       OpenCV FileStorage YAML: image_width image_height\n"
        "                   square_mm length_unit K1 D1 K2 D2 R T E F R1 R2 P1 P2 Q\n"
        "                   rms_px epipolar_px; checked before any image is read (its\n"
        "                   folder must exist and take a new file), written to a\n"
        "                   temporary file, then renamed, once the results are\n"
        "                   printed.  A file without length_unit (older hx-calib,\n"
        "                   whose '--square-mm 1' meant an unknown size) is read as\n"
        "                   in squares if its square_mm is 1, else as in mm\n"
        "  Pairs where either image shows no board are named and skipped; fewer\n"
        "  than 3 usable pairs is an error, and so is an image listed twice (the same\n"
        "  file under any name, as a left or a right image).  Prints the RMS\n"
        "  reprojection error and the mean distance of corners to their epipolar\n"
        "  lines, px.  A calibration whose errors are above their bounds, or with a\n"
        "  focal length that is not positive or a principal point outside the image,\n"
        "  is refused (exit 1, --out not written, an old one kept).\n"
        "\n"
        "robot: the camera->robot transform, p_robot = R p_cam + t, by a rigid fit.\n"
        "  --pairs FILE     CSV, one point per line: rx,ry,rz,cx,cy,cz in mm (robot\n"
        "                   frame, then camera frame), decimal numbers (no 0x, inf,\n"
        "                   nan or +) within +-1e6 mm, lines of at most 1022\n"
        "                   characters; # comments\n"
        "                   are allowed, and a header as the first line if it does not\n"
        "                   start with a number (a line that does and is not six\n"
        "                   numbers is an error, named with its line); at least 3\n"
        "                   non-collinear points\n"
        "  --out FILE       also write R, t_mm and rms_mm as FileStorage YAML\n"
        "\n"
        "show: load a calibration file and print the rectified rig lib/stereo uses.\n"
        "\n"
        "Exit status: 0 on success, 1 on an error (the message names its cause; a\n"
        "result that cannot be written to standard output is one), 2 on a\n"
        "command-line error.\n",
        f);
}

/* --board CxR, each a count of plain digits ("+9", " 9", "9 " are not):
 * 0, or -1. */
static int parse_board(const char *s, int *cols, int *rows)
{
    const size_t a = strspn(s, "0123456789");
    if (a == 0 || a > 4 || (s[a] != 'x' && s[a] != 'X'))
        return -1;
    const size_t b = strspn(s + a + 1, "0123456789");
    if (b == 0 || b > 4 || s[a + 1 + b] != '\0')
        return -1;
    *cols = atoi(s);
    *rows = atoi(s + a + 1);
    return 0;
}

/* --out FILE, before any work: "" is a usage error (2); a FILE that cannot
 * be written (no such folder, a folder) is found now rather than after the
 * calibration (1); 0 when it can. */
static int check_out(const char *out)
{
    if (out[0] == '\0') {
        fprintf(stderr, "hx-calib: --out '': expected a file name\n");
        return 2;
    }
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    if (hx_host_out_probe(out, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-calib: --out %s\n", msg);
        return 1;
    }
    return 0;
}

static void print_note(void *ctx, const char *line)
{
    (void)ctx;
    printf("%s\n", line);
}

/* Names from a list, with relative ones joined to dir. */
static char *join(const char *dir, const char *name)
{
    size_t len = strlen(dir) + strlen(name) + 2;
    char *s = malloc(len);
    if (s == NULL)
        return NULL;
    if (name[0] == '/' || dir[0] == '\0')
        snprintf(s, len, "%s", name);
    else
        snprintf(s, len, "%s/%s", dir, name);
    return s;
}

typedef struct pair_list {
    char **left, **right;
    size_t n, cap;
} pair_list;

static int add_pair(pair_list *p, char *l, char *r)
{
    if (l == NULL || r == NULL)
        return -1;
    if (p->n == p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 16;
        char **nl = realloc(p->left, cap * sizeof *nl);
        if (nl == NULL)
            return -1;
        p->left = nl;
        char **nr = realloc(p->right, cap * sizeof *nr);
        if (nr == NULL)
            return -1;
        p->right = nr;
        p->cap = cap;
    }
    p->left[p->n] = l;
    p->right[p->n] = r;
    p->n++;
    return 0;
}

static void free_pairs(pair_list *p)
{
    for (size_t i = 0; i < p->n; i++) {
        free(p->left[i]);
        free(p->right[i]);
    }
    free(p->left);
    free(p->right);
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

static int pairs_from_globs(const char *lg, const char *rg, pair_list *p)
{
    glob_t gl, gr;
    memset(&gl, 0, sizeof gl);
    memset(&gr, 0, sizeof gr);
    int rl = glob(lg, 0, NULL, &gl), rr = glob(rg, 0, NULL, &gr), rc = 0;
    if (rl != 0 || rr != 0) {
        fprintf(stderr, "hx-calib: no file matches --%s '%s'\n", rl != 0 ? "left" : "right",
                rl != 0 ? lg : rg);
        rc = 1;
    } else if (gl.gl_pathc != gr.gl_pathc) {
        fprintf(stderr, "hx-calib: --left matches %zu files but --right %zu: cannot pair them\n",
                (size_t)gl.gl_pathc, (size_t)gr.gl_pathc);
        rc = 1;
    } else {
        for (size_t i = 0; i < gl.gl_pathc && rc == 0; i++)
            if (add_pair(p, strdup(gl.gl_pathv[i]), strdup(gr.gl_pathv[i])) != 0)
                rc = 1;
    }
    globfree(&gl);
    globfree(&gr);
    return rc;
}

/* The next line of f into buf, its newline kept: 1; 0 at the end of f; -1
 * when the line with its newline is longer than size - 1 characters (fgets
 * would split it, and the rest be read as a line of its own); -2 when f
 * cannot be read, errno saying why (a directory opens, then reads EISDIR). */
static int read_line(FILE *f, char *buf, size_t size)
{
    if (fgets(buf, (int)size, f) == NULL)
        return ferror(f) ? -2 : 0;
    size_t n = strlen(buf);
    if (n + 1 == size && buf[n - 1] != '\n' && getc(f) != EOF)
        return -1;
    return 1;
}

static int pairs_from_list(const char *path, pair_list *p)
{
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash != NULL)
        *slash = '\0';
    else
        dir[0] = '\0';
    if (ends_with(path, ".xml") || ends_with(path, ".yaml") || ends_with(path, ".yml") ||
        ends_with(path, ".json")) {
        char **names = NULL, err[1024] = "";
        size_t n = 0;
        int rc = hx_vision_read_imagelist(path, &names, &n, err, sizeof err);
        if (rc != HX_OK) {
            fprintf(stderr, "hx-calib: %s\n", err[0] ? err : hx_status_str(rc));
            return 1;
        }
        int bad = n % 2 != 0;
        if (bad)
            fprintf(stderr, "hx-calib: %s: odd number of images (%zu) in 'imagelist': "
                    "expected left, right, left, right, ...\n", path, n);
        for (size_t i = 0; i + 1 < n && !bad; i += 2)
            if (add_pair(p, join(dir, names[i]), join(dir, names[i + 1])) != 0)
                bad = 1;
        for (size_t i = 0; i < n; i++)
            free(names[i]);
        free(names);
        return bad;
    }
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "hx-calib: %s: %s\n", path, strerror(errno));
        return 1;
    }
    /* names as long as a line: sscanf cannot cut one in two */
    char line[8192], l[8192], r[8192], extra[2];
    int lineno = 0, rc = 0, rd;
    while (rc == 0 && (rd = read_line(f, line, sizeof line)) != 0) {
        if (rd == -2) {
            fprintf(stderr, "hx-calib: %s: cannot read: %s\n", path, strerror(errno));
            rc = 1;
            break;
        }
        lineno++;
        if (rd < 0) {
            fprintf(stderr, "hx-calib: %s:%d: line longer than %zu characters\n", path, lineno,
                    sizeof line - 2);
            rc = 1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        int got = sscanf(line, "%8191s %8191s %1s", l, r, extra);
        if (got <= 0)
            continue;
        if (got != 2) {
            fprintf(stderr, "hx-calib: %s:%d: expected 'LEFT RIGHT'\n", path, lineno);
            rc = 1;
        } else if (add_pair(p, join(dir, l), join(dir, r)) != 0) {
            rc = 1;
        }
    }
    fclose(f);
    if (rc == 0 && p->n == 0) {
        fprintf(stderr, "hx-calib: %s: %sno pairs listed\n", path,
                lineno == 0 ? "the file is empty: " : "");
        rc = 1;
    }
    return rc;
}

static void print_mat(const char *name, const double *a, int rows, int cols)
{
    for (int r = 0; r < rows; r++) {
        printf("%-3s %s", r == 0 ? name : "", r == 0 ? "[" : " ");
        for (int c = 0; c < cols; c++)
            printf(" %12.6g", a[r * cols + c]);
        printf("%s\n", r == rows - 1 ? " ]" : "");
    }
}

static void print_rig(const hx_vision_calib *c)
{
    const hx_stereo_rig *g = &c->rig;
    printf("rectified rig: baseline %.4f %s (|T| = %.4f), fx %.3f fy %.3f px, "
           "cx %.3f cy %.3f px, cx_right %.3f px\n",
           (double)g->baseline_mm, c->length_unit == HX_VISION_LENGTH_MM ? "mm" : "squares",
           sqrt(c->T[0] * c->T[0] + c->T[1] * c->T[1] + c->T[2] * c->T[2]),
           (double)g->fx_px, (double)g->fy_px, (double)g->cx_px, (double)g->cy_px,
           (double)g->cx_right_px);
}

static int cmd_stereo(int argc, char **argv)
{
    hx_vision_calib_config cfg = hx_vision_calib_default_config();
    const char *lg = NULL, *rg = NULL, *list = NULL, *out = NULL;
    int have_board = 0, have_square = 0, squares = 0, quiet = 0;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = strcmp(a, "--board") == 0 || strcmp(a, "--square-mm") == 0 ||
                    strcmp(a, "--left") == 0 || strcmp(a, "--right") == 0 ||
                    strcmp(a, "--list") == 0 || strcmp(a, "--out") == 0 ||
                    strcmp(a, "--alpha") == 0 || strcmp(a, "--max-rms-px") == 0 ||
                    strcmp(a, "--max-epipolar-px") == 0;
        if (takes && v == NULL) {
            fprintf(stderr, "hx-calib: %s needs a value\n", a);
            return 2;
        }
        if (strcmp(a, "--board") == 0) {
            int c = 0, r = 0;
            if (parse_board(v, &c, &r) != 0 || c < 2 || r < 2 || c > 1000 || r > 1000 ||
                c == r) {
                fprintf(stderr,
                        "hx-calib: --board '%s': expected CxR inner corners, e.g. 9x6, each "
                        ">= 2 and C != R (a square board has no unique orientation)\n",
                        v);
                return 2;
            }
            cfg.board_cols = c;
            cfg.board_rows = r;
            have_board = 1;
        } else if (strcmp(a, "--square-mm") == 0) {
            if (hx_host_parse_decimal(v, strlen(v), &cfg.square_mm) != 0 ||
                !(cfg.square_mm >= HX_VISION_SQUARE_MM_MIN &&
                  cfg.square_mm <= HX_VISION_SQUARE_MM_MAX)) {
                fprintf(stderr, "hx-calib: --square-mm '%s': expected a decimal number of mm "
                                "from %g to %g\n",
                        v, HX_VISION_SQUARE_MM_MIN, HX_VISION_SQUARE_MM_MAX);
                return 2;
            }
            have_square = 1;
        } else if (strcmp(a, "--max-rms-px") == 0 || strcmp(a, "--max-epipolar-px") == 0) {
            double *bound =
                strcmp(a, "--max-rms-px") == 0 ? &cfg.max_rms_px : &cfg.max_epipolar_px;
            if (hx_host_parse_decimal(v, strlen(v), bound) != 0 || !(*bound > 0.0)) {
                fprintf(stderr, "hx-calib: %s '%s': expected a positive decimal number of px\n",
                        a, v);
                return 2;
            }
        } else if (strcmp(a, "--alpha") == 0) {
            if (hx_host_parse_decimal(v, strlen(v), &cfg.alpha) != 0 ||
                !(cfg.alpha == -1.0 || (cfg.alpha >= 0.0 && cfg.alpha <= 1.0))) {
                fprintf(stderr, "hx-calib: --alpha '%s': expected -1 or a number in [0, 1]\n",
                        v);
                return 2;
            }
        } else if (strcmp(a, "--left") == 0) {
            lg = v;
        } else if (strcmp(a, "--right") == 0) {
            rg = v;
        } else if (strcmp(a, "--list") == 0) {
            list = v;
        } else if (strcmp(a, "--out") == 0) {
            out = v;
        } else if (strcmp(a, "--squares") == 0) {
            squares = 1;
        } else if (strcmp(a, "--free-k3") == 0) {
            cfg.fix_k3 = 0;
        } else if (strcmp(a, "--fix-intrinsic") == 0) {
            cfg.fix_intrinsic = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
        } else {
            fprintf(stderr, "hx-calib: unknown option '%s' (see --help)\n", a);
            return 2;
        }
        if (takes)
            i++;
    }
    if (have_square && squares) {
        fprintf(stderr, "hx-calib: --square-mm and --squares exclude each other: give the "
                        "square's size, or --squares when it is not known\n");
        return 2;
    }
    if (!have_board || have_square == squares || out == NULL) {
        fprintf(stderr, "hx-calib: --board, --out and one of --square-mm (the size of a square, "
                        "mm) or --squares (size unknown) are required (see --help)\n");
        return 2;
    }
    if ((list != NULL) == (lg != NULL || rg != NULL) || (list == NULL && (lg == NULL || rg == NULL))) {
        fprintf(stderr, "hx-calib: give either --left and --right, or --list\n");
        return 2;
    }
    int out_rc = check_out(out);
    if (out_rc != 0)
        return out_rc;
    pair_list pairs = {0};
    if ((list != NULL ? pairs_from_list(list, &pairs) : pairs_from_globs(lg, rg, &pairs)) != 0) {
        free_pairs(&pairs);
        return 1;
    }
    if (!quiet) {
        cfg.note = print_note;
        printf("%zu pairs, board %dx%d inner corners, ", pairs.n, cfg.board_cols,
               cfg.board_rows);
        if (squares)
            printf("square size unknown: lengths in squares\n");
        else
            printf("square %g mm\n", cfg.square_mm);
    }
    hx_vision_calib calib;
    unsigned char *used = calloc(pairs.n + 1, 1);
    char err[2048] = "";
    int rc = used == NULL ? HX_ENOSPC
                          : hx_vision_calibrate_stereo(&cfg, (const char *const *)pairs.left,
                                                       (const char *const *)pairs.right, pairs.n,
                                                       &calib, used, err, sizeof err);
    size_t n_used = 0;
    for (size_t i = 0; rc == HX_OK && i < pairs.n; i++)
        n_used += used[i];
    free(used);
    free_pairs(&pairs);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-calib: %s\n", err[0] ? err : hx_status_str(rc));
        return 1;
    }
    printf("pairs used: %zu\n", n_used);
    printf("RMS reprojection error: %.4f px\n", calib.rms_px);
    printf("mean epipolar error: %.4f px (distance to the epipolar line, both images)\n",
           calib.epipolar_px);
    if (!quiet) {
        print_mat("K1", calib.K[0], 3, 3);
        print_mat("D1", calib.D[0], 1, calib.n_dist[0]);
        print_mat("K2", calib.K[1], 3, 3);
        print_mat("D2", calib.D[1], 1, calib.n_dist[1]);
        print_mat("R", calib.R, 3, 3);
        print_mat("T", calib.T, 1, 3);
        print_rig(&calib);
    }
    /* before the file is written, so that a failed run leaves none behind */
    if (hx_host_stdout_report("hx-calib stereo", "the results", false) != 0)
        return 1;
    rc = hx_vision_calib_save(out, &calib, err, sizeof err);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-calib: %s\n", err[0] ? err : hx_status_str(rc));
        return 1;
    }
    printf("wrote %s\n", out);
    return hx_host_stdout_report("hx-calib stereo", "the results", false) != 0;
}

/* "%.4f px" of v into buf, or "unknown" for a NaN. */
static const char *px_or_unknown(double v, char buf[32])
{
    if (isnan(v))
        return "unknown";
    snprintf(buf, 32, "%.4f px", v);
    return buf;
}

static int cmd_show(int argc, char **argv)
{
    if (argc != 1) {
        fprintf(stderr, "hx-calib: show takes one calibration file\n");
        return 2;
    }
    if (argv[0][0] == '-' && argv[0][1] != '\0') { /* a file of that name: ./-x */
        fprintf(stderr, "hx-calib: show: unknown option '%s' (see --help)\n", argv[0]);
        return 2;
    }
    hx_vision_calib c;
    char err[2048] = "", rms[32], epi[32];
    int rc = hx_vision_calib_load(argv[0], &c, err, sizeof err);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-calib: %s\n", err[0] ? err : hx_status_str(rc));
        return 1;
    }
    /* NaN: not fitted from images (hx-render's sets) */
    printf("image %dx%d px, ", c.image_width, c.image_height);
    if (c.length_unit == HX_VISION_LENGTH_MM)
        printf("lengths in mm (square %g mm), ", c.square_mm);
    else
        printf("lengths in board squares (square size unknown), ");
    printf("RMS %s, epipolar %s\n", px_or_unknown(c.rms_px, rms),
           px_or_unknown(c.epipolar_px, epi));
    print_rig(&c);
    return hx_host_stdout_report("hx-calib show", "the results", false) != 0;
}

/* Coordinates the float fit can square and sum without overflow, mm. */
#define ROBOT_MAX_MM 1e6

/* One CSV line: 6 plain decimal numbers (hx_host_parse_decimal) separated
 * by commas and blanks; trailing commas (a spreadsheet's empty columns) and
 * the end of line are ignored.  0; -1 not six such numbers; -2 a number
 * out of +-ROBOT_MAX_MM, *bad its column (0-based). */
static int parse_csv6(const char *line, double v[6], int *bad)
{
    const char *last = line + strlen(line);
    while (last > line && strchr(" \t\r\n,", last[-1]) != NULL)
        last--;
    const char *p = line;
    for (int i = 0; i < 6; i++) {
        while (p < last && (*p == ' ' || *p == '\t'))
            p++;
        const char *sep = memchr(p, ',', (size_t)(last - p));
        if ((sep != NULL) != (i < 5))
            return -1;
        const char *end = sep != NULL ? sep : last;
        while (end > p && (end[-1] == ' ' || end[-1] == '\t'))
            end--;
        const int rc = hx_host_parse_decimal(p, (size_t)(end - p), &v[i]);
        if (rc == -EINVAL)
            return -1;
        if (rc == -ERANGE)
            v[i] = *p == '-' ? -HUGE_VAL : HUGE_VAL;
        if (!(fabs(v[i]) <= ROBOT_MAX_MM)) {
            *bad = i;
            return -2;
        }
        if (sep != NULL)
            p = sep + 1;
    }
    return 0;
}

/* Whether a line starts with a number (after blanks): only a first line
 * that does not may be a header. */
static int starts_with_number(const char *line)
{
    const char *p = line + strspn(line, " \t");
    char *end = NULL;
    (void)strtod(p, &end); /* also nan, inf, hex */
    if (end != p)
        return 1;
    if (*p == '+' || *p == '-')
        p++;
    if (*p == '.')
        p++;
    return isdigit((unsigned char)*p) != 0;
}

static int write_robot_yaml(const char *path, const hx_xform *T, float rms_mm, size_t n)
{
    hx_host_out o;
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    if (hx_host_out_open(&o, path, NULL, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-calib: --out %s\n", msg);
        return -1;
    }
    hx_host_out_printf(&o, "%%YAML:1.0\n---\n# camera->robot: p_robot = R p_cam + t_mm (hx-calib robot)\n");
    hx_host_out_printf(&o, "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ ");
    for (int i = 0; i < 9; i++)
        hx_host_out_printf(&o, "%.9g%s", (double)T->R.m[i / 3][i % 3], i < 8 ? ", " : " ]\n");
    hx_host_out_printf(&o, "t_mm: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ %.9g, %.9g, %.9g ]\n",
                       (double)T->t.x, (double)T->t.y, (double)T->t.z);
    hx_host_out_printf(&o, "rms_mm: %.9g\npoints: %zu\n", (double)rms_mm, n);
    if (hx_host_out_commit(&o, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-calib: --out %s\n", msg);
        hx_host_out_discard(&o);
        return -1;
    }
    return 0;
}

static int cmd_robot(int argc, char **argv)
{
    const char *csv = NULL, *out = NULL;
    for (int i = 0; i < argc; i++) {
        if ((strcmp(argv[i], "--pairs") == 0 || strcmp(argv[i], "--out") == 0) && i + 1 < argc) {
            if (argv[i][2] == 'p')
                csv = argv[i + 1];
            else
                out = argv[i + 1];
            i++;
        } else {
            fprintf(stderr, "hx-calib: robot: unexpected '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    if (csv == NULL) {
        fprintf(stderr, "hx-calib: robot needs --pairs FILE.csv\n");
        return 2;
    }
    int out_rc = out != NULL ? check_out(out) : 0;
    if (out_rc != 0)
        return out_rc;
    FILE *f = fopen(csv, "r");
    if (f == NULL) {
        fprintf(stderr, "hx-calib: %s: %s\n", csv, strerror(errno));
        return 1;
    }
    hx_vec3 *rob = NULL, *cam = NULL;
    size_t n = 0, cap = 0;
    char line[1024];
    int lineno = 0, rc = 0, data_lines = 0, rd;
    while (rc == 0 && (rd = read_line(f, line, sizeof line)) != 0) {
        if (rd == -2) {
            fprintf(stderr, "hx-calib: %s: cannot read: %s\n", csv, strerror(errno));
            rc = 1;
            break;
        }
        lineno++;
        if (rd < 0) {
            fprintf(stderr, "hx-calib: %s:%d: line longer than %zu characters\n", csv, lineno,
                    sizeof line - 2);
            rc = 1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        if (strspn(line, " \t\r\n") == strlen(line))
            continue;
        double v[6];
        int col = 0, pr = parse_csv6(line, v, &col);
        if (pr == -2) {
            static const char *const names[6] = {"rx", "ry", "rz", "cx", "cy", "cz"};
            fprintf(stderr, "hx-calib: %s:%d: %s = %g is out of range: each coordinate must be "
                            "a finite number within +-%.0f mm\n",
                    csv, lineno, names[col], v[col], ROBOT_MAX_MM);
            rc = 1;
            break;
        }
        if (pr != 0) {
            if (data_lines == 0 && lineno == 1 && !starts_with_number(line))
                continue; /* a header */
            fprintf(stderr, "hx-calib: %s:%d: expected rx,ry,rz,cx,cy,cz (6 numbers, mm)\n",
                    csv, lineno);
            rc = 1;
            break;
        }
        data_lines++;
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            hx_vec3 *nr = realloc(rob, cap * sizeof *nr);
            if (nr != NULL)
                rob = nr;
            hx_vec3 *nc = realloc(cam, cap * sizeof *nc);
            if (nc != NULL)
                cam = nc;
            if (nr == NULL || nc == NULL) {
                rc = 1;
                break;
            }
        }
        rob[n] = hx_vec3_make((float)v[0], (float)v[1], (float)v[2]);
        cam[n] = hx_vec3_make((float)v[3], (float)v[4], (float)v[5]);
        n++;
    }
    fclose(f);
    hx_xform T;
    float rms = 0.0f;
    if (rc == 0 && n == 0) {
        fprintf(stderr, "hx-calib: %s: no points: %s\n", csv,
                lineno == 0 ? "the file is empty"
                            : "only a header, comments or blank lines (need rx,ry,rz,cx,cy,cz "
                              "lines, at least 3)");
        rc = 1;
    }
    if (rc == 0) {
        int fit = hx_vision_robot_from_cam(rob, cam, NULL, n, &T, &rms);
        if (fit != HX_OK) {
            fprintf(stderr, "hx-calib: %s: %zu points: the fit failed (%s)%s\n", csv, n,
                    hx_status_str(fit),
                    fit == HX_EDEGENERATE ? ": need at least 3 points, not all on a line" : "");
            rc = 1;
        }
    }
    if (rc == 0) {
        float a, b, g;
        hx_rot_to_zyx(&T.R, &a, &b, &g);
        double maxr = 0.0;
        for (size_t i = 0; i < n; i++) {
            double d = (double)hx_vec3_dist(rob[i], hx_xform_apply(&T, cam[i]));
            if (d > maxr)
                maxr = d;
        }
        printf("points: %zu\n", n);
        printf("R:\n");
        for (int r = 0; r < 3; r++)
            printf("  %12.8f %12.8f %12.8f\n", (double)T.R.m[r][0], (double)T.R.m[r][1],
                   (double)T.R.m[r][2]);
        printf("t_mm: %.4f %.4f %.4f\n", (double)T.t.x, (double)T.t.y, (double)T.t.z);
        printf("zyx_deg (alpha beta gamma): %.4f %.4f %.4f\n", (double)a * RAD_TO_DEG,
               (double)b * RAD_TO_DEG, (double)g * RAD_TO_DEG);
        printf("rms_mm: %.4f\nmax_residual_mm: %.4f\n", (double)rms, maxr);
        if (hx_host_stdout_report("hx-calib robot", "the results", false) != 0)
            rc = 1;
        else if (out != NULL) {
            if (write_robot_yaml(out, &T, rms, n) != 0)
                rc = 1;
            else
                printf("wrote %s\n", out);
        }
    }
    free(rob);
    free(cam);
    if (rc == 0 && hx_host_stdout_report("hx-calib robot", "the results", false) != 0)
        rc = 1;
    return rc;
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return hx_host_stdout_report("hx-calib", "the help", false) != 0;
        }
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "robot") == 0)
        return cmd_robot(argc - 2, argv + 2);
    if (strcmp(argv[1], "show") == 0)
        return cmd_show(argc - 2, argv + 2);
    if (strcmp(argv[1], "stereo") == 0)
        return cmd_stereo(argc - 2, argv + 2);
    return cmd_stereo(argc - 1, argv + 1);
}
