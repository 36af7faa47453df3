/**
 * @file co_402.h
 * @brief The CiA 402 power state machine of one drive, run by the master
 *        over PDOs: statusword (0x6041) in, controlword (0x6040) and the
 *        targets (0x6071 torque, 0x607A position) out, one step per cycle.
 *
 * Each cycle the caller feeds the drive's TPDO values (hx_402_feedback),
 * then calls hx_402_process, which decodes the state, moves one legal
 * transition towards the requested state and hands back the controlword
 * and targets to pack into the drive's RPDOs.  A transition not seen in
 * the statusword within transition_timeout_ms is an error that names it.
 *
 * Safety rules the object enforces:
 * - Operation is enabled only once the mode of operation read back from
 *   0x6061 (hx_402_mode_display) equals the configured mode; until then the
 *   output asks for the mode to be written (mode_request) and holds
 *   Switched on; a drive found in Operation enabled without it (it enabled
 *   itself, or the read-back changed) is taken back to Switched on.  The
 *   SDO transfers are the caller's (co_boot does them at boot).
 * - Outside Operation enabled, and in the cycles that enable it, the targets
 *   are forced to the actual values: torque 0, position = 0x6064.  When the
 *   drive reports Operation enabled, the caller's targets restart from
 *   those values, so a stale setpoint never reaches the motor.
 * - A fault (statusword bit 3) raises HX_402_EV_FAULT and drops the request
 *   to Switch on disabled: the drive is never re-enabled without a new
 *   hx_402_request.  A request made while in Fault performs the fault reset
 *   (controlword bit 7 low for a cycle, then high for a cycle, then low).
 * - A state change the object did not command (external quick stop, STO,
 *   ...), at rest or while it waits for the mode, raises
 *   HX_402_EV_UNEXPECTED and lowers the request to the state the drive is
 *   in; it does not climb back on its own.
 * - A transition that times out is not retried; the object then holds the
 *   state the drive is in, except after a stop (transitions 5 to 12: quick
 *   stop, disable operation, shutdown, disable voltage): while the drive
 *   stays where it was, the stop's controlword goes on being sent.  Holding
 *   Operation enabled would mean sending enable operation (0x000F), which
 *   withdraws a quick stop the drive may only be slow to act on (a bus-off
 *   that keeps the RPDOs from it): a master must not re-enable a drive it
 *   asked to stop without a new request.
 */
#ifndef HEXAVIS_CO_402_H
#define HEXAVIS_CO_402_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Controlword commands (CiA 402 table "device control commands"). */
#define HX_402_CW_DISABLE_VOLTAGE 0x0000u /**< transitions 7, 9, 10, 12 */
#define HX_402_CW_QUICK_STOP 0x0002u      /**< transitions 7, 10, 11 */
#define HX_402_CW_SHUTDOWN 0x0006u        /**< transitions 2, 6, 8 */
#define HX_402_CW_SWITCH_ON 0x0007u       /**< transition 3; also disable operation (5) */
#define HX_402_CW_ENABLE_OPERATION 0x000Fu /**< transition 4 */
#define HX_402_CW_FAULT_RESET 0x0080u     /**< bit 7; its rising edge is transition 15 */

/* Statusword bits used here. */
#define HX_402_SW_FAULT 0x0008u
#define HX_402_SW_WARNING 0x0080u

/** Modes of operation (0x6060/0x6061). */
typedef enum hx_402_mode {
    HX_402_MODE_NONE = 0,
    HX_402_MODE_CSP = 8,  /**< cyclic synchronous position */
    HX_402_MODE_CST = 10  /**< cyclic synchronous torque */
} hx_402_mode;

typedef enum hx_402_state {
    HX_402_UNKNOWN = 0, /**< no statusword yet, or a bit pattern CiA 402 does not define */
    HX_402_NOT_READY_TO_SWITCH_ON,
    HX_402_SWITCH_ON_DISABLED,
    HX_402_READY_TO_SWITCH_ON,
    HX_402_SWITCHED_ON,
    HX_402_OPERATION_ENABLED,
    HX_402_QUICK_STOP_ACTIVE,
    HX_402_FAULT_REACTION_ACTIVE,
    HX_402_FAULT
} hx_402_state;

/** Transitions, numbered as in CiA 402 (the figure of the power state machine). */
typedef enum hx_402_transition {
    HX_402_TR_NONE = 0,
    HX_402_TR_1 = 1,   /**< Not ready to switch on -> Switch on disabled (automatic) */
    HX_402_TR_2 = 2,   /**< Switch on disabled -> Ready to switch on (shutdown) */
    HX_402_TR_3 = 3,   /**< Ready to switch on -> Switched on (switch on) */
    HX_402_TR_4 = 4,   /**< Switched on -> Operation enabled (enable operation) */
    HX_402_TR_5 = 5,   /**< Operation enabled -> Switched on (disable operation) */
    HX_402_TR_6 = 6,   /**< Switched on -> Ready to switch on (shutdown) */
    HX_402_TR_7 = 7,   /**< Ready to switch on -> Switch on disabled */
    HX_402_TR_8 = 8,   /**< Operation enabled -> Ready to switch on (shutdown) */
    HX_402_TR_9 = 9,   /**< Operation enabled -> Switch on disabled (disable voltage) */
    HX_402_TR_10 = 10, /**< Switched on -> Switch on disabled */
    HX_402_TR_11 = 11, /**< Operation enabled -> Quick stop active (quick stop) */
    HX_402_TR_12 = 12, /**< Quick stop active -> Switch on disabled (disable voltage) */
    HX_402_TR_14 = 14, /**< Fault reaction active -> Fault (automatic) */
    HX_402_TR_15 = 15, /**< Fault -> Switch on disabled (fault reset) */
    HX_402_TR_MODE = 100 /**< not CiA 402's: mode of operation confirmation before transition 4 */
} hx_402_transition;

/** Event bits of hx_402_output.events. */
enum hx_402_event {
    HX_402_EV_REACHED = 1u << 0,    /**< the requested state was reached in this call */
    HX_402_EV_FAULT = 1u << 1,      /**< the statusword fault bit rose */
    HX_402_EV_UNEXPECTED = 1u << 2, /**< the drive changed state on its own */
    HX_402_EV_TIMEOUT = 1u << 3,    /**< a transition timed out (see failed) */
    HX_402_EV_ENABLED = 1u << 4     /**< Operation enabled, as requested, was entered: the
                                         targets now pass through, seed the controller */
};

typedef struct hx_402_config {
    hx_402_mode mode;               /**< operation mode to enable in; default CST */
    uint32_t transition_timeout_ms; /**< per transition; default 500 */
    uint32_t mode_timeout_ms;       /**< from the first wish to enable until 0x6061
                                         matches; default 1000 */
} hx_402_config;

/** What to send this cycle, and what happened. */
typedef struct hx_402_output {
    uint16_t controlword;
    int16_t target_torque;       /**< 0x6071, per mille of rated torque */
    int32_t target_position;     /**< 0x607A, drive position units */
    hx_402_mode mode_request;    /**< NONE, or: write this to 0x6060 and read
                                      0x6061 back into hx_402_mode_display */
    hx_402_state state;          /**< decoded from the last statusword */
    uint32_t events;             /**< hx_402_event bits raised by this call */
    hx_402_transition failed;    /**< with HX_402_EV_TIMEOUT: the transition */
} hx_402_output;

/** Caller-owned; every field is private to co_402.c. */
typedef struct hx_402 {
    hx_402_config cfg;
    uint16_t statusword;
    int32_t actual_position;
    bool has_feedback;
    int8_t mode_display;      /* last 0x6061 read back, 0 = none */
    hx_402_state target;
    hx_402_state last_state;
    bool resting;             /* at the target, holding it */
    hx_402_transition pending;
    hx_402_state pending_to;
    uint64_t pending_ns;      /* when the pending transition's command went out */
    bool waiting_mode;
    uint64_t mode_wait_ns;
    uint16_t pending_cw;      /* sent while the pending transition is awaited */
    hx_402_state pending_from;
    uint8_t reset_phase;      /* fault reset: 0 idle, 1 bit 7 low sent */
    bool reset_allowed;       /* a request came after the last fault */
    bool stalled;             /* a transition timed out: wait for a request */
    bool stalled_stop;        /* it was a stop (5..12): pending_cw is still sent
                                 while the drive stays in pending_from */
    bool last_fault;          /* statusword bit 3 in the previous call */
    bool enabled;             /* Operation enabled observed and passed through */
    int16_t user_torque;
    int32_t user_position;
} hx_402;

/** Decode a statusword with the CiA 402 masks 0x4F/0x6F. */
hx_402_state hx_402_decode(uint16_t statusword);

/** @return a static English name of a state. */
const char *hx_402_state_str(hx_402_state state);

/** @return a static name of a transition, e.g. "4 (Switched on -> Operation enabled)". */
const char *hx_402_transition_str(hx_402_transition tr);

/** Mode CST, 500 ms per transition, 1000 ms for the mode confirmation. */
hx_402_config hx_402_default_config(void);

/**
 * @brief Start with no feedback and the request Switch on disabled.
 * @retval HX_OK ready
 * @retval HX_EINVAL NULL, mode neither CST nor CSP, or a timeout of 0
 */
int hx_402_init(hx_402 *d, const hx_402_config *cfg);

/** @brief Receive path: store the statusword and actual position (0x6064) of this cycle. */
void hx_402_feedback(hx_402 *d, uint16_t statusword, int32_t actual_position);

/** @brief Receive path: store the mode of operation display (0x6061) read back. */
void hx_402_mode_display(hx_402 *d, int8_t mode);

/**
 * @brief Ask for a state.  Allowed: Switch on disabled, Ready to switch on,
 *        Switched on, Operation enabled, Quick stop active (from Ready to
 *        switch on or Switched on a quick stop ends in Switch on disabled,
 *        which then counts as reached).  Clears a previous timeout error.
 * @retval HX_OK accepted
 * @retval HX_EINVAL NULL or a state that cannot be requested
 */
int hx_402_request(hx_402 *d, hx_402_state target);

/** @brief hx_402_request(d, HX_402_QUICK_STOP_ACTIVE). */
int hx_402_quick_stop(hx_402 *d);

/**
 * @brief Change the operation mode; the new mode must be confirmed again
 *        before operation is enabled.
 * @retval HX_OK accepted
 * @retval HX_EINVAL NULL or a mode neither CST nor CSP
 * @retval HX_ESTATE operation is enabled (disable it first)
 */
int hx_402_set_mode(hx_402 *d, hx_402_mode mode);

/**
 * @brief The controller's setpoints, passed through only while operation is
 *        enabled.
 * @retval HX_OK stored
 * @retval HX_EINVAL NULL
 * @retval HX_ESTATE operation is not enabled: the setpoints are ignored
 */
int hx_402_set_targets(hx_402 *d, int16_t torque, int32_t position);

/**
 * @brief One cycle: decode, step towards the request, fill out.
 * @retval HX_OK out filled
 * @retval HX_ETIMEOUT a transition timed out (out->failed names it; until
 *         the next hx_402_request the drive's state is held, or a stop
 *         goes on being asked for: see the header)
 * @retval HX_EINVAL NULL pointer
 */
int hx_402_process(hx_402 *d, uint64_t now_ns, hx_402_output *out);

#ifdef __cplusplus
}
#endif
#endif
