// The simulated stereo camera (see render.h): exact ray tracing of a few
// planes per sample, OpenCV for the blur and tag36h11 from libapriltag.
#include "render.h"

#include "hexavis/prng.h"
#include "hexavis/status.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTagCells = 10; // tag36h11 with its white border

struct V3 {
    double x, y, z;
};
inline V3 add(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 scl(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 unit(V3 a) { return scl(a, 1.0 / std::sqrt(dot(a, a))); }
inline V3 mul(const double R[9], V3 v)
{
    return {R[0] * v.x + R[1] * v.y + R[2] * v.z, R[3] * v.x + R[4] * v.y + R[5] * v.z,
            R[6] * v.x + R[7] * v.y + R[8] * v.z};
}
inline V3 tmul(const double R[9], V3 v)
{
    return {R[0] * v.x + R[3] * v.y + R[6] * v.z, R[1] * v.x + R[4] * v.y + R[7] * v.z,
            R[2] * v.x + R[5] * v.y + R[8] * v.z};
}

void distort(const double d[5], double x, double y, double *xd, double *yd)
{
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    *xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    *yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
}

// Bilinear value noise on a seeded lattice, smoothstep-blended.
struct Noise {
    int n = 0;
    double step_mm = 1.0, origin_mm = 0.0;
    std::vector<float> v;

    void make(hx_prng *rng, int size, double step, double origin)
    {
        n = size;
        step_mm = step;
        origin_mm = origin;
        v.resize(static_cast<size_t>(n) * n);
        for (float &x : v)
            x = hx_prng_uniform(rng) * 2.0f - 1.0f;
    }
    double at(double x_mm, double y_mm) const
    {
        double gx = (x_mm - origin_mm) / step_mm, gy = (y_mm - origin_mm) / step_mm;
        gx = std::min(std::max(gx, 0.0), n - 1.001);
        gy = std::min(std::max(gy, 0.0), n - 1.001);
        const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
        double fx = gx - ix, fy = gy - iy;
        fx = fx * fx * (3.0 - 2.0 * fx);
        fy = fy * fy * (3.0 - 2.0 * fy);
        const float *p = &v[static_cast<size_t>(iy) * n + ix];
        const double a = p[0] + (p[1] - p[0]) * fx;
        const double b = p[n] + (p[n + 1] - p[n]) * fx;
        return a + (b - a) * fy;
    }
};

struct Albedo {
    float bgr[3];
};

// Marsaglia and Tsang's ziggurat (2000) with 128 layers, drawing on
// cv::RNG, whose multiply-with-carry step is inline.  There is one normal per
// pixel and channel: Box-Muller's log, sqrt and sincos took a quarter of a
// frame, and hx_prng_u32() is a call into lib/, more than the ziggurat's
// common case (one draw, a multiply and a compare) costs.  The low 7 bits of
// a draw pick the layer and the other 25 are the signed abscissa, so no bit
// serves twice (the original's layer index and value shared bits).
struct Ziggurat {
    static constexpr int kLayers = 128;
    static constexpr double kR = 3.442619855899;      // where the tail starts
    static constexpr double kV = 9.91256303526217e-3; // area of every layer
    uint32_t k[kLayers]; // |abscissa| below this is under the curve at once
    float w[kLayers];    // abscissa per unit of the 2^24-scaled integer
    float f[kLayers];    // exp(-x^2 / 2) at the layer's outer edge

    void make()
    {
        const double m1 = 16777216.0; // 2^24
        double dn = kR, tn = kR;
        const double q = kV / std::exp(-0.5 * dn * dn);
        k[0] = static_cast<uint32_t>(dn / q * m1);
        k[1] = 0;
        w[0] = static_cast<float>(q / m1);
        w[kLayers - 1] = static_cast<float>(dn / m1);
        f[0] = 1.0f;
        f[kLayers - 1] = static_cast<float>(std::exp(-0.5 * dn * dn));
        for (int i = kLayers - 2; i >= 1; i--) {
            dn = std::sqrt(-2.0 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
            k[i + 1] = static_cast<uint32_t>(dn / tn * m1);
            tn = dn;
            f[i] = static_cast<float>(std::exp(-0.5 * dn * dn));
            w[i] = static_cast<float>(dn / m1);
        }
    }
    static double uniform_pos(cv::RNG &rng) { return (rng.next() + 1.0) * 0x1p-32; } // (0, 1]
    float normal(cv::RNG &rng) const
    {
        for (;;) {
            const uint32_t u = rng.next();
            const int i = static_cast<int>(u & (kLayers - 1));
            const int32_t a = static_cast<int32_t>(u >> 7) - (1 << 24); // [-2^24, 2^24)
            const float x = static_cast<float>(a) * w[i];
            if (static_cast<uint32_t>(std::abs(a)) < k[i])
                return x;
            if (i == 0) {
                // beyond kR: Marsaglia's exact tail (1964)
                double t, y;
                do {
                    t = -std::log(uniform_pos(rng)) / kR;
                    y = -std::log(uniform_pos(rng));
                } while (y + y < t * t);
                return static_cast<float>(a < 0 ? -(kR + t) : kR + t);
            }
            // the wedge, a few draws in a hundred: float precision is plenty
            if (f[i] + static_cast<float>(uniform_pos(rng)) * (f[i - 1] - f[i]) <
                std::exp(-0.5f * x * x))
                return x;
        }
    }
    // n normals times sigma
    void fill(cv::RNG &rng, float sigma, float *out, int n) const
    {
        for (int i = 0; i < n; i++)
            out[i] = sigma * normal(rng);
    }
};

// Pixels are traced per frame only in the tiles the plate or board may
// cover; the rest show the empty table, rendered once by hx_render_create.
constexpr int kTile = 16;

// Every ray a tile's samples use lies within `half` of `axis`.
struct TileCone {
    V3 axis;     // unit
    double half; // rad; kPi when the rays spread over 90 degrees or more (no bound)
};

// Region ids: equal ids at a pixel's corners and centre mean one sample is
// enough there.
enum : int {
    REG_TABLE = 1,
    REG_BASE = 2,
    REG_RING = 3,
    REG_PLATE = 4,
    REG_DISC = 10,    // + marker
    REG_TAG = 20,     // + 2 marker + bit
    REG_BOARD = 40,   // + colour
};

struct Scene {
    // plate (or board) frame
    bool has_plate = false, has_board = false;
    double R[9];
    V3 P, n;
    double shade = 1.0; // Lambert factor of the plate / board
    hx_render_board board;
    // a sphere round everything the plate or board can show, {O}, mm
    V3 bound_centre;
    double bound_radius_mm = 0.0;
};

} // namespace

struct hx_render {
    hx_render_config cfg;
    hx_render_stereo rig;
    // per camera: ray directions in {O} at integer pixel coordinates -1..W, -1..H
    std::vector<V3> rays[2];
    // per camera: the albedo of the empty table (BGR rows, no padding) and
    // the ray cone of each tile, rows of ceil(W / kTile) tiles
    std::vector<float> background[2];
    std::vector<TileCone> tiles[2];
    Noise plate_fine, plate_coarse, table_fine, table_coarse;
    unsigned char tag[HX_MARKER_COUNT][kTagCells][kTagCells]; // 1 white
    Albedo marker_albedo[HX_MARKER_COUNT];
    Ziggurat gauss;

    const V3 &ray_node(int side, int i, int j) const
    {
        const int W = rig.cam[side].width_px + 2;
        return rays[side][static_cast<size_t>(j + 1) * W + (i + 1)];
    }
    V3 ray_at(int side, double u, double v) const
    {
        const int W = rig.cam[side].width_px, H = rig.cam[side].height_px;
        int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
        i = std::min(std::max(i, -1), W - 1);
        j = std::min(std::max(j, -1), H - 1);
        const double fx = u - i, fy = v - j;
        const V3 &a = ray_node(side, i, j), &b = ray_node(side, i + 1, j);
        const V3 &c = ray_node(side, i, j + 1), &d = ray_node(side, i + 1, j + 1);
        const V3 top = add(a, scl(sub(b, a), fx)), bot = add(c, scl(sub(d, c), fx));
        return add(top, scl(sub(bot, top), fy));
    }

    int plate_region(double qx, double qy, Albedo *out) const;
    int trace_object(const Scene &s, V3 C, V3 d, Albedo *out) const;
    int trace_table(V3 C, V3 d, Albedo *out) const;
    int trace(const Scene &s, V3 C, V3 d, Albedo *out) const
    {
        const int reg = trace_object(s, C, d, out);
        return reg ? reg : trace_table(C, d, out);
    }
    void supersample(const Scene &s, int side, V3 C, int i, int j, float *bgr) const;
};

int hx_render::plate_region(double qx, double qy, Albedo *out) const
{
    const double r = cfg.plate_radius_mm;
    if (cfg.plate_shape == HX_RENDER_PLATE_HEXAGON) {
        // inside when the projection on each of the three edge normals
        // (30°, 90°, 150°) is within the inradius
        const double in = r * std::cos(kPi / 6.0);
        for (int k = 0; k < 3; k++) {
            const double a = kPi / 6.0 + k * kPi / 3.0;
            if (std::fabs(qx * std::cos(a) + qy * std::sin(a)) > in)
                return 0;
        }
    } else if (qx * qx + qy * qy > r * r) {
        return 0;
    }
    for (int m = 0; m < HX_MARKER_COUNT; m++) {
        const double dx = qx - cfg.layout.p_plate_mm[m].x;
        const double dy = qy - cfg.layout.p_plate_mm[m].y;
        if (cfg.style == HX_RENDER_DISCS) {
            const double rd = 0.5 * cfg.marker_diameter_mm;
            if (dx * dx + dy * dy <= rd * rd) {
                if (out)
                    *out = marker_albedo[m];
                return REG_DISC + m;
            }
        } else {
            const double cell = cfg.tag_size_mm / 8.0;
            const double cx = dx / cell + 0.5 * kTagCells, cy = -dy / cell + 0.5 * kTagCells;
            if (cx >= 0.0 && cy >= 0.0 && cx < kTagCells && cy < kTagCells) {
                const int bit = tag[m][static_cast<int>(cy)][static_cast<int>(cx)];
                if (out) {
                    const float a = bit ? 0.86f : 0.06f;
                    *out = {{a, a, a}};
                }
                return REG_TAG + 2 * m + bit;
            }
        }
    }
    if (out) {
        const double t = 0.035 * plate_fine.at(qx, qy) + 0.025 * plate_coarse.at(qx, qy);
        const float g = static_cast<float>(0.50 + t);
        *out = {{g, g, g}};
    }
    return REG_PLATE;
}

// The plate or board where the ray meets it, else 0.
int hx_render::trace_object(const Scene &s, V3 C, V3 d, Albedo *out) const
{
    if (s.has_plate || s.has_board) {
        const double nd = dot(s.n, d);
        if (nd < -1e-12) {
            const double t = dot(s.n, sub(s.P, C)) / nd;
            if (t > 0.0) {
                const V3 w = sub(add(C, scl(d, t)), s.P);
                const double qx = s.R[0] * w.x + s.R[3] * w.y + s.R[6] * w.z;
                const double qy = s.R[1] * w.x + s.R[4] * w.y + s.R[7] * w.z;
                if (s.has_plate) {
                    const int reg = plate_region(qx, qy, out);
                    if (reg) {
                        if (out)
                            for (float &c : out->bgr)
                                c = static_cast<float>(c * s.shade);
                        return reg;
                    }
                } else {
                    const hx_render_board &b = s.board;
                    const double m = b.margin_mm + b.square_mm;
                    if (qx >= -m && qy >= -m && qx <= b.cols * b.square_mm + b.margin_mm &&
                        qy <= b.rows * b.square_mm + b.margin_mm) {
                        const int i = static_cast<int>(std::floor(qx / b.square_mm));
                        const int j = static_cast<int>(std::floor(qy / b.square_mm));
                        int white = 1;
                        if (i >= -1 && i < b.cols && j >= -1 && j < b.rows)
                            white = ((i + j) & 1) != 0;
                        if (out) {
                            const float a = static_cast<float>((white ? 0.88 : 0.07) * s.shade);
                            *out = {{a, a, a}};
                        }
                        return REG_BOARD + white;
                    }
                }
            }
        }
    }
    return 0;
}

int hx_render::trace_table(V3 C, V3 d, Albedo *out) const
{
    // the table, Z_O = 0
    if (d.z > -1e-12) {
        if (out)
            *out = {{0.0f, 0.0f, 0.0f}};
        return 0;
    }
    const double t = -C.z / d.z;
    const double x = C.x + t * d.x, y = C.y + t * d.y;
    const double rr = std::sqrt(x * x + y * y);
    const double rb = cfg.base_radius_mm;
    if (rr <= rb) {
        const int ring = rr > rb - 12.0;
        if (out) {
            const float g = static_cast<float>((ring ? 0.42 : 0.20) + 0.02 * table_fine.at(x, y));
            *out = {{g, g * 1.02f, g * 1.04f}};
        }
        return ring ? REG_RING : REG_BASE;
    }
    if (out) {
        // light wood: grain along X_O, warped by the coarse noise
        const double grain = std::sin(0.35 * y + 3.0 * table_coarse.at(x, y));
        const double v = 0.62 + 0.05 * grain + 0.04 * table_fine.at(x, y);
        *out = {{static_cast<float>(v * 0.62), static_cast<float>(v * 0.80),
                 static_cast<float>(v * 0.95)}};
    }
    return REG_TABLE;
}

// The mean albedo of the supersample x supersample grid of pixel (i, j).
void hx_render::supersample(const Scene &s, int side, V3 C, int i, int j, float *bgr) const
{
    const int S = cfg.supersample;
    double acc[3] = {0.0, 0.0, 0.0};
    for (int sy = 0; sy < S; sy++)
        for (int sx = 0; sx < S; sx++) {
            const double u = i - 0.5 + (sx + 0.5) / S;
            const double v = j - 0.5 + (sy + 0.5) / S;
            Albedo a;
            trace(s, C, ray_at(side, u, v), &a);
            for (int k = 0; k < 3; k++)
                acc[k] += a.bgr[k];
        }
    for (int k = 0; k < 3; k++)
        bgr[k] = static_cast<float>(acc[k] / (S * S));
}

namespace {

bool finite_all(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!std::isfinite(v[i]))
            return false;
    return true;
}

int check_camera(const hx_render_camera *c)
{
    if (!finite_all(&c->fx_px, 4) || !finite_all(c->dist, 5) || !finite_all(c->R_o_cam, 9) ||
        !finite_all(c->t_o_cam_mm, 3))
        return HX_ENONFINITE;
    if (c->width_px < 8 || c->height_px < 8 || c->width_px > 8192 || c->height_px > 8192 ||
        c->fx_px <= 0.0 || c->fy_px <= 0.0)
        return HX_EINVAL;
    return HX_OK;
}

int check_pose(const hx_pose *p)
{
    const float v[6] = {p->x_mm, p->y_mm, p->z_mm, p->alpha_rad, p->beta_rad, p->gamma_rad};
    for (float x : v)
        if (!std::isfinite(x))
            return HX_ENONFINITE;
    return HX_OK;
}

// Everything that varies per frame and camera.
struct Lighting {
    double gain, offset, gx, gy; // gradient: value *= 1 + gx (u - cx) + gy (v - cy)
};

Lighting frame_lighting(const hx_render_config &cfg, uint64_t frame, int W, int H)
{
    hx_prng rng;
    hx_prng_seed(&rng, cfg.seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull * (frame + 1));
    Lighting L;
    L.gain = cfg.gain * (1.0 + cfg.gain_jitter * hx_prng_normal(&rng));
    L.offset = cfg.offset_dn + cfg.offset_jitter_dn * hx_prng_normal(&rng);
    const double a = 2.0 * kPi * hx_prng_uniform(&rng);
    const double diag = std::sqrt(static_cast<double>(W) * W + static_cast<double>(H) * H);
    L.gx = cfg.gradient * std::cos(a) / diag;
    L.gy = cfg.gradient * std::sin(a) / diag;
    return L;
}

V3 camera_centre(const hx_render_camera &c)
{
    return {c.t_o_cam_mm[0], c.t_o_cam_mm[1], c.t_o_cam_mm[2]};
}

// A sample's ray interpolates the four ray nodes round it with non-negative
// weights, so the rays of a tile lie in the convex cone of the nodes from
// one before its first pixel to one after its last: a circular cone that
// holds those nodes holds every ray of the tile.
void make_tile_cones(hx_render &r, int side)
{
    const int W = r.rig.cam[side].width_px, H = r.rig.cam[side].height_px;
    const int nx = (W + kTile - 1) / kTile, ny = (H + kTile - 1) / kTile;
    r.tiles[side].resize(static_cast<size_t>(nx) * ny);
    for (int ty = 0; ty < ny; ty++)
        for (int tx = 0; tx < nx; tx++) {
            const int i0 = tx * kTile - 1, i1 = std::min(W, (tx + 1) * kTile);
            const int j0 = ty * kTile - 1, j1 = std::min(H, (ty + 1) * kTile);
            V3 sum = {0.0, 0.0, 0.0};
            for (int j = j0; j <= j1; j++)
                for (int i = i0; i <= i1; i++)
                    sum = add(sum, unit(r.ray_node(side, i, j)));
            TileCone &t = r.tiles[side][static_cast<size_t>(ty) * nx + tx];
            t.axis = unit(sum);
            double cmin = 1.0;
            for (int j = j0; j <= j1; j++)
                for (int i = i0; i <= i1; i++)
                    cmin = std::min(cmin, dot(t.axis, unit(r.ray_node(side, i, j))));
            // a cone of half-angle 90 degrees or more is not convex: no bound then
            t.half = cmin > 0.0 ? std::acos(cmin) : kPi;
        }
}

// The albedo of the table alone, by the rule render_view shades a pixel
// with: one sample where its four corners see the region its centre sees,
// the supersample grid elsewhere.
void render_background(hx_render &r, int side)
{
    const hx_render_camera &c = r.rig.cam[side];
    const int W = c.width_px, H = c.height_px, S = r.cfg.supersample;
    const V3 C = camera_centre(c);
    const Scene empty{};
    std::vector<int> corner(static_cast<size_t>(W + 1) * (H + 1));
    r.background[side].resize(static_cast<size_t>(W) * H * 3);
    cv::parallel_for_(cv::Range(0, H + 1), [&](const cv::Range &rows) {
        for (int j = rows.start; j < rows.end; j++)
            for (int i = 0; i <= W; i++)
                corner[static_cast<size_t>(j) * (W + 1) + i] =
                    r.trace_table(C, r.ray_at(side, i - 0.5, j - 0.5), nullptr);
    });
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range &rows) {
        for (int j = rows.start; j < rows.end; j++)
            for (int i = 0; i < W; i++) {
                const int *c0 = &corner[static_cast<size_t>(j) * (W + 1) + i];
                const int *c1 = c0 + (W + 1);
                float *px = &r.background[side][(static_cast<size_t>(j) * W + i) * 3];
                Albedo a;
                const int rc = r.trace_table(C, r.ray_at(side, i, j), &a);
                if (S > 1 && !(c0[0] == rc && c0[1] == rc && c1[0] == rc && c1[1] == rc))
                    r.supersample(empty, side, C, i, j, px);
                else
                    std::memcpy(px, a.bgr, sizeof a.bgr);
            }
    });
}

} // namespace

extern "C" {

hx_render_stereo hx_render_default_stereo(void)
{
    hx_render_stereo s;
    const double toe = 2.0 * kPi / 180.0;
    for (int side = 0; side < 2; side++) {
        hx_render_camera &c = s.cam[side];
        c.width_px = 640;
        c.height_px = 480;
        c.fx_px = c.fy_px = 700.0;
        c.cx_px = 319.5;
        c.cy_px = 239.5;
        const double d[5] = {-0.06, 0.04, 4e-4, -3e-4, 0.0};
        std::memcpy(c.dist, d, sizeof d);
        const double a = side == HX_RENDER_LEFT ? toe : -toe;
        const double ca = std::cos(a), sa = std::sin(a);
        // diag(1, -1, -1) * Ry(a)
        const double R[9] = {ca, 0.0, sa, 0.0, -1.0, 0.0, sa, 0.0, -ca};
        std::memcpy(c.R_o_cam, R, sizeof R);
        c.t_o_cam_mm[0] = side == HX_RENDER_LEFT ? -60.0 : 60.0;
        c.t_o_cam_mm[1] = 0.0;
        c.t_o_cam_mm[2] = 700.0;
    }
    return s;
}

hx_render_config hx_render_default_config(void)
{
    hx_render_config c;
    std::memset(&c, 0, sizeof c);
    c.layout = hx_marker_default_layout();
    c.style = HX_RENDER_DISCS;
    c.marker_diameter_mm = 12.0;
    c.tag_size_mm = 20.0;
    c.plate_shape = HX_RENDER_PLATE_DISC;
    c.plate_radius_mm = 60.0;
    c.base_radius_mm = 160.0;
    c.supersample = 4;
    c.distortion = 1;
    c.gain = 1.0;
    c.offset_dn = 0.0;
    c.gain_jitter = 0.03;
    c.offset_jitter_dn = 2.0;
    c.gradient = 0.12;
    c.light_dir_o[0] = 0.2;
    c.light_dir_o[1] = -0.3;
    c.light_dir_o[2] = 1.0;
    c.ambient = 0.6;
    c.blur_sigma_px = 0.5;
    c.noise_sigma_dn = 1.5;
    c.seed = 1;
    return c;
}

hx_render_board hx_render_default_board(void)
{
    hx_render_board b;
    b.cols = 9;
    b.rows = 6;
    b.square_mm = 25.0;
    b.margin_mm = 20.0;
    return b;
}

void hx_render_pose_rot(const hx_pose *pose, double R[9])
{
    // Rz(α) Ry(β) Rx(γ), in double
    const double ca = std::cos(static_cast<double>(pose->alpha_rad));
    const double sa = std::sin(static_cast<double>(pose->alpha_rad));
    const double cb = std::cos(static_cast<double>(pose->beta_rad));
    const double sb = std::sin(static_cast<double>(pose->beta_rad));
    const double cg = std::cos(static_cast<double>(pose->gamma_rad));
    const double sg = std::sin(static_cast<double>(pose->gamma_rad));
    R[0] = ca * cb;
    R[1] = ca * sb * sg - sa * cg;
    R[2] = ca * sb * cg + sa * sg;
    R[3] = sa * cb;
    R[4] = sa * sb * sg + ca * cg;
    R[5] = sa * sb * cg - ca * sg;
    R[6] = -sb;
    R[7] = cb * sg;
    R[8] = cb * cg;
}

int hx_render_project(const hx_render_camera *cam, int distort_on, const double p_o_mm[3],
                      double uv_px[2])
{
    if (cam == nullptr || p_o_mm == nullptr || uv_px == nullptr)
        return HX_EINVAL;
    const V3 p = tmul(cam->R_o_cam, sub({p_o_mm[0], p_o_mm[1], p_o_mm[2]},
                                         {cam->t_o_cam_mm[0], cam->t_o_cam_mm[1],
                                          cam->t_o_cam_mm[2]}));
    if (!(p.z > 1e-9))
        return HX_EDEGENERATE;
    double x = p.x / p.z, y = p.y / p.z;
    if (distort_on)
        distort(cam->dist, x, y, &x, &y);
    uv_px[0] = cam->fx_px * x + cam->cx_px;
    uv_px[1] = cam->fy_px * y + cam->cy_px;
    return HX_OK;
}

int hx_render_undistort(const hx_render_camera *cam, const double uv_px[2], double xy[2])
{
    if (cam == nullptr || uv_px == nullptr || xy == nullptr)
        return HX_EINVAL;
    const double tx = (uv_px[0] - cam->cx_px) / cam->fx_px;
    const double ty = (uv_px[1] - cam->cy_px) / cam->fy_px;
    double x = tx, y = ty;
    const double *d = cam->dist;
    for (int it = 0; it < 50; it++) {
        double fx, fy;
        distort(d, x, y, &fx, &fy);
        const double ex = fx - tx, ey = fy - ty;
        if (ex * ex + ey * ey < 1e-26) {
            xy[0] = x;
            xy[1] = y;
            return HX_OK;
        }
        // analytic Jacobian of the distortion
        const double r2 = x * x + y * y;
        const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
        const double dradial = d[0] + r2 * (2.0 * d[1] + 3.0 * r2 * d[4]); // d radial / d r2
        const double j00 = radial + 2.0 * x * x * dradial + 2.0 * d[2] * y + 6.0 * d[3] * x;
        const double j01 = 2.0 * x * y * dradial + 2.0 * d[2] * x + 2.0 * d[3] * y;
        const double j10 = 2.0 * x * y * dradial + 2.0 * d[2] * x + 2.0 * d[3] * y;
        const double j11 = radial + 2.0 * y * y * dradial + 6.0 * d[2] * y + 2.0 * d[3] * x;
        const double det = j00 * j11 - j01 * j10;
        if (!(std::fabs(det) > 1e-12))
            return HX_ENOCONVERGE;
        x -= (j11 * ex - j01 * ey) / det;
        y -= (-j10 * ex + j00 * ey) / det;
        if (!std::isfinite(x) || !std::isfinite(y))
            return HX_ENOCONVERGE;
    }
    return HX_ENOCONVERGE;
}

int hx_render_create(const hx_render_config *cfg, const hx_render_stereo *rig, hx_render **out)
{
    if (cfg == nullptr || rig == nullptr || out == nullptr)
        return HX_EINVAL;
    *out = nullptr;
    for (int side = 0; side < 2; side++) {
        const int rc = check_camera(&rig->cam[side]);
        if (rc != HX_OK)
            return rc;
    }
    const double sv[] = {cfg->marker_diameter_mm, cfg->tag_size_mm, cfg->plate_radius_mm,
                         cfg->base_radius_mm, cfg->gain, cfg->offset_dn, cfg->gain_jitter,
                         cfg->offset_jitter_dn, cfg->gradient, cfg->light_dir_o[0],
                         cfg->light_dir_o[1], cfg->light_dir_o[2], cfg->ambient,
                         cfg->blur_sigma_px, cfg->noise_sigma_dn};
    if (!finite_all(sv, static_cast<int>(sizeof sv / sizeof sv[0])))
        return HX_ENONFINITE;
    for (int m = 0; m < HX_MARKER_COUNT; m++)
        if (!std::isfinite(cfg->layout.p_plate_mm[m].x) ||
            !std::isfinite(cfg->layout.p_plate_mm[m].y))
            return HX_ENONFINITE;
    if (cfg->supersample < 1 || cfg->supersample > 16 || cfg->marker_diameter_mm <= 0.0 ||
        cfg->tag_size_mm <= 0.0 || cfg->plate_radius_mm <= 0.0 || cfg->blur_sigma_px < 0.0 ||
        cfg->noise_sigma_dn < 0.0 || cfg->ambient < 0.0 || cfg->ambient > 1.0 ||
        (cfg->style != HX_RENDER_DISCS && cfg->style != HX_RENDER_APRILTAGS) ||
        (cfg->plate_shape != HX_RENDER_PLATE_DISC && cfg->plate_shape != HX_RENDER_PLATE_HEXAGON))
        return HX_EINVAL;

    hx_render *r = new (std::nothrow) hx_render;
    if (r == nullptr)
        return HX_ENOSPC;
    r->cfg = *cfg;
    r->rig = *rig;
    try {
        for (int side = 0; side < 2; side++) {
            const hx_render_camera &c = rig->cam[side];
            const int W = c.width_px + 2, H = c.height_px + 2;
            r->rays[side].resize(static_cast<size_t>(W) * H);
            for (int j = 0; j < H; j++)
                for (int i = 0; i < W; i++) {
                    const double uv[2] = {i - 1.0, j - 1.0};
                    double xy[2] = {(uv[0] - c.cx_px) / c.fx_px, (uv[1] - c.cy_px) / c.fy_px};
                    if (cfg->distortion && hx_render_undistort(&c, uv, xy) != HX_OK) {
                        delete r;
                        return HX_EINVAL; // the lens model folds over inside the image
                    }
                    r->rays[side][static_cast<size_t>(j) * W + i] =
                        mul(c.R_o_cam, {xy[0], xy[1], 1.0});
                }
        }
        hx_prng rng;
        hx_prng_seed(&rng, cfg->seed);
        r->plate_fine.make(&rng, 321, 0.5, -80.0);
        r->plate_coarse.make(&rng, 33, 5.0, -80.0);
        r->table_fine.make(&rng, 1001, 2.0, -1000.0);
        r->table_coarse.make(&rng, 101, 20.0, -1000.0);
        for (int side = 0; side < 2; side++) {
            make_tile_cones(*r, side);
            render_background(*r, side);
        }
    } catch (const std::bad_alloc &) {
        delete r;
        return HX_ENOSPC;
    }

    const Albedo colours[HX_MARKER_COUNT] = {
        {{0.78f, 0.30f, 0.12f}}, // blue
        {{0.14f, 0.16f, 0.80f}}, // red
        {{0.12f, 0.80f, 0.86f}}, // yellow
        {{0.22f, 0.68f, 0.16f}}, // green
    };
    std::memcpy(r->marker_albedo, colours, sizeof colours);
    r->gauss.make();

    std::memset(r->tag, 1, sizeof r->tag);
    if (cfg->style == HX_RENDER_APRILTAGS) {
        apriltag_family_t *tf = tag36h11_create();
        if (tf == nullptr || tf->ncodes < HX_MARKER_COUNT || tf->total_width != kTagCells ||
            tf->width_at_border != 8 || tf->reversed_border) {
            if (tf)
                tag36h11_destroy(tf);
            delete r;
            return HX_EPROTO;
        }
        const int start = (tf->total_width - tf->width_at_border) / 2;
        for (int m = 0; m < HX_MARKER_COUNT; m++) {
            // white border ring, black border ring, data cells black...
            for (int y = start; y < start + tf->width_at_border; y++)
                for (int x = start; x < start + tf->width_at_border; x++)
                    r->tag[m][y][x] = 0;
            // ...then the code's 1 bits white, most significant bit first
            const uint64_t code = tf->codes[m];
            for (uint32_t i = 0; i < tf->nbits; i++)
                if ((code >> (tf->nbits - 1 - i)) & 1u)
                    r->tag[m][tf->bit_y[i] + start][tf->bit_x[i] + start] = 1;
        }
        tag36h11_destroy(tf);
    }
    *out = r;
    return HX_OK;
}

void hx_render_destroy(hx_render *r)
{
    delete r;
}

size_t hx_render_image_size(const hx_render *r, int side)
{
    if (r == nullptr || side < 0 || side > 1)
        return 0;
    return static_cast<size_t>(r->rig.cam[side].width_px) * r->rig.cam[side].height_px * 3;
}

} // extern "C"

namespace {

// The albedo of the pixels of one tile, [i0, i1) x [j0, j1), where the
// plate or board may show.  A pixel is shaded by the rule of
// render_background on the whole scene; where neither its centre nor (when
// supersampling) a corner sees the plate or board, that rule gives the
// background's value, which img already holds.
void shade_tile(const hx_render *r, const Scene &s, int side, int i0, int i1, int j0, int j1,
                cv::Mat &img)
{
    const V3 C = camera_centre(r->rig.cam[side]);
    const int S = r->cfg.supersample;
    const int cw = i1 - i0 + 1;
    int corner[(kTile + 1) * (kTile + 1)]; // plate or board region at the pixel corners, or 0
    for (int j = j0; j <= j1; j++)
        for (int i = i0; i <= i1; i++)
            corner[(j - j0) * cw + (i - i0)] =
                r->trace_object(s, C, r->ray_at(side, i - 0.5, j - 0.5), nullptr);
    for (int j = j0; j < j1; j++) {
        float *row = img.ptr<float>(j);
        for (int i = i0; i < i1; i++) {
            const int *c0 = &corner[(j - j0) * cw + (i - i0)], *c1 = c0 + cw;
            Albedo a;
            // at a pixel centre ray_at() returns the node itself
            const int rc = r->trace_object(s, C, r->ray_node(side, i, j), &a);
            // object ids never equal table ids: a corner on the object and the
            // centre on the table (or the reverse) means an edge in the pixel
            const bool uniform = rc ? c0[0] == rc && c0[1] == rc && c1[0] == rc && c1[1] == rc
                                    : !(c0[0] | c0[1] | c1[0] | c1[1]);
            if (S > 1 && !uniform)
                r->supersample(s, side, C, i, j, &row[3 * i]);
            else if (rc)
                std::memcpy(&row[3 * i], a.bgr, sizeof a.bgr);
        }
    }
}

// Albedo image of one camera, then lighting, blur and noise into out.
void render_view(const hx_render *r, const Scene &s, int side, uint64_t frame, uint8_t *out)
{
    const hx_render_camera &c = r->rig.cam[side];
    const hx_render_config &cfg = r->cfg;
    const int W = c.width_px, H = c.height_px;
    const int nx = (W + kTile - 1) / kTile, ny = (H + kTile - 1) / kTile;

    // a tile is traced when its ray cone meets the sphere round the object:
    // the angle between the cone's axis and the sphere's centre is at most the
    // cone's half-angle plus the sphere's angular radius
    const V3 to = sub(s.bound_centre, camera_centre(c));
    const double dist = std::sqrt(dot(to, to));
    const bool inside = !(dist > s.bound_radius_mm);
    const double reach = inside ? kPi : std::asin(s.bound_radius_mm / dist) + 1e-9; // + rounding
    auto meets = [&](const TileCone &t) {
        return inside ||
               std::acos(std::min(1.0, std::max(-1.0, dot(t.axis, to) / dist))) <= t.half + reach;
    };

    // lighting: the same for both cameras of a frame (it is the scene's)
    const Lighting L = frame_lighting(cfg, frame, W, H);
    const float gain = static_cast<float>(255.0 * L.gain), offset = static_cast<float>(L.offset);
    // the gradient's share of the gain along a row, once per channel value
    std::vector<float> gain_x(static_cast<size_t>(3) * W);
    for (int i = 0; i < W; i++)
        for (int k = 0; k < 3; k++)
            gain_x[3 * i + k] = gain * static_cast<float>(L.gx * (i - 0.5 * (W - 1)));
    // pixels [i0, i1) of a row whose gain is gain_j at the centre column,
    // albedo in src, lit into dst (src may be dst); OpenCV's intrinsics since
    // gcc -O2 leaves this loop scalar
    auto light = [&](const float *src, float *dst, int i0, int i1, float gain_j) {
        const float *gx = gain_x.data();
        int k = 3 * i0;
#if CV_SIMD
        const cv::v_float32 vg = cv::vx_setall_f32(gain_j), vo = cv::vx_setall_f32(offset);
        for (; k + cv::v_float32::nlanes <= 3 * i1; k += cv::v_float32::nlanes)
            cv::v_store(dst + k, cv::v_muladd(cv::vx_load(src + k), vg + cv::vx_load(gx + k), vo));
#endif
        for (; k < 3 * i1; k++)
            dst[k] = src[k] * (gain_j + gx[k]) + offset;
    };
    const std::vector<float> &bg = r->background[side];
    cv::Mat img(H, W, CV_32FC3);
    cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range &bands) {
        std::vector<char> hit(static_cast<size_t>(nx));
        for (int ty = bands.start; ty < bands.end; ty++) {
            const int j0 = ty * kTile, j1 = std::min(H, j0 + kTile);
            for (int tx = 0; tx < nx; tx++) {
                hit[tx] = meets(r->tiles[side][static_cast<size_t>(ty) * nx + tx]);
                if (!hit[tx])
                    continue;
                const int i0 = tx * kTile, i1 = std::min(W, i0 + kTile);
                for (int j = j0; j < j1; j++)
                    std::memcpy(img.ptr<float>(j) + 3 * i0,
                                &bg[(static_cast<size_t>(j) * W + i0) * 3],
                                sizeof(float) * 3 * (i1 - i0));
                shade_tile(r, s, side, i0, i1, j0, j1, img);
            }
            // the other tiles are lit straight from the background
            for (int j = j0; j < j1; j++) {
                float *row = img.ptr<float>(j);
                const float *bg_row = &bg[static_cast<size_t>(j) * W * 3];
                const float gain_j = gain * static_cast<float>(1.0 + L.gy * (j - 0.5 * (H - 1)));
                for (int tx = 0; tx < nx; tx++)
                    light(hit[tx] ? row : bg_row, row, tx * kTile, std::min(W, (tx + 1) * kTile),
                          gain_j);
            }
        }
    });
    if (cfg.blur_sigma_px > 0.0)
        cv::GaussianBlur(img, img, cv::Size(0, 0), cfg.blur_sigma_px, cfg.blur_sigma_px,
                         cv::BORDER_REFLECT);

    // one noise stream per row: the same bytes however the rows are shared out
    const uint64_t stream = cfg.seed * 0xD1B54A32D192ED03ull + 0x9E3779B97F4A7C15ull * (frame + 1) +
                            0xBF58476D1CE4E5B9ull * static_cast<uint64_t>(side + 1);
    const float sigma = static_cast<float>(cfg.noise_sigma_dn);
    cv::Mat bgr(H, W, CV_8UC3, out);
    if (!(sigma > 0.0f)) {
        img.convertTo(bgr, CV_8U);
        return;
    }
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range &rows) {
        cv::Mat noise(1, W, CV_32FC3);
        float *z = noise.ptr<float>();
        for (int j = rows.start; j < rows.end; j++) {
            // hx_prng scrambles the row's seed into cv::RNG's state
            hx_prng seeder;
            hx_prng_seed(&seeder, stream + 0x94D049BB133111EBull * static_cast<uint64_t>(j + 1));
            const uint64_t hi = hx_prng_u32(&seeder);
            cv::RNG rng((hi << 32) | hx_prng_u32(&seeder));
            r->gauss.fill(rng, sigma, z, 3 * W);
            // rounded to nearest and saturated to 0..255 by OpenCV's SIMD code
            cv::Mat o = bgr.row(j);
            cv::add(img.row(j), noise, o, cv::noArray(), CV_8U);
        }
    });
}

// Both views at once when both are asked for: two large tasks, where the
// loops inside render_view() would share the threads at half a dozen
// synchronisation points per view (OpenCV runs nested parallel loops
// serially).
void render_views(const hx_render *r, const Scene &s, uint64_t frame, uint8_t *left_bgr,
                  uint8_t *right_bgr)
{
    uint8_t *out[2] = {left_bgr, right_bgr};
    if (left_bgr && right_bgr) {
        cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range &sides) {
            for (int side = sides.start; side < sides.end; side++)
                render_view(r, s, side, frame, out[side]);
        });
        return;
    }
    for (int side = 0; side < 2; side++)
        if (out[side])
            render_view(r, s, side, frame, out[side]);
}

void set_frame(Scene &s, const hx_pose *pose, const hx_render_config &cfg)
{
    hx_render_pose_rot(pose, s.R);
    s.P = {pose->x_mm, pose->y_mm, pose->z_mm};
    s.n = {s.R[2], s.R[5], s.R[8]};
    V3 l = {cfg.light_dir_o[0], cfg.light_dir_o[1], cfg.light_dir_o[2]};
    const double ln = std::sqrt(dot(l, l));
    const double lambert = ln > 0.0 ? std::max(0.0, dot(s.n, l) / ln) : 1.0;
    // normalised so that a level plate is not darkened by the ambient share
    const double level = ln > 0.0 ? std::max(1e-6, l.z / ln) : 1.0;
    s.shade = cfg.ambient + (1.0 - cfg.ambient) * lambert / level;
}

} // namespace

extern "C" {

int hx_render_pair(hx_render *r, const hx_pose *plate, uint64_t frame, uint8_t *left_bgr,
                   uint8_t *right_bgr, hx_render_truth *truth)
{
    if (r == nullptr || plate == nullptr)
        return HX_EINVAL;
    const int rc = check_pose(plate);
    if (rc != HX_OK)
        return rc;
    Scene s;
    s.has_plate = true;
    set_frame(s, plate, r->cfg);
    s.bound_centre = s.P;
    s.bound_radius_mm = r->cfg.plate_radius_mm; // the hexagon's circumradius too

    if (truth != nullptr) {
        std::memset(truth, 0, sizeof *truth);
        const double h = 0.5 * r->cfg.tag_size_mm;
        const double off[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
        for (int m = 0; m < HX_MARKER_COUNT; m++) {
            const hx_vec3 q = r->cfg.layout.p_plate_mm[m];
            const V3 p = add(s.P, mul(s.R, {q.x, q.y, q.z}));
            truth->markers_o.p_mm[m] = hx_vec3_make(static_cast<float>(p.x),
                                                    static_cast<float>(p.y),
                                                    static_cast<float>(p.z));
            for (int side = 0; side < 2; side++) {
                const hx_render_camera &c = r->rig.cam[side];
                hx_render_view_truth &v = truth->view[side];
                const V3 pc = tmul(c.R_o_cam, sub(p, {c.t_o_cam_mm[0], c.t_o_cam_mm[1],
                                                     c.t_o_cam_mm[2]}));
                v.centre_cam_mm[m][0] = pc.x;
                v.centre_cam_mm[m][1] = pc.y;
                v.centre_cam_mm[m][2] = pc.z;
                const double po[3] = {p.x, p.y, p.z};
                double *uv = v.centre_px[m];
                v.visible[m] = hx_render_project(&c, r->cfg.distortion, po, uv) == HX_OK &&
                               uv[0] >= -0.5 && uv[1] >= -0.5 && uv[0] < c.width_px - 0.5 &&
                               uv[1] < c.height_px - 0.5;
                for (int k = 0; k < 4; k++) {
                    const V3 pk = add(s.P, mul(s.R, {q.x + off[k][0], q.y + off[k][1], q.z}));
                    const double pko[3] = {pk.x, pk.y, pk.z};
                    if (hx_render_project(&c, r->cfg.distortion, pko, v.tag_corner_px[m][k]) !=
                        HX_OK)
                        v.tag_corner_px[m][k][0] = v.tag_corner_px[m][k][1] = NAN;
                }
            }
        }
    }
    // markers not at z_P = 0 are drawn in the plate plane all the same
    render_views(r, s, frame, left_bgr, right_bgr);
    return HX_OK;
}

int hx_render_board_pair(hx_render *r, const hx_render_board *board, const hx_pose *board_pose,
                         uint64_t frame, uint8_t *left_bgr, uint8_t *right_bgr,
                         double *corners_px, int visible[2])
{
    if (r == nullptr || board == nullptr || board_pose == nullptr)
        return HX_EINVAL;
    const int rc = check_pose(board_pose);
    if (rc != HX_OK)
        return rc;
    if (board->cols < 2 || board->rows < 2 || !(board->square_mm > 0.0) ||
        !(board->margin_mm >= 0.0))
        return HX_EINVAL;
    Scene s;
    s.has_board = true;
    s.board = *board;
    set_frame(s, board_pose, r->cfg);
    {
        // the paper's rectangle, from (-margin - square, -margin - square)
        // to (cols square + margin, rows square + margin)
        const double lo = -board->margin_mm - board->square_mm;
        const double hx = board->cols * board->square_mm + board->margin_mm;
        const double hy = board->rows * board->square_mm + board->margin_mm;
        s.bound_centre = add(s.P, mul(s.R, {0.5 * (lo + hx), 0.5 * (lo + hy), 0.0}));
        s.bound_radius_mm = 0.5 * std::hypot(hx - lo, hy - lo);
    }

    for (int side = 0; side < 2; side++) {
        const hx_render_camera &c = r->rig.cam[side];
        int vis = 1;
        for (int j = 0; j < board->rows; j++)
            for (int i = 0; i < board->cols; i++) {
                const V3 p = add(s.P, mul(s.R, {i * board->square_mm, j * board->square_mm, 0.0}));
                const double po[3] = {p.x, p.y, p.z};
                double uv[2] = {NAN, NAN};
                if (hx_render_project(&c, r->cfg.distortion, po, uv) != HX_OK)
                    vis = 0;
                if (!(uv[0] >= 2.0 && uv[1] >= 2.0 && uv[0] <= c.width_px - 3.0 &&
                      uv[1] <= c.height_px - 3.0))
                    vis = 0;
                if (corners_px) {
                    double *o = corners_px +
                                2 * ((static_cast<size_t>(side) * board->rows + j) * board->cols + i);
                    o[0] = uv[0];
                    o[1] = uv[1];
                }
            }
        if (visible)
            visible[side] = vis;
    }
    render_views(r, s, frame, left_bgr, right_bgr);
    return HX_OK;
}

} // extern "C"
