#include "hexavis/co_402.h"

#include <string.h>

#include "hexavis/status.h"

hx_402_state hx_402_decode(uint16_t statusword)
{
    switch (statusword & 0x4Fu) {
    case 0x00u: return HX_402_NOT_READY_TO_SWITCH_ON;
    case 0x40u: return HX_402_SWITCH_ON_DISABLED;
    case 0x0Fu: return HX_402_FAULT_REACTION_ACTIVE;
    case 0x08u: return HX_402_FAULT;
    default: break;
    }
    switch (statusword & 0x6Fu) {
    case 0x21u: return HX_402_READY_TO_SWITCH_ON;
    case 0x23u: return HX_402_SWITCHED_ON;
    case 0x27u: return HX_402_OPERATION_ENABLED;
    case 0x07u: return HX_402_QUICK_STOP_ACTIVE;
    default: return HX_402_UNKNOWN;
    }
}

const char *hx_402_state_str(hx_402_state state)
{
    switch (state) {
    case HX_402_NOT_READY_TO_SWITCH_ON: return "Not ready to switch on";
    case HX_402_SWITCH_ON_DISABLED: return "Switch on disabled";
    case HX_402_READY_TO_SWITCH_ON: return "Ready to switch on";
    case HX_402_SWITCHED_ON: return "Switched on";
    case HX_402_OPERATION_ENABLED: return "Operation enabled";
    case HX_402_QUICK_STOP_ACTIVE: return "Quick stop active";
    case HX_402_FAULT_REACTION_ACTIVE: return "Fault reaction active";
    case HX_402_FAULT: return "Fault";
    case HX_402_UNKNOWN: break;
    }
    return "unknown";
}

const char *hx_402_transition_str(hx_402_transition tr)
{
    switch (tr) {
    case HX_402_TR_1: return "1 (Not ready to switch on -> Switch on disabled)";
    case HX_402_TR_2: return "2 (Switch on disabled -> Ready to switch on)";
    case HX_402_TR_3: return "3 (Ready to switch on -> Switched on)";
    case HX_402_TR_4: return "4 (Switched on -> Operation enabled)";
    case HX_402_TR_5: return "5 (Operation enabled -> Switched on)";
    case HX_402_TR_6: return "6 (Switched on -> Ready to switch on)";
    case HX_402_TR_7: return "7 (Ready to switch on -> Switch on disabled)";
    case HX_402_TR_8: return "8 (Operation enabled -> Ready to switch on)";
    case HX_402_TR_9: return "9 (Operation enabled -> Switch on disabled)";
    case HX_402_TR_10: return "10 (Switched on -> Switch on disabled)";
    case HX_402_TR_11: return "11 (Operation enabled -> Quick stop active)";
    case HX_402_TR_12: return "12 (Quick stop active -> Switch on disabled)";
    case HX_402_TR_14: return "14 (Fault reaction active -> Fault)";
    case HX_402_TR_15: return "15 (Fault -> Switch on disabled, fault reset)";
    case HX_402_TR_MODE: return "mode of operation confirmation (0x6061)";
    case HX_402_TR_NONE: break;
    }
    return "none";
}

hx_402_config hx_402_default_config(void)
{
    hx_402_config c;
    c.mode = HX_402_MODE_CST;
    c.transition_timeout_ms = 500u;
    c.mode_timeout_ms = 1000u;
    return c;
}

static bool mode_ok(hx_402_mode m)
{
    return m == HX_402_MODE_CST || m == HX_402_MODE_CSP;
}

int hx_402_init(hx_402 *d, const hx_402_config *cfg)
{
    if (d == NULL || cfg == NULL || !mode_ok(cfg->mode) || cfg->transition_timeout_ms == 0 ||
        cfg->mode_timeout_ms == 0)
        return HX_EINVAL;
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    d->target = HX_402_SWITCH_ON_DISABLED;
    return HX_OK;
}

void hx_402_feedback(hx_402 *d, uint16_t statusword, int32_t actual_position)
{
    if (d == NULL)
        return;
    d->statusword = statusword;
    d->actual_position = actual_position;
    d->has_feedback = true;
}

void hx_402_mode_display(hx_402 *d, int8_t mode)
{
    if (d != NULL)
        d->mode_display = mode;
}

int hx_402_request(hx_402 *d, hx_402_state target)
{
    if (d == NULL)
        return HX_EINVAL;
    switch (target) {
    case HX_402_SWITCH_ON_DISABLED:
    case HX_402_READY_TO_SWITCH_ON:
    case HX_402_SWITCHED_ON:
    case HX_402_OPERATION_ENABLED:
    case HX_402_QUICK_STOP_ACTIVE:
        break;
    default:
        return HX_EINVAL;
    }
    if (target != d->target)
        d->resting = false;
    d->target = target;
    d->stalled = false;
    d->reset_allowed = true;
    return HX_OK;
}

int hx_402_quick_stop(hx_402 *d)
{
    return hx_402_request(d, HX_402_QUICK_STOP_ACTIVE);
}

int hx_402_set_mode(hx_402 *d, hx_402_mode mode)
{
    if (d == NULL || !mode_ok(mode))
        return HX_EINVAL;
    if (d->enabled || d->pending == HX_402_TR_4 ||
        (d->has_feedback && hx_402_decode(d->statusword) == HX_402_OPERATION_ENABLED))
        return HX_ESTATE;
    /* Forget the read-back so an old display of the same value cannot
     * confirm the new request. */
    if (mode != d->cfg.mode)
        d->mode_display = HX_402_MODE_NONE;
    d->cfg.mode = mode;
    d->waiting_mode = false;
    return HX_OK;
}

int hx_402_set_targets(hx_402 *d, int16_t torque, int32_t position)
{
    if (d == NULL)
        return HX_EINVAL;
    if (!d->enabled)
        return HX_ESTATE;
    d->user_torque = torque;
    d->user_position = position;
    return HX_OK;
}

/* Controlword that keeps the drive where it is. */
static uint16_t hold_cw(hx_402_state s)
{
    switch (s) {
    case HX_402_READY_TO_SWITCH_ON: return HX_402_CW_SHUTDOWN;
    case HX_402_SWITCHED_ON: return HX_402_CW_SWITCH_ON;
    case HX_402_OPERATION_ENABLED: return HX_402_CW_ENABLE_OPERATION;
    case HX_402_QUICK_STOP_ACTIVE: return HX_402_CW_QUICK_STOP;
    default: return HX_402_CW_DISABLE_VOLTAGE;
    }
}

/* Position of the voltage/operation states on the way up; -1 for others. */
static int rank(hx_402_state s)
{
    switch (s) {
    case HX_402_SWITCH_ON_DISABLED: return 0;
    case HX_402_READY_TO_SWITCH_ON: return 1;
    case HX_402_SWITCHED_ON: return 2;
    case HX_402_OPERATION_ENABLED: return 3;
    default: return -1;
    }
}

/* A quick stop may end in Switch on disabled, either because it was asked
 * below Operation enabled (7, 10) or because the drive's quick stop option
 * code makes it leave Quick stop active on its own (12). */
static bool at_target(const hx_402 *d, hx_402_state s)
{
    return s == d->target ||
           (d->target == HX_402_QUICK_STOP_ACTIVE && s == HX_402_SWITCH_ON_DISABLED);
}

typedef struct step {
    hx_402_transition tr;
    uint16_t cw;
    hx_402_state to;
} step;

/* The next legal transition from s towards target (tr NONE when none). */
static step plan(hx_402_state s, hx_402_state target)
{
    const hx_402_state SOD = HX_402_SWITCH_ON_DISABLED, RTSO = HX_402_READY_TO_SWITCH_ON,
                       SO = HX_402_SWITCHED_ON, OE = HX_402_OPERATION_ENABLED,
                       QSA = HX_402_QUICK_STOP_ACTIVE;
    step none = {HX_402_TR_NONE, hold_cw(s), s};
    /* The automatic transitions come first, whatever the request. */
    if (s == HX_402_NOT_READY_TO_SWITCH_ON)
        return (step){HX_402_TR_1, HX_402_CW_DISABLE_VOLTAGE, SOD};
    if (s == HX_402_FAULT_REACTION_ACTIVE)
        return (step){HX_402_TR_14, HX_402_CW_DISABLE_VOLTAGE, HX_402_FAULT};
    if (target == QSA) {
        switch (s) {
        case HX_402_OPERATION_ENABLED: return (step){HX_402_TR_11, HX_402_CW_QUICK_STOP, QSA};
        case HX_402_READY_TO_SWITCH_ON: return (step){HX_402_TR_7, HX_402_CW_QUICK_STOP, SOD};
        case HX_402_SWITCHED_ON: return (step){HX_402_TR_10, HX_402_CW_QUICK_STOP, SOD};
        default: return none;
        }
    }
    switch (s) {
    case HX_402_QUICK_STOP_ACTIVE:
        /* Back up through Switch on disabled: transition 16 exists only for
         * some quick stop option codes. */
        return (step){HX_402_TR_12, HX_402_CW_DISABLE_VOLTAGE, SOD};
    case HX_402_SWITCH_ON_DISABLED:
        return target == SOD ? none : (step){HX_402_TR_2, HX_402_CW_SHUTDOWN, RTSO};
    case HX_402_READY_TO_SWITCH_ON:
        if (target == SOD)
            return (step){HX_402_TR_7, HX_402_CW_DISABLE_VOLTAGE, SOD};
        return target == RTSO ? none : (step){HX_402_TR_3, HX_402_CW_SWITCH_ON, SO};
    case HX_402_SWITCHED_ON:
        if (target == SOD)
            return (step){HX_402_TR_10, HX_402_CW_DISABLE_VOLTAGE, SOD};
        if (target == RTSO)
            return (step){HX_402_TR_6, HX_402_CW_SHUTDOWN, RTSO};
        return target == SO ? none : (step){HX_402_TR_4, HX_402_CW_ENABLE_OPERATION, OE};
    case HX_402_OPERATION_ENABLED:
        if (target == SOD)
            return (step){HX_402_TR_9, HX_402_CW_DISABLE_VOLTAGE, SOD};
        if (target == RTSO)
            return (step){HX_402_TR_8, HX_402_CW_SHUTDOWN, RTSO};
        return target == SO ? (step){HX_402_TR_5, HX_402_CW_SWITCH_ON, SO} : none;
    default:
        return none;
    }
}

static void start(hx_402 *d, hx_402_state from, step st, uint16_t cw_after, uint64_t now_ns)
{
    d->pending = st.tr;
    d->pending_from = from;
    d->pending_to = st.to;
    d->pending_cw = cw_after;
    d->pending_ns = now_ns;
}

static bool expired(uint64_t since_ns, uint64_t now_ns, uint32_t timeout_ms)
{
    return now_ns > since_ns && now_ns - since_ns >= (uint64_t)timeout_ms * 1000000u;
}

/* Operation enabled counts only in the configured mode (the header's first
 * safety rule), however the drive got there. */
static bool mode_confirmed(const hx_402 *d)
{
    return d->mode_display == (int8_t)d->cfg.mode;
}

/* The request drops to what the drive does now; it never climbs back alone. */
static void settle_at(hx_402 *d, hx_402_state s)
{
    if (s == HX_402_QUICK_STOP_ACTIVE || (rank(s) >= 0 && rank(s) < rank(d->target)))
        d->target = s;
    else if (rank(s) < 0)
        d->target = HX_402_SWITCH_ON_DISABLED;
}

/* The transitions that take power away or stop the motor (shutdown,
 * disable operation, disable voltage, quick stop). */
static bool is_stop(hx_402_transition tr)
{
    return tr >= HX_402_TR_5 && tr <= HX_402_TR_12;
}

static void fail(hx_402 *d, hx_402_state s, hx_402_transition tr, hx_402_output *out)
{
    out->events |= HX_402_EV_TIMEOUT;
    out->failed = tr;
    /* A stop that the drive has not taken yet is still wanted: holding its
     * present state instead would send enable operation to a drive asked to
     * stop (header). */
    d->stalled_stop = is_stop(tr);
    d->pending = HX_402_TR_NONE;
    d->waiting_mode = false;
    d->reset_phase = 0;
    d->stalled = true;
    d->resting = false;
    if (s == HX_402_FAULT)
        d->reset_allowed = false;
}

int hx_402_process(hx_402 *d, uint64_t now_ns, hx_402_output *out)
{
    hx_402_state s;
    bool fault;
    uint16_t cw;
    if (d == NULL || out == NULL)
        return HX_EINVAL;
    memset(out, 0, sizeof *out);
    out->controlword = HX_402_CW_DISABLE_VOLTAGE;
    if (!d->has_feedback) {
        out->state = HX_402_UNKNOWN;
        return HX_OK;
    }
    s = hx_402_decode(d->statusword);
    out->state = s;
    cw = hold_cw(s);

    fault = (d->statusword & HX_402_SW_FAULT) != 0;
    if (fault && !d->last_fault) {
        out->events |= HX_402_EV_FAULT;
        d->target = HX_402_SWITCH_ON_DISABLED;
        d->reset_allowed = false;
        d->pending = HX_402_TR_NONE;
        d->waiting_mode = false;
        d->reset_phase = 0;
        d->resting = false;
    }
    d->last_fault = fault;

    if (s != HX_402_OPERATION_ENABLED || d->target != HX_402_OPERATION_ENABLED ||
        !mode_confirmed(d))
        d->enabled = false;

    if (d->pending != HX_402_TR_NONE) {
        if (s == d->pending_to || (d->pending == HX_402_TR_11 && at_target(d, s))) {
            d->pending = HX_402_TR_NONE;
            d->reset_phase = 0;
        } else if (s == d->pending_from) {
            if (expired(d->pending_ns, now_ns, d->cfg.transition_timeout_ms)) {
                fail(d, s, d->pending, out);
            } else {
                cw = d->pending_cw;
            }
        } else {
            out->events |= HX_402_EV_UNEXPECTED;
            d->pending = HX_402_TR_NONE;
            d->reset_phase = 0;
            settle_at(d, s);
        }
    } else if ((d->resting && !at_target(d, s)) ||
               (d->waiting_mode && s != HX_402_SWITCHED_ON)) {
        /* Waiting for the mode, the object holds Switched on (transition 4
         * is the only one that waits), so any other state is uncommanded. */
        out->events |= HX_402_EV_UNEXPECTED;
        d->resting = false;
        d->waiting_mode = false;
        settle_at(d, s);
    }

    /* A drive that rose to Operation enabled on its own before its mode
     * was confirmed is taken back to Switched on (transition 5). */
    const bool oe_unconfirmed = s == HX_402_OPERATION_ENABLED && !mode_confirmed(d);
    if (d->pending == HX_402_TR_NONE && !d->stalled && !(out->events & HX_402_EV_TIMEOUT)) {
        if (at_target(d, s) && !oe_unconfirmed) {
            /* After an unexpected change the request was lowered to where
             * the drive is: that is not a success to report. */
            if (!d->resting && !(out->events & HX_402_EV_UNEXPECTED))
                out->events |= HX_402_EV_REACHED;
            d->resting = true;
            d->waiting_mode = false;
        } else if (s == HX_402_FAULT) {
            if (d->reset_allowed) {
                if (d->reset_phase == 0) {
                    /* Bit 7 low for one cycle, so the next one is an edge. */
                    d->reset_phase = 1;
                } else {
                    step st = {HX_402_TR_15, HX_402_CW_FAULT_RESET, HX_402_SWITCH_ON_DISABLED};
                    cw = HX_402_CW_FAULT_RESET;
                    start(d, s, st, HX_402_CW_DISABLE_VOLTAGE, now_ns);
                }
            }
        } else {
            step st = plan(s, d->target);
            if (oe_unconfirmed && st.tr == HX_402_TR_NONE) {
                st = (step){HX_402_TR_5, HX_402_CW_SWITCH_ON, HX_402_SWITCHED_ON};
                d->resting = false;
            }
            if (st.tr == HX_402_TR_4 && !mode_confirmed(d)) {
                out->mode_request = d->cfg.mode;
                if (!d->waiting_mode) {
                    d->waiting_mode = true;
                    d->mode_wait_ns = now_ns;
                } else if (expired(d->mode_wait_ns, now_ns, d->cfg.mode_timeout_ms)) {
                    fail(d, s, HX_402_TR_MODE, out);
                    out->mode_request = HX_402_MODE_NONE;
                }
            } else if (st.tr != HX_402_TR_NONE) {
                d->waiting_mode = false;
                cw = st.cw;
                start(d, s, st, st.cw, now_ns);
            }
        }
    }

    if (s == HX_402_OPERATION_ENABLED && d->target == HX_402_OPERATION_ENABLED &&
        !oe_unconfirmed && !d->enabled) {
        d->enabled = true;
        d->user_torque = 0;
        d->user_position = d->actual_position;
        out->events |= HX_402_EV_ENABLED;
    }
    if (d->stalled && d->stalled_stop && s == d->pending_from)
        cw = d->pending_cw;
    out->controlword = cw;
    if (d->enabled) {
        out->target_torque = d->user_torque;
        out->target_position = d->user_position;
    } else {
        out->target_torque = 0;
        out->target_position = d->actual_position;
    }
    return (out->events & HX_402_EV_TIMEOUT) ? HX_ETIMEOUT : HX_OK;
}
