#include "hexavis/outer.h"

#include "hexavis/status.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

#define DEG_F 0.0174532925199433f

hx_outer_config hx_outer_default_config(void)
{
    hx_outer_config c;
    c.gain = 0.6f;
    c.max_step_mm = 2.0f;
    c.max_step_rad = 0.5f * DEG_F;
    c.max_offset_mm = 5.0f;
    c.max_offset_rad = 2.0f * DEG_F;
    c.tol_mm = 0.05f;
    c.tol_rad = 0.06f * DEG_F;
    c.max_iterations = 4;
    return c;
}

int hx_outer_init(hx_outer *o, const hx_outer_config *cfg)
{
    if (o == NULL || cfg == NULL)
        return HX_EINVAL;
    const float v[] = {cfg->gain, cfg->max_step_mm, cfg->max_step_rad, cfg->max_offset_mm,
                       cfg->max_offset_rad, cfg->tol_mm, cfg->tol_rad};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        if (!isfinite(v[i]))
            return HX_ENONFINITE;
    if (!(cfg->gain > 0.0f && cfg->gain <= 1.0f) || !(cfg->max_step_mm > 0.0f) ||
        !(cfg->max_step_rad > 0.0f) || !(cfg->max_offset_mm > 0.0f) ||
        !(cfg->max_offset_rad > 0.0f) || !(cfg->tol_mm >= 0.0f) || !(cfg->tol_rad >= 0.0f) ||
        cfg->max_iterations < 1)
        return HX_EINVAL;
    o->cfg = *cfg;
    hx_outer_reset(o);
    return HX_OK;
}

void hx_outer_reset(hx_outer *o)
{
    hx_pose zero = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    o->offset = zero;
    o->iterations = 0;
}

void hx_outer_target(hx_outer *o) { o->iterations = 0; }

static float clip(float v, float limit, bool *clipped)
{
    if (v > limit) {
        *clipped = true;
        return limit;
    }
    if (v < -limit) {
        *clipped = true;
        return -limit;
    }
    return v;
}

/* |(x, y, z)|, also where the sum of squares would overflow (a component
 * past ~1.8e19) or underflow; infinite only when the length itself is past
 * FLT_MAX.  Ordinary lengths take the plain formula, bit for bit. */
static float norm3(float x, float y, float z)
{
    float n2 = x * x + y * y + z * z;
    if (isfinite(n2) && n2 >= FLT_MIN)
        return sqrtf(n2);
    float m = fmaxf(fabsf(x), fmaxf(fabsf(y), fabsf(z)));
    if (m == 0.0f)
        return 0.0f;
    x /= m;
    y /= m;
    z /= m;
    return m * sqrtf(x * x + y * y + z * z);
}

/* Scales (x, y, z) down to a length of at most limit. */
static void clip_norm(float *x, float *y, float *z, float limit, bool *clipped)
{
    float n = norm3(*x, *y, *z);
    if (n > limit) {
        float s = limit / n;
        *x *= s;
        *y *= s;
        *z *= s;
        *clipped = true;
    }
}

int hx_outer_update(hx_outer *o, const hx_pose *desired, const hx_pose *measured,
                    hx_outer_step *step)
{
    if (o == NULL || desired == NULL || measured == NULL)
        return HX_EINVAL;
    if (!hx_pose_is_finite(desired) || !hx_pose_is_finite(measured))
        return HX_ENONFINITE;
    hx_outer_step s;
    s.error.x_mm = desired->x_mm - measured->x_mm;
    s.error.y_mm = desired->y_mm - measured->y_mm;
    s.error.z_mm = desired->z_mm - measured->z_mm;
    s.error.alpha_rad = hx_angle_wrap_pi(desired->alpha_rad - measured->alpha_rad);
    s.error.beta_rad = hx_angle_wrap_pi(desired->beta_rad - measured->beta_rad);
    s.error.gamma_rad = hx_angle_wrap_pi(desired->gamma_rad - measured->gamma_rad);
    s.error_mm = norm3(s.error.x_mm, s.error.y_mm, s.error.z_mm);
    /* Finite poses can still be too far apart for a float to hold the
     * difference (a coordinate or an angle ~1e38 either way); that would
     * put an infinity or a NaN into the offset for good. */
    if (!hx_pose_is_finite(&s.error) || !isfinite(s.error_mm))
        return HX_EINVAL;
    s.error_rad = fmaxf(fabsf(s.error.alpha_rad),
                        fmaxf(fabsf(s.error.beta_rad), fabsf(s.error.gamma_rad)));
    s.converged = s.error_mm <= o->cfg.tol_mm && s.error_rad <= o->cfg.tol_rad;
    s.step_clipped = false;
    s.offset_clipped = false;
    if (!s.converged) {
        const hx_outer_config *c = &o->cfg;
        float dx = c->gain * s.error.x_mm, dy = c->gain * s.error.y_mm,
              dz = c->gain * s.error.z_mm;
        clip_norm(&dx, &dy, &dz, c->max_step_mm, &s.step_clipped);
        float da = clip(c->gain * s.error.alpha_rad, c->max_step_rad, &s.step_clipped);
        float db = clip(c->gain * s.error.beta_rad, c->max_step_rad, &s.step_clipped);
        float dg = clip(c->gain * s.error.gamma_rad, c->max_step_rad, &s.step_clipped);
        hx_pose *off = &o->offset;
        off->x_mm += dx;
        off->y_mm += dy;
        off->z_mm += dz;
        clip_norm(&off->x_mm, &off->y_mm, &off->z_mm, c->max_offset_mm, &s.offset_clipped);
        off->alpha_rad = clip(off->alpha_rad + da, c->max_offset_rad, &s.offset_clipped);
        off->beta_rad = clip(off->beta_rad + db, c->max_offset_rad, &s.offset_clipped);
        off->gamma_rad = clip(off->gamma_rad + dg, c->max_offset_rad, &s.offset_clipped);
        o->iterations++;
    }
    s.exhausted = !s.converged && o->iterations >= o->cfg.max_iterations;
    if (step != NULL)
        *step = s;
    return HX_OK;
}

void hx_outer_reference_with(const hx_pose *offset, const hx_pose *desired,
                             hx_pose *reference)
{
    reference->x_mm = desired->x_mm + offset->x_mm;
    reference->y_mm = desired->y_mm + offset->y_mm;
    reference->z_mm = desired->z_mm + offset->z_mm;
    reference->alpha_rad = desired->alpha_rad + offset->alpha_rad;
    reference->beta_rad = desired->beta_rad + offset->beta_rad;
    reference->gamma_rad = desired->gamma_rad + offset->gamma_rad;
}

void hx_outer_reference(const hx_outer *o, const hx_pose *desired, hx_pose *reference)
{
    hx_outer_reference_with(&o->offset, desired, reference);
}
