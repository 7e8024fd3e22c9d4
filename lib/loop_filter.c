/* SPDX-License-Identifier: BSD-3-Clause */
/* loop_filter.c: the loop's filter and mw_loop_check, apart from loop.c so
 * that a caller of the l1 norm alone (the daemon's detector, mw_watch_config_for)
 * does not pull the loop analysis and, through poly.c, LAPACK into its link.
 * Units: T [s], w0 [rad/s], delay [samples]. */
#include "loop.h"
#include "mwidth/lowpass.h"
#include "internal.h"
#include "filter_eval.h"

/* The loop's filter (mw_filter_resolve): loop->filter, or the cascade of n
 * sections at w0 (w0 unused, and not checked, for n = 0). */
int mw__loop_filter(const mw_loop *loop, mw_filter *f, mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", loop->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK && loop->filter.T == 0.0) {
        rc = mw__check_range(err, "n", "", (double)loop->n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
        if (rc == MW_OK && loop->n > 0)
            rc = mw__check_range(err, "w0", "rad/s", loop->w0, MW_W0T_MIN / loop->T, MW_PI / loop->T, 0, 1);
    }
    if (rc == MW_OK)
        rc = mw_filter_resolve(f, &loop->filter, loop->n, 0.0, loop->n > 0 ? loop->w0 : 0.0,
                               loop->T, err);
    return rc;
}

MW_API int mw_loop_check(const mw_loop *loop, mw_param_error *err)
{
    mw_filter f;
    int rc = mw__loop_filter(loop, &f, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delay", "samples", (double)loop->delay, 0, MW_MAX_DELAY, 0, 0);
    return rc;
}
