/* SPDX-License-Identifier: BSD-3-Clause */
/* test_core.c: C unit tests of the core blocks (eqs. 2, 3, 4, 36, 37).
 * Expected values are derived here from the formulas, never from the code. */
#include <string.h>
#include <stdint.h>
#include "mwidth.h"
#include "check.h"

static mw_law static_law;   /* a law in static storage, as on a heap-less controller */

static double binom(int n, int k)
{
    double r = 1.0;
    int i;
    for (i = 1; i <= k; i++)
        r = r * (double)(n - k + i) / (double)i;
    return r;
}

static void test_errors(void)
{
    int c, d;
    for (c = 0; c > -MW_ERROR_COUNT; c--) {
        CHECK(mw_strerror(c) != NULL && strcmp(mw_strerror(c), "unknown error") != 0);
        CHECK(strncmp(mw_error_name(c), "MW_", 3) == 0 && strcmp(mw_error_name(c), "MW_UNKNOWN") != 0);
        for (d = c - 1; d > -MW_ERROR_COUNT; d--)
            CHECK(strcmp(mw_strerror(c), mw_strerror(d)) != 0);
    }
    CHECK(strcmp(mw_strerror(-MW_ERROR_COUNT), "unknown error") == 0);
    CHECK(strcmp(mw_strerror(5), "unknown error") == 0);
    CHECK(strcmp(mw_error_name(-1000), "MW_UNKNOWN") == 0);
    CHECK(strcmp(mw_error_name(MW_EINVAL), "MW_EINVAL") == 0);
}

static void test_quantize(void)
{
    double xq = 0.0;
    int32_t c = 0;
    CHECK_EQ_INT(mw_quantize(2.5e-6, 1e-6, &xq), MW_OK);
    CHECK_CLOSE(xq, 2e-6, 1e-21);
    CHECK_EQ_INT(mw_quantize(-0.5e-6, 1e-6, &xq), MW_OK);   /* floor, not truncation */
    CHECK_CLOSE(xq, -1e-6, 1e-21);
    CHECK_EQ_INT(mw_quantize_counts(-52.5e-6 * 3.5, 52.5e-6, &c), MW_OK);
    CHECK_EQ_INT(c, -4);
    CHECK_EQ_INT(mw_quantize(1.0, 0.0, &xq), MW_EINVAL);
    CHECK_EQ_INT(mw_quantize(1.0, -1e-6, &xq), MW_EINVAL);
    CHECK_EQ_INT(mw_quantize(NAN, 1e-6, &xq), MW_EINVAL);
    CHECK_EQ_INT(mw_quantize_counts(1e6, 1e-6, &c), MW_ERANGE);  /* 1e12 counts */
    {
        double x[3] = {0.0, 1.5e-3, NAN}, y[3];
        size_t bad = 99;
        CHECK_EQ_INT(mw_quantize_array(x, y, 3, 1e-3, &bad), MW_EINVAL);
        CHECK_EQ_INT(bad, 2);
        CHECK_CLOSE(y[1], 1e-3, 1e-18);
    }
}

static void test_diff(void)
{
    mw_diff2 d;
    double T = 1.0 / 1024.0, acc = 0.0;   /* binary T: the parabola is exact on the grid */
    int k, exact = 1;
    CHECK_EQ_INT(mw_diff2_init(&d, T, NULL), MW_OK);
    for (k = 0; k < 2000; k++) {
        double t = k * T;
        acc = mw_diff2_step(&d, 0.5 * t * t);     /* x = t^2/2: acceleration 1 m/s^2 */
        if (k >= 2 && acc != 1.0)
            exact = 0;
    }
    CHECK(exact);
    /* non-binary T: 1 to rounding */
    CHECK_EQ_INT(mw_diff2_init(&d, 1e-3, NULL), MW_OK);
    for (k = 0; k < 1000; k++) {
        double t = k * 1e-3;
        acc = mw_diff2_step(&d, 1.5 * t * t);
    }
    CHECK_CLOSE(acc, 3.0, 1e-6);
    mw_diff2_reset(&d, 0.25);
    CHECK(mw_diff2_step(&d, 0.25) == 0.0);
    CHECK_EQ_INT(mw_diff2_init(&d, 0.0, NULL), MW_EINVAL);
}

static void test_lowpass(void)
{
    mw_lowpass h;
    double T = 1e-3, w0 = 1.0 / (100 * T), y = 0.0, a = exp(-w0 * T);
    int k, n;
    mw_param_error e;
    CHECK_EQ_INT(mw_lowpass_init(&h, 1, w0, T, NULL), MW_OK);
    for (k = 0; k < 100; k++)
        y = mw_lowpass_step(&h, 1.0);
    CHECK_CLOSE(y, 1.0 - exp(-1.0), 1e-12);            /* 1 - 1/e at t = 1/w0 */
    for (n = 0; n <= MW_LOWPASS_MAX_ORDER; n++) {      /* unit DC gain */
        CHECK_EQ_INT(mw_lowpass_init(&h, n, 2 * 3.141592653589793 * 20, T, NULL), MW_OK);
        for (k = 0; k < 5000; k++)
            y = mw_lowpass_step(&h, 2.0);
        CHECK_CLOSE(y, 2.0, 1e-12);
    }
    /* impulse response of one section: (1-a) a^k */
    CHECK_EQ_INT(mw_lowpass_init(&h, 1, w0, T, NULL), MW_OK);
    for (k = 0; k < 50; k++) {
        y = mw_lowpass_step(&h, k == 0 ? 1.0 : 0.0);
        CHECK_CLOSE(y, (1 - a) * pow(a, k), 1e-15);
    }
    CHECK_EQ_INT(mw_lowpass_init(&h, 9, w0, T, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "n") == 0 && e.hi == 8.0);
    CHECK_EQ_INT(mw_lowpass_init(&h, 2, 3.2 / T, T, &e), MW_EINVAL);   /* above pi/T */
    CHECK(strcmp(e.field, "w0") == 0);
    CHECK_EQ_INT(mw_cutoff_w0(10.0, 60.0, T, &y, &e), MW_EINVAL);      /* both given */
    CHECK_EQ_INT(mw_cutoff_w0(500.0, 0.0, T, &y, &e), MW_EINVAL);      /* at Nyquist */
    CHECK(strcmp(e.field, "f0") == 0 && e.hi == 500.0 && e.hi_open);
    CHECK_EQ_INT(mw_cutoff_w0(25.0, 0.0, T, &y, &e), MW_OK);
    CHECK_CLOSE(y, 2 * 3.141592653589793 * 25.0, 1e-12);
}

static void law_cfg(mw_law_config *c, double M, int n, double f0, double T, double Fmax)
{
    mw_law_config_default(c);
    c->M = M; c->n = n; c->f0 = f0; c->T = T; c->F_max = Fmax;
}

static void test_law_impulse(void)
{
    /* F for a unit position impulse = M g[k], g = D H^n impulse response:
     * h[k] = (1-a)^n C(k+n-1, n-1) a^k, g = (h[k] - 2h[k-1] + h[k-2])/T^2 */
    int n, k;
    for (n = 0; n <= 4; n++) {
        mw_law_config c;
        double T = 1e-3, f0 = 30.0, M = 0.2, a = exp(-2 * 3.141592653589793 * f0 * T);
        double g[64];
        law_cfg(&c, M, n, f0, T, 1e300);
        CHECK_EQ_INT(mw_law_init(&static_law, &c, NULL), MW_OK);
        mw_law_reset(&static_law, 0.0);
        CHECK_EQ_INT(mw_impulse_response(T, 2 * 3.141592653589793 * f0, n, g, 64, NULL), MW_OK);
        for (k = 0; k < 64; k++) {
            double hk[3], want;
            int j;
            for (j = 0; j < 3; j++) {
                int kk = k - j;
                if (kk < 0) hk[j] = 0.0;
                else if (n == 0) hk[j] = (kk == 0);
                else hk[j] = pow(1 - a, n) * binom(kk + n - 1, n - 1) * pow(a, kk);
            }
            want = M * (hk[0] - 2 * hk[1] + hk[2]) / (T * T);
            CHECK_CLOSE(mw_law_step(&static_law, k == 0 ? 1.0 : 0.0), want, 1e-9 * fabs(M) / (T * T));
            CHECK_CLOSE(g[k] * M, want, 1e-9 * fabs(M) / (T * T));
        }
    }
}

static void test_law_safety(void)
{
    mw_law law;
    mw_law_config c;
    double T = 1e-3, x0 = 0.0731, F, a = exp(-2 * 3.141592653589793 * 25.0 * T);
    double xs[500], F1[500], F2[500];
    int k, zero = 1;
    mw_param_error e;

    law_cfg(&c, 0.5, 3, 25.0, T, 1e9);
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    CHECK(mw_law_status(&law) & MW_LAW_UNPRIMED);
    for (k = 0; k < 100; k++)                /* unprimed: first sample primes -> 0 N */
        if (mw_law_step(&law, x0) != 0.0) zero = 0;
    CHECK(zero);
    mw_law_reset(&law, x0);                  /* reset at x0: zero force at rest */
    zero = 1;
    for (k = 0; k < 100; k++)
        if (mw_law_step(&law, x0) != 0.0) zero = 0;
    CHECK(zero);
    /* the hazard a reset prevents: history at 0, device at x0 */
    mw_law_reset(&law, 0.0);
    F = mw_law_step(&law, x0);
    CHECK_CLOSE(F, 0.5 * pow(1 - a, 3) * x0 / (T * T), 1e-9 * fabs(F));

    /* NaN -> 0 N, latched until reset */
    mw_law_reset(&law, 0.0);
    CHECK(mw_law_step(&law, NAN) == 0.0);
    CHECK(mw_law_status(&law) & MW_LAW_FAULT);
    CHECK(mw_law_step(&law, 1e-3) == 0.0);
    CHECK(mw_law_step(&law, INFINITY) == 0.0);
    CHECK(mw_law_status(&law) & MW_LAW_FAULT);
    mw_law_reset(&law, 1e-3);
    CHECK(!(mw_law_status(&law) & MW_LAW_FAULT));
    CHECK(mw_law_step(&law, 1e-3) == 0.0);
    /* overflow inside (finite huge input) also faults */
    mw_law_reset(&law, 0.0);
    CHECK(mw_law_step(&law, 1e305) == 0.0 && (mw_law_status(&law) & MW_LAW_FAULT));

    /* saturation */
    law_cfg(&c, 1.0, 0, 25.0, T, 2.0);
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    mw_law_reset(&law, 0.0);
    CHECK(mw_law_step(&law, 1e-3) == 2.0);   /* 1 kg * 1e-3 m / 1e-6 s^2 = 1000 N -> 2 N */
    CHECK(mw_law_status(&law) & MW_LAW_SATURATED);
    CHECK(mw_law_step(&law, 1e-3) == -2.0);  /* (1e-3 - 2e-3)/T^2 = -1000 N */
    CHECK(mw_law_step(&law, 1e-3) == 0.0);   /* constant: 0, not saturated */
    CHECK(!(mw_law_status(&law) & MW_LAW_SATURATED));
    CHECK_EQ_INT(mw_law_saturations(&law), 2);

    /* run is bit-identical to the step loop, including a fault in the batch */
    law_cfg(&c, -0.07, 4, 12.0, T, 0.5);
    for (k = 0; k < 500; k++)
        xs[k] = 52.5e-6 * floor(0.01 * sin(0.02 * k) * k / 52.5e-6);
    xs[400] = NAN;
    mw_law_init(&law, &c, NULL);
    mw_law_reset(&law, xs[0]);
    for (k = 0; k < 500; k++)
        F1[k] = mw_law_step(&law, xs[k]);
    mw_law_init(&law, &c, NULL);
    mw_law_reset(&law, xs[0]);
    CHECK_EQ_INT(mw_law_run(&law, xs, F2, 500), MW_EFAULT);
    CHECK(memcmp(F1, F2, sizeof F1) == 0);
    CHECK(F2[399] != 0.0 || F2[398] != 0.0);
    CHECK(F2[400] == 0.0 && F2[499] == 0.0);

    /* every invalid field -> MW_EINVAL naming it */
    {
        struct { const char *field; mw_law_config c; } bad[12];
        int i, nb = 0;
        for (i = 0; i < 12; i++) law_cfg(&bad[i].c, 0.1, 2, 25.0, 1e-3, 10.0);
        bad[nb].field = "M";     bad[nb++].c.M = NAN;
        bad[nb].field = "M";     bad[nb++].c.M = 1e4;
        bad[nb].field = "T";     bad[nb++].c.T = 0.0;
        bad[nb].field = "T";     bad[nb++].c.T = -1e-3;
        bad[nb].field = "n";     bad[nb++].c.n = -1;
        bad[nb].field = "n";     bad[nb++].c.n = 9;
        bad[nb].field = "f0";    bad[nb++].c.f0 = -5.0;
        bad[nb].field = "f0";    bad[nb++].c.f0 = 500.0;
        bad[nb].field = "F_max"; bad[nb++].c.F_max = 0.0;
        bad[nb].field = "F_max"; bad[nb++].c.F_max = INFINITY;
        bad[nb].field = "w0";    bad[nb].c.f0 = 0.0; bad[nb++].c.w0 = 4000.0;
        bad[nb].field = "f0";    bad[nb++].c.w0 = 100.0;          /* both given */
        for (i = 0; i < nb; i++) {
            char msg[160];
            memset(&e, 0, sizeof e);
            CHECK_EQ_INT(mw_law_init(&law, &bad[i].c, &e), MW_EINVAL);
            CHECK(e.field != NULL && strcmp(e.field, bad[i].field) == 0);
            CHECK(mw_param_error_format(&e, msg, sizeof msg) > 0 && strstr(msg, bad[i].field) == msg);
        }
        law_cfg(&c, 0.1, 2, 0.0, 1e-3, 10.0);
        CHECK_EQ_INT(mw_law_config_check(&c, &e), MW_EINVAL);     /* neither f0 nor w0 */
        CHECK_EQ_INT(mw_law_set_M(&law, NAN, &e), MW_EINVAL);
    }
}

static void test_norm(void)
{
    static const double Ts[4] = {1e-4, 5e-4, 1e-3, 2e-3};
    static const double f0s[6] = {1.0, 3.3, 10.0, 25.0, 77.0, 200.0};
    int i, j, n;
    double l1, s, tail, prev;
    size_t terms;
    for (i = 0; i < 4; i++) for (j = 0; j < 6; j++) for (n = 0; n <= 4; n++) {
        double w0 = 2 * 3.141592653589793 * f0s[j], T = Ts[i];
        if (f0s[j] >= 0.5 / T) continue;
        CHECK_EQ_INT(mw_norm_l1(T, w0, n, &l1, NULL), MW_OK);
        CHECK_EQ_INT(mw_norm_l1_sum(T, w0, n, 1e-13, 10000000, &s, &tail, &terms, NULL), MW_OK);
        CHECK_CLOSE(s / l1, 1.0, 1e-9);
        CHECK(tail <= 1e-13 * s);
    }
    /* n = 0: 4/T^2; n = 1: 2(1-a)(2-a)/T^2 */
    CHECK_EQ_INT(mw_norm_l1(1e-3, 100.0, 0, &l1, NULL), MW_OK);
    CHECK_CLOSE(l1, 4e6, 1e-6);
    {
        double a = exp(-100.0 * 1e-3);
        CHECK_EQ_INT(mw_norm_l1(1e-3, 100.0, 1, &l1, NULL), MW_OK);
        CHECK_CLOSE(l1, 2 * (1 - a) * (2 - a) / 1e-6, 1e-6);
    }
    /* eq. 37 and the Fig. 11 trends: the bound grows as f0 falls and as n grows */
    for (n = 1; n <= 3; n++) {
        prev = HUGE_VAL;
        for (j = 0; j < 6; j++) {
            double M;
            CHECK_EQ_INT(mw_noise_free_mass(0.11, 52.5e-6, 1e-3, 2 * 3.141592653589793 * f0s[j], n, &M, NULL), MW_OK);
            CHECK(M < prev);
            prev = M;
        }
    }
    {
        double M1, M2, M3;
        mw_noise_free_mass(0.11, 52.5e-6, 1e-3, 2 * 3.141592653589793 * 30, 1, &M1, NULL);
        mw_noise_free_mass(0.11, 52.5e-6, 1e-3, 2 * 3.141592653589793 * 30, 2, &M2, NULL);
        mw_noise_free_mass(0.22, 52.5e-6, 1e-3, 2 * 3.141592653589793 * 30, 2, &M3, NULL);
        CHECK(M2 > M1);
        CHECK_CLOSE(M3 / M2, 2.0, 1e-12);      /* linear in c */
        mw_norm_l1(1e-3, 2 * 3.141592653589793 * 30, 2, &l1, NULL);
        CHECK_CLOSE(M2, 2 * 0.11 / (52.5e-6 * l1), 1e-15);
    }
    CHECK_EQ_INT(mw_noise_free_mass(-0.1, 1e-6, 1e-3, 100.0, 2, &l1, NULL), MW_EINVAL);
    CHECK_EQ_INT(mw_noise_free_mass(0.1, 0.0, 1e-3, 100.0, 2, &l1, NULL), MW_EINVAL);
    CHECK_EQ_INT(mw_norm_l1(1e-3, 100.0, 9, &l1, NULL), MW_EINVAL);
    CHECK_EQ_INT(mw_norm_l1_sum(1e-4, 6.0, 3, 1e-13, 100, &s, &tail, &terms, NULL), MW_ENOCONV);
}

int main(void)
{
    test_errors();
    test_quantize();
    test_diff();
    test_lowpass();
    test_law_impulse();
    test_law_safety();
    test_norm();
    return check_report("test_core");
}
