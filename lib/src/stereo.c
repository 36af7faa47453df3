#include "hexavis/stereo.h"

#include "hexavis/status.h"

#include <math.h>
#include <stddef.h>

hx_stereo_rig hx_stereo_default_rig(void)
{
    hx_stereo_rig rig;
    rig.baseline_mm = 120.0f;
    rig.fx_px = 700.0f;
    rig.fy_px = 700.0f;
    rig.cx_px = 320.0f;
    rig.cy_px = 240.0f;
    rig.cx_right_px = 320.0f;
    return rig;
}

int hx_stereo_check_rig(const hx_stereo_rig *rig)
{
    if (rig == NULL)
        return HX_EINVAL;
    if (!isfinite(rig->baseline_mm) || !isfinite(rig->fx_px) ||
        !isfinite(rig->fy_px) || !isfinite(rig->cx_px) ||
        !isfinite(rig->cy_px) || !isfinite(rig->cx_right_px))
        return HX_ENONFINITE;
    if (!(rig->baseline_mm > 0.0f) || !(rig->fx_px > 0.0f) ||
        !(rig->fy_px > 0.0f))
        return HX_EINVAL;
    return HX_OK;
}

int hx_stereo_triangulate_corrected(const hx_stereo_rig *rig,
                                    const hx_stereo_obs *obs,
                                    const hx_stereo_obs *delta,
                                    hx_vec3 *out_mm)
{
    if (rig == NULL || obs == NULL || out_mm == NULL)
        return HX_EINVAL;
    float ul = obs->ul_px, vl = obs->vl_px, ur = obs->ur_px;
    if (!isfinite(ul) || !isfinite(vl) || !isfinite(ur))
        return HX_ENONFINITE;
    if (delta != NULL) {
        if (!isfinite(delta->ul_px) || !isfinite(delta->vl_px) || !isfinite(delta->ur_px))
            return HX_ENONFINITE;
        ul += delta->ul_px;
        vl += delta->vl_px;
        ur += delta->ur_px;
    }
    float disparity = (ul - rig->cx_px) - (ur - rig->cx_right_px);
    /* Written as a negated comparison so that a NaN disparity is refused
     * too.  Finite coordinates ~1e38 px apart (or a correction that takes
     * one past FLT_MAX) overflow it to an infinity, or to a NaN, and an
     * infinite disparity would "succeed" with the point at the origin. */
    if (!(disparity > 0.0f) || !isfinite(disparity))
        return HX_EDISPARITY;
    float z = rig->baseline_mm * rig->fx_px / disparity;
    hx_vec3 p = hx_vec3_make(z * (ul - rig->cx_px) / rig->fx_px,
                             z * (vl - rig->cy_px) / rig->fy_px, z);
    /* A subnormal disparity overflows the depth, and a tiny one with a far
     * off-axis coordinate overflows x or y. */
    if (!hx_vec3_isfinite(p))
        return HX_EDISPARITY;
    *out_mm = p;
    return HX_OK;
}

int hx_stereo_triangulate(const hx_stereo_rig *rig, const hx_stereo_obs *obs,
                          hx_vec3 *out_mm)
{
    return hx_stereo_triangulate_corrected(rig, obs, NULL, out_mm);
}

int hx_stereo_project(const hx_stereo_rig *rig, const hx_vec3 *p_mm,
                      hx_stereo_obs *out, float jac[3][3])
{
    if (rig == NULL || p_mm == NULL || out == NULL)
        return HX_EINVAL;
    if (!hx_vec3_isfinite(*p_mm))
        return HX_ENONFINITE;
    if (!(p_mm->z > 0.0f))
        return HX_EDEGENERATE;
    float inv_z = 1.0f / p_mm->z;
    float xr = p_mm->x - rig->baseline_mm;
    float ul = rig->fx_px * p_mm->x * inv_z + rig->cx_px;
    float vl = rig->fy_px * p_mm->y * inv_z + rig->cy_px;
    float ur = rig->fx_px * xr * inv_z + rig->cx_right_px;
    /* A point just in front of the camera plane (or far off-axis) has no
     * float image: 1/Z or f X / Z overflows.  One test on the sum serves
     * the common case (a sum is finite only if every term is); finite terms
     * can overflow it too, so then each is looked at. */
    if (!isfinite(ul + vl + ur) && !(isfinite(ul) && isfinite(vl) && isfinite(ur)))
        return HX_EDEGENERATE;
    if (jac != NULL) {
        float fx_z = rig->fx_px * inv_z, fy_z = rig->fy_px * inv_z;
        float jxz = -fx_z * p_mm->x * inv_z, jyz = -fy_z * p_mm->y * inv_z,
              jrz = -fx_z * xr * inv_z;
        /* ... nor, a little further out, a float Jacobian (1/Z^2). */
        if (!isfinite(fx_z + fy_z + jxz + jyz + jrz) &&
            !(isfinite(fx_z) && isfinite(fy_z) && isfinite(jxz) && isfinite(jyz) &&
              isfinite(jrz)))
            return HX_EDEGENERATE;
        jac[0][0] = fx_z;
        jac[0][1] = 0.0f;
        jac[0][2] = jxz;
        jac[1][0] = 0.0f;
        jac[1][1] = fy_z;
        jac[1][2] = jyz;
        jac[2][0] = fx_z;
        jac[2][1] = 0.0f;
        jac[2][2] = jrz;
    }
    out->ul_px = ul;
    out->vl_px = vl;
    out->ur_px = ur;
    return HX_OK;
}
