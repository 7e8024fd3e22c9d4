/* SPDX-License-Identifier: BSD-3-Clause */
/* filter_step.h: private inline per-sample kernels of mw_filter, so that the
 * force law can inline the very arithmetic mw_filter_step exports (one
 * implementation, no call overhead), and the helpers filter_core.c shares with
 * the designs of filter.c. No libm, no complex: core-safe. */
#ifndef MW_FILTER_STEP_H
#define MW_FILTER_STEP_H

#include "mwidth/filter.h"

/* eq. (3) n times, y_i[k] = a y_i[k-1] + (1-a) y_{i-1}[k]: the same products
 * and the same sum, in the same order, as mw__lowpass_step_n (blocks.h), hence
 * bit-identical to today's law. n is a parameter so that a caller with a
 * compile-time n gets the sections unrolled. */
static inline double mw__filter_cascade_step(double a, double b, double *y, double u, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        u = a * y[i] + b * u;
        y[i] = u;
    }
    return u;
}

/* Direct form II transposed per row c = b0 b1 b2 1 a1 a2, the order of
 * operations of scipy.signal.sosfilt:
 *   y = b0 u + z1;  z1 = (b1 u - a1 y) + z2;  z2 = b2 u - a2 y. */
static inline double mw__filter_sos_step(const double (*sos)[6], double *z, double u, int ns)
{
    int i;
    for (i = 0; i < ns; i++) {
        const double *c = sos[i];
        double y = c[0] * u + z[2 * i];
        z[2 * i] = c[1] * u - c[4] * y + z[2 * i + 1];
        z[2 * i + 1] = c[2] * u - c[5] * y;
        u = y;
    }
    return u;
}

/* The step with the kind and the section count as parameters: a caller that
 * fixes them per case (as mw_law_run fixes n) gets the loop unrolled and the
 * state in registers. cascade != 0: n first-order sections; else n rows. */
static inline double mw__filter_step_n(const mw_filter *f, mw_filter_state *s, double u,
                                       int cascade, int n)
{
    if (cascade)
        return mw__filter_cascade_step(f->a, f->b, s->s, u, n);
    return mw__filter_sos_step((const double (*)[6])f->sos, s->s, u, n);
}

/* The step reading kind and count from the filter. */
static inline double mw__filter_step(const mw_filter *f, mw_filter_state *s, double u)
{
    if (f->kind == MW_FILTER_CASCADE)
        return mw__filter_cascade_step(f->a, f->b, s->s, u, f->order);
    return mw__filter_sos_step((const double (*)[6])f->sos, s->s, u, f->n_sections);
}

/* degree in z^-1 of a row's numerator (j = 0) or denominator (j = 3) */
static inline int mw__filter_row_degree(const double *c, int j)
{
    return c[j + 2] != 0.0 ? 2 : (c[j + 1] != 0.0 ? 1 : 0);
}

/* filter_core.c: x + y + w with one rounding in the result (TwoSum) */
double mw__filter_sum3(double x, double y, double w);
/* filter_core.c: the cascade of n sections at w0 [rad/s], T [s] (eq. 3),
 * validated arguments; a, b bit-identical to mw_lowpass_init's */
void mw__filter_cascade(mw_filter *f, int n, double w0, double T_s);
/* filter_core.c: the rows' DC gain 1 (MW_FILTER_DC_TOL), scale and no zero at
 * z = 1, naming "sos[i]" / "sos"; *order receives the product's degree */
int mw__filter_rows(const mw_filter *f, int *order, mw_param_error *err);
/* filter_core.c: "b0 must be finite" .. "a2 must be finite" for j = 0..5 (static) */
const char *mw__filter_coef_finite(int j);

#endif
