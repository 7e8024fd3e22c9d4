/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_quantize.c: libFuzzer target for the encoder quantizer x_q =
 * delta floor(x/delta) [m] (Fig. 1(b), Sec. V): MW_EINVAL exactly for a
 * non-finite x or a delta that is not finite and > 0, MW_ERANGE exactly when
 * floor(x/delta) does not fit int32; otherwise x_q = counts * delta with the
 * counts of mw_quantize_counts, x_q <= x < x_q + delta (to rounding of x/delta),
 * and the batch form equal element by element, stopping at the first bad
 * element without writing past it.
 *
 * Input (fuzz.h decoding): delta = fz_double(1e-9, 1e-2, log) [m]; then
 * positions x = fz_double(-1, 1) * fz_double(1e-9, 1e6, log) [m] until the input
 * ends (at most 256).
 *
 * Fixed finding (tests/fuzz/regressions/quantize/): when |floor(x/delta)| delta
 * exceeds DBL_MAX mw_quantize returned x_q = -inf; it is now MW_ERANGE. */
#include <stdint.h>
#include "mwidth.h"
#include "fuzz.h"

#define MAXN 256

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz in = { data, size };
    double delta, x[MAXN], y[MAXN], sentinel;
    size_t n = 0, i, bad = (size_t)-1, first_bad = (size_t)-1;
    int rc, first_rc = MW_OK;

    memset(&sentinel, 0x5a, sizeof sentinel);
    delta = fz_double(&in, 1e-9, 1e-2, 1);
    while (in.n > 0 && n < MAXN) {
        double s = fz_double(&in, -1.0, 1.0, 0);
        x[n] = s * fz_double(&in, 1e-9, 1e6, 1);
        n++;
    }
    for (i = 0; i < n; i++) {
        double xq = sentinel, q;
        int32_t c = 0;
        int want;
        rc = mw_quantize(x[i], delta, &xq);
        q = floor(x[i] / delta);
        if (!(isfinite(delta) && delta > 0.0) || !isfinite(x[i]))
            want = MW_EINVAL;
        else if (!(q >= -2147483648.0 && q <= 2147483647.0) || !isfinite(q * delta))
            want = MW_ERANGE;
        else
            want = MW_OK;
        FZ_REQUIRE(rc == want, "mw_quantize(%.17g, %.17g) = %d, want %d", x[i], delta, rc, want);
        /* the counts themselves can fit where counts * delta overflows */
        FZ_REQUIRE(mw_quantize_counts(x[i], delta, &c)
                   == ((rc == MW_ERANGE && q >= -2147483648.0 && q <= 2147483647.0) ? MW_OK : rc),
                   "counts rc differs");
        if (rc == MW_OK) {
            double slack = 4.0 * DBL_EPSILON * fabs(x[i]) + 4.0 * DBL_EPSILON * delta;
            FZ_REQUIRE((double)c == q && xq == (double)c * delta, "x_q = %.17g, counts %ld", xq, (long)c);
            FZ_REQUIRE(isfinite(xq) && xq <= x[i] + slack && x[i] - xq < delta + slack,
                       "x = %.17g m, delta = %.17g m, x_q = %.17g m", x[i], delta, xq);
        } else {
            FZ_REQUIRE(memcmp(&xq, &sentinel, sizeof xq) == 0, "output written on error %d", rc);
            if (first_rc == MW_OK) {
                first_rc = rc;
                first_bad = i;
            }
        }
        y[i] = sentinel;
    }
    {
        double *xs = malloc(n ? n * sizeof *xs : 1), *ys = malloc(n ? n * sizeof *ys : 1);
        memcpy(xs, x, n * sizeof *xs);
        memcpy(ys, y, n * sizeof *ys);
        rc = mw_quantize_array(xs, ys, n, delta, &bad);     /* ASan: exact-size buffers */
        FZ_REQUIRE(rc == first_rc, "mw_quantize_array = %d, first element error %d", rc, first_rc);
        if (rc != MW_OK)
            FZ_REQUIRE(bad == first_bad, "bad_index %zu, want %zu", bad, first_bad);
        for (i = 0; i < n; i++) {
            double want;
            if (rc != MW_OK && i >= first_bad) {
                FZ_REQUIRE(memcmp(&ys[i], &sentinel, sizeof ys[i]) == 0, "y[%zu] written past the bad one", i);
                continue;
            }
            mw_quantize(x[i], delta, &want);
            FZ_REQUIRE(memcmp(&ys[i], &want, sizeof want) == 0, "y[%zu] = %.17g, want %.17g", i, ys[i], want);
        }
        free(xs);
        free(ys);
    }
    return 0;
}
