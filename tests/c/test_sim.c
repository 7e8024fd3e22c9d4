/* SPDX-License-Identifier: BSD-3-Clause */
/* test_sim.c: C unit tests of the hybrid plant (plant.h, Fig. 1(b), eqs. 1, 8)
 * and the closed-loop simulator. Expected values are closed-form solutions of
 * the equations of motion derived here, never outputs of the code. */
#include <string.h>
#include <stdint.h>
#include <math.h>
#include "mwidth.h"
#include "check.h"

static mw_plant static_plant;   /* static storage, no heap */

static void base(mw_plant_config *cfg, double m, double b, double c)
{
    mw_plant_config_default(cfg);
    cfg->dev.m = m;
    cfg->dev.b = b;
    cfg->dev.c = c;
    cfg->x_max = 10.0;
}

static void run(mw_plant *p, int n, double Fa, double Fe)
{
    int i;
    for (i = 0; i < n; i++)
        CHECK_EQ_INT(mw_plant_advance(p, Fa, Fe), MW_OK);
}

static void test_defaults(void)
{
    mw_plant_config cfg;
    mw_plant_config_default(&cfg);
    CHECK_CLOSE(cfg.dev.m, 0.094, 1e-15);
    CHECK_CLOSE(cfg.dev.b, 0.13, 1e-15);
    CHECK_CLOSE(cfg.dev.c, 0.11, 1e-15);
    CHECK_CLOSE(cfg.dev.delta, 52.5e-6, 1e-20);
    CHECK_CLOSE(cfg.env.ke, 0.0, 0.0);
    CHECK_CLOSE(cfg.T, 1e-3, 0.0);
    CHECK_CLOSE(cfg.F_act_max, 10.0, 0.0);
    CHECK_EQ_INT(mw_plant_init(&static_plant, &cfg, NULL), MW_OK);
    CHECK_CLOSE(mw_plant_position(&static_plant), 0.0, 0.0);
    CHECK_EQ_INT(mw_plant_stuck(&static_plant), 1);   /* at rest, no spring force */
}

/* Below the Coulomb level a free mass never moves; above it x = (F - c) t^2 / (2m). */
static void test_breakaway(void)
{
    mw_plant_config cfg;
    mw_plant p;
    double m = 0.094, c = 0.11, F = 0.5, t = 1.0;
    base(&cfg, m, 0.0, c);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    run(&p, 1000, 0.06, 0.04);               /* 0.10 N < c */
    CHECK_CLOSE(mw_plant_position(&p), 0.0, 0.0);
    CHECK_CLOSE(mw_plant_velocity(&p), 0.0, 0.0);
    CHECK_EQ_INT(mw_plant_stuck(&p), 1);
    run(&p, 1000, 0.0, -0.11);               /* exactly -c: still held */
    CHECK_CLOSE(mw_plant_position(&p), 0.0, 0.0);
    mw_plant_reset(&p, 0.0, 0.0);
    run(&p, 1000, F, 0.0);
    CHECK_CLOSE(mw_plant_position(&p), (F - c) * t * t / (2 * m), 1e-12 * (F - c) / m);
    CHECK_CLOSE(mw_plant_velocity(&p), (F - c) * t / m, 1e-12 * (F - c) / m);
    CHECK_EQ_INT(mw_plant_stuck(&p), 0);
    CHECK_EQ_INT((int)mw_plant_events(&p), 1);   /* one breakaway */
    /* negative push: symmetric */
    mw_plant_reset(&p, 0.0, 0.0);
    run(&p, 500, 0.0, -F);
    CHECK_CLOSE(mw_plant_position(&p), -(F - c) * 0.25 / (2 * m), 1e-12);
    /* with damping b: x = (u/b)(t - tau(1 - e^{-t/tau})), tau = m/b, u = F - c */
    {
        double b = 0.13, tau = m / b, u = F - c;
        base(&cfg, m, b, c);
        CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
        run(&p, 1000, F, 0.0);
        CHECK_CLOSE(mw_plant_position(&p), (u / b) * (t - tau * (1 - exp(-t / tau))), 1e-12);
        CHECK_CLOSE(mw_plant_velocity(&p), (u / b) * (1 - exp(-t / tau)), 1e-12);
    }
}

/* A coasting mass decelerates at c/m and stops at t* = m v0 / c,
 * x* = m v0^2 / (2c); with damping, t* = tau ln(1 + b v0 / c). */
static void test_coast(void)
{
    mw_plant_config cfg;
    mw_plant p;
    double m = 0.094, c = 0.11, v0 = 0.0123, T = 1e-3;
    double ts = m * v0 / c, xs = m * v0 * v0 / (2 * c);
    int k = (int)floor(ts / T), i;
    base(&cfg, m, 0.0, c);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    mw_plant_reset(&p, 0.0, v0);
    CHECK_EQ_INT(mw_plant_stuck(&p), 0);
    run(&p, k, 0.0, 0.0);                     /* just before the stop */
    {
        double t = k * T;
        CHECK_CLOSE(mw_plant_position(&p), v0 * t - c * t * t / (2 * m), 1e-15);
        CHECK_CLOSE(mw_plant_velocity(&p), v0 - c * t / m, 1e-14);
        CHECK_EQ_INT(mw_plant_stuck(&p), 0);
    }
    run(&p, 1, 0.0, 0.0);                     /* the stop is inside this sample */
    CHECK_CLOSE(mw_plant_position(&p), xs, 1e-15);
    CHECK_CLOSE(mw_plant_velocity(&p), 0.0, 0.0);
    CHECK_EQ_INT(mw_plant_stuck(&p), 1);
    run(&p, 100, 0.0, 0.0);
    CHECK_CLOSE(mw_plant_position(&p), xs, 1e-15);
    /* damped: v = (v0 + c/b) e^{-t/tau} - c/b */
    {
        double b = 0.13, tau = m / b, v1 = 0.5;
        double t1 = tau * log(1 + b * v1 / c);
        double x1 = tau * (v1 + c / b) * (1 - exp(-t1 / tau)) - (c / b) * t1;
        base(&cfg, m, b, c);
        CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
        mw_plant_reset(&p, 0.0, v1);
        for (i = 0; i < (int)floor(t1 / T); i++)
            mw_plant_advance(&p, 0.0, 0.0);
        CHECK_EQ_INT(mw_plant_stuck(&p), 0);
        mw_plant_advance(&p, 0.0, 0.0);
        CHECK_EQ_INT(mw_plant_stuck(&p), 1);
        CHECK_CLOSE(mw_plant_position(&p), x1, 1e-13);
        /* reversing push inside the stuck phase: stays held while |F| <= c */
        run(&p, 10, -0.1, 0.0);
        CHECK_CLOSE(mw_plant_position(&p), x1, 1e-13);
    }
}

/* Linear spring-mass with c = 0: x = x0 cos(w t), w = sqrt(ke/(m+me)); with
 * a stiff spring the sample is split into sub-steps (T w > pi). */
static void test_oscillator(void)
{
    mw_plant_config cfg;
    mw_plant p;
    double kes[2] = { 1000.0, 4e6 };
    int j;
    for (j = 0; j < 2; j++) {
        double m = 0.05, me = 0.05, ke = kes[j], w = sqrt(ke / (m + me)), x0 = 1e-3, t = 0.5;
        base(&cfg, m, 0.0, 0.0);
        cfg.env.me = me;
        cfg.env.ke = ke;
        cfg.x_max = 10.0;
        CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
        mw_plant_reset(&p, x0, 0.0);
        run(&p, 500, 0.0, 0.0);
        CHECK_CLOSE(mw_plant_position(&p), x0 * cos(w * t), 1e-12 * x0 * (1 + j * 100));
        CHECK_CLOSE(mw_plant_velocity(&p), -x0 * w * sin(w * t), 1e-12 * x0 * w * (1 + j * 100));
    }
    /* damped spring with friction: the body ends stuck where |ke x| <= c */
    base(&cfg, 0.1, 0.05, 0.11);
    cfg.env.ke = 100.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    mw_plant_reset(&p, 0.01, 0.0);               /* ke x0 = 1 N > c: released */
    CHECK_EQ_INT(mw_plant_stuck(&p), 0);
    run(&p, 5000, 0.0, 0.0);
    CHECK_EQ_INT(mw_plant_stuck(&p), 1);
    CHECK(fabs(100.0 * mw_plant_position(&p)) <= 0.11);
    CHECK(mw_plant_events(&p) >= 2);
    /* undamped with friction: each half swing loses 2c/ke of amplitude exactly */
    base(&cfg, 0.1, 0.0, 0.11);
    cfg.env.ke = 100.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    mw_plant_reset(&p, 0.01, 0.0);
    {
        /* half period pi/w = pi/sqrt(1000) s: after one half swing x = -(x0 - 2c/ke) */
        double w = sqrt(1000.0), th = 3.14159265358979323846 / w, xc = 0.11 / 100.0, xh = 2 * xc - 0.01;
        int nh = (int)ceil(th / 1e-3);
        run(&p, nh - 1, 0.0, 0.0);
        CHECK(mw_plant_velocity(&p) < 0.0);
        CHECK_CLOSE(mw_plant_position(&p), xc + (0.01 - xc) * cos(w * (nh - 1) * 1e-3), 1e-13);
        run(&p, 1, 0.0, 0.0);
        CHECK(mw_plant_velocity(&p) > 0.0);      /* reversed inside this sample */
        CHECK_EQ_INT((int)mw_plant_events(&p), 1);
        /* |ke xh| = 0.78 N > c: it slides back, about -c/ke */
        CHECK_CLOSE(mw_plant_position(&p), -xc + (xh + xc) * cos(w * (nh * 1e-3 - th)), 1e-13);
    }
}

static void test_clip_counts_errors(void)
{
    mw_plant_config cfg;
    mw_plant p;
    mw_param_error e;
    double m = 0.2;
    base(&cfg, m, 0.0, 0.0);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    run(&p, 100, 100.0, 0.0);                 /* clipped to 10 N */
    CHECK_EQ_INT(mw_plant_clipped(&p), 1);
    CHECK_CLOSE(mw_plant_position(&p), 10.0 * 0.01 / (2 * m), 1e-14);
    CHECK_EQ_INT(mw_plant_counts(&p), (int32_t)floor(0.25 / 52.5e-6));
    mw_plant_reset(&p, -1e-7, 0.0);
    CHECK_EQ_INT(mw_plant_counts(&p), -1);    /* floor, not truncation */
    mw_plant_reset(&p, 3 * 52.5e-6 + 1e-9, 0.0);
    CHECK_EQ_INT(mw_plant_counts(&p), 3);
    /* non-finite input: MW_EINVAL, state unchanged */
    CHECK_EQ_INT(mw_plant_advance(&p, NAN, 0.0), MW_EINVAL);
    CHECK_EQ_INT(mw_plant_advance(&p, 0.0, INFINITY), MW_EINVAL);
    CHECK_CLOSE(mw_plant_position(&p), 3 * 52.5e-6 + 1e-9, 0.0);
    /* divergence: |x| > x_max reported, state kept */
    cfg.x_max = 0.0101;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, NULL), MW_OK);
    {
        int i, rc = MW_OK, k = -1;
        for (i = 0; i < 1000 && rc == MW_OK; i++) {
            rc = mw_plant_advance(&p, 0.0, 10.0);
            k = i;
        }
        /* x = 10 t^2/(2 m) passes x_max at t = sqrt(2 m x_max / 10) */
        CHECK_EQ_INT(rc, MW_EDIVERGED);
        CHECK_EQ_INT(k + 1, (int)ceil(sqrt(2 * m * 0.0101 / 10.0) / 1e-3));
        CHECK(mw_plant_position(&p) > 0.0101);
    }
    /* every bad field */
    base(&cfg, 0.0, 0.1, 0.1);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "m") == 0);
    base(&cfg, 0.1, -0.1, 0.1);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "b") == 0);
    base(&cfg, 0.1, 0.1, -0.1);
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "c") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.dev.delta = 0.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "delta") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.env.ke = -1.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "ke") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.env.me = NAN;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "me") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.T = 0.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "T") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.F_act_max = 0.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "F_act_max") == 0);
    base(&cfg, 0.1, 0.1, 0.1);
    cfg.x_max = -1.0;
    CHECK_EQ_INT(mw_plant_init(&p, &cfg, &e), MW_EINVAL);
    CHECK(strcmp(e.field, "x_max") == 0);
}


/* CSV from a buffer that is not NUL-terminated; header in any order. */
static void test_csv(void)
{
    static const char text[] = "# c\n x,t, F_e ,extra\r\n1,0,2,9\n3,0.001,4,9\n5,0.002,6,9X";
    double t[4], f[4], x[4];
    size_t rows = 0, bad = 0;
    /* drop the final 'X' and the NUL: the buffer ends mid-line without a newline */
    CHECK_EQ_INT(mw_csv_parse(text, sizeof text - 2, t, f, x, 4, &rows, &bad), MW_OK);
    CHECK_EQ_INT((int)rows, 3);
    CHECK_CLOSE(t[2], 0.002, 0.0);
    CHECK_CLOSE(f[1], 4.0, 0.0);
    CHECK_CLOSE(x[0], 1.0, 0.0);
    CHECK_EQ_INT(mw_csv_parse(text, sizeof text - 2, t, f, x, 2, &rows, &bad), MW_ENOMEM);
    CHECK_EQ_INT((int)rows, 3);
    CHECK_EQ_INT(mw_csv_parse(text, sizeof text - 1, t, f, x, 4, &rows, &bad), MW_OK); /* "9X": ignored column */
    CHECK_EQ_INT(mw_csv_parse("t,F_e,x\n0,1,2\n0,1,2x\n", 21, t, f, x, 4, &rows, &bad), MW_EPROTO);
    CHECK_EQ_INT((int)bad, 3);
    CHECK_EQ_INT(mw_csv_parse("0,1\n", 4, t, f, x, 4, &rows, &bad), MW_EPROTO);
    CHECK_EQ_INT(mw_csv_parse("", 0, t, f, x, 4, &rows, &bad), MW_OK);
    CHECK_EQ_INT((int)rows, 0);
}

/* The delay line: with a free mass (b = c = 0) and delay k, the first actuator
 * force appears k samples after the law's first non-zero output. */
static void test_sim_delay(void)
{
    mw_sim_config cfg;
    double Fa0[40], Fa3[40];
    mw_sim_out out;
    size_t done = 0;
    int i;
    mw_sim_config_default(&cfg);
    cfg.plant.dev.b = 0.0;
    cfg.plant.dev.c = 0.0;
    cfg.law.M = 0.05;
    cfg.quantize = 0;
    cfg.exc.kind = MW_EXC_IMPULSE;
    cfg.exc.area = 0.01;
    cfg.exc.width = 2e-3;
    cfg.exc.t_start = 5e-3;
    memset(&out, 0, sizeof out);
    out.F_a = Fa0;
    CHECK_EQ_INT(mw_simulate(&cfg, 40, &out, &done, NULL), MW_OK);
    CHECK_EQ_INT((int)done, 40);
    cfg.delay = 3;
    out.F_a = Fa3;
    CHECK_EQ_INT(mw_simulate(&cfg, 40, &out, &done, NULL), MW_OK);
    for (i = 0; i < 3; i++)
        CHECK_CLOSE(Fa3[i], 0.0, 0.0);
    /* the pulse starts at sample 5: x moves from t_6 on, the law answers at 6 */
    CHECK_CLOSE(Fa0[5], 0.0, 0.0);
    CHECK(Fa0[6] < 0.0);                      /* M > 0: the actuator opposes the acceleration */
    /* first sample: a = x(t_6)/T^2 with x(t_6) = F T^2 / (2 m), F = 5 N: F_a = -M (1-a)^2 F/(2m) */
    {
        double a = exp(-2 * 3.14159265358979323846 * 25.0 * 1e-3);
        CHECK_CLOSE(Fa0[6], -0.05 * (1 - a) * (1 - a) * 5.0 / (2 * 0.094), 1e-12);
    }
    CHECK_CLOSE(Fa3[9], Fa0[6], 1e-15);       /* same value, k = 3 samples later */
    CHECK_CLOSE(Fa3[8], 0.0, 0.0);
    cfg.delay = MW_SIM_MAX_DELAY + 1;
    CHECK_EQ_INT(mw_simulate(&cfg, 40, &out, &done, NULL), MW_EINVAL);
    cfg.delay = 0;
    cfg.exc.width = 0.5e-3;                   /* shorter than T */
    CHECK_EQ_INT(mw_simulate(&cfg, 40, &out, &done, NULL), MW_EINVAL);
}

/* The sweep detectors on synthetic records whose class is known by
 * construction (sweep.h): a decaying force, a growing one, a saturated tail,
 * and an encoder toggling between two counts at 20 Hz. */
static void test_classify(void)
{
    enum { N = 2000 };
    static double xq[N], Fa[N];
    static unsigned char fl[N];
    mw_detector det;
    mw_response r;
    double T = 1e-3, d = 52.5e-6;
    int i;
    mw_detector_default(&det);               /* 0.5 s windows, growth 1, 4 reversals */
    for (i = 0; i < N; i++) {                /* decaying 30 Hz force, encoder still */
        Fa[i] = exp(-3.0 * i * T) * sin(2 * 3.14159265358979323846 * 30.0 * i * T);
        xq[i] = 7 * d;
        fl[i] = 0;
    }
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK_EQ_INT(r.cls, MW_RESP_QUIET);
    CHECK_EQ_INT(r.reversals, 0);
    for (i = 0; i < N; i++)                  /* a growing force alone (encoder still) is not growth */
        Fa[i] = exp(+1.0 * i * T) * sin(2 * 3.14159265358979323846 * 30.0 * i * T);
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK_EQ_INT(r.cls, MW_RESP_QUIET);
    CHECK_CLOSE(r.env_last, 0.0, 0.0);
    for (i = 0; i < N; i++)                  /* growing 30 Hz position on a drift: unstable */
        xq[i] = 1e-3 * (1.0 - exp(-1.0 * i * T))
                + 1e-5 * exp(+1.0 * i * T) * sin(2 * 3.14159265358979323846 * 30.0 * i * T);
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK_EQ_INT(r.cls, MW_RESP_UNSTABLE);
    /* the envelopes follow the amplitude: 30 Hz averages out of the 125-sample
     * mean to |sinc| < 0.03, so env ~ 1e-5 e^t at the window's largest peak */
    CHECK(r.env_first > 0.95e-5 * exp(0.010) && r.env_first < 1.08e-5 * exp(0.448));
    CHECK(r.env_last > 0.95e-5 * exp(1.500) && r.env_last < 1.08e-5 * exp(1.938));
    for (i = 0; i < N; i++)                  /* the same but decaying: not growth */
        xq[i] = 1e-3 * (1.0 - exp(-1.0 * i * T))
                + 1e-5 * exp(-1.0 * i * T) * sin(2 * 3.14159265358979323846 * 30.0 * i * T);
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK(r.cls != MW_RESP_UNSTABLE);
    for (i = 0; i < N; i++)                  /* a quantized drift (a staircase of 1 um counts): quiet */
        xq[i] = 1e-6 * floor(1e-3 * (1.0 - exp(-1.0 * i * T)) / 1e-6);
    det.quantum = 1e-6;
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK(r.env_last < 1e-6);                /* the staircase residual: below one count */
    CHECK_EQ_INT(r.cls, MW_RESP_QUIET);
    det.quantum = 0.0;
    for (i = 0; i < N; i++) {                /* bounded 20 Hz toggling of one count: a limit cycle */
        Fa[i] = exp(-3.0 * i * T) * sin(2 * 3.14159265358979323846 * 30.0 * i * T);
        xq[i] = ((i / 25) % 2) ? 8 * d : 7 * d;   /* period 50 samples: 2 reversals per 50 ms */
    }
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK_EQ_INT(r.cls, MW_RESP_LIMIT_CYCLE);
    /* last window 1500..1999: count changes at 1525, 1550, ..., 1975 (19), so 18
     * reversals; the estimate reversals / (2 * 0.5 s) = 18 Hz is within 1/(2 * 0.5 s) of 20 Hz */
    CHECK_EQ_INT(r.reversals, 18);
    CHECK_CLOSE(r.freq_hz, 18.0, 1e-12);
    CHECK_CLOSE(r.amp_m, 0.5 * d, 1e-18);
    fl[N - 3] = MW_SIM_SATURATED;            /* a saturated sample in the last window */
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_OK);
    CHECK_EQ_INT(r.cls, MW_RESP_UNSTABLE);
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, 600, 10, 0, &r, NULL), MW_EINVAL);  /* too short */
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, 600, 10, 1, &r, NULL), MW_OK);      /* diverged */
    CHECK_EQ_INT(r.cls, MW_RESP_UNSTABLE);
    det.window_s = 0.0;
    CHECK_EQ_INT(mw_classify(&det, T, xq, Fa, fl, N, 10, 0, &r, NULL), MW_EINVAL);
}

int main(void)
{
    test_defaults();
    test_breakaway();
    test_coast();
    test_oscillator();
    test_clip_counts_errors();
    test_csv();
    test_sim_delay();
    test_classify();
    return check_report("test_sim");
}
