/**
 * @file co_common.h
 * @brief Definitions shared by the CANopen (CiA 301) objects: node-ID range,
 *        function codes of the predefined connection set, COB-ID object bits,
 *        frame checks and little-endian packing.
 *
 * CANopen puts every multi-byte value on the bus least significant byte
 * first, whatever the host's byte order, so the pack/unpack helpers below
 * are the only way lib/ moves integers in and out of frame data.
 */
#ifndef HEXAVIS_CO_COMMON_H
#define HEXAVIS_CO_COMMON_H

#include "hexavis/can_frame.h"

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HX_CO_NODE_ID_MIN 1u   /**< lowest node-ID a device may have */
#define HX_CO_NODE_ID_MAX 127u /**< highest node-ID a device may have */

/**
 * Function codes of the CiA 301 predefined connection set: the COB-ID of a
 * node's object is the function code plus its node-ID (NMT and SYNC have no
 * node-ID).  PDO names are those of the device: TPDO1 (0x180 + id) is sent
 * by the drive and received by the master.
 */
enum hx_co_function {
    HX_CO_FC_NMT = 0x000u,       /**< NMT module control, from the master */
    HX_CO_FC_SYNC = 0x080u,      /**< SYNC (node-ID 0) */
    HX_CO_FC_EMCY = 0x080u,      /**< EMCY, 0x080 + node-ID (1..127) */
    HX_CO_FC_TIME = 0x100u,      /**< TIME stamp */
    HX_CO_FC_TPDO1 = 0x180u,
    HX_CO_FC_RPDO1 = 0x200u,
    HX_CO_FC_TPDO2 = 0x280u,
    HX_CO_FC_RPDO2 = 0x300u,
    HX_CO_FC_TPDO3 = 0x380u,
    HX_CO_FC_RPDO3 = 0x400u,
    HX_CO_FC_TPDO4 = 0x480u,
    HX_CO_FC_RPDO4 = 0x500u,
    HX_CO_FC_SDO_S2C = 0x580u,   /**< SDO server to client (the drive's replies) */
    HX_CO_FC_SDO_C2S = 0x600u,   /**< SDO client to server (the master's requests) */
    HX_CO_FC_HEARTBEAT = 0x700u  /**< heartbeat, boot-up and node guarding */
};

/** Bits of a 32-bit COB-ID entry (0x1005, 0x1014, 0x1200.., 0x1400.., 0x1800..). */
#define HX_CO_COBID_INVALID (1ul << 31) /**< PDO/EMCY/SDO: the entry is not used */
#define HX_CO_COBID_BIT30 (1ul << 30)   /**< SYNC: generate; PDO: no RTR allowed */
#define HX_CO_COBID_FRAME (1ul << 29)   /**< 29-bit CAN identifier */
#define HX_CO_COBID_ID_MASK 0x1FFFFFFFul

/** @return true when node_id is a device node-ID (1..127). */
static inline bool hx_co_node_id_valid(unsigned node_id)
{
    return node_id >= HX_CO_NODE_ID_MIN && node_id <= HX_CO_NODE_ID_MAX;
}

/**
 * @return true for an 11-bit CAN-ID that CiA 301 §7.3.5 restricts: no
 *         configurable SYNC, TIME, EMCY, PDO or SDO COB-ID may use it
 *         (0x000, 0x001-0x07F, 0x101-0x180, 0x581-0x5FF, 0x601-0x67F,
 *         0x6E0-0x6FF, 0x701-0x7FF).
 */
static inline bool hx_co_id_restricted(uint32_t id)
{
    return id <= 0x07Fu || (id >= 0x101u && id <= 0x180u) || (id >= 0x581u && id <= 0x5FFu) ||
           (id >= 0x601u && id <= 0x67Fu) || (id >= 0x6E0u && id <= 0x6FFu) || id >= 0x701u;
}

/**
 * @return true when a COB-ID entry of a PDO or the EMCY may go from old to
 *         v (CiA 301 §7.3.5, §7.5.2): a restricted CAN-ID is never made
 *         valid, and the CAN-ID changes only while the object does not
 *         exist (bit 31 set before or after).  Reserved bits, which differ
 *         by entry, are the caller's to check.
 */
static inline bool hx_co_cob_id_change_ok(uint32_t old, uint32_t v)
{
    const bool valid = (v & HX_CO_COBID_INVALID) == 0;
    const bool was_valid = (old & HX_CO_COBID_INVALID) == 0;
    const uint32_t id = v & HX_CAN_SFF_MASK;
    return !(valid && hx_co_id_restricted(id)) &&
           !(valid && was_valid && id != (old & HX_CAN_SFF_MASK));
}

/** @return the COB-ID fc + node_id (no range check). */
static inline uint32_t hx_co_cob_id(uint32_t fc, uint8_t node_id)
{
    return fc + node_id;
}

/**
 * @return true when f is an 11-bit data frame (no RTR, no error flag): the
 *         only kind of frame the CANopen objects here accept.
 */
static inline bool hx_co_frame_is_sff_data(const hx_can_frame *f)
{
    return (f->flags & (HX_CAN_FLAG_EFF | HX_CAN_FLAG_RTR | HX_CAN_FLAG_ERR)) == 0u &&
           f->id <= HX_CAN_SFF_MASK && f->dlc <= HX_CAN_MAX_DLC;
}

/** Clear f and give it an 11-bit identifier and a DLC (data all zero). */
static inline void hx_co_frame_init(hx_can_frame *f, uint32_t id, uint8_t dlc)
{
    memset(f, 0, sizeof *f);
    f->id = id;
    f->dlc = dlc;
}

/* Little-endian (CANopen byte order) packing. */
static inline void hx_co_put_u8(uint8_t *p, uint8_t v) { p[0] = v; }
static inline void hx_co_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void hx_co_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}
static inline void hx_co_put_i8(uint8_t *p, int8_t v) { p[0] = (uint8_t)v; }
static inline void hx_co_put_i16(uint8_t *p, int16_t v) { hx_co_put_u16(p, (uint16_t)v); }
static inline void hx_co_put_i32(uint8_t *p, int32_t v) { hx_co_put_u32(p, (uint32_t)v); }

static inline uint8_t hx_co_get_u8(const uint8_t *p) { return p[0]; }
static inline uint16_t hx_co_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((unsigned)p[1] << 8));
}
static inline uint32_t hx_co_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}
/* Two's complement decoded arithmetically: converting an out-of-range
 * unsigned value to a signed type is implementation-defined in C99. */
static inline int8_t hx_co_get_i8(const uint8_t *p)
{
    return (int8_t)((int)p[0] - ((p[0] & 0x80u) ? 0x100 : 0));
}
static inline int16_t hx_co_get_i16(const uint8_t *p)
{
    uint16_t u = hx_co_get_u16(p);
    return (int16_t)((int32_t)u - ((u & 0x8000u) ? 0x10000L : 0L));
}
static inline int32_t hx_co_get_i32(const uint8_t *p)
{
    uint32_t u = hx_co_get_u32(p);
    return u <= 0x7FFFFFFFul ? (int32_t)u : -(int32_t)(~u) - 1;
}

#ifdef __cplusplus
}
#endif
#endif
