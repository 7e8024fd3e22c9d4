/* SPDX-License-Identifier: BSD-3-Clause */
/* test_filter.c: C unit tests of mw_filter (filter.h). Expected values come
 * from formulas written out here (eq. 3's recurrence, the second-order
 * Butterworth biquad in closed form, |H| = 1/sqrt 2 at the pre-warped cut-off,
 * steady states), from the law of eq. 4 with D(z) applied here, and from the
 * other representations of the same filter (polynomials vs. response vs.
 * step), never from the code under test alone. */
#include <complex.h>
#include <stdlib.h>
#include <string.h>
#include "mwidth.h"
#include "filter_eval.h"
#include "check.h"

#define PI 3.14159265358979323846

static unsigned long long rng_state = 88172645463325252ull;
static double urand(void)   /* xorshift64, uniform in [-1, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * 0x1.0p-52 - 1.0;
}

static int init(mw_filter *f, mw_filter_kind k, int N, double f0, double T)
{
    return mw_filter_init(f, k, N, f0, 0.0, T, NULL);
}

/* cascade: y = a y + (1 - a) u per section, a = exp(-w0 T), 1 - a = -expm1(-w0 T)
 * (lowpass.h), bit for bit, as mw_lowpass_step; and the force law with M = 1
 * and F_max out of reach is H^n D x exactly, D applied here as the law does */
static void test_cascade_bit_identity(void)
{
    const double T = 1e-3, f0s[3] = { 0.5, 25.0, 400.0 };
    int n, j;
    for (j = 0; j < 3; j++) {
        for (n = 0; n <= 8; n++) {
            mw_filter f;
            mw_filter_state s;
            mw_lowpass h;
            double a = exp(-2.0 * PI * f0s[j] * T), b = -expm1(-2.0 * PI * f0s[j] * T);
            double y[8] = { 0 };
            int k, i, same_rec = 1, same_lp = 1;
            CHECK_EQ_INT(init(&f, MW_FILTER_CASCADE, n, f0s[j], T), MW_OK);
            CHECK_EQ_INT(mw_lowpass_init(&h, n, 2.0 * PI * f0s[j], T, NULL), MW_OK);
            mw_filter_reset(&f, &s, 0.0);
            for (k = 0; k < 2000; k++) {
                double u = urand(), v = u;
                for (i = 0; i < n; i++) {
                    v = a * y[i] + b * v;
                    y[i] = v;
                }
                same_rec &= mw_filter_step(&f, &s, u) == v;
                same_lp &= mw_lowpass_step(&h, u) == v;
            }
            CHECK(same_rec);
            CHECK(same_lp);
        }
    }
    /* the law against D + mw_filter_step, over one run primed at x[0] */
    for (n = 0; n <= 8; n++) {
        mw_filter f;
        mw_filter_state s;
        mw_law law;
        mw_law_config cfg;
        double xs[3000], Fs[3000], x1, x2;
        int k, same = 1;
        for (k = 0; k < 3000; k++)
            xs[k] = 52.5e-6 * floor((0.02 * sin(2.0 * PI * 2.0 * k * 1e-3) + 1e-3 * urand()) / 52.5e-6);
        mw_law_config_default(&cfg);
        cfg.M = 1.0; cfg.n = n; cfg.f0 = 25.0; cfg.T = 1e-3; cfg.F_max = 1e300;
        CHECK_EQ_INT(mw_law_init(&law, &cfg, NULL), MW_OK);
        CHECK_EQ_INT(mw_law_run(&law, xs, Fs, 3000), MW_OK);
        CHECK_EQ_INT(init(&f, MW_FILTER_CASCADE, n, 25.0, 1e-3), MW_OK);
        mw_filter_reset(&f, &s, 0.0);
        x1 = x2 = xs[0];
        for (k = 0; k < 3000; k++) {
            double acc = ((xs[k] - x1) - (x1 - x2)) * (1.0 / (1e-3 * 1e-3));
            x2 = x1; x1 = xs[k];
            same &= mw_filter_step(&f, &s, acc) == Fs[k];
        }
        CHECK(same);
    }
}

/* second-order Butterworth in closed form (bilinear, pre-warped):
 * K = tan(pi f0 T), b = K^2 (1, 2, 1)/d, a = (1, 2(K^2 - 1)/d, (1 - sqrt2 K + K^2)/d),
 * d = 1 + sqrt2 K + K^2 */
static void test_butter2_closed_form(void)
{
    const double T = 1e-3, f0s[4] = { 0.1, 25.0, 250.0, 480.0 };
    int j, i;
    for (j = 0; j < 4; j++) {
        mw_filter f;
        double K = tan(PI * f0s[j] * T), d = 1.0 + sqrt(2.0) * K + K * K;
        double want[6] = { K * K / d, 2.0 * K * K / d, K * K / d, 1.0, 2.0 * (K * K - 1.0) / d,
                           (1.0 - sqrt(2.0) * K + K * K) / d };
        CHECK_EQ_INT(init(&f, MW_FILTER_BUTTER, 2, f0s[j], T), MW_OK);
        CHECK_EQ_INT(f.n_sections, 1);
        CHECK_EQ_INT(f.order, 2);
        for (i = 0; i < 6; i++)
            CHECK_CLOSE(f.sos[0][i], want[i], 1e-14 * fmax(1.0, fabs(want[i])) + 1e-15 * want[0]);
        CHECK_CLOSE(mw_filter_pole_radius(&f), sqrt(want[5]), 1e-15);
    }
}

/* |H| = 1/sqrt 2 at f0 for every Butterworth order; unit DC gain for all;
 * the response equals num(z^-1)/den(z^-1) and the product of the rows */
static void test_response_and_polynomials(void)
{
    const double T = 1e-3;
    mw_filter_kind kinds[3] = { MW_FILTER_CASCADE, MW_FILTER_BUTTER, MW_FILTER_BESSEL };
    int kk, N;
    for (kk = 0; kk < 3; kk++) {
        for (N = 1; N <= 8; N++) {
            mw_filter f;
            double num[9], den[9], w[3] = { 0.0, 2.0 * PI * 25.0, 2.0 * PI * 310.0 }, re[3], im[3];
            int i, k, deg;
            CHECK_EQ_INT(init(&f, kinds[kk], N, 25.0, T), MW_OK);
            deg = mw_filter_polynomials(&f, num, den);
            CHECK_EQ_INT(deg, N);
            CHECK_CLOSE(den[0], 1.0, 0.0);
            CHECK_EQ_INT(mw_filter_response(&f, w, re, im, 3, NULL), MW_OK);
            CHECK_CLOSE(re[0], 1.0, 1e-13);
            CHECK_CLOSE(im[0], 0.0, 1e-13);
            if (kinds[kk] == MW_FILTER_BUTTER)
                CHECK_CLOSE(hypot(re[1], im[1]), 1.0 / sqrt(2.0), 1e-13);
            for (i = 0; i < 3; i++) {
                double complex zi = cexp(-I * w[i] * T), pn = 0.0, pd = 0.0, hz;
                double hr, hi;
                for (k = deg; k >= 0; k--) {
                    pn = pn * zi + num[k];
                    pd = pd * zi + den[k];
                }
                /* the expanded polynomials are ill-conditioned beyond order 4
                 * (the rows are the accurate form): 3e-8 at order 8 */
                CHECK_CLOSE(creal(pn / pd), re[i], N <= 4 ? 1e-11 : 1e-7);
                CHECK_CLOSE(cimag(pn / pd), im[i], N <= 4 ? 1e-11 : 1e-7);
                mw_filter_eval_z(&f, creal(1.0 / zi), cimag(1.0 / zi), &hr, &hi);
                hz = hr + I * hi;
                CHECK_CLOSE(cabs(hz - (re[i] + I * im[i])), 0.0, 1e-13);
            }
        }
    }
}

/* impulse = step from rest on (1, 0, 0, ...); the impulse response satisfies
 * the difference equation den * h = num; reset primes a steady state */
static void test_impulse_and_reset(void)
{
    mw_filter_kind kinds[3] = { MW_FILTER_CASCADE, MW_FILTER_BUTTER, MW_FILTER_BESSEL };
    int kk, N;
    for (kk = 0; kk < 3; kk++) {
        for (N = 1; N <= 8; N++) {
            mw_filter f;
            mw_filter_state s;
            double h[3000], num[9], den[9], sum = 0.0, y = 0.0;
            int k, i;
            CHECK_EQ_INT(init(&f, kinds[kk], N, 60.0, 1e-3), MW_OK);
            mw_filter_impulse(&f, h, 3000);
            mw_filter_polynomials(&f, num, den);
            for (k = 0; k < 3000; k++) {   /* sum_i den_i h[k-i] = num_k */
                double r = 0.0;
                for (i = 0; i <= N && i <= k; i++)
                    r += den[i] * h[k - i];
                CHECK_CLOSE(r, k <= N ? num[k] : 0.0, 1e-13);
                sum += h[k];
            }
            CHECK_CLOSE(sum, 1.0, 1e-11);   /* DC gain; the tail beyond 3000 samples is below 1e-20 */
            mw_filter_reset(&f, &s, 0.37);
            for (k = 0; k < 50; k++)
                y = mw_filter_step(&f, &s, 0.37);
            CHECK_CLOSE(y, 0.37, 1e-13);
            {   /* run = the step loop, in place */
                mw_filter_state s1, s2;
                double u[64], v[64];
                for (k = 0; k < 64; k++)
                    u[k] = v[k] = urand();
                mw_filter_reset(&f, &s1, 0.0);
                mw_filter_reset(&f, &s2, 0.0);
                mw_filter_run(&f, &s1, v, v, 64);
                for (k = 0; k < 64; k++)
                    CHECK(v[k] == mw_filter_step(&f, &s2, u[k]));
            }
        }
    }
}

static int refused(int rc, const mw_param_error *e, const char *field, const char *why_has)
{
    char buf[256];
    mw_param_error_format(e, buf, sizeof buf);
    if (rc != MW_EINVAL || e->field == NULL || strcmp(e->field, field) != 0
        || (why_has && strstr(buf, why_has) == NULL)) {
        fprintf(stderr, "want %s refused (%s), got rc %d: %s\n", field, why_has ? why_has : "", rc, buf);
        return 0;
    }
    return 1;
}

static void test_refusals(void)
{
    mw_filter f;
    mw_param_error e;
    double good[12], bad[12];
    const double T = 1e-3;
    memset(&e, 0, sizeof e);
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BUTTER, 0, 25.0, 0.0, T, &e), &e, "order", "[1, 8]"));
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BESSEL, 9, 25.0, 0.0, T, &e), &e, "order", "got 9"));
    CHECK(refused(mw_filter_init(&f, MW_FILTER_CASCADE, 9, 25.0, 0.0, T, &e), &e, "order", "[0, 8]"));
    CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_CASCADE, 0, 25.0, 0.0, T, &e), MW_OK);
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BUTTER, 2, 500.0, 0.0, T, &e), &e, "f0", "500)"));
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BUTTER, 2, 0.0, PI / T, T, &e), &e, "w0", NULL));
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BUTTER, 2, 25.0, 0.0, 2.0, &e), &e, "T", NULL));
    CHECK(refused(mw_filter_init(&f, (mw_filter_kind)7, 2, 25.0, 0.0, T, &e), &e, "kind", NULL));
    CHECK(refused(mw_filter_init(&f, MW_FILTER_SOS, 2, 25.0, 0.0, T, &e), &e, "kind", "mw_filter_init_sos"));

    CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_BUTTER, 4, 25.0, 0.0, T, NULL), MW_OK);
    memcpy(good, f.sos, sizeof good);
    CHECK_EQ_INT(mw_filter_init_sos(&f, good, 2, T, &e), MW_OK);
    CHECK_EQ_INT(f.order, 4);
    memcpy(bad, good, sizeof bad);
    bad[10] = -1.0; bad[11] = 1.2;                  /* row 1: |p| = sqrt(1.2) */
    CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos[1]", "unstable"));
    CHECK_CLOSE(e.got, sqrt(1.2), 1e-15);
    memcpy(bad, good, sizeof bad);
    bad[0] = 1.0; bad[1] = -2.0; bad[2] = 1.0;      /* row 0: zeros at z = 1 */
    CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos[0]", "DC gain 0"));
    memcpy(bad, good, sizeof bad);
    bad[0] *= 2.0; bad[1] *= 2.0; bad[2] *= 2.0;    /* DC gain 2 */
    CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos", "DC gain must be 1"));
    CHECK_CLOSE(e.got, 2.0, 1e-12);
    memcpy(bad, good, sizeof bad);
    bad[9] = 0.0;                                   /* a0 = 0 */
    CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos[1]", "finite"));
    CHECK(refused(mw_filter_init_sos(&f, good, 5, T, &e), &e, "n_sections", NULL));
    {   /* DC gain exactly 1, but the numerator cancels at z = 1 to 20 digits */
        double cancel[6] = { 1e20, -1e20, 1.0, 1.0, 0.0, 0.0 };
        CHECK(refused(mw_filter_init_sos(&f, cancel, 1, T, &e), &e, "sos", "ill-conditioned"));
    }
    {   /* unit DC gain, but after rows of 5 and 1e308 the signal overflows */
        double big[18] = { 2.0, 0.0, -3.0, 1.0, 0.0, 0.0,  0.0, -1e308, 0.0, 1.0, 0.8, 0.0,
                           1.8e-308, 0.0, 0.0, 1.0, 0.0, 0.0 };
        double ok[12] = { 6.25e-152, 6.25e-152, 0.0, 1.0, -0.5, 0.0,  1e150, 1e150, 0.0, 1.0, -0.5, 0.0 };
        double rev[12];
        double num[9], den[9];
        CHECK(refused(mw_filter_init_sos(&f, big, 3, T, &e), &e, "sos[1]", "1e100"));
        /* rows of 1e-151 then 1e150 that compensate: the running product stays
         * small, accepted; in the other order the signal is 1e150 after row 0 */
        CHECK_EQ_INT(mw_filter_init_sos(&f, ok, 2, T, &e), MW_OK);
        CHECK_EQ_INT(mw_filter_polynomials(&f, num, den), 2);
        CHECK_CLOSE(num[0], 6.25e-2, 1e-15);
        memcpy(rev, ok + 6, 6 * sizeof ok[0]);
        memcpy(rev + 6, ok, 6 * sizeof ok[0]);
        CHECK(refused(mw_filter_init_sos(&f, rev, 2, T, &e), &e, "sos[0]", "overflow"));
    }
    {   /* a pure gain of 1: order 0 */
        double one[6] = { 1, 0, 0, 1, 0, 0 };
        CHECK(refused(mw_filter_init_sos(&f, one, 1, T, &e), &e, "order", NULL));
    }
    /* check: what init builds passes; a changed coefficient does not */
    CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_BESSEL, 5, 25.0, 0.0, T, NULL), MW_OK);
    CHECK_EQ_INT(mw_filter_check(&f, &e), MW_OK);
    f.sos[1][4] = nextafter(f.sos[1][4], 0.0);
    CHECK(refused(mw_filter_check(&f, &e), &e, "sos", "differ"));
    CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_CASCADE, 3, 0.0, 100.0, T, NULL), MW_OK);
    CHECK_EQ_INT(mw_filter_check(&f, &e), MW_OK);
    f.a = 0.5;
    CHECK(refused(mw_filter_check(&f, &e), &e, "sos", NULL));
    CHECK(strcmp(mw_filter_kind_name(MW_FILTER_BESSEL), "bessel") == 0);
    CHECK(mw_filter_kind_name(4) == NULL);
}

/* the private complex forms keep the cascade's hand copies to the bit:
 * accuracy.c multiplies v by b1/(1 - a z^-1) per section, passivity.c forms
 * h = prod b1 z/(z - a) (both written out here as they are there) */
static void test_private_forms(void)
{
    int n, k;
    for (n = 0; n <= 8; n++) {
        mw_filter f;
        double a = exp(-100.0 * 1e-3), b1 = -expm1(-100.0 * 1e-3);
        int same_acc = 1, same_pass = 1;
        CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_CASCADE, n, 0.0, 100.0, 1e-3, NULL), MW_OK);
        for (k = 1; k < 200; k++) {
            double th = PI * k / 200.0;
            double complex zi = cexp(-I * th), z = cexp(I * th), v = (1.0 - zi) * (1.0 - zi) / 1e-6, h = 1.0;
            double complex v0 = v;
            int i;
            for (i = 0; i < n; i++) {
                v *= b1 / (1.0 - a * zi);
                h *= b1 * z / (z - a);
            }
            same_acc &= mw__filter_mul_zinv(&f, v0, zi) == v;
            same_pass &= mw__filter_h_z(&f, z) == h;
        }
        CHECK(same_acc);
        CHECK(same_pass);
    }
}

static const char *const coef[6] = { "b0", "b1", "b2", "a0", "a1", "a2" };

/* every coefficient of every row is checked, and named: a non-finite one in
 * each of the 6 places of each row (mw_filter_init_sos on the rows as given,
 * mw_filter_validate on a filter's rows) */
static void test_each_coefficient_checked(void)
{
    mw_filter f, g, v;
    mw_param_error e;
    double good[12], bad[12];
    char field[24], why[32];
    const double T = 1e-3, R = MW_FILTER_RADIUS_MAX;
    int i, j, k;
    memset(&e, 0, sizeof e);
    CHECK_EQ_INT(mw_filter_init(&g, MW_FILTER_BUTTER, 4, 25.0, 0.0, T, NULL), MW_OK);
    memcpy(good, g.sos, sizeof good);
    for (i = 0; i < 2; i++)
        for (j = 0; j < 6; j++)
            for (k = 0; k < 3; k++) {
                const double nonfinite[3] = { NAN, HUGE_VAL, -HUGE_VAL };
                snprintf(field, sizeof field, "sos[%d]", i);
                snprintf(why, sizeof why, "%s must be finite", coef[j]);
                memcpy(bad, good, sizeof bad);
                bad[6 * i + j] = nonfinite[k];
                CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, field, why));
                CHECK(e.got != e.got || e.got == nonfinite[k]);
                v = g;                                 /* the core's check of the rows */
                v.sos[i][j] = nonfinite[k];
                CHECK(refused(mw_filter_validate(&v, &e), &e, field, why));
            }
    /* a0 = 0, and a0 != 1 in a filter's (normalised) rows */
    memcpy(bad, good, sizeof bad);
    bad[3] = 0.0;
    CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos[0]", "a0 must be finite and non-zero"));
    v = g;
    v.sos[1][3] = 2.0;
    CHECK(refused(mw_filter_validate(&v, &e), &e, "sos[1]", "a0 must be 1"));
    /* a coefficient that overflows divided by a0, each place */
    for (j = 0; j < 6; j++) {
        if (j == 3)
            continue;
        memcpy(bad, good, sizeof bad);
        bad[3] = 1e-300;
        bad[j] = 1e10;
        snprintf(why, sizeof why, "%s / a0 overflows", coef[j]);
        CHECK(refused(mw_filter_init_sos(&f, bad, 2, T, &e), &e, "sos[0]", why));
    }
    /* the stability triangle on each side (R the radius limit): a2 > R^2,
     * a2 < -R^2, a1 > R + a2/R, a1 < -(R + a2/R), each refused for a row */
    {
        const double rows[4][2] = { { 0.0, R * R * (1.0 + 1e-9) }, { 0.0, -R * R * (1.0 + 1e-9) },
                                    { 1.5 + 1e-6, 0.5 }, { -1.5 - 1e-6, 0.5 } };
        for (k = 0; k < 4; k++) {
            v = g;
            v.sos[1][4] = rows[k][0] * R;   /* the triangle of z^2 + (a1/R) z + a2/R^2 scaled back */
            v.sos[1][5] = rows[k][1];
            if (k >= 2)
                v.sos[1][4] = rows[k][0];
            CHECK(refused(mw_filter_validate(&v, &e), &e, "sos[1]", "outside"));
        }
        /* just inside each side: accepted by the triangle (the DC gain then
         * refuses, named "sos", not the row) */
        v = g;
        v.sos[1][4] = 0.0;
        v.sos[1][5] = -R * R * (1.0 - 1e-9);
        CHECK(refused(mw_filter_validate(&v, &e), &e, "sos", NULL));
    }
}

/* mw_filter_validate's cascade: every one of the 6 coefficients of every row,
 * a, b and the radius must be the cascade's own */
static void test_cascade_fields_checked(void)
{
    mw_filter g, v;
    mw_param_error e;
    char field[24];
    int i, j;
    memset(&e, 0, sizeof e);
    CHECK_EQ_INT(mw_filter_init(&g, MW_FILTER_CASCADE, 4, 0.0, 100.0, 1e-3, NULL), MW_OK);
    CHECK_EQ_INT(mw_filter_validate(&g, &e), MW_OK);
    for (i = 0; i < 2; i++)
        for (j = 0; j < 6; j++) {
            v = g;
            v.sos[i][j] = v.sos[i][j] == 0.0 ? 1e-300 : nextafter(v.sos[i][j], HUGE_VAL);
            snprintf(field, sizeof field, "sos[%d]", i);
            CHECK(refused(mw_filter_validate(&v, &e), &e, field, "differs"));
            CHECK_EQ_INT((int)e.got, j);
        }
    v = g;
    v.radius = nextafter(g.radius, 0.0);
    CHECK(refused(mw_filter_validate(&v, &e), &e, "radius", NULL));
    v = g;
    v.a = nextafter(g.a, 0.0);
    CHECK(refused(mw_filter_validate(&v, &e), &e, "a", NULL));
    v = g;
    v.b = nextafter(g.b, 0.0);
    CHECK(refused(mw_filter_validate(&v, &e), &e, "b", NULL));
    /* the other kinds: radius in [0, R], a = b = 0 */
    CHECK_EQ_INT(mw_filter_init(&g, MW_FILTER_BUTTER, 3, 25.0, 0.0, 1e-3, NULL), MW_OK);
    v = g;
    v.radius = nextafter(MW_FILTER_RADIUS_MAX, 2.0);
    CHECK(refused(mw_filter_validate(&v, &e), &e, "radius", NULL));
    v.radius = -1e-300;
    CHECK(refused(mw_filter_validate(&v, &e), &e, "radius", NULL));
    v = g;
    v.a = 1e-300;
    CHECK(refused(mw_filter_validate(&v, &e), &e, "a", "but for the cascade"));
    v = g;
    v.b = 1e-300;
    CHECK(refused(mw_filter_validate(&v, &e), &e, "b", "but for the cascade"));
}

/* mw_filter_check: a filter equals its design in every field, the pole radius
 * included; one field changed by one ulp is refused, for each kind */
static void test_check_every_field(void)
{
    const mw_filter_kind kinds[4] = { MW_FILTER_CASCADE, MW_FILTER_BUTTER, MW_FILTER_BESSEL, MW_FILTER_SOS };
    mw_param_error e;
    int k, i, j;
    memset(&e, 0, sizeof e);
    for (k = 0; k < 4; k++) {
        mw_filter g, v;
        if (kinds[k] == MW_FILTER_SOS) {
            mw_filter b;
            CHECK_EQ_INT(mw_filter_init(&b, MW_FILTER_BESSEL, 6, 40.0, 0.0, 1e-3, NULL), MW_OK);
            CHECK_EQ_INT(mw_filter_init_sos(&g, &b.sos[0][0], b.n_sections, 1e-3, NULL), MW_OK);
        } else {
            CHECK_EQ_INT(mw_filter_init(&g, kinds[k], 6, 40.0, 0.0, 1e-3, NULL), MW_OK);
        }
        CHECK_EQ_INT(mw_filter_check(&g, &e), MW_OK);
        v = g;
        v.radius = nextafter(g.radius, 0.0);
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v.radius = nextafter(g.radius, 1.0);
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v = g;
        v.order = g.order - 1;
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v = g;
        v.n_sections = g.n_sections - 1;
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v = g;
        v.T = nextafter(g.T, 1.0);   /* user rows do not depend on T: any T of the range */
        CHECK(mw_filter_check(&v, &e) == (kinds[k] == MW_FILTER_SOS ? MW_OK : MW_EINVAL));
        v = g;
        v.w0 = kinds[k] == MW_FILTER_SOS ? 1.0 : nextafter(g.w0, 0.0);
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v = g;
        v.a = nextafter(g.a, 1.0);
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        v = g;
        v.b = nextafter(g.b, 1.0);
        CHECK(mw_filter_check(&v, &e) == MW_EINVAL);
        for (i = 0; i < g.n_sections && kinds[k] != MW_FILTER_SOS; i++)   /* user rows are their own design */
            for (j = 0; j < 6; j++) {
                v = g;
                v.sos[i][j] = v.sos[i][j] == 0.0 ? 1e-300 : nextafter(v.sos[i][j], HUGE_VAL);
                if (!(mw_filter_check(&v, &e) == MW_EINVAL)) {
                    fprintf(stderr, "kind %d: sos[%d][%d] + 1 ulp accepted by mw_filter_check\n", k, i, j);
                    CHECK(0);
                }
            }
    }
}

/* "no filter" (T = 0) must be all zero: a stray value in any field is refused */
static void test_resolve_all_zero(void)
{
    mw_filter out, z;
    mw_param_error e;
    int i, j;
    memset(&e, 0, sizeof e);
    memset(&z, 0, sizeof z);
    CHECK_EQ_INT(mw_filter_resolve(&out, &z, 2, 30.0, 0.0, 1e-3, &e), MW_OK);
    for (i = 0; i < MW_FILTER_MAX_SECTIONS; i++)
        for (j = 0; j < 6; j++) {
            mw_filter v = z;
            v.sos[i][j] = 1.0;
            CHECK(refused(mw_filter_resolve(&out, &v, 2, 30.0, 0.0, 1e-3, &e), &e, "filter.T", NULL));
        }
    for (i = 0; i < 7; i++) {
        mw_filter v = z;
        switch (i) {
        case 0: v.kind = MW_FILTER_BUTTER; break;
        case 1: v.order = 1; break;
        case 2: v.w0 = 1.0; break;
        case 3: v.n_sections = 1; break;
        case 4: v.a = 0.5; break;
        case 5: v.b = 0.5; break;
        default: v.radius = 0.5; break;
        }
        CHECK(refused(mw_filter_resolve(&out, &v, 2, 30.0, 0.0, 1e-3, &e), &e, "filter.T", NULL));
    }
}

/* rows_check's conditioning and scale count every coefficient: each case
 * below sits where leaving one |c| out of a sum flips the verdict */
static void test_every_coefficient_counts(void)
{
    mw_filter f;
    mw_param_error e;
    const double T = 1e-3, eps31 = 0x1.0p-31;
    int p, k;
    memset(&e, 0, sizeof e);
    /* numerator 1, 1, -2 + 2^-31 in some order: b0 + b1 + b2 = 2^-31 exactly,
     * 2^-52 sum|b| / |sum b| = 1.9e-6 > 1e-6 (ill-conditioned); without the
     * large term the sum would be 9.5e-7; row 1 of gain 2^31 makes the DC gain
     * exactly 1 */
    for (p = 0; p < 3; p++) {
        double r[12] = { 1.0, 1.0, 1.0, 1.0, 0.0, 0.0,  0x1.0p30, 0.0, 0.0, 1.0, -0.5, 0.0 };
        r[p] = -2.0 + eps31;
        CHECK(refused(mw_filter_init_sos(&f, r, 2, T, &e), &e, "sos", "ill-conditioned"));
        r[p] = 1.0 - 2.0 * eps31;   /* the same rows without the cancellation: accepted */
        r[(p + 1) % 3] = 0.0;
        r[(p + 2) % 3] = 0.0;
        r[6] = 0.5 / r[p];
        CHECK_EQ_INT(mw_filter_init_sos(&f, r, 2, T, &e), MW_OK);
    }
    /* a double pole at 1 - d, d = 7 2^-18: 1 + a1 + a2 = d^2, (1 + |a1| + |a2|)
     * / d^2 = 5.6e9 -> 2^-52 x = 1.25e-6 > 1e-6, refused; any one of the three
     * terms left out gives at most 4.2e9 (9.4e-7), accepted */
    {
        double d = 7.0 * 0x1.0p-18, rr = 1.0 - d, r[6];
        r[3] = 1.0;
        r[4] = -2.0 * rr;
        r[5] = rr * rr;
        r[0] = (1.0 + r[4]) + r[5];   /* exact: the DC gain is 1 */
        r[1] = r[2] = 0.0;
        CHECK(refused(mw_filter_init_sos(&f, r, 1, T, &e), &e, "sos", "ill-conditioned"));
        CHECK(2.2204460492503131e-16 * (1.0 + 2.0 * rr + rr * rr) / r[0] > 1e-6);
        CHECK(2.2204460492503131e-16 * (1.0 + 2.0 * rr) / r[0] + 2.2204460492503131e-16 < 1e-6);
    }
    /* the running scale counts b0, b1 and b2: the 1e308 of row 1 in each place */
    for (k = 0; k < 3; k++) {
        double big[18] = { 2.0, 0.0, -3.0, 1.0, 0.0, 0.0,  0.0, 0.0, 0.0, 1.0, 0.8, 0.0,
                           1.8e-308, 0.0, 0.0, 1.0, 0.0, 0.0 };
        big[6 + k] = -1e308;
        CHECK(refused(mw_filter_init_sos(&f, big, 3, T, &e), &e, "sos[1]", "1e100"));
    }
    /* rounding: one row whose numerator carries most of the rounding bound.
     * 6 digits, rho = 5e-6: x = rho 1.4/1 = 7e-6 (b0 + b1 + b2), y = rho (1):
     * the bound (1 + x)/(1 - y) - 1 = 1.2e-5 covers a gain 1.000008 (normalised),
     * x or y alone (7e-6, 5e-6) would not */
    {
        const double r[6] = { 0.612346, 0.587662, -0.2, 1.0, 0.0, 0.0 };
        double g = r[0] + r[1] + r[2];
        CHECK(g > 1.0 + 7.5e-6 && g < 1.0 + 8.5e-6);
        CHECK_EQ_INT(mw_filter_init_sos(&f, r, 1, T, &e), MW_OK);
        CHECK_CLOSE(f.sos[0][0] + f.sos[0][1] + f.sos[0][2], 1.0, 1e-15);
        CHECK_CLOSE(f.sos[0][0], r[0] / g, 1e-16);
    }
    /* one b of 0.5 (each place in turn), a2 large, a1 rounded: gain
     * 1 - 2.14e-5 within the bound 2.29e-5; without that |b| (1.93e-5), |a1|
     * (1.64e-5) or |a2| (1.86e-5) it would not be */
    for (p = 0; p < 3; p++) {
        double r[6] = { 0.1, 0.1, 0.1, 1.0, -0.900015, 0.6 }, g;
        r[p] = 0.5;
        g = (r[0] + r[1] + r[2]) / (r[3] + r[4] + r[5]);
        CHECK(fabs(g - 1.0) > 2.1e-5 && fabs(g - 1.0) < 2.2e-5);
        CHECK_EQ_INT(mw_filter_init_sos(&f, r, 1, T, &e), MW_OK);
        CHECK_CLOSE(f.sos[0][p], 0.5 / g, 1e-15);
    }
}

/* the radius is the largest over the rows, wherever that row is; a designed
 * filter's order must be the degree of its rows */
static void test_radius_and_order_of_the_rows(void)
{
    mw_filter f, g;
    mw_param_error e;
    /* row 0: poles 0.9 e^{+-j 0.3} (z^2 - 1.8 cos 0.3 z + 0.81), row 1: a real
     * pole 0.5; unit DC gain on each row */
    const double c = cos(0.3);
    double r[12] = { 0.0, 0.0, 0.0, 1.0, -1.8 * c, 0.81,  0.5, 0.0, 0.0, 1.0, -0.5, 0.0 };
    memset(&e, 0, sizeof e);
    r[0] = 1.0 - 1.8 * c + 0.81;
    CHECK_EQ_INT(mw_filter_init_sos(&f, r, 2, 1e-3, &e), MW_OK);
    CHECK_CLOSE(mw_filter_pole_radius(&f), 0.9, 1e-15);
    memcpy(r + 6, r, 6 * sizeof r[0]);   /* the other order: 0.5 first */
    r[0] = 0.5; r[1] = r[2] = 0.0; r[3] = 1.0; r[4] = -0.5; r[5] = 0.0;
    CHECK_EQ_INT(mw_filter_init_sos(&f, r, 2, 1e-3, &e), MW_OK);
    CHECK_CLOSE(mw_filter_pole_radius(&f), 0.9, 1e-15);
    /* butter 6 called order 5: n_sections ceil(5/2) = 3 still agrees, the
     * rows' degree 6 does not */
    CHECK_EQ_INT(mw_filter_init(&g, MW_FILTER_BUTTER, 6, 25.0, 0.0, 1e-3, NULL), MW_OK);
    g.order = 5;
    CHECK(refused(mw_filter_validate(&g, &e), &e, "order", "degree"));
}

/* a cut-off a hair below Nyquist: the odd order's real pole (1 - K)/(1 + K),
 * K = tan(w0 T / 2) ~ 6e11, lies within 1e-6 of z = -1; the refusal names the
 * cut-off the caller gave, not a row */
static void test_cutoff_at_nyquist_named(void)
{
    mw_filter f;
    mw_param_error e;
    const double T = 1e-3;
    memset(&e, 0, sizeof e);
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BUTTER, 3, 0.5 / T * (1.0 - 1e-12), 0.0, T, &e), &e, "f0",
                  "too close to Nyquist"));
    CHECK_CLOSE(e.got, PI * (1.0 - 1e-12), 1e-13);
    CHECK(refused(mw_filter_init(&f, MW_FILTER_BESSEL, 5, 0.0, PI / T * (1.0 - 1e-12), T, &e), &e, "w0",
                  "too close to Nyquist"));
    /* 1e-4 below Nyquist: designed; the complex pair s = -1/2 +- j sqrt(3)/2
     * maps to |z|^2 = (K^2 - K + 1)/(K^2 + K + 1), |z| = 1 - 1.6e-4, the
     * largest (the real pole (K - 1)/(K + 1) = 1 - 3.1e-4) */
    CHECK_EQ_INT(mw_filter_init(&f, MW_FILTER_BUTTER, 3, 0.5 / T * (1.0 - 1e-4), 0.0, T, &e), MW_OK);
    {
        double K = tan(0.5 * PI * (1.0 - 1e-4));
        CHECK_CLOSE(mw_filter_pole_radius(&f), sqrt((K * K - K + 1.0) / (K * K + K + 1.0)), 1e-9);
    }
}

/* DC gain of a filter's rows, computed here: prod (b0 + b1 + b2) / (1 + a1 + a2) */
static double rows_gain(const double *r, int ns)
{
    double g = 1.0;
    int i;
    for (i = 0; i < ns; i++, r += 6)
        g *= (r[0] + r[1] + r[2]) / (r[3] + r[4] + r[5]);
    return g;
}

/* coefficients rounded to d significant digits (as numpy prints them): the DC
 * gain is off by up to what that rounding explains; accepted and normalised on
 * row 0's numerator; beyond it, or with too few digits, refused */
static void test_rounded_coefficients(void)
{
    mw_filter b, f;
    mw_param_error e;
    double r[24], r2[24], g, gf;
    char buf[40];
    int i, d, n;
    memset(&e, 0, sizeof e);
    for (n = 2; n <= 8; n += 2)
        for (d = 5; d <= 9; d += 2) {
            CHECK_EQ_INT(mw_filter_init(&b, MW_FILTER_BUTTER, n, 25.0, 0.0, 1e-3, NULL), MW_OK);
            for (i = 0; i < 6 * b.n_sections; i++) {
                snprintf(buf, sizeof buf, "%.*e", d - 1, (&b.sos[0][0])[i]);
                r[i] = strtod(buf, NULL);
            }
            g = rows_gain(r, b.n_sections);
            if (d == 5) {     /* 5 digits cannot fix the gain to 1e-3 at this w0 T */
                CHECK(fabs(g - 1.0) > 1e-9);
                CHECK(refused(mw_filter_init_sos(&f, r, b.n_sections, 1e-3, &e), &e, "sos", "DC gain"));
                continue;
            }
            CHECK(fabs(g - 1.0) > 1e-9);   /* the old tolerance refused these */
            CHECK_EQ_INT(mw_filter_init_sos(&f, r, b.n_sections, 1e-3, &e), MW_OK);
            gf = rows_gain(&f.sos[0][0], f.n_sections);
            CHECK_CLOSE(gf, 1.0, 1e-12);
            /* row 0's numerator divided by the given gain, the rest as given */
            for (i = 0; i < 3; i++)
                CHECK_CLOSE(f.sos[0][i], r[i] / g, 1e-15 * fabs(r[i] / g));
            for (i = 3; i < 6 * b.n_sections; i++)
                CHECK((&f.sos[0][0])[i] == r[i]);
            CHECK_EQ_INT(mw_filter_check(&f, &e), MW_OK);
            CHECK_EQ_INT(mw_filter_validate(&f, &e), MW_OK);
            /* a gain error 100x what rounding explains: refused */
            memcpy(r2, r, sizeof r2);
            for (i = 0; i < 3; i++)
                r2[i] *= 1.0 + 100.0 * fabs(g - 1.0) + 1e-6;
            CHECK(refused(mw_filter_init_sos(&f, r2, b.n_sections, 1e-3, &e), &e, "sos", "DC gain"));
        }
    /* full-precision rows are kept bit for bit (no normalisation), and a gain
     * 1e-8 off is refused: 17 digits explain only ~1e-15 */
    CHECK_EQ_INT(mw_filter_init(&b, MW_FILTER_BUTTER, 4, 25.0, 0.0, 1e-3, NULL), MW_OK);
    CHECK_EQ_INT(mw_filter_init_sos(&f, &b.sos[0][0], 2, 1e-3, &e), MW_OK);
    CHECK(memcmp(f.sos, b.sos, 2 * sizeof b.sos[0]) == 0);
    memcpy(r, b.sos, 12 * sizeof r[0]);
    r[0] *= 1.0 + 1e-8;
    CHECK(refused(mw_filter_init_sos(&f, r, 2, 1e-3, &e), &e, "sos", "DC gain"));
    /* short exact numbers: 0.25/(1 - 0.75) = 1 kept; 0.3/(1 - 0.75): gain 1.2,
     * beyond the 0.5e-1 rounding of 1-2 digit numbers (bound 0.9) -> refused */
    {
        const double exact[6] = { 0.25, 0, 0, 1, -0.75, 0 }, off[6] = { 0.3, 0, 0, 1, -0.75, 0 };
        CHECK_EQ_INT(mw_filter_init_sos(&f, exact, 1, 1e-3, &e), MW_OK);
        CHECK(f.sos[0][0] == 0.25);
        CHECK(refused(mw_filter_init_sos(&f, off, 1, 1e-3, &e), &e, "sos", "DC gain"));
    }
}

static mw_filter static_filter;   /* a filter in static storage, as on a heap-less controller */

int main(void)
{
    test_cascade_bit_identity();
    test_butter2_closed_form();
    test_response_and_polynomials();
    test_impulse_and_reset();
    test_refusals();
    test_private_forms();
    test_each_coefficient_checked();
    test_cascade_fields_checked();
    test_check_every_field();
    test_resolve_all_zero();
    test_rounded_coefficients();
    test_cutoff_at_nyquist_named();
    test_every_coefficient_counts();
    test_radius_and_order_of_the_rows();
    CHECK_EQ_INT(mw_filter_init(&static_filter, MW_FILTER_BUTTER, 8, 1.0, 0.0, 1e-3, NULL), MW_OK);
    CHECK(mw_filter_pole_radius(&static_filter) < MW_FILTER_RADIUS_MAX);
    return check_report("test_filter");
}
