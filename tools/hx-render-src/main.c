/*
 * hx-render: render one simulated stereo pair (sim/render.h) for a plate
 * pose given on the command line or read from the simulator's ground truth
 * (sim/truth.h), and write left.png, right.png and truth.json; optionally
 * the true and a "calibrated" calibration (sim/camera_sim.h), as the files
 * hx-calib writes.  Every file goes to a temporary name beside its final one
 * and is checked; the set is renamed into place only when all are whole.
 */
#include "calib.h"
#include "camera_sim.h"
#include "detect.h"
#include "render.h"
#include "truth.h"

#include "hexavis/drivers/host_args.h"
#include "hexavis/drivers/host_file.h"
#include "hexavis/drivers/host_out.h"
#include "hexavis/status.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (3.14159265358979323846 / 180.0)

static void usage(FILE *f)
{
    fputs("usage: hx-render [options]\n"
          "Render a synchronised stereo pair of the simulated Hexa plate.\n"
          "\n"
          "  --pose X,Y,Z,A,B,G   plate pose in {O}: mm, and Z-Y-X Euler angles in\n"
          "                       degrees (default 0,0,220,0,0,0)\n"
          "  --from-sim[=NAME]    read the true plate pose from the simulator's\n"
          "                       shared memory (default " HX_TRUTH_DEFAULT_NAME ")\n"
          "  --out DIR            output directory (default .): left.png, right.png,\n"
          "                       truth.json\n"
          "  --frame N            frame number: lighting jitter and noise (default 0;\n"
          "                       with --from-sim the simulator's step); decimal, as\n"
          "                       every whole number here (010 is ten)\n"
          "  --seed S             textures, lighting and noise seed (default 1)\n"
          "  --tags               tag36h11 AprilTags (IDs 0-3) instead of coloured discs\n"
          "  --hexagon            a hexagonal plate instead of a disc\n"
          "  --marker-mm D        disc diameter, mm, > 0 (default 12)\n"
          "  --tag-mm S           tag size (black border), mm, > 0 (default 20)\n"
          "  --no-distortion      ideal pinhole cameras\n"
          "  --noise SIGMA        sensor noise, 8-bit levels, >= 0 (default 1.5)\n"
          "  --supersample N      samples per pixel along each axis, a whole number\n"
          "                       1..16 (default 4)\n"
          "  --board              a 9x6 checkerboard (25 mm squares) at the pose\n"
          "                       instead of the plate; its inner corner 0 is the\n"
          "                       pose's origin\n"
          "  --calib-true FILE    also write the true calibration (OpenCV YAML, as\n"
          "                       hx-calib writes it; rms_px, epipolar_px .nan)\n"
          "  --calib FILE         also write a calibration off by --calib-error\n"
          "  --calib-error B,F,C,R  baseline mm, focal px, principal point px,\n"
          "                       rotation mrad (default 0.5,3,2,1)\n"
          "  --calib-seed S       seed of the calibration error (default 7)\n"
          "  -h, --help           this text\n"
          "Numbers are plain decimals (no 0x, inf, nan, + or blanks), lists\n"
          "comma-separated.\n"
          "\n"
          "Outputs are all or nothing: each file is written under a temporary name\n"
          "beside its final one and checked, and only when every one is complete are\n"
          "they renamed into place; on a failure (a full disk, say) the old files are\n"
          "left as they were and the exit status is 1 (2: a command-line error, such\n"
          "as an empty name or two outputs naming the same file).\n"
          "\n"
          "The cameras are hx_render_default_stereo() (sim/render.h): 640x480,\n"
          "f = 700 px, at (-60, 0, 700) and (60, 0, 700) mm looking down, 2 deg\n"
          "toe-in.  truth.json holds the pose, the cameras and each marker's\n"
          "centre in {O} and its projection in both images (px, OpenCV's\n"
          "convention: pixel centres at integers).\n",
          f);
}

/* n plain decimal numbers (hx_host_parse_decimal) separated by commas:
 * 0, or -1. */
static int parse_list(const char *s, double *v, int n)
{
    for (int i = 0; i < n; i++) {
        const size_t len = strcspn(s, ",");
        if ((s[len] == ',') != (i < n - 1) || hx_host_parse_decimal(s, len, &v[i]) != 0)
            return -1;
        s += len + 1;
    }
    return 0;
}

/* Decimal digits only: a frame or seed copied from a log with a leading
 * zero must not turn octal ("010" is ten), nor "0x10" hex; and strtoull()
 * itself would skip spaces and take "-1" as its 2^64 - 1. */
static int parse_u64(const char *s, uint64_t *v)
{
    char *end;
    if (!isdigit((unsigned char)*s))
        return -1;
    errno = 0;
    unsigned long long x = strtoull(s, &end, 10);
    if (*end != '\0' || errno != 0)
        return -1;
    *v = x;
    return 0;
}

static void write_json(FILE *f, const hx_pose *pose, uint64_t frame,
                       const hx_render_config *cfg, const hx_render_stereo *rig,
                       const hx_render_truth *t, int board)
{
    fprintf(f, "{\n  \"scene\": \"%s\",\n", board ? "checkerboard" : "plate");
    fprintf(f, "  \"pose\": {\"x_mm\": %.6f, \"y_mm\": %.6f, \"z_mm\": %.6f, "
               "\"alpha_deg\": %.6f, \"beta_deg\": %.6f, \"gamma_deg\": %.6f},\n",
            (double)pose->x_mm, (double)pose->y_mm, (double)pose->z_mm,
            pose->alpha_rad / DEG, pose->beta_rad / DEG, pose->gamma_rad / DEG);
    fprintf(f, "  \"frame\": %llu,\n  \"seed\": %llu,\n  \"style\": \"%s\",\n"
               "  \"distortion\": %s,\n  \"marker_diameter_mm\": %.3f,\n"
               "  \"tag_size_mm\": %.3f,\n",
            (unsigned long long)frame, (unsigned long long)cfg->seed,
            cfg->style == HX_RENDER_APRILTAGS ? "tag36h11" : "discs",
            cfg->distortion ? "true" : "false", cfg->marker_diameter_mm, cfg->tag_size_mm);
    fputs("  \"cameras\": [\n", f);
    for (int s = 0; s < 2; s++) {
        const hx_render_camera *c = &rig->cam[s];
        fprintf(f, "    {\"name\": \"%s\", \"width\": %d, \"height\": %d, "
                   "\"fx_px\": %.9g, \"fy_px\": %.9g, \"cx_px\": %.9g, \"cy_px\": %.9g,\n"
                   "     \"dist_k1_k2_p1_p2_k3\": [%.9g, %.9g, %.9g, %.9g, %.9g],\n"
                   "     \"R_o_cam\": [",
                s ? "right" : "left", c->width_px, c->height_px, c->fx_px, c->fy_px, c->cx_px,
                c->cy_px, c->dist[0], c->dist[1], c->dist[2], c->dist[3], c->dist[4]);
        for (int i = 0; i < 9; i++)
            fprintf(f, "%.12g%s", c->R_o_cam[i], i < 8 ? ", " : "");
        fprintf(f, "], \"t_o_cam_mm\": [%.9g, %.9g, %.9g]}%s\n", c->t_o_cam_mm[0],
                c->t_o_cam_mm[1], c->t_o_cam_mm[2], s ? "" : ",");
    }
    fputs("  ],\n", f);
    if (!board) {
        fputs("  \"markers\": [\n", f);
        for (int m = 0; m < HX_MARKER_COUNT; m++) {
            fprintf(f, "    {\"name\": \"%s\", \"tag_id\": %d, \"o_mm\": [%.6f, %.6f, %.6f]",
                    hx_marker_name(m), m, (double)t->markers_o.p_mm[m].x,
                    (double)t->markers_o.p_mm[m].y, (double)t->markers_o.p_mm[m].z);
            for (int s = 0; s < 2; s++) {
                const hx_render_view_truth *v = &t->view[s];
                fprintf(f, ",\n     \"%s_px\": [%.6f, %.6f], \"%s_visible\": %s", s ? "right" : "left",
                        v->centre_px[m][0], v->centre_px[m][1], s ? "right" : "left",
                        v->visible[m] ? "true" : "false");
                if (cfg->style == HX_RENDER_APRILTAGS) {
                    fprintf(f, ",\n     \"%s_tag_corners_px\": [", s ? "right" : "left");
                    for (int k = 0; k < 4; k++)
                        fprintf(f, "[%.6f, %.6f]%s", v->tag_corner_px[m][k][0],
                                v->tag_corner_px[m][k][1], k < 3 ? ", " : "");
                    fputs("]", f);
                }
            }
            fprintf(f, "}%s\n", m < HX_MARKER_COUNT - 1 ? "," : "");
        }
        fputs("  ]\n", f);
    } else {
        fputs("  \"board\": {\"cols\": 9, \"rows\": 6, \"square_mm\": 25}\n", f);
    }
    fputs("}\n", f);
}

/* Each output goes to a temporary beside its final name (host_out.h); the
 * image and calibration writers take that name, truth.json the stream. */
static int stage_open(hx_host_out *st, const char *path, const char *suffix)
{
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    if (hx_host_out_open(st, path, suffix, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-render: %s\n", msg);
        return -1;
    }
    return 0;
}

static int stage_png(hx_host_out *st, const char *path, const uint8_t *bgr, int w, int h)
{
    if (stage_open(st, path, ".png") != 0)
        return -1;
    /* a device (direct) cannot be read back */
    if (hx_camsim_write_png(st->file, bgr, w, h) != HX_OK ||
        (!st->direct && hx_host_png_complete(st->file) != 0)) {
        fprintf(stderr, "hx-render: %s: cannot write the image (disk full?)\n", st->name);
        return -1;
    }
    return 0;
}

static int stage_json(hx_host_out *st, const char *path, const hx_pose *pose, uint64_t frame,
                      const hx_render_config *cfg, const hx_render_stereo *rig,
                      const hx_render_truth *t, int board)
{
    char msg[2 * HX_HOST_OUT_PATH_MAX];
    if (stage_open(st, path, NULL) != 0)
        return -1;
    write_json(st->f, pose, frame, cfg, rig, t, board);
    if (hx_host_out_close(st, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-render: %s\n", msg);
        return -1;
    }
    return 0;
}

/* The simulated set as the product's calibration struct.  Nothing was
 * fitted, so the RMS and epipolar errors are unknown (NaN); the rig is
 * derived as hx_vision_calib_load() would, so that a set it could not use
 * is refused here (exit 2, before anything is rendered). */
static int to_vision_calib(const char *path, const hx_camsim_calib *c, hx_vision_calib *v)
{
    memset(v, 0, sizeof *v);
    v->image_width = c->image_width;
    v->image_height = c->image_height;
    v->square_mm = c->square_mm;
    v->length_unit = HX_VISION_LENGTH_MM; /* the simulation's lengths */
    memcpy(v->K, c->K, sizeof v->K);
    for (int s = 0; s < 2; s++) {
        memcpy(v->D[s], c->D[s], sizeof c->D[s]);
        v->n_dist[s] = (int)(sizeof c->D[s] / sizeof c->D[s][0]);
    }
    memcpy(v->R, c->R, sizeof v->R);
    memcpy(v->T, c->T, sizeof v->T);
    memcpy(v->E, c->E, sizeof v->E);
    memcpy(v->F, c->F, sizeof v->F);
    memcpy(v->Rr, c->Rr, sizeof v->Rr);
    memcpy(v->P, c->P, sizeof v->P);
    memcpy(v->Q, c->Q, sizeof v->Q);
    v->rms_px = NAN;
    v->epipolar_px = NAN;
    int rc = hx_vision_calib_rig(v, &v->rig);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-render: %s: not written, P1/P2 give no usable rectified rig: %s\n",
                path, hx_status_str(rc));
        return -1;
    }
    return 0;
}

/* An output and the option naming it, checked before anything is
 * rendered: two that name one file would both be renamed to it, and the
 * later would silently replace the earlier. */
typedef struct out_name {
    const char *opt;                 /* the option, for messages */
    const char *given;               /* its value as given */
    char path[HX_HOST_OUT_PATH_MAX]; /* the file: given, or DIR/NAME for --out */
    char real[HX_HOST_OUT_PATH_MAX]; /* path resolved (hx_host_out_resolve()) */
    int resolved;                    /* 0 when resolving path failed */
} out_name;

/* stat() of the folder holding real (absolute, resolved). */
static int stat_dir(const char *real, struct stat *st)
{
    char dir[HX_HOST_OUT_PATH_MAX];
    const char *slash = strrchr(real, '/');
    size_t n = slash == real ? 1 : (size_t)(slash - real);
    memcpy(dir, real, n);
    dir[n] = '\0';
    return stat(dir, st);
}

/* Whether a and b are one entry of one folder: the same name, the same once
 * links and "." or ".." are resolved, or the same name in one folder reached
 * by two paths (a bind mount).  A name that cannot be resolved fails when
 * it is opened, so only its spelling is compared. */
static int same_file(const out_name *a, const out_name *b)
{
    if (strcmp(a->path, b->path) == 0)
        return 1;
    if (!a->resolved || !b->resolved)
        return 0;
    if (strcmp(a->real, b->real) == 0)
        return 1;
    struct stat da, db;
    return strcmp(strrchr(a->real, '/'), strrchr(b->real, '/')) == 0 &&
           stat_dir(a->real, &da) == 0 && stat_dir(b->real, &db) == 0 &&
           da.st_dev == db.st_dev && da.st_ino == db.st_ino;
}

/* The calibration into its staged file, committed with the others. */
static int stage_calib(hx_host_out *st, const char *path, const hx_vision_calib *v)
{
    char err[512];
    if (stage_open(st, path, NULL) != 0)
        return -1;
    if (hx_vision_calib_write(st, v, err, sizeof err) != HX_OK) {
        fprintf(stderr, "hx-render: %s: not written: %s\n", st->name, err);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    hx_render_config cfg = hx_render_default_config();
    const hx_render_stereo rig = hx_render_default_stereo();
    hx_pose pose = {0.0f, 0.0f, 220.0f, 0.0f, 0.0f, 0.0f};
    const char *out_dir = ".", *sim_name = NULL, *calib_true = NULL, *calib_path = NULL;
    int from_sim = 0, board = 0;
    uint64_t frame = 0;
    hx_camsim_error_config cerr = hx_camsim_default_error_config();

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        double v[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            /* a help that did not reach its reader (a full disk) is a failure */
            return hx_host_stdout_report("hx-render", "the help", true) != 0 ? 1 : 0;
        } else if (strcmp(a, "--from-sim") == 0) {
            from_sim = 1;
        } else if (strncmp(a, "--from-sim=", 11) == 0) {
            from_sim = 1;
            sim_name = a + 11;
            if (sim_name[0] == '\0') {
                fprintf(stderr, "hx-render: --from-sim=: empty name (--from-sim alone for "
                                "the default)\n");
                return 2;
            }
        } else if (strcmp(a, "--tags") == 0) {
            cfg.style = HX_RENDER_APRILTAGS;
        } else if (strcmp(a, "--hexagon") == 0) {
            cfg.plate_shape = HX_RENDER_PLATE_HEXAGON;
        } else if (strcmp(a, "--no-distortion") == 0) {
            cfg.distortion = 0;
        } else if (strcmp(a, "--board") == 0) {
            board = 1;
        } else if (val == NULL) {
            fprintf(stderr, "hx-render: unknown option or missing value: %s (see --help)\n", a);
            return 2;
        } else {
            int bad = 0;
            const char *range = NULL; /* what the option takes, when bad says more */
            i++;
            if (strcmp(a, "--pose") == 0) {
                bad = parse_list(val, v, 6);
                range = "X,Y,Z,A,B,G: six numbers (mm, deg)";
                pose.x_mm = (float)v[0];
                pose.y_mm = (float)v[1];
                pose.z_mm = (float)v[2];
                pose.alpha_rad = (float)(v[3] * DEG);
                pose.beta_rad = (float)(v[4] * DEG);
                pose.gamma_rad = (float)(v[5] * DEG);
            } else if (strcmp(a, "--out") == 0) {
                out_dir = val;
                bad = val[0] == '\0'; /* "" + "/left.png" would be /left.png */
                range = "a folder name, not empty";
            } else if (strcmp(a, "--frame") == 0) {
                bad = parse_u64(val, &frame);
                range = "a whole number >= 0, in decimal";
            } else if (strcmp(a, "--seed") == 0) {
                bad = parse_u64(val, &cfg.seed);
                range = "a whole number >= 0, in decimal";
            } else if (strcmp(a, "--calib-seed") == 0) {
                bad = parse_u64(val, &cerr.seed);
                range = "a whole number >= 0, in decimal";
            } else if (strcmp(a, "--marker-mm") == 0) {
                bad = parse_list(val, &cfg.marker_diameter_mm, 1) != 0 ||
                      !(cfg.marker_diameter_mm > 0.0);
                range = "a number of mm > 0";
            } else if (strcmp(a, "--tag-mm") == 0) {
                bad = parse_list(val, &cfg.tag_size_mm, 1) != 0 || !(cfg.tag_size_mm > 0.0);
                range = "a number of mm > 0";
            } else if (strcmp(a, "--noise") == 0) {
                bad = parse_list(val, &cfg.noise_sigma_dn, 1) != 0 || !(cfg.noise_sigma_dn >= 0.0);
                range = "a number of 8-bit levels >= 0";
            } else if (strcmp(a, "--supersample") == 0) {
                uint64_t n_ss = 0;
                bad = parse_u64(val, &n_ss) != 0 || n_ss < 1 || n_ss > 16;
                cfg.supersample = (int)n_ss;
                range = "a whole number 1..16";
            } else if (strcmp(a, "--calib-true") == 0) {
                calib_true = val;
                bad = val[0] == '\0';
                range = "a file name, not empty";
            } else if (strcmp(a, "--calib") == 0) {
                calib_path = val;
                bad = val[0] == '\0';
                range = "a file name, not empty";
            } else if (strcmp(a, "--calib-error") == 0) {
                bad = parse_list(val, v, 4);
                range = "B,F,C,R: four numbers";
                cerr.baseline_mm = v[0];
                cerr.focal_px = v[1];
                cerr.principal_px = v[2];
                cerr.rotation_rad = v[3] * 1e-3;
            } else {
                fprintf(stderr, "hx-render: unknown option %s (see --help)\n", a);
                return 2;
            }
            if (bad) {
                fprintf(stderr, "hx-render: bad value for %s: '%s'%s%s\n", a, val,
                        range ? ": expected " : "", range ? range : "");
                return 2;
            }
        }
    }

    /* Every output named, and no two the same file: usage errors, found
     * before the simulator is read or anything rendered. */
    enum { S_LEFT, S_RIGHT, S_TRUTH, S_CTRUE, S_CALIB, S_COUNT };
    static const char *const names[3] = {"left.png", "right.png", "truth.json"};
    static out_name outs[S_COUNT]; /* a calibration not asked for: given NULL */
    const char *calibs[2] = {calib_true, calib_path};
    for (int k = 0; k < S_COUNT; k++) {
        out_name *o = &outs[k];
        o->opt = k < S_CTRUE ? "--out" : k == S_CTRUE ? "--calib-true" : "--calib";
        o->given = k < S_CTRUE ? out_dir : calibs[k - S_CTRUE];
        if (o->given == NULL)
            continue;
        int len = k < S_CTRUE ? snprintf(o->path, sizeof o->path, "%s/%s", out_dir, names[k])
                              : snprintf(o->path, sizeof o->path, "%s", o->given);
        if (len < 0 || (size_t)len >= sizeof o->path) {
            fprintf(stderr, "hx-render: %s '%s': path too long\n", o->opt, o->given);
            return 2;
        }
        /* a name that cannot be resolved is reported when it is opened */
        char msg[2 * HX_HOST_OUT_PATH_MAX];
        bool direct;
        o->resolved = hx_host_out_resolve(o->path, o->real, sizeof o->real, &direct, msg,
                                          sizeof msg) == 0;
        for (int j = 0; j < k; j++)
            if (outs[j].given != NULL && same_file(&outs[j], o)) {
                fprintf(stderr, "hx-render: %s '%s' and %s '%s' name the same file, %s: "
                                "each output needs a name of its own\n",
                        outs[j].opt, outs[j].given, o->opt, o->given, o->path);
                return 2;
            }
    }

    if (from_sim) {
        hx_truth_reader rd;
        int rc = hx_truth_reader_open(&rd, sim_name);
        if (rc != 0) {
            fprintf(stderr, "hx-render: cannot open the simulator's truth %s: %s\n",
                    sim_name ? sim_name : HX_TRUTH_DEFAULT_NAME, strerror(-rc));
            return 1;
        }
        hx_truth_sample s;
        for (int tries = 0; tries < 100; tries++)
            if ((rc = hx_truth_read(&rd, &s)) != -EAGAIN)
                break;
        hx_truth_reader_close(&rd);
        if (rc != 0) {
            fprintf(stderr, "hx-render: cannot read the simulator's truth: %s\n", strerror(-rc));
            return 1;
        }
        if (!s.pose_valid) {
            fprintf(stderr, "hx-render: the simulator's pose is not valid (forward kinematics "
                            "failed at step %llu)\n", (unsigned long long)s.step);
            return 1;
        }
        pose = s.plate;
        if (frame == 0)
            frame = s.step;
    }

    /* The calibrations first: a set that cannot be written is a usage
     * error found before any rendering or any file. */
    static hx_vision_calib vc[2];
    hx_camsim_calib c;
    int rc;
    if (calib_true != NULL) {
        rc = hx_camsim_true_calib(&rig, &c);
        if (rc != HX_OK) {
            fprintf(stderr, "hx-render: no true calibration of the rig: %s\n", hx_status_str(rc));
            return 2;
        }
        if (to_vision_calib(calib_true, &c, &vc[0]) != 0)
            return 2;
    }
    if (calib_path != NULL) {
        rc = hx_camsim_calibrated(&rig, &cerr, &c, NULL);
        if (rc != HX_OK) {
            fprintf(stderr, "hx-render: bad --calib-error: %s\n", hx_status_str(rc));
            return 2;
        }
        if (to_vision_calib(calib_path, &c, &vc[1]) != 0)
            return 2;
    }

    hx_render *r;
    rc = hx_render_create(&cfg, &rig, &r);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-render: bad settings: %s\n", hx_status_str(rc));
        return 2;
    }
    const size_t n = hx_render_image_size(r, 0);
    uint8_t *img[2] = {malloc(n), malloc(n)};
    if (img[0] == NULL || img[1] == NULL) {
        fputs("hx-render: out of memory\n", stderr);
        return 1;
    }
    hx_render_truth truth;
    memset(&truth, 0, sizeof truth);
    if (board) {
        const hx_render_board b = hx_render_default_board();
        rc = hx_render_board_pair(r, &b, &pose, frame, img[0], img[1], NULL, NULL);
    } else {
        rc = hx_render_pair(r, &pose, frame, img[0], img[1], &truth);
    }
    if (rc != HX_OK) {
        fprintf(stderr, "hx-render: cannot render the pose: %s\n", hx_status_str(rc));
        return 2;
    }

    static hx_host_out st[S_COUNT]; /* a calibration not asked for stays unopened */
    int bad = 0;
    for (int s = 0; s < 2 && !bad; s++)
        bad = stage_png(&st[s], outs[s].path, img[s], rig.cam[s].width_px,
                        rig.cam[s].height_px) != 0;
    bad = bad || stage_json(&st[S_TRUTH], outs[S_TRUTH].path, &pose, frame, &cfg, &rig, &truth,
                            board) != 0;
    for (int k = 0; k < 2 && !bad; k++)
        if (calibs[k] != NULL)
            bad = stage_calib(&st[S_CTRUE + k], calibs[k], &vc[k]) != 0;
    char msg[3 * HX_HOST_OUT_PATH_MAX];
    if (bad) {
        fputs("hx-render: nothing written (existing files are left as they were)\n", stderr);
    } else if (hx_host_out_commit_set(st, S_COUNT, msg, sizeof msg) != 0) {
        fprintf(stderr, "hx-render: %s\n", msg);
        bad = 1;
    }
    hx_host_out_discard_set(st, S_COUNT);
    hx_render_destroy(r);
    free(img[0]);
    free(img[1]);
    return bad ? 1 : 0;
}
