/*
 * Reading a whole file (hexavis/drivers/host_file.h): a read that fails
 * says why, with the errno of the read itself.  Reading a directory opens
 * (fopen() takes one read-only) and then fails in read() with EISDIR.
 */
#include "hx_test.h"

#include "hexavis/drivers/host_file.h"

#include <errno.h>
#include <stdio.h>
#include <unistd.h>

static char scratch[64];

static int scratch_make(void **state)
{
    (void)state;
    snprintf(scratch, sizeof scratch, "/tmp/test_host_file-XXXXXX");
    return mkdtemp(scratch) == NULL ? -1 : 0;
}

static int scratch_remove(void **state)
{
    (void)state;
    return rmdir(scratch);
}

static void reading_a_directory_says_it_is_one(void **state)
{
    (void)state;
    char *text = NULL;
    size_t len = 0;
    assert_int_equal(hx_host_read_file(scratch, 0, &text, &len), -EISDIR);
    assert_null(text);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(reading_a_directory_says_it_is_one, scratch_make,
                                    scratch_remove),
};

HX_TEST_MAIN("host_file", tests)
