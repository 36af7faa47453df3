/*
 * SDO client.  Every expected frame is written by hand from the CiA 301
 * command-byte layouts (7.2.4.3): ccs/scs in bits 7..5, toggle bit 4, n (bytes
 * without data) and the e/s or c flags below, index little-endian in bytes 1-2,
 * sub-index in byte 3, data or abort code (little-endian) in bytes 4..7.
 */
#include "hx_test.h"

#include "../support/can_test.h"
#include "hexavis/co_sdo.h"
#include "hexavis/status.h"

#include <string.h>

#define NODE 5u
#define C2S 0x605u /* 0x600 + 5 */
#define S2C 0x585u /* 0x580 + 5 */
#define MS 1000000ull

typedef struct fix {
    hx_sdo_client c;
    hx_can_frame tx;
    bool ready;
    uint64_t now;
} fix;

static void fix_init(fix *x, uint32_t timeout_ms)
{
    hx_sdo_client_config cfg = hx_sdo_client_default_config(NODE);
    cfg.timeout_ms = timeout_ms;
    assert_int_equal(hx_sdo_client_init(&x->c, &cfg), HX_OK);
    x->ready = false;
    x->now = 1000u * MS;
}

static int step(fix *x)
{
    return hx_sdo_client_process(&x->c, x->now, &x->tx, &x->ready);
}

#define BYTES8(...) ((const uint8_t[8]){__VA_ARGS__})

/* The server's reply: store it, as the CAN receive path would. */
#define REPLY(x, ...)                                                          \
    do {                                                                       \
        hx_can_frame r_ = hx_test_frame(S2C, 8, BYTES8(__VA_ARGS__));                 \
        assert_true(hx_sdo_client_rx(&(x)->c, &r_));                           \
    } while (0)

static void assert_frame(const hx_can_frame *f, uint32_t id, const uint8_t *d)
{
    assert_int_equal(f->id, id);
    assert_int_equal(f->dlc, 8);
    assert_int_equal(f->flags, 0);
    assert_memory_equal(f->data, d, 8);
}

/* process() must hand out exactly this request and keep going. */
#define EXPECT_TX(x, ...)                                                      \
    do {                                                                       \
        assert_int_equal(step(x), HX_EBUSY);                                   \
        assert_true((x)->ready);                                               \
        assert_frame(&(x)->tx, C2S, BYTES8(__VA_ARGS__));                      \
    } while (0)

static hx_sdo_client_result result(const fix *x)
{
    hx_sdo_client_result r;
    assert_int_equal(hx_sdo_client_result_get(&x->c, &r), HX_OK);
    return r;
}

/* ---- configuration ---------------------------------------------------- */

static void test_default_config(void **state)
{
    (void)state;
    hx_sdo_client_config cfg = hx_sdo_client_default_config(0x22);
    assert_int_equal(cfg.node_id, 0x22);
    assert_int_equal(cfg.cob_id_c2s, 0x622);
    assert_int_equal(cfg.cob_id_s2c, 0x5A2);
    assert_true(cfg.timeout_ms > 0);
}

static void test_init_rejects(void **state)
{
    (void)state;
    hx_sdo_client c;
    hx_sdo_client_config cfg = hx_sdo_client_default_config(1);
    assert_int_equal(hx_sdo_client_init(NULL, &cfg), HX_EINVAL);
    assert_int_equal(hx_sdo_client_init(&c, NULL), HX_EINVAL);
    cfg.node_id = 0;
    assert_int_equal(hx_sdo_client_init(&c, &cfg), HX_EINVAL);
    cfg.node_id = 128;
    assert_int_equal(hx_sdo_client_init(&c, &cfg), HX_EINVAL);
    cfg = hx_sdo_client_default_config(1);
    cfg.cob_id_c2s = 0x800;
    assert_int_equal(hx_sdo_client_init(&c, &cfg), HX_EINVAL);
    cfg = hx_sdo_client_default_config(1);
    cfg.cob_id_s2c = 0x800;
    assert_int_equal(hx_sdo_client_init(&c, &cfg), HX_EINVAL);
    cfg = hx_sdo_client_default_config(1);
    cfg.timeout_ms = 0;
    assert_int_equal(hx_sdo_client_init(&c, &cfg), HX_EINVAL);
}

static void test_custom_cob_ids(void **state)
{
    (void)state;
    fix x;
    hx_sdo_client_config cfg = hx_sdo_client_default_config(NODE);
    cfg.cob_id_c2s = 0x640;
    cfg.cob_id_s2c = 0x5C0;
    assert_int_equal(hx_sdo_client_init(&x.c, &cfg), HX_OK);
    x.now = 0;
    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x1000, 0), HX_OK);
    assert_int_equal(step(&x), HX_EBUSY);
    assert_true(x.ready);
    assert_frame(&x.tx, 0x640, BYTES8(0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0));
    hx_can_frame wrong =
        hx_test_frame(S2C, 8, BYTES8(0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00));
    assert_false(hx_sdo_client_rx(&x.c, &wrong));
    hx_can_frame right = wrong;
    right.id = 0x5C0;
    assert_true(hx_sdo_client_rx(&x.c, &right));
    assert_int_equal(step(&x), HX_OK);
    uint32_t v;
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_OK);
    assert_int_equal(v, 0x00020192); /* CiA 402 device type, servo */
}

/* ---- expedited download ------------------------------------------------ */

static void test_download_u32_expedited(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(step(&x), HX_OK); /* idle */
    assert_false(x.ready);
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 0x12345678u), HX_OK);
    assert_true(hx_sdo_client_busy(&x.c));
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x78, 0x56, 0x34, 0x12);
    assert_int_equal(step(&x), HX_EBUSY); /* waiting, nothing to send */
    assert_false(x.ready);
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_false(x.ready);
    assert_false(hx_sdo_client_busy(&x.c));
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.status, HX_OK);
    assert_int_equal(r.size, 4);
    assert_int_equal(r.abort_code, 0);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_NONE);
    assert_int_equal(r.index, 0x1017);
    assert_int_equal(r.subindex, 0);
    assert_int_equal(step(&x), HX_OK); /* sticky */
}

static void test_download_typed_command_bytes(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    /* 1 byte: n = 3 -> 0x2F; 2 bytes: n = 2 -> 0x2B; 3 bytes: n = 1 -> 0x27 */
    assert_int_equal(hx_sdo_client_download_u8(&x.c, 0x6060, 0x00, 0x08), HX_OK);
    EXPECT_TX(&x, 0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0);
    REPLY(&x, 0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);

    assert_int_equal(hx_sdo_client_download_u16(&x.c, 0x6040, 0x00, 0x000F), HX_OK);
    EXPECT_TX(&x, 0x2B, 0x40, 0x60, 0x00, 0x0F, 0x00, 0, 0);
    REPLY(&x, 0x60, 0x40, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);

    assert_int_equal(hx_sdo_client_download_i8(&x.c, 0x2001, 0x02, -1), HX_OK);
    EXPECT_TX(&x, 0x2F, 0x01, 0x20, 0x02, 0xFF, 0, 0, 0);
    REPLY(&x, 0x60, 0x01, 0x20, 0x02, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);

    assert_int_equal(hx_sdo_client_download_i16(&x.c, 0x6071, 0x00, -300), HX_OK);
    EXPECT_TX(&x, 0x2B, 0x71, 0x60, 0x00, 0xD4, 0xFE, 0, 0); /* -300 = 0xFED4 */
    REPLY(&x, 0x60, 0x71, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);

    assert_int_equal(hx_sdo_client_download_i32(&x.c, 0x607A, 0x00, -100000), HX_OK);
    EXPECT_TX(&x, 0x23, 0x7A, 0x60, 0x00, 0x60, 0x79, 0xFE, 0xFF); /* 0xFFFE7960 */
    REPLY(&x, 0x60, 0x7A, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);

    const uint8_t three[3] = {0xAA, 0xBB, 0xCC};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x2002, 0x03, three, 3), HX_OK);
    EXPECT_TX(&x, 0x27, 0x02, 0x20, 0x03, 0xAA, 0xBB, 0xCC, 0);
    REPLY(&x, 0x60, 0x02, 0x20, 0x03, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(result(&x).size, 3);
}

static void test_download_expedited_copies_data(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t v[2] = {0x34, 0x12};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1017, 0, v, 2), HX_OK);
    v[0] = v[1] = 0; /* the caller may reuse it at once */
    EXPECT_TX(&x, 0x2B, 0x17, 0x10, 0x00, 0x34, 0x12, 0, 0);
}

static void test_download_rejects(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t b[8] = {0};
    assert_int_equal(hx_sdo_client_download(NULL, 0x1000, 0, b, 1), HX_EINVAL);
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1000, 0, NULL, 1), HX_EINVAL);
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1000, 0, b, 0), HX_EINVAL);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0, NULL, 4), HX_EINVAL);
    assert_int_equal(hx_sdo_client_upload(NULL, 0x1000, 0, b, 4), HX_EINVAL);
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1000, 0, b, 1), HX_OK);
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1000, 0, b, 1), HX_EBUSY);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0, b, 8), HX_EBUSY);
    assert_int_equal(hx_sdo_client_process(&x.c, 0, NULL, &x.ready), HX_EINVAL);
    assert_int_equal(hx_sdo_client_process(&x.c, 0, &x.tx, NULL), HX_EINVAL);
    assert_int_equal(hx_sdo_client_process(NULL, 0, &x.tx, &x.ready), HX_EINVAL);
    assert_int_equal(hx_sdo_client_result_get(&x.c, NULL), HX_EINVAL);
    assert_false(hx_sdo_client_busy(NULL));
}

/* ---- expedited upload -------------------------------------------------- */

static void test_upload_expedited_u16(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x6041, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0);
    /* scs 2, n = 2, e = 1, s = 1: 0x4B, statusword 0x0237 */
    REPLY(&x, 0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0x00, 0x00);
    assert_int_equal(step(&x), HX_OK);
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.size, 2);
    assert_true(r.size_indicated);
    assert_int_equal(r.indicated_size, 2);
    uint16_t v = 0;
    assert_int_equal(hx_sdo_client_value_u16(&x.c, &v), HX_OK);
    assert_int_equal(v, 0x0237);
    uint32_t v32;
    uint8_t v8;
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v32), HX_EPROTO);
    assert_int_equal(hx_sdo_client_value_u8(&x.c, &v8), HX_EPROTO);
    assert_int_equal(hx_sdo_client_value_u16(&x.c, NULL), HX_EINVAL);
}

static void test_upload_expedited_signed(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    int32_t i32;
    int16_t i16;
    int8_t i8;
    uint8_t u8;

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x6064, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x64, 0x60, 0x00, 0xFE, 0xFF, 0xFF, 0xFF);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(hx_sdo_client_value_i32(&x.c, &i32), HX_OK);
    assert_int_equal(i32, -2);

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x6077, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x77, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x4B, 0x77, 0x60, 0x00, 0x00, 0x80, 0x00, 0x00);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(hx_sdo_client_value_i16(&x.c, &i16), HX_OK);
    assert_int_equal(i16, -32768);

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x6061, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x4F, 0x61, 0x60, 0x00, 0xFD, 0x00, 0x00, 0x00); /* n = 3 */
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(hx_sdo_client_value_i8(&x.c, &i8), HX_OK);
    assert_int_equal(i8, -3);
    assert_int_equal(hx_sdo_client_value_u8(&x.c, &u8), HX_OK);
    assert_int_equal(u8, 0xFD);
}

static void test_upload_expedited_size_unspecified(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x1001, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x01, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x42, 0x01, 0x10, 0x00, 0x81, 0x00, 0x00, 0x00); /* e = 1, s = 0 */
    assert_int_equal(step(&x), HX_OK);
    hx_sdo_client_result r = result(&x);
    assert_false(r.size_indicated);
    assert_int_equal(r.size, 4);
    uint8_t v8;
    uint32_t v32;
    assert_int_equal(hx_sdo_client_value_u8(&x.c, &v8), HX_OK);
    assert_int_equal(v8, 0x81);
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v32), HX_OK);
    assert_int_equal(v32, 0x81);
}

static void test_value_getter_state(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint32_t v;
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_ESTATE); /* nothing yet */
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0, 1), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x01, 0, 0, 0);
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_ESTATE); /* running */
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_ESTATE); /* a download */

    uint8_t buf[4];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x00, 0x10, 0x00, 1, 2, 3, 4);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_ESTATE); /* caller's buffer */
    assert_memory_equal(buf, BYTES8(1, 2, 3, 4), 4);

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x1000, 0), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x02, 0x06);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_int_equal(hx_sdo_client_value_u32(&x.c, &v), HX_ESTATE); /* failed */
}

/* ---- segmented upload --------------------------------------------------- */

/* 0x1008 manufacturer device name "HEXAVIS-DRIVE", 13 bytes: one full
 * segment (7 bytes, t = 0) then 6 bytes (t = 1, n = 1, c = 1: 0x13). */
static void test_upload_segmented(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    char buf[32];
    memset(buf, 0, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x0D, 0x00, 0x00, 0x00);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 'H', 'E', 'X', 'A', 'V', 'I', 'S');
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x13, '-', 'D', 'R', 'I', 'V', 'E', 0);
    assert_int_equal(step(&x), HX_OK);
    assert_false(x.ready);
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.size, 13);
    assert_true(r.size_indicated);
    assert_int_equal(r.indicated_size, 13);
    assert_string_equal(buf, "HEXAVIS-DRIVE");
}

/* Toggle keeps alternating 0, 1, 0 over three segments; no size given. */
static void test_upload_segmented_no_size(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[20];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1009, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x09, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x09, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x10, 8, 9, 10, 11, 12, 13, 14);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x0B, 15, 16, 0, 0, 0, 0, 0); /* t = 0, n = 5, c = 1 */
    assert_int_equal(step(&x), HX_OK);
    hx_sdo_client_result r = result(&x);
    assert_false(r.size_indicated);
    assert_int_equal(r.size, 16);
    for (int i = 0; i < 16; i++)
        assert_int_equal(buf[i], i + 1);
}

static void test_upload_toggle_error(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[32];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x0D, 0x00, 0x00, 0x00);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x10, 'H', 'E', 'X', 'A', 'V', 'I', 'S'); /* t = 1, expected 0 */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05));
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.abort_code, 0x05030000);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_CLIENT);
    assert_int_equal(step(&x), HX_EPROTO); /* sticky, abort sent once */
    assert_false(x.ready);
}

static void test_upload_toggle_error_second_segment(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[32];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x01, 1, 2, 3, 4, 5, 6, 7); /* repeated t = 0 */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05));
}

static void test_upload_buffer_too_small(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[8];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x0D, 0x00, 0x00, 0x00);
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05));
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.status, HX_ENOSPC);
    assert_int_equal(r.abort_code, 0x05040005);
    assert_true(r.size_indicated);
    assert_int_equal(r.indicated_size, 13);
}

static void test_upload_size_query(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, NULL, 0), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x2C, 0x01, 0x00, 0x00); /* 300 bytes */
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05));
    assert_int_equal(result(&x).indicated_size, 300);
}

/* A size query of an empty value: the server can only say 0 bytes through
 * a segmented answer (an expedited one carries 1 to 4), which then ends on
 * an empty last segment (t = 0, n = 7, c: 0x0F) with no buffer behind it. */
static void test_upload_size_query_empty(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x2000, 0x00, NULL, 0), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x20, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x00, 0x20, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x0F, 0, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_false(x.ready);
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.status, HX_OK);
    assert_int_equal(r.size, 0);
    assert_true(r.size_indicated);
    assert_int_equal(r.indicated_size, 0);
}

static void test_upload_expedited_too_big(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[2] = {0xEE, 0xEE};
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x00, 0x10, 0x00, 1, 2, 3, 4);
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_false(x.ready); /* the server has finished: nothing to abort */
    assert_int_equal(result(&x).indicated_size, 4);
    assert_int_equal(buf[0], 0xEE); /* untouched */
}

static void test_upload_unindicated_overflow(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[10];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x10, 8, 9, 10, 11, 12, 13, 14); /* 14 > 10 */
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05));
}

static void test_upload_size_mismatch(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[32];
    /* indicated 10, the server sends 7 + 2 and says it is done */
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 10, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1B, 8, 9, 0, 0, 0, 0, 0); /* t = 1, n = 5, c = 1 */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x13, 0x00, 0x07, 0x06));

    /* indicated 5, the first segment already brings 7 */
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 5, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x12, 0x00, 0x07, 0x06));
}

/* ---- buffer limits, exactly at and one byte past -------------------------- */

#define FILL 0xEEu

static void assert_untouched(const uint8_t *b, size_t from, size_t to)
{
    for (size_t i = from; i < to; i++)
        assert_int_equal(b[i], FILL);
}

/* Expedited replies carry 4 - n bytes (n in bits 3..2 of 0x43/0x47/0x4B/0x4F),
 * or 4 when the size is not indicated (0x42). */
static void test_upload_expedited_buffer_limit(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[8];
    memset(buf, FILL, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0x00, buf, 4), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x00, 0x10, 0x00, 1, 2, 3, 4);
    assert_int_equal(step(&x), HX_OK);
    assert_memory_equal(buf, BYTES8(1, 2, 3, 4), 4);
    assert_untouched(buf, 4, sizeof buf);

    memset(buf, FILL, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1000, 0x00, buf, 3), HX_OK);
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x00, 0x10, 0x00, 1, 2, 3, 4);
    int rc = step(&x);
    assert_untouched(buf, 3, sizeof buf); /* nothing past the 3 bytes given */
    assert_int_equal(rc, HX_ENOSPC);
    assert_untouched(buf, 0, 3);
    assert_false(x.ready);
    assert_int_equal(result(&x).indicated_size, 4);

    assert_int_equal(hx_sdo_client_upload(&x.c, 0x6041, 0x00, buf, 2), HX_OK);
    EXPECT_TX(&x, 0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_memory_equal(buf, BYTES8(0x37, 0x02), 2);
    assert_untouched(buf, 2, sizeof buf);

    memset(buf, FILL, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x6041, 0x00, buf, 1), HX_OK);
    EXPECT_TX(&x, 0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0);
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_untouched(buf, 0, sizeof buf);

    /* size not indicated: four bytes, so three are too few */
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1001, 0x00, buf, 3), HX_OK);
    EXPECT_TX(&x, 0x40, 0x01, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x42, 0x01, 0x10, 0x00, 0x81, 0, 0, 0);
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_untouched(buf, 0, sizeof buf);
}

/* An 8-byte buffer: the server indicates 8 (fits) or 9 (refused at the
 * initiate response, abort 0x05040005). */
static void test_upload_indicated_size_buffer_limit(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[12];
    memset(buf, FILL, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, 8), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 9, 0, 0, 0);
    assert_int_equal(step(&x), HX_ENOSPC);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05));
    assert_int_equal(result(&x).indicated_size, 9);

    /* 8: a full segment, then 1 byte (t = 1, n = 6, c: 0x1D) */
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, 8), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 8, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1D, 8, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(result(&x).size, 8);
    assert_memory_equal(buf, BYTES8(1, 2, 3, 4, 5, 6, 7, 8), 8);
    assert_untouched(buf, 8, sizeof buf);
}

/* No size indicated: only the segment that crosses the buffer's end can
 * be refused, and nothing may land past that end. */
static void test_upload_unindicated_buffer_limit(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[12];
    memset(buf, FILL, sizeof buf);
    /* 7 + 2 (t = 1, n = 5, c: 0x1B) into 8 */
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, 8), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1B, 8, 9, 0, 0, 0, 0, 0);
    int rc = step(&x);
    assert_untouched(buf, 8, sizeof buf);
    assert_int_equal(rc, HX_ENOSPC);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05));

    /* 7 + 1 fills it exactly */
    memset(buf, FILL, sizeof buf);
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, 8), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1D, 8, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(result(&x).size, 8);
    assert_memory_equal(buf, BYTES8(1, 2, 3, 4, 5, 6, 7, 8), 8);
    assert_untouched(buf, 8, sizeof buf);
}

/* Indicated 8, room for 32: a last segment bringing the 9th byte is "too
 * long" (0x06070012), not "too short"; one bringing the 8th completes. */
static void test_upload_segment_one_past_indicated(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[32];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 8, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1B, 8, 9, 0, 0, 0, 0, 0); /* t = 1, n = 5, c */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x12, 0x00, 0x07, 0x06));
    assert_int_equal(result(&x).abort_code, 0x06070012u);

    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 8, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    EXPECT_TX(&x, 0x70, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x1D, 8, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_int_equal(result(&x).size, 8);
}

/* ---- segmented download ------------------------------------------------- */

/* 10 bytes: init 0x21 with size 10, then 7 bytes (0x00) and 3 bytes
 * (t = 1, n = 4, c = 1: 0x19); the server confirms with 0x20 / 0x30. */
static void test_download_segmented(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint8_t data[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x2000, 0x01, data, sizeof data), HX_OK);
    EXPECT_TX(&x, 0x21, 0x00, 0x20, 0x01, 0x0A, 0x00, 0x00, 0x00);
    REPLY(&x, 0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x00, 1, 2, 3, 4, 5, 6, 7);
    assert_int_equal(result(&x).size, 0);
    REPLY(&x, 0x20, 0, 0, 0, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x19, 8, 9, 10, 0, 0, 0, 0);
    assert_int_equal(result(&x).size, 7);
    REPLY(&x, 0x30, 0, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
    assert_false(x.ready);
    assert_int_equal(result(&x).size, 10);
}

/* 14 bytes: two full segments, the second one last (t = 1, n = 0, c = 1: 0x11). */
static void test_download_segmented_exact_multiple(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t data[14];
    for (int i = 0; i < 14; i++)
        data[i] = (uint8_t)(0xA0 + i);
    assert_int_equal(hx_sdo_client_download(&x.c, 0x1010, 0x01, data, sizeof data), HX_OK);
    EXPECT_TX(&x, 0x21, 0x10, 0x10, 0x01, 0x0E, 0x00, 0x00, 0x00);
    REPLY(&x, 0x60, 0x10, 0x10, 0x01, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x00, 0xA0, 0xA1, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6);
    REPLY(&x, 0x20, 0, 0, 0, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x11, 0xA7, 0xA8, 0xA9, 0xAA, 0xAB, 0xAC, 0xAD);
    REPLY(&x, 0x30, 0, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
}

static void test_download_toggle_error(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint8_t data[10] = {0};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x2000, 0x01, data, sizeof data), HX_OK);
    EXPECT_TX(&x, 0x21, 0x00, 0x20, 0x01, 0x0A, 0x00, 0x00, 0x00);
    REPLY(&x, 0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x00, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x30, 0, 0, 0, 0, 0, 0, 0); /* t = 1 for a t = 0 segment */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x00, 0x20, 0x01, 0x00, 0x00, 0x03, 0x05));
    assert_int_equal(result(&x).abort_code, HX_SDO_ABORT_TOGGLE);
}

static void test_download_server_abort_mid_transfer(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint8_t data[10] = {0};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x2000, 0x01, data, sizeof data), HX_OK);
    EXPECT_TX(&x, 0x21, 0x00, 0x20, 0x01, 0x0A, 0x00, 0x00, 0x00);
    REPLY(&x, 0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x00, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x80, 0x00, 0x20, 0x01, 0x22, 0x00, 0x00, 0x08); /* device state */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_false(x.ready); /* no answer to an abort */
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_SERVER);
    assert_int_equal(r.abort_code, 0x08000022);
    assert_int_equal(r.size, 0);
    assert_false(hx_sdo_client_busy(&x.c));
}

static void test_server_abort_initiate(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_download_u16(&x.c, 0x1000, 0x00, 7), HX_OK);
    EXPECT_TX(&x, 0x2B, 0x00, 0x10, 0x00, 0x07, 0x00, 0, 0);
    REPLY(&x, 0x80, 0x00, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_false(x.ready);
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.abort_code, 0x06010002);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_SERVER);
    assert_string_equal(hx_sdo_abort_str(r.abort_code), "attempt to write a read only object");

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x2FFF, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0xFF, 0x2F, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x80, 0xFF, 0x2F, 0x00, 0x00, 0x00, 0x02, 0x06);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_int_equal(result(&x).abort_code, HX_SDO_ABORT_NO_OBJECT);
}

static void test_server_abort_during_upload_segments(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    uint8_t buf[32];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x0D, 0x00, 0x00, 0x00);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x00, 0x08);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_false(x.ready);
    assert_int_equal(result(&x).abort_code, HX_SDO_ABORT_GENERAL);
    assert_int_equal(result(&x).origin, HX_SDO_ORIGIN_SERVER);
}

/* ---- response validation ----------------------------------------------- */

static void test_response_index_mismatch(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    REPLY(&x, 0x60, 0x16, 0x10, 0x00, 0, 0, 0, 0); /* 0x1016 */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x17, 0x10, 0x00, 0x43, 0x00, 0x04, 0x06));
    assert_int_equal(result(&x).origin, HX_SDO_ORIGIN_CLIENT);

    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x1018, 0x01), HX_OK);
    EXPECT_TX(&x, 0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0);
    REPLY(&x, 0x43, 0x18, 0x10, 0x02, 1, 0, 0, 0); /* sub-index 2 */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x18, 0x10, 0x01, 0x43, 0x00, 0x04, 0x06));
}

static void test_response_wrong_dlc(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    hx_can_frame f = hx_test_frame(S2C, 4, BYTES8(0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0));
    assert_true(hx_sdo_client_rx(&x.c, &f));
    assert_int_equal(step(&x), HX_EPROTO);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x17, 0x10, 0x00, 0x00, 0x00, 0x00, 0x08));
    assert_int_equal(result(&x).origin, HX_SDO_ORIGIN_CLIENT);
    assert_false(hx_sdo_client_busy(&x.c));
    /* cleared: the next transfer works */
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_OK);
}

static void test_response_bad_command(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    /* a download segment response where the initiate response is due */
    assert_int_equal(hx_sdo_client_download_u8(&x.c, 0x6060, 0x00, 1), HX_OK);
    EXPECT_TX(&x, 0x2F, 0x60, 0x60, 0x00, 0x01, 0, 0, 0);
    REPLY(&x, 0x20, 0x60, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x60, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05));

    /* a download response to an upload */
    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x6061, 0x00), HX_OK);
    EXPECT_TX(&x, 0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x60, 0x61, 0x60, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x61, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05));

    /* scs 7 (reserved) during segments */
    uint8_t buf[16];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    EXPECT_TX(&x, 0x60, 0, 0, 0, 0, 0, 0, 0);
    REPLY(&x, 0xE0, 0, 0, 0, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_EPROTO);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05));
}

/* ---- timeouts ------------------------------------------------------------ */

static void test_timeout_edge(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint64_t t0 = x.now;
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    x.now = t0 + 100 * MS - 1;
    assert_int_equal(step(&x), HX_EBUSY);
    assert_false(x.ready);
    x.now = t0 + 100 * MS;
    assert_int_equal(step(&x), HX_ETIMEOUT);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x17, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05));
    hx_sdo_client_result r = result(&x);
    assert_int_equal(r.abort_code, 0x05040000);
    assert_int_equal(r.origin, HX_SDO_ORIGIN_CLIENT);
    x.now += 1;
    assert_int_equal(step(&x), HX_ETIMEOUT);
    assert_false(x.ready);
    /* a late response finds the client idle and changes nothing */
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    assert_int_equal(step(&x), HX_ETIMEOUT);
}

/* The timer starts when the request is handed out, not when it is queued. */
static void test_timeout_starts_at_handout(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 50);
    assert_int_equal(hx_sdo_client_upload_value(&x.c, 0x1000, 0), HX_OK);
    x.now += 500 * MS;
    const uint64_t t1 = x.now;
    EXPECT_TX(&x, 0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0);
    x.now = t1 + 50 * MS - 1;
    assert_int_equal(step(&x), HX_EBUSY);
    x.now = t1 + 50 * MS;
    assert_int_equal(step(&x), HX_ETIMEOUT);
}

/* Each segment re-arms the timer. */
static void test_timeout_in_segments(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint8_t data[10] = {0};
    assert_int_equal(hx_sdo_client_download(&x.c, 0x2000, 0x01, data, sizeof data), HX_OK);
    EXPECT_TX(&x, 0x21, 0x00, 0x20, 0x01, 0x0A, 0x00, 0x00, 0x00);
    x.now += 90 * MS;
    REPLY(&x, 0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0);
    const uint64_t t1 = x.now;
    EXPECT_TX(&x, 0x00, 0, 0, 0, 0, 0, 0, 0);
    x.now = t1 + 100 * MS - 1;
    assert_int_equal(step(&x), HX_EBUSY);
    x.now = t1 + 100 * MS;
    assert_int_equal(step(&x), HX_ETIMEOUT);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x00, 0x20, 0x01, 0x00, 0x00, 0x04, 0x05));
}

/* A response stored before the call at the deadline wins over the timeout. */
static void test_response_at_deadline_accepted(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    const uint64_t t0 = x.now;
    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    x.now = t0 + 100 * MS;
    assert_int_equal(step(&x), HX_OK);
    assert_false(x.ready);
}

/* ---- caller abort, receive filter ---------------------------------------- */

static void test_caller_abort(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    assert_int_equal(hx_sdo_client_abort(&x.c, HX_SDO_ABORT_GENERAL), HX_ESTATE);
    assert_int_equal(hx_sdo_client_abort(NULL, HX_SDO_ABORT_GENERAL), HX_EINVAL);
    uint8_t buf[32];
    assert_int_equal(hx_sdo_client_upload(&x.c, 0x1008, 0x00, buf, sizeof buf), HX_OK);
    EXPECT_TX(&x, 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0);
    assert_int_equal(hx_sdo_client_abort(&x.c, HX_SDO_ABORT_DATA_LOCAL_CTRL), HX_OK);
    REPLY(&x, 0x41, 0x08, 0x10, 0x00, 0x0D, 0x00, 0x00, 0x00); /* ignored */
    assert_int_equal(step(&x), HX_EPROTO);
    assert_true(x.ready);
    assert_frame(&x.tx, C2S, BYTES8(0x80, 0x08, 0x10, 0x00, 0x21, 0x00, 0x00, 0x08));
    assert_int_equal(result(&x).origin, HX_SDO_ORIGIN_CLIENT);
    assert_int_equal(result(&x).abort_code, 0x08000021);
    assert_false(hx_sdo_client_busy(&x.c));
}

static void test_rx_filter(void **state)
{
    (void)state;
    fix x;
    fix_init(&x, 100);
    hx_can_frame f = hx_test_frame(S2C, 8, BYTES8(0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0));
    assert_true(hx_sdo_client_rx(&x.c, &f)); /* ours, but idle: ignored */
    assert_false(hx_sdo_client_rx(NULL, &f));
    assert_false(hx_sdo_client_rx(&x.c, NULL));
    hx_can_frame other = f;
    other.id = 0x586;
    assert_false(hx_sdo_client_rx(&x.c, &other));
    hx_can_frame rtr = f;
    rtr.flags = HX_CAN_FLAG_RTR;
    assert_false(hx_sdo_client_rx(&x.c, &rtr));
    hx_can_frame eff = f;
    eff.flags = HX_CAN_FLAG_EFF;
    assert_false(hx_sdo_client_rx(&x.c, &eff));
    hx_can_frame req = f;
    req.id = C2S; /* our own request echoed back */
    assert_false(hx_sdo_client_rx(&x.c, &req));

    assert_int_equal(hx_sdo_client_download_u32(&x.c, 0x1017, 0x00, 100), HX_OK);
    /* stale frame before the request went out: discarded */
    assert_true(hx_sdo_client_rx(&x.c, &f));
    EXPECT_TX(&x, 0x23, 0x17, 0x10, 0x00, 0x64, 0, 0, 0);
    assert_int_equal(step(&x), HX_EBUSY);
    assert_false(x.ready);
    /* two frames before process: the first one counts, the second is dropped */
    REPLY(&x, 0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0);
    REPLY(&x, 0x80, 0x17, 0x10, 0x00, 0, 0, 0, 0x08);
    assert_int_equal(x.c.rx_dropped, 1);
    assert_int_equal(step(&x), HX_OK);
}

/* ---- abort texts, byte order ---------------------------------------------- */

static void test_abort_strings(void **state)
{
    (void)state;
    static const struct {
        uint32_t code;
        const char *text;
    } t[] = {
        {0x05030000, "toggle bit not alternated"},
        {0x05040000, "SDO protocol timed out"},
        {0x05040001, "client/server command specifier not valid or unknown"},
        {0x05040005, "out of memory"},
        {0x06010000, "unsupported access to an object"},
        {0x06010001, "attempt to read a write only object"},
        {0x06010002, "attempt to write a read only object"},
        {0x06020000, "object does not exist in the object dictionary"},
        {0x06040041, "object cannot be mapped to the PDO"},
        {0x06040042, "the number and length of the objects to be mapped would exceed PDO length"},
        {0x06040043, "general parameter incompatibility reason"},
        {0x06040047, "general internal incompatibility in the device"},
        {0x06060000, "access failed due to a hardware error"},
        {0x06070010, "data type does not match, length of service parameter does not match"},
        {0x06070012, "data type does not match, length of service parameter too high"},
        {0x06070013, "data type does not match, length of service parameter too low"},
        {0x06090011, "sub-index does not exist"},
        {0x06090030, "invalid value for parameter (download only)"},
        {0x06090031, "value of parameter written too high (download only)"},
        {0x06090032, "value of parameter written too low (download only)"},
        {0x06090036, "maximum value is less than minimum value"},
        {0x060A0023, "resource not available: SDO connection"},
        {0x08000000, "general error"},
        {0x08000020, "data cannot be transferred or stored to the application"},
        {0x08000021, "data cannot be transferred or stored to the application because of "
                     "local control"},
        {0x08000022, "data cannot be transferred or stored to the application because of "
                     "the present device state"},
        {0x08000023, "object dictionary dynamic generation fails or no object dictionary "
                     "is present"},
        {0x08000024, "no data available"},
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        assert_string_equal(hx_sdo_abort_str(t[i].code), t[i].text);
    assert_string_equal(hx_sdo_abort_str(0), "unknown abort code");
    assert_string_equal(hx_sdo_abort_str(0x06090033), "unknown abort code");
}

static void test_byte_order_helpers(void **state)
{
    (void)state;
    uint8_t b[4];
    hx_co_put_u32(b, 0x12345678u);
    assert_memory_equal(b, BYTES8(0x78, 0x56, 0x34, 0x12), 4);
    hx_co_put_u16(b, 0xBEEF);
    assert_memory_equal(b, BYTES8(0xEF, 0xBE), 2);
    hx_co_put_i32(b, -2);
    assert_memory_equal(b, BYTES8(0xFE, 0xFF, 0xFF, 0xFF), 4);
    hx_co_put_i16(b, -32768);
    assert_memory_equal(b, BYTES8(0x00, 0x80), 2);
    hx_co_put_i8(b, -128);
    assert_int_equal(b[0], 0x80);

    assert_int_equal(hx_co_get_u16(BYTES8(0x34, 0x12)), 0x1234);
    assert_int_equal(hx_co_get_u32(BYTES8(0x78, 0x56, 0x34, 0x12)), 0x12345678u);
    assert_int_equal(hx_co_get_i8(BYTES8(0x7F)), 127);
    assert_int_equal(hx_co_get_i8(BYTES8(0x80)), -128);
    assert_int_equal(hx_co_get_i8(BYTES8(0xFF)), -1);
    assert_int_equal(hx_co_get_i16(BYTES8(0xFF, 0x7F)), 32767);
    assert_int_equal(hx_co_get_i16(BYTES8(0x00, 0x80)), -32768);
    assert_int_equal(hx_co_get_i16(BYTES8(0xD4, 0xFE)), -300);
    assert_true(hx_co_get_i32(BYTES8(0xFF, 0xFF, 0xFF, 0x7F)) == 2147483647);
    assert_true(hx_co_get_i32(BYTES8(0x00, 0x00, 0x00, 0x80)) == -2147483647 - 1);
    assert_true(hx_co_get_i32(BYTES8(0x60, 0x79, 0xFE, 0xFF)) == -100000);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_default_config),
    cmocka_unit_test(test_init_rejects),
    cmocka_unit_test(test_custom_cob_ids),
    cmocka_unit_test(test_download_u32_expedited),
    cmocka_unit_test(test_download_typed_command_bytes),
    cmocka_unit_test(test_download_expedited_copies_data),
    cmocka_unit_test(test_download_rejects),
    cmocka_unit_test(test_upload_expedited_u16),
    cmocka_unit_test(test_upload_expedited_signed),
    cmocka_unit_test(test_upload_expedited_size_unspecified),
    cmocka_unit_test(test_value_getter_state),
    cmocka_unit_test(test_upload_segmented),
    cmocka_unit_test(test_upload_segmented_no_size),
    cmocka_unit_test(test_upload_toggle_error),
    cmocka_unit_test(test_upload_toggle_error_second_segment),
    cmocka_unit_test(test_upload_buffer_too_small),
    cmocka_unit_test(test_upload_size_query),
    cmocka_unit_test(test_upload_size_query_empty),
    cmocka_unit_test(test_upload_expedited_too_big),
    cmocka_unit_test(test_upload_unindicated_overflow),
    cmocka_unit_test(test_upload_size_mismatch),
    cmocka_unit_test(test_upload_expedited_buffer_limit),
    cmocka_unit_test(test_upload_indicated_size_buffer_limit),
    cmocka_unit_test(test_upload_unindicated_buffer_limit),
    cmocka_unit_test(test_upload_segment_one_past_indicated),
    cmocka_unit_test(test_download_segmented),
    cmocka_unit_test(test_download_segmented_exact_multiple),
    cmocka_unit_test(test_download_toggle_error),
    cmocka_unit_test(test_download_server_abort_mid_transfer),
    cmocka_unit_test(test_server_abort_initiate),
    cmocka_unit_test(test_server_abort_during_upload_segments),
    cmocka_unit_test(test_response_index_mismatch),
    cmocka_unit_test(test_response_wrong_dlc),
    cmocka_unit_test(test_response_bad_command),
    cmocka_unit_test(test_timeout_edge),
    cmocka_unit_test(test_timeout_starts_at_handout),
    cmocka_unit_test(test_timeout_in_segments),
    cmocka_unit_test(test_response_at_deadline_accepted),
    cmocka_unit_test(test_caller_abort),
    cmocka_unit_test(test_rx_filter),
    cmocka_unit_test(test_abort_strings),
    cmocka_unit_test(test_byte_order_helpers),
};

HX_TEST_MAIN("co_sdo", tests)
