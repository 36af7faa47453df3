// The OpenCV calls of the stereo calibration (calib.h, calib_cv.h): corner
// detection, calibrateCamera/stereoCalibrate/stereoRectify, undistortPoints,
// FileStorage, and the synthetic board renderer.  Nothing here decides
// anything about a calibration; calib.c does.  The reader only refuses
// what no calibration file holds (a number that is not finite, an image
// size that is no whole number of px, a square that is not positive, a
// negative error), since only it still sees each value as the file has it.
#include "calib_cv.h"

#include "hexavis/drivers/host_file.h"
#include "hexavis/status.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <sys/stat.h>

namespace {

void say(char *err, size_t err_size, const char *fmt, ...)
{
    if (err == nullptr || err_size == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(err, err_size, fmt, ap);
    va_end(ap);
}

// Whether path is a file with something in it to read.  A directory opens
// (and an empty file reads) without an error, and OpenCV would then fail
// with an internal assertion ("buf in function 'open'") or "not an image".
// Only a character device (/dev/null) is read to see if it is empty: a
// FIFO's byte would be lost to the reader after this one.
bool readable(const char *path, char *err, size_t err_size)
{
    std::FILE *f = std::fopen(path, "rb");
    if (f == nullptr) {
        say(err, err_size, "%s: cannot read: %s", path, std::strerror(errno));
        return false;
    }
    struct stat st;
    const char *bad = nullptr;
    if (fstat(fileno(f), &st) != 0)
        bad = std::strerror(errno);
    else if (S_ISDIR(st.st_mode))
        bad = "is a directory, not a file";
    else if (S_ISREG(st.st_mode) ? st.st_size == 0 : S_ISCHR(st.st_mode) && getc(f) == EOF)
        bad = "is empty";
    std::fclose(f);
    if (bad != nullptr)
        say(err, err_size, "%s: %s", path, bad);
    return bad == nullptr;
}

// Why FileStorage could not open path, for the user: its parser's
// "FILE(LINE): what" (in the exception's func in OpenCV 4.6, in err in
// others), else only that it is no FileStorage text (OpenCV's own words for
// that are "Input file is invalid" and the like).
void say_not_storage(const cv::Exception &e, const char *path, const char *what, char *err,
                     size_t err_size)
{
    if (e.code == cv::Error::StsParseError)
        say(err, err_size, "%s: not a valid %s (YAML, XML or JSON): %s", path, what,
            (e.func.find(path) != std::string::npos ? e.func : e.err).c_str());
    else
        say(err, err_size, "%s: not a %s (OpenCV FileStorage YAML, XML or JSON)", path, what);
}

cv::Mat mat_of(const double *a, int rows, int cols)
{
    return cv::Mat(rows, cols, CV_64F, const_cast<double *>(a)).clone();
}

void copy_out(const cv::Mat &m, double *a, int count)
{
    cv::Mat d;
    m.convertTo(d, CV_64F);
    d = d.reshape(1, 1);
    for (int i = 0; i < count; i++)
        a[i] = d.at<double>(0, i);
}

std::vector<cv::Point3f> board_points(int cols, int rows, double square)
{
    std::vector<cv::Point3f> p;
    for (int j = 0; j < rows; j++)
        for (int i = 0; i < cols; i++)
            p.emplace_back((float)(i * square), (float)(j * square), 0.0f);
    return p;
}

std::vector<std::vector<cv::Point2f>> views_of(const float *corners, size_t n, int per_view)
{
    std::vector<std::vector<cv::Point2f>> v(n);
    for (size_t k = 0; k < n; k++)
        for (int i = 0; i < per_view; i++)
            v[k].emplace_back(corners[(k * (size_t)per_view + (size_t)i) * 2],
                              corners[(k * (size_t)per_view + (size_t)i) * 2 + 1]);
    return v;
}

} // namespace

extern "C" int hx_vision_find_board(const char *path, int cols, int rows, float *corners_px,
                                    int *width, int *height, char *err, size_t err_size)
{
    if (path == nullptr || corners_px == nullptr || cols < 2 || rows < 2) {
        say(err, err_size, "find_board: bad arguments");
        return HX_EINVAL;
    }
    // Ask the OS first: its reason is clearer than imread's empty result,
    // and OpenCV would also log a warning of its own.
    if (!readable(path, err, err_size))
        return HX_CALIB_EIO;
    if (hx_host_jpeg_cut_short(path)) {
        say(err, err_size, "%s: cannot read the image: a JPEG cut short (it has no end-of-image "
                           "marker)", path);
        return HX_CALIB_EIO;
    }
    cv::Mat img;
    try {
        img = cv::imread(path, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception &e) {
        img.release();
    }
    if (img.empty()) {
        say(err, err_size, "%s: cannot read the image (not an image format OpenCV reads)",
            path);
        return HX_CALIB_EIO;
    }
    if (width != nullptr)
        *width = img.cols;
    if (height != nullptr)
        *height = img.rows;
    std::vector<cv::Point2f> c;
    bool found = cv::findChessboardCorners(img, cv::Size(cols, rows), c,
                                           cv::CALIB_CB_ADAPTIVE_THRESH |
                                               cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!found || c.size() != (size_t)cols * (size_t)rows) {
        say(err, err_size, "%s: no %dx%d board found", path, cols, rows);
        return HX_CALIB_ENOBOARD;
    }
    // cornerSubPix's window must stay inside the four squares that meet at
    // the corner: a window reaching the neighbouring corners pulls the
    // estimate off by tenths of a px (OpenCV's sample uses a fixed 23x23 px
    // window, too big for the ~21 px squares of its own images: 0.44 px RMS
    // against 0.20 px with this choice).  Half-size 0.3 of the smallest
    // corner spacing, clamped to [2, 11] px.
    double spacing = 1e9;
    for (int j = 0; j < rows; j++)
        for (int i = 0; i < cols; i++) {
            const cv::Point2f p = c[(size_t)(j * cols + i)];
            if (i + 1 < cols)
                spacing = std::min(spacing, (double)cv::norm(c[(size_t)(j * cols + i + 1)] - p));
            if (j + 1 < rows)
                spacing = std::min(spacing, (double)cv::norm(c[(size_t)((j + 1) * cols + i)] - p));
        }
    const int hw = std::max(2, std::min(11, (int)std::lround(0.3 * spacing)));
    cv::cornerSubPix(img, c, cv::Size(hw, hw), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-3));
    for (size_t i = 0; i < c.size(); i++) {
        corners_px[2 * i] = c[i].x;
        corners_px[2 * i + 1] = c[i].y;
    }
    return HX_OK;
}

extern "C" int hx_calib_cv_calibrate(const hx_vision_calib_config *cfg, const float *corners_l,
                                     const float *corners_r, size_t n, int width, int height,
                                     hx_vision_calib *out, char *err, size_t err_size)
{
    const int per_view = cfg->board_cols * cfg->board_rows;
    std::vector<std::vector<cv::Point3f>> obj(n, board_points(cfg->board_cols, cfg->board_rows,
                                                              cfg->square_mm));
    std::vector<std::vector<cv::Point2f>> img[2] = {views_of(corners_l, n, per_view),
                                                    views_of(corners_r, n, per_view)};
    const cv::Size size(width, height);
    const int k3 = cfg->fix_k3 ? cv::CALIB_FIX_K3 : 0;
    try {
        cv::Mat K[2], D[2];
        for (int s = 0; s < 2; s++) {
            std::vector<cv::Mat> rv, tv;
            cv::calibrateCamera(obj, img[s], size, K[s], D[s], rv, tv, k3);
        }
        cv::Mat R, T, E, F;
        const int flags = (cfg->fix_intrinsic ? cv::CALIB_FIX_INTRINSIC
                                              : cv::CALIB_USE_INTRINSIC_GUESS) | k3;
        out->rms_px = cv::stereoCalibrate(
            obj, img[0], img[1], K[0], D[0], K[1], D[1], size, R, T, E, F, flags,
            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-8));
        cv::Mat R1, R2, P1, P2, Q;
        cv::stereoRectify(K[0], D[0], K[1], D[1], size, R, T, R1, R2, P1, P2, Q,
                          cv::CALIB_ZERO_DISPARITY, cfg->alpha, size);
        out->image_width = width;
        out->image_height = height;
        out->square_mm = cfg->square_mm;
        for (int s = 0; s < 2; s++) {
            copy_out(K[s], out->K[s], 9);
            out->n_dist[s] = (int)D[s].total();
            copy_out(D[s], out->D[s], out->n_dist[s]);
        }
        copy_out(R, out->R, 9);
        copy_out(T, out->T, 3);
        copy_out(E, out->E, 9);
        copy_out(F, out->F, 9);
        copy_out(R1, out->Rr[0], 9);
        copy_out(R2, out->Rr[1], 9);
        copy_out(P1, out->P[0], 12);
        copy_out(P2, out->P[1], 12);
        copy_out(Q, out->Q, 16);
    } catch (const cv::Exception &e) {
        say(err, err_size, "calibration failed in OpenCV: %s", e.what());
        return HX_EDEGENERATE;
    }
    return HX_OK;
}

extern "C" int hx_calib_cv_undistort(const double K[9], const double *D, int n_dist,
                                     const double *R, const double *P, const float *in_px,
                                     size_t n, float *out_px)
{
    if (n == 0)
        return HX_OK;
    std::vector<cv::Point2f> src(n), dst;
    for (size_t i = 0; i < n; i++)
        src[i] = cv::Point2f(in_px[2 * i], in_px[2 * i + 1]);
    cv::Mat Km = mat_of(K, 3, 3), Dm = mat_of(D, 1, n_dist);
    cv::Mat Rm = R != nullptr ? mat_of(R, 3, 3) : cv::Mat();
    cv::Mat Pm = P != nullptr ? mat_of(P, 3, 4) : Km;
    try {
        // The default 5 fixed-point iterations leave tenths of a pixel at
        // the corners of a wide lens; iterate to convergence instead.
        cv::undistortPoints(src, dst, Km, Dm, Rm, Pm,
                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                             100, 1e-12));
    } catch (const cv::Exception &) {
        return HX_EINVAL;
    }
    for (size_t i = 0; i < n; i++) {
        out_px[2 * i] = dst[i].x;
        out_px[2 * i + 1] = dst[i].y;
    }
    return HX_OK;
}

extern "C" int hx_calib_cv_yaml(const hx_vision_calib *c, char **text, char *err,
                                size_t err_size)
{
    /* Made in memory: FileStorage does not report a failed write (a full
     * disk leaves an empty file behind an OK), so the caller writes the
     * text, every step checked. */
    std::string yaml;
    try {
        cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                        cv::FileStorage::FORMAT_YAML);
        fs.writeComment("hexavis stereo calibration. x_r = R x_l + T; "
                        "lengths in length_unit; rectified with CALIB_ZERO_DISPARITY.");
        fs << "image_width" << c->image_width << "image_height" << c->image_height;
        fs << "square_mm" << c->square_mm;
        fs << "length_unit" << (c->length_unit == HX_VISION_LENGTH_MM ? "mm" : "squares");
        fs << "K1" << mat_of(c->K[0], 3, 3) << "D1" << mat_of(c->D[0], 1, c->n_dist[0]);
        fs << "K2" << mat_of(c->K[1], 3, 3) << "D2" << mat_of(c->D[1], 1, c->n_dist[1]);
        fs << "R" << mat_of(c->R, 3, 3) << "T" << mat_of(c->T, 3, 1);
        fs << "E" << mat_of(c->E, 3, 3) << "F" << mat_of(c->F, 3, 3);
        fs << "R1" << mat_of(c->Rr[0], 3, 3) << "R2" << mat_of(c->Rr[1], 3, 3);
        fs << "P1" << mat_of(c->P[0], 3, 4) << "P2" << mat_of(c->P[1], 3, 4);
        fs << "Q" << mat_of(c->Q, 4, 4);
        fs << "rms_px" << c->rms_px << "epipolar_px" << c->epipolar_px;
        yaml = fs.releaseAndGetString();
    } catch (const cv::Exception &e) {
        say(err, err_size, "cannot make the YAML: %s", e.what());
        return HX_CALIB_EIO;
    }
    char *buf = static_cast<char *>(std::malloc(yaml.size() + 1));
    if (buf == nullptr) {
        say(err, err_size, "out of memory");
        return HX_ENOSPC;
    }
    std::memcpy(buf, yaml.c_str(), yaml.size() + 1);
    *text = buf;
    return HX_OK;
}

namespace {

// v for a message: a NaN without the sign OpenCV's ".nan" reads with ("-nan").
double shown(double v)
{
    return std::isnan(v) ? std::fabs(v) : v;
}

// HX_OK when the n entries read into a are finite, else HX_CALIB_EVALUE
// naming the first that is not: [row][col] of a matrix of cols columns, or
// [i] of a vector (cols 0).
int check_finite(const char *path, const char *key, const double *a, int n, int cols, char *err,
                 size_t err_size)
{
    for (int i = 0; i < n; i++)
        if (!std::isfinite(a[i])) {
            char entry[32];
            if (cols > 0)
                std::snprintf(entry, sizeof entry, "[%d][%d]", i / cols, i % cols);
            else
                std::snprintf(entry, sizeof entry, "[%d]", i);
            say(err, err_size, "%s: key '%s' entry %s is %g, not a finite number", path, key,
                entry, shown(a[i]));
            return HX_CALIB_EVALUE;
        }
    return HX_OK;
}

// The matrix under key into m: HX_OK, or why not in err.
int read_node(const cv::FileStorage &fs, const char *path, const char *key, cv::Mat &m,
              char *err, size_t err_size)
{
    cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) {
        say(err, err_size, "%s: key '%s' is missing", path, key);
        return HX_CALIB_EKEY;
    }
    try {
        node >> m;
    } catch (const cv::Exception &) {
        m.release();
    }
    if (m.empty()) {
        say(err, err_size, "%s: key '%s' is not a matrix", path, key);
        return HX_CALIB_EIO;
    }
    return HX_OK;
}

int read_mat(const cv::FileStorage &fs, const char *path, const char *key, int rows, int cols,
             double *a, char *err, size_t err_size)
{
    cv::Mat m;
    int rc = read_node(fs, path, key, m, err, err_size);
    if (rc != HX_OK)
        return rc;
    if (m.rows != rows || m.cols != cols) {
        say(err, err_size, "%s: key '%s' is %dx%d, expected %dx%d", path, key, m.rows, m.cols,
            rows, cols);
        return HX_CALIB_ESIZE;
    }
    copy_out(m, a, rows * cols);
    return check_finite(path, key, a, rows * cols, cols, err, err_size);
}

// Distortion coefficients, a row or a column of a length one of OpenCV's
// lens models has (undistortPoints asserts on any other, frame after frame).
int read_dist(const cv::FileStorage &fs, const char *path, const char *key, double *a,
              int *count, char *err, size_t err_size)
{
    cv::Mat m;
    int rc = read_node(fs, path, key, m, err, err_size);
    if (rc != HX_OK)
        return rc;
    const int n = (int)m.total();
    if (m.rows != 1 && m.cols != 1) {
        say(err, err_size, "%s: key '%s' is %dx%d, expected a row or a column", path, key,
            m.rows, m.cols);
        return HX_CALIB_ESIZE;
    }
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
        say(err, err_size, "%s: key '%s' has %d coefficients, expected 4, 5, 8, 12 or 14", path,
            key, n);
        return HX_CALIB_ESIZE;
    }
    copy_out(m, a, n);
    rc = check_finite(path, key, a, n, 0, err, err_size);
    if (rc != HX_OK)
        return rc;
    *count = n;
    return HX_OK;
}

int read_num(const cv::FileStorage &fs, const char *path, const char *key, bool required,
             double *v, char *err, size_t err_size)
{
    cv::FileNode node = fs[key];
    if (node.empty() || node.isNone()) {
        if (!required)
            return HX_OK;
        say(err, err_size, "%s: key '%s' is missing", path, key);
        return HX_CALIB_EKEY;
    }
    if (!node.isReal() && !node.isInt()) {
        say(err, err_size, "%s: key '%s' is not a number", path, key);
        return HX_CALIB_EIO;
    }
    *v = (double)node;
    return HX_OK;
}

// HX_OK when v is good, else HX_CALIB_EVALUE with "FILE: key 'KEY' is V: must".
int check_num(const char *path, const char *key, double v, bool good, const char *must,
              char *err, size_t err_size)
{
    if (good)
        return HX_OK;
    say(err, err_size, "%s: key '%s' is %g: %s", path, key, shown(v), must);
    return HX_CALIB_EVALUE;
}

// Whole px, as the images were: 640.9 is no size, and would be cut to 640.
bool image_size(double v)
{
    return v >= 1.0 && v < 1e6 && v == std::floor(v);
}

// A fit error: NaN (unknown, as in hx-render's sets), else a distance.
bool fit_px(double v)
{
    return std::isnan(v) || (v >= 0.0 && std::isfinite(v));
}

} // namespace

extern "C" int hx_calib_cv_read(const char *path, hx_vision_calib *c, bool *unit_given,
                                char *err, size_t err_size)
{
    if (!readable(path, err, err_size))
        return HX_CALIB_EIO;
    cv::FileStorage fs;
    try {
        if (!fs.open(path, cv::FileStorage::READ)) {
            say(err, err_size, "%s: cannot open for reading", path);
            return HX_CALIB_EIO;
        }
    } catch (const cv::Exception &e) {
        say_not_storage(e, path, "calibration file", err, err_size);
        return HX_CALIB_EIO;
    }
    double w = 0.0, h = 0.0;
    c->square_mm = 1.0;
    c->rms_px = NAN;
    c->epipolar_px = NAN;
    int rc;
    if ((rc = read_num(fs, path, "image_width", true, &w, err, err_size)) != HX_OK ||
        (rc = read_num(fs, path, "image_height", true, &h, err, err_size)) != HX_OK ||
        (rc = read_num(fs, path, "square_mm", false, &c->square_mm, err, err_size)) != HX_OK ||
        (rc = read_num(fs, path, "rms_px", false, &c->rms_px, err, err_size)) != HX_OK ||
        (rc = read_num(fs, path, "epipolar_px", false, &c->epipolar_px, err, err_size)) !=
            HX_OK ||
        (rc = read_mat(fs, path, "K1", 3, 3, c->K[0], err, err_size)) != HX_OK ||
        (rc = read_dist(fs, path, "D1", c->D[0], &c->n_dist[0], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "K2", 3, 3, c->K[1], err, err_size)) != HX_OK ||
        (rc = read_dist(fs, path, "D2", c->D[1], &c->n_dist[1], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "R", 3, 3, c->R, err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "T", 3, 1, c->T, err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "E", 3, 3, c->E, err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "F", 3, 3, c->F, err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "R1", 3, 3, c->Rr[0], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "R2", 3, 3, c->Rr[1], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "P1", 3, 4, c->P[0], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "P2", 3, 4, c->P[1], err, err_size)) != HX_OK ||
        (rc = read_mat(fs, path, "Q", 4, 4, c->Q, err, err_size)) != HX_OK ||
        (rc = check_num(path, "image_width", w, image_size(w),
                        "the width must be a whole number of px, 1 to 999999", err,
                        err_size)) != HX_OK ||
        (rc = check_num(path, "image_height", h, image_size(h),
                        "the height must be a whole number of px, 1 to 999999", err,
                        err_size)) != HX_OK ||
        (rc = check_num(path, "square_mm", c->square_mm,
                        c->square_mm > 0.0 && std::isfinite(c->square_mm),
                        "a square's side must be a positive number of mm", err, err_size)) !=
            HX_OK ||
        (rc = check_num(path, "rms_px", c->rms_px, fit_px(c->rms_px),
                        "an error must be >= 0 px, or .nan when unknown", err, err_size)) !=
            HX_OK ||
        (rc = check_num(path, "epipolar_px", c->epipolar_px, fit_px(c->epipolar_px),
                        "an error must be >= 0 px, or .nan when unknown", err, err_size)) !=
            HX_OK)
        return rc;
    cv::FileNode unit = fs["length_unit"];
    *unit_given = !unit.empty() && !unit.isNone();
    if (*unit_given) {
        const std::string u = unit.isString() ? (std::string)unit : std::string();
        if (u != "mm" && u != "squares") {
            say(err, err_size, "%s: key 'length_unit' is %s%s%s, expected mm or squares", path,
                unit.isString() ? "'" : "not a word", u.c_str(), unit.isString() ? "'" : "");
            return HX_CALIB_EIO;
        }
        c->length_unit = u == "mm" ? HX_VISION_LENGTH_MM : HX_VISION_LENGTH_SQUARES;
    }
    // A D of fewer than HX_VISION_MAX_DIST coefficients is zero-padded.
    for (int s = 0; s < 2; s++)
        for (int i = c->n_dist[s]; i < HX_VISION_MAX_DIST; i++)
            c->D[s][i] = 0.0;
    c->image_width = (int)w;
    c->image_height = (int)h;
    return HX_OK;
}

extern "C" int hx_vision_render_board(const char *path, const hx_vision_render_view *v,
                                      int cols, int rows, double square, char *err,
                                      size_t err_size)
{
    if (path == nullptr || v == nullptr || cols < 2 || rows < 2 || !(square > 0.0) ||
        v->width < 16 || v->height < 16) {
        say(err, err_size, "render_board: bad arguments");
        return HX_EINVAL;
    }
    // Supersample 4x for clean anti-aliasing, then reduce: a box filter of
    // the 4x image is the area coverage of each pixel.
    const int ss = 4;
    const int seg = 16; // segments per square edge, so distorted edges curve
    cv::Mat big(v->height * ss, v->width * ss, CV_8UC1, cv::Scalar(255));
    cv::Mat K = mat_of(v->K, 3, 3), D = mat_of(v->D, 1, 5);
    cv::Mat rvec, tvec = mat_of(v->t, 3, 1);
    // Squares (i, j) for i in [-1, cols-1], j in [-1, rows-1]: corner (0,0)
    // of the inner grid is where squares (-1,-1), (0,-1), (-1,0), (0,0) meet.
    // Everything else is white page, the quiet zone the detector needs.
    try {
        cv::Rodrigues(mat_of(v->R, 3, 3), rvec);
        for (int j = -1; j < rows; j++)
            for (int i = -1; i < cols; i++) {
                if (((i + j) & 1) != 0)
                    continue; // white square
                std::vector<cv::Point3f> outline;
                const double x0 = i * square, y0 = j * square;
                for (int k = 0; k < seg; k++)
                    outline.emplace_back((float)(x0 + square * k / seg), (float)y0, 0.0f);
                for (int k = 0; k < seg; k++)
                    outline.emplace_back((float)(x0 + square), (float)(y0 + square * k / seg),
                                         0.0f);
                for (int k = 0; k < seg; k++)
                    outline.emplace_back((float)(x0 + square - square * k / seg),
                                         (float)(y0 + square), 0.0f);
                for (int k = 0; k < seg; k++)
                    outline.emplace_back((float)x0, (float)(y0 + square - square * k / seg),
                                         0.0f);
                std::vector<cv::Point2f> img;
                cv::projectPoints(outline, rvec, tvec, K, D, img);
                std::vector<cv::Point> poly;
                const int shift = 4; // fixed-point sub-pixel vertices
                for (const auto &p : img)
                    poly.emplace_back(
                        (int)std::lround(((double)p.x + 0.5) * ss * (1 << shift) -
                                         0.5 * (1 << shift)),
                        (int)std::lround(((double)p.y + 0.5) * ss * (1 << shift) -
                                         0.5 * (1 << shift)));
                const cv::Point *pts = poly.data();
                int npts = (int)poly.size();
                cv::fillPoly(big, &pts, &npts, 1, cv::Scalar(0), cv::LINE_8, shift);
            }
        cv::Mat small;
        cv::resize(big, small, cv::Size(v->width, v->height), 0, 0, cv::INTER_AREA);
        // Real lenses and sensors blur an edge over about a pixel.
        cv::GaussianBlur(small, small, cv::Size(0, 0), 0.7);
        // Keep the black squares off 0 and the page off 255, as in a photo.
        small.convertTo(small, CV_8U, 0.75, 30.0);
        if (!cv::imwrite(path, small)) {
            say(err, err_size, "%s: cannot write the image", path);
            return HX_CALIB_EIO;
        }
    } catch (const cv::Exception &e) {
        say(err, err_size, "%s: cannot render: %s", path, e.what());
        return HX_CALIB_EIO;
    }
    return HX_OK;
}

extern "C" int hx_vision_read_imagelist(const char *path, char ***names, size_t *n,
                                          char *err, size_t err_size)
{
    *names = nullptr;
    *n = 0;
    std::vector<std::string> list;
    if (!readable(path, err, err_size))
        return HX_CALIB_EIO;
    try {
        cv::FileStorage fs(path, cv::FileStorage::READ);
        if (!fs.isOpened()) {
            say(err, err_size, "%s: cannot open the image list", path);
            return HX_CALIB_EIO;
        }
        cv::FileNode node = fs["imagelist"];
        if (node.empty() || node.type() != cv::FileNode::SEQ) {
            say(err, err_size, "%s: key 'imagelist' is missing or not a sequence", path);
            return HX_CALIB_EKEY;
        }
        // A number reads as "" (and would be named as the image ""), so
        // every entry must be a string, and not an empty one.
        for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it) {
            const std::string name = (*it).isString() ? (std::string)*it : std::string();
            if (name.empty()) {
                say(err, err_size, "%s: key 'imagelist' entry [%zu] is %s, not a file name",
                    path, list.size(), (*it).isString() ? "''" : "not a string");
                return HX_CALIB_EIO;
            }
            list.push_back(name);
        }
    } catch (const cv::Exception &e) {
        say_not_storage(e, path, "image list", err, err_size);
        return HX_CALIB_EIO;
    }
    char **out = static_cast<char **>(std::calloc(list.size() + 1, sizeof *out));
    if (out == nullptr)
        return HX_ENOSPC;
    for (size_t i = 0; i < list.size(); i++) {
        out[i] = static_cast<char *>(std::malloc(list[i].size() + 1));
        if (out[i] == nullptr) {
            for (size_t j = 0; j < i; j++)
                std::free(out[j]);
            std::free(out);
            return HX_ENOSPC;
        }
        std::memcpy(out[i], list[i].c_str(), list[i].size() + 1);
    }
    *names = out;
    *n = list.size();
    return HX_OK;
}
