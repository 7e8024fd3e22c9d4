/* SPDX-License-Identifier: BSD-3-Clause */
/* test_monitor.c: the streaming instability detector (monitor.h) against
 * numbers derived here: the envelope of a batch pass written out in the test
 * (bit-identical), the growth of a sinusoid whose amplitude grows by a known
 * factor per window, the saturation count that trips in exactly the sample
 * that reaches ceil(fraction w), and the envelope bound. */
#include "check.h"
#include "mwidth.h"

#include <stdlib.h>
#include <string.h>

#define T 1e-3
#define W 500                      /* 0.5 s windows at 1 kHz: h = 62, span 125 */
#define PI 3.14159265358979323846

/* the batch envelope: max |x[i] - mean(x[i-h..i+h])| over i in [lo+h, hi-h) */
static double batch_env(const double *x, size_t lo, size_t hi, size_t h)
{
    double s = 0.0, best = 0.0, x0 = x[lo];
    size_t i, span = 2 * h + 1;
    for (i = lo; i < lo + span; i++)
        s += x[i] - x0;
    for (i = lo + h; ; i++) {
        double d = fabs((x[i] - x0) - s / (double)span);
        best = d > best ? d : best;
        if (i + h + 1 >= hi)
            break;
        s += (x[i + h + 1] - x0) - (x[i - h] - x0);
    }
    return best;
}

static void test_classify_equals_batch(void)
{
    enum { N = 3000 };
    static double x[N], F[N];
    static unsigned char fl[N];
    mw_detector det;
    mw_response r;
    int i, trial;
    srand(7);
    mw_detector_default(&det);
    for (trial = 0; trial < 20; trial++) {
        double drift = (rand() / (double)RAND_MAX - 0.5) * 1e-2;
        for (i = 0; i < N; i++) {
            double t = i * T;
            x[i] = drift * t + 1e-3 * sin(2 * PI * (3 + trial) * t) * exp(-0.3 * t)
                   + 1e-4 * (rand() / (double)RAND_MAX - 0.5);
            F[i] = sin(0.01 * i);
            fl[i] = 0;
        }
        CHECK_EQ_INT(mw_classify(&det, T, x, F, fl, N, 10, 0, &r, NULL), MW_OK);
        /* bit-identical to the batch pass over the first and the last window */
        CHECK(r.env_first == batch_env(x, 10, 10 + W, W / 8));
        CHECK(r.env_last == batch_env(x, N - W, N, W / 8));
    }
}

/* x = A g^(k / W) sin(2 pi 40 t): the 125-sample span holds 5 periods, so the
 * local mean is ~0 and the envelope of window j is A g^(j + 1) within the
 * growth inside one window */
static int first_unstable_window(double g, double growth, double env_max, int *why)
{
    mw_monitor_config mc;
    mw_monitor m;
    double span[256];
    int k, v;
    mw_monitor_config_default(&mc);
    mc.det.growth = growth;
    mc.ref_previous = 1;
    mc.require_reversals = 1;
    mc.env_floor = 1e-4;
    mc.env_max = env_max;
    CHECK_EQ_INT(mw_monitor_work_len(&mc, T), 125);
    CHECK_EQ_INT(mw_monitor_init(&m, &mc, T, span, 256, NULL), MW_OK);
    for (k = 0; k < 40 * W; k++) {
        double x = 1e-4 * pow(g, (double)k / W) * sin(2 * PI * 40 * k * T);
        v = mw_monitor_step(&m, x, 0.0, 0);
        if (v == MW_RESP_UNSTABLE) {
            *why = m.why;
            return (int)m.windows;
        }
        if (v != MW_RESP_NONE)
            CHECK_EQ_INT(v, MW_RESP_LIMIT_CYCLE);   /* 40 Hz: ~40 reversals a window */
    }
    *why = MW_WHY_NONE;
    return -1;
}

static void test_growth_and_envelope(void)
{
    int why;
    /* growth 3 per window against a limit of 2: the second window trips */
    CHECK_EQ_INT(first_unstable_window(3.0, 2.0, 0.0, &why), 2);
    CHECK_EQ_INT(why, MW_WHY_GROWTH);
    /* growth 1.5 per window never trips the growth rule ... */
    CHECK_EQ_INT(first_unstable_window(1.5, 2.0, 0.0, &why), -1);
    /* ... but the envelope bound does: 1e-4 * 1.5^j > 5e-3 first for j = 10
     * (1.5^9 = 38.4, 1.5^10 = 57.7), i.e. in window 10 (the envelope peaks at
     * its end, 1e-4 1.5^j) */
    CHECK_EQ_INT(first_unstable_window(1.5, 2.0, 5e-3, &why), 10);
    CHECK_EQ_INT(why, MW_WHY_ENVELOPE);
}

static void test_saturation_count(void)
{
    mw_monitor_config mc;
    mw_monitor m;
    double span[256];
    int k, v = MW_RESP_NONE, sat_at = -1;
    mw_monitor_config_default(&mc);
    mc.sat_fraction = 0.2;        /* ceil(0.2 * 500) = 100 samples */
    CHECK_EQ_INT(mw_monitor_init(&m, &mc, T, span, 256, NULL), MW_OK);
    /* 99 saturated samples in the first window: no trip */
    for (k = 0; k < W; k++) {
        v = mw_monitor_step(&m, 0.0, 10.0, k < 99);
        CHECK(v != MW_RESP_UNSTABLE);
    }
    /* the second window: the 100th saturated sample trips, in that sample */
    for (k = 0; k < W && sat_at < 0; k++)
        if (mw_monitor_step(&m, 0.0, 10.0, k % 2 == 0) == MW_RESP_UNSTABLE)
            sat_at = k;
    CHECK_EQ_INT(sat_at, 198);    /* samples 0, 2, ..., 198 are the 100 */
    CHECK_EQ_INT(m.why, MW_WHY_SATURATION);
    CHECK_EQ_INT(m.last.saturated, 100);
}

static void test_bad_config(void)
{
    mw_monitor_config mc;
    mw_monitor m;
    mw_param_error e;
    double span[4];
    mw_monitor_config_default(&mc);
    mc.sat_fraction = 1.5;
    CHECK_EQ_INT(mw_monitor_init(&m, &mc, T, span, 4, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "sat_fraction") == 0);
    mw_monitor_config_default(&mc);
    CHECK_EQ_INT(mw_monitor_init(&m, &mc, T, span, 4, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "work_len") == 0);
    mc.env_max = NAN;
    CHECK_EQ_INT(mw_monitor_work_len(&mc, T), 0);
}

int main(void)
{
    test_classify_equals_batch();
    test_growth_and_envelope();
    test_saturation_count();
    test_bad_config();
    return check_report("test_monitor");
}
