// The simulated camera's calibration sets (see camera_sim.h).
#include "camera_sim.h"

#include "hexavis/prng.h"
#include "hexavis/status.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <algorithm>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

cv::Mat mat(const double *v, int rows, int cols)
{
    return cv::Mat(rows, cols, CV_64F, const_cast<double *>(v)).clone();
}

void put(const cv::Mat &m, double *v)
{
    cv::Mat d;
    m.convertTo(d, CV_64F);
    d = d.reshape(1, 1);
    std::memcpy(v, d.ptr<double>(), d.total() * sizeof(double));
}

void fill_K(const hx_render_camera &c, double K[9])
{
    const double k[9] = {c.fx_px, 0.0, c.cx_px, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 1.0};
    std::memcpy(K, k, sizeof k);
}

// E, F and the rectification from K, D, R, T.
int finish(hx_camsim_calib *c)
{
    const cv::Mat K1 = mat(c->K[0], 3, 3), K2 = mat(c->K[1], 3, 3);
    const cv::Mat D1 = mat(c->D[0], 1, 5), D2 = mat(c->D[1], 1, 5);
    const cv::Mat R = mat(c->R, 3, 3), T = mat(c->T, 3, 1);
    if (cv::norm(T) < 1e-9)
        return HX_EDEGENERATE;
    const cv::Mat Tx = (cv::Mat_<double>(3, 3) << 0, -c->T[2], c->T[1], c->T[2], 0, -c->T[0],
                        -c->T[1], c->T[0], 0);
    const cv::Mat E = Tx * R;
    const cv::Mat F = K2.inv().t() * E * K1.inv();
    put(E, c->E);
    put(F / F.at<double>(2, 2), c->F);
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(K1, D1, K2, D2, cv::Size(c->image_width, c->image_height), R, T, R1, R2,
                      P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
    put(R1, c->Rr[0]);
    put(R2, c->Rr[1]);
    put(P1, c->P[0]);
    put(P2, c->P[1]);
    put(Q, c->Q);
    return HX_OK;
}

} // namespace

extern "C" {

hx_camsim_error_config hx_camsim_default_error_config(void)
{
    hx_camsim_error_config e;
    e.baseline_mm = 0.5;
    e.focal_px = 3.0;
    e.principal_px = 2.0;
    e.rotation_rad = 1e-3;
    e.k1_delta = 0.0;
    e.seed = 7;
    return e;
}

int hx_camsim_true_calib(const hx_render_stereo *rig, hx_camsim_calib *out)
{
    if (rig == nullptr || out == nullptr)
        return HX_EINVAL;
    const hx_render_camera &l = rig->cam[HX_RENDER_LEFT], &r = rig->cam[HX_RENDER_RIGHT];
    if (l.width_px != r.width_px || l.height_px != r.height_px || l.width_px <= 0 ||
        l.height_px <= 0)
        return HX_EINVAL;
    std::memset(out, 0, sizeof *out);
    out->image_width = l.width_px;
    out->image_height = l.height_px;
    out->square_mm = 25.0;
    fill_K(l, out->K[0]);
    fill_K(r, out->K[1]);
    std::memcpy(out->D[0], l.dist, sizeof l.dist);
    std::memcpy(out->D[1], r.dist, sizeof r.dist);
    // x_r = Rrᵀ (Rl x_l + tl - tr)
    const cv::Mat Rl = mat(l.R_o_cam, 3, 3), Rr = mat(r.R_o_cam, 3, 3);
    const cv::Mat tl = mat(l.t_o_cam_mm, 3, 1), tr = mat(r.t_o_cam_mm, 3, 1);
    put(Rr.t() * Rl, out->R);
    put(Rr.t() * (tl - tr), out->T);
    return finish(out);
}

int hx_camsim_calibrated(const hx_render_stereo *rig, const hx_camsim_error_config *err,
                         hx_camsim_calib *out, hx_camsim_error *applied)
{
    if (err == nullptr)
        return HX_EINVAL;
    const double v[] = {err->baseline_mm, err->focal_px, err->principal_px, err->rotation_rad,
                        err->k1_delta};
    for (double x : v)
        if (!std::isfinite(x))
            return HX_ENONFINITE;
    if (err->baseline_mm < 0.0 || err->focal_px < 0.0 || err->principal_px < 0.0 ||
        err->rotation_rad < 0.0)
        return HX_EINVAL;
    int rc = hx_camsim_true_calib(rig, out);
    if (rc != HX_OK)
        return rc;
    hx_prng rng;
    hx_prng_seed(&rng, err->seed);
    auto sign = [&rng]() { return (hx_prng_u32(&rng) & 1u) ? 1.0 : -1.0; };
    hx_camsim_error a;
    std::memset(&a, 0, sizeof a);

    a.baseline_mm = sign() * err->baseline_mm;
    const double b = std::sqrt(out->T[0] * out->T[0] + out->T[1] * out->T[1] +
                               out->T[2] * out->T[2]);
    if (b + a.baseline_mm <= 0.0)
        return HX_EINVAL;
    for (double &t : out->T)
        t *= (b + a.baseline_mm) / b;

    for (int s = 0; s < 2; s++) {
        a.fx_px[s] = sign() * err->focal_px;
        a.fy_px[s] = sign() * err->focal_px;
        const double ang = 2.0 * kPi * static_cast<double>(hx_prng_uniform(&rng));
        a.cx_px[s] = err->principal_px * std::cos(ang);
        a.cy_px[s] = err->principal_px * std::sin(ang);
        out->K[s][0] += a.fx_px[s];
        out->K[s][4] += a.fy_px[s];
        out->K[s][2] += a.cx_px[s];
        out->K[s][5] += a.cy_px[s];
        out->D[s][0] += err->k1_delta;
    }

    // a uniformly distributed axis: z uniform in [-1, 1], azimuth uniform
    const double z = 2.0 * static_cast<double>(hx_prng_uniform(&rng)) - 1.0;
    const double az = 2.0 * kPi * static_cast<double>(hx_prng_uniform(&rng));
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    a.rot_vec_rad[0] = err->rotation_rad * s * std::cos(az);
    a.rot_vec_rad[1] = err->rotation_rad * s * std::sin(az);
    a.rot_vec_rad[2] = err->rotation_rad * z;
    cv::Mat dR;
    cv::Rodrigues(mat(a.rot_vec_rad, 3, 1), dR);
    put(dR * mat(out->R, 3, 3), out->R);

    rc = finish(out);
    if (rc == HX_OK && applied != nullptr)
        *applied = a;
    return rc;
}

int hx_camsim_cv_project(const hx_render_camera *cam, int distort, const double *p_o_mm,
                         size_t n, double *uv_px)
{
    if (cam == nullptr || p_o_mm == nullptr || uv_px == nullptr || n == 0)
        return HX_EINVAL;
    // camera <- {O}: R_o_camᵀ, -R_o_camᵀ t
    const cv::Mat Rco = mat(cam->R_o_cam, 3, 3).t();
    const cv::Mat tvec = -Rco * mat(cam->t_o_cam_mm, 3, 1);
    cv::Mat rvec;
    cv::Rodrigues(Rco, rvec);
    double K[9];
    fill_K(*cam, K);
    cv::Mat D = distort ? mat(cam->dist, 1, 5) : cv::Mat::zeros(1, 5, CV_64F);
    std::vector<cv::Point3d> obj(n);
    for (size_t i = 0; i < n; i++)
        obj[i] = cv::Point3d(p_o_mm[3 * i], p_o_mm[3 * i + 1], p_o_mm[3 * i + 2]);
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, rvec, tvec, mat(K, 3, 3), D, img);
    for (size_t i = 0; i < n; i++) {
        uv_px[2 * i] = img[i].x;
        uv_px[2 * i + 1] = img[i].y;
    }
    return HX_OK;
}

int hx_camsim_cv_find_chessboard(const uint8_t *bgr, int width, int height, int cols, int rows,
                                 double *corners_px)
{
    if (bgr == nullptr || corners_px == nullptr || width <= 0 || height <= 0 || cols <= 0 ||
        rows <= 0)
        return HX_EINVAL;
    const cv::Mat img(height, width, CV_8UC3, const_cast<uint8_t *>(bgr));
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    std::vector<cv::Point2f> c;
    if (!cv::findChessboardCorners(grey, cv::Size(cols, rows), c,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return HX_EDEGENERATE;
    cv::cornerSubPix(grey, c, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    for (size_t i = 0; i < c.size(); i++) {
        corners_px[2 * i] = c[i].x;
        corners_px[2 * i + 1] = c[i].y;
    }
    return HX_OK;
}

int hx_camsim_write_png(const char *path, const uint8_t *bgr, int width, int height)
{
    if (path == nullptr || bgr == nullptr || width <= 0 || height <= 0)
        return HX_EINVAL;
    try {
        const cv::Mat img(height, width, CV_8UC3, const_cast<uint8_t *>(bgr));
        return cv::imwrite(path, img) ? HX_OK : HX_EPROTO;
    } catch (const cv::Exception &) {
        return HX_EPROTO;
    }
}

} // extern "C"
