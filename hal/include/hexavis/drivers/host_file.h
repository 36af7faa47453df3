/**
 * @file host_file.h
 * @brief Files on the host: reading a whole one (the programs' config
 *        files), checking that a written PNG is whole and that a JPEG read
 *        is not cut short.
 */
#ifndef HEXAVIS_DRIVERS_HOST_FILE_H
#define HEXAVIS_DRIVERS_HOST_FILE_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Read all of a file into a new heap buffer (the caller frees it).
 * @param path      the file
 * @param max_bytes refuse a larger file; 0 for no limit
 * @param text      receives the buffer (not NUL-terminated)
 * @param len       receives its length in bytes
 * @retval 0       *text and *len written
 * @retval -EINVAL a pointer is NULL
 * @retval -EFBIG  the file is larger than max_bytes
 * @retval -ENOMEM no memory
 * @retval other   the negative errno of opening or reading the file
 */
int hx_host_read_file(const char *path, size_t max_bytes, char **text, size_t *len);

/**
 * @brief Whether path holds a whole PNG: the signature, then chunks whose
 *        lengths lead exactly to an IEND chunk at the end of the file.  An
 *        image writer may report success for a file a full disk cut short.
 * @retval 0       a whole PNG
 * @retval -EIO    not a PNG, or cut short, or longer than its chunks
 * @retval other   the negative errno of opening the file
 */
int hx_host_png_complete(const char *path);

/**
 * @brief Whether path is a JPEG cut short: it starts with the start-of-image
 *        marker but does not end with the end-of-image marker (FF D9; zero
 *        padding after it allowed).  A decoder reads such a file without an
 *        error, filling the missing rows with grey.
 * @return true for such a file; false for a whole JPEG, another format, or
 *         a file that cannot be read (for its reader to report)
 */
bool hx_host_jpeg_cut_short(const char *path);

#ifdef __cplusplus
}
#endif
#endif
