/**
 * @file host_args.h
 * @brief Numbers as the host programs take them on their command lines and
 *        in their CSV files.
 */
#ifndef HEXAVIS_DRIVERS_HOST_ARGS_H
#define HEXAVIS_DRIVERS_HOST_ARGS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief A plain decimal number: digits with an optional leading '-', a
 *        '.' and an exponent ("-12.5", ".5", "3e-2").  strtod() alone also
 *        takes leading blanks, '+', hexadecimal ("0x10" is 16), "inf" and
 *        "nan", none of which a value copied from a log or a spreadsheet
 *        means; this refuses them.
 * @param s   the number's first character
 * @param len its length: the number is s[0..len), and s[len], when it is
 *            read, must not continue it (a separator or the end)
 * @param v   receives the nearest double, on 0 only
 * @retval 0       *v written
 * @retval -EINVAL s or v is NULL, s[0..len) is not such a number, or s[len]
 *                 continues it
 * @retval -ERANGE the number is beyond the range of a double ("1e999")
 */
int hx_host_parse_decimal(const char *s, size_t len, double *v);

#ifdef __cplusplus
}
#endif
#endif
