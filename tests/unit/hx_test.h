/*
 * Shared main() for the cmocka unit-test binaries: one binary per area, and
 * an optional name filter so a single case can be run while debugging:
 *
 *     build/release/tests/unit/test_bfo 'rastrigin*'
 *
 * The filter is a cmocka glob (`*` and `?`); HX_TEST_FILTER works as well.
 */
#ifndef HX_TEST_H
#define HX_TEST_H

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#define HX_TEST_MAIN(group_name, tests)                                        \
    int main(int argc, char **argv)                                            \
    {                                                                          \
        const char *filter = argc > 1 ? argv[1] : getenv("HX_TEST_FILTER");    \
        if (filter != NULL && filter[0] != '\0')                               \
            cmocka_set_test_filter(filter);                                    \
        return cmocka_run_group_tests_name(group_name, tests, NULL, NULL);     \
    }

/* |a - b| <= tol, with both values printed on failure. */
#define hx_assert_near(a, b, tol)                                              \
    do {                                                                       \
        double hx_a_ = (double)(a), hx_b_ = (double)(b), hx_t_ = (double)(tol);\
        if (!(hx_a_ - hx_b_ <= hx_t_ && hx_b_ - hx_a_ <= hx_t_))               \
            fail_msg("%s = %.9g, expected %.9g within %.3g", #a, hx_a_, hx_b_, \
                     hx_t_);                                                   \
    } while (0)

/* The string s has part in it, both printed on failure. */
#define hx_assert_contains(s, part)                                            \
    do {                                                                       \
        const char *hx_s_ = (s), *hx_p_ = (part);                              \
        if (strstr(hx_s_, hx_p_) == NULL)                                      \
            fail_msg("'%s' does not contain '%s'", hx_s_, hx_p_);              \
    } while (0)

#endif
