/* SPDX-License-Identifier: BSD-3-Clause */
/* norm.c: ||D(z) H(z)^n||_1 [1/s^2] in closed form and as a truncated sum with
 * an exact tail bound, and the noise-free mass bound of eq. (37) of the M-Width
 * paper. See norm.h for the derivation. T [s], w0 [rad/s], c [N], delta [m]. */
#include "mwidth/norm.h"
#include "mwidth/lowpass.h"
#include "blocks.h"
#include "internal.h"

static int check(double T, double w0, int n, mw_param_error *err)
{
    int rc = mw__check_range(err, "n", "", (double)n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK && n > 0)
        rc = mw__check_range(err, "w0", "rad/s", w0, MW_W0T_MIN / T, MW_PI / T, 0, 1);
    return rc;
}

/* h[k] = (1-a)^n C(k+n-1, n-1) a^k for n >= 1, advanced by the exact ratio
 * h[k]/h[k-1] = a (k+n-1)/k. */
typedef struct { double h, a; int n; long k; } hseq;

static void hseq_start(hseq *s, double a, double b, int n)
{
    int i;
    s->h = 1.0;
    for (i = 0; i < n; i++)
        s->h *= b;
    s->a = a; s->n = n; s->k = 0;
}

static double hseq_next(hseq *s)   /* returns h[k], then k++ */
{
    double h = s->h;
    s->k++;
    s->h *= s->a * (double)(s->k + s->n - 1) / (double)s->k;
    return h;
}

MW_API int mw_norm_l1(double T_s, double w0_rad_s, int n, double *l1, mw_param_error *err)
{
    double a, b, fmax, fmin, f, fprev, hprev;
    hseq s;
    int rc = check(T_s, w0_rad_s, n, err);
    if (rc != MW_OK)
        return rc;
    if (n == 0) {                       /* g = (1, -2, 1)/T^2 */
        *l1 = 4.0 / (T_s * T_s);
        return MW_OK;
    }
    a = exp(-w0_rad_s * T_s);
    b = -expm1(-w0_rad_s * T_s);
    if (n == 1) {                       /* f = (1-a), -(1-a)^2 a^(k-1): 2(1-a)(2-a) */
        *l1 = 2.0 * b * (1.0 + b) / (T_s * T_s);
        return MW_OK;
    }
    /* n >= 2: f[0] = h[0] > 0, and for k >= 1, without cancellation,
     *   f[k] = h[k] - h[k-1] = h[k-1] ((n-1) a - k (1-a)) / k;
     * scan until f has passed its minimum (it rises to 0 after it). */
    hseq_start(&s, a, b, n);
    hprev = hseq_next(&s);              /* h[0]; s.k = 1 */
    f = hprev;                          /* f[0] = h[0] */
    fmax = f; fmin = f; fprev = f;
    for (;;) {
        double k = (double)s.k;         /* f[k] from h[k-1] */
        f = hprev * (((double)(n - 1) * a - k * b) / k);
        hprev = hseq_next(&s);          /* h[k]; s.k = k + 1 */
        if (f > fmax) fmax = f;
        if (f < fmin) fmin = f;
        if (f < 0.0 && f > fprev)       /* rising again after the minimum */
            break;
        fprev = f;
    }
    *l1 = 2.0 * (fmax - fmin) / (T_s * T_s);
    return MW_OK;
}

MW_API int mw_norm_l1_sum(double T_s, double w0_rad_s, int n, double rel_tol,
                          size_t max_terms, double *l1, double *tail_bound,
                          size_t *terms, mw_param_error *err)
{
    mw_diff2 d;
    mw_lowpass h, hf;          /* hf: H^n on (1 - z^-1) delta gives f[k] directly */
    double sum = 0.0, comp = 0.0, f = 0.0, T2 = T_s * T_s;
    int sign_changes = 0, last_sign = 0;
    size_t k;
    int rc = check(T_s, w0_rad_s, n, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "rel_tol", "", rel_tol, 1e-16, 1.0, 0, 1);
    if (rc != MW_OK)
        return rc;
    mw_diff2_init(&d, T_s, NULL);
    h.n = 0; h.a = 0.0; h.b = 0.0;
    if (n > 0)
        mw_lowpass_init(&h, n, w0_rad_s, T_s, NULL);
    hf = h;
    *tail_bound = HUGE_VAL;
    for (k = 0; k < max_terms; k++) {
        double u = (k == 0) ? 1.0 : 0.0;
        double g = mw__lowpass_step(&h, mw__diff2_step(&d, u));
        double y = fabs(g) - comp, t = sum + y;    /* Kahan: 1e7 terms stay exact */
        int sg = (g > 0.0) - (g < 0.0);
        comp = (t - sum) - y;
        sum = t;
        f = mw__lowpass_step(&hf, u - (k == 1 ? 1.0 : 0.0));
        if (sg != 0 && sg != last_sign) {
            if (last_sign != 0)
                sign_changes++;
            last_sign = sg;
        }
        /* past the second sign change the rest is positive and sums to -f[k] */
        if (sign_changes >= 2 || (n == 0 && k >= 2)) {
            *tail_bound = (n == 0) ? 0.0 : fabs(f) / T2;
            if (*tail_bound <= rel_tol * sum) {
                k++;
                break;
            }
        }
    }
    *l1 = sum;
    if (terms)
        *terms = k;
    return (*tail_bound <= rel_tol * sum) ? MW_OK : MW_ENOCONV;
}

MW_API int mw_impulse_response(double T_s, double w0_rad_s, int n, double *g, size_t len,
                               mw_param_error *err)
{
    double h0 = 0.0, h1 = 0.0, h2 = 0.0, T2 = T_s * T_s;
    hseq s;
    size_t k;
    int rc = check(T_s, w0_rad_s, n, err);
    if (rc != MW_OK)
        return rc;
    if (n > 0)
        hseq_start(&s, exp(-w0_rad_s * T_s), -expm1(-w0_rad_s * T_s), n);
    for (k = 0; k < len; k++) {
        h2 = h1; h1 = h0;
        h0 = (n > 0) ? hseq_next(&s) : (k == 0 ? 1.0 : 0.0);
        g[k] = (h0 - 2.0 * h1 + h2) / T2;
    }
    return MW_OK;
}

MW_API int mw_noise_free_mass(double c_N, double delta_m, double T_s, double w0_rad_s,
                              int n, double *M_max_kg, mw_param_error *err)
{
    double l1;
    /* the physical ranges of mw_device_check: 2c / (delta l1) stays finite */
    int rc = mw__check_range(err, "c", "N", c_N, 0.0, 1e4, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta_m, 1e-12, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw_norm_l1(T_s, w0_rad_s, n, &l1, err);
    if (rc == MW_OK) {
        *M_max_kg = 2.0 * c_N / (delta_m * l1);
        if (!MW_FINITE(*M_max_kg))
            rc = MW_ERANGE;
    }
    return rc;
}
