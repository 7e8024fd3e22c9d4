/* SPDX-License-Identifier: BSD-3-Clause */
/* quantize.c: encoder quantization x_q = delta*floor(x/delta) [m] (Fig. 1(b),
 * Sec. V). See quantize.h for why floor and what it means for eq. (26). */
#include "mwidth/quantize.h"
#include "mwidth/errors.h"
#include "internal.h"

/* *c = floor(x/delta) without libm (the freestanding core calls libm at init
 * only, lib/core.mk): floor(q) fits in int32 iff INT32_MIN <= q < INT32_MAX + 1,
 * and once that is checked the truncating conversion is exact and one step
 * down makes it floor. Bit-identical to floor(), down to floor(-0.0) = -0.0. */
static int counts_of(double x, double delta, double *c)
{
    double q;
    int32_t t;
    if (!(MW_FINITE(delta) && delta > 0.0) || !MW_FINITE(x))
        return MW_EINVAL;
    q = x / delta;
    if (!(q >= (double)INT32_MIN && q < (double)INT32_MAX + 1.0))
        return MW_ERANGE;
    t = (int32_t)q;                  /* towards zero */
    if ((double)t > q)               /* negative and not an integer */
        t--;
    *c = (t != 0) ? (double)t : q * 0.0;   /* keeps the sign of a zero q */
    return MW_OK;
}

MW_API int mw_quantize_counts(double x_m, double delta_m, int32_t *counts)
{
    double c;
    int rc = counts_of(x_m, delta_m, &c);
    if (rc == MW_OK)
        *counts = (int32_t)c;
    return rc;
}

MW_API int mw_quantize(double x_m, double delta_m, double *xq_m)
{
    double c;
    int rc = counts_of(x_m, delta_m, &c);
    if (rc == MW_OK) {
        double xq = c * delta_m;
        if (!MW_FINITE(xq))            /* |counts * delta| beyond DBL_MAX */
            return MW_ERANGE;
        *xq_m = xq;
    }
    return rc;
}

MW_API int mw_quantize_array(const double *x_m, double *xq_m, size_t len,
                             double delta_m, size_t *bad_index)
{
    size_t i;
    for (i = 0; i < len; i++) {
        int rc = mw_quantize(x_m[i], delta_m, &xq_m[i]);
        if (rc != MW_OK) {
            if (bad_index)
                *bad_index = i;
            return rc;
        }
    }
    return MW_OK;
}
