#include "hexavis/prng.h"

#include <math.h>

static uint64_t splitmix64_next(uint64_t *x)
{
    uint64_t z = (*x += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

void hx_prng_seed(hx_prng *rng, uint64_t seed)
{
    /* splitmix64 never yields four zero words in a row, so the all-zero
     * state (a fixed point of xoshiro) cannot occur. */
    uint64_t a = splitmix64_next(&seed);
    uint64_t b = splitmix64_next(&seed);
    rng->s[0] = (uint32_t)a;
    rng->s[1] = (uint32_t)(a >> 32);
    rng->s[2] = (uint32_t)b;
    rng->s[3] = (uint32_t)(b >> 32);
    rng->spare_normal = 0.0f;
    rng->has_spare = 0;
}

uint32_t hx_prng_below(hx_prng *rng, uint32_t n)
{
    if (n == 0)
        return 0;
    /* Reject the top partial block so every residue is equally likely. */
    uint32_t limit = UINT32_MAX - UINT32_MAX % n;
    uint32_t x;
    do {
        x = hx_prng_u32(rng);
    } while (x >= limit);
    return x % n;
}

float hx_prng_normal(hx_prng *rng)
{
    if (rng->has_spare) {
        rng->has_spare = 0;
        return rng->spare_normal;
    }
    /* 1 - u lies in (0, 1], so the logarithm is finite. */
    float u1 = 1.0f - hx_prng_uniform(rng);
    float u2 = hx_prng_uniform(rng);
    float r = sqrtf(-2.0f * logf(u1));
    float phi = 6.28318530718f * u2;
    rng->spare_normal = r * sinf(phi);
    rng->has_spare = 1;
    return r * cosf(phi);
}
