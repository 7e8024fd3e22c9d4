/* SPDX-License-Identifier: BSD-3-Clause */
/* filter_core.c: the part of mw_filter (filter.h) that the embeddable core
 * (lib/core.mk) runs: the cascade of eq. (3), the core-safe validation of a
 * given filter (mw_filter_validate), the filter of a configuration
 * (mw_filter_resolve), reset, step, run, impulse response. No complex
 * arithmetic and no libm but exp/expm1 (the cascade's pole, at init); the
 * designs of the other families (tan, cos, complex roots) are in filter.c.
 * w0 [rad/s], T [s]. */
#include <string.h>
#include "mwidth/filter.h"
#include "mwidth/lowpass.h"
#include "filter_step.h"
#include "internal.h"

#define EPS 2.220446049250313e-16   /* 2^-52 */

/* x + y + w with one rounding error at most in the result (Knuth's TwoSum):
 * 1 + a1 + a2 of a pole pair near z = 1 is O((w0 T)^2), where plain sums
 * lose half the digits. */
double mw__filter_sum3(double x, double y, double w)
{
    double s = x + y, bb = s - x, e = (x - (s - bb)) + (y - bb);
    double t = s + w, cc = t - s, e2 = (s - (t - cc)) + (w - cc);
    return t + (e + e2);
}

void mw__filter_cascade(mw_filter *f, int n, double w0, double T_s)
{
    int i;
    memset(f, 0, sizeof *f);
    f->kind = MW_FILTER_CASCADE;
    f->order = n;
    f->w0 = w0;
    f->T = T_s;
    /* lowpass.c's arithmetic: the law's a and 1 - a, to the bit */
    f->a = mw_lowpass_pole(w0, T_s);
    f->b = -expm1(-w0 * T_s);
    f->n_sections = (n + 1) / 2;
    for (i = 0; i < f->n_sections; i++) {
        double *c = f->sos[i];
        int pair = 2 * i + 1 < n;
        /* two sections b/(1 - a z^-1) as one row b^2/(1 - 2a z^-1 + a^2 z^-2) */
        c[0] = pair ? f->b * f->b : f->b;
        c[1] = 0.0; c[2] = 0.0; c[3] = 1.0;
        c[4] = pair ? -2.0 * f->a : -f->a;
        c[5] = pair ? f->a * f->a : 0.0;
    }
    f->radius = n > 0 ? f->a : 0.0;
}

static const char *const row_field[MW_FILTER_MAX_SECTIONS] = { "sos[0]", "sos[1]", "sos[2]", "sos[3]" };

const char *mw__filter_coef_finite(int j)
{
    static const char *const why[6] = {
        "b0 must be finite", "b1 must be finite", "b2 must be finite",
        "a0 must be finite", "a1 must be finite", "a2 must be finite" };
    return why[j];
}

/* The rows' DC gain, scale and degree (filter.h, mw_filter_init_sos); stability
 * is the caller's (the design's radius, or the triangle below). */
static int rows_check(const mw_filter *f, int *order, mw_param_error *err)
{
    double gain = 1.0, widen = 0.0, scale = 1.0;
    int i, dn = 0, dd = 0;
    for (i = 0; i < f->n_sections; i++) {
        const double *c = f->sos[i];
        double nu = mw__filter_sum3(c[0], c[1], c[2]), de = mw__filter_sum3(1.0, c[4], c[5]);
        if (nu == 0.0)
            return mw__param_fail(err, row_field[i],
                                  "a zero at z = 1: DC gain 0, not a low-pass section: b0 + b1 + b2", nu);
        gain *= nu / de;
        widen += (fabs(c[0]) + fabs(c[1]) + fabs(c[2])) / fabs(nu)
               + (1.0 + fabs(c[4]) + fabs(c[5])) / fabs(de);
        /* the signal after row i is bounded by the product of the rows' sum |b|
         * up to i (times their resonance): refuse scales whose running product
         * leaves 1e100 (e.g. rows of 1e308 and 1e-308 in that order, of unit
         * DC gain but overflowing inside); the expanded numerator is bounded
         * by the same product */
        scale *= fabs(c[0]) + fabs(c[1]) + fabs(c[2]);
        if (!(scale <= 1e100))
            return mw__param_fail(err, row_field[i], "the product of sum |b| over the rows up to this "
                                  "one exceeds 1e100: the signal would overflow inside the filter", scale);
        dn += mw__filter_row_degree(c, 0);
        dd += mw__filter_row_degree(c, 3);
    }
    /* the DC gain that rounding the coefficients can move: at most 1e-6
     * (3.6e-7 for the designs at w0 T = 1e-4); larger, the rows cancel at z = 1
     * and no evaluation of H(1) is reliable */
    if (!(EPS * widen <= 1e-6))
        return mw__param_fail(err, "sos", "DC gain ill-conditioned, the coefficients cancel at z = 1 "
                              "(2^-52 sum |c| / |sum c| must be <= 1e-6)", EPS * widen);
    if (!(fabs(gain - 1.0) <= MW_FILTER_DC_TOL + EPS * widen))
        return mw__param_fail(err, "sos", "DC gain must be 1 within 1e-9, or within the rounding of the digits given "
                              "(a low-pass of unit gain, filter.h)", gain);
    /* the degree of the product (a pole and a zero at the origin that
     * zpk2sos puts in different rows of an odd order cancel) */
    *order = dn > dd ? dn : dd;
    return MW_OK;
}

int mw__filter_rows(const mw_filter *f, int *order, mw_param_error *err)
{
    return rows_check(f, order, err);
}

MW_API int mw_filter_validate(const mw_filter *f, mw_param_error *err)
{
    const double R = MW_FILTER_RADIUS_MAX;
    int rc, i, j, order, ki = (int)f->kind, cascade = f->kind == MW_FILTER_CASCADE;
    if (ki < 0 || ki >= MW_FILTER_KIND_COUNT)
        return mw__check_range(err, "kind", "", (double)ki, 0, MW_FILTER_KIND_COUNT - 1, 0, 0);
    rc = mw__check_range(err, "T", "s", f->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK && f->kind == MW_FILTER_SOS) {
        rc = mw__check_range(err, "n_sections", "", (double)f->n_sections, 1.0, MW_FILTER_MAX_SECTIONS, 0, 0);
        if (rc == MW_OK && f->w0 != 0.0)
            rc = mw__param_fail(err, "w0", "must be 0 for user sections", f->w0);
    } else if (rc == MW_OK) {
        /* w0 as stored (2 pi f0 may round onto pi/T for f0 just below Nyquist) */
        rc = mw__check_range(err, "order", "", (double)f->order, cascade ? 0.0 : 1.0,
                             MW_FILTER_MAX_ORDER, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "w0", "rad/s", f->w0, MW_W0T_MIN / f->T * (1.0 - 4.0 * EPS),
                                 MW_PI / f->T * (1.0 + 4.0 * EPS), 0, 0);
        if (rc == MW_OK && f->n_sections != (f->order + 1) / 2)
            rc = mw__param_fail(err, "n_sections", "must be ceil(order / 2)", (double)f->n_sections);
    }
    if (rc != MW_OK)
        return rc;
    if (cascade) {
        /* the law runs a and b: they must be the pole of eq. (3) at w0 T, to
         * the bit, and the rows (the analyses') the cascade's own */
        mw_filter g;
        mw__filter_cascade(&g, f->order, f->w0, f->T);
        if (f->a != g.a)
            return mw__param_fail(err, "a", "must be exp(-w0 T), the pole of eq. (3)", f->a);
        if (f->b != g.b)
            return mw__param_fail(err, "b", "must be -expm1(-w0 T) = 1 - a, the gain of eq. (3)", f->b);
        for (i = 0; i < g.n_sections; i++)
            for (j = 0; j < 6; j++)
                if (!(f->sos[i][j] == g.sos[i][j]))
                    return mw__param_fail(err, row_field[i], "differs from the cascade's section "
                                          "at this a: coefficient", (double)j);
        if (f->radius != g.radius)
            return mw__param_fail(err, "radius", "must be a (0 for order 0)", f->radius);
        return MW_OK;
    }
    if (f->a != 0.0 || f->b != 0.0)
        return mw__param_fail(err, f->a != 0.0 ? "a" : "b", "must be 0 but for the cascade",
                              f->a != 0.0 ? f->a : f->b);
    for (i = 0; i < f->n_sections; i++) {
        const double *c = f->sos[i];
        for (j = 0; j < 6; j++)   /* the coefficient named */
            if (!MW_FINITE(c[j]))
                return mw__param_fail(err, row_field[i], mw__filter_coef_finite(j), c[j]);
        if (c[3] != 1.0)
            return mw__param_fail(err, row_field[i], "a0 must be 1 (rows normalised by "
                                  "mw_filter_init_sos): a0", c[3]);
        /* both roots of z^2 + a1 z + a2 in |z| <= R: the stability triangle
         * |a2| <= 1, |a1| <= 1 + a2 of z^2 + (a1/R) z + a2/R^2 (Jury), no sqrt */
        if (!(fabs(c[5]) <= R * R && R * fabs(c[4]) <= R * R + c[5]))
            return mw__param_fail(err, row_field[i], "a pole outside |p| <= 1 - 1e-6 (unstable section, "
                                  "|a2| <= R^2 and R |a1| <= R^2 + a2 fail): a1", c[4]);
    }
    rc = rows_check(f, &order, err);
    if (rc == MW_OK && order != f->order)
        rc = mw__param_fail(err, "order", "must be the degree of the sections' product", (double)f->order);
    if (rc == MW_OK && !(f->radius >= 0.0 && f->radius <= R))
        rc = mw__check_range(err, "radius", "", f->radius, 0.0, R, 0, 0);
    return rc;
}

/* ---- the filter of a configuration ---------------------------------------- */

/* every field 0 (T aside): nothing set but the T that says "none" */
static int all_zero(const mw_filter *f)
{
    int i, j, z = (int)f->kind == 0 && f->order == 0 && f->w0 == 0.0 && f->n_sections == 0
               && f->a == 0.0 && f->b == 0.0 && f->radius == 0.0;
    for (i = 0; z && i < MW_FILTER_MAX_SECTIONS; i++)
        for (j = 0; j < 6; j++)
            z = z && f->sos[i][j] == 0.0;
    return z;
}

MW_API int mw_filter_resolve(mw_filter *out, const mw_filter *given, int n, double f0_hz,
                             double w0_rad_s, double T_s, mw_param_error *err)
{
    double w0 = 0.0;
    int rc;
    if (given == NULL || given->T == 0.0) {
        if (given != NULL && !all_zero(given))
            return mw__param_fail(err, "filter.T", "is 0 (no filter) but other fields of the filter "
                                  "are set: give the filter's T or zero it all", given->T);
        rc = mw__check_range(err, "n", "", (double)n, 0, MW_FILTER_MAX_ORDER, 0, 0);
        /* n = 0 has no cut-off to check (mw_loop ignores it): order 0 is
         * unity whatever w0, so a missing one stands in as 1/T */
        if (rc == MW_OK && n == 0 && (f0_hz == 0.0) == (w0_rad_s == 0.0))
            rc = mw_cutoff_w0(0.0, T_s > 0.0 ? 1.0 / T_s : 0.0, T_s, &w0, err);
        else if (rc == MW_OK)
            rc = mw_cutoff_w0(f0_hz, w0_rad_s, T_s, &w0, err);
        if (rc == MW_OK)
            mw__filter_cascade(out, n, w0, T_s);
        return rc;
    }
    if (n != 0)
        return mw__param_fail(err, "n", "must be 0 when a filter is given (its order counts)", (double)n);
    if (f0_hz != 0.0 || w0_rad_s != 0.0)
        return mw__param_fail(err, f0_hz != 0.0 ? "f0" : "w0",
                              "must be 0 when a filter is given (its cut-off counts)",
                              f0_hz != 0.0 ? f0_hz : w0_rad_s);
    if (given->T != T_s)
        return mw__param_fail(err, "filter.T", "must equal the configuration's T [s]", given->T);
    rc = mw_filter_validate(given, err);
    if (rc == MW_OK)
        *out = *given;
    return rc;
}

/* ---- per-sample evaluation ------------------------------------------------ */

MW_API void mw_filter_reset(const mw_filter *f, mw_filter_state *s, double u0)
{
    int i;
    memset(s, 0, sizeof *s);
    if (u0 == 0.0)   /* at rest: +0 everywhere (a negative row gain would give -0) */
        return;
    if (f->kind == MW_FILTER_CASCADE) {
        for (i = 0; i < f->order; i++)
            s->s[i] = u0;
        return;
    }
    for (i = 0; i < f->n_sections; i++) {   /* steady state of row i at its input u0 */
        const double *c = f->sos[i];
        double y = u0 * (mw__filter_sum3(c[0], c[1], c[2]) / mw__filter_sum3(1.0, c[4], c[5]));
        s->s[2 * i] = y - c[0] * u0;
        s->s[2 * i + 1] = c[2] * u0 - c[5] * y;
        u0 = y;
    }
}

MW_API double mw_filter_step(const mw_filter *f, mw_filter_state *s, double u)
{
    return mw__filter_step(f, s, u);
}

MW_API void mw_filter_run(const mw_filter *f, mw_filter_state *s, const double *u, double *y,
                          size_t len)
{
    size_t i;
    for (i = 0; i < len; i++)
        y[i] = mw__filter_step(f, s, u[i]);
}

MW_API void mw_filter_impulse(const mw_filter *f, double *h, size_t len)
{
    mw_filter_state s;
    size_t k;
    memset(&s, 0, sizeof s);
    for (k = 0; k < len; k++)
        h[k] = mw__filter_step(f, &s, k == 0 ? 1.0 : 0.0);
}

MW_API double mw_filter_pole_radius(const mw_filter *f)
{
    return f->radius;
}
