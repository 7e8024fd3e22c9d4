/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_norm.c: libFuzzer target for the l1 norm ||D H^n||_1 [1/s^2] (closed
 * form and truncated sum), the impulse response of D H^n, the cut-off check
 * and the noise-free mass bound of eqs. (36)-(37). Every call must return an
 * error code that agrees with the ranges of norm.h / lowpass.h, or finite
 * results inside bounds derived independently here:
 *   4/T^2 ((1-a)/(1+a))^n <= ||D H^n||_1 <= 4/T^2
 * (the l1 norm is at least the gain at z = -1, and at most ||D||_1 ||H^n||_1
 * with ||H^n||_1 = 1 since H's impulse response is positive with unit sum);
 * the truncated sum brackets the closed form within its own tail bound; any
 * prefix of sum |g[k]| stays below the closed form; M_max delta l1 = 2 c.
 * (The cross-checks between l1 values are strict while the norm is a normal
 * double with room to spare; deep in the subnormal range results have few bits.)
 *
 * Input (fuzz.h decoding): T = fz_double(1e-7, 2, log) [s]; n as in fuzz_law.c;
 * w0 = fz_double(1e-9, 1.2, log) pi/T [rad/s]; f0 = fz_double(-1, 1) /(2T) [Hz]
 * (cut-off check only); rel_tol = fz_double(1e-17, 1.5, log); max_terms =
 * u16 * (1 + u8 % 4); c = fz_double(0, 10) [N]; delta = fz_double(1e-9, 1e-3,
 * log) [m]; impulse response length = u8.
 *
 * Fixed findings (inputs in tests/fuzz/regressions/norm/): mw_norm_l1 scanned
 * ~(n-1)/(w0 T) samples, forever once (1-a)^n underflowed; the cut-off now has
 * the floor w0 T >= 1e-4. mw_noise_free_mass returned NaN for an underflowing
 * delta * l1 or inf/inf; c and delta now have the physical ranges of
 * mw_device_check and a non-finite result is MW_ERANGE. */
#include "mwidth.h"
#include "fuzz.h"

#define PI 3.14159265358979323846

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz in = { data, size };
    mw_param_error e;
    double T, w0, f0, rel_tol, c, delta, l1 = 0.0, l1s = 0.0, tail = 0.0, w0o = 0.0, M_max = 0.0;
    double *g;
    size_t max_terms, terms = 0, len, k;
    int n, rc, valid, have_l1 = 0, strict = 0;
    uint8_t b;

    T = fz_double(&in, 1e-7, 2.0, 1);
    b = fz_u8(&in);
    n = (b < 128) ? b % 10 : (int)(int8_t)fz_u8(&in);
    w0 = fz_double(&in, 1e-9, 1.2, 1) * PI / T;
    f0 = fz_double(&in, -1.0, 1.0, 0) * 0.5 / T;
    rel_tol = fz_double(&in, 1e-17, 1.5, 1);
    max_terms = (size_t)fz_u16(&in) * (1 + fz_u8(&in) % 4);
    c = fz_double(&in, 0.0, 10.0, 0);
    delta = fz_double(&in, 1e-9, 1e-3, 1);
    len = fz_u8(&in);

    valid = n >= 0 && n <= 8 && isfinite(T) && T >= 1e-6 && T <= 1.0
            && (n == 0 || (w0 >= 1e-4 / T && w0 < PI / T));

    /* cut-off given as f0 [Hz] alone, and as w0 [rad/s] alone */
    memset(&e, 0, sizeof e);
    rc = mw_cutoff_w0(f0, 0.0, T, &w0o, &e);
    FZ_REQUIRE(rc == ((isfinite(T) && T >= 1e-6 && T <= 1.0 && f0 >= 1e-4 / (2.0 * PI * T) && f0 < 0.5 / T)
                      ? MW_OK : MW_EINVAL),
               "mw_cutoff_w0(f0 = %g, T = %g) = %d", f0, T, rc);
    if (rc == MW_OK)
        FZ_REQUIRE(w0o > 0.0 && w0o < PI / T * (1 + 1e-15), "w0 = %g for f0 = %g", w0o, f0);
    else
        FZ_REQUIRE(e.field != NULL && (strcmp(e.field, "f0") == 0 || strcmp(e.field, "T") == 0), "field");

    {
        memset(&e, 0, sizeof e);
        rc = mw_norm_l1(T, w0, n, &l1, &e);
        FZ_REQUIRE(rc == (valid ? MW_OK : MW_EINVAL), "mw_norm_l1(T=%g, w0=%g, n=%d) = %d", T, w0, n, rc);
        FZ_REQUIRE(rc == MW_OK || e.field != NULL, "no field named");
        if (rc == MW_OK) {
            /* bounds in logarithms; strict only while everything is a normal
             * double (deep in the subnormal range the result has few bits) */
            double b1 = -expm1(-w0 * T);
            double log_hi = log(4.0) - 2.0 * log(T);
            double log_lo = n == 0 ? log_hi : log_hi + n * (log(b1) - log(2.0 - b1));
            FZ_REQUIRE(isfinite(l1) && l1 >= 0.0 && l1 <= 4.0 / (T * T) * (1 + 1e-12),
                       "||D H^%d||_1 = %.17g, T = %g, w0 = %g", n, l1, T, w0);
            strict = n == 0 || log_lo > log(DBL_MIN) + 50.0;
            if (strict)
                FZ_REQUIRE(l1 > 0.0 && log(l1) >= log_lo - 1e-9 * (1.0 + fabs(log_lo)),
                           "||D H^%d||_1 = %.17g below the gain at z = -1, %.17g (T = %g, w0 = %g)",
                           n, l1, exp(log_lo), T, w0);
            have_l1 = 1;
        }
    }

    memset(&e, 0, sizeof e);
    rc = mw_norm_l1_sum(T, w0, n, rel_tol, max_terms, &l1s, &tail, &terms, &e);
    if (!valid || !(rel_tol >= 1e-16 && rel_tol < 1.0)) {
        FZ_REQUIRE(rc == MW_EINVAL && e.field != NULL, "mw_norm_l1_sum invalid input gave %d", rc);
    } else {
        FZ_REQUIRE(rc == MW_OK || rc == MW_ENOCONV, "mw_norm_l1_sum = %d", rc);
        FZ_REQUIRE(isfinite(l1s) && l1s >= 0.0 && tail >= 0.0 && terms <= max_terms,
                   "sum %g tail %g terms %zu of %zu", l1s, tail, terms, max_terms);
        if (have_l1 && strict) {
            FZ_REQUIRE(l1s <= l1 * (1 + 1e-7), "partial sum %.17g above closed form %.17g (n=%d, w0 T=%g)",
                       l1s, l1, n, w0 * T);
            if (rc == MW_OK)
                FZ_REQUIRE(l1 <= (l1s + tail) * (1 + 1e-7), "closed form %.17g above sum %.17g + tail %.17g "
                           "(n=%d, w0 T=%g)", l1, l1s, tail, n, w0 * T);
        }
    }

    g = malloc(len ? len * sizeof *g : 1);
    rc = mw_impulse_response(T, w0, n, g, len, NULL);
    FZ_REQUIRE(rc == (valid ? MW_OK : MW_EINVAL), "mw_impulse_response = %d", rc);
    if (rc == MW_OK) {
        double s = 0.0;
        for (k = 0; k < len; k++) {
            FZ_REQUIRE(isfinite(g[k]), "g[%zu] = %g", k, g[k]);
            s += fabs(g[k]);
        }
        if (len > 0)
            FZ_REQUIRE(g[0] > 0.0 || (n > 0 && g[0] == 0.0 && pow(-expm1(-w0 * T), n) < DBL_MIN),
                       "g[0] = %g", g[0]);
        if (have_l1 && strict)
            FZ_REQUIRE(s <= l1 * (1 + 1e-9), "sum of %zu |g| = %.17g above the l1 norm %.17g", len, s, l1);
    }
    free(g);

    if (have_l1) {
        memset(&e, 0, sizeof e);
        rc = mw_noise_free_mass(c, delta, T, w0, n, &M_max, &e);
        FZ_REQUIRE(rc == ((c >= 0.0 && c <= 1e4 && delta >= 1e-12 && delta <= 1.0) ? MW_OK : MW_EINVAL)
                   || rc == MW_ERANGE, "mw_noise_free_mass(c=%g, delta=%g) = %d", c, delta, rc);
        if (rc == MW_ERANGE)
            FZ_REQUIRE(log(2.0 * c) - log(delta) - log(l1) > log(DBL_MAX) - 1e-9,
                       "MW_ERANGE but 2c/(delta l1) is representable");
        if (rc == MW_OK) {
            /* eq. (37) in logarithms, away from any underflow of the product */
            double want = log(2.0 * c) - log(delta) - log(l1);
            FZ_REQUIRE(!isnan(M_max) && M_max >= 0.0, "M_max = %g for c = %g N, delta = %g m, T = %g s, "
                       "w0 = %g rad/s, n = %d", M_max, c, delta, T, w0, n);
            if (c == 0.0)
                FZ_REQUIRE(M_max == 0.0, "M_max = %g for c = 0", M_max);
            else if (isinf(M_max))
                FZ_REQUIRE(want > log(DBL_MAX) - 1e-9, "M_max = inf but log(2c/(delta l1)) = %g", want);
            else if (M_max < DBL_MIN)      /* underflow: only if the true value is that small */
                FZ_REQUIRE(want < log(DBL_MIN) + 1e-9, "M_max = %g but log(2c/(delta l1)) = %g", M_max, want);
            else
                FZ_REQUIRE(fabs(log(M_max) - want) <= 1e-12 * (1.0 + fabs(want)),
                           "log M_max = %.17g, log(2c/(delta l1)) = %.17g", log(M_max), want);
        }
    }
    return 0;
}
