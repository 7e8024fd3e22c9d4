/* SPDX-License-Identifier: BSD-3-Clause */
/* test_monitor.c: the streaming instability detector (monitor.h) against
 * numbers derived here: the envelope of a batch pass written out in the test
 * (bit-identical), the growth of a sinusoid whose amplitude grows by a known
 * factor per window, the saturation count that trips in exactly the sample
 * that reaches ceil(fraction w), and the envelope bound; and the live
 * detector mw_watch on synthetic records whose answer follows from their
 * construction: an exponential of known rate is caught within a stated
 * time, the same signal at constant amplitude never is, a passive force on a
 * growing motion never is, a push from rest (t^2) is not a divergence, the
 * noise bound of a pure spring is delta |K|. */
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

/* ---- the live detector (mw_watch) ---------------------------------------- */

#define WD 1e-5                    /* encoder count [m] */

#undef T                           /* the field's name, for this function */
static void watch_cfg(mw_watch_config *c)
{
    c->T = 1e-3;
    c->delta = WD;
    c->c = 0.0;
    c->b = 0.1;
    c->F_max = 100.0;
    c->K = 0.0;
    c->F_noise = 0.05;
    c->f_human = 15.0;
    c->rumble_factor = 2.0;
    c->rumble_cycles = 4;
    c->energy_cycles = 2;
    c->hyst_counts = 2.0;
    c->div_window_s = 0.02;
    c->div_windows = 3;
    c->div_growth = 1.1;
    c->sat_window_s = 0.1;
    c->sat_fraction = 0.2;
    c->sat_windows = 3;
    c->sigma_min = 0.0;
    c->m = 0.0;
    c->sat_alt_s = 0.01;
}
#define T 1e-3

static double quant(double x)
{
    return WD * floor(x / WD);
}

/* x = A e^{s t} sin(w t) quantized; F = -beta v (beta > 0: the actuator's
 * -F = beta v pushes along the motion, generating beta v^2 > b v^2) or
 * +beta v (a damper, passive). Returns the sample that tripped, or -1. */
static long run_osc(double A, double s, double f, double beta, int n, mw_unstable_why *why)
{
    mw_watch_config c;
    mw_watch w;
    double xp = 0.0;
    int k;
    watch_cfg(&c);
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    *why = MW_WHY_NONE;
    for (k = 0; k < n; k++) {
        double t = k * T, x = quant(A * exp(s * t) * sin(2 * PI * f * t));
        double F = k ? beta * (x - xp) / T : 0.0;
        xp = x;
        *why = mw_watch_step(&w, x, F, 0);
        if (*why != MW_WHY_NONE)
            return k;
    }
    return -1;
}

static void test_watch_energy(void)
{
    mw_unstable_why why;
    long k;
    /* 3 Hz (slower than f_human: no rumble), 1 mm growing at 2 /s with a
     * generating force: the energy rule needs a first half-cycle and then two
     * growing, generating ones: caught before the 4th reversal, 4 half-periods
     * of 1/6 s plus the hysteresis lag */
    k = run_osc(1e-3, 2.0, 3.0, -1.0, 4000, &why);
    CHECK(k > 0 && k <= 4 * 167 + 20);
    CHECK_EQ_INT(why, MW_WHY_ENERGY);
    /* the same at constant amplitude: energy is generated but nothing grows */
    k = run_osc(1e-3, 0.0, 3.0, -1.0, 4000, &why);
    CHECK_EQ_INT(k, -1);
    /* growing, but the force is a damper: the renderer absorbs */
    k = run_osc(1e-3, 2.0, 3.0, 1.0, 2000, &why);
    CHECK_EQ_INT(k, -1);
}

/* an indirect coupling (Mp, Kc, Bc) on a device moved as x = A e^{s t}
 * sin(2 pi f t), quantized; the watch sees the law's force, with the law's
 * stored energy (stored = 1) or without (mw_watch_step, K = 0). The work the
 * device did on the renderer is returned in *work, its last storage in *store. */
static long run_coupling(double Bc, double s, double f, int stored, int n, mw_unstable_why *why,
                         double *work, double *store)
{
    mw_watch_config c;
    mw_watch w;
    mw_law_config lc;
    mw_law law;
    double xp = 0.0;
    int k;
    watch_cfg(&c);
    c.F_noise = 1e-3;
    mw_law_config_default(&lc);
    lc.renderer = MW_RENDERER_INDIRECT;
    lc.Mp = 0.5;
    lc.Kc = 200.0;                 /* the proxy's own frequency sqrt(Kc/Mp) / 2 pi = 3.18 Hz */
    lc.Bc = Bc;
    lc.F_max = 1000.0;
    CHECK_EQ_INT(mw_law_init(&law, &lc, NULL), MW_OK);
    mw_law_reset(&law, 0.0);
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    *why = MW_WHY_NONE;
    *work = 0.0;
    for (k = 0; k < n; k++) {
        double t = k * T, x = quant(1e-3 * exp(s * t) * sin(2 * PI * f * t));
        double F = mw_law_step(&law, x);
        *work += F * (x - xp);        /* the device's work on the renderer (it feels -F) */
        xp = x;
        *store = mw_law_stored_energy(&law);
        *why = stored ? mw_watch_step_stored(&w, x, F, 0, *store) : mw_watch_step(&w, x, F, 0);
        if (*why != MW_WHY_NONE)
            return k;
    }
    return -1;
}

static void test_watch_stored(void)
{
    mw_unstable_why why;
    double Wd, Sd, Wmax = 0.0;
    long k;
    int n;
    /* a passive coupling (Bc > 0) moved above the proxy's frequency at a
     * growing amplitude: at x's extremes the proxy still swings, and the
     * energy it gives back looks generated unless its storage is counted */
    k = run_coupling(0.02, 2.0, 6.0, 0, 3000, &why, &Wd, &Sd);
    CHECK(k > 0);
    CHECK_EQ_INT(why, MW_WHY_ENERGY);
    k = run_coupling(0.02, 2.0, 6.0, 1, 3000, &why, &Wd, &Sd);
    CHECK_EQ_INT(k, -1);
    /* the storage is the energy balance: with Bc = 0 (lossless but for the
     * semi-implicit Euler step, whose energy error is O(omega T), omega =
     * sqrt(Kc/Mp) = 20 rad/s) the device's work equals the storage within
     * 3 omega T, and with Bc > 0 the work exceeds it (dissipated) */
    for (n = 250; n <= 3000; n += 250) {
        run_coupling(0.0, 0.0, 3.0, 1, n, &why, &Wd, &Sd);
        CHECK_CLOSE(Sd, Wd, 3.0 * 20.0 * T * fabs(Wd) + 1e-12);
        if (fabs(Wd) > Wmax)
            Wmax = fabs(Wd);
    }
    CHECK(Wmax > 1e-5);
    CHECK_EQ_INT(run_coupling(0.02, 0.0, 3.0, 1, 3000, &why, &Wd, &Sd), -1);
    CHECK(Wd > Sd && Sd > 0.0);
    /* the direct wall's storage is its spring's, 1/2 K (x - x0)^2 about the
     * rest position the reset gave (negative for K < 0); 0 J unprimed */
    {
        mw_law_config lc;
        mw_law law;
        double Ks[2] = {300.0, -40.0};
        int i;
        for (i = 0; i < 2; i++) {
            mw_law_config_default(&lc);
            lc.K = Ks[i];
            lc.B = 0.5;
            CHECK_EQ_INT(mw_law_init(&law, &lc, NULL), MW_OK);
            CHECK(mw_law_stored_energy(&law) == 0.0);
            mw_law_reset(&law, 0.01);
            for (n = 0; n < 50; n++) {
                double x = 0.01 + 1e-4 * n;
                mw_law_step(&law, x);
                CHECK_CLOSE(mw_law_stored_energy(&law), 0.5 * Ks[i] * (x - 0.01) * (x - 0.01), 1e-15);
            }
        }
    }
}

/* F = F0 e^{s t} sin(2 pi f t) on a still device: a growing force oscillation */
static long run_rumble(double F0, double s, double f, int n, mw_unstable_why *why)
{
    mw_watch_config c;
    mw_watch w;
    int k;
    watch_cfg(&c);
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    *why = MW_WHY_NONE;
    for (k = 0; k < n; k++) {
        *why = mw_watch_step(&w, 0.0, F0 * exp(s * k * T) * sin(2 * PI * f * k * T + 0.3), 0);
        if (*why != MW_WHY_NONE)
            return k;
    }
    return -1;
}

static void test_watch_rumble(void)
{
    mw_unstable_why why;
    long k;
    /* 50 Hz from 0.2 N (2 F_noise = 0.1 N) at 20 /s: each cycle (20 ms) grows
     * by 0.2 (e^0.4 - 1) = 0.1 N > F_noise, so the 4th qualifying
     * half-cycle after the first is the trip: by 6 half-periods (60 ms) */
    k = run_rumble(0.2, 20.0, 50.0, 2000, &why);
    CHECK(k > 0 && k <= 60);
    CHECK_EQ_INT(why, MW_WHY_RUMBLE);
    /* constant amplitude: a ring or a limit cycle, never a rumble */
    CHECK_EQ_INT(run_rumble(0.2, 0.0, 50.0, 4000, &why), -1);
    /* growing, but slower than a person moves (5 Hz < f_human): not a rumble */
    CHECK_EQ_INT(run_rumble(0.2, 2.0, 5.0, 2000, &why), -1);
    /* growing from below the noise bound: caught only once above 2 F_noise */
    k = run_rumble(0.01, 20.0, 50.0, 4000, &why);
    CHECK(k > (long)(log(0.1 / 0.01) / 20.0 / T));
}

/* x = x(t) with the force F = -kn x (the actuator's kn x pushes outward) */
static long run_push(int expo, int n, mw_unstable_why *why)
{
    mw_watch_config c;
    mw_watch w;
    int k;
    watch_cfg(&c);
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    *why = MW_WHY_NONE;
    for (k = 0; k < n; k++) {
        double t = k * T;
        double x = quant(expo ? 1e-4 * (exp(10.0 * t) - 1.0) : 0.05 * t * t);
        /* the runaway: a force growing with x (K = -50 N/m); the push: a
         * mass renderer's M a, constant under a constant acceleration */
        *why = mw_watch_step(&w, x, expo ? -50.0 * x : -0.05, 0);
        if (*why != MW_WHY_NONE)
            return k;
    }
    return -1;
}

static void test_watch_divergence(void)
{
    mw_unstable_why why;
    long k;
    /* e^{10 t}: the displacement per 20 ms window grows by e^0.2 = 1.22 >
     * 1.1 at a constant ratio; it is 2 counts from t = 0.12 s (1e-4 (e^{10t}
     * - 1) 0.2 = 2e-5); three such windows in a row: by 0.2 s */
    k = run_push(1, 1000, &why);
    CHECK(k > 0 && k <= 200);
    CHECK_EQ_INT(why, MW_WHY_DIVERGENCE);
    /* a push from rest, x = a t^2, under a constant force: the ratios
     * (2n+1)/(2n-1) fall (within 10 % from the third window on) and the
     * force does not grow: never */
    CHECK_EQ_INT(run_push(0, 1000, &why), -1);
}

static void test_watch_saturation(void)
{
    mw_watch_config c;
    mw_watch w;
    mw_unstable_why why = MW_WHY_NONE;
    int k;
    watch_cfg(&c);
    /* the force clipped at +-F_max every 10 samples: 100-sample windows
     * from sample 1 (sample 0 primes the detector), so the 3rd ends at 300 */
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    for (k = 0; k < 1000 && why == MW_WHY_NONE; k++)
        why = mw_watch_step(&w, 0.0, (k / 10) % 2 ? 100.0 : -100.0, 1);
    CHECK_EQ_INT(why, MW_WHY_SATURATION);
    CHECK_EQ_INT(k - 1, 300);
    /* one-sided saturation (a push into a wall): never */
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    for (k = 0, why = MW_WHY_NONE; k < 2000 && why == MW_WHY_NONE; k++)
        why = mw_watch_step(&w, 0.0, 100.0, 1);
    CHECK_EQ_INT(why, MW_WHY_NONE);
    /* clipped at every sample with alternating sign (f_s / 2 at full force):
     * sat_alt_s = 10 ms of it trips at its 10th sample, whatever F_noise
     * (sample 0 primes the detector: the 10th is sample 10) */
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    for (k = 0, why = MW_WHY_NONE; k < 2000 && why == MW_WHY_NONE; k++)
        why = mw_watch_step(&w, 0.0, k % 2 ? 100.0 : -100.0, 1);
    CHECK_EQ_INT(why, MW_WHY_SATURATION);
    CHECK_EQ_INT(k - 1, 10);
    /* F_noise >= F_max: the same chatter while x_q toggles by one count is
     * what the quantizer alone does (never); by 2 counts (hyst_counts) it
     * counts again, and trips at the same window */
    c.F_noise = c.F_max;
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    for (k = 0, why = MW_WHY_NONE; k < 2000 && why == MW_WHY_NONE; k++)
        why = mw_watch_step(&w, (k / 10) % 2 ? WD : 0.0, (k / 10) % 2 ? 100.0 : -100.0, 1);
    CHECK_EQ_INT(why, MW_WHY_NONE);
    CHECK_EQ_INT(mw_watch_init(&w, &c, NULL), MW_OK);
    for (k = 0, why = MW_WHY_NONE; k < 2000 && why == MW_WHY_NONE; k++)
        why = mw_watch_step(&w, (k / 10) % 2 ? 2.0 * WD : 0.0, (k / 10) % 2 ? 100.0 : -100.0, 1);
    CHECK_EQ_INT(why, MW_WHY_SATURATION);
    CHECK_EQ_INT(k - 1, 300);
}

static void test_watch_config(void)
{
    mw_watch_config c;
    mw_law_config law;
    mw_device dev = { 0.094, 0.13, 0.11, 52.5e-6 };
    mw_param_error e;
    /* a pure spring: C(z) = K, ||C||_1 = |K|, F_noise = delta |K| */
    mw_law_config_default(&law);
    law.K = 200.0;
    CHECK_EQ_INT(mw_watch_config_for(&c, &law, &dev, &e), MW_OK);
    CHECK_CLOSE(c.F_noise, 52.5e-6 * 200.0, 1e-9);
    CHECK_CLOSE(c.K, 200.0, 0.0);
    CHECK_CLOSE(c.b, 0.13, 0.0);
    /* no renderer: no force, no noise */
    law.K = 0.0;
    CHECK_EQ_INT(mw_watch_config_for(&c, &law, &dev, &e), MW_OK);
    CHECK_CLOSE(c.F_noise, 0.0, 0.0);
    /* each knob outside its range is refused and named: none turns a rule off */
    watch_cfg(&c);
    c.rumble_factor = 0.5;
    CHECK_EQ_INT(mw_watch_config_check(&c, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "rumble_factor") == 0);
    watch_cfg(&c);
    c.sat_fraction = 0.6;
    CHECK_EQ_INT(mw_watch_config_check(&c, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "sat_fraction") == 0);
    watch_cfg(&c);
    c.div_growth = 1.0;
    CHECK_EQ_INT(mw_watch_config_check(&c, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "div_growth") == 0);
    watch_cfg(&c);
    c.energy_cycles = 0;
    CHECK_EQ_INT(mw_watch_config_check(&c, &e), MW_EINVAL);
    watch_cfg(&c);
    c.f_human = 200.0;              /* above 1/(8T) = 125 Hz */
    CHECK_EQ_INT(mw_watch_config_check(&c, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "f_human") == 0);
}

int main(void)
{
    test_classify_equals_batch();
    test_growth_and_envelope();
    test_saturation_count();
    test_bad_config();
    test_watch_energy();
    test_watch_stored();
    test_watch_rumble();
    test_watch_divergence();
    test_watch_saturation();
    test_watch_config();
    return check_report("test_monitor");
}
