/*
 * co_pdo: pack/unpack vectors, the TPDO receive monitor (length check and
 * deadline edges) and the CiA 301 configuration sequence, frame by frame
 * through the SDO client.  Every byte string below was written by hand from
 * CiA 301 (expedited download: 0x23 = 4 bytes, 0x2F = 1 byte; response 0x60;
 * abort 0x80) and the little-endian PDO layout.
 */
#include "hx_test.h"

#include "../support/can_test.h"
#include <string.h>

#include "hexavis/co_pdo.h"
#include "hexavis/co_sdo.h"
#include "hexavis/status.h"

#define MS 1000000ull
#define US 1000ull

/* RPDO1 of the hybrid layout: controlword u16, target torque i16. */
static hx_pdo_map rpdo1_map(void)
{
    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    m.count = 2;
    m.entry[0] = (hx_pdo_entry){0x6040, 0, 16, false};
    m.entry[1] = (hx_pdo_entry){0x6071, 0, 16, true};
    return m;
}

/* TPDO1: statusword u16, actual position i32, actual torque i16. */
static hx_pdo_map tpdo1_map(void)
{
    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    m.count = 3;
    m.entry[0] = (hx_pdo_entry){0x6041, 0, 16, false};
    m.entry[1] = (hx_pdo_entry){0x6064, 0, 32, true};
    m.entry[2] = (hx_pdo_entry){0x6077, 0, 16, true};
    return m;
}

static void test_entry_words(void **state)
{
    (void)state;
    hx_pdo_map r = rpdo1_map(), t = tpdo1_map();
    assert_int_equal(hx_pdo_entry_word(&r.entry[0]), 0x60400010u);
    assert_int_equal(hx_pdo_entry_word(&r.entry[1]), 0x60710010u);
    assert_int_equal(hx_pdo_entry_word(&t.entry[1]), 0x60640020u);
    hx_pdo_entry e = {0x2001, 0x03, 8, false};
    assert_int_equal(hx_pdo_entry_word(&e), 0x20010308u);
    assert_int_equal(hx_pdo_map_bytes(&r), 4);
    assert_int_equal(hx_pdo_map_bytes(&t), 8);
}

static void test_map_check(void **state)
{
    (void)state;
    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    assert_int_equal(hx_pdo_map_check(&m), HX_OK); /* empty is a valid mapping */
    m.count = 8;
    for (int i = 0; i < 8; i++)
        m.entry[i] = (hx_pdo_entry){0x2000, (uint8_t)i, 8, false};
    assert_int_equal(hx_pdo_map_check(&m), HX_OK); /* 64 bits */
    m.count = 9;
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL);
    m.count = 3;
    for (int i = 0; i < 3; i++)
        m.entry[i].bits = 32;
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL); /* 96 bits */
    m.count = 2;
    assert_int_equal(hx_pdo_map_check(&m), HX_OK);
    m.entry[1].bits = 12;
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL);
    m.entry[1].bits = 0;
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL);
    assert_int_equal(hx_pdo_map_check(NULL), HX_EINVAL);
}

/* A CAN frame carries 8 bytes, so a mapping holds at most 64 bits (a CiA
 * 301 drive refuses more with 0x06040042).  With 8, 16 and 32-bit entries
 * only, 72 is the smallest total above 64. */
static void test_map_limit_64_bits(void **state)
{
    (void)state;
    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    m.count = 4;
    m.entry[0] = (hx_pdo_entry){0x2000, 1, 32, false};
    m.entry[1] = (hx_pdo_entry){0x2000, 2, 16, false};
    m.entry[2] = (hx_pdo_entry){0x2000, 3, 8, false};
    m.entry[3] = (hx_pdo_entry){0x2000, 4, 8, false};
    assert_int_equal(hx_pdo_map_check(&m), HX_OK); /* 64 */
    m.count = 5;
    m.entry[4] = (hx_pdo_entry){0x2000, 5, 8, false};
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL); /* 72 */
    m.count = 3;
    m.entry[0].bits = 32;
    m.entry[1].bits = 32;
    m.entry[2].bits = 8;
    assert_int_equal(hx_pdo_map_check(&m), HX_EINVAL); /* 72 */

    /* everything built on the check refuses it, and pack writes nothing
     * (a 9th byte would land past data[8]) */
    uint8_t d[12];
    memset(d, 0xEE, sizeof d);
    int64_t v[3] = {1, 2, 3};
    assert_int_equal(hx_pdo_pack(&m, v, d, NULL), HX_EINVAL);
    for (size_t i = 0; i < sizeof d; i++)
        assert_int_equal(d[i], 0xEE);
    assert_int_equal(hx_pdo_unpack(&m, d, 8, v), HX_EINVAL);
    hx_can_frame f;
    assert_int_equal(hx_pdo_frame_pack(0x201, &m, v, &f), HX_EINVAL);
    hx_pdo_rx rx;
    hx_pdo_rx_config c = hx_pdo_rx_default_config();
    c.cob_id = 0x181;
    c.map = m;
    assert_int_equal(hx_pdo_rx_init(&rx, &c), HX_EINVAL);
    hx_pdo_param p;
    memset(&p, 0, sizeof p);
    p.dir = HX_PDO_RPDO;
    p.num = 1;
    p.cob_id = 0x201;
    p.transmission_type = HX_PDO_TRANS_SYNC_EVERY;
    p.enabled = true;
    p.map = m;
    hx_pdo_step steps[HX_PDO_MAX_STEPS];
    size_t n = 0;
    assert_int_equal(hx_pdo_config_steps(&p, steps, HX_PDO_MAX_STEPS, &n), HX_EINVAL);
    p.map.entry[2].bits = 0;
    p.map.count = 2; /* 64: accepted, 2 entries -> 7 steps */
    assert_int_equal(hx_pdo_config_steps(&p, steps, HX_PDO_MAX_STEPS, &n), HX_OK);
    assert_int_equal(n, 7u);
}

static void test_pack_vectors(void **state)
{
    (void)state;
    hx_pdo_map r = rpdo1_map(), t = tpdo1_map();
    uint8_t d[8], dlc = 0;
    memset(d, 0xEE, sizeof d);

    int64_t rv[2] = {0x000F, -100}; /* enable operation, -10.0 % torque */
    assert_int_equal(hx_pdo_pack(&r, rv, d, &dlc), HX_OK);
    assert_int_equal(dlc, 4);
    const uint8_t want_r[8] = {0x0F, 0x00, 0x9C, 0xFF, 0xEE, 0xEE, 0xEE, 0xEE};
    assert_memory_equal(d, want_r, 8); /* bytes past the DLC left alone */

    int64_t tv[3] = {0x0627, -2, 0x1234};
    assert_int_equal(hx_pdo_pack(&t, tv, d, &dlc), HX_OK);
    const uint8_t want_t[8] = {0x27, 0x06, 0xFE, 0xFF, 0xFF, 0xFF, 0x34, 0x12};
    assert_int_equal(dlc, 8);
    assert_memory_equal(d, want_t, 8);

    int64_t tv2[3] = {0xFFFF, 0x12345678, -32768};
    assert_int_equal(hx_pdo_pack(&t, tv2, d, NULL), HX_OK);
    const uint8_t want_t2[8] = {0xFF, 0xFF, 0x78, 0x56, 0x34, 0x12, 0x00, 0x80};
    assert_memory_equal(d, want_t2, 8);

    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    m.count = 3;
    m.entry[0] = (hx_pdo_entry){0x2000, 1, 8, true};
    m.entry[1] = (hx_pdo_entry){0x2000, 2, 8, false};
    m.entry[2] = (hx_pdo_entry){0x2000, 3, 32, false};
    int64_t mv[3] = {-128, 0xAB, 0xFFFFFFFFll};
    assert_int_equal(hx_pdo_pack(&m, mv, d, &dlc), HX_OK);
    const uint8_t want_m[6] = {0x80, 0xAB, 0xFF, 0xFF, 0xFF, 0xFF};
    assert_int_equal(dlc, 6);
    assert_memory_equal(d, want_m, 6);
}

static void test_pack_range(void **state)
{
    (void)state;
    hx_pdo_map r = rpdo1_map();
    uint8_t d[8];
    int64_t v[2] = {65536, 0}; /* u16 overflow */
    assert_int_equal(hx_pdo_pack(&r, v, d, NULL), HX_EINVAL);
    v[0] = -1;
    assert_int_equal(hx_pdo_pack(&r, v, d, NULL), HX_EINVAL);
    v[0] = 65535;
    v[1] = 32768;
    assert_int_equal(hx_pdo_pack(&r, v, d, NULL), HX_EINVAL);
    v[1] = -32769;
    assert_int_equal(hx_pdo_pack(&r, v, d, NULL), HX_EINVAL);
    v[1] = 32767;
    assert_int_equal(hx_pdo_pack(&r, v, d, NULL), HX_OK);
    assert_int_equal(hx_pdo_pack(&r, NULL, d, NULL), HX_EINVAL);
}

static void test_unpack_vectors(void **state)
{
    (void)state;
    hx_pdo_map t = tpdo1_map();
    int64_t v[3] = {0, 0, 0};
    const uint8_t a[8] = {0x37, 0x02, 0x00, 0x00, 0x00, 0x80, 0x18, 0xFC};
    assert_int_equal(hx_pdo_unpack(&t, a, 8, v), HX_OK);
    assert_int_equal(v[0], 0x0237);
    assert_true(v[1] == -2147483647ll - 1);
    assert_true(v[2] == -1000); /* 0xFC18 */

    hx_pdo_map m;
    memset(&m, 0, sizeof m);
    m.count = 2;
    m.entry[0] = (hx_pdo_entry){0x2000, 1, 32, false};
    m.entry[1] = (hx_pdo_entry){0x2000, 2, 8, true};
    const uint8_t b[5] = {0xFF, 0xFF, 0xFF, 0xFF, 0x7F};
    assert_int_equal(hx_pdo_unpack(&m, b, 5, v), HX_OK);
    assert_true(v[0] == 4294967295ll);
    assert_true(v[1] == 127);

    /* The wrong length is an error, and nothing is written. */
    v[0] = 42;
    assert_int_equal(hx_pdo_unpack(&m, b, 4, v), HX_EPROTO);
    assert_int_equal(hx_pdo_unpack(&m, b, 6, v), HX_EPROTO);
    assert_true(v[0] == 42);
}

static void test_frame_pack(void **state)
{
    (void)state;
    hx_pdo_map r = rpdo1_map();
    hx_can_frame f;
    int64_t v[2] = {0x0006, 250};
    assert_int_equal(hx_pdo_frame_pack(0x203, &r, v, &f), HX_OK);
    assert_int_equal(f.id, 0x203);
    assert_int_equal(f.flags, 0);
    assert_int_equal(f.dlc, 4);
    const uint8_t want[4] = {0x06, 0x00, 0xFA, 0x00};
    assert_memory_equal(f.data, want, 4);
    assert_int_equal(hx_pdo_frame_pack(0x800, &r, v, &f), HX_EINVAL);
}

/* ---- receive monitor ---------------------------------------------------- */

static void make_rx(hx_pdo_rx *rx)
{
    hx_pdo_rx_config c = hx_pdo_rx_default_config();
    assert_int_equal(c.deadline_us, 1500);
    c.cob_id = 0x181;
    c.map = tpdo1_map();
    assert_int_equal(hx_pdo_rx_init(rx, &c), HX_OK);
}

static hx_can_frame tpdo(uint32_t id, uint8_t dlc, uint64_t t_ns)
{
    const uint8_t d[8] = {0x37, 0x02, 0x10, 0x27, 0x00, 0x00, 0xF6, 0xFF};
    hx_can_frame f = hx_test_frame(id, 8, d);
    f.dlc = dlc; /* all eight bytes set whatever the DLC */
    f.timestamp_ns = t_ns;
    return f;
}

static void test_rx_on_time(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    hx_pdo_rx_sync(&rx, 10 * MS);
    hx_can_frame f = tpdo(0x181, 8, 10 * MS + 300 * US);
    assert_true(hx_pdo_rx_receive(&rx, &f));
    assert_int_equal(hx_pdo_rx_process(&rx, 11 * MS + 500 * US + 1, &rep), HX_OK);
    assert_int_equal(rep.cob_id, 0x181);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA);
    assert_true(rx.values[0] == 0x0237);
    assert_true(rx.values[1] == 10000);
    assert_true(rx.values[2] == -10);
    assert_int_equal(rx.missed_count, 0);
}

static void test_rx_foreign_frames(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    make_rx(&rx);
    hx_can_frame f = tpdo(0x182, 8, 1);
    assert_false(hx_pdo_rx_receive(&rx, &f));
    f.id = 0x181;
    f.flags = HX_CAN_FLAG_RTR;
    assert_false(hx_pdo_rx_receive(&rx, &f));
    f.flags = HX_CAN_FLAG_EFF;
    assert_false(hx_pdo_rx_receive(&rx, &f));
}

static void test_rx_deadline_edge(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    hx_pdo_rx_sync(&rx, 10 * MS);
    /* Exactly at the deadline is still in time. */
    assert_int_equal(hx_pdo_rx_process(&rx, 11 * MS + 500 * US, &rep), HX_OK);
    assert_int_equal(rep.events, 0);
    /* One nanosecond later it is missed, by 1 ns. */
    assert_int_equal(hx_pdo_rx_process(&rx, 11 * MS + 500 * US + 1, &rep), HX_ETIMEOUT);
    assert_int_equal(rep.events, HX_PDO_RX_MISSED);
    assert_int_equal(rep.late_ns, 1);
    assert_int_equal(rep.cob_id, 0x181);
    /* Reported once. */
    assert_int_equal(hx_pdo_rx_process(&rx, 11 * MS + 700 * US, &rep), HX_OK);
    assert_int_equal(rep.events, 0);
    /* The frame comes 300 µs late: data, flagged late by 300 µs. */
    hx_can_frame f = tpdo(0x181, 8, 11 * MS + 800 * US);
    assert_true(hx_pdo_rx_receive(&rx, &f));
    assert_int_equal(hx_pdo_rx_process(&rx, 11 * MS + 900 * US, &rep), HX_OK);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA | HX_PDO_RX_LATE);
    assert_int_equal(rep.late_ns, 300 * US);
    assert_int_equal(rx.missed_count, 1);
}

static void test_rx_frame_at_deadline_not_late(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    hx_pdo_rx_sync(&rx, 2 * MS);
    hx_can_frame f = tpdo(0x181, 8, 3 * MS + 500 * US);
    hx_pdo_rx_receive(&rx, &f);
    assert_int_equal(hx_pdo_rx_process(&rx, 3 * MS + 600 * US, &rep), HX_OK);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA);
}

static void test_rx_untimestamped_uses_now(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    hx_pdo_rx_sync(&rx, 0);
    hx_can_frame f = tpdo(0x181, 8, 0);
    hx_pdo_rx_receive(&rx, &f);
    assert_int_equal(hx_pdo_rx_process(&rx, 1 * MS + 600 * US, &rep), HX_OK);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA | HX_PDO_RX_LATE);
    assert_int_equal(rep.late_ns, 100 * US);
}

static void test_rx_bad_length(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    rx.values[0] = 77;
    hx_pdo_rx_sync(&rx, 10 * MS);
    hx_can_frame f = tpdo(0x181, 6, 10 * MS + 100 * US);
    assert_true(hx_pdo_rx_receive(&rx, &f));
    assert_int_equal(hx_pdo_rx_process(&rx, 10 * MS + 200 * US, &rep), HX_EPROTO);
    assert_int_equal(rep.events, HX_PDO_RX_BAD_LENGTH);
    assert_int_equal(rep.dlc, 6);
    assert_true(rx.values[0] == 77);
    assert_int_equal(rx.bad_length_count, 1);
    /* A bad frame does not meet the deadline. */
    assert_int_equal(hx_pdo_rx_process(&rx, 12 * MS, &rep), HX_ETIMEOUT);
    assert_int_equal(rep.events, HX_PDO_RX_MISSED);
    assert_int_equal(rep.late_ns, 500 * US);
    /* Too long is as wrong as too short. */
    f = tpdo(0x181, 8, 0);
    f.dlc = 7;
    hx_pdo_rx_receive(&rx, &f);
    assert_int_equal(hx_pdo_rx_process(&rx, 12 * MS, &rep), HX_EPROTO);
}

static void test_rx_sync_without_process(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    make_rx(&rx);
    /* Two SYNCs, no frame, no process in between: the first window is
     * missed by 12 - 11.5 ms as seen at the second SYNC. */
    hx_pdo_rx_sync(&rx, 10 * MS);
    hx_pdo_rx_sync(&rx, 12 * MS);
    assert_int_equal(hx_pdo_rx_process(&rx, 12 * MS + 100 * US, &rep), HX_ETIMEOUT);
    assert_int_equal(rep.events, HX_PDO_RX_MISSED);
    assert_int_equal(rep.late_ns, 500 * US);
    assert_int_equal(rx.missed_count, 1);
    /* A frame stored in a window and processed after the next SYNC still
     * counts for its own window. */
    hx_can_frame f = tpdo(0x181, 8, 12 * MS + 200 * US);
    hx_pdo_rx_receive(&rx, &f);
    hx_pdo_rx_sync(&rx, 14 * MS);
    assert_int_equal(hx_pdo_rx_process(&rx, 14 * MS + 100 * US, &rep), HX_OK);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA);
    assert_int_equal(rx.missed_count, 1);
    /* ...and the new window is still open. */
    assert_int_equal(hx_pdo_rx_process(&rx, 15 * MS + 500 * US + 1, &rep), HX_ETIMEOUT);
    assert_int_equal(rep.late_ns, 1);
    /* A frame of a window, stored after that window's deadline and
     * processed after the next SYNC, is late by its own window's measure:
     * SYNC at 16 ms (due 17.5), frame at 17.9 ms, SYNC at 18 ms. */
    hx_pdo_rx_sync(&rx, 16 * MS);
    f = tpdo(0x181, 8, 17 * MS + 900 * US);
    hx_pdo_rx_receive(&rx, &f);
    hx_pdo_rx_sync(&rx, 18 * MS);
    assert_int_equal(hx_pdo_rx_process(&rx, 18 * MS + 100 * US, &rep), HX_OK);
    assert_int_equal(rep.events, HX_PDO_RX_NEW_DATA | HX_PDO_RX_LATE);
    assert_int_equal(rep.late_ns, 400 * US);
    assert_int_equal(rx.missed_count, 2);
    /* ...and does not meet the window that is open now (due 19.5 ms). */
    assert_int_equal(hx_pdo_rx_process(&rx, 19 * MS + 500 * US + 1, &rep), HX_ETIMEOUT);
    assert_int_equal(rep.events, HX_PDO_RX_MISSED);
}

static void test_rx_monitoring_off(void **state)
{
    (void)state;
    hx_pdo_rx rx;
    hx_pdo_rx_report rep;
    hx_pdo_rx_config c = hx_pdo_rx_default_config();
    c.cob_id = 0x181;
    c.map = tpdo1_map();
    c.deadline_us = 0;
    assert_int_equal(hx_pdo_rx_init(&rx, &c), HX_OK);
    hx_pdo_rx_sync(&rx, 0);
    assert_int_equal(hx_pdo_rx_process(&rx, 1000 * MS, &rep), HX_OK);
    assert_int_equal(rep.events, 0);
    c.cob_id = 0x800;
    assert_int_equal(hx_pdo_rx_init(&rx, &c), HX_EINVAL);
}

/* ---- configuration --------------------------------------------------------- */

static hx_pdo_param rpdo1_param(uint8_t node)
{
    hx_pdo_param p;
    memset(&p, 0, sizeof p);
    p.dir = HX_PDO_RPDO;
    p.num = 1;
    p.cob_id = 0x200u + node;
    p.transmission_type = 1;
    p.enabled = true;
    p.map = rpdo1_map();
    return p;
}

static void test_config_steps(void **state)
{
    (void)state;
    hx_pdo_param p = rpdo1_param(1);
    hx_pdo_step s[HX_PDO_MAX_STEPS];
    size_t n = 0;
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_OK);
    assert_int_equal(n, 7);
    const struct { uint16_t i; uint8_t sub, size; uint32_t v; hx_pdo_step_kind k; } w[7] = {
        {0x1400, 1, 4, 0x80000201u, HX_PDO_STEP_DISABLE},
        {0x1400, 2, 1, 1, HX_PDO_STEP_TRANS_TYPE},
        {0x1600, 0, 1, 0, HX_PDO_STEP_MAP_CLEAR},
        {0x1600, 1, 4, 0x60400010u, HX_PDO_STEP_MAP_ENTRY},
        {0x1600, 2, 4, 0x60710010u, HX_PDO_STEP_MAP_ENTRY},
        {0x1600, 0, 1, 2, HX_PDO_STEP_MAP_COUNT},
        {0x1400, 1, 4, 0x00000201u, HX_PDO_STEP_ENABLE},
    };
    for (size_t k = 0; k < 7; k++) {
        assert_int_equal(s[k].index, w[k].i);
        assert_int_equal(s[k].sub, w[k].sub);
        assert_int_equal(s[k].size, w[k].size);
        assert_int_equal(s[k].value, w[k].v);
        assert_int_equal(s[k].kind, w[k].k);
    }
    assert_int_equal(hx_pdo_config_steps(&p, s, 6, &n), HX_ENOSPC);

    /* TPDO3 of node 5, disabled: one step on 0x1802. */
    p.dir = HX_PDO_TPDO;
    p.num = 3;
    p.cob_id = 0x385;
    p.enabled = false;
    assert_int_equal(hx_pdo_config_steps(&p, s, 1, &n), HX_OK);
    assert_int_equal(n, 1);
    assert_int_equal(s[0].index, 0x1802);
    assert_int_equal(s[0].value, 0x80000385u);

    p.num = 0;
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_EINVAL);
    p.num = 513;
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_EINVAL);
    p.num = 512;
    p.cob_id = 0x1000; /* beyond 11 bits */
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_EINVAL);
    p.cob_id = 0x40000385u; /* bit 30 (no RTR) is the drive's business: kept */
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_OK);
    assert_int_equal(s[0].index, 0x19FF);
    assert_int_equal(s[0].value, 0xC0000385u);
    p.enabled = true;
    p.map.count = 0;
    assert_int_equal(hx_pdo_config_steps(&p, s, HX_PDO_MAX_STEPS, &n), HX_EINVAL);
}

/* Drive the configurator against a scripted server: each request must equal
 * req[k]; the server answers with a download confirmation unless k == abort_at. */
static int run_script(hx_pdo_configurator *pc, hx_sdo_client *c, const uint8_t (*req)[8],
                      size_t nreq, size_t abort_at, uint32_t abort_code, size_t *sent)
{
    hx_can_frame tx;
    bool ready;
    int rc;
    uint64_t t = 0;
    *sent = 0;
    for (int guard = 0; guard < 100; guard++) {
        rc = hx_pdo_configurator_process(pc, t, &tx, &ready);
        t += 100 * US;
        if (ready) {
            assert_true(*sent < nreq);
            assert_int_equal(tx.id, 0x601);
            assert_int_equal(tx.dlc, 8);
            assert_memory_equal(tx.data, req[*sent], 8);
            hx_can_frame resp;
            memset(&resp, 0, sizeof resp);
            resp.id = 0x581;
            resp.dlc = 8;
            memcpy(&resp.data[1], &tx.data[1], 3);
            if (*sent == abort_at) {
                resp.data[0] = 0x80;
                resp.data[4] = (uint8_t)abort_code;
                resp.data[5] = (uint8_t)(abort_code >> 8);
                resp.data[6] = (uint8_t)(abort_code >> 16);
                resp.data[7] = (uint8_t)(abort_code >> 24);
            } else {
                resp.data[0] = 0x60;
            }
            assert_true(hx_sdo_client_rx(c, &resp));
            (*sent)++;
        }
        if (rc != HX_EBUSY)
            return rc;
    }
    fail_msg("configurator did not finish");
    return HX_EINVAL;
}

static const uint8_t rpdo1_frames[7][8] = {
    {0x23, 0x00, 0x14, 0x01, 0x01, 0x02, 0x00, 0x80}, /* disable, COB-ID 0x201 */
    {0x2F, 0x00, 0x14, 0x02, 0x01, 0x00, 0x00, 0x00}, /* transmission type 1 */
    {0x2F, 0x00, 0x16, 0x00, 0x00, 0x00, 0x00, 0x00}, /* mapping count 0 */
    {0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60}, /* 0x60400010 controlword */
    {0x23, 0x00, 0x16, 0x02, 0x10, 0x00, 0x71, 0x60}, /* 0x60710010 target torque */
    {0x2F, 0x00, 0x16, 0x00, 0x02, 0x00, 0x00, 0x00}, /* mapping count 2 */
    {0x23, 0x00, 0x14, 0x01, 0x01, 0x02, 0x00, 0x00}, /* enable, COB-ID 0x201 */
};

static void test_configurator_frames(void **state)
{
    (void)state;
    hx_sdo_client c;
    hx_sdo_client_config cc = hx_sdo_client_default_config(1);
    assert_int_equal(hx_sdo_client_init(&c, &cc), HX_OK);
    hx_pdo_configurator pc;
    hx_pdo_param p = rpdo1_param(1);
    assert_int_equal(hx_pdo_configurator_start(&pc, &c, &p), HX_OK);
    size_t sent;
    assert_int_equal(run_script(&pc, &c, rpdo1_frames, 7, 99, 0, &sent), HX_OK);
    assert_int_equal(sent, 7);
    hx_pdo_config_result r = hx_pdo_configurator_result(&pc);
    assert_int_equal(r.status, HX_OK);
    assert_int_equal(r.step, 7);
    /* Done stays done. */
    hx_can_frame tx;
    bool ready;
    assert_int_equal(hx_pdo_configurator_process(&pc, 0, &tx, &ready), HX_OK);
    assert_false(ready);
}

static void test_configurator_abort_mid(void **state)
{
    (void)state;
    hx_sdo_client c;
    hx_sdo_client_config cc = hx_sdo_client_default_config(1);
    hx_sdo_client_init(&c, &cc);
    hx_pdo_configurator pc;
    hx_pdo_param p = rpdo1_param(1);
    assert_int_equal(hx_pdo_configurator_start(&pc, &c, &p), HX_OK);
    size_t sent;
    /* The drive refuses the target-torque entry: cannot be mapped. */
    assert_int_equal(run_script(&pc, &c, rpdo1_frames, 7, 4, 0x06040041u, &sent), HX_EPROTO);
    assert_int_equal(sent, 5); /* nothing after the refused step */
    hx_pdo_config_result r = hx_pdo_configurator_result(&pc);
    assert_int_equal(r.status, HX_EPROTO);
    assert_int_equal(r.step, 4);
    assert_int_equal(r.what.kind, HX_PDO_STEP_MAP_ENTRY);
    assert_int_equal(r.what.index, 0x1600);
    assert_int_equal(r.what.sub, 2);
    assert_int_equal(r.abort_code, 0x06040041u);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_SERVER);
    assert_string_equal(hx_pdo_step_kind_str(r.what.kind), "mapping entry");
}

static void test_configurator_timeout(void **state)
{
    (void)state;
    hx_sdo_client c;
    hx_sdo_client_config cc = hx_sdo_client_default_config(1);
    cc.timeout_ms = 100;
    hx_sdo_client_init(&c, &cc);
    hx_pdo_configurator pc;
    hx_pdo_param p = rpdo1_param(1);
    hx_pdo_configurator_start(&pc, &c, &p);
    hx_can_frame tx;
    bool ready;
    assert_int_equal(hx_pdo_configurator_process(&pc, 0, &tx, &ready), HX_EBUSY);
    assert_true(ready);
    assert_memory_equal(tx.data, rpdo1_frames[0], 8);
    assert_int_equal(hx_pdo_configurator_process(&pc, 99 * MS, &tx, &ready), HX_EBUSY);
    assert_false(ready);
    assert_int_equal(hx_pdo_configurator_process(&pc, 100 * MS, &tx, &ready), HX_ETIMEOUT);
    assert_true(ready); /* the client's abort 0x05040000 to the server */
    const uint8_t abort[8] = {0x80, 0x00, 0x14, 0x01, 0x00, 0x00, 0x04, 0x05};
    assert_memory_equal(tx.data, abort, 8);
    hx_pdo_config_result r = hx_pdo_configurator_result(&pc);
    assert_int_equal(r.step, 0);
    assert_int_equal(r.what.kind, HX_PDO_STEP_DISABLE);
    assert_int_equal(r.abort_code, 0x05040000u);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_CLIENT);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_entry_words),
    cmocka_unit_test(test_map_check),
    cmocka_unit_test(test_map_limit_64_bits),
    cmocka_unit_test(test_pack_vectors),
    cmocka_unit_test(test_pack_range),
    cmocka_unit_test(test_unpack_vectors),
    cmocka_unit_test(test_frame_pack),
    cmocka_unit_test(test_rx_on_time),
    cmocka_unit_test(test_rx_foreign_frames),
    cmocka_unit_test(test_rx_deadline_edge),
    cmocka_unit_test(test_rx_frame_at_deadline_not_late),
    cmocka_unit_test(test_rx_untimestamped_uses_now),
    cmocka_unit_test(test_rx_bad_length),
    cmocka_unit_test(test_rx_sync_without_process),
    cmocka_unit_test(test_rx_monitoring_off),
    cmocka_unit_test(test_config_steps),
    cmocka_unit_test(test_configurator_frames),
    cmocka_unit_test(test_configurator_abort_mid),
    cmocka_unit_test(test_configurator_timeout),
};
HX_TEST_MAIN("co_pdo", tests)
