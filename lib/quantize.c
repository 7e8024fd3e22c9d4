/* quantize.c: encoder quantization x_q = delta*floor(x/delta) [m] (Fig. 1(b),
 * Sec. V). See quantize.h for why floor and what it means for eq. (26). */
#include "mwidth/quantize.h"
#include "mwidth/errors.h"
#include "internal.h"

static int counts_of(double x, double delta, double *c)
{
    if (!(MW_FINITE(delta) && delta > 0.0) || !MW_FINITE(x))
        return MW_EINVAL;
    *c = floor(x / delta);
    if (!(*c >= (double)INT32_MIN && *c <= (double)INT32_MAX))
        return MW_ERANGE;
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
