#include "hexavis/markers.h"

#include "hexavis/status.h"

#include <math.h>
#include <stddef.h>

#include "check.h"

hx_marker_layout hx_marker_default_layout(void)
{
    const float r = 40.0f, c120 = -0.5f, s120 = 0.866025404f;
    hx_marker_layout l;
    l.p_plate_mm[HX_MARKER_BLUE] = hx_vec3_make(0.0f, 0.0f, 0.0f);
    l.p_plate_mm[HX_MARKER_RED] = hx_vec3_make(r, 0.0f, 0.0f);
    l.p_plate_mm[HX_MARKER_YELLOW] = hx_vec3_make(r * c120, r * s120, 0.0f);
    l.p_plate_mm[HX_MARKER_GREEN] = hx_vec3_make(r * c120, -r * s120, 0.0f);
    return l;
}

int hx_plane_from_points(const hx_vec3 *a, const hx_vec3 *b, const hx_vec3 *c,
                         hx_plane *out)
{
    if (a == NULL || b == NULL || c == NULL || out == NULL)
        return HX_EINVAL;
    if (!hx_vec3_isfinite(*a) || !hx_vec3_isfinite(*b) || !hx_vec3_isfinite(*c))
        return HX_ENONFINITE;
    hx_vec3 ab = hx_vec3_sub(*b, *a), ac = hx_vec3_sub(*c, *a);
    hx_vec3 n = hx_vec3_cross(ab, ac);
    float area2 = hx_vec3_norm(n);
    float edge2 = fmaxf(hx_vec3_dot(ab, ab),
                        fmaxf(hx_vec3_dot(ac, ac),
                              hx_vec3_dot(hx_vec3_sub(*c, *b), hx_vec3_sub(*c, *b))));
    /* Relative test: the normal of a nearly straight triangle is all noise. */
    if (!(area2 > 1e-6f * edge2))
        return HX_EDEGENERATE;
    out->n = hx_vec3_scale(n, 1.0f / area2);
    out->d_mm = -hx_vec3_dot(out->n, *a);
    return HX_OK;
}

float hx_plane_signed_distance(const hx_plane *plane, hx_vec3 p)
{
    return hx_vec3_dot(plane->n, p) + plane->d_mm;
}

hx_markers_cost_config hx_markers_default_cost_config(const hx_marker_layout *layout)
{
    hx_markers_cost_config cfg;
    for (int j = 0; j < 3; j++) {
        cfg.ref_dist_mm[j] = hx_vec3_dist(layout->p_plate_mm[HX_MARKER_RED + j],
                                          layout->p_plate_mm[HX_MARKER_BLUE]);
        cfg.w_dist_per_mm[j] = 1.0f;
    }
    cfg.w_plane_per_mm = 1.0f;
    return cfg;
}

int hx_markers_check_cost_config(const hx_markers_cost_config *cfg)
{
    if (cfg == NULL)
        return HX_EINVAL;
    int rc = hx_check_nonneg(cfg->w_plane_per_mm);
    for (int j = 0; j < 3 && rc == HX_OK; j++)
        if ((rc = hx_check_nonneg(cfg->ref_dist_mm[j])) == HX_OK)
            rc = hx_check_nonneg(cfg->w_dist_per_mm[j]);
    return rc;
}

int hx_markers_evaluate(const hx_markers_cost_config *cfg, const hx_marker_set *set,
                        hx_markers_errors *out)
{
    if (set == NULL || out == NULL)
        return HX_EINVAL;
    int rc = hx_markers_check_cost_config(cfg);
    if (rc != HX_OK)
        return rc;
    const hx_vec3 *p = set->p_mm;
    hx_plane plane;
    rc = hx_plane_from_points(&p[HX_MARKER_RED], &p[HX_MARKER_YELLOW], &p[HX_MARKER_GREEN],
                              &plane);
    if (rc != HX_OK)
        return rc;
    if (!hx_vec3_isfinite(p[HX_MARKER_BLUE]))
        return HX_ENONFINITE;
    hx_markers_errors e;
    float cost = 0.0f;
    for (int j = 0; j < 3; j++) {
        float d = hx_vec3_dist(p[HX_MARKER_RED + j], p[HX_MARKER_BLUE]);
        e.dist_err_mm[j] = fabsf(d - cfg->ref_dist_mm[j]);
        cost += cfg->w_dist_per_mm[j] * e.dist_err_mm[j];
    }
    e.plane_dist_mm = fabsf(hx_plane_signed_distance(&plane, p[HX_MARKER_BLUE]));
    e.cost = cost + cfg->w_plane_per_mm * e.plane_dist_mm;
    /* Finite coordinates far apart can still overflow a distance; J then
     * holds it (a weight of 0 times it is NaN, and a sum with it +inf). */
    if (!isfinite(e.cost))
        return HX_ENONFINITE;
    *out = e;
    return HX_OK;
}
