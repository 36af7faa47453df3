/* hexa-ctl's stop of the drives (apps/hexa-ctl-src/stop.h) without a bus:
 * which stop a run's end calls for, the states that confirm each, when a
 * stop is over (never in bus-off; a drive that went silent only once its
 * stop went out), and errors reported once per cause. */
#include "hx_test.h"

#include "../../apps/hexa-ctl-src/stop.h"

#include <errno.h>

/* Disable operation only for a trajectory done with nothing else: a fault
 * or a signal, with it or after it, makes the stop a quick stop. */
static void disable_only_when_done_and_nothing_else(void **state)
{
    (void)state;
    assert_int_equal(ctl_stop_choose(true, false, false), CTL_STOP_DISABLE);
    assert_int_equal(ctl_stop_choose(true, true, false), CTL_STOP_QUICK);
    assert_int_equal(ctl_stop_choose(true, false, true), CTL_STOP_QUICK);
    assert_int_equal(ctl_stop_choose(false, true, false), CTL_STOP_QUICK);
    assert_int_equal(ctl_stop_choose(false, false, true), CTL_STOP_QUICK);
    assert_int_equal(ctl_stop_choose(false, false, false), CTL_STOP_QUICK);
}

static void states_that_confirm(void **state)
{
    (void)state;
    static const struct { hx_402_state s; bool disable, quick; } t[] = {
        {HX_402_UNKNOWN, false, false},
        {HX_402_NOT_READY_TO_SWITCH_ON, false, false},
        {HX_402_SWITCH_ON_DISABLED, true, true},
        {HX_402_READY_TO_SWITCH_ON, true, true},
        {HX_402_SWITCHED_ON, true, false}, /* operation disabled, still switched on */
        {HX_402_OPERATION_ENABLED, false, false},
        {HX_402_QUICK_STOP_ACTIVE, false, true},
        {HX_402_FAULT_REACTION_ACTIVE, false, false},
        {HX_402_FAULT, true, true},
    };
    for (size_t k = 0; k < sizeof t / sizeof t[0]; k++) {
        if (ctl_stop_confirms(CTL_STOP_DISABLE, t[k].s) != t[k].disable)
            fail_msg("disable, %s", hx_402_state_str(t[k].s));
        if (ctl_stop_confirms(CTL_STOP_QUICK, t[k].s) != t[k].quick)
            fail_msg("quick stop, %s", hx_402_state_str(t[k].s));
    }
}

static void all(ctl_stop_drive *d, hx_402_state s, bool gone, unsigned sent)
{
    for (int i = 0; i < 6; i++)
        d[i] = (ctl_stop_drive){s, gone, sent};
}

/* In bus-off every TPDO is missing and every RPDO fails: the drives are
 * gone from view but were never told; nothing settles until they confirm
 * after the bus is back. */
static void bus_off_never_settles(void **state)
{
    (void)state;
    ctl_stop_drive d[6];
    unsigned un = 0;
    all(d, HX_402_OPERATION_ENABLED, true, 0);
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, true, d, 6, &un));
    assert_int_equal(un, 0x3F);
    /* the bus is back, the stop went out once: they had no SYNC to answer */
    all(d, HX_402_OPERATION_ENABLED, true, 1);
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    /* even drives seen stopped do not end it while the bus is off */
    all(d, HX_402_QUICK_STOP_ACTIVE, false, 5);
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, true, d, 6, &un));
    assert_true(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    assert_int_equal(un, 0);
}

/* A drive still answering is waited for until it confirms; one silent after
 * its stop went out twice is not waited for, but named unconfirmed. */
static void silent_drive_is_unconfirmed(void **state)
{
    (void)state;
    ctl_stop_drive d[6];
    unsigned un = 0;
    all(d, HX_402_QUICK_STOP_ACTIVE, false, 3);
    d[2] = (ctl_stop_drive){HX_402_OPERATION_ENABLED, false, 3};
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    assert_int_equal(un, 1u << 2);
    d[2].gone = true;
    assert_true(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    assert_int_equal(un, 1u << 2);
    d[2].sent = 1;
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    /* last seen stopped, then silent: confirmed */
    d[2] = (ctl_stop_drive){HX_402_SWITCH_ON_DISABLED, true, 0};
    assert_true(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    assert_int_equal(un, 0);
}

/* A disable turned into a quick stop: Switched on no longer confirms. */
static void quick_stop_after_disable_needs_its_states(void **state)
{
    (void)state;
    ctl_stop_drive d[6];
    unsigned un = 0;
    all(d, HX_402_SWITCHED_ON, false, 2);
    assert_true(ctl_stop_settled(CTL_STOP_DISABLE, false, d, 6, &un));
    assert_false(ctl_stop_settled(CTL_STOP_QUICK, false, d, 6, &un));
    assert_int_equal(un, 0x3F);
    all(d, HX_402_QUICK_STOP_ACTIVE, false, 2);
    assert_false(ctl_stop_settled(CTL_STOP_DISABLE, false, d, 6, &un));
}

static void causes_reported_once(void **state)
{
    (void)state;
    ctl_causes c = {0};
    assert_true(ctl_causes_add(&c, -ENETDOWN));
    for (int k = 0; k < 6; k++)
        assert_false(ctl_causes_add(&c, -ENETDOWN));
    assert_true(ctl_causes_add(&c, -ENOBUFS));
    assert_false(ctl_causes_add(&c, -ENETDOWN));
    assert_int_equal(c.n, 2);
    assert_int_equal(c.count[0], 8);
    assert_int_equal(c.count[1], 1);
    for (int k = 0; k < CTL_CAUSES_MAX - 2; k++)
        assert_true(ctl_causes_add(&c, 1000 + k));
    assert_false(ctl_causes_add(&c, 2000));
    assert_false(ctl_causes_add(&c, 2001));
    assert_int_equal(c.others, 2);
    assert_int_equal(c.n, CTL_CAUSES_MAX);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(disable_only_when_done_and_nothing_else),
    cmocka_unit_test(states_that_confirm),
    cmocka_unit_test(bus_off_never_settles),
    cmocka_unit_test(silent_drive_is_unconfirmed),
    cmocka_unit_test(quick_stop_after_disable_needs_its_states),
    cmocka_unit_test(causes_reported_once),
};

HX_TEST_MAIN("ctl_stop", tests)
