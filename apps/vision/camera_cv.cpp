// The camera drivers of apps/vision/camera.h: image files and OpenCV
// VideoCapture behind hal/camera.h.
#include "camera.h"

#include "hexavis/drivers/host_file.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace fs = std::filesystem;

namespace {

uint64_t mono_ns()
{
    // steady_clock is CLOCK_MONOTONIC with libstdc++ on Linux, the clock of
    // hx_clock_now_ns().
    return (uint64_t)std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// Bring whatever a decoder or device produced to 8-bit BGR.
bool to_bgr8(const cv::Mat &in, cv::Mat &out)
{
    if (in.empty())
        return false;
    cv::Mat m8;
    if (in.depth() == CV_8U)
        m8 = in;
    else if (in.depth() == CV_16U)
        in.convertTo(m8, CV_8U, 1.0 / 257.0);
    else
        return false;
    if (m8.channels() == 3)
        out = m8;
    else if (m8.channels() == 1)
        cv::cvtColor(m8, out, cv::COLOR_GRAY2BGR);
    else if (m8.channels() == 4)
        cv::cvtColor(m8, out, cv::COLOR_BGRA2BGR);
    else
        return false;
    return true;
}

// Hand a BGR8 Mat to the caller as the image's owner asks.
int deliver(const cv::Mat &m, hx_image *img, uint64_t t_ns)
{
    const uint32_t w = (uint32_t)m.cols, h = (uint32_t)m.rows;
    if (img->owner == HX_IMAGE_CALLER) {
        if (img->data == NULL)
            return -EINVAL;
        const size_t row = (size_t)w * 3u;
        if (img->capacity_bytes < row * h)
            return -ENOSPC;
        for (uint32_t y = 0; y < h; y++)
            std::memcpy(img->data + row * y, m.ptr(y), row);
        img->stride_bytes = (uint32_t)row;
    } else {
        img->data = const_cast<uint8_t *>(m.ptr());
        img->stride_bytes = (uint32_t)m.step[0];
        img->capacity_bytes = 0;
    }
    img->width_px = w;
    img->height_px = h;
    img->format = HX_PIXEL_BGR8;
    img->timestamp_ns = t_ns;
    return 0;
}

void set_error(std::string &dst, const std::string &what) { dst = what; }

int copy_error(const std::string &src, char *text, size_t size)
{
    std::snprintf(text, size, "%s", src.c_str());
    return 0;
}

// ---------------------------------------------------------------- files

bool is_image_name(const fs::path &p)
{
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return (char)std::tolower(c); });
    return e == ".png" || e == ".jpg" || e == ".jpeg";
}

struct files_state {
    std::vector<std::string> left, right;
    size_t next = 0;
    int width = 0, height = 0;
    cv::Mat img[2];
    bool first_loaded = false;
    std::string error;
};

struct files_dev {
    hx_camera dev;
    void *impl;
};

files_state *fstate(hx_camera *dev) { return (files_state *)((hx_camera_files *)dev)->impl; }

// -ENOENT, or 0 with the sorted image list of a directory (or the file itself).
int list_source(const char *src, std::vector<std::string> &out, std::string &err)
{
    std::error_code ec;
    fs::path p(src);
    if (!fs::exists(p, ec)) {
        set_error(err, std::string(src) + ": no such file or directory");
        return -ENOENT;
    }
    if (fs::is_directory(p, ec)) {
        for (const auto &e : fs::directory_iterator(p, ec))
            if (e.is_regular_file(ec) && is_image_name(e.path()))
                out.push_back(e.path().string());
        if (ec) {
            set_error(err, std::string(src) + ": " + ec.message());
            return -EIO;
        }
        std::sort(out.begin(), out.end());
        if (out.empty()) {
            set_error(err, std::string(src) + ": no *.png, *.jpg or *.jpeg image in the directory");
            return -ENOENT;
        }
    } else {
        out.push_back(p.string());
    }
    return 0;
}

int files_load(files_state *s, size_t i)
{
    const std::string *names[2] = {&s->left[i], &s->right[i]};
    for (int k = 0; k < 2; k++) {
        std::error_code ec;
        if (!fs::exists(*names[k], ec)) {
            set_error(s->error, *names[k] + ": no such file");
            return -EIO;
        }
        if (hx_host_jpeg_cut_short(names[k]->c_str())) {
            set_error(s->error, *names[k] + ": cannot read the image: a JPEG cut short (it has no "
                                            "end-of-image marker)");
            return -EIO;
        }
        cv::Mat raw = cv::imread(*names[k], cv::IMREAD_UNCHANGED);
        if (!to_bgr8(raw, s->img[k])) {
            set_error(s->error, *names[k] + ": cannot read or decode the image");
            return -EIO;
        }
    }
    if (s->img[0].size() != s->img[1].size()) {
        set_error(s->error, s->left[i] + " and " + s->right[i] + ": images differ in size (" +
                                std::to_string(s->img[0].cols) + "x" + std::to_string(s->img[0].rows) +
                                " vs " + std::to_string(s->img[1].cols) + "x" +
                                std::to_string(s->img[1].rows) + ")");
        return -EPROTO;
    }
    return 0;
}

int files_open(hx_camera *dev, const char *left, const char *right)
{
    hx_camera_files *d = (hx_camera_files *)dev;
    // A failed open keeps its state only so its error stays readable: it is
    // not "already open", and a new open replaces it.
    if (d->impl != NULL && ((files_state *)d->impl)->left.empty()) {
        delete (files_state *)d->impl;
        d->impl = NULL;
    }
    if (d->impl != NULL)
        return -EALREADY;
    files_state *s = new (std::nothrow) files_state();
    if (s == NULL)
        return -ENOMEM;
    d->impl = s;
    int rc = list_source(left, s->left, s->error);
    if (rc == 0)
        rc = list_source(right, s->right, s->error);
    if (rc == 0 && s->left.size() != s->right.size()) {
        set_error(s->error, std::string(left) + " holds " + std::to_string(s->left.size()) +
                                " images, " + right + " " + std::to_string(s->right.size()));
        rc = -EPROTO;
    }
    if (rc == 0)
        rc = files_load(s, 0);
    if (rc != 0) {
        // Keep the error text readable after a failed open: the state stays
        // allocated but marked unusable (left empty) until close.
        s->left.clear();
        s->right.clear();
        return rc;
    }
    s->width = s->img[0].cols;
    s->height = s->img[0].rows;
    s->first_loaded = true;
    return 0;
}

int files_close(hx_camera *dev)
{
    hx_camera_files *d = (hx_camera_files *)dev;
    delete (files_state *)d->impl;
    d->impl = NULL;
    return 0;
}

int files_grab(hx_camera *dev, hx_stereo_frame *frame, int64_t timeout_us)
{
    (void)timeout_us;
    files_state *s = fstate(dev);
    if (s == NULL || s->left.empty())
        return -EBADF;
    if (s->next >= s->left.size())
        return -ENODATA;
    if (!(s->next == 0 && s->first_loaded)) {
        int rc = files_load(s, s->next);
        if (rc != 0)
            return rc;
        if (s->img[0].cols != s->width || s->img[0].rows != s->height) {
            set_error(s->error, s->left[s->next] + ": size differs from the first image of the sequence");
            return -EPROTO;
        }
    }
    s->first_loaded = false;
    const uint64_t t = mono_ns();
    int rc = deliver(s->img[0], &frame->left, t);
    if (rc == 0)
        rc = deliver(s->img[1], &frame->right, t);
    if (rc != 0)
        return rc;
    frame->sequence = s->next++;
    s->error.clear();
    return 0;
}

int files_format(hx_camera *dev, hx_camera_format *fmt)
{
    files_state *s = fstate(dev);
    if (s == NULL || s->left.empty())
        return -EBADF;
    fmt->width_px = (uint32_t)s->width;
    fmt->height_px = (uint32_t)s->height;
    fmt->format = HX_PIXEL_BGR8;
    return 0;
}

int files_last_error(hx_camera *dev, char *text, size_t size)
{
    files_state *s = fstate(dev);
    return copy_error(s != NULL ? s->error : std::string(), text, size);
}

const hx_camera_ops files_ops = {files_open, files_close, files_grab, files_format, files_last_error};

// ---------------------------------------------------------------- VideoCapture

struct cv_state {
    cv::VideoCapture cap[2];
    cv::Mat img[2];
    std::string name[2];
    int width = 0, height = 0;
    uint64_t sequence = 0;
    bool ok = false;
    bool recording[2] = {false, false}; /* a file source: running out is the end */
    std::string error;
};

cv_state *cstate(hx_camera *dev) { return (cv_state *)((hx_camera_cv *)dev)->impl; }

bool all_digits(const char *s)
{
    if (*s == '\0')
        return false;
    for (; *s; s++)
        if (*s < '0' || *s > '9')
            return false;
    return true;
}

int cv_open(hx_camera *dev, const char *left, const char *right)
{
    hx_camera_cv *d = (hx_camera_cv *)dev;
    if (d->impl != NULL && !((cv_state *)d->impl)->ok) {
        delete (cv_state *)d->impl;
        d->impl = NULL;
    }
    if (d->impl != NULL)
        return -EALREADY;
    cv_state *s = new (std::nothrow) cv_state();
    if (s == NULL)
        return -ENOMEM;
    d->impl = s;
    const char *src[2] = {left, right};
    for (int k = 0; k < 2; k++) {
        s->name[k] = src[k];
        // Indices and /dev paths are V4L2 devices; anything else is a
        // recording: an image sequence "dir/img_%03d.png" (CAP_IMAGES) or a
        // video file (FFmpeg).  Naming the back end keeps OpenCV from
        // probing every camera library (gphoto2's USB scan) on each open.
        bool device = all_digits(src[k]) || std::strncmp(src[k], "/dev/", 5) == 0;
        s->recording[k] = !device;
        int backend = device ? cv::CAP_V4L2
                      : std::strchr(src[k], '%') != NULL ? cv::CAP_IMAGES : cv::CAP_FFMPEG;
        bool opened = all_digits(src[k]) ? s->cap[k].open(std::atoi(src[k]), backend)
                                         : s->cap[k].open(src[k], backend);
        if (!opened) {
            std::error_code ec;
            bool exists = all_digits(src[k]) || fs::exists(src[k], ec);
            set_error(s->error, s->name[k] + (device ? ": cannot open as a V4L2 capture device"
                                                     : ": cannot open as a video or image sequence"));
            return exists || !device ? -ENODEV : -ENOENT;
        }
        if (d->cfg.width_px > 0u)
            s->cap[k].set(cv::CAP_PROP_FRAME_WIDTH, (double)d->cfg.width_px);
        if (d->cfg.height_px > 0u)
            s->cap[k].set(cv::CAP_PROP_FRAME_HEIGHT, (double)d->cfg.height_px);
        if (d->cfg.fps > 0.0f)
            s->cap[k].set(cv::CAP_PROP_FPS, (double)d->cfg.fps);
    }
    int w[2], h[2];
    for (int k = 0; k < 2; k++) {
        w[k] = (int)s->cap[k].get(cv::CAP_PROP_FRAME_WIDTH);
        h[k] = (int)s->cap[k].get(cv::CAP_PROP_FRAME_HEIGHT);
    }
    if (w[0] != w[1] || h[0] != h[1] || w[0] <= 0 || h[0] <= 0) {
        set_error(s->error, s->name[0] + " and " + s->name[1] + ": frame sizes differ or are unknown");
        return -EPROTO;
    }
    s->width = w[0];
    s->height = h[0];
    s->ok = true;
    return 0;
}

int cv_close(hx_camera *dev)
{
    hx_camera_cv *d = (hx_camera_cv *)dev;
    delete (cv_state *)d->impl;
    d->impl = NULL;
    return 0;
}

int cv_grab(hx_camera *dev, hx_stereo_frame *frame, int64_t timeout_us)
{
    (void)timeout_us;
    cv_state *s = cstate(dev);
    if (s == NULL || !s->ok)
        return -EBADF;
    uint64_t t[2];
    // Both grabs first, back to back: the decode in retrieve() is what takes
    // time, and it must not sit between the two exposures being latched.
    for (int k = 0; k < 2; k++) {
        if (!s->cap[k].grab()) {
            if (s->recording[k]) {
                set_error(s->error, s->name[k] + ": end of the recording");
                return -ENODATA;
            }
            set_error(s->error, s->name[k] + ": grab failed (device stopped delivering)");
            return -EIO;
        }
        t[k] = mono_ns();
    }
    for (int k = 0; k < 2; k++) {
        cv::Mat raw;
        if (!s->cap[k].retrieve(raw) || !to_bgr8(raw, s->img[k])) {
            set_error(s->error, s->name[k] + ": retrieve failed");
            return -EIO;
        }
        if (s->img[k].cols != s->width || s->img[k].rows != s->height) {
            set_error(s->error, s->name[k] + ": frame size changed");
            return -EPROTO;
        }
    }
    int rc = deliver(s->img[0], &frame->left, t[0]);
    if (rc == 0)
        rc = deliver(s->img[1], &frame->right, t[1]);
    if (rc != 0)
        return rc;
    frame->sequence = s->sequence++;
    s->error.clear();
    return 0;
}

int cv_format(hx_camera *dev, hx_camera_format *fmt)
{
    cv_state *s = cstate(dev);
    if (s == NULL || !s->ok)
        return -EBADF;
    fmt->width_px = (uint32_t)s->width;
    fmt->height_px = (uint32_t)s->height;
    fmt->format = HX_PIXEL_BGR8;
    return 0;
}

int cv_last_error(hx_camera *dev, char *text, size_t size)
{
    cv_state *s = cstate(dev);
    return copy_error(s != NULL ? s->error : std::string(), text, size);
}

const hx_camera_ops cv_ops = {cv_open, cv_close, cv_grab, cv_format, cv_last_error};

} // namespace

extern "C" void hx_camera_files_init(hx_camera_files *dev)
{
    dev->dev.ops = &files_ops;
    dev->impl = NULL;
}

extern "C" size_t hx_camera_files_count(const hx_camera_files *dev)
{
    const files_state *s = (const files_state *)dev->impl;
    return s != NULL ? s->left.size() : 0u;
}

extern "C" int hx_camera_files_names(const hx_camera_files *dev, uint64_t sequence,
                                     const char **left, const char **right)
{
    const files_state *s = (const files_state *)dev->impl;
    if (s == NULL || s->left.empty())
        return -EBADF;
    if (sequence >= s->left.size())
        return -ERANGE;
    *left = s->left[sequence].c_str();
    *right = s->right[sequence].c_str();
    return 0;
}

extern "C" void hx_camera_cv_init(hx_camera_cv *dev, const hx_camera_cv_config *cfg)
{
    dev->dev.ops = &cv_ops;
    dev->impl = NULL;
    if (cfg != NULL)
        dev->cfg = *cfg;
    else
        dev->cfg = hx_camera_cv_config{0u, 0u, 0.0f};
}

extern "C" int hx_vision_image_read(const char *path, hx_image *img)
{
    if (path == NULL || img == NULL)
        return -EINVAL;
    std::error_code ec;
    if (!fs::exists(path, ec))
        return -ENOENT;
    cv::Mat m;
    if (hx_host_jpeg_cut_short(path) || !to_bgr8(cv::imread(path, cv::IMREAD_UNCHANGED), m))
        return -EIO;
    const size_t n = (size_t)m.cols * (size_t)m.rows * 3u;
    uint8_t *buf = (uint8_t *)std::malloc(n);
    if (buf == NULL)
        return -ENOMEM;
    img->data = buf;
    img->capacity_bytes = n;
    img->owner = HX_IMAGE_CALLER;
    return deliver(m, img, mono_ns());
}

extern "C" void hx_vision_image_free(hx_image *img)
{
    if (img == NULL)
        return;
    std::free(img->data);
    img->data = NULL;
    img->capacity_bytes = 0;
}
