/* SPDX-License-Identifier: BSD-3-Clause */
/* diff.c: double back-difference D(z) = (z-1)^2/(T z)^2, eq. (2) of the M-Width paper:
 * a[k] = (x_q[k] - 2 x_q[k-1] + x_q[k-2]) / T^2  [m/s^2]; x_q [m], T [s].
 * Written as (x - x1) - (x1 - x2) so that quantized inputs on a grid of
 * delta give exact multiples of delta before the single scaling by 1/T^2. */
#include "blocks.h"
#include "internal.h"

MW_API int mw_diff2_init(mw_diff2 *d, double T_s, mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", T_s, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    d->inv_T2 = 1.0 / (T_s * T_s);
    mw_diff2_reset(d, 0.0);
    return MW_OK;
}

MW_API void mw_diff2_reset(mw_diff2 *d, double x0_m)
{
    d->x1 = x0_m;
    d->x2 = x0_m;
}

MW_API double mw_diff2_step(mw_diff2 *d, double xq_m)
{
    return mw__diff2_step(d, xq_m);
}
