#include "hexavis/drivers/host_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int hx_host_read_file(const char *path, size_t max_bytes, char **text, size_t *len)
{
    if (path == NULL || text == NULL || len == NULL)
        return -EINVAL;
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return -errno;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    int rc = buf == NULL ? -ENOMEM : 0;
    while (rc == 0) {
        errno = 0; /* stdio need not set it: EIO then */
        n += fread(buf + n, 1, cap - n, f);
        if (max_bytes != 0 && n > max_bytes) {
            rc = -EFBIG;
        } else if (n < cap) {
            if (ferror(f))
                rc = -(errno != 0 ? errno : EIO);
            break;
        } else {
            char *grown = realloc(buf, cap * 2);
            if (grown == NULL)
                rc = -ENOMEM;
            else {
                buf = grown;
                cap *= 2;
            }
        }
    }
    fclose(f);
    if (rc != 0) {
        free(buf);
        return rc;
    }
    *text = buf;
    *len = n;
    return 0;
}

static uint32_t be32(const unsigned char *b)
{
    return (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | (uint32_t)b[3];
}

int hx_host_png_complete(const char *path)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (path == NULL)
        return -EINVAL;
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return -errno;
    unsigned char b[8];
    int ok = fread(b, 1, 8, f) == 8 && memcmp(b, sig, 8) == 0, iend = 0;
    while (ok && !iend) {
        if (fread(b, 1, 8, f) != 8) {
            ok = 0;
            break;
        }
        iend = memcmp(b + 4, "IEND", 4) == 0;
        /* the chunk's data and its CRC */
        ok = be32(b) <= 0x7fffffffu && fseek(f, (long)be32(b) + 4, SEEK_CUR) == 0;
    }
    /* fseek past the end succeeds: the position must be the size */
    long at = ftell(f);
    ok = ok && iend && fseek(f, 0, SEEK_END) == 0 && ftell(f) == at;
    fclose(f);
    return ok ? 0 : -EIO;
}

bool hx_host_jpeg_cut_short(const char *path)
{
    FILE *f = path != NULL ? fopen(path, "rb") : NULL;
    if (f == NULL)
        return false;
    unsigned char b[512];
    bool jpeg = fread(b, 1, 3, f) == 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
    long size = jpeg && fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
    size_t tail = size >= (long)sizeof b ? sizeof b : size > 0 ? (size_t)size : 0;
    bool read = size > 0 && fseek(f, size - (long)tail, SEEK_SET) == 0 &&
                fread(b, 1, tail, f) == tail;
    fclose(f);
    if (!jpeg || !read)
        return false; /* not a JPEG, or unreadable: for the decoder to say */
    /* zero padding after the marker is allowed, as decoders allow it */
    while (tail > 0 && b[tail - 1] == 0x00)
        tail--;
    return !(tail >= 2 && b[tail - 2] == 0xFF && b[tail - 1] == 0xD9);
}
