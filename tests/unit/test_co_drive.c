/*
 * A whole drive node against this project's master objects, frames looped
 * in-process: co_boot (with its SDO client and PDO configurator) boots it,
 * co_sync/co_pdo/co_402 bring it to Operation enabled in CST, a fault is
 * seen as an EMCY and a Fault state, and wrong-order remaps over SDO get
 * the CiA 301 abort codes.  Expected values come from the EDS
 * (sim/hexavis-drive.eds) and from the CiA 301/402 tables, not from the
 * drive's code.
 */
#include "hx_test.h"

#include <string.h>

#include "hexavis/co_402.h"
#include "hexavis/co_boot.h"
#include "hexavis/co_drive.h"
#include "hexavis/co_emcy.h"
#include "hexavis/co_nmt.h"
#include "hexavis/co_pdo.h"
#include "hexavis/co_sdo.h"
#include "hexavis/co_sync.h"
#include "hexavis/status.h"

#define NODE 3u
#define MS 1000000ull
#define US 1000ull

typedef struct rig {
    hx_drive d;
    hx_sdo_client sdo;
    hx_boot boot;
    hx_boot_config bc;
    hx_sync sync;
    hx_pdo_rx tpdo1;
    hx_402 m402;
    uint64_t t;
    /* what the master saw */
    hx_emcy_msg emcy[8];
    size_t n_emcy;
    unsigned heartbeats, bootups, tpdos;
    uint64_t last_hb_ns;
} rig;

static void deliver_to_master(rig *r, const hx_can_frame *f)
{
    uint8_t node;
    hx_nmt_state st;
    if (hx_nmt_is_bootup(f, &node)) {
        r->bootups++;
        hx_boot_rx(&r->boot, f);
        return;
    }
    if (hx_nmt_heartbeat_decode(f, &node, &st) == HX_OK) {
        r->heartbeats++;
        r->last_hb_ns = r->t;
        return;
    }
    if (hx_emcy_is_emcy(f)) {
        assert_true(r->n_emcy < 8);
        assert_int_equal(hx_emcy_decode(f, &r->emcy[r->n_emcy]), HX_OK);
        r->n_emcy++;
        return;
    }
    if (hx_pdo_rx_receive(&r->tpdo1, f)) {
        r->tpdos++;
        return;
    }
    hx_sdo_client_rx(&r->sdo, f);
}

static void drive_step(rig *r)
{
    hx_can_frame tx[HX_DRIVE_TX_MAX];
    size_t n;
    assert_int_equal(hx_drive_process(&r->d, r->t, tx, HX_DRIVE_TX_MAX, &n), HX_OK);
    for (size_t i = 0; i < n; i++)
        deliver_to_master(r, &tx[i]);
}

static void to_drive(rig *r, const hx_can_frame *f)
{
    assert_true(hx_drive_rx(&r->d, f));
}

static void rig_init(rig *r)
{
    memset(r, 0, sizeof *r);
    hx_drive_config dc = hx_drive_default_config(NODE);
    assert_int_equal(hx_drive_init(&r->d, &dc), HX_OK);
    hx_sdo_client_config sc = hx_sdo_client_default_config(NODE);
    assert_int_equal(hx_sdo_client_init(&r->sdo, &sc), HX_OK);
    r->bc = hx_boot_default_config(NODE);
    r->bc.vendor_id = 0x48455841u;   /* EDS VendorNumber */
    r->bc.product_code = 0x00010402u; /* EDS ProductNumber */
    assert_int_equal(hx_boot_init(&r->boot, &r->bc, &r->sdo), HX_OK);
    r->t = 10000 * MS;
}

static int boot(rig *r)
{
    hx_can_frame f;
    bool ready;
    int rc = HX_EBUSY;
    assert_int_equal(hx_boot_start(&r->boot), HX_OK);
    for (int i = 0; i < 5000 && rc == HX_EBUSY; i++) {
        rc = hx_boot_process(&r->boot, r->t, &f, &ready);
        if (ready)
            to_drive(r, &f);
        drive_step(r);
        r->t += MS;
    }
    return rc;
}

/* One SDO transfer of the master's client against the drive. */
static int sdo_run(rig *r)
{
    hx_can_frame f;
    bool ready;
    int rc = HX_EBUSY;
    for (int i = 0; i < 200 && rc == HX_EBUSY; i++) {
        rc = hx_sdo_client_process(&r->sdo, r->t, &f, &ready);
        if (ready)
            to_drive(r, &f);
        drive_step(r);
        r->t += MS;
    }
    return rc;
}

static uint32_t sdo_abort(const rig *r)
{
    hx_sdo_client_result res;
    hx_sdo_client_result_get(&r->sdo, &res);
    return res.abort_code;
}

static uint32_t dl32(rig *r, uint16_t i, uint8_t s, uint32_t v)
{
    assert_int_equal(hx_sdo_client_download_u32(&r->sdo, i, s, v), HX_OK);
    return sdo_run(r) == HX_OK ? 0 : sdo_abort(r);
}

static uint32_t dl8(rig *r, uint16_t i, uint8_t s, uint8_t v)
{
    assert_int_equal(hx_sdo_client_download_u8(&r->sdo, i, s, v), HX_OK);
    return sdo_run(r) == HX_OK ? 0 : sdo_abort(r);
}

static void cyclic_init(rig *r)
{
    hx_sync_config sc = hx_sync_default_config();
    sc.period_us = 2000;
    assert_int_equal(hx_sync_init(&r->sync, &sc), HX_OK);
    assert_int_equal(hx_sync_start(&r->sync, r->t), HX_OK);
    hx_pdo_rx_config pc = hx_pdo_rx_default_config();
    pc.cob_id = 0x183;
    pc.map = r->bc.pdos[HX_BOOT_PDO_TPDO1].map;
    assert_int_equal(hx_pdo_rx_init(&r->tpdo1, &pc), HX_OK);
    hx_402_config mc = hx_402_default_config();
    assert_int_equal(hx_402_init(&r->m402, &mc), HX_OK);
    hx_402_mode_display(&r->m402, hx_boot_mode_display(&r->boot));
}

/* One 2 ms cycle: SYNC, the drive's TPDOs, the master's 402 step, RPDO1. */
static hx_402_output cycle(rig *r, hx_402_output *out)
{
    hx_can_frame f;
    hx_pdo_rx_report rep;
    int64_t v[2];
    assert_true(hx_sync_process(&r->sync, r->t, &f));
    to_drive(r, &f);
    hx_pdo_rx_sync(&r->tpdo1, r->t);
    drive_step(r);
    r->t += 500 * US;
    hx_pdo_rx_process(&r->tpdo1, r->t, &rep);
    if (rep.events & HX_PDO_RX_NEW_DATA)
        hx_402_feedback(&r->m402, (uint16_t)r->tpdo1.values[0], (int32_t)r->tpdo1.values[1]);
    hx_402_process(&r->m402, r->t, out);
    v[0] = out->controlword;
    v[1] = out->target_torque;
    assert_int_equal(hx_pdo_frame_pack(0x203, &r->bc.pdos[HX_BOOT_PDO_RPDO1].map, v, &f), HX_OK);
    to_drive(r, &f);
    r->t += 1500 * US;
    return *out;
}

static void test_boot_sequence(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    drive_step(&r); /* power on: the first boot-up, before the master starts */
    assert_int_equal(r.bootups, 1u);
    assert_int_equal(boot(&r), HX_OK);
    hx_boot_identity id = hx_boot_identity_get(&r.boot);
    assert_int_equal(id.device_type, 0x00020192u);
    assert_int_equal(id.vendor_id, 0x48455841u);
    assert_int_equal(id.product_code, 0x00010402u);
    assert_int_equal(id.revision, 0x00010000u);
    assert_int_equal(id.serial, 0x20250001u);
    assert_int_equal(hx_boot_mode_display(&r.boot), 10);
    /* the power-on boot-up, then the one after the reset communication */
    assert_int_equal(r.bootups, 2u);
    /* the NMT start went out last: one more drive step applies it */
    drive_step(&r);
    assert_int_equal(hx_drive_nmt_state(&r.d), HX_NMT_STATE_OPERATIONAL);
    /* heartbeat 100 ms as co_boot wrote it to 0x1017 */
    unsigned hb = r.heartbeats;
    for (int i = 0; i < 250; i++) {
        r.t += MS;
        drive_step(&r);
    }
    assert_true(r.heartbeats - hb >= 2u);
    uint64_t before = r.last_hb_ns;
    for (int i = 0; i < 100; i++) {
        r.t += MS;
        drive_step(&r);
    }
    assert_int_equal(r.last_hb_ns - before, 100 * MS);
}

static void test_bring_up_cst_and_fault(void **state)
{
    (void)state;
    rig r;
    hx_402_output out;
    bool enabled = false;
    rig_init(&r);
    assert_int_equal(boot(&r), HX_OK);
    drive_step(&r);
    cyclic_init(&r);
    assert_int_equal(hx_402_request(&r.m402, HX_402_OPERATION_ENABLED), HX_OK);
    for (int i = 0; i < 50 && !enabled; i++) {
        cycle(&r, &out);
        assert_int_equal(out.events & (HX_402_EV_TIMEOUT | HX_402_EV_FAULT), 0);
        enabled = (out.events & HX_402_EV_ENABLED) != 0;
    }
    assert_true(enabled);
    assert_int_equal(out.state, HX_402_OPERATION_ENABLED);
    assert_int_equal(hx_402_drive_state(hx_drive_axis(&r.d)), HX_402_OPERATION_ENABLED);
    /* statusword: 0x27 OE | 0x10 voltage | 0x200 remote | 0x1000 following |
     * 0x400 target reached (torque 0 commanded, 0 actual) */
    assert_int_equal(r.tpdo1.values[0], 0x1637);

    /* A torque setpoint reaches the physics one SYNC after it was sent. */
    assert_int_equal(hx_402_set_targets(&r.m402, 150, 0), HX_OK);
    cycle(&r, &out);
    assert_int_equal(out.target_torque, 150);
    assert_int_equal(hx_402_drive_torque_cmd(hx_drive_axis(&r.d)), 0);
    hx_402_set_targets(&r.m402, 150, 0);
    cycle(&r, &out);
    assert_int_equal(hx_402_drive_torque_cmd(hx_drive_axis(&r.d)), 150);
    /* more than 0x6072 = 3000 per mille is clamped, internal limit shown */
    hx_402_set_targets(&r.m402, 3500, 0);
    cycle(&r, &out);
    hx_402_set_targets(&r.m402, 3500, 0);
    hx_402_drive_set_actual(hx_drive_axis(&r.d), 1234, 0, 100);
    cycle(&r, &out);
    assert_int_equal(hx_402_drive_torque_cmd(hx_drive_axis(&r.d)), 3000);
    hx_402_set_targets(&r.m402, 3500, 0);
    cycle(&r, &out);
    assert_int_equal(r.tpdo1.values[0] & 0x0800, 0x0800);
    assert_int_equal(r.tpdo1.values[1], 1234);
    assert_int_equal(r.tpdo1.values[2], 100);

    /* Fault: EMCY 0x083 with 0x2310 and register 0x03 (generic + current),
     * then Fault in the statusword, torque off. */
    r.n_emcy = 0;
    assert_int_equal(hx_402_drive_fault(hx_drive_axis(&r.d), 0x2310), HX_OK);
    bool fault_seen = false;
    for (int i = 0; i < 5; i++) {
        cycle(&r, &out);
        fault_seen |= (out.events & HX_402_EV_FAULT) != 0;
    }
    assert_int_equal(r.n_emcy, 1u);
    assert_int_equal(r.emcy[0].node_id, NODE);
    assert_int_equal(r.emcy[0].error_code, 0x2310);
    assert_int_equal(r.emcy[0].error_register, 0x03);
    assert_true(fault_seen);
    assert_int_equal(out.state, HX_402_FAULT);
    assert_int_equal(hx_402_drive_torque_cmd(hx_drive_axis(&r.d)), 0);
    int64_t reg;
    assert_int_equal(hx_od_read_int(hx_drive_od(&r.d), 0x1001, 0, &reg), 0u);
    assert_int_equal(reg, 0x03);

    /* The master's fault reset brings it back; EMCY 0x0000 error reset. */
    assert_int_equal(hx_402_request(&r.m402, HX_402_OPERATION_ENABLED), HX_OK);
    enabled = false;
    for (int i = 0; i < 50 && !enabled; i++) {
        cycle(&r, &out);
        enabled = (out.events & HX_402_EV_ENABLED) != 0;
    }
    assert_true(enabled);
    assert_int_equal(r.n_emcy, 2u);
    assert_int_equal(r.emcy[1].error_code, 0x0000);
    assert_int_equal(r.emcy[1].error_register, 0x00);
}

static void test_sdo_objects(void **state)
{
    (void)state;
    rig r;
    char name[32];
    uint8_t data[50], back[64];
    uint32_t v;
    hx_sdo_client_result res;
    rig_init(&r);
    drive_step(&r); /* boot-up: pre-operational */
    memset(name, 0, sizeof name);
    assert_int_equal(hx_sdo_client_upload(&r.sdo, 0x1008, 0, name, sizeof name), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    assert_string_equal(name, "hexavis virtual drive");
    for (unsigned i = 0; i < sizeof data; i++)
        data[i] = (uint8_t)(i * 7u);
    assert_int_equal(hx_sdo_client_download(&r.sdo, 0x2000, 0, data, sizeof data), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    assert_int_equal(hx_sdo_client_upload(&r.sdo, 0x2000, 0, back, sizeof back), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_result_get(&r.sdo, &res);
    assert_int_equal(res.size, sizeof data);
    assert_memory_equal(back, data, sizeof data);
    /* EDS defaults */
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1800, 1), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_value_u32(&r.sdo, &v);
    assert_int_equal(v, 0x183u);
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1801, 1), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_value_u32(&r.sdo, &v);
    assert_int_equal(v, 0x80000283u);
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1A00, 2), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_value_u32(&r.sdo, &v);
    assert_int_equal(v, 0x60640020u);
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x6041, 0), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    uint16_t sw;
    hx_sdo_client_value_u16(&r.sdo, &sw);
    assert_int_equal(sw, 0x0250); /* EDS default: switch on disabled */
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x6502, 0), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_value_u32(&r.sdo, &v);
    assert_int_equal(v, 0x280u);
    /* 0x1400 has sub 0, 1, 2, 5 only */
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1400, 3), HX_OK);
    assert_int_equal(sdo_run(&r), HX_EPROTO);
    assert_int_equal(sdo_abort(&r), 0x06090011u);
    /* unsupported mode of operation */
    assert_int_equal(hx_sdo_client_download_i8(&r.sdo, 0x6060, 0, 1), HX_OK);
    assert_int_equal(sdo_run(&r), HX_EPROTO);
    assert_int_equal(sdo_abort(&r), 0x06090030u);
    /* 0x1000 is read-only */
    assert_int_equal(dl32(&r, 0x1000, 0, 0), 0x06010002u);

    /* SYNC and EMCY COB-IDs (CiA 301 §7.3.5, §7.5.2.5, §7.5.2.17): no
     * restricted CAN-ID (0x000-0x07F, 0x101-0x180, 0x581-0x5FF, 0x601-0x67F,
     * 0x6E0-0x6FF, 0x701-0x7FF); the EMCY's only while it does not exist */
    static const uint32_t restricted[] = {0x000, 0x07F, 0x101, 0x180, 0x581, 0x5FF,
                                          0x601, 0x67F, 0x6E0, 0x6FF, 0x701, 0x7FF};
    for (unsigned k = 0; k < sizeof restricted / sizeof restricted[0]; k++) {
        assert_int_equal(dl32(&r, 0x1005, 0, restricted[k]), 0x06090030u);
        assert_int_equal(dl32(&r, 0x1014, 0, 0x80000000u | restricted[k]), 0);
        assert_int_equal(dl32(&r, 0x1014, 0, restricted[k]), 0x06090030u);
    }
    assert_int_equal(dl32(&r, 0x1005, 0, 0x081), 0);
    assert_int_equal(dl32(&r, 0x1005, 0, 0x080), 0);
    assert_int_equal(dl32(&r, 0x1014, 0, 0x80000000u | 0x0A0), 0); /* not existing: any id */
    assert_int_equal(dl32(&r, 0x1014, 0, 0x0A0), 0);                /* made to exist */
    assert_int_equal(dl32(&r, 0x1014, 0, 0x0A1), 0x06090030u);      /* changed while it exists */
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1014, 0), HX_OK);
    assert_int_equal(sdo_run(&r), HX_OK);
    hx_sdo_client_value_u32(&r.sdo, &v);
    assert_int_equal(v, 0x0A0u);
    assert_int_equal(dl32(&r, 0x1014, 0, 0x0A0), 0); /* the same id again */
}

static void test_remap_rules(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    drive_step(&r);
    /* mapping of a valid PDO cannot change */
    assert_int_equal(dl8(&r, 0x1A00, 0, 0), 0x06010000u);
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x60410010u), 0x06010000u);
    /* a valid PDO keeps its identifier */
    assert_int_equal(dl32(&r, 0x1800, 1, 0x184u), 0x06090030u);
    /* the transmission type may change at any time; RTR-only types not */
    assert_int_equal(dl8(&r, 0x1800, 2, 2), 0u);
    assert_int_equal(dl8(&r, 0x1800, 2, 0xFC), 0x06090030u);
    assert_int_equal(dl8(&r, 0x1800, 2, 0xF1), 0x06090030u);
    /* destroy TPDO1: then entries only after sub0 = 0 */
    assert_int_equal(dl32(&r, 0x1800, 1, 0x80000183u), 0u);
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x60410010u), 0x06010000u);
    assert_int_equal(dl8(&r, 0x1A00, 0, 0), 0u);
    /* entries: existing, mappable, right length */
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x99990010u), 0x06020000u);
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x60410510u), 0x06090011u);
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x10000020u), 0x06040041u); /* 0x1000 not mappable */
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x60410020u), 0x06040041u); /* 16-bit object as 32 */
    /* enabling with no mapping is refused */
    assert_int_equal(dl32(&r, 0x1800, 1, 0x183u), 0x06090030u);
    /* three 32-bit objects: 96 bits > 64 */
    assert_int_equal(dl32(&r, 0x1A00, 1, 0x60640020u), 0u);
    assert_int_equal(dl32(&r, 0x1A00, 2, 0x606C0020u), 0u);
    assert_int_equal(dl32(&r, 0x1A00, 3, 0x607A0020u), 0u);
    assert_int_equal(dl8(&r, 0x1A00, 0, 3), 0x06040042u);
    assert_int_equal(dl8(&r, 0x1A00, 0, 9), 0x06040042u);
    /* sub0 = 4 counts an empty entry 4 */
    assert_int_equal(dl8(&r, 0x1A00, 0, 4), 0x06040041u);
    assert_int_equal(dl8(&r, 0x1A00, 0, 2), 0u);
    assert_int_equal(dl32(&r, 0x1800, 1, 0x183u), 0u);
    /* RPDO direction: a read-only object cannot be received */
    assert_int_equal(dl32(&r, 0x1400, 1, 0x80000203u), 0u);
    assert_int_equal(dl8(&r, 0x1600, 0, 0), 0u);
    assert_int_equal(dl32(&r, 0x1600, 1, 0x60410010u), 0x06040041u);
    assert_int_equal(dl32(&r, 0x1600, 1, 0x60400010u), 0u);
    /* restricted identifier 0x7E5 (LSS) cannot be used */
    assert_int_equal(dl8(&r, 0x1600, 0, 1), 0u);
    assert_int_equal(dl32(&r, 0x1400, 1, 0x7E5u), 0x06090030u);
    assert_int_equal(dl32(&r, 0x1400, 1, 0x203u), 0u);
}

static void test_remapped_tpdo_on_sync(void **state)
{
    (void)state;
    rig r;
    hx_pdo_configurator pc;
    hx_pdo_param p;
    hx_can_frame f, tx[HX_DRIVE_TX_MAX];
    bool ready;
    size_t n;
    int rc = HX_EBUSY;
    rig_init(&r);
    drive_step(&r);
    /* TPDO2 = 0x6041 + 0x606C, every 2nd SYNC, with the master's configurator */
    memset(&p, 0, sizeof p);
    p.dir = HX_PDO_TPDO;
    p.num = 2;
    p.cob_id = 0x283;
    p.transmission_type = 2;
    p.enabled = true;
    p.map.count = 2;
    p.map.entry[0] = (hx_pdo_entry){0x6041, 0, 16, false};
    p.map.entry[1] = (hx_pdo_entry){0x606C, 0, 32, true};
    assert_int_equal(hx_pdo_configurator_start(&pc, &r.sdo, &p), HX_OK);
    for (int i = 0; i < 200 && rc == HX_EBUSY; i++) {
        rc = hx_pdo_configurator_process(&pc, r.t, &f, &ready);
        if (ready)
            to_drive(&r, &f);
        drive_step(&r);
        r.t += MS;
    }
    assert_int_equal(rc, HX_OK);
    /* start the node */
    hx_nmt_encode(HX_NMT_CMD_START, NODE, &f);
    to_drive(&r, &f);
    hx_402_drive_set_actual(hx_drive_axis(&r.d), 0, -5000, 0);
    assert_int_equal(hx_drive_process(&r.d, r.t, tx, HX_DRIVE_TX_MAX, &n), HX_OK);
    unsigned seen = 0;
    for (int s = 1; s <= 4; s++) {
        hx_co_frame_init(&f, 0x080, 0);
        to_drive(&r, &f);
        r.t += 2 * MS;
        assert_int_equal(hx_drive_process(&r.d, r.t, tx, HX_DRIVE_TX_MAX, &n), HX_OK);
        for (size_t i = 0; i < n; i++) {
            if (tx[i].id != 0x283)
                continue;
            seen++;
            assert_int_equal(s % 2, 0); /* SYNC 2 and 4 */
            assert_int_equal(tx[i].dlc, 6);
            /* statusword 0x0250 (switch on disabled), velocity -5000 = 0xFFFFEC78 */
            assert_memory_equal(tx[i].data, ((const uint8_t[]){0x50, 0x02, 0x78, 0xEC, 0xFF, 0xFF}), 6);
        }
    }
    assert_int_equal(seen, 2u);
}

static void test_states_gate_services(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f, tx[HX_DRIVE_TX_MAX];
    size_t n;
    rig_init(&r);
    drive_step(&r);
    /* stopped: no SDO answer */
    hx_nmt_encode(HX_NMT_CMD_STOP, NODE, &f);
    to_drive(&r, &f);
    drive_step(&r);
    assert_int_equal(hx_drive_nmt_state(&r.d), HX_NMT_STATE_STOPPED);
    assert_int_equal(hx_sdo_client_upload_value(&r.sdo, 0x1000, 0), HX_OK);
    hx_sdo_client_config sc = hx_sdo_client_default_config(NODE);
    (void)sc;
    int rc = HX_EBUSY;
    bool ready;
    for (int i = 0; i < 600 && rc == HX_EBUSY; i++) {
        rc = hx_sdo_client_process(&r.sdo, r.t, &f, &ready);
        if (ready)
            hx_drive_rx(&r.d, &f);
        drive_step(&r);
        r.t += MS;
    }
    assert_int_equal(rc, HX_ETIMEOUT);
    /* pre-operational: SDO yes, TPDO on SYNC no */
    hx_nmt_encode(HX_NMT_CMD_ENTER_PREOP, 0, &f);
    to_drive(&r, &f);
    drive_step(&r);
    assert_int_equal(hx_drive_nmt_state(&r.d), HX_NMT_STATE_PREOPERATIONAL);
    hx_co_frame_init(&f, 0x080, 0);
    to_drive(&r, &f);
    assert_int_equal(hx_drive_process(&r.d, r.t, tx, HX_DRIVE_TX_MAX, &n), HX_OK);
    for (size_t i = 0; i < n; i++)
        assert_int_not_equal(tx[i].id, 0x183u);
    /* reset node: boot-up, pre-operational, defaults back */
    hx_drive_axis(&r.d)->max_torque = 5;
    hx_nmt_encode(HX_NMT_CMD_RESET_NODE, NODE, &f);
    to_drive(&r, &f);
    assert_int_equal(hx_drive_process(&r.d, r.t, tx, HX_DRIVE_TX_MAX, &n), HX_OK);
    assert_true(n >= 1);
    assert_int_equal(tx[0].id, 0x703u);
    assert_int_equal(tx[0].dlc, 1);
    assert_int_equal(tx[0].data[0], 0x00);
    assert_int_equal(hx_drive_axis(&r.d)->max_torque, 3000);
    assert_int_equal(hx_drive_process(&r.d, r.t, tx, 2, &n), HX_ENOSPC);
}

static uint8_t read_error_register(rig *r)
{
    uint8_t v = 0xFF;
    assert_int_equal(hx_sdo_client_upload_value(&r->sdo, 0x1001, 0), HX_OK);
    assert_int_equal(sdo_run(r), HX_OK);
    assert_int_equal(hx_sdo_client_value_u8(&r->sdo, &v), HX_OK);
    return v;
}

static void rpdo1(rig *r, uint8_t dlc)
{
    hx_can_frame f;
    hx_co_frame_init(&f, 0x200u + NODE, dlc);
    to_drive(r, &f);
}

/* RPDO1 maps 0x6040 and 0x6071 (EDS 0x1600): 4 bytes.  Length errors are
 * CiA 301 EMCYs 0x8210/0x8220 with error register bits generic (0x01) and
 * communication (0x10); none in pre-operational, where PDOs do not exist;
 * when the right length comes back, 0x1001 clears and EMCY 0x0000 says so. */
static void test_rpdo_length_emcy(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    drive_step(&r); /* boot-up: pre-operational */
    rpdo1(&r, 3);
    drive_step(&r);
    assert_int_equal(r.n_emcy, 0u);
    assert_int_equal(read_error_register(&r), 0x00);

    hx_nmt_encode(HX_NMT_CMD_START, NODE, &f);
    to_drive(&r, &f);
    drive_step(&r);
    assert_int_equal(hx_drive_nmt_state(&r.d), HX_NMT_STATE_OPERATIONAL);
    rpdo1(&r, 3);
    drive_step(&r);
    assert_int_equal(r.n_emcy, 1u);
    assert_int_equal(r.emcy[0].error_code, 0x8210);
    assert_int_equal(r.emcy[0].error_register, 0x11);
    assert_int_equal(read_error_register(&r), 0x11);
    rpdo1(&r, 5);
    drive_step(&r);
    assert_int_equal(r.n_emcy, 2u);
    assert_int_equal(r.emcy[1].error_code, 0x8220);
    assert_int_equal(r.emcy[1].error_register, 0x11);
    rpdo1(&r, 4);
    drive_step(&r);
    assert_int_equal(r.n_emcy, 3u);
    assert_int_equal(r.emcy[2].error_code, 0x0000);
    assert_int_equal(r.emcy[2].error_register, 0x00);
    assert_int_equal(read_error_register(&r), 0x00);
    rpdo1(&r, 4);
    drive_step(&r);
    assert_int_equal(r.n_emcy, 3u);
}

static void test_init_rejects(void **state)
{
    (void)state;
    hx_drive d;
    hx_drive_config c = hx_drive_default_config(0);
    assert_int_equal(hx_drive_init(&d, &c), HX_EINVAL);
    c = hx_drive_default_config(3);
    c.pdo.node_id = 4;
    assert_int_equal(hx_drive_init(&d, &c), HX_EINVAL);
    assert_int_equal(hx_drive_init(NULL, &c), HX_EINVAL);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_boot_sequence),
    cmocka_unit_test(test_bring_up_cst_and_fault),
    cmocka_unit_test(test_sdo_objects),
    cmocka_unit_test(test_remap_rules),
    cmocka_unit_test(test_remapped_tpdo_on_sync),
    cmocka_unit_test(test_states_gate_services),
    cmocka_unit_test(test_rpdo_length_emcy),
    cmocka_unit_test(test_init_rejects),
};

HX_TEST_MAIN("co_drive", tests)
