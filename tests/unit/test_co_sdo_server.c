/*
 * SDO server against this project's SDO client (frames looped in-process),
 * and against hand-written CiA 301 frames (command bytes 7.2.4.3: initiate
 * download 0x2x -> 0x60, download segment 0x0x -> 0x2x/0x3x, initiate upload
 * 0x40 -> 0x4x, upload segment 0x60/0x70 -> 0x0x/0x1x, abort 0x80).
 */
#include "hx_test.h"

#include "../support/can_test.h"
#include <string.h>

#include "hexavis/co_od.h"
#include "hexavis/co_sdo.h"
#include "hexavis/co_sdo_server.h"
#include "hexavis/status.h"

#define NODE 9u
#define MS 1000000ull

typedef struct rig {
    uint32_t u32;
    uint16_t ro16;
    int8_t ranged;
    uint8_t wo8;
    uint8_t dom[40];
    size_t dom_len;
    char name[24];
    uint16_t hooked;
    hx_od_entry e[8];
    hx_od od;
    uint8_t buf[48];
    hx_sdo_server s;
    hx_sdo_client c;
    uint64_t t;
} rig;

static uint32_t odd_refused(void *ctx, const hx_od_entry *e, const uint8_t *d, size_t n)
{
    (void)ctx;
    (void)e;
    (void)n;
    return (d[0] & 1u) ? HX_SDO_ABORT_DATA_DEVICE_STATE : 0;
}

static void rig_init(rig *r)
{
    memset(r, 0, sizeof *r);
    r->u32 = 0x11223344u;
    r->ro16 = 0xBEEF;
    memcpy(r->name, "hexavis virtual drive", 22);
    r->e[0] = hx_od_var(0x1008, 0, HX_OD_VISIBLE_STRING, HX_OD_CONST, r->name, sizeof r->name);
    r->e[1] = hx_od_var(0x2000, 0, HX_OD_DOMAIN, HX_OD_RW, r->dom, sizeof r->dom);
    r->e[1].used = &r->dom_len;
    r->e[2] = hx_od_var(0x3000, 1, HX_OD_UNSIGNED32, HX_OD_RW, &r->u32, 4);
    r->e[3] = hx_od_var(0x3000, 2, HX_OD_UNSIGNED16, HX_OD_RO, &r->ro16, 2);
    r->e[4] = hx_od_var(0x3001, 0, HX_OD_INTEGER8, HX_OD_RW, &r->ranged, 1);
    r->e[4].flags = HX_OD_FLAG_RANGE;
    r->e[4].min = -10;
    r->e[4].max = 20;
    r->e[5] = hx_od_var(0x3002, 0, HX_OD_UNSIGNED8, HX_OD_WO, &r->wo8, 1);
    r->e[6] = hx_od_var(0x3003, 0, HX_OD_UNSIGNED16, HX_OD_RW, &r->hooked, 2);
    r->e[6].hook = odd_refused;
    assert_int_equal(hx_od_init(&r->od, r->e, 7), HX_OK);
    hx_sdo_server_config sc = hx_sdo_server_default_config(NODE);
    assert_int_equal(sc.cob_id_c2s, 0x609u);
    assert_int_equal(sc.cob_id_s2c, 0x589u);
    sc.timeout_ms = 100;
    assert_int_equal(hx_sdo_server_init(&r->s, &sc, &r->od, r->buf, sizeof r->buf), HX_OK);
    hx_sdo_client_config cc = hx_sdo_client_default_config(NODE);
    assert_int_equal(hx_sdo_client_init(&r->c, &cc), HX_OK);
    r->t = 1000 * MS;
}

/* Loop the client and the server until the client's transfer ends. */
static int run(rig *r)
{
    hx_can_frame f;
    bool ready;
    int rc = HX_EBUSY;
    for (int i = 0; i < 200 && rc == HX_EBUSY; i++) {
        rc = hx_sdo_client_process(&r->c, r->t, &f, &ready);
        if (ready)
            assert_true(hx_sdo_server_rx(&r->s, &f));
        assert_int_equal(hx_sdo_server_process(&r->s, r->t, &f, &ready), HX_OK);
        if (ready)
            assert_true(hx_sdo_client_rx(&r->c, &f));
        r->t += MS;
    }
    return rc;
}

static uint32_t abort_code(const rig *r)
{
    hx_sdo_client_result res;
    hx_sdo_client_result_get(&r->c, &res);
    return res.abort_code;
}

static void test_expedited_both_ways(void **state)
{
    (void)state;
    rig r;
    uint32_t v;
    uint16_t v16;
    rig_init(&r);
    assert_int_equal(hx_sdo_client_upload_value(&r.c, 0x3000, 1), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(hx_sdo_client_value_u32(&r.c, &v), HX_OK);
    assert_int_equal(v, 0x11223344u);
    assert_int_equal(hx_sdo_client_upload_value(&r.c, 0x3000, 2), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(hx_sdo_client_value_u16(&r.c, &v16), HX_OK);
    assert_int_equal(v16, 0xBEEF);
    assert_int_equal(hx_sdo_client_download_u32(&r.c, 0x3000, 1, 0xCAFEF00Du), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(r.u32, 0xCAFEF00Du);
    assert_int_equal(hx_sdo_client_download_i8(&r.c, 0x3001, 0, -10), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(r.ranged, -10);
    assert_int_equal(hx_sdo_server_stats_get(&r.s).transfers_ok, 4u);
}

static void test_segmented_upload_string(void **state)
{
    (void)state;
    rig r;
    char buf[32];
    hx_sdo_client_result res;
    rig_init(&r);
    memset(buf, 0, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&r.c, 0x1008, 0, buf, sizeof buf), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    hx_sdo_client_result_get(&r.c, &res);
    assert_true(res.size_indicated);
    assert_int_equal(res.indicated_size, 21u); /* strlen("hexavis virtual drive") */
    assert_int_equal(res.size, 21u);
    assert_string_equal(buf, "hexavis virtual drive");
}

static void test_segmented_download_then_upload(void **state)
{
    (void)state;
    rig r;
    uint8_t data[30], back[40];
    hx_sdo_client_result res;
    rig_init(&r);
    for (unsigned i = 0; i < sizeof data; i++)
        data[i] = (uint8_t)(0xA0u + i);
    assert_int_equal(hx_sdo_client_download(&r.c, 0x2000, 0, data, sizeof data), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(r.dom_len, 30u);
    assert_memory_equal(r.dom, data, sizeof data);
    memset(back, 0, sizeof back);
    assert_int_equal(hx_sdo_client_upload(&r.c, 0x2000, 0, back, sizeof back), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    hx_sdo_client_result_get(&r.c, &res);
    assert_int_equal(res.size, 30u);
    assert_memory_equal(back, data, sizeof data);
    /* five bytes go expedited, also into a domain */
    assert_int_equal(hx_sdo_client_download(&r.c, 0x2000, 0, "abcd", 4), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(r.dom_len, 4u);
}

static void test_server_aborts(void **state)
{
    (void)state;
    rig r;
    uint8_t big[41];
    rig_init(&r);
    memset(big, 1, sizeof big);
    assert_int_equal(hx_sdo_client_upload_value(&r.c, 0x4000, 0), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06020000u);
    assert_int_equal(hx_sdo_client_upload_value(&r.c, 0x3000, 7), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06090011u);
    assert_int_equal(hx_sdo_client_download_u16(&r.c, 0x3000, 2, 1), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06010002u);
    assert_int_equal(hx_sdo_client_upload_value(&r.c, 0x3002, 0), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06010001u);
    assert_int_equal(hx_sdo_client_download_u16(&r.c, 0x3000, 1, 1), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06070010u);
    assert_int_equal(hx_sdo_client_download_i8(&r.c, 0x3001, 0, 21), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06090031u);
    assert_int_equal(hx_sdo_client_download_i8(&r.c, 0x3001, 0, -11), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06090032u);
    assert_int_equal(hx_sdo_client_download_u16(&r.c, 0x3003, 0, 3), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x08000022u);
    assert_int_equal(r.hooked, 0);
    assert_int_equal(hx_sdo_client_download_u16(&r.c, 0x3003, 0, 4), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    assert_int_equal(r.hooked, 4);
    /* 41 bytes into a 40-byte domain: refused at the initiate */
    assert_int_equal(hx_sdo_client_download(&r.c, 0x2000, 0, big, sizeof big), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06070012u);
    assert_int_equal(r.dom_len, 0u);
    /* a const object refuses a segmented write too (test_segmented_refusals_at_initiate
     * shows it is at once) */
    assert_int_equal(hx_sdo_client_download(&r.c, 0x1008, 0, big, 10), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_int_equal(abort_code(&r), 0x06010002u);
}

static void test_client_abort_ends_transfer(void **state)
{
    (void)state;
    rig r;
    char buf[32];
    hx_can_frame f;
    bool ready;
    rig_init(&r);
    assert_int_equal(hx_sdo_client_upload(&r.c, 0x1008, 0, buf, sizeof buf), HX_OK);
    /* initiate out, response back */
    hx_sdo_client_process(&r.c, r.t, &f, &ready);
    assert_true(ready);
    hx_sdo_server_rx(&r.s, &f);
    hx_sdo_server_process(&r.s, r.t, &f, &ready);
    assert_true(ready);
    assert_int_equal(f.data[0], 0x41); /* segmented, size indicated */
    assert_int_equal(f.data[4], 21);
    assert_true(hx_sdo_server_busy(&r.s));
    hx_sdo_client_rx(&r.c, &f);
    assert_int_equal(hx_sdo_client_abort(&r.c, 0x08000000u), HX_OK);
    assert_int_equal(run(&r), HX_EPROTO);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(hx_sdo_server_stats_get(&r.s).aborts_received, 1u);
    assert_int_equal(hx_sdo_server_stats_get(&r.s).last_abort, 0x08000000u);
}

/* Hand-written request frames for what the client never sends. */
static void req(rig *r, const uint8_t *d)
{
    hx_can_frame f = hx_test_frame(0x609, 8, d);
    assert_true(hx_sdo_server_rx(&r->s, &f));
}

static hx_can_frame resp(rig *r, bool expect)
{
    hx_can_frame f;
    bool ready;
    memset(&f, 0, sizeof f);
    assert_int_equal(hx_sdo_server_process(&r->s, r->t, &f, &ready), HX_OK);
    assert_int_equal(ready, expect);
    if (expect) {
        assert_int_equal(f.id, 0x589u);
        assert_int_equal(f.dlc, 8);
    }
    return f;
}

#define B8(...) ((const uint8_t[8]){__VA_ARGS__})
static const uint8_t abort_toggle[8] = {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x03, 0x05};

static void test_download_toggle_error(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    /* initiate segmented download of 10 bytes to 0x2000:00 */
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0), 8);
    /* segment 1, toggle 0, 7 bytes, not last: response 0x20 */
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    f = resp(&r, true);
    assert_int_equal(f.data[0], 0x20);
    /* segment 2 with toggle 0 again: abort 0x05030000 */
    req(&r, B8(0x09, 8, 9, 10, 0, 0, 0, 0)); /* n=4, c=1, toggle 0 */
    f = resp(&r, true);
    assert_memory_equal(f.data, abort_toggle, 8);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(r.dom_len, 0u);
}

static void test_download_segments_by_hand(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0));
    resp(&r, true);
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    req(&r, B8(0x19, 8, 9, 10, 0, 0, 0, 0)); /* toggle 1, n = 4, c */
    f = resp(&r, true);
    assert_int_equal(f.data[0], 0x30);
    assert_int_equal(r.dom_len, 10u);
    assert_memory_equal(r.dom, ((const uint8_t[]){1, 2, 3, 4, 5, 6, 7, 8, 9, 10}), 10);
}

static void test_download_size_mismatch(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0));
    resp(&r, true);
    req(&r, B8(0x05, 1, 2, 3, 4, 5, 0, 0)); /* 5 bytes and last: 5 != 10 */
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x80, 0x00, 0x20, 0x00, 0x10, 0x00, 0x07, 0x06), 8);
}

static void test_upload_toggle_error(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    req(&r, B8(0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x41, 0x08, 0x10, 0x00, 21, 0, 0, 0), 8);
    req(&r, B8(0x60, 0, 0, 0, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x00, 'h', 'e', 'x', 'a', 'v', 'i', 's'), 8);
    req(&r, B8(0x60, 0, 0, 0, 0, 0, 0, 0)); /* toggle not alternated */
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05), 8);
}

static void test_expedited_command_bytes(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    req(&r, B8(0x40, 0x00, 0x30, 0x02, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x4B, 0x00, 0x30, 0x02, 0xEF, 0xBE, 0, 0), 8);
    req(&r, B8(0x40, 0x01, 0x30, 0x00, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_int_equal(f.data[0], 0x4F);
    /* expedited download without size indicated (0x22): the object's size */
    req(&r, B8(0x22, 0x00, 0x30, 0x01, 0x78, 0x56, 0x34, 0x12));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x60, 0x00, 0x30, 0x01, 0, 0, 0, 0), 8);
    assert_int_equal(r.u32, 0x12345678u);
}

static void test_bad_commands(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    /* a segment with no transfer */
    req(&r, B8(0x60, 0, 0, 0, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_int_equal(f.data[0], 0x80);
    assert_int_equal(hx_co_get_u32(&f.data[4]), 0x05040001u);
    /* block upload (ccs 5) is not supported */
    req(&r, B8(0xA0, 0x08, 0x10, 0x00, 0x7F, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x80, 0x08, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05), 8);
    /* DLC 7 is ignored */
    memset(&f, 0, sizeof f);
    f.id = 0x609;
    f.dlc = 7;
    assert_true(hx_sdo_server_rx(&r.s, &f));
    resp(&r, false);
    assert_int_equal(hx_sdo_server_stats_get(&r.s).dropped, 1u);
    /* other COB-IDs are not the server's */
    f.id = 0x60A;
    f.dlc = 8;
    assert_false(hx_sdo_server_rx(&r.s, &f));
}

static void test_segment_timeout(void **state)
{
    (void)state;
    rig r;
    hx_can_frame f;
    rig_init(&r);
    req(&r, B8(0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0));
    resp(&r, true);
    r.t += 99 * MS; /* timeout 100 ms */
    resp(&r, false);
    r.t += 1 * MS;
    f = resp(&r, true);
    assert_memory_equal(f.data, B8(0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05), 8);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(hx_sdo_server_stats_get(&r.s).timeouts, 1u);
}

/* A transfer buffer smaller than the 40-byte domain, with guard bytes after
 * it: only the buffer check can stop a download the domain would take. */
#define SMALL 16u
#define GUARD 0x5Au

static void small_server(rig *r, uint8_t *win, size_t win_size)
{
    hx_sdo_server_config sc = hx_sdo_server_default_config(NODE);
    sc.timeout_ms = 100;
    memset(win, GUARD, win_size);
    assert_int_equal(hx_sdo_server_init(&r->s, &sc, &r->od, win, SMALL), HX_OK);
}

static void assert_guard(const uint8_t *win, size_t win_size)
{
    for (size_t i = SMALL; i < win_size; i++)
        assert_int_equal(win[i], GUARD);
}

static const uint8_t abort_no_memory[8] = {0x80, 0x00, 0x20, 0x00, 0x05, 0x00, 0x04, 0x05};

static void test_sized_download_larger_than_buffer(void **state)
{
    (void)state;
    rig r;
    uint8_t win[SMALL + 8];
    hx_can_frame f;
    rig_init(&r);
    small_server(&r, win, sizeof win);
    /* 17 bytes fit the domain but not the 16-byte buffer: refused at the
     * initiate, before any segment */
    req(&r, B8(0x21, 0x00, 0x20, 0x00, SMALL + 1, 0, 0, 0));
    f = resp(&r, true);
    assert_memory_equal(f.data, abort_no_memory, 8);
    assert_false(hx_sdo_server_busy(&r.s));
    /* exactly the buffer: 7 + 7 + 2 (t = 0, n = 5, c: 0x0B) */
    req(&r, B8(0x21, 0x00, 0x20, 0x00, SMALL, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0), 8);
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    req(&r, B8(0x10, 8, 9, 10, 11, 12, 13, 14));
    assert_int_equal(resp(&r, true).data[0], 0x30);
    req(&r, B8(0x0B, 15, 16, 0, 0, 0, 0, 0));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    assert_int_equal(r.dom_len, 16u);
    assert_memory_equal(r.dom, ((const uint8_t[]){1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14,
                                                   15, 16}),
                        16);
    assert_guard(win, sizeof win);
}

static void test_unsized_download_larger_than_buffer(void **state)
{
    (void)state;
    rig r;
    uint8_t win[SMALL + 8];
    hx_can_frame f;
    rig_init(&r);
    small_server(&r, win, sizeof win);
    /* no size indicated (0x20): 7 + 7 + 3 = 17 bytes, the last segment
     * (t = 0, n = 4, c: 0x09) one byte past the buffer */
    req(&r, B8(0x20, 0x00, 0x20, 0x00, 0, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0), 8);
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    req(&r, B8(0x10, 8, 9, 10, 11, 12, 13, 14));
    assert_int_equal(resp(&r, true).data[0], 0x30);
    req(&r, B8(0x09, 15, 16, 17, 0, 0, 0, 0));
    f = resp(&r, true);
    assert_guard(win, sizeof win);
    assert_memory_equal(f.data, abort_no_memory, 8);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(r.dom_len, 0u);
    /* 16 unsized bytes fill it exactly */
    req(&r, B8(0x20, 0x00, 0x20, 0x00, 0, 0, 0, 0));
    resp(&r, true);
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    req(&r, B8(0x10, 8, 9, 10, 11, 12, 13, 14));
    assert_int_equal(resp(&r, true).data[0], 0x30);
    req(&r, B8(0x0B, 15, 16, 0, 0, 0, 0, 0));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    assert_int_equal(r.dom_len, 16u);
    assert_int_equal(r.dom[15], 16);
    assert_guard(win, sizeof win);
}

/* What the initiate can already tell must be refused there, not after the
 * data has moved. */
static void test_segmented_refusals_at_initiate(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    /* const 0x1008 and read-only 0x3000:02: 0x06010002 */
    req(&r, B8(0x21, 0x08, 0x10, 0x00, 10, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x80, 0x08, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06),
                        8);
    assert_false(hx_sdo_server_busy(&r.s));
    req(&r, B8(0x21, 0x00, 0x30, 0x02, 2, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x80, 0x00, 0x30, 0x02, 0x02, 0x00, 0x01, 0x06),
                        8);
    /* 41 bytes for the 40-byte domain: 0x06070012; 40 are taken */
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 41, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x80, 0x00, 0x20, 0x00, 0x12, 0x00, 0x07, 0x06),
                        8);
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 40, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0), 8);
    assert_true(hx_sdo_server_busy(&r.s));
}

/* Size indicated 10: the second full segment (7 + 7 = 14) already exceeds
 * it, so the server aborts there rather than waiting for the last one. */
static void test_download_segment_past_indicated_size(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    req(&r, B8(0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0));
    resp(&r, true);
    req(&r, B8(0x00, 1, 2, 3, 4, 5, 6, 7));
    assert_int_equal(resp(&r, true).data[0], 0x20);
    req(&r, B8(0x10, 8, 9, 10, 11, 12, 13, 14)); /* t = 1, not last */
    assert_memory_equal(resp(&r, true).data, B8(0x80, 0x00, 0x20, 0x00, 0x10, 0x00, 0x07, 0x06),
                        8);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(r.dom_len, 0u);
}

/* Expedited, size not indicated (0x22): the server takes as many bytes as
 * the object's type has and ignores the rest of the four. */
static void test_expedited_download_size_not_indicated(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    req(&r, B8(0x22, 0x01, 0x30, 0x00, 0x05, 0xAA, 0xBB, 0xCC)); /* INTEGER8 */
    assert_memory_equal(resp(&r, true).data, B8(0x60, 0x01, 0x30, 0x00, 0, 0, 0, 0), 8);
    assert_int_equal(r.ranged, 5);
    req(&r, B8(0x22, 0x03, 0x30, 0x00, 0x04, 0x01, 0xFF, 0xFF)); /* UNSIGNED16 */
    assert_memory_equal(resp(&r, true).data, B8(0x60, 0x03, 0x30, 0x00, 0, 0, 0, 0), 8);
    assert_int_equal(r.hooked, 0x0104);
}

/* An empty domain: an expedited reply cannot say 0 bytes (n covers 1..4),
 * so it goes segmented with size 0 (0x41), then one segment with no data
 * (t = 0, n = 7, c: 0x0F). */
static void test_upload_empty_value(void **state)
{
    (void)state;
    rig r;
    uint8_t back[4] = {0xEE, 0xEE, 0xEE, 0xEE};
    hx_sdo_client_result res;
    rig_init(&r);
    assert_int_equal(r.dom_len, 0u);
    req(&r, B8(0x40, 0x00, 0x20, 0x00, 0, 0, 0, 0));
    assert_memory_equal(resp(&r, true).data, B8(0x41, 0x00, 0x20, 0x00, 0, 0, 0, 0), 8);
    assert_true(hx_sdo_server_busy(&r.s));
    req(&r, B8(0x60, 0, 0, 0, 0, 0, 0, 0));
    assert_int_equal(resp(&r, true).data[0], 0x0F);
    assert_false(hx_sdo_server_busy(&r.s));
    assert_int_equal(hx_sdo_server_stats_get(&r.s).transfers_ok, 1u);
    /* and this project's client takes it as 0 bytes */
    assert_int_equal(hx_sdo_client_upload(&r.c, 0x2000, 0, back, sizeof back), HX_OK);
    assert_int_equal(run(&r), HX_OK);
    hx_sdo_client_result_get(&r.c, &res);
    assert_int_equal(res.size, 0u);
    assert_true(res.size_indicated);
    assert_int_equal(res.indicated_size, 0u);
    assert_memory_equal(back, B8(0xEE, 0xEE, 0xEE, 0xEE), 4);
}

static void test_init_rejects(void **state)
{
    (void)state;
    rig r;
    rig_init(&r);
    hx_sdo_server_config sc = hx_sdo_server_default_config(0);
    assert_int_equal(hx_sdo_server_init(&r.s, &sc, &r.od, r.buf, sizeof r.buf), HX_EINVAL);
    sc = hx_sdo_server_default_config(1);
    assert_int_equal(hx_sdo_server_init(&r.s, &sc, &r.od, r.buf, 3), HX_EINVAL);
    sc.timeout_ms = 0;
    assert_int_equal(hx_sdo_server_init(&r.s, &sc, &r.od, r.buf, sizeof r.buf), HX_EINVAL);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_expedited_both_ways),
    cmocka_unit_test(test_segmented_upload_string),
    cmocka_unit_test(test_segmented_download_then_upload),
    cmocka_unit_test(test_server_aborts),
    cmocka_unit_test(test_client_abort_ends_transfer),
    cmocka_unit_test(test_download_toggle_error),
    cmocka_unit_test(test_download_segments_by_hand),
    cmocka_unit_test(test_download_size_mismatch),
    cmocka_unit_test(test_upload_toggle_error),
    cmocka_unit_test(test_expedited_command_bytes),
    cmocka_unit_test(test_bad_commands),
    cmocka_unit_test(test_segment_timeout),
    cmocka_unit_test(test_sized_download_larger_than_buffer),
    cmocka_unit_test(test_unsized_download_larger_than_buffer),
    cmocka_unit_test(test_segmented_refusals_at_initiate),
    cmocka_unit_test(test_download_segment_past_indicated_size),
    cmocka_unit_test(test_expedited_download_size_not_indicated),
    cmocka_unit_test(test_upload_empty_value),
    cmocka_unit_test(test_init_rejects),
};

HX_TEST_MAIN("co_sdo_server", tests)
