/*
 * co_402: statusword decoding against the CiA 402 bit patterns (written as
 * strings, matched bit by bit), each transition by feeding hand-written
 * statuswords, the fault reset edge over cycles, timeouts at the edge, the
 * mode confirmation gate and target = actual before enabling.  A fake drive
 * written from the CiA 402 transition table drives the long runs.
 */
#include "hx_test.h"

#include <string.h>

#include "hexavis/co_402.h"
#include "hexavis/status.h"

#define MS 1000000ull
#define CYCLE (2 * MS)

/* Statuswords as a real drive sends them: bit 9 remote, bit 4 voltage
 * enabled where power is on, bit 5 quick stop (inactive = 1). */
#define SW_NRTSO 0x0200u
#define SW_SOD 0x0250u
#define SW_RTSO 0x0231u
#define SW_SO 0x0233u
#define SW_OE 0x0237u
#define SW_QSA 0x0217u
#define SW_FRA 0x021Fu
#define SW_FAULT 0x0218u

/* The CiA 402 statusword table (xxxx xxxx x0xx 0000 ...), bits 6..0
 * (x = don't care). */
static const struct { const char *pat; hx_402_state s; } patterns[] = {
    {"0xx0000", HX_402_NOT_READY_TO_SWITCH_ON},
    {"1xx0000", HX_402_SWITCH_ON_DISABLED},
    {"01x0001", HX_402_READY_TO_SWITCH_ON},
    {"01x0011", HX_402_SWITCHED_ON},
    {"01x0111", HX_402_OPERATION_ENABLED},
    {"00x0111", HX_402_QUICK_STOP_ACTIVE},
    {"0xx1111", HX_402_FAULT_REACTION_ACTIVE},
    {"0xx1000", HX_402_FAULT},
};

static bool matches(const char *pat, unsigned sw)
{
    for (int i = 0; i < 7; i++) {
        unsigned bit = (sw >> (6 - i)) & 1u;
        if (pat[i] != 'x' && (unsigned)(pat[i] - '0') != bit)
            return false;
    }
    return true;
}

static void test_decode_all_statuswords(void **state)
{
    (void)state;
    for (unsigned sw = 0; sw <= 0xFFFFu; sw++) {
        hx_402_state want = HX_402_UNKNOWN;
        for (size_t k = 0; k < sizeof patterns / sizeof patterns[0]; k++)
            if (matches(patterns[k].pat, sw))
                want = patterns[k].s;
        if (hx_402_decode((uint16_t)sw) != want)
            fail_msg("statusword 0x%04x", sw);
    }
}

static void test_decode_examples(void **state)
{
    (void)state;
    assert_int_equal(hx_402_decode(SW_NRTSO), HX_402_NOT_READY_TO_SWITCH_ON);
    assert_int_equal(hx_402_decode(SW_SOD), HX_402_SWITCH_ON_DISABLED);
    assert_int_equal(hx_402_decode(SW_RTSO), HX_402_READY_TO_SWITCH_ON);
    assert_int_equal(hx_402_decode(SW_SO), HX_402_SWITCHED_ON);
    assert_int_equal(hx_402_decode(SW_OE), HX_402_OPERATION_ENABLED);
    assert_int_equal(hx_402_decode(SW_QSA), HX_402_QUICK_STOP_ACTIVE);
    assert_int_equal(hx_402_decode(SW_FRA), HX_402_FAULT_REACTION_ACTIVE);
    assert_int_equal(hx_402_decode(SW_FAULT), HX_402_FAULT);
    assert_int_equal(hx_402_decode(0x02B7), HX_402_OPERATION_ENABLED); /* warning bit 7 */
    assert_int_equal(hx_402_decode(0x0001), HX_402_UNKNOWN);
    assert_string_equal(hx_402_state_str(HX_402_QUICK_STOP_ACTIVE), "Quick stop active");
    assert_string_equal(hx_402_transition_str(HX_402_TR_4),
                        "4 (Switched on -> Operation enabled)");
}

/* ---- helpers ---------------------------------------------------------------- */

typedef struct rig {
    hx_402 d;
    hx_402_output out;
    uint64_t t;
    int32_t pos;
} rig;

static void rig_init(rig *r, hx_402_mode mode)
{
    hx_402_config c = hx_402_default_config();
    assert_int_equal(c.mode, HX_402_MODE_CST);
    assert_int_equal(c.transition_timeout_ms, 500);
    c.mode = mode;
    assert_int_equal(hx_402_init(&r->d, &c), HX_OK);
    r->t = 1000 * MS;
    r->pos = 123456;
}

/* One cycle with the given statusword; returns process()'s status. */
static int cyc(rig *r, uint16_t sw)
{
    hx_402_feedback(&r->d, sw, r->pos);
    int rc = hx_402_process(&r->d, r->t, &r->out);
    r->t += CYCLE;
    return rc;
}

/* Assert one cycle's controlword and that it went without error. */
static void step(rig *r, uint16_t sw, uint16_t want_cw)
{
    assert_int_equal(cyc(r, sw), HX_OK);
    assert_int_equal(r->out.controlword, want_cw);
}

/* Bring the object to rest in a state (the drive reports it, no request
 * pending). */
static void rest_at(rig *r, uint16_t sw, hx_402_state s)
{
    hx_402_mode_display(&r->d, (int8_t)r->d.cfg.mode);
    step(r, SW_SOD, 0x00);
    if (s == HX_402_SWITCH_ON_DISABLED)
        return;
    assert_int_equal(hx_402_request(&r->d, s), HX_OK);
    if (s == HX_402_QUICK_STOP_ACTIVE) {
        hx_402_request(&r->d, HX_402_OPERATION_ENABLED);
        step(r, SW_SOD, 0x06);
        step(r, SW_RTSO, 0x07);
        step(r, SW_SO, 0x0F);
        step(r, SW_OE, 0x0F);
        hx_402_quick_stop(&r->d);
        step(r, SW_OE, 0x02);
        step(r, SW_QSA, 0x02);
        return;
    }
    step(r, SW_SOD, 0x06);
    if (s == HX_402_READY_TO_SWITCH_ON) {
        step(r, sw, 0x06);
        return;
    }
    step(r, SW_RTSO, 0x07);
    if (s == HX_402_SWITCHED_ON) {
        step(r, sw, 0x07);
        return;
    }
    step(r, SW_SO, 0x0F);
    step(r, sw, 0x0F);
}

/* ---- transitions ------------------------------------------------------------ */

static void test_enable_cst(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    hx_402_mode_display(&r.d, 10);
    /* Before any statusword: disable voltage, state unknown. */
    assert_int_equal(hx_402_process(&r.d, r.t, &r.out), HX_OK);
    assert_int_equal(r.out.controlword, 0x00);
    assert_int_equal(r.out.state, HX_402_UNKNOWN);

    assert_int_equal(hx_402_request(&r.d, HX_402_OPERATION_ENABLED), HX_OK);
    step(&r, SW_NRTSO, 0x00); /* 1: automatic, wait */
    step(&r, SW_SOD, 0x06);   /* 2: shutdown */
    step(&r, SW_SOD, 0x06);   /* the drive has not answered yet: keep asking */
    step(&r, SW_RTSO, 0x07);  /* 3: switch on */
    step(&r, SW_SO, 0x0F);    /* 4: enable operation */
    assert_int_equal(r.out.target_torque, 0);
    assert_int_equal(r.out.target_position, 123456);
    assert_int_equal(r.out.events, 0);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.state, HX_402_OPERATION_ENABLED);
    assert_int_equal(r.out.events, HX_402_EV_REACHED | HX_402_EV_ENABLED);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.events, 0);
}

static void test_disable_transitions(void **state)
{
    (void)state;
    const struct {
        uint16_t from_sw;
        hx_402_state from, to;
        uint16_t cw, to_sw;
    } t[] = {
        {SW_OE, HX_402_OPERATION_ENABLED, HX_402_SWITCHED_ON, 0x07, SW_SO},        /* 5 */
        {SW_SO, HX_402_SWITCHED_ON, HX_402_READY_TO_SWITCH_ON, 0x06, SW_RTSO},     /* 6 */
        {SW_RTSO, HX_402_READY_TO_SWITCH_ON, HX_402_SWITCH_ON_DISABLED, 0x00, SW_SOD}, /* 7 */
        {SW_OE, HX_402_OPERATION_ENABLED, HX_402_READY_TO_SWITCH_ON, 0x06, SW_RTSO}, /* 8 */
        {SW_OE, HX_402_OPERATION_ENABLED, HX_402_SWITCH_ON_DISABLED, 0x00, SW_SOD}, /* 9 */
        {SW_SO, HX_402_SWITCHED_ON, HX_402_SWITCH_ON_DISABLED, 0x00, SW_SOD},      /* 10 */
    };
    for (size_t k = 0; k < sizeof t / sizeof t[0]; k++) {
        rig r;
        rig_init(&r, HX_402_MODE_CST);
        rest_at(&r, t[k].from_sw, t[k].from);
        assert_int_equal(r.out.state, t[k].from);
        assert_int_equal(hx_402_request(&r.d, t[k].to), HX_OK);
        step(&r, t[k].from_sw, t[k].cw);
        step(&r, t[k].to_sw, t[k].cw);
        assert_int_equal(r.out.events, HX_402_EV_REACHED);
        assert_int_equal(r.out.state, t[k].to);
        assert_int_equal(r.out.target_torque, 0);
    }
}

static void test_quick_stop_from_enabled(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_OE, HX_402_OPERATION_ENABLED);
    assert_int_equal(hx_402_set_targets(&r.d, 300, 0), HX_OK);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.target_torque, 300);
    assert_int_equal(hx_402_quick_stop(&r.d), HX_OK);
    step(&r, SW_OE, 0x02); /* 11 */
    assert_int_equal(r.out.target_torque, 0);
    step(&r, SW_QSA, 0x02);
    assert_int_equal(r.out.events, HX_402_EV_REACHED);
    step(&r, SW_QSA, 0x02);
    /* The drive's quick stop option code takes it on to Switch on
     * disabled: expected, not an unexpected change. */
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, 0);
    /* Back up from Quick stop active goes through 12. */
    rest_at(&r, SW_QSA, HX_402_QUICK_STOP_ACTIVE);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_QSA, 0x00); /* 12 */
    step(&r, SW_SOD, 0x06);
}

static void test_quick_stop_below_enabled(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_SO, HX_402_SWITCHED_ON);
    hx_402_quick_stop(&r.d);
    step(&r, SW_SO, 0x02); /* 10 */
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_REACHED);
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_RTSO, HX_402_READY_TO_SWITCH_ON);
    hx_402_quick_stop(&r.d);
    step(&r, SW_RTSO, 0x02); /* 7 */
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_REACHED);
}

static void test_request_rejects(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    assert_int_equal(hx_402_request(&r.d, HX_402_FAULT), HX_EINVAL);
    assert_int_equal(hx_402_request(&r.d, HX_402_NOT_READY_TO_SWITCH_ON), HX_EINVAL);
    assert_int_equal(hx_402_request(NULL, HX_402_SWITCHED_ON), HX_EINVAL);
    hx_402_config c = hx_402_default_config();
    c.mode = (hx_402_mode)1; /* profile position: not supported here */
    assert_int_equal(hx_402_init(&r.d, &c), HX_EINVAL);
    c = hx_402_default_config();
    c.transition_timeout_ms = 0;
    assert_int_equal(hx_402_init(&r.d, &c), HX_EINVAL);
}

/* ---- faults ----------------------------------------------------------------- */

static void test_fault_and_reset_edge(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_OE, HX_402_OPERATION_ENABLED);
    hx_402_set_targets(&r.d, 500, 0);
    step(&r, SW_FRA, 0x00); /* 13: fault reaction, reported */
    assert_int_equal(r.out.events, HX_402_EV_FAULT);
    assert_int_equal(r.out.target_torque, 0);
    step(&r, SW_FAULT, 0x00); /* 14 */
    assert_int_equal(r.out.events, 0);
    /* No reset without a new request, however long it stays. */
    for (int i = 0; i < 5; i++)
        step(&r, SW_FAULT, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_FAULT, 0x00); /* bit 7 low ... */
    step(&r, SW_FAULT, 0x80); /* ... then high: the rising edge */
    step(&r, SW_FAULT, 0x00); /* held low again */
    step(&r, SW_FAULT, 0x00);
    step(&r, SW_SOD, 0x06); /* 15 done; on towards the request */
    assert_int_equal(r.out.events, 0);
    step(&r, SW_RTSO, 0x07);
    step(&r, SW_SO, 0x0F);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.events, HX_402_EV_REACHED | HX_402_EV_ENABLED);
    /* The old setpoint is gone: the controller starts from 0. */
    assert_int_equal(r.out.target_torque, 0);
}

static void test_fault_at_start(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_FAULT, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_FAULT);
    hx_402_request(&r.d, HX_402_SWITCH_ON_DISABLED);
    step(&r, SW_FAULT, 0x00);
    step(&r, SW_FAULT, 0x80);
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_REACHED);
}

static void test_fault_reset_timeout_edge(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_FAULT, 0x00);
    hx_402_request(&r.d, HX_402_SWITCH_ON_DISABLED);
    step(&r, SW_FAULT, 0x00);
    uint64_t edge = r.t;
    step(&r, SW_FAULT, 0x80);
    r.t = edge + 500 * MS - 1; /* 1 ns before the timeout: not yet */
    step(&r, SW_FAULT, 0x00);
    r.t = edge + 500 * MS; /* exactly the timeout: expired */
    assert_int_equal(cyc(&r, SW_FAULT), HX_ETIMEOUT);
    assert_int_equal(r.out.failed, HX_402_TR_15);
    assert_true(r.out.events & HX_402_EV_TIMEOUT);
    assert_int_equal(r.out.controlword, 0x00);
    /* Stalled: no new edge until asked again. */
    for (int i = 0; i < 3; i++)
        step(&r, SW_FAULT, 0x00);
    hx_402_request(&r.d, HX_402_SWITCH_ON_DISABLED);
    step(&r, SW_FAULT, 0x00);
    step(&r, SW_FAULT, 0x80);
}

/* ---- timeouts --------------------------------------------------------------- */

static void test_transition_timeout_edge(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    uint64_t t0 = r.t;
    step(&r, SW_SOD, 0x06); /* 2 sent at t0 */
    r.t = t0 + 500 * MS - 1;
    step(&r, SW_SOD, 0x06);
    r.t = t0 + 500 * MS;
    assert_int_equal(cyc(&r, SW_SOD), HX_ETIMEOUT);
    assert_int_equal(r.out.failed, HX_402_TR_2);
    assert_string_equal(hx_402_transition_str(r.out.failed),
                        "2 (Switch on disabled -> Ready to switch on)");
    assert_int_equal(r.out.controlword, 0x00);
    step(&r, SW_SOD, 0x00); /* no retry on its own */
    assert_int_equal(r.out.events, 0);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
}

static void test_timeout_restarts_per_transition(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    hx_402_mode_display(&r.d, 10);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
    r.t += 400 * MS;
    step(&r, SW_RTSO, 0x07); /* 3 starts now, with its own 500 ms */
    uint64_t t3 = r.t - CYCLE;
    r.t = t3 + 500 * MS - 1;
    step(&r, SW_RTSO, 0x07);
    r.t = t3 + 500 * MS;
    assert_int_equal(cyc(&r, SW_RTSO), HX_ETIMEOUT);
    assert_int_equal(r.out.failed, HX_402_TR_3);
}

/* A stop the drive does not take within the timeout is reported, and still
 * asked for: holding Operation enabled would send enable operation (0x000F)
 * and withdraw it.  Transitions 11 (quick stop) and 5 (disable operation),
 * each from Operation enabled, and a stop from below (10); a new request
 * ends it. */
static void test_stop_timeout_keeps_the_stop(void **state)
{
    (void)state;
    const struct {
        hx_402_state to;
        hx_402_transition tr;
        uint16_t from_sw, cw;
    } t[] = {
        {HX_402_QUICK_STOP_ACTIVE, HX_402_TR_11, SW_OE, 0x02},
        {HX_402_SWITCHED_ON, HX_402_TR_5, SW_OE, 0x07},
        {HX_402_QUICK_STOP_ACTIVE, HX_402_TR_10, SW_SO, 0x02},
    };
    for (size_t k = 0; k < sizeof t / sizeof t[0]; k++) {
        rig r;
        rig_init(&r, HX_402_MODE_CST);
        rest_at(&r, t[k].from_sw, hx_402_decode(t[k].from_sw));
        assert_int_equal(hx_402_request(&r.d, t[k].to), HX_OK);
        uint64_t t0 = r.t;
        step(&r, t[k].from_sw, t[k].cw);
        r.t = t0 + 500 * MS;
        assert_int_equal(cyc(&r, t[k].from_sw), HX_ETIMEOUT);
        assert_int_equal(r.out.failed, t[k].tr);
        assert_int_equal(r.out.controlword, t[k].cw);
        for (int n = 0; n < 100; n++) { /* 200 ms more: reported once, still stopping */
            step(&r, t[k].from_sw, t[k].cw);
            assert_int_equal(r.out.events, 0);
            assert_int_equal(r.out.target_torque, 0);
        }
        if (t[k].to == HX_402_QUICK_STOP_ACTIVE && t[k].from_sw == SW_OE) {
            step(&r, SW_QSA, 0x02); /* the drive takes it at last */
            step(&r, SW_SOD, 0x00); /* and its option code ends it in 12 */
        }
    }
    /* A transition up that times out holds where the drive is (3 here). */
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_RTSO, HX_402_READY_TO_SWITCH_ON);
    hx_402_request(&r.d, HX_402_SWITCHED_ON);
    uint64_t t0 = r.t;
    step(&r, SW_RTSO, 0x07);
    r.t = t0 + 500 * MS;
    assert_int_equal(cyc(&r, SW_RTSO), HX_ETIMEOUT);
    assert_int_equal(r.out.controlword, 0x06);
    /* After a stalled quick stop, a request is obeyed again. */
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_OE, HX_402_OPERATION_ENABLED);
    hx_402_quick_stop(&r.d);
    t0 = r.t;
    step(&r, SW_OE, 0x02);
    r.t = t0 + 500 * MS;
    assert_int_equal(cyc(&r, SW_OE), HX_ETIMEOUT);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_OE, 0x0F);
}

/* ---- mode and targets -------------------------------------------------------- */

static void test_mode_gate(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CSP);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
    assert_int_equal(r.out.mode_request, HX_402_MODE_NONE);
    step(&r, SW_RTSO, 0x07);
    /* Switched on, mode not confirmed: hold, and ask for 0x6060/0x6061. */
    uint64_t tw = r.t;
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CSP);
    hx_402_mode_display(&r.d, 10); /* the drive still shows CST */
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CSP);
    hx_402_mode_display(&r.d, 8);
    r.pos = -5000;
    step(&r, SW_SO, 0x0F);
    assert_int_equal(r.out.mode_request, HX_402_MODE_NONE);
    assert_int_equal(r.out.target_position, -5000);
    assert_int_equal(r.out.target_torque, 0);
    (void)tw;
}

static void test_mode_timeout_edge(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_SWITCHED_ON);
    step(&r, SW_SOD, 0x06);
    step(&r, SW_RTSO, 0x07);
    step(&r, SW_SO, 0x07);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    uint64_t tw = r.t;
    step(&r, SW_SO, 0x07);
    r.t = tw + 1000 * MS - 1;
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CST);
    r.t = tw + 1000 * MS;
    assert_int_equal(cyc(&r, SW_SO), HX_ETIMEOUT);
    assert_int_equal(r.out.failed, HX_402_TR_MODE);
    assert_int_equal(r.out.controlword, 0x07);
    /* Even a late confirmation does not enable without a new request. */
    hx_402_mode_display(&r.d, 10);
    step(&r, SW_SO, 0x07);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SO, 0x0F);
}

static void test_set_mode_needs_new_confirmation(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_SO, HX_402_SWITCHED_ON); /* CST, confirmed */
    assert_int_equal(hx_402_set_mode(&r.d, HX_402_MODE_CSP), HX_OK);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CSP);
    /* Back to CST: the CST read-back from before the change is forgotten. */
    assert_int_equal(hx_402_set_mode(&r.d, HX_402_MODE_CST), HX_OK);
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CST);
    hx_402_mode_display(&r.d, 10);
    step(&r, SW_SO, 0x0F);
    /* transition 4 asked, the drive still Switched on: too late to change */
    assert_int_equal(hx_402_set_mode(&r.d, HX_402_MODE_CSP), HX_ESTATE);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(hx_402_set_mode(&r.d, HX_402_MODE_CST), HX_ESTATE);
    assert_int_equal(hx_402_set_mode(&r.d, (hx_402_mode)3), HX_EINVAL);
}

static void test_targets_follow_actual_until_enabled(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CSP);
    hx_402_mode_display(&r.d, 8);
    step(&r, SW_SOD, 0x00);
    assert_int_equal(hx_402_set_targets(&r.d, 100, 999), HX_ESTATE);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    const uint16_t sws[4] = {SW_SOD, SW_RTSO, SW_SO, SW_OE};
    const int32_t pos[4] = {1000, 1010, -20, 777};
    for (int i = 0; i < 4; i++) {
        r.pos = pos[i];
        assert_int_equal(cyc(&r, sws[i]), HX_OK);
        assert_int_equal(r.out.target_position, pos[i]);
        assert_int_equal(r.out.target_torque, 0);
    }
    assert_true(r.out.events & HX_402_EV_ENABLED);
    /* Enabled: the controller's setpoints pass, the actual no longer does. */
    assert_int_equal(hx_402_set_targets(&r.d, 0, 800), HX_OK);
    r.pos = 790;
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.target_position, 800);
    /* Without a new setpoint, the last one holds. */
    r.pos = 795;
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.target_position, 800);
    /* Leaving Operation enabled forces target = actual again. */
    hx_402_request(&r.d, HX_402_SWITCHED_ON);
    step(&r, SW_OE, 0x07);
    assert_int_equal(r.out.target_position, 795);
    assert_int_equal(hx_402_set_targets(&r.d, 0, 900), HX_ESTATE);
}

static void test_unexpected_drop(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    rest_at(&r, SW_OE, HX_402_OPERATION_ENABLED);
    /* The drive falls to Switch on disabled without a fault (STO, say). */
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_UNEXPECTED);
    for (int i = 0; i < 3; i++)
        step(&r, SW_SOD, 0x00); /* not re-enabled on its own */
    /* During a transition: 3 asked, the drive drops back to SOD. */
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
    step(&r, SW_RTSO, 0x07);
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_UNEXPECTED);
}

/* While the object waits for the mode it holds Switched on: a drop the
 * drive makes then is just as uncommanded as one from rest. */
static void test_unexpected_drop_while_waiting_for_mode(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
    step(&r, SW_RTSO, 0x07);
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CST);
    step(&r, SW_SOD, 0x00);
    assert_int_equal(r.out.events, HX_402_EV_UNEXPECTED);
    for (int i = 0; i < 3; i++) {
        step(&r, SW_SOD, 0x00); /* the request was lowered: no climbing back */
        assert_int_equal(r.out.events, 0);
    }
}

/* A drive that enables itself before its mode is confirmed gets no
 * setpoints: it is taken back to Switched on (transition 5, controlword
 * 0x0007), and enabled only after the confirmation. */
static void test_uncommanded_enable_without_mode(void **state)
{
    (void)state;
    rig r;
    rig_init(&r, HX_402_MODE_CST);
    step(&r, SW_SOD, 0x00);
    hx_402_request(&r.d, HX_402_OPERATION_ENABLED);
    step(&r, SW_SOD, 0x06);
    step(&r, SW_RTSO, 0x07);
    step(&r, SW_SO, 0x07);
    r.pos = 4321;
    step(&r, SW_OE, 0x07);
    assert_int_equal(r.out.events, HX_402_EV_UNEXPECTED);
    assert_int_equal(r.out.target_torque, 0);
    assert_int_equal(r.out.target_position, 4321);
    assert_int_equal(hx_402_set_targets(&r.d, 500, 0), HX_ESTATE);
    step(&r, SW_OE, 0x07);
    assert_int_equal(r.out.events & HX_402_EV_ENABLED, 0);
    step(&r, SW_SO, 0x07);
    assert_int_equal(r.out.mode_request, HX_402_MODE_CST);
    hx_402_mode_display(&r.d, 10);
    step(&r, SW_SO, 0x0F);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.events, HX_402_EV_REACHED | HX_402_EV_ENABLED);
    assert_int_equal(hx_402_set_targets(&r.d, 500, 0), HX_OK);
    step(&r, SW_OE, 0x0F);
    assert_int_equal(r.out.target_torque, 500);
    /* A mode read back changed under an enabled drive takes the setpoints
     * away again. */
    hx_402_mode_display(&r.d, 8);
    step(&r, SW_OE, 0x07);
    assert_int_equal(r.out.target_torque, 0);
}

/* ---- long run against a fake drive ------------------------------------------ */

/* The drive side of CiA 402, from its transition table: the state after a
 * controlword is applied (with the fault reset edge). */
typedef struct fake_drive {
    hx_402_state s;
    uint16_t last_cw;
    int8_t mode;
} fake_drive;

static uint16_t fake_sw(const fake_drive *f)
{
    switch (f->s) {
    case HX_402_NOT_READY_TO_SWITCH_ON: return SW_NRTSO;
    case HX_402_SWITCH_ON_DISABLED: return SW_SOD;
    case HX_402_READY_TO_SWITCH_ON: return SW_RTSO;
    case HX_402_SWITCHED_ON: return SW_SO;
    case HX_402_OPERATION_ENABLED: return SW_OE;
    case HX_402_QUICK_STOP_ACTIVE: return SW_QSA;
    case HX_402_FAULT_REACTION_ACTIVE: return SW_FRA;
    default: return SW_FAULT;
    }
}

static void fake_apply(fake_drive *f, uint16_t cw)
{
    bool shutdown = (cw & 0x87u) == 0x06u, switch_on = (cw & 0x8Fu) == 0x07u,
         enable = (cw & 0x8Fu) == 0x0Fu, disable_v = (cw & 0x82u) == 0x00u,
         qstop = (cw & 0x86u) == 0x02u;
    bool reset_edge = (cw & 0x80u) && !(f->last_cw & 0x80u);
    f->last_cw = cw;
    switch (f->s) {
    case HX_402_NOT_READY_TO_SWITCH_ON: f->s = HX_402_SWITCH_ON_DISABLED; break;
    case HX_402_SWITCH_ON_DISABLED:
        if (shutdown) f->s = HX_402_READY_TO_SWITCH_ON;
        break;
    case HX_402_READY_TO_SWITCH_ON:
        if (switch_on || enable) f->s = HX_402_SWITCHED_ON;
        else if (disable_v || qstop) f->s = HX_402_SWITCH_ON_DISABLED;
        break;
    case HX_402_SWITCHED_ON:
        if (enable && f->mode != 0) f->s = HX_402_OPERATION_ENABLED;
        else if (shutdown) f->s = HX_402_READY_TO_SWITCH_ON;
        else if (disable_v || qstop) f->s = HX_402_SWITCH_ON_DISABLED;
        break;
    case HX_402_OPERATION_ENABLED:
        if (switch_on) f->s = HX_402_SWITCHED_ON;
        else if (shutdown) f->s = HX_402_READY_TO_SWITCH_ON;
        else if (disable_v) f->s = HX_402_SWITCH_ON_DISABLED;
        else if (qstop) f->s = HX_402_QUICK_STOP_ACTIVE;
        break;
    case HX_402_QUICK_STOP_ACTIVE:
        if (disable_v) f->s = HX_402_SWITCH_ON_DISABLED;
        break;
    case HX_402_FAULT_REACTION_ACTIVE: f->s = HX_402_FAULT; break;
    case HX_402_FAULT:
        if (reset_edge) f->s = HX_402_SWITCH_ON_DISABLED;
        break;
    default: break;
    }
}

/* Run until the request is reached; returns the cycles it took. */
static int run_to(rig *r, fake_drive *f, hx_402_state target, int max)
{
    hx_402_request(&r->d, target);
    for (int n = 1; n <= max; n++) {
        assert_int_equal(cyc(r, fake_sw(f)), HX_OK);
        if (r->out.events & HX_402_EV_REACHED)
            return n;
        fake_apply(f, r->out.controlword);
    }
    fail_msg("target %s not reached", hx_402_state_str(target));
    return -1;
}

static void test_fake_drive_tour(void **state)
{
    (void)state;
    rig r;
    fake_drive f = {HX_402_NOT_READY_TO_SWITCH_ON, 0, 10};
    rig_init(&r, HX_402_MODE_CST);
    hx_402_mode_display(&r.d, 10);
    /* NRTSO -1-> SOD -2-> RTSO -3-> SO -4-> OE, seen one cycle after each. */
    assert_int_equal(run_to(&r, &f, HX_402_OPERATION_ENABLED, 20), 5);
    assert_int_equal(run_to(&r, &f, HX_402_QUICK_STOP_ACTIVE, 20), 2);
    assert_int_equal(run_to(&r, &f, HX_402_SWITCHED_ON, 20), 4); /* 12, 2, 3 */
    assert_int_equal(run_to(&r, &f, HX_402_SWITCH_ON_DISABLED, 20), 2); /* 10 */
    assert_int_equal(run_to(&r, &f, HX_402_OPERATION_ENABLED, 20), 4);
    /* A fault, then back up: 0x00, 0x80, then 2, 3, 4. */
    f.s = HX_402_FAULT_REACTION_ACTIVE;
    step(&r, fake_sw(&f), 0x00);
    assert_int_equal(r.out.events, HX_402_EV_FAULT);
    fake_apply(&f, r.out.controlword);
    assert_int_equal(run_to(&r, &f, HX_402_OPERATION_ENABLED, 20), 6);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_decode_all_statuswords),
    cmocka_unit_test(test_decode_examples),
    cmocka_unit_test(test_enable_cst),
    cmocka_unit_test(test_disable_transitions),
    cmocka_unit_test(test_quick_stop_from_enabled),
    cmocka_unit_test(test_quick_stop_below_enabled),
    cmocka_unit_test(test_request_rejects),
    cmocka_unit_test(test_fault_and_reset_edge),
    cmocka_unit_test(test_fault_at_start),
    cmocka_unit_test(test_fault_reset_timeout_edge),
    cmocka_unit_test(test_transition_timeout_edge),
    cmocka_unit_test(test_timeout_restarts_per_transition),
    cmocka_unit_test(test_stop_timeout_keeps_the_stop),
    cmocka_unit_test(test_mode_gate),
    cmocka_unit_test(test_mode_timeout_edge),
    cmocka_unit_test(test_set_mode_needs_new_confirmation),
    cmocka_unit_test(test_targets_follow_actual_until_enabled),
    cmocka_unit_test(test_unexpected_drop),
    cmocka_unit_test(test_unexpected_drop_while_waiting_for_mode),
    cmocka_unit_test(test_uncommanded_enable_without_mode),
    cmocka_unit_test(test_fake_drive_tour),
};
HX_TEST_MAIN("co_402", tests)
