/* SPDX-License-Identifier: BSD-3-Clause */
/* blocks.h: private inline per-sample kernels of D(z) (eq. 2) and H(z)^n
 * (eq. 3), shared by diff.c, lowpass.c and law.c so the force law inlines the
 * very same arithmetic that the stand-alone blocks export (one implementation). */
#ifndef MW_BLOCKS_H
#define MW_BLOCKS_H

#include "mwidth/diff.h"
#include "mwidth/lowpass.h"

/* eq. (2): (x[k] - 2x[k-1] + x[k-2]) / T^2 */
static inline double mw__diff2_step(mw_diff2 *d, double x)
{
    double acc = ((x - d->x1) - (d->x1 - d->x2)) * d->inv_T2;
    d->x2 = d->x1;
    d->x1 = x;
    return acc;
}

/* eq. (3) n times: y_i[k] = a y_i[k-1] + (1-a) y_{i-1}[k]. n is passed so that
 * callers with a compile-time n get the sections unrolled. */
static inline double mw__lowpass_step_n(mw_lowpass *h, double u, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        u = h->a * h->y[i] + h->b * u;
        h->y[i] = u;
    }
    return u;
}

static inline double mw__lowpass_step(mw_lowpass *h, double u)
{
    return mw__lowpass_step_n(h, u, h->n);
}

#endif
