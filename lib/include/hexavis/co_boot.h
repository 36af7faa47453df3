/**
 * @file co_boot.h
 * @brief The boot sequence of one CiA 402 drive, run by the master on top
 *        of the drive's SDO client and NMT frames:
 *
 *   1. NMT reset communication (0x82) to the node
 *   2. wait for its boot-up message (bootup_timeout_ms)
 *   3. read 0x1000 device type: the low 16 bits must be 0x0192 (CiA 402)
 *   4. read 0x1018:01..04 identity (vendor, product, revision, serial);
 *      sub-indices 2..4 are optional in CiA 301, so a drive that lacks them
 *      reads as 0 unless an expected product code was configured
 *   5. configure each PDO of the layout (co_pdo, CiA 301 order)
 *   6. write 0x1017 heartbeat producer time
 *   7. write 0x6060 mode of operation, then read 0x6061 until it shows the
 *      mode (mode_timeout_ms)
 *   8. NMT start (0x01) to the node
 *
 * One object per drive; six drives boot in parallel, each with its own SDO
 * client.  The caller feeds the drive's SDO responses to
 * hx_sdo_client_rx() and its boot-up/heartbeat frames to hx_boot_rx() (both
 * only store), then calls hx_boot_process(), which hands out at most one
 * frame per call.  A failure names the drive, the step and the cause.
 *
 * After success, pass hx_boot_mode_display() to hx_402_mode_display() so
 * the CiA 402 object may enable operation.
 */
#ifndef HEXAVIS_CO_BOOT_H
#define HEXAVIS_CO_BOOT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hexavis/can_frame.h"
#include "hexavis/co_402.h"
#include "hexavis/co_pdo.h"
#include "hexavis/co_sdo.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HX_BOOT_MAX_PDOS 8u
/** Device profile number of CiA 402 in the low 16 bits of 0x1000. */
#define HX_BOOT_PROFILE_402 0x0192u

/* Positions in the default layout (hx_boot_default_config). */
#define HX_BOOT_PDO_RPDO1 0u /**< controlword u16 + target torque i16 */
#define HX_BOOT_PDO_RPDO2 1u /**< target position i32 (sent in CSP only) */
#define HX_BOOT_PDO_TPDO1 2u /**< statusword u16 + actual position i32 + actual torque i16 */

typedef enum hx_boot_step {
    HX_BOOT_IDLE = 0,
    HX_BOOT_RESET_COMM,
    HX_BOOT_WAIT_BOOTUP,
    HX_BOOT_DEVICE_TYPE,
    HX_BOOT_VENDOR_ID,
    HX_BOOT_PRODUCT_CODE,
    HX_BOOT_REVISION,
    HX_BOOT_SERIAL,
    HX_BOOT_MAP_PDO,
    HX_BOOT_HEARTBEAT,
    HX_BOOT_MODE_WRITE,
    HX_BOOT_MODE_CONFIRM,
    HX_BOOT_START,
    HX_BOOT_DONE
} hx_boot_step;

typedef enum hx_boot_cause {
    HX_BOOT_CAUSE_NONE = 0,
    HX_BOOT_CAUSE_NO_BOOTUP,      /**< no boot-up message within bootup_timeout_ms */
    HX_BOOT_CAUSE_SDO_TIMEOUT,    /**< the drive did not answer an SDO request */
    HX_BOOT_CAUSE_SDO_ABORT,      /**< the transfer was aborted (abort_code, origin) */
    HX_BOOT_CAUSE_SDO_OTHER,      /**< another SDO client failure (status) */
    HX_BOOT_CAUSE_NOT_402,        /**< 0x1000 low 16 bits are not 0x0192 (value) */
    HX_BOOT_CAUSE_WRONG_IDENTITY, /**< vendor or product differs from the expected (value) */
    HX_BOOT_CAUSE_MODE_MISMATCH   /**< 0x6061 did not show the mode in time (value) */
} hx_boot_cause;

typedef struct hx_boot_config {
    uint8_t node_id;            /**< 1..127; no default */
    uint32_t bootup_timeout_ms; /**< reset communication to boot-up; default 2000 */
    uint16_t heartbeat_ms;      /**< 0x1017 producer time, ms; 0 = off; default 100 */
    hx_402_mode mode;           /**< 0x6060 to write; default CST */
    uint32_t mode_timeout_ms;   /**< 0x6060 written to 0x6061 matching; default 500 */
    uint32_t vendor_id;         /**< expected 0x1018:01; 0 = any; default 0 */
    uint32_t product_code;      /**< expected 0x1018:02; 0 = any; default 0 */
    size_t n_pdos;              /**< PDOs to configure, 0..HX_BOOT_MAX_PDOS */
    hx_pdo_param pdos[HX_BOOT_MAX_PDOS]; /**< default: the hybrid layout, see hx_boot_default_config */
} hx_boot_config;

typedef struct hx_boot_identity {
    uint32_t device_type;  /**< 0x1000 */
    uint32_t vendor_id;    /**< 0x1018:01 */
    uint32_t product_code; /**< 0x1018:02, 0 if the drive lacks it */
    uint32_t revision;     /**< 0x1018:03, 0 if the drive lacks it */
    uint32_t serial;       /**< 0x1018:04, 0 if the drive lacks it */
} hx_boot_identity;

/** Where the sequence is, or where and why it failed. */
typedef struct hx_boot_result {
    int status;                  /**< HX_EBUSY running, HX_OK done, or the failure */
    uint8_t node_id;             /**< the drive */
    hx_boot_step step;           /**< the step running or failed */
    hx_boot_cause cause;
    uint16_t index;              /**< the object of the failed access */
    uint8_t sub;
    uint32_t abort_code;         /**< SDO_ABORT/SDO_TIMEOUT: the abort code */
    hx_sdo_abort_origin origin;  /**< who aborted */
    uint32_t value;              /**< NOT_402, WRONG_IDENTITY, MODE_MISMATCH: the value read */
    size_t pdo;                  /**< MAP_PDO: position in cfg.pdos */
    hx_pdo_config_result pdo_result; /**< MAP_PDO: the configuration step that failed */
} hx_boot_result;

/** Caller-owned; fields are private. */
typedef struct hx_boot {
    hx_boot_config cfg;
    hx_sdo_client *sdo;
    hx_pdo_configurator pc;
    hx_boot_identity id;
    hx_boot_result res;
    bool sdo_running;      /* the current step's transfer is in the client */
    bool bootup_seen;
    uint64_t step_ns;      /* when the timed wait (boot-up, mode) began */
    int8_t mode_display;
} hx_boot;

/**
 * @brief Defaults for a node, with the hybrid controller's PDO layout:
 *        RPDO1 (0x200+id) controlword + target torque, RPDO2 (0x300+id)
 *        target position, TPDO1 (0x180+id) statusword + actual position +
 *        actual torque, all transmission type 1; RPDO3/4 and TPDO2/3/4
 *        disabled so that no default mapping adds traffic.
 */
hx_boot_config hx_boot_default_config(uint8_t node_id);

/**
 * @retval HX_OK ready (idle)
 * @retval HX_EINVAL NULL, node_id not 1..127, n_pdos too large, a timeout of
 *         0, or mode neither CST nor CSP (the SDO client must be the drive's:
 *         node_id's COB-IDs; it is not checked)
 */
int hx_boot_init(hx_boot *b, const hx_boot_config *cfg, hx_sdo_client *sdo);

/**
 * @brief (Re)start the sequence from the reset.
 * @retval HX_OK started
 * @retval HX_EINVAL NULL or not initialised
 * @retval HX_EBUSY the SDO client has a transfer running
 */
int hx_boot_start(hx_boot *b);

/**
 * @brief Receive path: note this drive's boot-up message (only stores).
 *        Boot-ups before the reset went out are ignored.
 * @return true if the frame was this drive's boot-up
 */
bool hx_boot_rx(hx_boot *b, const hx_can_frame *f);

/**
 * @brief Advance the sequence; at most one frame out per call.
 * @param tx written when *tx_ready is set (also on failure: an SDO abort)
 * @retval HX_EBUSY running: call again
 * @retval HX_OK the drive is configured and started (repeated until restart)
 * @retval HX_ETIMEOUT no boot-up, no SDO response, or 0x6061 never matched
 * @retval HX_EPROTO an SDO abort, or a wrong device type or identity
 * @retval HX_ENOSPC a reply longer than the entry read (the client aborted
 *         it with 0x05040005; cause HX_BOOT_CAUSE_SDO_ABORT)
 * @retval HX_EINVAL NULL pointer or never started
 * The failure status repeats, without tx, until hx_boot_start.
 */
int hx_boot_process(hx_boot *b, uint64_t now_ns, hx_can_frame *tx, bool *tx_ready);

/** @brief Where the sequence is or how it ended. */
hx_boot_result hx_boot_result_get(const hx_boot *b);

/** @brief What the drive reported in 0x1000/0x1018 (valid once read). */
hx_boot_identity hx_boot_identity_get(const hx_boot *b);

/** @brief The 0x6061 value read back (0 before the confirm step). */
int8_t hx_boot_mode_display(const hx_boot *b);

/** @return a static English name of a step. */
const char *hx_boot_step_str(hx_boot_step step);

/**
 * @return a static English text for a failure's cause: the CiA 301 abort
 *         text for SDO aborts, else a fixed sentence
 */
const char *hx_boot_cause_str(const hx_boot_result *r);

#ifdef __cplusplus
}
#endif
#endif
