/*
 * co_busload: worst-case frame bits against the closed forms 55 + 10n
 * (11-bit id) and 80 + 10n (29-bit id) of Davis, Burns, Bril and Lukkien,
 * "CAN schedulability analysis: refuted, revisited and revised" (2007),
 * and the schedule loads worked by hand in docs/can-bus-load.md.
 */
#include "hx_test.h"

#include <math.h>

#include "hexavis/co_busload.h"
#include "hexavis/status.h"

static void test_frame_bits(void **state)
{
    (void)state;
    assert_int_equal(hx_can_frame_worst_bits(0, false), 55);
    assert_int_equal(hx_can_frame_worst_bits(1, false), 65);
    assert_int_equal(hx_can_frame_worst_bits(4, false), 95);
    assert_int_equal(hx_can_frame_worst_bits(6, false), 115);
    assert_int_equal(hx_can_frame_worst_bits(8, false), 135);
    assert_int_equal(hx_can_frame_worst_bits(0, true), 80);
    assert_int_equal(hx_can_frame_worst_bits(8, true), 160);
    assert_int_equal(hx_can_frame_worst_bits(9, false), 0);
}

/* The stuffing bound by a different method: run a bit stuffer over an
 * adversarial bit string in which every data bit repeats the last bit on
 * the wire (stuff bits included), so runs of five form as early as they can. */
static unsigned stuffed_bits_simulated(unsigned nbits)
{
    int last = -1;
    unsigned run = 0, stuff = 0;
    for (unsigned i = 0; i < nbits; i++) {
        int bit = last < 0 ? 0 : last;
        run = bit == last ? run + 1 : 1;
        last = bit;
        if (run == 5) { /* the stuffer inserts the opposite level */
            stuff++;
            last = !last;
            run = 1;
        }
    }
    return stuff;
}

static void test_stuffing_by_simulation(void **state)
{
    (void)state;
    for (unsigned n = 0; n <= 8; n++) {
        unsigned stuffed = 34u + 8u * n; /* SOF .. CRC, 11-bit id */
        unsigned total = stuffed + 13u + stuffed_bits_simulated(stuffed);
        assert_int_equal(hx_can_frame_worst_bits((uint8_t)n, false), total);
        stuffed = 54u + 8u * n;
        total = stuffed + 13u + stuffed_bits_simulated(stuffed);
        assert_int_equal(hx_can_frame_worst_bits((uint8_t)n, true), total);
    }
}

static void test_schedule_cst_500hz(void **state)
{
    (void)state;
    /* SYNC (0 bytes), 6 x RPDO1 (4 bytes), 6 x TPDO1 (8 bytes) at 500 Hz:
     * 55 + 6*95 + 6*135 = 1435 bits per 2 ms cycle = 717500 bit/s. */
    const hx_can_stream s[3] = {
        {0, false, 1, 500.0f}, {4, false, 6, 500.0f}, {8, false, 6, 500.0f}};
    float bps = 0.0f, load = 0.0f;
    assert_int_equal(hx_can_bus_load(s, 3, 1000000u, &bps, &load), HX_OK);
    hx_assert_near(bps, 717500.0, 0.5);
    hx_assert_near(load, 0.7175, 1e-6);
}

static void test_schedule_csp_500hz_overloads(void **state)
{
    (void)state;
    /* CSP adds 6 x RPDO2 (4 bytes): 1435 + 570 = 2005 bits per 2000. */
    const hx_can_stream s[4] = {{0, false, 1, 500.0f}, {4, false, 6, 500.0f},
                                {4, false, 6, 500.0f}, {8, false, 6, 500.0f}};
    float load = 0.0f;
    assert_int_equal(hx_can_bus_load(s, 4, 1000000u, NULL, &load), HX_OK);
    hx_assert_near(load, 1.0025, 1e-6);
    assert_true(load > 1.0f);
}

static void test_schedule_background(void **state)
{
    (void)state;
    /* Heartbeats of 6 drives at 100 ms: 6 * 65 * 10 = 3900 bit/s. */
    const hx_can_stream hb = {1, false, 6, 10.0f};
    float bps = 0.0f, load = 0.0f;
    assert_int_equal(hx_can_bus_load(&hb, 1, 1000000u, &bps, &load), HX_OK);
    hx_assert_near(bps, 3900.0, 1e-3);
    hx_assert_near(load, 0.0039, 1e-7);
    /* At 500 kbit/s the CST schedule is 143.5 %. */
    const hx_can_stream s[3] = {
        {0, false, 1, 500.0f}, {4, false, 6, 500.0f}, {8, false, 6, 500.0f}};
    assert_int_equal(hx_can_bus_load(s, 3, 500000u, NULL, &load), HX_OK);
    hx_assert_near(load, 1.435, 1e-6);
}

static void test_schedule_bad_input(void **state)
{
    (void)state;
    float load;
    hx_can_stream s = {8, false, 1, NAN};
    assert_int_equal(hx_can_bus_load(&s, 1, 1000000u, NULL, &load), HX_ENONFINITE);
    s.rate_hz = INFINITY;
    assert_int_equal(hx_can_bus_load(&s, 1, 1000000u, NULL, &load), HX_ENONFINITE);
    s.rate_hz = 0.0f;
    assert_int_equal(hx_can_bus_load(&s, 1, 1000000u, NULL, &load), HX_EINVAL);
    s.rate_hz = 1.0f;
    s.dlc = 9;
    assert_int_equal(hx_can_bus_load(&s, 1, 1000000u, NULL, &load), HX_EINVAL);
    s.dlc = 8;
    assert_int_equal(hx_can_bus_load(&s, 1, 0, NULL, &load), HX_EINVAL);
    assert_int_equal(hx_can_bus_load(NULL, 1, 1000000u, NULL, &load), HX_EINVAL);
    assert_int_equal(hx_can_bus_load(NULL, 0, 1000000u, NULL, &load), HX_OK);
    hx_assert_near(load, 0.0, 0.0);
    /* A finite rate whose bits per second overflow: 135 bits x 3e38 / s. */
    s.rate_hz = 3e38f;
    float bps = -1.0f;
    load = -1.0f;
    assert_int_equal(hx_can_bus_load(&s, 1, 1000000u, &bps, &load), HX_ENONFINITE);
    assert_true(bps == -1.0f && load == -1.0f);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_frame_bits),
    cmocka_unit_test(test_stuffing_by_simulation),
    cmocka_unit_test(test_schedule_cst_500hz),
    cmocka_unit_test(test_schedule_csp_500hz_overloads),
    cmocka_unit_test(test_schedule_background),
    cmocka_unit_test(test_schedule_bad_input),
};
HX_TEST_MAIN("co_busload", tests)
