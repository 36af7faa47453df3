/**
 * @file co_busload.h
 * @brief Worst-case CAN bus-load arithmetic for a cyclic schedule, so that a
 *        PDO layout and cycle rate can be checked before they reach a bus.
 *
 * A classic data frame with an 11-bit identifier and n data bytes has
 * 47 + 8n bits including the 3-bit intermission; of them the 34 + 8n bits
 * from start-of-frame to the end of the CRC are subject to bit stuffing,
 * which in the worst case inserts one bit after every 4 from the second
 * onwards: floor((34 + 8n - 1) / 4) = 8 + 2n.  Hence 55 + 10n bits; with a
 * 29-bit identifier 54 + 8n are stuffed and the total is 80 + 10n.
 * docs/can-bus-load.md works the project's numbers.
 */
#ifndef HEXAVIS_CO_BUSLOAD_H
#define HEXAVIS_CO_BUSLOAD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** One stream of frames in a schedule. */
typedef struct hx_can_stream {
    uint8_t dlc;      /**< data bytes, 0..8 */
    bool extended;    /**< 29-bit identifier */
    uint32_t count;   /**< frames of this kind per period (e.g. 6, one per drive) */
    float rate_hz;    /**< periods per second, > 0 and finite */
} hx_can_stream;

/**
 * @brief Worst-case bits on the wire for one classic data frame, stuff bits
 *        and the 3-bit intermission included.
 * @return 55 + 10 dlc (11-bit id) or 80 + 10 dlc (29-bit id); 0 if dlc > 8
 */
uint32_t hx_can_frame_worst_bits(uint8_t dlc, bool extended);

/**
 * @brief Worst-case bus load of a schedule.
 * @param streams n streams; n may be 0 (load 0)
 * @param bitrate_bps e.g. 1000000
 * @param bits_per_s receives the worst-case bits per second; may be NULL
 * @param load receives bits_per_s / bitrate_bps (1.0 = saturated)
 * @retval HX_OK computed
 * @retval HX_EINVAL NULL pointer (streams may be NULL only when n is 0),
 *         bitrate 0, a dlc above 8 or a rate ≤ 0
 * @retval HX_ENONFINITE a rate is NaN or infinite, or the bits per second
 *         overflow a float; nothing is written
 */
int hx_can_bus_load(const hx_can_stream *streams, size_t n, uint32_t bitrate_bps,
                    float *bits_per_s, float *load);

#ifdef __cplusplus
}
#endif
#endif
