/*
 * The test every configuration applies to a setting that must be a finite,
 * non-negative number (a weight, a distance, a coefficient). Internal to
 * lib/.
 */
#ifndef HEXAVIS_CHECK_H
#define HEXAVIS_CHECK_H

#include <math.h>

#include "hexavis/status.h"

/* HX_OK, HX_ENONFINITE (NaN or infinite) or HX_EINVAL (negative). */
static inline int hx_check_nonneg(float v)
{
    if (!isfinite(v))
        return HX_ENONFINITE;
    return v >= 0.0f ? HX_OK : HX_EINVAL;
}

#endif
