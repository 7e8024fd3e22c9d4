/* SPDX-License-Identifier: BSD-3-Clause */
/* noise.c: describing function of the quantizer, eq. (26) of the M-Width
 * paper, and the limit-cycle prediction of eqs. (27)-(28) (see noise.h).
 * A [quantization intervals], delta [m], M [kg], omega [rad/s]. */
#include "mwidth/noise.h"
#include "internal.h"

static double df(double A)
{
    double s = 0.0;
    long l, top = (long)floor(A);
    for (l = 1; l <= top; l++)
        s += sqrt((A - (double)l) * (A + (double)l));
    return 2.0 / (MW_PI * A) + 4.0 / (MW_PI * A * A) * s;
}

MW_API int mw_describing_function(double A, double *N, mw_param_error *err)
{
    int rc = mw__check_range(err, "A", "", A, 0.0, 1e6, 1, 0);
    if (rc != MW_OK)
        return rc;
    *N = df(A);
    return MW_OK;
}

MW_API int mw_limit_cycle_predict(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                  mw_model model, double M, double delta, mw_limit_cycle *out,
                                  mw_param_error *err)
{
    mw_bounds b;
    double Mi, wi;
    int rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw_stability_bounds(dev, env, loop, model, &b, err);
    if (rc != MW_OK)
        return rc;
    out->exists = 0;
    out->A = out->amplitude_m = out->omega = out->frequency_hz = NAN;
    out->loop_stable = (M > b.M_min && M < b.M_max);
    if (M == 0.0 || !out->loop_stable)
        return MW_OK;
    Mi = M > 0.0 ? b.M_max : b.M_min;
    wi = M > 0.0 ? b.omega_star_pos : b.omega_star_neg;
    if (!MW_FINITE(Mi) || !(wi > 0.0))
        return MW_OK;                 /* no crossover of that sign, or only at w = 0 */
    out->exists = 1;
    out->A = 2.0 * M / (MW_PI * Mi);  /* N(A) = 2/(pi A) = Mi / M, A < 1 */
    out->amplitude_m = out->A * delta;
    out->omega = wi;
    out->frequency_hz = wi / (2.0 * MW_PI);
    return MW_OK;
}

/* ---- every intersection of eq. 27 ----------------------------------------- */

#define SEG_POINTS 64   /* samples per unit interval of A, at A = k + u^2 */

static void add_branch(mw_lc_branch *out, int max, int *count, double A, double delta,
                       double w, double Mi, int dir, double M, int dN)
{
    if (*count < max) {
        mw_lc_branch *o = &out[*count];
        o->A = A;
        o->amplitude_m = A * delta;
        o->omega = w;
        o->frequency_hz = w / (2.0 * MW_PI);
        o->M_i = Mi;
        o->stable = ((double)dir * M * (double)dN < 0.0) ? 1 : 0;
    }
    (*count)++;
}

/* roots of N(A) = r on [k, hi] (hi <= k + 1), sampled at A = k + (hi - k) u^2
 * (the sqrt onset of the new term at A = k resolved), bisected to 1e-13 */
static void segment_roots(double k, double hi, double r, mw_lc_branch *out, int max, int *count,
                          double delta, double w, double Mi, int dir, double M)
{
    double ap = k, gp = df(k) - r;
    int j;
    for (j = 1; j <= SEG_POINTS; j++) {
        double u = (double)j / SEG_POINTS, a = k + (hi - k) * u * u, g = df(a) - r;
        if ((gp < 0.0 && g >= 0.0) || (gp > 0.0 && g <= 0.0)) {
            double lo = ap, up = a, glo = gp;
            int it;
            for (it = 0; it < 100 && up - lo > 1e-13 * up; it++) {
                double mid = 0.5 * (lo + up), gm = df(mid) - r;
                if ((gm < 0.0) == (glo < 0.0)) {
                    lo = mid; glo = gm;
                } else {
                    up = mid;
                }
            }
            add_branch(out, max, count, 0.5 * (lo + up), delta, w, Mi, dir, M, g > gp ? 1 : -1);
        }
        ap = a; gp = g;
    }
}

MW_API int mw_limit_cycles(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                           mw_model model, double M, double delta, double A_max,
                           mw_lc_branch *out, int max, int *count, mw_param_error *err)
{
    double w[MW_LC_MAX_CROSSINGS], Mi[MW_LC_MAX_CROSSINGS];
    int dir[MW_LC_MAX_CROSSINGS], nc = 0, i;
    int rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "A_max", "", A_max, 1.0, 200.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "max", "", (double)max, 0.0, 1e9, 0, 0);
    if (rc == MW_OK && max > 0 && !out)
        rc = mw__param_fail(err, "out", "must not be NULL when max > 0", 0.0);
    if (rc == MW_OK)
        rc = mw_phase_crossovers(dev, env, loop, model, w, Mi, dir, MW_LC_MAX_CROSSINGS, &nc, err);
    if (rc != MW_OK)
        return rc;
    *count = 0;
    if (M == 0.0)
        return MW_OK;
    if (nc > MW_LC_MAX_CROSSINGS)
        nc = MW_LC_MAX_CROSSINGS;
    for (i = 0; i < nc; i++) {
        double r = Mi[i] / M, k;
        if (!(r > 0.0))
            continue;                       /* N(A) > 0: only same-sign crossings */
        if (r > 2.0 / MW_PI)                /* A < 1: N = 2/(pi A) falls */
            add_branch(out, max, count, 2.0 / (MW_PI * r), delta, w[i], Mi[i], dir[i], M, -1);
        /* on [k, k+1], |N(A) - 1| <= 2/(pi k) (the sum against the integral of
         * sqrt(A^2 - x^2)): segments that cannot reach r are skipped */
        for (k = 1.0; k < A_max; k += 1.0)
            if (fabs(r - 1.0) <= 2.0 / (MW_PI * k))
                segment_roots(k, k + 1.0 < A_max ? k + 1.0 : A_max, r, out, max, count,
                              delta, w[i], Mi[i], dir[i], M);
    }
    return MW_OK;
}
