/**
 * @file co_pdo.h
 * @brief CANopen process data objects (CiA 301 §7.2.2) on the master side:
 *        mapping descriptions, pack/unpack of the 8 data bytes, the receive
 *        monitor for a drive's TPDO (length check and per-SYNC deadline), and
 *        the list of SDO downloads that configures a PDO in a drive.
 *
 * Naming: "RPDO"/"TPDO" in this header are the drive's names, because the
 * object dictionary indices (0x1400/0x1600 for RPDOs, 0x1800/0x1A00 for
 * TPDOs) belong to the drive.  The master sends the drive's RPDOs
 * (hx_pdo_frame_pack) and receives its TPDOs (hx_pdo_rx).
 *
 * Data are packed little-endian, entries back to back from bit 0 of byte 0,
 * in mapping order.  Only byte-aligned 8/16/32-bit entries are supported,
 * which covers every CiA 402 process value this project maps.
 */
#ifndef HEXAVIS_CO_PDO_H
#define HEXAVIS_CO_PDO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hexavis/can_frame.h"
#include "hexavis/co_sdo.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HX_PDO_MAX_ENTRIES 8u
/** Transmission type 1: synchronous, on every SYNC. */
#define HX_PDO_TRANS_SYNC_EVERY 1u
/** Most SDO downloads one PDO's configuration can need (see hx_pdo_config_steps). */
#define HX_PDO_MAX_STEPS (5u + HX_PDO_MAX_ENTRIES)

/** One mapped object: the 32-bit mapping entry is index<<16 | sub<<8 | bits. */
typedef struct hx_pdo_entry {
    uint16_t index;
    uint8_t sub;
    uint8_t bits;    /**< 8, 16 or 32 */
    bool is_signed;  /**< host-side only: how hx_pdo_unpack extends the value */
} hx_pdo_entry;

typedef struct hx_pdo_map {
    uint8_t count; /**< entries used, 0..HX_PDO_MAX_ENTRIES */
    hx_pdo_entry entry[HX_PDO_MAX_ENTRIES];
} hx_pdo_map;

/**
 * @brief Check a mapping: count ≤ 8, every length 8/16/32, total ≤ 64 bits.
 * @retval HX_OK the mapping is usable
 * @retval HX_EINVAL NULL, or a rule above is broken
 */
int hx_pdo_map_check(const hx_pdo_map *map);

/** @brief Data bytes a (checked) mapping fills: the DLC of its frame. */
uint8_t hx_pdo_map_bytes(const hx_pdo_map *map);

/** @brief The 32-bit value written to 0x16xx/0x1Axx:n for an entry. */
uint32_t hx_pdo_entry_word(const hx_pdo_entry *entry);

/**
 * @brief Pack one value per entry into data bytes.
 * @param values map->count values; each must fit its entry (e.g. a signed
 *        16-bit entry takes -32768..32767, an unsigned one 0..65535)
 * @param data receives hx_pdo_map_bytes(map) bytes; the rest are left alone
 * @param dlc receives hx_pdo_map_bytes(map); may be NULL
 * @retval HX_OK packed
 * @retval HX_EINVAL NULL pointer, bad mapping, or a value out of its entry's range
 */
int hx_pdo_pack(const hx_pdo_map *map, const int64_t *values, uint8_t data[HX_CAN_MAX_DLC],
                uint8_t *dlc);

/**
 * @brief Unpack data bytes into one value per entry (sign-extended for
 *        signed entries, zero-extended otherwise).
 * @param dlc the number of bytes received; must equal hx_pdo_map_bytes(map)
 * @retval HX_OK unpacked
 * @retval HX_EINVAL NULL pointer or bad mapping
 * @retval HX_EPROTO dlc differs from the mapped length (nothing written)
 */
int hx_pdo_unpack(const hx_pdo_map *map, const uint8_t *data, uint8_t dlc, int64_t *values);

/**
 * @brief Build the frame of a PDO the master sends (a drive's RPDO).
 * @retval HX_OK frame built (11-bit id, no flags, timestamp 0)
 * @retval HX_EINVAL as hx_pdo_pack, or cob_id not an 11-bit identifier
 */
int hx_pdo_frame_pack(uint32_t cob_id, const hx_pdo_map *map, const int64_t *values,
                      hx_can_frame *frame);

/* ---- receive monitor for a drive's TPDO ------------------------------- */

typedef struct hx_pdo_rx_config {
    uint32_t cob_id;      /**< 11-bit identifier, e.g. 0x180 + node id; no default */
    hx_pdo_map map;       /**< no default (count 0) */
    uint32_t deadline_us; /**< the PDO must arrive within this time after each
                               SYNC; 0 disables monitoring. Default 1500
                               (3/4 of the 2 ms cycle at 500 Hz). */
} hx_pdo_rx_config;

/** Event bits of hx_pdo_rx_report.events. */
enum hx_pdo_rx_event {
    HX_PDO_RX_NEW_DATA = 1u << 0,   /**< values[] hold a new frame's data */
    HX_PDO_RX_LATE = 1u << 1,       /**< that frame came after its deadline (late_ns) */
    HX_PDO_RX_MISSED = 1u << 2,     /**< a deadline passed with no frame (late_ns) */
    HX_PDO_RX_BAD_LENGTH = 1u << 3  /**< a frame with the wrong DLC was dropped (dlc) */
};

typedef struct hx_pdo_rx_report {
    uint32_t cob_id;  /**< which PDO */
    uint32_t events;  /**< hx_pdo_rx_event bits raised by this call */
    uint64_t late_ns; /**< MISSED: now_ns - deadline; LATE: arrival - deadline */
    uint8_t dlc;      /**< BAD_LENGTH: the DLC received */
} hx_pdo_rx_report;

/** Caller-owned; fields are private to co_pdo.c except values[] and the counters. */
typedef struct hx_pdo_rx {
    hx_pdo_rx_config cfg;
    int64_t values[HX_PDO_MAX_ENTRIES]; /**< last good frame, one value per entry */
    uint32_t missed_count;              /**< deadlines missed since init */
    uint32_t bad_length_count;          /**< frames dropped for their DLC since init */
    uint8_t frame_data[HX_CAN_MAX_DLC];
    uint8_t frame_dlc;
    bool frame_pending;
    uint32_t frame_window; /**< the SYNC window the stored frame arrived in */
    uint64_t frame_ns;
    uint32_t window;       /**< SYNC windows opened since init */
    bool armed, met, miss_reported, carry_miss;
    uint64_t due_ns, carry_late_ns;
    bool settles_closed;     /* the stored frame is the closed window's answer */
    uint64_t closed_due_ns;  /* that window's deadline */
} hx_pdo_rx;

/** @brief Defaults: deadline 1500 µs; cob_id 0 and an empty map to be filled. */
hx_pdo_rx_config hx_pdo_rx_default_config(void);

/**
 * @retval HX_OK ready
 * @retval HX_EINVAL NULL, bad mapping or cob_id not an 11-bit identifier
 */
int hx_pdo_rx_init(hx_pdo_rx *rx, const hx_pdo_rx_config *cfg);

/**
 * @brief Receive path: store a frame if it is this PDO (only stores).
 * @return true if the frame carried this PDO's identifier and was stored
 */
bool hx_pdo_rx_receive(hx_pdo_rx *rx, const hx_can_frame *frame);

/**
 * @brief The master sent a SYNC at sync_ns: open a new deadline window
 *        ending deadline_us later.  A window still open and unreported is
 *        closed as missed and reported by the next process call.
 */
void hx_pdo_rx_sync(hx_pdo_rx *rx, uint64_t sync_ns);

/**
 * @brief Handle the stored frame and the deadline.  Call once per cycle,
 *        after the deadline and before the next hx_pdo_rx_sync.
 * @param report filled on every call (events 0 when nothing happened)
 * @retval HX_OK nothing wrong (new data may have arrived)
 * @retval HX_EPROTO a frame with the wrong DLC was dropped
 * @retval HX_ETIMEOUT a deadline was missed (and no DLC error in this call)
 * @retval HX_EINVAL NULL pointer
 */
int hx_pdo_rx_process(hx_pdo_rx *rx, uint64_t now_ns, hx_pdo_rx_report *report);

/* ---- configuration over SDO (CiA 301 §7.5.2.35-38) -------------------- */

typedef enum hx_pdo_dir {
    HX_PDO_RPDO = 0, /**< drive receives: 0x1400+n-1 / 0x1600+n-1 */
    HX_PDO_TPDO = 1  /**< drive transmits: 0x1800+n-1 / 0x1A00+n-1 */
} hx_pdo_dir;

/** What one PDO of a drive should look like. */
typedef struct hx_pdo_param {
    hx_pdo_dir dir;
    uint16_t num;              /**< PDO number, 1..512 */
    uint32_t cob_id;           /**< 11-bit identifier (bits 29/30 may be set as the drive wants; bit 31 is ignored) */
    uint8_t transmission_type; /**< e.g. HX_PDO_TRANS_SYNC_EVERY */
    bool enabled;              /**< false: only disable the PDO */
    hx_pdo_map map;
} hx_pdo_param;

/** What a configuration step does, in the order they run. */
typedef enum hx_pdo_step_kind {
    HX_PDO_STEP_DISABLE = 0,    /**< COB-ID with bit 31 set */
    HX_PDO_STEP_TRANS_TYPE,     /**< transmission type (sub 2) */
    HX_PDO_STEP_MAP_CLEAR,      /**< mapping sub0 = 0 */
    HX_PDO_STEP_MAP_ENTRY,      /**< mapping sub n = index<<16 | sub<<8 | bits */
    HX_PDO_STEP_MAP_COUNT,      /**< mapping sub0 = number of entries */
    HX_PDO_STEP_ENABLE          /**< COB-ID with bit 31 clear */
} hx_pdo_step_kind;

/** @return a static English name of a step kind, e.g. "disable (COB-ID bit 31 set)". */
const char *hx_pdo_step_kind_str(hx_pdo_step_kind kind);

/** One expedited SDO download. */
typedef struct hx_pdo_step {
    hx_pdo_step_kind kind;
    uint16_t index;
    uint8_t sub;
    uint8_t size;   /**< bytes: 1 or 4 */
    uint32_t value;
} hx_pdo_step;

/**
 * @brief The downloads that configure a PDO, in the order CiA 301 requires:
 *        COB-ID with bit 31 set (disable), transmission type, mapping
 *        sub0 = 0, each mapping entry, sub0 = count, COB-ID with bit 31
 *        clear (enable).  A disabled PDO gives only the first step.
 * @param steps room for at least HX_PDO_MAX_STEPS
 * @param n receives the number of steps
 * @retval HX_OK listed
 * @retval HX_EINVAL NULL, num out of 1..512, bad mapping or an empty mapping
 *         on an enabled PDO
 * @retval HX_ENOSPC cap is smaller than the step count
 */
int hx_pdo_config_steps(const hx_pdo_param *pdo, hx_pdo_step *steps, size_t cap, size_t *n);

/* ---- running the steps through an SDO client --------------------------- */

/** The outcome of a configuration run. */
typedef struct hx_pdo_config_result {
    int status;        /**< HX_OK, HX_EBUSY while running, or the SDO failure */
    size_t step;       /**< the step that failed (0-based), or steps done */
    hx_pdo_step what;  /**< that step */
    uint32_t abort_code;          /**< the SDO abort code, 0 if none */
    hx_sdo_abort_origin origin;   /**< who aborted */
} hx_pdo_config_result;

/** Caller-owned; fields are private. */
typedef struct hx_pdo_configurator {
    hx_sdo_client *sdo;
    hx_pdo_step steps[HX_PDO_MAX_STEPS];
    size_t n, next;
    bool running;      /* a download of steps[next] is in the client */
    hx_pdo_config_result res;
} hx_pdo_configurator;

/**
 * @brief Start configuring one PDO through an idle SDO client (the drive's).
 *        The caller keeps feeding the drive's SDO replies to
 *        hx_sdo_client_rx() and calls hx_pdo_configurator_process().
 * @retval HX_OK started
 * @retval HX_EINVAL NULL, or pdo rejected by hx_pdo_config_steps
 * @retval HX_EBUSY the SDO client has a transfer running
 */
int hx_pdo_configurator_start(hx_pdo_configurator *pc, hx_sdo_client *sdo,
                              const hx_pdo_param *pdo);

/**
 * @brief Advance: at most one frame out per call (*tx_ready set when tx
 *        must be sent).
 * @retval HX_EBUSY running: call again
 * @retval HX_OK every step confirmed (returned again until the next start)
 * @retval HX_ETIMEOUT a step got no SDO response (result names it; the
 *         client's abort is in tx)
 * @retval HX_EPROTO a step was aborted (result: step, abort code, origin)
 * @retval HX_EINVAL NULL pointer, or never started
 */
int hx_pdo_configurator_process(hx_pdo_configurator *pc, uint64_t now_ns, hx_can_frame *tx,
                                bool *tx_ready);

/** @brief The outcome so far (status HX_EBUSY while running). */
hx_pdo_config_result hx_pdo_configurator_result(const hx_pdo_configurator *pc);

#ifdef __cplusplus
}
#endif
#endif
