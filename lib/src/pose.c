#include "hexavis/pose.h"

#include "hexavis/status.h"

#include <math.h>
#include <stddef.h>

hx_pose_config hx_pose_default_config(void)
{
    hx_pose_config cfg;
    cfg.robot_from_cam = hx_xform_identity();
    cfg.layout = hx_marker_default_layout();
    return cfg;
}

bool hx_pose_is_finite(const hx_pose *p)
{
    return isfinite(p->x_mm) && isfinite(p->y_mm) && isfinite(p->z_mm) &&
           isfinite(p->alpha_rad) && isfinite(p->beta_rad) && isfinite(p->gamma_rad);
}

hx_mat3 hx_rot_from_zyx(float alpha_rad, float beta_rad, float gamma_rad)
{
    float ca = cosf(alpha_rad), sa = sinf(alpha_rad);
    float cb = cosf(beta_rad), sb = sinf(beta_rad);
    float cg = cosf(gamma_rad), sg = sinf(gamma_rad);
    hx_mat3 r = {{{ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg},
                  {sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg},
                  {-sb, cb * sg, cb * cg}}};
    return r;
}

void hx_rot_to_zyx(const hx_mat3 *R, float *alpha_rad, float *beta_rad, float *gamma_rad)
{
    float cb = sqrtf(R->m[0][0] * R->m[0][0] + R->m[1][0] * R->m[1][0]);
    *beta_rad = atan2f(-R->m[2][0], cb);
    if (cb > 1e-6f) {
        *alpha_rad = atan2f(R->m[1][0], R->m[0][0]);
        *gamma_rad = atan2f(R->m[2][1], R->m[2][2]);
    } else {
        *alpha_rad = atan2f(-R->m[0][1], R->m[1][1]);
        *gamma_rad = 0.0f;
    }
}

void hx_rot_to_quat(const hx_mat3 *R, float q[4])
{
    const float (*m)[3] = R->m;
    float tr = m[0][0] + m[1][1] + m[2][2];
    /* Shepperd: divide by the largest of the four candidates, never by a
     * small number. */
    if (tr > m[0][0] && tr > m[1][1] && tr > m[2][2]) {
        float s = 2.0f * sqrtf(1.0f + tr);
        q[0] = 0.25f * s;
        q[1] = (m[2][1] - m[1][2]) / s;
        q[2] = (m[0][2] - m[2][0]) / s;
        q[3] = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        float s = 2.0f * sqrtf(1.0f + m[0][0] - m[1][1] - m[2][2]);
        q[0] = (m[2][1] - m[1][2]) / s;
        q[1] = 0.25f * s;
        q[2] = (m[0][1] + m[1][0]) / s;
        q[3] = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        float s = 2.0f * sqrtf(1.0f + m[1][1] - m[0][0] - m[2][2]);
        q[0] = (m[0][2] - m[2][0]) / s;
        q[1] = (m[0][1] + m[1][0]) / s;
        q[2] = 0.25f * s;
        q[3] = (m[1][2] + m[2][1]) / s;
    } else {
        float s = 2.0f * sqrtf(1.0f + m[2][2] - m[0][0] - m[1][1]);
        q[0] = (m[1][0] - m[0][1]) / s;
        q[1] = (m[0][2] + m[2][0]) / s;
        q[2] = (m[1][2] + m[2][1]) / s;
        q[3] = 0.25f * s;
    }
    float sign = q[0] < 0.0f ? -1.0f : 1.0f;
    float inv = sign / sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        q[i] *= inv;
}

/* Columns x, y, z of the frame whose z is the normal of plane(R, Y, G) and
 * whose x is blue->red within that plane. */
static int marker_frame(const hx_marker_set *s, hx_mat3 *F)
{
    hx_plane pl;
    int rc = hx_plane_from_points(&s->p_mm[HX_MARKER_RED], &s->p_mm[HX_MARKER_YELLOW],
                                  &s->p_mm[HX_MARKER_GREEN], &pl);
    if (rc != HX_OK)
        return rc;
    hx_vec3 z = pl.n;
    hx_vec3 br = hx_vec3_sub(s->p_mm[HX_MARKER_RED], s->p_mm[HX_MARKER_BLUE]);
    hx_vec3 x = hx_vec3_sub(br, hx_vec3_scale(z, hx_vec3_dot(br, z)));
    float nx = hx_vec3_norm(x);
    if (!(nx > 1e-3f * hx_vec3_norm(br)))
        return HX_EDEGENERATE;
    x = hx_vec3_scale(x, 1.0f / nx);
    hx_vec3 y = hx_vec3_cross(z, x);
    hx_vec3 cols[3] = {x, y, z};
    for (int c = 0; c < 3; c++) {
        F->m[0][c] = cols[c].x;
        F->m[1][c] = cols[c].y;
        F->m[2][c] = cols[c].z;
    }
    return HX_OK;
}

int hx_pose_from_markers(const hx_pose_config *cfg, const hx_marker_set *markers_cam,
                         hx_pose_result *out)
{
    if (cfg == NULL || markers_cam == NULL || out == NULL)
        return HX_EINVAL;
    hx_marker_set m;
    for (int i = 0; i < HX_MARKER_COUNT; i++) {
        if (!hx_vec3_isfinite(markers_cam->p_mm[i]))
            return HX_ENONFINITE;
        m.p_mm[i] = hx_xform_apply(&cfg->robot_from_cam, markers_cam->p_mm[i]);
    }
    hx_marker_set layout;
    for (int i = 0; i < HX_MARKER_COUNT; i++)
        layout.p_mm[i] = cfg->layout.p_plate_mm[i];

    /* The same construction in both frames: R maps the layout's marker frame
     * onto the measured one, R = F_meas F_layoutᵀ. */
    hx_mat3 f_meas, f_layout;
    int rc = marker_frame(&m, &f_meas);
    if (rc == HX_OK)
        rc = marker_frame(&layout, &f_layout);
    if (rc != HX_OK)
        return rc;
    hx_mat3 f_layout_t = hx_mat3_transpose(&f_layout);
    out->R = hx_mat3_mul(&f_meas, &f_layout_t);

    hx_vec3 blue_offset = hx_mat3_mul_vec(&out->R, cfg->layout.p_plate_mm[HX_MARKER_BLUE]);
    hx_vec3 origin = hx_vec3_sub(m.p_mm[HX_MARKER_BLUE], blue_offset);
    out->pose.x_mm = origin.x;
    out->pose.y_mm = origin.y;
    out->pose.z_mm = origin.z;
    hx_rot_to_zyx(&out->R, &out->pose.alpha_rad, &out->pose.beta_rad, &out->pose.gamma_rad);
    hx_rot_to_quat(&out->R, out->quat_wxyz);
    out->markers = m;
    return HX_OK;
}

float hx_angle_wrap_pi(float a_rad)
{
    const float pi = 3.14159265358979f;
    if (a_rad >= -pi && a_rad < pi)
        return a_rad;
    /* fmodf is exact, where a - 2π floor(...) loses the low bits of a
     * large angle and can land outside the range; one rounding at most
     * after it, and a final one that may reach π is taken to -π. */
    float r = fmodf(a_rad, 2.0f * pi);
    if (r >= pi)
        r -= 2.0f * pi;
    else if (r < -pi)
        r += 2.0f * pi;
    return r >= pi ? -pi : r;
}
