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

/** Initialises the double back-difference of eq. (2), history primed at 0 m
 * (call mw_diff2_reset() to prime it elsewhere).
 * @param d    the state (caller memory, no allocation)
 * @param T_s  sample period T [s], in [1e-6, 1]
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming T */
int    mw_diff2_init(mw_diff2 *d, double T_s, mw_param_error *err);
/** Primes the history at x0: the next output for x_q = x0 is exactly 0.
 * @param d     the state, initialised by mw_diff2_init (caller memory)
 * @param x0_m  position x0 [m] */
void   mw_diff2_reset(mw_diff2 *d, double x0_m);
/** One sample of eq. (2).
 * @param d     the state, initialised by mw_diff2_init (caller memory)
 * @param xq_m  quantized position x_q[k] [m]
 * @return the acceleration estimate a[k] [m/s^2] */
double mw_diff2_step(mw_diff2 *d, double xq_m);

#ifdef __cplusplus
}
#endif
#endif
