/*
 * co_boot against a scripted drive: every frame the master must send and
 * every reply the drive gives is written out by hand from CiA 301 (NMT
 * 000#82 id, boot-up 700+id#00, SDO upload 0x40 -> 0x43/0x4F, download
 * 0x23/0x2B/0x2F -> 0x60, abort 0x80 + code).
 */
#include "hx_test.h"

#include <string.h>

#include "hexavis/co_boot.h"
#include "hexavis/status.h"

#define MS 1000000ull

typedef struct fr {
    uint32_t id;
    uint8_t dlc;
    uint8_t d[8];
} fr;

/* One exchange: what the master sends, and the drive's answer (dlc 0xFF:
 * no answer). */
typedef struct exch {
    fr out;
    fr in;
} exch;

#define NONE {0, 0xFF, {0}}
#define SDO_OUT(...) {0x603, 8, {__VA_ARGS__}}
#define SDO_IN(...) {0x583, 8, {__VA_ARGS__}}
#define DL_OK(lo, hi, sub) SDO_IN(0x60, lo, hi, sub, 0, 0, 0, 0)

/* Node 3 with only TPDO1 to map, heartbeat 100 ms, CST. */
static const exch happy[] = {
    {{0x000, 2, {0x82, 0x03}}, {0x703, 1, {0x00}}},                   /* reset comm, boot-up */
    {SDO_OUT(0x40, 0x00, 0x10, 0x00), SDO_IN(0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00)},
    {SDO_OUT(0x40, 0x18, 0x10, 0x01), SDO_IN(0x43, 0x18, 0x10, 0x01, 0x9A, 0x00, 0x00, 0x00)},
    {SDO_OUT(0x40, 0x18, 0x10, 0x02), SDO_IN(0x43, 0x18, 0x10, 0x02, 0x78, 0x56, 0x34, 0x12)},
    {SDO_OUT(0x40, 0x18, 0x10, 0x03), SDO_IN(0x43, 0x18, 0x10, 0x03, 0x01, 0x00, 0x02, 0x00)},
    {SDO_OUT(0x40, 0x18, 0x10, 0x04), SDO_IN(0x43, 0x18, 0x10, 0x04, 0xEF, 0xBE, 0xAD, 0xDE)},
    /* TPDO1: disable 0x183, type 1, count 0, 3 entries, count 3, enable */
    {SDO_OUT(0x23, 0x00, 0x18, 0x01, 0x83, 0x01, 0x00, 0x80), DL_OK(0x00, 0x18, 0x01)},
    {SDO_OUT(0x2F, 0x00, 0x18, 0x02, 0x01, 0x00, 0x00, 0x00), DL_OK(0x00, 0x18, 0x02)},
    {SDO_OUT(0x2F, 0x00, 0x1A, 0x00, 0x00, 0x00, 0x00, 0x00), DL_OK(0x00, 0x1A, 0x00)},
    {SDO_OUT(0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x41, 0x60), DL_OK(0x00, 0x1A, 0x01)},
    {SDO_OUT(0x23, 0x00, 0x1A, 0x02, 0x20, 0x00, 0x64, 0x60), DL_OK(0x00, 0x1A, 0x02)},
    {SDO_OUT(0x23, 0x00, 0x1A, 0x03, 0x10, 0x00, 0x77, 0x60), DL_OK(0x00, 0x1A, 0x03)},
    {SDO_OUT(0x2F, 0x00, 0x1A, 0x00, 0x03, 0x00, 0x00, 0x00), DL_OK(0x00, 0x1A, 0x00)},
    {SDO_OUT(0x23, 0x00, 0x18, 0x01, 0x83, 0x01, 0x00, 0x00), DL_OK(0x00, 0x18, 0x01)},
    /* heartbeat 100 ms = 0x0064, u16 */
    {SDO_OUT(0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00), DL_OK(0x17, 0x10, 0x00)},
    /* mode CST = 10, i8; read back 0x6061 = 10 */
    {SDO_OUT(0x2F, 0x60, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00), DL_OK(0x60, 0x60, 0x00)},
    {SDO_OUT(0x40, 0x61, 0x60, 0x00), SDO_IN(0x4F, 0x61, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00)},
    {{0x000, 2, {0x01, 0x03}}, NONE},                                 /* start */
};
#define N_HAPPY (sizeof happy / sizeof happy[0])

typedef struct rig {
    hx_sdo_client sdo;
    hx_boot boot;
    uint64_t t;
} rig;

static hx_boot_config small_config(void)
{
    hx_boot_config c = hx_boot_default_config(3);
    c.pdos[0] = c.pdos[HX_BOOT_PDO_TPDO1];
    c.n_pdos = 1;
    return c;
}

static void rig_init(rig *r, const hx_boot_config *c)
{
    hx_sdo_client_config sc = hx_sdo_client_default_config(c->node_id);
    assert_int_equal(hx_sdo_client_init(&r->sdo, &sc), HX_OK);
    assert_int_equal(hx_boot_init(&r->boot, c, &r->sdo), HX_OK);
    assert_int_equal(hx_boot_start(&r->boot), HX_OK);
    r->t = 5000 * MS;
}

static void feed(rig *r, const fr *f)
{
    hx_can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.id = f->id;
    cf.dlc = f->dlc;
    memcpy(cf.data, f->d, 8);
    if (f->id >= 0x700)
        assert_true(hx_boot_rx(&r->boot, &cf));
    else
        assert_true(hx_sdo_client_rx(&r->sdo, &cf));
}

/* Play the script: each frame out must match; the answer is fed before the
 * next call.  Returns the final status; *played = exchanges done. */
static int play(rig *r, const exch *s, size_t n, size_t *played)
{
    hx_can_frame tx;
    bool ready;
    int rc;
    *played = 0;
    for (int guard = 0; guard < 2000; guard++) {
        rc = hx_boot_process(&r->boot, r->t, &tx, &ready);
        r->t += 1 * MS;
        if (ready) {
            if (*played >= n)
                fail_msg("unscripted frame %03x", (unsigned)tx.id);
            const fr *o = &s[*played].out;
            if (tx.id != o->id || tx.dlc != o->dlc || memcmp(tx.data, o->d, o->dlc) != 0)
                fail_msg("exchange %u: got %03x [%u] %02x %02x %02x %02x", (unsigned)*played,
                         (unsigned)tx.id, tx.dlc, tx.data[0], tx.data[1], tx.data[2], tx.data[3]);
            if (s[*played].in.dlc != 0xFF)
                feed(r, &s[*played].in);
            (*played)++;
        }
        if (rc != HX_EBUSY)
            return rc;
    }
    fail_msg("boot did not end");
    return HX_EINVAL;
}

static void test_boot_happy(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    size_t played;
    assert_int_equal(play(&r, happy, N_HAPPY, &played), HX_OK);
    assert_int_equal(played, N_HAPPY);
    hx_boot_identity id = hx_boot_identity_get(&r.boot);
    assert_int_equal(id.device_type, 0x00020192u);
    assert_int_equal(id.vendor_id, 0x9Au);
    assert_int_equal(id.product_code, 0x12345678u);
    assert_int_equal(id.revision, 0x00020001u);
    assert_int_equal(id.serial, 0xDEADBEEFu);
    assert_int_equal(hx_boot_mode_display(&r.boot), 10);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.status, HX_OK);
    assert_int_equal(res.step, HX_BOOT_DONE);
    /* Done stays done, silently. */
    hx_can_frame tx;
    bool ready;
    assert_int_equal(hx_boot_process(&r.boot, r.t, &tx, &ready), HX_OK);
    assert_false(ready);
}

static void test_boot_abort_in_mapping(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[11];
    memcpy(s, happy, sizeof s);
    /* The drive refuses 0x1A00:02 (position actual): PDO length exceeded. */
    const fr abort = SDO_IN(0x80, 0x00, 0x1A, 0x02, 0x42, 0x00, 0x04, 0x06);
    s[10].in = abort;
    size_t played;
    assert_int_equal(play(&r, s, 11, &played), HX_EPROTO);
    assert_int_equal(played, 11); /* nothing after the refusal: no start */
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.node_id, 3);
    assert_int_equal(res.step, HX_BOOT_MAP_PDO);
    assert_string_equal(hx_boot_step_str(res.step), "configure PDO");
    assert_int_equal(res.cause, HX_BOOT_CAUSE_SDO_ABORT);
    assert_int_equal(res.abort_code, 0x06040042u);
    assert_int_equal(res.origin, HX_SDO_ORIGIN_SERVER);
    assert_int_equal(res.index, 0x1A00);
    assert_int_equal(res.sub, 2);
    assert_int_equal(res.pdo, 0);
    assert_int_equal(res.pdo_result.step, 4);
    assert_int_equal(res.pdo_result.what.kind, HX_PDO_STEP_MAP_ENTRY);
    assert_string_equal(hx_boot_cause_str(&res), hx_sdo_abort_str(0x06040042u));
    /* The failure repeats until restarted. */
    hx_can_frame tx;
    bool ready;
    assert_int_equal(hx_boot_process(&r.boot, r.t, &tx, &ready), HX_EPROTO);
    assert_false(ready);
    /* A restart goes through from the top. */
    assert_int_equal(hx_boot_start(&r.boot), HX_OK);
    assert_int_equal(play(&r, happy, N_HAPPY, &played), HX_OK);
}

static void test_boot_missing_bootup(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    assert_int_equal(c.bootup_timeout_ms, 2000);
    rig_init(&r, &c);
    hx_can_frame tx, bootup;
    bool ready;
    memset(&bootup, 0, sizeof bootup);
    bootup.id = 0x703;
    bootup.dlc = 1;
    /* A boot-up before the reset went out is stale. */
    assert_true(hx_boot_rx(&r.boot, &bootup));
    uint64_t t0 = r.t;
    assert_int_equal(hx_boot_process(&r.boot, t0, &tx, &ready), HX_EBUSY);
    assert_true(ready);
    assert_int_equal(tx.id, 0x000);
    assert_int_equal(tx.data[0], 0x82);
    assert_int_equal(hx_boot_process(&r.boot, t0 + 1 * MS, &tx, &ready), HX_EBUSY);
    assert_false(ready); /* the stale boot-up did not count */
    assert_int_equal(hx_boot_process(&r.boot, t0 + 2000 * MS - 1, &tx, &ready), HX_EBUSY);
    assert_int_equal(hx_boot_process(&r.boot, t0 + 2000 * MS, &tx, &ready), HX_ETIMEOUT);
    assert_false(ready);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.node_id, 3);
    assert_int_equal(res.step, HX_BOOT_WAIT_BOOTUP);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_NO_BOOTUP);
    assert_string_equal(hx_boot_cause_str(&res), "no boot-up message (timeout)");
    /* Another node's boot-up is not ours. */
    bootup.id = 0x704;
    assert_false(hx_boot_rx(&r.boot, &bootup));
}

static void test_boot_bootup_at_deadline(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    hx_can_frame tx;
    bool ready;
    uint64_t t0 = r.t;
    hx_boot_process(&r.boot, t0, &tx, &ready);
    feed(&r, &happy[0].in);
    assert_int_equal(hx_boot_process(&r.boot, t0 + 2000 * MS, &tx, &ready), HX_EBUSY);
    assert_true(ready);
    assert_memory_equal(tx.data, happy[1].out.d, 8); /* on to 0x1000 */
}

static void test_boot_not_402(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[2];
    memcpy(s, happy, sizeof s);
    /* 0x00000191: a CiA 401 I/O module. */
    const fr io = SDO_IN(0x43, 0x00, 0x10, 0x00, 0x91, 0x01, 0x00, 0x00);
    s[1].in = io;
    size_t played;
    assert_int_equal(play(&r, s, 2, &played), HX_EPROTO);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.step, HX_BOOT_DEVICE_TYPE);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_NOT_402);
    assert_int_equal(res.value, 0x191u);
}

/* A device type announced as 8 bytes (a segmented upload) cannot be an
 * UNSIGNED32: the client, with room for 4, aborts it with 0x05040005 (out
 * of memory), and the boot ends with HX_ENOSPC, as documented. */
static void test_boot_reply_too_long(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[3];
    memcpy(s, happy, 2 * sizeof s[0]);
    const fr longer = SDO_IN(0x41, 0x00, 0x10, 0x00, 0x08, 0x00, 0x00, 0x00);
    const fr abort_out = SDO_OUT(0x80, 0x00, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05);
    const fr none = NONE;
    s[1].in = longer;
    s[2].out = abort_out;
    s[2].in = none;
    size_t played;
    assert_int_equal(play(&r, s, 3, &played), HX_ENOSPC);
    assert_int_equal(played, 3);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.step, HX_BOOT_DEVICE_TYPE);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_SDO_ABORT);
    assert_int_equal(res.abort_code, 0x05040005u);
}

static void test_boot_sdo_timeout(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[3];
    memcpy(s, happy, 2 * sizeof s[0]);
    s[1].in = (fr)NONE; /* the drive never answers 0x1000 */
    /* ...so the client aborts it: 0x05040000, SDO protocol timed out. */
    const exch ab = {SDO_OUT(0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05), NONE};
    s[2] = ab;
    size_t played;
    assert_int_equal(play(&r, s, 3, &played), HX_ETIMEOUT);
    assert_int_equal(played, 3);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.step, HX_BOOT_DEVICE_TYPE);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_SDO_TIMEOUT);
    assert_int_equal(res.abort_code, 0x05040000u);
    assert_int_equal(res.index, 0x1000);
    assert_string_equal(hx_boot_cause_str(&res), "no SDO response (timeout)");
}

static void test_boot_optional_identity(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[N_HAPPY];
    memcpy(s, happy, sizeof s);
    /* No serial number: abort "sub-index does not exist" is tolerated. */
    const fr nosub = SDO_IN(0x80, 0x18, 0x10, 0x04, 0x11, 0x00, 0x09, 0x06);
    s[5].in = nosub;
    size_t played;
    assert_int_equal(play(&r, s, N_HAPPY, &played), HX_OK);
    assert_int_equal(hx_boot_identity_get(&r.boot).serial, 0);
}

static void test_boot_wrong_vendor(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    c.vendor_id = 0x9B;
    rig_init(&r, &c);
    size_t played;
    assert_int_equal(play(&r, happy, 3, &played), HX_EPROTO);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.step, HX_BOOT_VENDOR_ID);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_WRONG_IDENTITY);
    assert_int_equal(res.value, 0x9Au);
}

static void test_boot_wrong_product(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    c.product_code = 0x12345679u; /* the drive reports 0x12345678 */
    rig_init(&r, &c);
    size_t played;
    assert_int_equal(play(&r, happy, 4, &played), HX_EPROTO);
    assert_int_equal(played, 4); /* stops after 0x1018:02: no revision read */
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.status, HX_EPROTO);
    assert_int_equal(res.node_id, 3);
    assert_int_equal(res.step, HX_BOOT_PRODUCT_CODE);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_WRONG_IDENTITY);
    assert_int_equal(res.index, 0x1018);
    assert_int_equal(res.sub, 2);
    assert_int_equal(res.value, 0x12345678u);
    assert_string_equal(hx_boot_cause_str(&res), "identity differs from the expected one");
    assert_int_equal(hx_boot_identity_get(&r.boot).product_code, 0x12345678u);

    /* the same code expected: the boot goes through */
    c.product_code = 0x12345678u;
    rig_init(&r, &c);
    assert_int_equal(play(&r, happy, N_HAPPY, &played), HX_OK);
    assert_int_equal(played, N_HAPPY);
}

static void test_boot_mode_confirm_retries(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    rig_init(&r, &c);
    exch s[N_HAPPY + 1];
    memcpy(s, happy, (N_HAPPY - 1) * sizeof s[0]);
    /* The first read still shows 0 (no mode), the second shows 10. */
    const fr zero = SDO_IN(0x4F, 0x61, 0x60, 0x00, 0x00, 0, 0, 0);
    s[N_HAPPY - 2].in = zero;
    s[N_HAPPY - 1] = happy[N_HAPPY - 2];
    s[N_HAPPY] = happy[N_HAPPY - 1];
    size_t played;
    assert_int_equal(play(&r, s, N_HAPPY + 1, &played), HX_OK);
    assert_int_equal(played, N_HAPPY + 1);
}

/* A drive that confirms every download and answers uploads from a small
 * dictionary (0x1000 = 0x0192, 0x6061 = mode_shown, anything else 1). */
typedef struct generic_drive {
    int8_t mode_shown;
    int downloads, disables, uploads, mode_reads;
} generic_drive;

static int run_generic(rig *r, generic_drive *g)
{
    hx_can_frame tx;
    bool ready;
    int rc = HX_EBUSY;
    for (int i = 0; i < 2000 && rc == HX_EBUSY; i++) {
        rc = hx_boot_process(&r->boot, r->t, &tx, &ready);
        r->t += 1 * MS;
        if (!ready)
            continue;
        if (tx.id == 0x000) {
            if (tx.data[0] == 0x82) {
                const fr bootup = {0x703, 1, {0}};
                feed(r, &bootup);
            }
            continue;
        }
        assert_int_equal(tx.id, 0x603);
        fr in = {0x583, 8, {0}};
        memcpy(&in.d[1], &tx.data[1], 3);
        uint16_t idx = (uint16_t)(tx.data[1] | tx.data[2] << 8);
        if ((tx.data[0] & 0xE0) == 0x20) {
            g->downloads++;
            /* COB-ID with bit 31 set on 0x1402/3 (RPDO3/4), 0x1801..3 (TPDO2..4). */
            if (tx.data[3] == 1 && (tx.data[7] & 0x80) &&
                (idx == 0x1402 || idx == 0x1403 || (idx >= 0x1801 && idx <= 0x1803)))
                g->disables++;
            in.d[0] = 0x60;
        } else {
            assert_int_equal(tx.data[0], 0x40);
            g->uploads++;
            in.d[0] = idx == 0x6061 ? 0x4F : 0x43;
            in.d[4] = idx == 0x1000 ? 0x92 : idx == 0x6061 ? (uint8_t)g->mode_shown : 0x01;
            in.d[5] = idx == 0x1000 ? 0x01 : 0x00;
            if (idx == 0x6061)
                g->mode_reads++;
        }
        feed(r, &in);
    }
    return rc;
}

static void test_boot_mode_never_confirmed(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = small_config();
    c.mode_timeout_ms = 5;
    rig_init(&r, &c);
    generic_drive g = {8, 0, 0, 0, 0}; /* the drive stays in CSP */
    assert_int_equal(run_generic(&r, &g), HX_ETIMEOUT);
    assert_true(g.mode_reads >= 2);
    hx_boot_result res = hx_boot_result_get(&r.boot);
    assert_int_equal(res.step, HX_BOOT_MODE_CONFIRM);
    assert_int_equal(res.cause, HX_BOOT_CAUSE_MODE_MISMATCH);
    assert_int_equal(res.value, 8);
    assert_int_equal(hx_boot_mode_display(&r.boot), 8);
}

static void test_default_layout(void **state)
{
    (void)state;
    hx_boot_config c = hx_boot_default_config(5);
    assert_int_equal(c.n_pdos, 8);
    assert_int_equal(c.heartbeat_ms, 100);
    assert_int_equal(c.mode, HX_402_MODE_CST);
    const hx_pdo_param *p = c.pdos;
    assert_int_equal(p[HX_BOOT_PDO_RPDO1].dir, HX_PDO_RPDO);
    assert_int_equal(p[HX_BOOT_PDO_RPDO1].cob_id, 0x205);
    assert_int_equal(hx_pdo_map_bytes(&p[HX_BOOT_PDO_RPDO1].map), 4);
    assert_int_equal(hx_pdo_entry_word(&p[HX_BOOT_PDO_RPDO1].map.entry[0]), 0x60400010u);
    assert_int_equal(hx_pdo_entry_word(&p[HX_BOOT_PDO_RPDO1].map.entry[1]), 0x60710010u);
    assert_int_equal(p[HX_BOOT_PDO_RPDO2].cob_id, 0x305);
    assert_int_equal(hx_pdo_entry_word(&p[HX_BOOT_PDO_RPDO2].map.entry[0]), 0x607A0020u);
    assert_int_equal(p[HX_BOOT_PDO_TPDO1].dir, HX_PDO_TPDO);
    assert_int_equal(p[HX_BOOT_PDO_TPDO1].cob_id, 0x185);
    assert_int_equal(hx_pdo_map_bytes(&p[HX_BOOT_PDO_TPDO1].map), 8);
    for (int i = 0; i < 3; i++) {
        assert_true(p[i].enabled);
        assert_int_equal(p[i].transmission_type, 1);
    }
    const uint32_t off[5] = {0x405, 0x505, 0x285, 0x385, 0x485};
    for (int i = 0; i < 5; i++) {
        assert_false(p[3 + i].enabled);
        assert_int_equal(p[3 + i].cob_id, off[i]);
    }
}

/* The full default boot: counts what was written. */
static void test_default_boot_generic_drive(void **state)
{
    (void)state;
    rig r;
    hx_boot_config c = hx_boot_default_config(3);
    rig_init(&r, &c);
    generic_drive g = {10, 0, 0, 0, 0};
    assert_int_equal(run_generic(&r, &g), HX_OK);
    /* RPDO1 7 + RPDO2 6 + TPDO1 8 + 5 disables + heartbeat + mode = 28. */
    assert_int_equal(g.downloads, 28);
    assert_int_equal(g.disables, 5);
    assert_int_equal(g.uploads, 6); /* 0x1000, 0x1018:1..4, 0x6061 */
}

static void test_init_rejects(void **state)
{
    (void)state;
    hx_sdo_client sdo;
    hx_sdo_client_config sc = hx_sdo_client_default_config(3);
    hx_sdo_client_init(&sdo, &sc);
    hx_boot b;
    hx_boot_config c = hx_boot_default_config(0);
    assert_int_equal(hx_boot_init(&b, &c, &sdo), HX_EINVAL);
    c = hx_boot_default_config(128);
    assert_int_equal(hx_boot_init(&b, &c, &sdo), HX_EINVAL);
    c = hx_boot_default_config(3);
    c.n_pdos = 9;
    assert_int_equal(hx_boot_init(&b, &c, &sdo), HX_EINVAL);
    c.n_pdos = 0;
    assert_int_equal(hx_boot_init(&b, &c, NULL), HX_EINVAL);
    assert_int_equal(hx_boot_init(&b, &c, &sdo), HX_OK);
    hx_can_frame tx;
    bool ready;
    assert_int_equal(hx_boot_process(&b, 0, &tx, &ready), HX_EINVAL); /* not started */
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_boot_happy),
    cmocka_unit_test(test_boot_abort_in_mapping),
    cmocka_unit_test(test_boot_missing_bootup),
    cmocka_unit_test(test_boot_bootup_at_deadline),
    cmocka_unit_test(test_boot_not_402),
    cmocka_unit_test(test_boot_reply_too_long),
    cmocka_unit_test(test_boot_sdo_timeout),
    cmocka_unit_test(test_boot_optional_identity),
    cmocka_unit_test(test_boot_wrong_vendor),
    cmocka_unit_test(test_boot_wrong_product),
    cmocka_unit_test(test_boot_mode_confirm_retries),
    cmocka_unit_test(test_boot_mode_never_confirmed),
    cmocka_unit_test(test_default_layout),
    cmocka_unit_test(test_default_boot_generic_drive),
    cmocka_unit_test(test_init_rejects),
};
HX_TEST_MAIN("co_boot", tests)
