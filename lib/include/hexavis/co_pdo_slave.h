/**
 * @file co_pdo_slave.h
 * @brief The device side of CANopen PDOs (CiA 301 §7.2.2, §7.5.2.35-38):
 *        four RPDOs and four TPDOs, their communication (0x1400.., 0x1800..)
 *        and mapping (0x1600.., 0x1A00..) parameters as dictionary entries
 *        whose write hooks enforce the CiA 301 configuration rules, and the
 *        SYNC-driven exchange.
 *
 * Configuration rules (abort codes as CANopenNode's CO_PDO.c uses them):
 * - COB-ID (sub 1): bits 11..29 must be 0 (11-bit identifiers only), and a
 *   restricted identifier (CiA 301 §7.3.5) cannot be made valid: 0x06090030.
 *   While the PDO is valid (bit 31 clear) its identifier cannot change:
 *   0x06090030; set bit 31 first.  A PDO whose mapping has no entries
 *   (sub0 = 0) cannot be made valid: 0x06090030.
 * - Transmission type (sub 2) may change at any time: 0..240 (synchronous),
 *   254, 255 (event driven); RTR-only types 252/253 and the reserved
 *   241..251 give 0x06090030.
 * - Inhibit time (TPDO sub 3) and SYNC start value (TPDO sub 6) cannot
 *   change while the PDO is valid: 0x06090030.  Event timer (sub 5) can.
 * - Mapping (sub 0..8): no write while the PDO is valid, and no entry write
 *   while sub0 is not 0: 0x06010000 (unsupported access).  An entry must
 *   name an existing object (0x06020000 / 0x06090011) that is PDO-mappable
 *   in the PDO's direction (RPDO: writable, TPDO: readable), of an 8/16/32
 *   bit integer type, with the length equal to the object's: else
 *   0x06040041.  0 clears an entry.  Writing sub0 = n checks entries 1..n
 *   again: an empty or unusable one gives 0x06040041, more than 8 entries
 *   or more than 64 bits give 0x06040042.
 *
 * Exchange, in NMT operational only, on valid PDOs:
 * - RPDO, synchronous type (0..240): a frame received is stored; the SYNC
 *   that follows it makes it due, and the process_rx() after that SYNC
 *   writes it to the mapped objects (CiA 301: "received data is applied at
 *   the next SYNC").  Event-driven (254/255): written by the next
 *   process_rx().  A frame shorter than the mapping is dropped (event
 *   RPDO_SHORT, EMCY 0x8210 in CiA 301); a longer one is applied from its
 *   first bytes (event RPDO_LONG, 0x8220).  With an event timer (sub 5,
 *   ms) set, no frame for that long after the last one raises RPDO_TIMEOUT
 *   once (0x8250); monitoring starts at the first frame.
 * - TPDO type 1..240: sent on every n-th SYNC, counted from the first SYNC
 *   in operational (or from the SYNC whose counter equals the SYNC start
 *   value, when both are non-zero), with the mapped objects' values packed
 *   at that process_tx().  Type 0: on a SYNC when a value changed since the
 *   last transmission.  254/255: when a value changed (no faster than the
 *   inhibit time, 100 µs units) or when the event timer (ms) expires.
 */
#ifndef HEXAVIS_CO_PDO_SLAVE_H
#define HEXAVIS_CO_PDO_SLAVE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hexavis/can_frame.h"
#include "hexavis/co_od.h"
#include "hexavis/co_pdo.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HX_PDO_SLAVE_N 4u           /**< RPDOs, and TPDOs, per device */
/** Dictionary entries hx_pdo_slave_od_entries() fills:
 *  RPDO comm 4 x 4 (sub 0, 1, 2, 5), RPDO map 4 x 9, TPDO comm 4 x 6
 *  (sub 0, 1, 2, 3, 5, 6), TPDO map 4 x 9. */
#define HX_PDO_SLAVE_OD_ENTRIES 112u

/** Event bits of hx_pdo_slave_process_rx. */
enum hx_pdo_slave_event {
    HX_PDO_SLAVE_EV_RPDO_SHORT = 1u << 0,  /**< an RPDO shorter than its mapping was dropped */
    HX_PDO_SLAVE_EV_RPDO_LONG = 1u << 1,   /**< an RPDO longer than its mapping was applied */
    HX_PDO_SLAVE_EV_RPDO_TIMEOUT = 1u << 2, /**< an RPDO event timer expired */
    HX_PDO_SLAVE_EV_RPDO_OK = 1u << 3       /**< an RPDO of its mapped length arrived */
};

/** One PDO: its dictionary variables (public, the entries point here) and
 *  its private run-time state. */
typedef struct hx_pdo_slave_pdo {
    uint8_t comm_sub0;      /**< highest sub-index of the comm. parameter (5 or 6) */
    uint32_t cob_id;        /**< sub 1 */
    uint8_t trans_type;     /**< sub 2 */
    uint16_t inhibit_100us; /**< sub 3 (TPDO) */
    uint16_t event_ms;      /**< sub 5 */
    uint8_t sync_start;     /**< sub 6 (TPDO) */
    uint8_t map_count;      /**< mapping sub 0 */
    uint32_t map[HX_PDO_MAX_ENTRIES]; /**< mapping sub 1..8 */
    /* private */
    hx_pdo_map desc;        /* the active mapping, resolved when sub0 was set */
    const hx_od_entry *ent[HX_PDO_MAX_ENTRIES];
    uint8_t sync_count;     /* TPDO: SYNCs counted towards the next send */
    bool started;           /* TPDO: the first SYNC (or start value) was seen */
    bool sent_once;
    uint8_t last_data[HX_CAN_MAX_DLC];
    uint64_t last_ns;       /* TPDO: last send; RPDO: last frame */
    bool rx_new;            /* RPDO: a frame waits for its SYNC (or process) */
    uint8_t rx_data[HX_CAN_MAX_DLC];
    uint8_t rx_dlc;
    bool due;               /* RPDO: a SYNC came after rx_new: apply it */
    uint8_t due_data[HX_CAN_MAX_DLC];
    uint8_t due_dlc;
    bool rx_seen;           /* RPDO: a frame arrived since the last process */
    bool monitoring, timed_out;
} hx_pdo_slave_pdo;

/** Defaults restored by hx_pdo_slave_reset() (NMT reset communication). */
typedef struct hx_pdo_slave_config {
    uint8_t node_id;                  /**< 1..127 */
    hx_pdo_param rpdo[HX_PDO_SLAVE_N]; /**< RPDO1..4 (num 1..4, dir RPDO) */
    hx_pdo_param tpdo[HX_PDO_SLAVE_N]; /**< TPDO1..4 */
} hx_pdo_slave_config;

/** Caller-owned; see hx_pdo_slave_pdo for what is public. */
typedef struct hx_pdo_slave {
    hx_pdo_slave_config cfg;
    const hx_od *od;
    hx_pdo_slave_pdo rpdo[HX_PDO_SLAVE_N];
    hx_pdo_slave_pdo tpdo[HX_PDO_SLAVE_N];
    bool sync_pending;      /* a SYNC arrived since process_tx */
    bool sync_has_counter;
    uint8_t sync_counter;
    uint32_t rx_short, rx_long, rx_timeouts; /* counters since init */
    uint32_t pending_events;
} hx_pdo_slave;

/**
 * @brief The hexavis drive's layout (sim/hexavis-drive.eds, co_boot's
 *        hybrid layout): RPDO1 0x200+id 0x6040+0x6071, RPDO2 0x300+id
 *        0x607A, TPDO1 0x180+id 0x6041+0x6064+0x6077, all type 1; RPDO3/4
 *        and TPDO2..4 invalid, type 255, no mapping.
 */
hx_pdo_slave_config hx_pdo_slave_default_config(uint8_t node_id);

/**
 * @brief Set the variables to cfg (no mapping is resolved yet: call
 *        hx_pdo_slave_reset() once the dictionary exists).
 * @retval HX_OK     ready
 * @retval HX_EINVAL NULL, node_id not 1..127, a PDO's num/dir not its slot,
 *                   a mapping rejected by hx_pdo_map_check, or an enabled
 *                   PDO with no mapping
 */
int hx_pdo_slave_init(hx_pdo_slave *p, const hx_pdo_slave_config *cfg);

/**
 * @brief Write the HX_PDO_SLAVE_OD_ENTRIES entries of the 0x1400..0x1A03
 *        objects, sorted, to out (their hooks point at p).
 * @return the number written; 0 when p or out is NULL or cap is too small
 */
size_t hx_pdo_slave_od_entries(hx_pdo_slave *p, hx_od_entry *out, size_t cap);

/**
 * @brief Restore the configured defaults and resolve their mappings against
 *        od (kept for later mapping writes).  Also NMT reset communication.
 * @retval HX_OK     done
 * @retval HX_EINVAL NULL, or a default mapping names an object od lacks or
 *                   cannot map (that PDO is left invalid)
 */
int hx_pdo_slave_reset(hx_pdo_slave *p, const hx_od *od);

/**
 * @brief Receive path: store an RPDO frame.
 * @return true when f carries a valid RPDO's identifier
 */
bool hx_pdo_slave_rx(hx_pdo_slave *p, const hx_can_frame *f);

/**
 * @brief Receive path: a SYNC arrived (counter as in its data byte when
 *        has_counter).
 */
void hx_pdo_slave_sync(hx_pdo_slave *p, bool has_counter, uint8_t counter);

/**
 * @brief Apply the RPDOs that are due and check the RPDO timeouts.  Call
 *        before the application reads its inputs.
 * @param operational the NMT state is operational (else stored frames are
 *        dropped, timeouts stop and no RPDO event is reported: PDOs do not
 *        exist outside Operational)
 * @param events receives hx_pdo_slave_event bits
 * @retval HX_OK done
 * @retval HX_EINVAL a pointer is NULL or no dictionary (reset not called)
 */
int hx_pdo_slave_process_rx(hx_pdo_slave *p, uint64_t now_ns, bool operational,
                            uint32_t *events);

/**
 * @brief Send the TPDOs that are due (after the application updated its
 *        outputs); consumes the SYNC.
 * @param tx room for cap frames; *n receives how many were written
 * @retval HX_OK done
 * @retval HX_EINVAL a pointer is NULL or no dictionary
 * @retval HX_ENOSPC cap is below HX_PDO_SLAVE_N (nothing written)
 */
int hx_pdo_slave_process_tx(hx_pdo_slave *p, uint64_t now_ns, bool operational,
                            hx_can_frame *tx, size_t cap, size_t *n);

/**
 * @brief The active mapping of a PDO, for a peer that packs or unpacks it
 *        (e.g. a test acting as the master).
 * @param dir HX_PDO_RPDO or HX_PDO_TPDO; num 1..4
 * @retval HX_OK     map written (count 0 when sub0 is 0)
 * @retval HX_EINVAL NULL or num out of range
 */
int hx_pdo_slave_map(const hx_pdo_slave *p, hx_pdo_dir dir, unsigned num, hx_pdo_map *map);

/** @return true when the PDO's COB-ID has bit 31 clear (false for bad args). */
bool hx_pdo_slave_valid(const hx_pdo_slave *p, hx_pdo_dir dir, unsigned num);

#ifdef __cplusplus
}
#endif
#endif
