/* SPDX-License-Identifier: BSD-3-Clause */
/* filter.c: the control path's low-pass filter as one value (filter.h): the
 * design of each family into second-order sections, mw_filter_check (a filter
 * equal to its own design), the frequency response and the rational
 * polynomials: what needs tan, cos and complex arithmetic, outside the
 * embeddable core. The cascade, the core-safe validation, the configuration's
 * filter and the per-sample step are in filter_core.c. f0 [Hz], w0 [rad/s],
 * T [s]. A new family is an analog prototype (its poles at unit cut-off) and
 * one line in `families` below. */
#include <complex.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mwidth/filter.h"
#include "mwidth/lowpass.h"
#include "filter_eval.h"
#include "filter_step.h"   /* mw__filter_cascade, mw__filter_rows */
#include "internal.h"

#define EPS 2.220446049250313e-16   /* 2^-52 */

/* ---- analog prototypes: poles at unit cut-off, upper half-plane ones in
 * up[0 .. N/2-1] and, for odd N, the real one in *real. ---------------------- */

/* Butterworth: p = -exp(j pi m/(2N)), m = -N+1, -N+3, ..., N-1 (unit circle,
 * left half-plane); m < 0 gives the upper half. */
static int butter_proto(int N, double complex *up, double *real)
{
    int j;
    for (j = 0; j < N / 2; j++) {
        double th = MW_PI * (double)(N - 1 - 2 * j) / (2.0 * (double)N);
        up[j] = -cos(th) + I * sin(th);
    }
    *real = -1.0;
    return MW_OK;
}

/* p(x) and p'(x) of the monic c[0..N] (c[N] = 1) by Horner */
static double complex horner(const double *c, int N, double complex x, double complex *dp)
{
    double complex p = c[N], d = 0.0;
    int k;
    for (k = N - 1; k >= 0; k--) {
        d = d * x + p;
        p = p * x + c[k];
    }
    *dp = d;
    return p;
}

/* Bessel, phase-normalised: the roots of the reverse Bessel polynomial
 *   theta_N(s) = sum_k (2N-k)! / (2^(N-k) k! (N-k)!) s^k
 * (poles of the delay-normalised filter), scaled by a0^(-1/N), a0 = theta_N(0),
 * so that their product is 1 (unit DC gain with k = 1) and the asymptotes are
 * the Butterworth filter's: scipy's besselap(norm='phase'). Roots by the
 * Aberth-Ehrlich iteration, then Newton polishing. */
static int bessel_proto(int N, double complex *up, double *real)
{
    double c[MW_FILTER_MAX_ORDER + 1], R, sc, worst = HUGE_VAL;
    double complex z[MW_FILTER_MAX_ORDER];
    int k, it, nu = 0, nr = 0;
    c[N] = 1.0;
    for (k = N; k >= 1; k--)   /* a_{k-1} = a_k (2N-k+1) k / (2 (N-k+1)), exact integers */
        c[k - 1] = c[k] * (double)(2 * N - k + 1) * (double)k / (2.0 * (double)(N - k + 1));
    R = pow(c[0], 1.0 / (double)N);   /* geometric mean of |roots| */
    for (k = 0; k < N; k++) {
        double th = 2.0 * MW_PI * (double)k / (double)N + 0.4;
        z[k] = R * (cos(th) + I * sin(th));
    }
    for (it = 0; it < 100; it++) {
        worst = 0.0;
        for (k = 0; k < N; k++) {
            double complex dp, p = horner(c, N, z[k], &dp), s = 0.0, ratio, w;
            int j;
            if (p == 0.0)
                continue;
            for (j = 0; j < N; j++)
                if (j != k)
                    s += 1.0 / (z[k] - z[j]);
            ratio = p / dp;
            w = ratio / (1.0 - ratio * s);
            z[k] -= w;
            if (cabs(w) > worst * cabs(z[k]))
                worst = cabs(w) / cabs(z[k]);
        }
        if (worst <= 1e-14)
            break;
    }
    if (!(worst <= 1e-9))
        return MW_ENOCONV;
    sc = pow(10.0, -log10(c[0]) / (double)N);   /* the phase normalisation */
    for (k = 0; k < N; k++) {
        double complex dp, p;
        int j;
        if (fabs(cimag(z[k])) <= 1e-8 * cabs(z[k])) {   /* the real root */
            double x = creal(z[k]);
            for (j = 0; j < 3; j++) {
                double pr = c[N], dr = 0.0;
                int m;
                for (m = N - 1; m >= 0; m--) {
                    dr = dr * x + pr;
                    pr = pr * x + c[m];
                }
                if (dr != 0.0)
                    x -= pr / dr;
            }
            if (nr++ == 0)
                *real = x * sc;
        } else if (cimag(z[k]) > 0.0) {
            for (j = 0; j < 2; j++) {
                p = horner(c, N, z[k], &dp);
                if (dp != 0.0)
                    z[k] -= p / dp;
            }
            if (nu < N / 2)
                up[nu] = z[k] * sc;
            nu++;
        }
    }
    return (nu == N / 2 && nr == N % 2) ? MW_OK : MW_ENOCONV;
}

typedef int (*proto_fn)(int N, double complex *up, double *real);

/* the registry: one line per family */
static const struct family {
    const char *name;
    int min_order;
    proto_fn proto;      /* NULL: not an analog-prototype design */
} families[MW_FILTER_KIND_COUNT] = {
    [MW_FILTER_CASCADE] = { "cascade", 0, NULL },
    [MW_FILTER_BUTTER]  = { "butter",  1, butter_proto },
    [MW_FILTER_BESSEL]  = { "bessel",  1, bessel_proto },
    [MW_FILTER_SOS]     = { "sos",     1, NULL },
};

MW_API const char *mw_filter_kind_name(int kind)
{
    return (kind >= 0 && kind < MW_FILTER_KIND_COUNT) ? families[kind].name : NULL;
}

/* ---- per-section arithmetic ---------------------------------------------- */

/* max |root| of z^2 + a1 z + a2 */
static double row_radius(double a1, double a2)
{
    double d = a1 * a1 - 4.0 * a2, r1, r2;
    if (d < 0.0)
        return sqrt(a2);
    r1 = -0.5 * (a1 + (a1 < 0.0 ? -sqrt(d) : sqrt(d)));   /* the larger root, no cancellation */
    r2 = r1 != 0.0 ? a2 / r1 : 0.0;
    return fmax(fabs(r1), fabs(r2));
}

static const char *const row_field[MW_FILTER_MAX_SECTIONS] = { "sos[0]", "sos[1]", "sos[2]", "sos[3]" };

/* Order, radius and the checks shared by every kind: each row stable (its
 * radius, for mw_filter_pole_radius), then the DC gain, scale and degree
 * (filter_core.c, which the core's mw_filter_validate shares). */
static int finish_sections(mw_filter *f, mw_param_error *err)
{
    int i, rc;
    f->radius = 0.0;
    for (i = 0; i < f->n_sections; i++) {
        double r = row_radius(f->sos[i][4], f->sos[i][5]);
        if (!(r <= MW_FILTER_RADIUS_MAX))
            return mw__param_fail(err, row_field[i],
                                  "a pole outside |p| <= 1 - 1e-6 (unstable section): |p|", r);
        f->radius = fmax(f->radius, r);
    }
    rc = mw__filter_rows(f, &f->order, err);
    if (rc == MW_OK && (f->order < 1 || f->order > MW_FILTER_MAX_ORDER))
        return mw__check_range(err, "order", "", (double)f->order, 1.0, MW_FILTER_MAX_ORDER, 0, 0);
    return rc;
}

/* ---- design: analog prototype -> bilinear (pre-warped at w0) -> sections,
 * paired as scipy's zpk2sos(pairing='nearest'). --------------------------- */

typedef struct { double re, im; int real; } root;

static double dist_to_circle(root p)
{
    return fabs(1.0 - hypot(p.re, p.im));
}

static root pop(root *v, int *n, int i)
{
    root r = v[i];
    for (; i + 1 < *n; i++)
        v[i] = v[i + 1];
    (*n)--;
    return r;
}

/* index of the zero nearest to p (zeros here are all real: -1 or 0) */
static int nearest_zero(const double *zr, int nz, root p)
{
    int j, best = 0;
    for (j = 1; j < nz; j++)
        if (hypot(zr[j] - p.re, p.im) < hypot(zr[best] - p.re, p.im))
            best = j;
    return best;
}

static void pop_zero(double *zr, int *nz, int j)
{
    for (; j + 1 < *nz; j++)
        zr[j] = zr[j + 1];
    (*nz)--;
}

static int design(mw_filter *f, const struct family *fam, int N, double w0, double T)
{
    double complex up[MW_FILTER_MAX_ORDER / 2];
    double realp = 0.0, zr[MW_FILTER_MAX_ORDER + 1], K = tan(0.5 * w0 * T), k;
    root P[MW_FILTER_MAX_ORDER / 2 + 2];
    int np = 0, nz = 0, nc, j, si, ns = (N + 1) / 2;
    int rc = fam->proto(N, up, &realp);
    if (rc != MW_OK)
        return rc;
    /* bilinear z = (1 + K s)/(1 - K s), s = the prototype pole at unit
     * cut-off: pre-warped so that the analog w = 1 maps to w0 exactly */
    k = 1.0;
    for (j = 0; j < N / 2; j++) {
        double complex z = (1.0 + K * up[j]) / (1.0 - K * up[j]);
        double complex g = K * up[j] / (1.0 - K * up[j]);
        root r = { creal(z), cimag(z), 0 };
        P[np++] = r;
        k *= creal(g) * creal(g) + cimag(g) * cimag(g);   /* |1 - z|^2 / 4 */
    }
    nc = np;
    /* complex ones sorted by real part, then |imag| (as _cplxreal) */
    for (j = 1; j < nc; j++) {
        root t = P[j];
        int i = j;
        while (i > 0 && (P[i - 1].re > t.re || (P[i - 1].re == t.re && P[i - 1].im > t.im))) {
            P[i] = P[i - 1];
            i--;
        }
        P[i] = t;
    }
    for (j = 0; j < N; j++)
        zr[nz++] = -1.0;
    if (N % 2) {
        root r = { (1.0 + K * realp) / (1.0 - K * realp), 0.0, 1 }, o = { 0.0, 0.0, 1 };
        k *= -K * realp / (1.0 - K * realp);   /* (1 - z) / 2 */
        /* odd order: zpk2sos pads a pole and a zero at the origin; reals ascending */
        if (r.re < 0.0) { P[np++] = r; P[np++] = o; } else { P[np++] = o; P[np++] = r; }
        zr[nz++] = 0.0;
    }
    /* unit DC gain: k = prod (1 - p) / prod (1 - z) over the N poles and the
     * N zeros z = -1, with 1 - p = -2 K s / (1 - K s) from the prototype pole
     * s: no cancellation in 1 - p for a pole near z = 1 */
    f->n_sections = ns;
    for (si = ns - 1; si >= 0; si--) {
        double *c = f->sos[si], z1, z2 = 0.0, p2 = 0.0;   /* p2: a real partner of a real p1 */
        int i1 = 0, nreal = 0;
        root p1;
        for (j = 1; j < np; j++)
            if (dist_to_circle(P[j]) < dist_to_circle(P[i1]))
                i1 = j;
        p1 = pop(P, &np, i1);
        for (j = 0; j < np; j++)
            nreal += P[j].real;
        if (p1.real && nreal == 0) {
            /* the last real pole, with a pole and a zero at the origin */
            j = nearest_zero(zr, nz, p1);
            z1 = zr[j];
            pop_zero(zr, &nz, j);
        } else {
            if (p1.real) {            /* the real one nearest the circle */
                int i2 = -1;
                for (j = 0; j < np; j++)
                    if (P[j].real && (i2 < 0 || dist_to_circle(P[j]) < dist_to_circle(P[i2])))
                        i2 = j;
                p2 = pop(P, &np, i2).re;
            }                         /* (a complex p1 pairs with its conjugate) */
            /* (the zeros are real: zpk2sos's complex-zero cases do not arise) */
            j = nearest_zero(zr, nz, p1);
            z1 = zr[j];
            pop_zero(zr, &nz, j);
            j = nearest_zero(zr, nz, p1);
            z2 = zr[j];
            pop_zero(zr, &nz, j);
        }
        c[0] = 1.0;
        c[1] = -z2 + -z1;
        c[2] = z1 * z2 + 0.0;      /* + 0.0: no -0 (0 * -1) */
        c[3] = 1.0;
        if (p1.real) {
            c[4] = -p2 + -p1.re;
            c[5] = p1.re * p2 + 0.0;
        } else {
            c[4] = -(p1.re + p1.re);
            c[5] = p1.re * p1.re + p1.im * p1.im;
        }
    }
    for (j = 0; j < 3; j++)
        f->sos[0][j] *= k;
    return MW_OK;
}

/* the design of a validated kind, order, w0 [rad/s], T [s] */
static int build(mw_filter *f, int ki, int order, double w0, double T_s, mw_param_error *err)
{
    int rc;
    if (ki == MW_FILTER_CASCADE) {
        mw__filter_cascade(f, order, w0, T_s);
        return MW_OK;
    }
    memset(f, 0, sizeof *f);
    f->kind = (mw_filter_kind)ki;
    f->order = order;
    f->w0 = w0;
    f->T = T_s;
    rc = design(f, &families[ki], order, w0, T_s);
    if (rc == MW_OK)
        rc = finish_sections(f, err);
    if (rc == MW_OK && f->order != order)   /* a coefficient that came out 0 */
        rc = mw__param_fail(err, "w0", "the design degenerates at this cut-off", w0);
    return rc;
}

MW_API int mw_filter_init(mw_filter *f, mw_filter_kind kind, int order, double f0_hz,
                          double w0_rad_s, double T_s, mw_param_error *err)
{
    mw_filter g;
    double w0 = 0.0;
    int rc, ki = (int)kind;
    if (ki < 0 || ki >= MW_FILTER_KIND_COUNT)
        return mw__check_range(err, "kind", "", (double)ki, 0, MW_FILTER_KIND_COUNT - 1, 0, 0);
    if (kind == MW_FILTER_SOS)
        return mw__param_fail(err, "kind", "user sections are built with mw_filter_init_sos", (double)ki);
    rc = mw__check_range(err, "order", "", (double)order, families[ki].min_order, MW_FILTER_MAX_ORDER, 0, 0);
    if (rc == MW_OK)
        rc = mw_cutoff_w0(f0_hz, w0_rad_s, T_s, &w0, err);
    if (rc == MW_OK)
        rc = build(&g, ki, order, w0, T_s, err);
    if (rc == MW_EINVAL && err && err->field && !strncmp(err->field, "sos", 3))
        /* a designed row refused (a pole past MW_FILTER_RADIUS_MAX): only a
         * cut-off within ~1e-6 / T of Nyquist does that; name the cut-off */
        rc = mw__param_fail(err, f0_hz != 0.0 ? "f0" : "w0", "too close to Nyquist: the design has a "
                            "pole within 1e-6 of the unit circle; w0 T", w0 * T_s);
    if (rc == MW_OK)
        *f = g;
    return rc;
}

static const char *const coef_scaled[6] = {
    "b0 / a0 overflows: b0", "b1 / a0 overflows: b1", "b2 / a0 overflows: b2",
    "", "a1 / a0 overflows: a1", "a2 / a0 overflows: a2" };

/* The significant digits of x's shortest decimal form that reads back as x
 * (what Python's repr prints): 1..17. */
static int shortest_digits(double x)
{
    char buf[40];
    int d;
    for (d = 1; x != 0.0 && d < 17; d++) {
        snprintf(buf, sizeof buf, "%.*e", d - 1, x);
        if (strtod(buf, NULL) == x)
            return d;
    }
    return x == 0.0 ? 1 : 17;
}

/* The DC gain of the rows as given, and how far rounding each given
 * coefficient to d significant digits (relative error rho = 0.5 10^(1-d))
 * can have moved it: b0 + b1 + b2 by at most rho sum|b| (and so on), so the
 * product of the rows' ratios by at most prod(1 + x_i) / prod(1 - y_i) - 1,
 * x_i, y_i = rho sum|c| / |sum c| of row i's numerator, denominator (filter.h,
 * MW_FILTER_DC_ROUND_MAX). HUGE_VAL where a sum is 0 or the bound exceeds 1;
 * widen: sum_i of those sum|c| / |sum c| (rows_check's, of rounding to double). */
static double rounding_bound(const mw_filter *g, double rho, double *gain, double *widen)
{
    double up = 1.0, down = 1.0;
    int i;
    *gain = 1.0;
    *widen = 0.0;
    for (i = 0; i < g->n_sections; i++) {
        const double *c = g->sos[i];
        double nu = mw__filter_sum3(c[0], c[1], c[2]), de = mw__filter_sum3(1.0, c[4], c[5]);
        double x = rho * (fabs(c[0]) + fabs(c[1]) + fabs(c[2])) / fabs(nu);
        double y = rho * (1.0 + fabs(c[4]) + fabs(c[5])) / fabs(de);
        *gain *= nu / de;
        *widen += (x + y) / rho;
        up *= 1.0 + x;
        down *= 1.0 - y;
    }
    return down > 0.0 && MW_FINITE(up / down) && up / down - 1.0 <= 1.0 ? up / down - 1.0 : HUGE_VAL;
}

MW_API int mw_filter_init_sos(mw_filter *f, const double *sos, int n_sections, double T_s,
                              mw_param_error *err)
{
    mw_filter g;
    double rho, gain, bound, widen, strict;
    int i, j, rc, digits = 1;
    rc = mw__check_range(err, "n_sections", "", (double)n_sections, 1.0, MW_FILTER_MAX_SECTIONS, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", T_s, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    memset(&g, 0, sizeof g);
    g.kind = MW_FILTER_SOS;
    g.T = T_s;
    g.n_sections = n_sections;
    for (i = 0; i < n_sections; i++) {
        const double *r = sos + 6 * i;
        for (j = 0; j < 6; j++)   /* the coefficient named, as given */
            if (!MW_FINITE(r[j]))
                return mw__param_fail(err, row_field[i], mw__filter_coef_finite(j), r[j]);
        if (r[3] == 0.0)
            return mw__param_fail(err, row_field[i], "a0 must be finite and non-zero (each row is divided by it): a0", r[3]);
        for (j = 0; j < 6; j++) {
            g.sos[i][j] = j == 3 ? 1.0 : r[j] / r[3];
            if (!MW_FINITE(g.sos[i][j]))
                return mw__param_fail(err, row_field[i], coef_scaled[j], r[j]);
            if (shortest_digits(r[j]) > digits)
                digits = shortest_digits(r[j]);
        }
    }
    /* coefficients given to fewer digits than a double holds (printed by
     * numpy, copied from a paper): a DC gain off by no more than their
     * rounding explains is normalised on row 0's numerator (filter.h) */
    rho = 0.5 * pow(10.0, 1.0 - (double)digits);
    bound = rounding_bound(&g, rho, &gain, &widen);
    strict = MW_FILTER_DC_TOL + EPS * widen;   /* rows_check's tolerance */
    if (!(fabs(gain - 1.0) <= strict) && bound <= MW_FILTER_DC_ROUND_MAX
        && fabs(gain - 1.0) <= strict + bound)
        for (j = 0; j < 3; j++)
            g.sos[0][j] /= gain;
    rc = finish_sections(&g, err);
    if (rc == MW_OK)
        *f = g;
    return rc;
}

MW_API int mw_filter_check(const mw_filter *f, mw_param_error *err)
{
    mw_filter g;
    int rc, i, ki = (int)f->kind;
    if (ki < 0 || ki >= MW_FILTER_KIND_COUNT)
        return mw__check_range(err, "kind", "", (double)ki, 0, MW_FILTER_KIND_COUNT - 1, 0, 0);
    if (f->kind == MW_FILTER_SOS) {
        rc = mw__check_range(err, "n_sections", "", (double)f->n_sections, 1.0, MW_FILTER_MAX_SECTIONS, 0, 0);
        if (rc == MW_OK)
            rc = mw_filter_init_sos(&g, &f->sos[0][0], f->n_sections, f->T, err);
    } else {
        /* w0 as stored (2 pi f0 may round onto pi/T for f0 just below Nyquist) */
        rc = mw__check_range(err, "order", "", (double)f->order, families[ki].min_order,
                             MW_FILTER_MAX_ORDER, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "T", "s", f->T, MW_T_MIN, MW_T_MAX, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "w0", "rad/s", f->w0, MW_W0T_MIN / f->T * (1.0 - 4.0 * EPS),
                                 MW_PI / f->T * (1.0 + 4.0 * EPS), 0, 0);
        if (rc == MW_OK)
            rc = build(&g, ki, f->order, f->w0, f->T, err);
    }
    if (rc != MW_OK)
        return rc;
    rc = g.order == f->order && g.n_sections == f->n_sections && g.w0 == f->w0 && g.T == f->T
      && g.a == f->a && g.b == f->b && g.radius == f->radius;
    for (i = 0; rc && i < g.n_sections; i++)
        rc = memcmp(g.sos[i], f->sos[i], sizeof g.sos[i]) == 0;
    return rc ? MW_OK : mw__param_fail(err, "sos", "the sections differ from the filter's own design "
                                       "(not built by mw_filter_init*?); order", (double)f->order);
}

/* ---- the filter's response (reset, step, run, impulse: filter_core.c) ---- */

double complex mw__filter_mul_zinv(const mw_filter *f, double complex v, double complex zi)
{
    int i;
    if (f->kind == MW_FILTER_CASCADE) {
        for (i = 0; i < f->order; i++)
            v *= f->b / (1.0 - f->a * zi);
        return v;
    }
    for (i = 0; i < f->n_sections; i++) {
        const double *c = f->sos[i];
        v *= (c[0] + zi * (c[1] + zi * c[2])) / (1.0 + zi * (c[4] + zi * c[5]));
    }
    return v;
}

double complex mw__filter_h_z(const mw_filter *f, double complex z)
{
    double complex h = 1.0;
    int i;
    if (f->kind != MW_FILTER_CASCADE)
        return mw__filter_mul_zinv(f, 1.0, 1.0 / z);
    for (i = 0; i < f->order; i++)
        h *= f->b * z / (z - f->a);
    return h;
}

int mw__filter_row_v(const double *p, double cv[3])
{
    cv[0] = p[0] + p[1] + p[2];
    cv[1] = 2.0 * (p[0] - p[2]);
    cv[2] = p[0] - p[1] + p[2];
    return cv[2] != 0.0 ? 2 : (cv[1] != 0.0 ? 1 : 0);
}

double complex mw__filter_mul_s(const mw_filter *f, double complex v, double complex s)
{
    int i;
    if (f->kind == MW_FILTER_CASCADE) {
        for (i = 0; i < f->order; i++)
            v *= f->w0 / (s + f->w0);
        return v;
    }
    for (i = 0; i < f->n_sections; i++) {
        double nc[3], dc[3];
        double complex x = 0.5 * s * f->T;
        mw__filter_row_v(f->sos[i], nc);
        mw__filter_row_v(f->sos[i] + 3, dc);
        v *= (nc[0] + x * (nc[1] + x * nc[2])) / (dc[0] + x * (dc[1] + x * dc[2]));
    }
    return v;
}

MW_API int mw_filter_response(const mw_filter *f, const double *w, double *re, double *im,
                              size_t len, mw_param_error *err)
{
    size_t i;
    for (i = 0; i < len; i++) {
        double th = w[i] * f->T;
        double complex h;
        if (!MW_FINITE(th))
            return mw__check_range(err, "w", "rad/s", w[i], -HUGE_VAL, HUGE_VAL, 1, 1);
        h = mw__filter_mul_zinv(f, 1.0, cos(th) - I * sin(th));
        re[i] = creal(h);
        im[i] = cimag(h);
    }
    return MW_OK;
}

MW_API void mw_filter_eval_z(const mw_filter *f, double z_re, double z_im, double *h_re,
                             double *h_im)
{
    double complex h = mw__filter_h_z(f, z_re + I * z_im);
    *h_re = creal(h);
    *h_im = cimag(h);
}

/* q[0..deg] *= the row polynomial c[0] + c[1] x + c[2] x^2 of degree d, in place */
static int poly_mul_row(double *q, int deg, const double *c, int d)
{
    int j, m;
    for (j = deg + d; j >= 0; j--) {
        double sum = 0.0;
        for (m = 0; m <= d && m <= j; m++)
            if (j - m <= deg)
                sum += c[m] * q[j - m];
        q[j] = sum;
    }
    return deg + d;
}

MW_API int mw_filter_polynomials(const mw_filter *f, double *num, double *den)
{
    int i, j, dn = 0, dd = 0;
    for (j = 0; j <= MW_FILTER_MAX_ORDER; j++)
        num[j] = den[j] = 0.0;
    num[0] = den[0] = 1.0;
    if (f->kind == MW_FILTER_CASCADE) {   /* b^n / (1 - a z^-1)^n */
        for (i = 0; i < f->order; i++) {
            num[0] *= f->b;
            for (j = i + 1; j >= 1; j--)
                den[j] -= f->a * den[j - 1];
        }
        return f->order;
    }
    for (i = 0; i < f->n_sections; i++) {
        const double *c = f->sos[i];
        dn = poly_mul_row(num, dn, c, mw__filter_row_degree(c, 0));
        dd = poly_mul_row(den, dd, c + 3, mw__filter_row_degree(c, 3));
    }
    return f->order;
}
