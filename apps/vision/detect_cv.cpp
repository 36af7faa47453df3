// Marker detection of detect.h on OpenCV and AprilTag 3.
#include "detect.h"

#include "hexavis/status.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <new>
#include <vector>

namespace {
// Pixels are thresholded in tiles of kTile x kTile; morphology runs only in
// windows around the tiles that hold a pixel of the colour.
const int kTile = 8;
} // namespace

struct hx_detector {
    hx_detect_config cfg;
    // bits: per pixel, bit i set when it lies in colour i's HSV range (the
    // unfiltered masks of detect.h step 1); occ: per tile, the OR of bits.
    cv::Mat bits, occ, tile_bin, tile_labels, tile_stats, tile_centroids;
    cv::Mat mask[HX_MARKER_COUNT], gray;
    cv::Mat open_kernel, k_erode, k_region, k_ring_in, k_ring_out;
    // backing stores of the per-window and per-candidate images (scratch())
    cv::Mat win_raw, win_tmp, win_out, blob, inner, region, ring_in, ring_out, ring, not_in;
    std::vector<std::vector<cv::Point>> contours, one;
    std::vector<cv::Rect> written[HX_MARKER_COUNT];
    // OpenCV's 8-bit BGR2HSV (H 0..180), tabulated: hsv_s_div, hsv_h_div its
    // fixed-point reciprocals; lut_* per H, S, V value the colours whose
    // range holds it.
    int hsv_s_div[256], hsv_h_div[256];
    uint8_t lut_h[256], lut_s[256], lut_v[256];
    int v_lo, v_hi, s_lo; // the loosest bounds over the four ranges
    apriltag_detector_t *td = nullptr;
    apriltag_family_t *tf = nullptr;
};

namespace {

const float kPi = 3.14159265358979f;

// A pixel-traced outline lies on pixel centres, half a pixel inside the
// blob's edge, so its area and perimeter both fall short; the filters use
// them only as ratios, which that mostly cancels.
struct candidate {
    float area, circularity, axis_ratio, contrast;
    float u, v, weight;
    bool ambiguous;
};

cv::Mat disc_kernel(int radius)
{
    return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// A size x CV_8U image on store's memory: after the first frames no
// allocation (every such image fits in one the size of the input).
cv::Mat scratch(cv::Mat &store, cv::Size size)
{
    if (store.total() < (size_t)size.area())
        store.create(1, size.area(), CV_8U);
    return cv::Mat(size, CV_8U, store.data);
}

bool finite_pos(float x) { return std::isfinite(x) && x >= 0.0f; }

int check_config(const hx_detect_config *c)
{
    const float f[] = {c->min_area_px, c->max_area_px, c->min_circularity, c->min_axis_ratio,
                       c->max_fill_error, c->max_colour_overlap, c->border_margin_px,
                       c->min_decision_margin, c->quad_decimate};
    for (float x : f)
        if (!std::isfinite(x))
            return HX_ENONFINITE;
    for (float x : f)
        if (!finite_pos(x))
            return HX_EINVAL;
    if (c->kind != HX_DETECT_COLOUR && c->kind != HX_DETECT_APRILTAG)
        return HX_EINVAL;
    if (c->min_area_px > c->max_area_px || c->min_circularity > 1.0f || c->min_axis_ratio > 1.0f ||
        c->max_colour_overlap > 1.0f || c->quad_decimate < 1.0f)
        return HX_EINVAL;
    if (c->open_kernel_px < 0 || (c->open_kernel_px > 0 && c->open_kernel_px % 2 == 0) ||
        c->open_kernel_px > 31 || c->max_hamming < 0 || c->max_hamming > 2 || c->threads < 1)
        return HX_EINVAL;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        const hx_hsv_range &r = c->hsv[i];
        if (r.h_min > 179 || r.h_max > 179 || r.s_min > r.s_max || r.v_min > r.v_max)
            return HX_EINVAL;
        if (c->tag_id[i] < 0)
            return HX_EINVAL;
        for (int j = 0; j < i; j++)
            if (c->tag_id[j] == c->tag_id[i])
                return HX_EINVAL;
    }
    return HX_OK;
}

// Tables of OpenCV's BGR2HSV for 8 bits (imgproc color_hsv: 12-bit fixed
// point, H 0..180) and of the four ranges per channel value, so that one
// pass over the image gives every colour's unfiltered mask at once.
void init_tables(hx_detector *d)
{
    const int shift = 12;
    d->hsv_s_div[0] = d->hsv_h_div[0] = 0;
    for (int i = 1; i < 256; i++) {
        d->hsv_s_div[i] = (int)std::lrint((255 << shift) / (1.0 * i));
        d->hsv_h_div[i] = (int)std::lrint((180 << shift) / (6.0 * i));
    }
    for (int x = 0; x < 256; x++) {
        uint8_t h = 0, s = 0, v = 0;
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            const hx_hsv_range &r = d->cfg.hsv[i];
            // hue 180 lies in no range: cv::inRange's bounds stopped at 179
            const bool in_h = r.h_min <= r.h_max ? x >= r.h_min && x <= r.h_max
                                                 : (x >= r.h_min && x <= 179) || x <= r.h_max;
            h |= (uint8_t)(in_h << i);
            s |= (uint8_t)((x >= r.s_min && x <= r.s_max) << i);
            v |= (uint8_t)((x >= r.v_min && x <= r.v_max) << i);
        }
        d->lut_h[x] = h;
        d->lut_s[x] = s;
        d->lut_v[x] = v;
    }
    d->v_lo = 255;
    d->v_hi = 0;
    d->s_lo = 255;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        d->v_lo = std::min(d->v_lo, (int)d->cfg.hsv[i].v_min);
        d->v_hi = std::max(d->v_hi, (int)d->cfg.hsv[i].v_max);
        d->s_lo = std::min(d->s_lo, (int)d->cfg.hsv[i].s_min);
    }
}

// The colours whose ranges hold BGR pixel p, as bits.
inline unsigned classify(const hx_detector *d, const uint8_t *p)
{
    const int half = 1 << 11;
    const int b = p[0], g = p[1], r = p[2];
    const int v = std::max(b, std::max(g, r));
    const int diff = v - std::min(b, std::min(g, r));
    unsigned m = d->lut_v[v] & d->lut_s[(diff * d->hsv_s_div[v] + half) >> 12];
    if (m != 0) {
        int hue = v == r ? g - b : (v == g ? b - r + 2 * diff : r - g + 4 * diff);
        hue = (hue * d->hsv_h_div[diff] + half) >> 12;
        hue += hue < 0 ? 180 : 0;
        m &= d->lut_h[hue];
    }
    return m;
}

// detect.h step 1 for all colours: d->bits and the tile occupancy d->occ.
// Hue is only computed where value and saturation already admit a colour.
void threshold(hx_detector *d, const cv::Mat &bgr)
{
    const int w = bgr.cols, h = bgr.rows;
    d->bits.create(h, w, CV_8U);
    d->occ.create((h + kTile - 1) / kTile, (w + kTile - 1) / kTile, CV_8U);
    d->occ.setTo(0);
    for (int y = 0; y < h; y++) {
        const uint8_t *p = bgr.ptr<uint8_t>(y);
        uint8_t *o = d->bits.ptr<uint8_t>(y);
        uint8_t *oc = d->occ.ptr<uint8_t>(y / kTile);
        int x = 0;
#if CV_SIMD128
        // Most pixels are grey or dark: skip 16 at a time those that no
        // range can hold.  s >= s_lo needs 255 diff + 8 >= (s_lo - 1) v
        // (the S table rounds by at most half a unit), which fits 16 bits.
        if (d->s_lo > 0) {
            const cv::v_uint8x16 vlo = cv::v_setall_u8((uint8_t)d->v_lo);
            const cv::v_uint8x16 vhi = cv::v_setall_u8((uint8_t)d->v_hi);
            const cv::v_uint16x8 k255 = cv::v_setall_u16(255), k8 = cv::v_setall_u16(8);
            const cv::v_uint16x8 kslo = cv::v_setall_u16((uint16_t)(d->s_lo - 1));
            for (; x + 16 <= w; x += 16) {
                cv::v_uint8x16 b, g, r;
                cv::v_load_deinterleave(p + 3 * x, b, g, r);
                const cv::v_uint8x16 v = cv::v_max(b, cv::v_max(g, r));
                const cv::v_uint8x16 diff = v - cv::v_min(b, cv::v_min(g, r));
                cv::v_uint16x8 v0, v1, d0, d1;
                cv::v_expand(v, v0, v1);
                cv::v_expand(diff, d0, d1);
                const cv::v_uint16x8 s0 = (cv::v_mul_wrap(d0, k255) + k8) >= cv::v_mul_wrap(v0, kslo);
                const cv::v_uint16x8 s1 = (cv::v_mul_wrap(d1, k255) + k8) >= cv::v_mul_wrap(v1, kslo);
                const cv::v_uint8x16 ok = (v >= vlo) & (v <= vhi) & cv::v_pack(s0, s1);
                if (!cv::v_check_any(ok)) {
                    cv::v_store(o + x, cv::v_setzero_u8());
                    continue;
                }
                for (int k = x; k < x + 16; k++) {
                    const unsigned m = classify(d, p + 3 * k);
                    o[k] = (uint8_t)m;
                    oc[k / kTile] |= (uint8_t)m;
                }
            }
        }
#endif
        for (; x < w; x++) {
            const unsigned m = classify(d, p + 3 * x);
            o[x] = (uint8_t)m;
            oc[x / kTile] |= (uint8_t)m;
        }
    }
}

// detect.h step 2 for colour i, into d->mask[i]: the opening and closing
// only in windows around the tiles holding a pixel of the colour.  Both
// only shrink a set or grow it by the kernel radius k, so the full-image
// result is zero beyond k of the tiles; and each window reaches 4 k past
// the part written back (erode, dilate, dilate, erode each carry an error
// from the window's cut edge k further in), so the part written back is
// exactly the full-image result, overlaps included.  Returns whether the
// colour has any pixel.
bool morphology(hx_detector *d, int i)
{
    const cv::Mat &bits = d->bits;
    const cv::Rect image(0, 0, bits.cols, bits.rows);
    cv::Mat &mask = d->mask[i];
    if (mask.size() != bits.size()) {
        mask.create(bits.size(), CV_8U);
        mask.setTo(0);
        d->written[i].clear();
    }
    for (const cv::Rect &o : d->written[i])
        mask(o).setTo(0);
    d->written[i].clear();
    const uint8_t bit = (uint8_t)(1u << i);
    d->tile_bin.create(d->occ.size(), CV_8U);
    for (int y = 0; y < d->occ.rows; y++) {
        const uint8_t *p = d->occ.ptr<uint8_t>(y);
        uint8_t *q = d->tile_bin.ptr<uint8_t>(y);
        for (int x = 0; x < d->occ.cols; x++)
            q[x] = (p[x] & bit) ? 255 : 0;
    }
    const int n = cv::connectedComponentsWithStats(d->tile_bin, d->tile_labels, d->tile_stats,
                                                   d->tile_centroids, 8, CV_32S);
    const int k = d->cfg.open_kernel_px / 2;
    for (int l = 1; l < n; l++) {
        const int *st = d->tile_stats.ptr<int>(l);
        const cv::Rect t(st[cv::CC_STAT_LEFT] * kTile, st[cv::CC_STAT_TOP] * kTile,
                         st[cv::CC_STAT_WIDTH] * kTile, st[cv::CC_STAT_HEIGHT] * kTile);
        const cv::Rect o = cv::Rect(t.x - k, t.y - k, t.width + 2 * k, t.height + 2 * k) & image;
        const cv::Rect win = cv::Rect(o.x - 4 * k, o.y - 4 * k, o.width + 8 * k, o.height + 8 * k) & image;
        cv::Mat raw = scratch(d->win_raw, win.size());
        for (int y = 0; y < win.height; y++) {
            const uint8_t *p = bits.ptr<uint8_t>(win.y + y) + win.x;
            uint8_t *q = raw.ptr<uint8_t>(y);
            for (int x = 0; x < win.width; x++)
                q[x] = (p[x] & bit) ? 255 : 0;
        }
        const cv::Rect inside(o.x - win.x, o.y - win.y, o.width, o.height);
        if (k > 0) {
            cv::Mat opened = scratch(d->win_tmp, win.size()), closed = scratch(d->win_out, win.size());
            cv::morphologyEx(raw, opened, cv::MORPH_OPEN, d->open_kernel);
            cv::morphologyEx(opened, closed, cv::MORPH_CLOSE, d->open_kernel);
            closed(inside).copyTo(mask(o));
        } else {
            raw(inside).copyTo(mask(o));
        }
        d->written[i].push_back(o);
    }
    return n > 1;
}

// The soft-membership centroid of detect.h, step 5.  Returns false when the
// marker does not stand out from its surroundings.
bool soft_centroid(hx_detector *d, const cv::Mat &bgr, const std::vector<cv::Point> &contour,
                   const cv::Rect &bbox, candidate &c)
{
    const int pad = 7;
    cv::Rect roi(bbox.x - pad, bbox.y - pad, bbox.width + 2 * pad, bbox.height + 2 * pad);
    roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
    const cv::Size sz = roi.size();
    cv::Mat blob = scratch(d->blob, sz);
    blob.setTo(0);
    d->one.resize(1);
    d->one[0] = contour;
    cv::drawContours(blob, d->one, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0,
                     cv::Point(-roi.x, -roi.y));
    cv::Mat inner = scratch(d->inner, sz), region = scratch(d->region, sz);
    cv::Mat ring_in = scratch(d->ring_in, sz), ring_out = scratch(d->ring_out, sz);
    cv::Mat ring = scratch(d->ring, sz), not_in = scratch(d->not_in, sz);
    cv::erode(blob, inner, d->k_erode);
    if (cv::countNonZero(inner) == 0)
        inner = blob;
    cv::dilate(blob, region, d->k_region);
    cv::dilate(blob, ring_in, d->k_ring_in);
    cv::dilate(blob, ring_out, d->k_ring_out);
    cv::bitwise_not(ring_in, not_in);
    cv::bitwise_and(ring_out, not_in, ring);
    const cv::Mat patch = bgr(roi);
    const cv::Scalar f = cv::mean(patch, inner);
    cv::Scalar b;
    if (cv::countNonZero(ring) > 0) {
        b = cv::mean(patch, ring);
    } else {
        cv::bitwise_not(region, not_in);
        b = cv::mean(patch, not_in);
    }
    float dir[3] = {(float)(f[0] - b[0]), (float)(f[1] - b[1]), (float)(f[2] - b[2])};
    c.contrast = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    // Project on the chromatic part of f - b (its grey component removed):
    // a grey texture, shading or gradient of the background then adds
    // nothing to the weights, while the mixing stays linear.  A marker that
    // differs from its surroundings mostly in brightness keeps f - b.
    const float mean = (dir[0] + dir[1] + dir[2]) / 3.0f;
    const float chroma[3] = {dir[0] - mean, dir[1] - mean, dir[2] - mean};
    const float c2 = chroma[0] * chroma[0] + chroma[1] * chroma[1] + chroma[2] * chroma[2];
    if (c2 >= 0.25f * c.contrast * c.contrast)
        for (int k = 0; k < 3; k++)
            dir[k] = chroma[k];
    // (p - b) . dir / (f - b) . dir is the covered fraction under linear mixing.
    const float d2 = ((float)(f[0] - b[0])) * dir[0] + ((float)(f[1] - b[1])) * dir[1] +
                     ((float)(f[2] - b[2])) * dir[2];
    if (c.contrast < 10.0f || d2 < 50.0f) // weights would be noise
        return false;
    const float bf[3] = {(float)b[0], (float)b[1], (float)b[2]};
    double sw = 0.0, su = 0.0, sv = 0.0;
    for (int y = 0; y < roi.height; y++) {
        const uint8_t *p = patch.ptr<uint8_t>(y);
        const uint8_t *m = region.ptr<uint8_t>(y);
        double rw = 0.0, ru = 0.0;
        for (int x = 0; x < roi.width; x++) {
            if (m[x] == 0)
                continue;
            float w = ((p[3 * x] - bf[0]) * dir[0] + (p[3 * x + 1] - bf[1]) * dir[1] +
                       (p[3 * x + 2] - bf[2]) * dir[2]) / d2;
            w = w < 0.0f ? 0.0f : (w > 1.0f ? 1.0f : w);
            rw += w;
            ru += (double)w * x;
        }
        sw += rw;
        su += ru;
        sv += rw * y;
    }
    if (sw <= 0.0)
        return false;
    c.u = (float)(su / sw) + (float)roi.x;
    c.v = (float)(sv / sw) + (float)roi.y;
    c.weight = (float)sw;
    return true;
}

void set_reason(hx_detect_marker &m, const char *fmt, double a = 0.0, double b = 0.0, double c = 0.0)
{
    std::snprintf(m.reason, sizeof m.reason, fmt, a, b, c);
}

// The largest saturation and value (OpenCV's 8-bit HSV: S = 255 (max -
// min) / max, V = max) of any pixel: asked only when a marker has no pixel
// in its range, to tell a grey or dark image from a marker out of view.
void saturation_value_max(const cv::Mat &bgr, int *s_max, int *v_max)
{
    int s = 0, v = 0;
    for (int y = 0; y < bgr.rows; y++) {
        const uint8_t *p = bgr.ptr<uint8_t>(y);
        for (int x = 0; x < bgr.cols; x++, p += 3) {
            const int hi = std::max(p[0], std::max(p[1], p[2]));
            const int lo = std::min(p[0], std::min(p[1], p[2]));
            v = std::max(v, hi);
            if (hi > 0)
                s = std::max(s, (255 * (hi - lo) + hi / 2) / hi);
        }
    }
    *s_max = s;
    *v_max = v;
}

void detect_colour(hx_detector *d, const cv::Mat &bgr, hx_detect_result *out)
{
    int s_max = -1, v_max = -1; // saturation_value_max(), once it is asked
    const hx_detect_config &cfg = d->cfg;
    threshold(d, bgr);
    bool any[HX_MARKER_COUNT];
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        any[i] = morphology(d, i);
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_detect_marker &m = out->m[i];
        m = hx_detect_marker();
        d->contours.clear();
        cv::findContours(d->mask[i], d->contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
        std::vector<candidate> good;
        char why[96] = "";
        float why_area = -1.0f; // the reason reported is that of the largest rejected blob
        for (const auto &ct : d->contours) {
            candidate c = candidate();
            c.area = (float)cv::contourArea(ct);
            char r[96] = "";
            const cv::Rect bb = cv::boundingRect(ct);
            if (c.area < cfg.min_area_px || c.area > cfg.max_area_px) {
                std::snprintf(r, sizeof r, "blob area %.0f px^2 outside %.0f..%.0f", (double)c.area,
                              (double)cfg.min_area_px, (double)cfg.max_area_px);
            } else if (bb.x < cfg.border_margin_px || bb.y < cfg.border_margin_px ||
                       bb.x + bb.width > bgr.cols - cfg.border_margin_px ||
                       bb.y + bb.height > bgr.rows - cfg.border_margin_px) {
                std::snprintf(r, sizeof r, "blob at (%d, %d) touches the image border", bb.x, bb.y);
            } else {
                const float per = (float)cv::arcLength(ct, true);
                c.circularity = per > 0.0f ? 4.0f * kPi * c.area / (per * per) : 0.0f;
                if (c.circularity < cfg.min_circularity) {
                    std::snprintf(r, sizeof r, "blob circularity %.2f < %.2f", (double)c.circularity,
                                  (double)cfg.min_circularity);
                } else if (ct.size() >= 5) {
                    const cv::RotatedRect e = cv::fitEllipse(ct);
                    const float a = std::max(e.size.width, e.size.height);
                    const float b = std::min(e.size.width, e.size.height);
                    c.axis_ratio = a > 0.0f ? b / a : 0.0f;
                    const float fill = c.area / (0.25f * kPi * a * b) - 1.0f;
                    if (c.axis_ratio < cfg.min_axis_ratio)
                        std::snprintf(r, sizeof r, "blob ellipse axis ratio %.2f < %.2f",
                                      (double)c.axis_ratio, (double)cfg.min_axis_ratio);
                    else if (std::fabs(fill) > cfg.max_fill_error)
                        std::snprintf(r, sizeof r, "blob fills its ellipse to %+.0f %% (limit %.0f %%)",
                                      100.0 * fill, 100.0 * cfg.max_fill_error);
                } else {
                    std::snprintf(r, sizeof r, "blob outline too short for an ellipse fit");
                }
            }
            if (r[0] == '\0' && !soft_centroid(d, bgr, ct, bb, c))
                std::snprintf(r, sizeof r, "blob contrast %.1f to its surroundings < 10", (double)c.contrast);
            if (r[0] != '\0') {
                m.rejected++;
                if (c.area > why_area) {
                    why_area = c.area;
                    std::snprintf(why, sizeof why, "%s", r);
                }
                continue;
            }
            // Colour overlap, on the unfiltered masks so that a rim of the
            // other colour counts too.
            cv::Mat blob = scratch(d->blob, bb.size());
            blob.setTo(0);
            d->one.resize(1);
            d->one[0] = ct;
            cv::drawContours(blob, d->one, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0,
                             cv::Point(-bb.x, -bb.y));
            int count = 0, both[HX_MARKER_COUNT] = {0};
            for (int y = 0; y < bb.height; y++) {
                const uint8_t *m = blob.ptr<uint8_t>(y);
                const uint8_t *p = d->bits.ptr<uint8_t>(bb.y + y) + bb.x;
                for (int x = 0; x < bb.width; x++) {
                    if (m[x] == 0)
                        continue;
                    count++;
                    for (int j = 0; j < HX_MARKER_COUNT; j++)
                        both[j] += (p[x] >> j) & 1;
                }
            }
            const int n = std::max(1, count);
            for (int j = 0; j < HX_MARKER_COUNT; j++)
                if (j != i && (float)both[j] > cfg.max_colour_overlap * (float)n)
                    c.ambiguous = true;
            good.push_back(c);
        }
        m.candidates = (unsigned)good.size();
        if (good.empty()) {
            m.status = HX_DETECT_MISSING;
            const hx_hsv_range &r = cfg.hsv[i];
            if (d->contours.empty() && !any[i] && s_max < 0)
                saturation_value_max(bgr, &s_max, &v_max);
            if (d->contours.empty() && any[i])
                set_reason(m, "only speckle in its HSV range");
            else if (d->contours.empty() && s_max < r.s_min)
                std::snprintf(m.reason, sizeof m.reason,
                              "no pixel in its HSV range: image saturation at most %d < s_min %d "
                              "(grey?)", s_max, (int)r.s_min);
            else if (d->contours.empty() && v_max < r.v_min)
                std::snprintf(m.reason, sizeof m.reason,
                              "no pixel in its HSV range: image value at most %d < v_min %d "
                              "(dark?)", v_max, (int)r.v_min);
            else if (d->contours.empty())
                set_reason(m, "no pixel in its HSV range");
            else
                std::snprintf(m.reason, sizeof m.reason, "%u blob(s) rejected, largest: %.60s",
                              m.rejected, why);
            continue;
        }
        const candidate &c = good[0];
        m.area_px = c.weight;
        m.circularity = c.circularity;
        m.axis_ratio = c.axis_ratio;
        m.contrast = c.contrast;
        if (good.size() > 1) {
            m.status = HX_DETECT_DUPLICATE;
            std::snprintf(m.reason, sizeof m.reason, "%zu candidates, at (%.1f, %.1f) and (%.1f, %.1f)",
                          good.size(), (double)good[0].u, (double)good[0].v, (double)good[1].u,
                          (double)good[1].v);
        } else if (c.ambiguous) {
            m.status = HX_DETECT_AMBIGUOUS;
            std::snprintf(m.reason, sizeof m.reason,
                          "blob at (%.1f, %.1f) is also in another marker's HSV range", (double)c.u,
                          (double)c.v);
        } else {
            m.status = HX_DETECT_OK;
            m.u_px = c.u;
            m.v_px = c.v;
        }
    }
}

// A tag36h11 is 8 x 8 cells with its border, one pixel each at the least;
// libapriltag itself reads out of bounds on an image 2 px high.
const int TAG_MIN_PX = 8;

void detect_tags(hx_detector *d, const cv::Mat &bgr, hx_detect_result *out)
{
    const hx_detect_config &cfg = d->cfg;
    if (bgr.cols < TAG_MIN_PX || bgr.rows < TAG_MIN_PX) {
        for (int i = 0; i < HX_MARKER_COUNT; i++) {
            out->m[i] = hx_detect_marker();
            out->m[i].status = HX_DETECT_MISSING;
            set_reason(out->m[i], "the image (%.0f x %.0f px) is smaller than a tag can be "
                                  "(%.0f px a side)",
                       bgr.cols, bgr.rows, TAG_MIN_PX);
        }
        return;
    }
    cv::cvtColor(bgr, d->gray, cv::COLOR_BGR2GRAY);
    image_u8_t im = {d->gray.cols, d->gray.rows, (int32_t)d->gray.step[0], d->gray.data};
    zarray_t *dets = apriltag_detector_detect(d->td, &im);
    int good[HX_MARKER_COUNT] = {0}, weak[HX_MARKER_COUNT] = {0};
    float weak_margin[HX_MARKER_COUNT] = {0};
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        out->m[i] = hx_detect_marker();
    for (int k = 0; k < zarray_size(dets); k++) {
        apriltag_detection_t *det;
        zarray_get(dets, k, &det);
        int i = -1;
        for (int j = 0; j < HX_MARKER_COUNT; j++)
            if (det->family == d->tf && det->id == cfg.tag_id[j])
                i = j;
        if (i < 0)
            continue;
        hx_detect_marker &m = out->m[i];
        if (det->hamming > cfg.max_hamming || det->decision_margin < cfg.min_decision_margin) {
            m.rejected++;
            weak[i]++;
            weak_margin[i] = det->decision_margin;
            continue;
        }
        // Diagonals p0-p2 and p1-p3: p0 + s (p2 - p0) = p1 + t (p3 - p1).
        const double(*p)[2] = det->p;
        const double ax = p[2][0] - p[0][0], ay = p[2][1] - p[0][1];
        const double bx = p[3][0] - p[1][0], by = p[3][1] - p[1][1];
        const double cx = p[1][0] - p[0][0], cy = p[1][1] - p[0][1];
        const double den = ax * by - ay * bx;
        if (std::fabs(den) < 1e-9) {
            m.rejected++;
            continue;
        }
        const double s = (cx * by - cy * bx) / den;
        double area = 0.0, per = 0.0;
        for (int q = 0; q < 4; q++) {
            const double *a = p[q], *b = p[(q + 1) % 4];
            area += a[0] * b[1] - a[1] * b[0];
            per += std::hypot(b[0] - a[0], b[1] - a[1]);
        }
        area = std::fabs(area) / 2.0;
        const double d1 = std::hypot(ax, ay), d2 = std::hypot(bx, by);
        if (good[i]++ == 0) {
            // AprilTag puts the centre of the top-left pixel at (0.5, 0.5);
            // detect.h's convention (OpenCV's) has it at (0, 0).
            m.u_px = (float)(p[0][0] + s * ax - 0.5);
            m.v_px = (float)(p[0][1] + s * ay - 0.5);
            m.area_px = (float)area;
            m.circularity = per > 0.0 ? (float)(4.0 * 3.14159265358979 * area / (per * per)) : 0.0f;
            m.axis_ratio = (float)(std::min(d1, d2) / std::max(d1, d2));
            m.contrast = det->decision_margin;
        }
    }
    apriltag_detections_destroy(dets);
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        hx_detect_marker &m = out->m[i];
        m.candidates = (unsigned)good[i];
        if (good[i] > 1) {
            m.status = HX_DETECT_DUPLICATE;
            std::snprintf(m.reason, sizeof m.reason, "%d tags with ID %d", good[i], cfg.tag_id[i]);
        } else if (good[i] == 1 && weak[i] > 0) {
            m.status = HX_DETECT_AMBIGUOUS;
            std::snprintf(m.reason, sizeof m.reason, "a second, weakly decoded tag with ID %d",
                          cfg.tag_id[i]);
        } else if (good[i] == 1) {
            m.status = HX_DETECT_OK;
        } else if (weak[i] > 0) {
            m.status = HX_DETECT_AMBIGUOUS;
            std::snprintf(m.reason, sizeof m.reason, "tag ID %d decoded with margin %.1f < %.1f",
                          cfg.tag_id[i], (double)weak_margin[i], (double)cfg.min_decision_margin);
        } else {
            m.status = HX_DETECT_MISSING;
            std::snprintf(m.reason, sizeof m.reason, "no tag36h11 tag with ID %d", cfg.tag_id[i]);
        }
        if (m.status != HX_DETECT_OK) {
            m.u_px = 0.0f;
            m.v_px = 0.0f;
        }
    }
}

} // namespace

extern "C" int hx_detector_create(const hx_detect_config *cfg, hx_detector **out)
{
    if (cfg == NULL || out == NULL)
        return HX_EINVAL;
    int rc = check_config(cfg);
    if (rc != HX_OK)
        return rc;
    hx_detector *d = new (std::nothrow) hx_detector();
    if (d == NULL)
        return HX_ENOSPC;
    d->cfg = *cfg;
    init_tables(d);
    if (cfg->open_kernel_px > 0)
        d->open_kernel = disc_kernel(cfg->open_kernel_px / 2);
    d->k_erode = disc_kernel(2);
    d->k_region = disc_kernel(3);
    d->k_ring_in = disc_kernel(4);
    d->k_ring_out = disc_kernel(6);
    if (cfg->kind == HX_DETECT_APRILTAG) {
        d->tf = tag36h11_create();
        d->td = apriltag_detector_create();
        if (d->tf == NULL || d->td == NULL) {
            hx_detector_destroy(d);
            return HX_ENOSPC;
        }
        apriltag_detector_add_family_bits(d->td, d->tf, cfg->max_hamming);
        d->td->quad_decimate = cfg->quad_decimate;
        d->td->nthreads = cfg->threads;
        d->td->refine_edges = true;
    }
    *out = d;
    return HX_OK;
}

extern "C" void hx_vision_set_threads(int n)
{
    /* OpenCV's 0 is "run sequentially", its negative "the default" */
    cv::setNumThreads(n == 1 ? 0 : n > 1 ? n : -1);
}

extern "C" void hx_detector_destroy(hx_detector *det)
{
    if (det == NULL)
        return;
    if (det->td != NULL)
        apriltag_detector_destroy(det->td);
    if (det->tf != NULL)
        tag36h11_destroy(det->tf);
    delete det;
}

extern "C" int hx_detect(hx_detector *det, const hx_image *img, hx_detect_result *out)
{
    if (det == NULL || img == NULL || out == NULL || img->data == NULL ||
        img->format != HX_PIXEL_BGR8 || img->width_px == 0u || img->height_px == 0u ||
        img->stride_bytes < 3u * img->width_px)
        return HX_EINVAL;
    const cv::Mat bgr((int)img->height_px, (int)img->width_px, CV_8UC3, img->data,
                      (size_t)img->stride_bytes);
    if (det->cfg.kind == HX_DETECT_APRILTAG)
        detect_tags(det, bgr, out);
    else
        detect_colour(det, bgr, out);
    return HX_OK;
}
