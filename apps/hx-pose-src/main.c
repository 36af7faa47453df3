/*
 * hx-pose: the plate pose from stereo images (apps/vision/pipeline.h).
 * One line (csv) or object (json) per frame with the raw and adjusted
 * marker coordinates and the pose; exit 1 at the first failing frame,
 * naming the file or the marker and why, 2 on a usage error.
 */
#include "camera.h"
#include "pipeline.h"

#include "hexavis/drivers/host_file.h"
#include "hexavis/drivers/host_out.h"

#include "hexavis/status.h"

#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void usage(FILE *f)
{
    fputs("usage: hx-pose --left L.png --right R.png [options]\n"
          "       hx-pose --left-dir DIR --right-dir DIR [options]\n"
          "Detect the four plate markers in each stereo pair, triangulate, adjust and\n"
          "print the marker coordinates (mm, left rectified camera frame) and the\n"
          "plate pose (X Y Z mm, alpha beta gamma deg) in the robot frame that\n"
          "--config's [pose] robot_from_cam_zyx_deg and robot_from_cam_t_mm define\n"
          "(the camera->robot transform, which hx-calib robot estimates); without\n"
          "them the transform is the identity and the pose is in the left rectified\n"
          "camera frame too.\n"
          "  --left FILE, --right FILE       one stereo pair (PNG, JPEG)\n"
          "  --left-dir DIR, --right-dir DIR  sequences, paired in sorted name order\n"
          "  --calib FILE      calibration YAML (hx-calib); without it the images are\n"
          "                    taken as rectified 640x480 ones of the paper's rig (f 700\n"
          "                    px, 120 mm); other sizes are refused\n"
          "  --method M        none | bfo | rigid (default: [pipeline] method of\n"
          "                    --config, else rigid)\n"
          "  --markers K       colour (or color) | apriltag (default: [detect] kind of\n"
          "                    --config, else colour)\n"
          "  --config FILE     INI settings: [detect], [marker.<colour>], [pipeline], [pose];\n"
          "                    --method and --markers, when given, override the file\n"
          "  --format F        csv | json (default csv)\n"
          "  -h, --help        this text\n"
          "Exit status: 0 every frame measured and printed; 1 a frame, a file or the\n"
          "settings failed, or the results (or this text) could not be written (the\n"
          "message says which); 2 a command-line error.\n",
          f);
}

static const double RAD2DEG = 57.29577951308232;

static void print_csv_header(void)
{
    printf("frame,method");
    const char *set[2] = {"raw", "adj"};
    for (int s = 0; s < 2; s++)
        for (int i = 0; i < HX_MARKER_COUNT; i++)
            printf(",%s_%s_x_mm,%s_%s_y_mm,%s_%s_z_mm", set[s], hx_marker_name(i), set[s],
                   hx_marker_name(i), set[s], hx_marker_name(i));
    printf(",raw_X_mm,raw_Y_mm,raw_Z_mm,raw_alpha_deg,raw_beta_deg,raw_gamma_deg"
           ",X_mm,Y_mm,Z_mm,alpha_deg,beta_deg,gamma_deg,J_raw,J_adj,accepted\n");
}

static void print_pose_csv(const hx_pose *p)
{
    printf(",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", (double)p->x_mm, (double)p->y_mm, (double)p->z_mm,
           p->alpha_rad * RAD2DEG, p->beta_rad * RAD2DEG, p->gamma_rad * RAD2DEG);
}

static void print_pose_json(const char *name, const hx_pose *p)
{
    printf("\"%s\":{\"X_mm\":%.3f,\"Y_mm\":%.3f,\"Z_mm\":%.3f,\"alpha_deg\":%.3f,"
           "\"beta_deg\":%.3f,\"gamma_deg\":%.3f}",
           name, (double)p->x_mm, (double)p->y_mm, (double)p->z_mm, p->alpha_rad * RAD2DEG,
           p->beta_rad * RAD2DEG, p->gamma_rad * RAD2DEG);
}

static void print_set_json(const char *name, const hx_marker_set *m)
{
    printf("\"%s\":{", name);
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        printf("%s\"%s\":[%.3f,%.3f,%.3f]", i ? "," : "", hx_marker_name(i), (double)m->p_mm[i].x,
               (double)m->p_mm[i].y, (double)m->p_mm[i].z);
    printf("}");
}

/* The messages of the vision library and the camera driver name up to two
 * files (a stereo pair), each up to PATH_MAX long, besides their own text. */
enum { MSG_SIZE = 2 * HX_HOST_OUT_PATH_MAX + 1024 };

/* "hx-pose: msg" from a buffer of size bytes that its writer filled with
 * snprintf: a message that fills it may have been cut there, and says so
 * rather than end mid-word as if whole (an argument may be longer than
 * PATH_MAX, an OpenCV exception's text has no bound). */
static void say(const char *msg, size_t size)
{
    fprintf(stderr, "hx-pose: %s%s\n", msg,
            strlen(msg) + 1 >= size ? " [... message cut: longer than hx-pose holds]" : "");
}

int main(int argc, char **argv)
{
    const char *left = NULL, *right = NULL, *calib_path = NULL, *config_path = NULL;
    /* NULL: not given, the config file's (or the default) setting stands */
    const char *method = NULL, *markers = NULL, *format = "csv";
    int dirs = 0;
    enum { O_LEFT = 256, O_RIGHT, O_LDIR, O_RDIR, O_CALIB, O_METHOD, O_MARKERS, O_FORMAT, O_CONFIG };
    static const struct option opts[] = {
        {"left", required_argument, NULL, O_LEFT},       {"right", required_argument, NULL, O_RIGHT},
        {"left-dir", required_argument, NULL, O_LDIR},   {"right-dir", required_argument, NULL, O_RDIR},
        {"calib", required_argument, NULL, O_CALIB},     {"method", required_argument, NULL, O_METHOD},
        {"markers", required_argument, NULL, O_MARKERS}, {"format", required_argument, NULL, O_FORMAT},
        {"config", required_argument, NULL, O_CONFIG},   {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case O_LEFT: left = optarg; break;
        case O_RIGHT: right = optarg; break;
        case O_LDIR: left = optarg; dirs |= 1; break;
        case O_RDIR: right = optarg; dirs |= 2; break;
        case O_CALIB: calib_path = optarg; break;
        case O_METHOD: method = optarg; break;
        case O_MARKERS: markers = optarg; break;
        case O_FORMAT: format = optarg; break;
        case O_CONFIG: config_path = optarg; break;
        case 'h': usage(stdout); return hx_host_stdout_report("hx-pose", "the help", true) != 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc || left == NULL || right == NULL || (dirs != 0 && dirs != 3)) {
        fprintf(stderr, "hx-pose: give --left and --right, or --left-dir and --right-dir\n");
        usage(stderr);
        return 2;
    }
    const int json = strcmp(format, "json") == 0;
    if (!json && strcmp(format, "csv") != 0) {
        fprintf(stderr, "hx-pose: --format must be csv or json, not '%s'\n", format);
        return 2;
    }

    hx_vision_config cfg = hx_vision_default_config();
    if (config_path != NULL) {
        size_t len;
        char *text;
        int rd = hx_host_read_file(config_path, 0, &text, &len);
        if (rd != 0) {
            fprintf(stderr, "hx-pose: cannot read %s: %s\n", config_path, strerror(-rd));
            return 1;
        }
        char msg[MSG_SIZE];
        int rc = hx_vision_config_load(&cfg, text, len, config_path, msg, sizeof msg);
        free(text);
        if (rc != HX_OK) {
            say(msg, sizeof msg);
            return 1;
        }
    }
    /* the command line overrides the file only where it was given */
    if (method != NULL) {
        if (strcmp(method, "none") == 0) cfg.method = HX_VISION_METHOD_NONE;
        else if (strcmp(method, "bfo") == 0) cfg.method = HX_VISION_METHOD_BFO;
        else if (strcmp(method, "rigid") == 0) cfg.method = HX_VISION_METHOD_RIGID;
        else {
            fprintf(stderr, "hx-pose: --method must be none, bfo or rigid, not '%s'\n", method);
            return 2;
        }
    }
    if (markers != NULL) {
        if (strcmp(markers, "colour") == 0 || strcmp(markers, "color") == 0) cfg.detect.kind = HX_DETECT_COLOUR;
        else if (strcmp(markers, "apriltag") == 0) cfg.detect.kind = HX_DETECT_APRILTAG;
        else {
            fprintf(stderr, "hx-pose: --markers must be colour or apriltag, not '%s'\n", markers);
            return 2;
        }
    }
    static hx_vision_calib calib;
    if (calib_path != NULL) {
        char err[MSG_SIZE];
        int rc = hx_vision_calib_load_mm(calib_path, &calib, err, sizeof err);
        if (rc != HX_OK) {
            say(err, sizeof err);
            return 1;
        }
        cfg.calib = &calib;
    }

    /* one file (or folder) as both images gives zero disparity everywhere
     * but where noise moves a centroid: a pose, far off, and exit 0 */
    struct stat st_l, st_r;
    if (stat(left, &st_l) == 0 && stat(right, &st_r) == 0 && st_l.st_dev == st_r.st_dev &&
        st_l.st_ino == st_r.st_ino) {
        fprintf(stderr, "hx-pose: %s and %s are the same %s: a stereo pair needs two images\n",
                left, right, dirs != 0 ? "folder" : "file");
        return 2;
    }

    hx_camera_files cam;
    hx_camera_files_init(&cam);
    int rc = hx_camera_open(&cam.dev, left, right);
    if (rc != 0) {
        char err[MSG_SIZE] = "";
        hx_camera_last_error(&cam.dev, err, sizeof err);
        say(err[0] ? err : strerror(-rc), sizeof err);
        hx_camera_close(&cam.dev);
        return 1;
    }
    hx_camera_format fmt;
    hx_camera_get_format(&cam.dev, &fmt);
    if (cfg.calib != NULL && ((uint32_t)calib.image_width != fmt.width_px ||
                              (uint32_t)calib.image_height != fmt.height_px)) {
        fprintf(stderr, "hx-pose: %s is for %dx%d images, %s has %ux%u\n", calib_path,
                calib.image_width, calib.image_height, left, fmt.width_px, fmt.height_px);
        hx_camera_close(&cam.dev);
        return 1;
    }
    /* the paper's rig has its principal point at the centre of its images */
    const double rig_w = 2.0 * (double)cfg.rig.cx_px, rig_h = 2.0 * (double)cfg.rig.cy_px;
    if (cfg.calib == NULL && (fmt.width_px != rig_w || fmt.height_px != rig_h)) {
        fprintf(stderr, "hx-pose: without --calib the images are taken as the paper's rig's, "
                        "%.0fx%.0f; %s has %ux%u (give its --calib)\n",
                rig_w, rig_h, left, fmt.width_px, fmt.height_px);
        hx_camera_close(&cam.dev);
        return 1;
    }
    hx_vision *v;
    rc = hx_vision_create(&cfg, &v);
    if (rc != HX_OK) {
        fprintf(stderr, "hx-pose: bad settings: %s\n", hx_status_str(rc));
        hx_camera_close(&cam.dev);
        return 1;
    }
    if (!json)
        print_csv_header();
    int status = 0;
    for (;;) {
        hx_stereo_frame f = HX_STEREO_FRAME_DRIVER;
        rc = hx_camera_grab(&cam.dev, &f, HX_CAMERA_FOREVER);
        if (rc == -ENODATA)
            break;
        if (rc != 0) {
            char err[MSG_SIZE] = "";
            hx_camera_last_error(&cam.dev, err, sizeof err);
            say(err[0] ? err : strerror(-rc), sizeof err);
            status = 1;
            break;
        }
        static hx_vision_result r;
        rc = hx_vision_process(v, &f.left, &f.right, &r);
        if (rc != HX_OK) {
            const char *lname = "?", *rname = "?";
            hx_camera_files_names(&cam, f.sequence, &lname, &rname);
            fprintf(stderr, "hx-pose: frame %llu (%s, %s): %s\n", (unsigned long long)f.sequence,
                    lname, rname, r.reason);
            status = 1;
            break;
        }
        if (json) {
            printf("{\"frame\":%llu,\"method\":\"%s\",", (unsigned long long)f.sequence,
                   hx_vision_method_str(cfg.method));
            print_set_json("raw_mm", &r.raw);
            printf(",");
            print_set_json("adjusted_mm", &r.adjusted);
            printf(",");
            print_pose_json("pose_raw", &r.pose_raw.pose);
            printf(",");
            print_pose_json("pose", &r.pose.pose);
            printf(",\"J_raw\":%.4g,\"J_adjusted\":%.4g,\"accepted\":%s}\n", (double)r.shape_raw.cost,
                   (double)r.shape.cost, r.adjust_accepted ? "true" : "false");
        } else {
            printf("%llu,%s", (unsigned long long)f.sequence, hx_vision_method_str(cfg.method));
            const hx_marker_set *sets[2] = {&r.raw, &r.adjusted};
            for (int s = 0; s < 2; s++)
                for (int i = 0; i < HX_MARKER_COUNT; i++)
                    printf(",%.3f,%.3f,%.3f", (double)sets[s]->p_mm[i].x, (double)sets[s]->p_mm[i].y,
                           (double)sets[s]->p_mm[i].z);
            print_pose_csv(&r.pose_raw.pose);
            print_pose_csv(&r.pose.pose);
            printf(",%.4g,%.4g,%d\n", (double)r.shape_raw.cost, (double)r.shape.cost, r.adjust_accepted);
        }
        if (hx_host_stdout_report("hx-pose", "the results", false) != 0) {
            status = 1;
            break;
        }
    }
    hx_vision_destroy(v);
    hx_camera_close(&cam.dev);
    if (status == 0 && hx_host_stdout_report("hx-pose", "the results", true) != 0)
        status = 1;
    return status;
}
