#include "hexavis/drivers/host_args.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

static size_t digits_at(const char *p, const char *end)
{
    const char *q = p;
    while (q < end && *q >= '0' && *q <= '9')
        q++;
    return (size_t)(q - p);
}

static int plain_decimal(const char *p, const char *end)
{
    p += p < end && *p == '-';
    size_t digits = digits_at(p, end);
    p += digits;
    if (p < end && *p == '.') {
        const size_t frac = digits_at(p + 1, end);
        digits += frac;
        p += 1 + frac;
    }
    if (digits == 0)
        return 0;
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        p += p < end && (*p == '+' || *p == '-');
        const size_t exp = digits_at(p, end);
        if (exp == 0)
            return 0;
        p += exp;
    }
    return p == end;
}

int hx_host_parse_decimal(const char *s, size_t len, double *v)
{
    if (s == NULL || v == NULL || !plain_decimal(s, s + len))
        return -EINVAL;
    /* strtod() in the C locale, which the programs never leave, so '.' is
     * the decimal point; it reads on as long as the number does, so it
     * must stop at s + len.  An underflow to 0 or a denormal is a value. */
    char *stop = NULL;
    const double d = strtod(s, &stop);
    if (stop != s + len)
        return -EINVAL;
    if (!isfinite(d))
        return -ERANGE;
    *v = d;
    return 0;
}
