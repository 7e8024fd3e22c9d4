/* SPDX-License-Identifier: BSD-3-Clause */
/* norm.c: ||D(z) H(z)^n||_1 [1/s^2] in closed form and as a truncated sum with
 * an exact tail bound, and the noise-free mass bound of eq. (37) of the M-Width
 * paper. See norm.h for the derivation. T [s], w0 [rad/s], c [N], delta [m]. */
#include <string.h>
#include "mwidth/norm.h"
#include "mwidth/lowpass.h"
#include "blocks.h"
#include "filter_step.h"
#include "loop.h"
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

/* ---- any filter: the certified sum (norm.h) ------------------------------- */

#define FSS_DIM (2 * MW_FILTER_MAX_SECTIONS)
#define FSS_MAX_LOG2_P 23
#define FSS_INFLATE (1.0 + 1e-10)

/* The filter as a state machine, read off its own step: column j of A is the
 * next state from the unit state e_j with no input, C_j that step's output;
 * B, D the same from rest with a unit input. */
typedef struct {
    int d;
    double A[FSS_DIM][FSS_DIM], B[FSS_DIM], C[FSS_DIM], D;
    double S, q;        /* tail constants of norm.h */
} fss;

static int state_dim(const mw_filter *f)
{
    return f->kind == MW_FILTER_CASCADE ? f->order : 2 * f->n_sections;
}

static void fss_build(const mw_filter *f, fss *m)
{
    mw_filter_state s;
    int i, j;
    m->d = state_dim(f);
    for (j = 0; j <= m->d; j++) {
        double y;
        memset(&s, 0, sizeof s);
        if (j < m->d)
            s.s[j] = 1.0;
        y = mw__filter_step(f, &s, j < m->d ? 0.0 : 1.0);
        for (i = 0; i < m->d; i++) {
            if (j < m->d)
                m->A[i][j] = s.s[i];
            else
                m->B[i] = s.s[i];
        }
        if (j < m->d)
            m->C[j] = y;
        else
            m->D = y;
    }
}

static double inf_norm(const double (*X)[FSS_DIM], int d)
{
    double nrm = 0.0;
    int i, j;
    for (i = 0; i < d; i++) {
        double r = 0.0;
        for (j = 0; j < d; j++)
            r += fabs(X[i][j]);
        if (r > nrm)
            nrm = r;
    }
    return nrm;
}

/* P = 2^p with ||A^P||_inf <= 1/2 by repeated squaring, then S by running
 * the row C A^r for r < P. Returns MW_ENOCONV past 2^FSS_MAX_LOG2_P. */
static int fss_tail_constants(fss *m)
{
    double X[FSS_DIM][FSS_DIM], Y[FSS_DIM][FSS_DIM], c[FSS_DIM], cn[FSS_DIM];
    long r, P = 1;
    int i, j, k, p = 0, d = m->d;
    if (d == 0) {
        m->S = 0.0; m->q = 0.0;
        return MW_OK;
    }
    memcpy(X, m->A, sizeof X);
    while ((m->q = inf_norm((const double (*)[FSS_DIM])X, d)) > 0.5) {
        if (++p > FSS_MAX_LOG2_P || !MW_FINITE(m->q))
            return MW_ENOCONV;
        for (i = 0; i < d; i++)
            for (j = 0; j < d; j++) {
                double acc = 0.0;
                for (k = 0; k < d; k++)
                    acc += X[i][k] * X[k][j];
                Y[i][j] = acc;
            }
        memcpy(X, Y, sizeof X);
        P *= 2;
    }
    m->S = 0.0;
    memcpy(c, m->C, sizeof c);
    for (r = 0; r < P; r++) {
        for (j = 0; j < d; j++)
            m->S += fabs(c[j]);
        for (j = 0; j < d; j++) {
            double acc = 0.0;
            for (k = 0; k < d; k++)
                acc += c[k] * m->A[k][j];
            cn[j] = acc;
        }
        memcpy(c, cn, sizeof c);
    }
    m->S *= FSS_INFLATE;
    m->q *= FSS_INFLATE;
    return MW_OK;
}

/* The state machine of a rational H(q) = sum b_j q^j / sum a_j q^j, q = z^-1,
 * a_0 = 1, degree N <= FSS_DIM, in direct form II transposed:
 * y = b_0 u + s_0, s_i' = (b_(i+1) - a_(i+1) b_0) u - a_(i+1) s_0 + s_(i+1). */
static void fss_rational(const double *b, const double *a, int N, fss *m)
{
    int i;
    memset(m, 0, sizeof *m);
    m->d = N;
    m->D = b[0];
    if (N > 0)
        m->C[0] = 1.0;
    for (i = 0; i < N; i++) {
        m->A[i][0] = -a[i + 1];
        if (i + 1 < N)
            m->A[i][i + 1] = 1.0;
        m->B[i] = b[i + 1] - a[i + 1] * b[0];
    }
}

/* sum |y[k]| of the system's response to the input u[0..nu-1] (then 0), the
 * tail certified as in norm.h; scale multiplies every output */
static int certified_sum(fss *m, const double *u, int nu, double scale,
                         double rel_tol, double *l1, double *tail, size_t *terms)
{
    double s[FSS_DIM], sn[FSS_DIM];
    double sum = 0.0, comp = 0.0, k_tail = 0.0;
    size_t k, cap;
    int rc = fss_tail_constants(m);
    if (rc != MW_OK) {
        *l1 = NAN; *tail = HUGE_VAL;
        if (terms)
            *terms = 0;
        return rc;
    }
    if (m->d > 0)
        k_tail = m->S / (1.0 - m->q);
    cap = (size_t)1 << (FSS_MAX_LOG2_P + 4);
    memset(s, 0, sizeof s);
    *tail = HUGE_VAL;
    for (k = 0; k < cap; k++) {
        double y, t, x = 0.0, uk = (int)k < nu ? u[k] : 0.0;
        int i, j;
        if ((int)k >= nu) {                  /* input over: bound the rest */
            for (i = 0; i < m->d; i++)
                if (fabs(s[i]) > x)
                    x = fabs(s[i]);
            *tail = fabs(scale) * k_tail * x;
            if (*tail <= rel_tol * sum)
                break;
        }
        y = m->D * uk;
        for (i = 0; i < m->d; i++)
            y += m->C[i] * s[i];
        for (i = 0; i < m->d; i++) {
            double acc = m->B[i] * uk;
            for (j = 0; j < m->d; j++)
                acc += m->A[i][j] * s[j];
            sn[i] = acc;
        }
        memcpy(s, sn, sizeof s);
        y = fabs(scale * y) - comp;
        t = sum + y;                          /* Kahan, as mw_norm_l1_sum */
        comp = (t - sum) - y;
        sum = t;
    }
    *l1 = sum;
    if (terms)
        *terms = k;
    return *tail <= rel_tol * sum ? MW_OK : MW_ENOCONV;
}

int mw__rational_l1(const double *b, const double *a, int N, double rel_tol, double *l1,
                    double *tail)
{
    const double one = 1.0;
    fss m;
    if (N < 0 || N > FSS_DIM || a[0] != 1.0)
        return MW_EINVAL;
    fss_rational(b, a, N, &m);
    return certified_sum(&m, &one, 1, 1.0, rel_tol, l1, tail, NULL);
}

static int filter_arg(const mw_filter *f, double rel_tol, mw_param_error *err)
{
    int rc = mw_filter_check(f, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "rel_tol", "", rel_tol, 1e-15, 1.0, 0, 1);
    return rc;
}

int mw__filter_l1(const mw_filter *f, double rel_tol, double *l1, mw_param_error *err)
{
    const double one = 1.0;
    double sum, tail;
    fss m;
    int rc;
    fss_build(f, &m);
    rc = certified_sum(&m, &one, 1, 1.0, rel_tol, &sum, &tail, NULL);
    if (rc != MW_OK)
        return mw__param_fail(err, "filter", "its impulse response decays too slowly to bound; radius",
                              f->radius);
    *l1 = sum + tail;
    return MW_OK;
}

MW_API int mw_filter_norm_l1_sum(const mw_filter *f, double rel_tol, double *l1, double *tail_bound,
                                 size_t *terms, mw_param_error *err)
{
    double d2[3];
    fss m;
    int rc = filter_arg(f, rel_tol, err);
    if (rc != MW_OK)
        return rc;
    d2[0] = 1.0; d2[1] = -2.0; d2[2] = 1.0;   /* D(z) on a unit impulse, times T^2 */
    fss_build(f, &m);
    return certified_sum(&m, d2, 3, 1.0 / (f->T * f->T), rel_tol, l1, tail_bound, terms);
}

MW_API int mw_filter_norm_l1(const mw_filter *f, double rel_tol, double *l1, double *tail_bound,
                             mw_param_error *err)
{
    int rc;
    if (f->kind != MW_FILTER_CASCADE)
        return mw_filter_norm_l1_sum(f, rel_tol, l1, tail_bound, NULL, err);
    rc = filter_arg(f, rel_tol, err);
    if (rc == MW_OK)
        rc = mw_norm_l1(f->T, f->w0, f->order, l1, err);
    if (rc == MW_OK)
        *tail_bound = 0.0;
    return rc;
}

MW_API int mw_noise_free_mass_filter(double c_N, double delta_m, const mw_filter *f,
                                     double *M_max_kg, mw_param_error *err)
{
    double l1, tail;
    int rc;
    if (f->kind == MW_FILTER_CASCADE) {
        rc = mw_filter_check(f, err);
        return rc == MW_OK ? mw_noise_free_mass(c_N, delta_m, f->T, f->w0, f->order, M_max_kg, err)
                           : rc;
    }
    rc = mw__check_range(err, "c", "N", c_N, 0.0, 1e4, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta_m, 1e-12, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw_filter_norm_l1(f, 1e-12, &l1, &tail, err);
    if (rc == MW_OK) {
        *M_max_kg = 2.0 * c_N / (delta_m * (l1 + tail));
        if (!MW_FINITE(*M_max_kg))
            rc = MW_ERANGE;
    }
    return rc;
}
