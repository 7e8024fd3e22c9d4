/* SPDX-License-Identifier: BSD-3-Clause */
/* diff.h: quantized double back-difference D(z) = (z-1)^2 / (T z)^2, eq. (2):
 *     a[k] = (x_q[k] - 2 x_q[k-1] + x_q[k-2]) / T^2     [m/s^2]
 * x_q [m], T [s]. Caller-owned state, no allocation. */
#ifndef MWIDTH_DIFF_H
#define MWIDTH_DIFF_H

#include "mwidth/errors.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mw_diff2 {
    /* private: */
    double inv_T2;   /* 1/T^2 [1/s^2] */
    double x1, x2;   /* x_q[k-1], x_q[k-2] [m] */
} mw_diff2;

/* T in [1e-6, 1] s. History is primed at 0 m (call mw_diff2_reset()). */
int    mw_diff2_init(mw_diff2 *d, double T_s, mw_param_error *err);
/* Prime the history at x0 [m]: the next output for x_q = x0 is exactly 0. */
void   mw_diff2_reset(mw_diff2 *d, double x0_m);
/* One sample: acceleration estimate [m/s^2] from the quantized position [m]. */
double mw_diff2_step(mw_diff2 *d, double xq_m);

#ifdef __cplusplus
}
#endif
#endif
