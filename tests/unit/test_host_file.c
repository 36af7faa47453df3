/*
 * Reading a whole file (hexavis/drivers/host_file.h): a read that fails
 * says why, with the errno of the read itself.  Reading a directory opens
 * (fopen() takes one read-only) and then fails in read() with EISDIR.
 * A JPEG is cut short when its end-of-image marker is missing.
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

static void put_bytes(const char *name, const unsigned char *b, size_t n)
{
    char path[96];
    snprintf(path, sizeof path, "%s/%s", scratch, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(b, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static bool cut_short(const char *name)
{
    char path[96];
    snprintf(path, sizeof path, "%s/%s", scratch, name);
    return hx_host_jpeg_cut_short(path);
}

/* The markers by hand: SOI FF D8, then an APP0 segment's start, and the
 * EOI FF D9 at the end (or not). */
static void a_jpeg_without_its_end_is_cut_short(void **state)
{
    (void)state;
    static const unsigned char whole[] = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 'J', 'F', 'I', 'F', 0xFF, 0xD9};
    static const unsigned char padded[] = {0xFF, 0xD8, 0xFF, 0xE0, 0x12, 0xFF, 0xD9, 0x00, 0x00};
    static const unsigned char cut[] = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 'J', 'F', 'I', 'F', 0x12};
    static const unsigned char png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0x00};
    static const unsigned char tiny[] = {0xFF, 0xD8, 0xFF};
    put_bytes("whole.jpg", whole, sizeof whole);
    put_bytes("padded.jpg", padded, sizeof padded);
    put_bytes("cut.jpg", cut, sizeof cut);
    put_bytes("png.jpg", png, sizeof png);
    put_bytes("tiny.jpg", tiny, sizeof tiny);
    assert_false(cut_short("whole.jpg"));
    assert_false(cut_short("padded.jpg"));
    assert_true(cut_short("cut.jpg"));
    assert_true(cut_short("tiny.jpg"));
    assert_false(cut_short("png.jpg"));     /* another format: for its decoder */
    assert_false(cut_short("missing.jpg")); /* unreadable: for the reader to say */
    assert_false(hx_host_jpeg_cut_short(NULL));
    static const char *const names[] = {"whole.jpg", "padded.jpg", "cut.jpg", "png.jpg", "tiny.jpg"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char path[96];
        snprintf(path, sizeof path, "%s/%s", scratch, names[i]);
        assert_int_equal(unlink(path), 0);
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(reading_a_directory_says_it_is_one, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(a_jpeg_without_its_end_is_cut_short, scratch_make,
                                    scratch_remove),
};

HX_TEST_MAIN("host_file", tests)
