/* What hexa-sim's injected faults do to a node's frames (sim/node_fault.h):
 * no-heartbeat drops the heartbeats but not the boot-up, and sdo-abort
 * answers as an SDO server would, only where CiA 301 allows SDO. */
#include "hx_test.h"

#include "node_fault.h"

#include "hexavis/co_common.h"

static hx_can_frame frame(uint32_t id, uint8_t dlc, const uint8_t *data)
{
    hx_can_frame f;
    hx_co_frame_init(&f, id, dlc);
    memcpy(f.data, data, dlc);
    return f;
}

static void heartbeats_not_the_boot_up(void **state)
{
    (void)state;
    /* node 3: 0x703 with its NMT state: stopped, operational, pre-operational */
    const uint8_t states[] = {0x04, 0x05, 0x7F};
    for (size_t i = 0; i < sizeof states; i++) {
        hx_can_frame hb = frame(0x703, 1, &states[i]);
        assert_true(hx_sim_is_heartbeat(&hb, 3));
        assert_false(hx_sim_is_heartbeat(&hb, 4)); /* another node's */
    }
    const uint8_t boot = 0x00;
    hx_can_frame up = frame(0x703, 1, &boot);
    assert_false(hx_sim_is_heartbeat(&up, 3));
    const uint8_t tpdo[2] = {0x05, 0x00};
    hx_can_frame other = frame(0x183, 2, tpdo);
    assert_false(hx_sim_is_heartbeat(&other, 3));
}

/* An upload request of 0x1000:00 to node 2 */
static const uint8_t upload_1000[8] = {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0};

static void sdo_abort_where_sdo_is_allowed(void **state)
{
    (void)state;
    const hx_can_frame req = frame(0x602, 8, upload_1000);
    const hx_nmt_state with_sdo[] = {HX_NMT_STATE_PREOPERATIONAL, HX_NMT_STATE_OPERATIONAL};
    for (size_t i = 0; i < 2; i++) {
        hx_can_frame r;
        assert_true(hx_sim_sdo_abort_reply(&req, 2, with_sdo[i], 0x06020000u, &r));
        assert_int_equal(r.id, 0x582);
        assert_int_equal(r.dlc, 8);
        const uint8_t want[8] = {0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x02, 0x06};
        assert_memory_equal(r.data, want, 8);
    }
    /* CiA 301: no SDO in stopped (nor while initialising) */
    hx_can_frame r;
    assert_false(hx_sim_sdo_abort_reply(&req, 2, HX_NMT_STATE_STOPPED, 0x08000000u, &r));
    assert_false(hx_sim_sdo_abort_reply(&req, 2, HX_NMT_STATE_BOOTUP, 0x08000000u, &r));
    /* the client's own abort takes no answer; nor does a frame without a
     * multiplexer */
    const uint8_t abort[8] = {0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x00, 0x08};
    const hx_can_frame client_abort = frame(0x602, 8, abort);
    assert_false(hx_sim_sdo_abort_reply(&client_abort, 2, HX_NMT_STATE_OPERATIONAL,
                                        0x08000000u, &r));
    const hx_can_frame short_req = frame(0x602, 3, upload_1000);
    assert_false(hx_sim_sdo_abort_reply(&short_req, 2, HX_NMT_STATE_OPERATIONAL, 0x08000000u,
                                        &r));
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(heartbeats_not_the_boot_up),
    cmocka_unit_test(sdo_abort_where_sdo_is_allowed),
};

HX_TEST_MAIN("sim_node_fault", tests)
