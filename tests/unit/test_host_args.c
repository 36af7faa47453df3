/*
 * Plain decimal numbers (hexavis/drivers/host_args.h).  The values wanted
 * are written out by hand; what strtod() alone would take is the list of
 * things refused.
 */
#include "hx_test.h"

#include "hexavis/drivers/host_args.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <string.h>

static int parse(const char *s, double *v)
{
    return hx_host_parse_decimal(s, strlen(s), v);
}

static void plain_decimals_are_read(void **state)
{
    (void)state;
    static const struct {
        const char *text;
        double value;
    } cases[] = {
        {"0", 0.0},        {"-0", -0.0},         {"12", 12.0},      {"-12.5", -12.5},
        {".5", 0.5},       {"5.", 5.0},          {"-.25", -0.25},   {"3e-2", 0.03},
        {"3E+2", 300.0},   {"1e308", 1e308},     {"007", 7.0},      {"1e-400", 0.0},
        {"2.5e1", 25.0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double v = -1.0;
        assert_int_equal(parse(cases[i].text, &v), 0);
        assert_true(v == cases[i].value);
    }
    double v = 1.0;
    assert_int_equal(parse("-0", &v), 0);
    assert_true(signbit(v));
}

static void what_strtod_also_takes_is_refused(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "", " 1", "1 ", "+1", "0x10", "0X1p4", "inf", "-inf", "nan", "NAN", "infinity",
        "1e", "1e+", "e5", ".", "-", "-.", "1.2.3", "1,5", "--1", "1e5.5", "１",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        double v = 42.0;
        assert_int_equal(parse(bad[i], &v), -EINVAL);
        assert_true(v == 42.0);
    }
}

static void beyond_a_double_is_a_range_error(void **state)
{
    (void)state;
    double v = 42.0;
    assert_int_equal(parse("1e999", &v), -ERANGE);
    assert_int_equal(parse("-2e308", &v), -ERANGE);
    assert_true(v == 42.0);
    assert_int_equal(parse("1.7976931348623157e308", &v), 0);
    assert_true(v == DBL_MAX);
}

/* A field of a list: the number is s[0..len), the separator after it. */
static void a_field_ends_at_its_length(void **state)
{
    (void)state;
    const char *list = "1.5,-2e1 ,7";
    double v = 0.0;
    assert_int_equal(hx_host_parse_decimal(list, 3, &v), 0);
    assert_true(v == 1.5);
    assert_int_equal(hx_host_parse_decimal(list + 4, 4, &v), 0);
    assert_true(v == -20.0);
    assert_int_equal(hx_host_parse_decimal(list + 10, 1, &v), 0);
    assert_true(v == 7.0);
    /* a length that cuts the number short: the rest would continue it */
    v = 42.0;
    assert_int_equal(hx_host_parse_decimal("125", 2, &v), -EINVAL);
    assert_int_equal(hx_host_parse_decimal("1e5", 1, &v), -EINVAL);
    assert_int_equal(hx_host_parse_decimal("2.5", 1, &v), -EINVAL);
    assert_int_equal(hx_host_parse_decimal("", 0, &v), -EINVAL);
    assert_true(v == 42.0);
    assert_int_equal(hx_host_parse_decimal(NULL, 0, &v), -EINVAL);
    assert_int_equal(hx_host_parse_decimal("1", 1, NULL), -EINVAL);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(plain_decimals_are_read),
    cmocka_unit_test(what_strtod_also_takes_is_refused),
    cmocka_unit_test(beyond_a_double_is_a_range_error),
    cmocka_unit_test(a_field_ends_at_its_length),
};

HX_TEST_MAIN("host_args", tests)
