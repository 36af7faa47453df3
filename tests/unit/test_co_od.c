/*
 * Object dictionary lookup and typed access.  Abort codes are CiA 301
 * table 22's; values are written by hand.
 */
#include "hx_test.h"

#include <string.h>

#include "hexavis/co_od.h"
#include "hexavis/status.h"

typedef struct rig {
    uint8_t u8;
    int16_t i16;
    uint32_t u32;
    char str[8];
    hx_od_entry e[4];
    hx_od od;
} rig;

static void rig_init(rig *r)
{
    memset(r, 0, sizeof *r);
    r->e[0] = hx_od_var(0x1000, 0, HX_OD_UNSIGNED32, HX_OD_RO, &r->u32, 4);
    r->e[1] = hx_od_var(0x2000, 0, HX_OD_UNSIGNED8, HX_OD_CONST, &r->u8, 1);
    r->e[2] = hx_od_var(0x2000, 3, HX_OD_INTEGER16, HX_OD_RW, &r->i16, 2);
    r->e[3] = hx_od_var(0x2100, 0, HX_OD_VISIBLE_STRING, HX_OD_RW, r->str, sizeof r->str);
    assert_int_equal(hx_od_init(&r->od, r->e, 4), HX_OK);
}

static void test_find(void **state)
{
    (void)state;
    rig r;
    uint32_t code;
    rig_init(&r);
    assert_ptr_equal(hx_od_find(&r.od, 0x2000, 3, &code), &r.e[2]);
    assert_int_equal(code, 0u);
    assert_null(hx_od_find(&r.od, 0x2000, 1, &code));
    assert_int_equal(code, 0x06090011u);
    assert_null(hx_od_find(&r.od, 0x2000, 4, &code));
    assert_int_equal(code, 0x06090011u);
    assert_null(hx_od_find(&r.od, 0x1FFF, 0, &code));
    assert_int_equal(code, 0x06020000u);
    assert_null(hx_od_find(&r.od, 0x3000, 0, &code));
    assert_int_equal(code, 0x06020000u);
    assert_ptr_equal(hx_od_find(&r.od, 0x1000, 0, NULL), &r.e[0]);
}

static void test_typed_access(void **state)
{
    (void)state;
    rig r;
    int64_t v;
    uint8_t b[8];
    size_t n;
    rig_init(&r);
    assert_int_equal(hx_od_write_int(&r.od, 0x2000, 3, -300), 0u);
    assert_int_equal(r.i16, -300);
    assert_int_equal(hx_od_read(&r.od, 0x2000, 3, b, sizeof b, &n), 0u);
    assert_int_equal(n, 2u);
    assert_int_equal(b[0], 0xD4); /* -300 = 0xFED4 */
    assert_int_equal(b[1], 0xFE);
    assert_int_equal(hx_od_read_int(&r.od, 0x2000, 3, &v), 0u);
    assert_int_equal(v, -300);
    assert_int_equal(hx_od_write_int(&r.od, 0x2000, 3, 32768), 0x06090031u);
    assert_int_equal(hx_od_write_int(&r.od, 0x2000, 3, -32769), 0x06090032u);
    assert_int_equal(hx_od_write_int(&r.od, 0x2000, 0, 1), 0x06010002u); /* const */
    assert_int_equal(hx_od_write_int(&r.od, 0x1000, 0, 1), 0x06010002u); /* ro */
    assert_int_equal(hx_od_write(&r.od, 0x2000, 3, b, 4), 0x06070010u);
    assert_int_equal(hx_od_read(&r.od, 0x2000, 3, b, 1, &n), 0x05040005u);
    assert_int_equal(hx_od_write_int(&r.od, 0x2100, 0, 1), 0x06070010u); /* a string */
    assert_int_equal(hx_od_write(&r.od, 0x2100, 0, (const uint8_t *)"abc", 3), 0u);
    assert_int_equal(hx_od_entry_len(&r.e[3]), 3u);
    assert_int_equal(hx_od_write(&r.od, 0x2100, 0, (const uint8_t *)"123456789", 9),
                     0x06070012u);
    r.u32 = 0x80000001u;
    assert_int_equal(hx_od_read_int(&r.od, 0x1000, 0, &v), 0u);
    assert_int_equal(v, 0x80000001);
}

/* A VISIBLE_STRING without a used-length pointer ends at its first NUL, so
 * a shorter write must end it there; a write of the full capacity has no
 * room for a NUL and must not put one past the end. */
static void test_string_nul_termination(void **state)
{
    (void)state;
    char s[12];
    hx_od_entry e[1];
    hx_od od;
    uint8_t b[8];
    size_t n;
    memset(s, 'Z', sizeof s);
    e[0] = hx_od_var(0x1008, 0, HX_OD_VISIBLE_STRING, HX_OD_RW, s, 8);
    assert_int_equal(hx_od_init(&od, e, 1), HX_OK);
    assert_int_equal(hx_od_write(&od, 0x1008, 0, (const uint8_t *)"abcdefg", 7), 0u);
    assert_int_equal(hx_od_entry_len(&e[0]), 7u);
    assert_int_equal(hx_od_write(&od, 0x1008, 0, (const uint8_t *)"abc", 3), 0u);
    assert_int_equal(hx_od_entry_len(&e[0]), 3u);
    assert_string_equal(s, "abc");
    assert_int_equal(hx_od_read(&od, 0x1008, 0, b, sizeof b, &n), 0u);
    assert_int_equal(n, 3u);
    assert_memory_equal(b, "abc", 3);
    assert_int_equal(hx_od_write(&od, 0x1008, 0, (const uint8_t *)"12345678", 8), 0u);
    assert_int_equal(hx_od_entry_len(&e[0]), 8u);
    assert_memory_equal(s, "12345678ZZZZ", 12);
    /* an empty write empties it */
    assert_int_equal(hx_od_write(&od, 0x1008, 0, (const uint8_t *)"", 0), 0u);
    assert_int_equal(hx_od_entry_len(&e[0]), 0u);
    assert_int_equal(s[0], '\0');
}

static void test_init_rejects(void **state)
{
    (void)state;
    rig r;
    hx_od od;
    rig_init(&r);
    hx_od_entry e[2] = {r.e[2], r.e[1]}; /* unsorted */
    assert_int_equal(hx_od_init(&od, e, 2), HX_EINVAL);
    e[0] = r.e[2];
    e[1] = r.e[2]; /* duplicate */
    assert_int_equal(hx_od_init(&od, e, 2), HX_EINVAL);
    e[0].size = 4; /* INTEGER16 of 4 bytes */
    assert_int_equal(hx_od_init(&od, e, 1), HX_EINVAL);
    e[0] = r.e[0];
    e[0].data = NULL;
    assert_int_equal(hx_od_init(&od, e, 1), HX_EINVAL);
}

static void test_var(void **state)
{
    (void)state;
    uint32_t u32 = 0;
    char str[5];
    hx_od_entry e = hx_od_var(0x1018, 2, HX_OD_UNSIGNED32, HX_OD_RW, &u32, 0);
    assert_int_equal(e.index, 0x1018);
    assert_int_equal(e.sub, 2);
    assert_int_equal(e.type, HX_OD_UNSIGNED32);
    assert_int_equal(e.access, HX_OD_RW);
    assert_ptr_equal(e.data, &u32);
    assert_int_equal(e.size, 4); /* UNSIGNED32 is four bytes */
    assert_int_equal(e.flags, 0);
    assert_null(e.used);
    assert_null(e.hook);
    assert_null(e.hook_ctx);
    e = hx_od_var(0x1008, 0, HX_OD_VISIBLE_STRING, HX_OD_CONST, str, sizeof str);
    assert_int_equal(e.size, 5);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_find),
    cmocka_unit_test(test_var),
    cmocka_unit_test(test_typed_access),
    cmocka_unit_test(test_string_nul_termination),
    cmocka_unit_test(test_init_rejects),
};

HX_TEST_MAIN("co_od", tests)
