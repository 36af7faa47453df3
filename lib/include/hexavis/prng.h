/**
 * @file prng.h
 * @brief A small seedable pseudo-random generator with its state in a struct.
 *
 * rand() is neither reentrant nor the same across C libraries, and BFO,
 * the synthetic scenes and the simulator must give identical results for a
 * seed on every target.  The generator is xoshiro128** (Blackman and Vigna),
 * seeded through splitmix64: 32-bit arithmetic only, which suits a
 * Cortex-M4, and a period of 2^128 - 1.
 */
#ifndef HEXAVIS_PRNG_H
#define HEXAVIS_PRNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hx_prng {
    uint32_t s[4];
    float spare_normal; /**< second value of the last Box-Muller pair */
    int has_spare;
} hx_prng;

/** @brief Seed the generator; every seed, 0 included, gives a valid state. */
void hx_prng_seed(hx_prng *rng, uint64_t seed);

/* The three draws below are inline: BFO's tumble makes 12 of them per move,
 * and as calls they cost a third of its time, most of it in storing and
 * reloading the state that an inlined loop keeps in registers. */

/** @brief The next 32 random bits. */
static inline uint32_t hx_prng_u32(hx_prng *rng)
{
    uint32_t *s = rng->s;
    uint32_t x = s[1] * 5u;
    uint32_t result = ((x << 7) | (x >> 25)) * 9u;
    uint32_t t = s[1] << 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = (s[3] << 11) | (s[3] >> 21);
    return result;
}

/** @brief Uniform in [0, 1), with 24 random bits (a float's whole mantissa). */
static inline float hx_prng_uniform(hx_prng *rng)
{
    return (float)(hx_prng_u32(rng) >> 8) * 0x1.0p-24f;
}

/**
 * @brief Uniform in [lo, hi]: lo + (hi - lo) u with u in [0, 1) may round
 *        to hi itself.  hi - lo must be finite.
 */
static inline float hx_prng_range(hx_prng *rng, float lo, float hi)
{
    return lo + (hi - lo) * hx_prng_uniform(rng);
}

/** @brief Uniform integer in [0, n), without modulo bias; 0 when n is 0. */
uint32_t hx_prng_below(hx_prng *rng, uint32_t n);

/** @brief Standard normal (mean 0, deviation 1), by the Box-Muller transform. */
float hx_prng_normal(hx_prng *rng);

#ifdef __cplusplus
}
#endif
#endif
