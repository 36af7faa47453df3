#include "hexavis/co_busload.h"

#include <math.h>

#include "hexavis/can_frame.h"
#include "hexavis/status.h"

uint32_t hx_can_frame_worst_bits(uint8_t dlc, bool extended)
{
    /* Fields from SOF to the CRC's end (stuffed), then CRC delimiter, ACK
     * slot and delimiter, EOF and intermission (13 bits, never stuffed). */
    uint32_t stuffed, fixed = 1u + 2u + 7u + 3u;
    if (dlc > HX_CAN_MAX_DLC)
        return 0;
    /* SOF, id, RTR, IDE, r0, DLC, data, CRC; extended adds SRR, IDE, 18 id bits, r1. */
    stuffed = 1u + 11u + 1u + 1u + 1u + 4u + 8u * dlc + 15u;
    if (extended)
        stuffed += 20u;
    /* After the first bit, one stuff bit per four equal bits at most. */
    return stuffed + fixed + (stuffed - 1u) / 4u;
}

int hx_can_bus_load(const hx_can_stream *streams, size_t n, uint32_t bitrate_bps,
                    float *bits_per_s, float *load)
{
    float total = 0.0f;
    if (load == NULL || bitrate_bps == 0 || (streams == NULL && n > 0))
        return HX_EINVAL;
    for (size_t i = 0; i < n; i++) {
        const hx_can_stream *s = &streams[i];
        if (!isfinite(s->rate_hz))
            return HX_ENONFINITE;
        if (s->dlc > HX_CAN_MAX_DLC || !(s->rate_hz > 0.0f))
            return HX_EINVAL;
        total += (float)hx_can_frame_worst_bits(s->dlc, s->extended) * (float)s->count * s->rate_hz;
    }
    if (!isfinite(total))
        return HX_ENONFINITE;
    if (bits_per_s != NULL)
        *bits_per_s = total;
    *load = total / (float)bitrate_bps;
    return HX_OK;
}
