// The annotated camera video of video.h on OpenCV's built-in MJPEG writer.
#include "video.h"

#include "hexavis/status.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <strings.h>
#include <sys/stat.h>

struct hx_video {
    cv::VideoWriter writer;
    std::string path, part;
    uint32_t width_px = 0, height_px = 0;
    uint64_t frames = 0;
    cv::Mat canvas;
};

namespace {

// BGR, hx_marker_id order: blue, red, yellow, green.
const cv::Scalar kColour[HX_MARKER_COUNT] = {
    cv::Scalar(255, 64, 0), cv::Scalar(0, 0, 255), cv::Scalar(0, 255, 255), cv::Scalar(0, 200, 0)};
const int kFont = cv::FONT_HERSHEY_SIMPLEX;
const double kScale = 0.5;
const int kRadiusPx = 9;
const int kShift = 4; // sub-pixel bits of cv::circle's centre

// One line of white text on a dark band, at the top or the bottom.
void band(cv::Mat &img, const std::string &text, bool top)
{
    int base = 0;
    cv::Size ts = cv::getTextSize(text, kFont, kScale, 1, &base);
    int h = ts.height + base + 8;
    cv::Rect r(0, top ? 0 : img.rows - h, img.cols, h);
    cv::rectangle(img, r, cv::Scalar(32, 32, 32), cv::FILLED);
    cv::putText(img, text, cv::Point(6, r.y + 4 + ts.height), kFont, kScale,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

// Whether the AVI at path is whole with frames frames.  OpenCV 4.6's writer
// reports no failed write (write() returns nothing, release() neither), and
// once its std::ofstream has failed every later write, seek and patch is
// skipped.  Its last steps are to patch the frame counts and the RIFF size
// into the header and then to write the tail of the index; so a file whose
// main header (avih, first in the 'hdrl' list as AVI requires) counts every
// frame and whose RIFF size is its length on disk had nothing lost.
bool whole_avi(const std::string &path, uint64_t frames)
{
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (f == NULL)
        return false;
    // RIFF size 'AVI ' LIST size 'hdrl' 'avih' size, then dwTotalFrames at 48
    unsigned char h[52];
    struct stat st;
    bool ok = std::fread(h, 1, sizeof h, f) == sizeof h && fstat(fileno(f), &st) == 0;
    std::fclose(f);
    return ok && std::memcmp(h, "RIFF", 4) == 0 && std::memcmp(h + 8, "AVI LIST", 8) == 0 &&
           std::memcmp(h + 20, "hdrlavih", 8) == 0 &&
           (uint64_t)le32(h + 4) + 8u == (uint64_t)st.st_size && le32(h + 48) == frames;
}

} // namespace

extern "C" const char *hx_video_status_str(int status)
{
    return status == HX_VIDEO_EIO ? "video file error" : hx_status_str(status);
}

extern "C" int hx_video_open(const char *path, uint32_t width_px, uint32_t height_px,
                             double fps, hx_video **out)
{
    if (out != NULL)
        *out = NULL;
    size_t len = path != NULL ? std::strlen(path) : 0u;
    // OpenCV's writer goes by the name: only "*.avi" gets its MJPEG AVI.
    if (out == NULL || len < 5u || strcasecmp(path + len - 4u, ".avi") != 0 || path[len - 5u] == '/' ||
        width_px == 0u || height_px == 0u || width_px > 8192u || height_px > 8192u)
        return HX_EINVAL;
    if (!std::isfinite(fps))
        return HX_ENONFINITE;
    if (!(fps > 0.0 && fps <= 1000.0))
        return HX_EINVAL;
    hx_video *v = new (std::nothrow) hx_video();
    if (v == NULL)
        return HX_ENOSPC;
    try {
        v->path = path;
        v->part = v->path.substr(0, len - 4u) + ".part" + v->path.substr(len - 4u);
        v->width_px = width_px;
        v->height_px = height_px;
        // CAP_OPENCV_MJPEG: OpenCV's own AVI writer, not FFmpeg's.
        v->writer.open(v->part, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                       fps, cv::Size((int)width_px, (int)height_px), true);
    } catch (const std::bad_alloc &) {
        delete v;
        return HX_ENOSPC;
    } catch (const cv::Exception &) {
        // opened or not, the test below decides
    }
    if (!v->writer.isOpened()) {
        std::remove(v->part.c_str());
        delete v;
        return HX_VIDEO_EIO;
    }
    *out = v;
    return HX_OK;
}

extern "C" int hx_video_add(hx_video *v, const hx_image *left, const hx_detect_result *det_left,
                            const char *caption)
{
    if (v == NULL || left == NULL || left->data == NULL || left->format != HX_PIXEL_BGR8 ||
        left->width_px != v->width_px || left->height_px != v->height_px ||
        left->stride_bytes < 3u * left->width_px)
        return HX_EINVAL;
    try {
        cv::Mat src((int)left->height_px, (int)left->width_px, CV_8UC3, left->data,
                    left->stride_bytes);
        src.copyTo(v->canvas);
        std::string missing;
        if (det_left != NULL) {
            for (int i = 0; i < HX_MARKER_COUNT; i++) {
                const hx_detect_marker &m = det_left->m[i];
                if (m.status != HX_DETECT_OK) {
                    missing += std::string(missing.empty() ? "" : ", ") + hx_marker_name(i) + " " +
                               hx_detect_status_str(m.status);
                    continue;
                }
                cv::Point c((int)std::lround(m.u_px * (1 << kShift)),
                            (int)std::lround(m.v_px * (1 << kShift)));
                cv::circle(v->canvas, c, kRadiusPx << kShift, kColour[i], 2, cv::LINE_AA, kShift);
                cv::putText(v->canvas, hx_marker_name(i),
                            cv::Point((int)std::lround(m.u_px) + kRadiusPx + 3,
                                      (int)std::lround(m.v_px) - kRadiusPx),
                            kFont, kScale, kColour[i], 1, cv::LINE_AA);
            }
        }
        if (caption != NULL && caption[0] != '\0')
            band(v->canvas, caption, true);
        if (!missing.empty())
            band(v->canvas, missing, false);
        v->writer.write(v->canvas);
    } catch (const std::bad_alloc &) {
        return HX_ENOSPC;
    } catch (const cv::Exception &) {
        return HX_VIDEO_EIO;
    }
    v->frames++;
    return HX_OK;
}

extern "C" uint64_t hx_video_frames(const hx_video *v)
{
    return v != NULL ? v->frames : 0u;
}

extern "C" int hx_video_close(hx_video *v)
{
    if (v == NULL)
        return HX_OK;
    v->writer.release(); // writes the index and the frame counts
    int rc = HX_OK;
    if (v->frames == 0u) {
        // Of no frame OpenCV's writer makes no AVI (no index, RIFF size 0).
        std::remove(v->part.c_str());
    } else if (!whole_avi(v->part, v->frames) ||
               std::rename(v->part.c_str(), v->path.c_str()) != 0) {
        std::remove(v->part.c_str());
        rc = HX_VIDEO_EIO;
    }
    delete v;
    return rc;
}
