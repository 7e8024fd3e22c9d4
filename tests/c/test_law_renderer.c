/* SPDX-License-Identifier: BSD-3-Clause */
/* test_law_renderer.c: the law's renderers (law.h) against their equations
 * written out here: the wall K (x - x0) + B (x - x[k-1])/T on top of the mass
 * law (itself checked against eq. 4 in test_core.c), the indirect coupling's
 * recurrence; reset, saturation, faults, validation; and the preflight gate
 * for a renderer against the analyses it is made of. */
#include <math.h>
#include <string.h>
#include "mwidth.h"
#include "check.h"

#define NS 4000
#define PI 3.14159265358979323846

static double xs[NS];

static void record(unsigned long long seed)
{
    int k;
    for (k = 0; k < NS; k++) {
        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
        xs[k] = 2e-3 * sin(0.013 * k) + 1e-5 * ((double)(seed >> 11) / 9007199254740992.0 - 0.5);
    }
}

static void cfg_base(mw_law_config *c, double M, int n)
{
    mw_law_config_default(c);
    c->M = M;
    c->n = n;
    c->f0 = 30.0;
    c->F_max = 1e9;
}

/* bit patterns equal (the step loop and the batch) */
static int same_bits(const double *a, const double *b, int n)
{
    return memcmp(a, b, (size_t)n * sizeof *a) == 0;
}

static void test_wall(void)
{
    static double Fs[NS], Fr[NS];
    int n, k;
    record(7);
    for (n = 0; n <= 8; n += 2) {
        mw_law_config c, m;
        mw_law wall, mass;
        double T, x0 = xs[0], worst = 0.0, scale = 0.0;
        cfg_base(&c, 0.2, n);
        c.K = 700.0;
        c.B = -1.5;
        m = c;
        m.K = m.B = 0.0;
        T = c.T;
        CHECK_EQ_INT(mw_law_init(&wall, &c, NULL), MW_OK);
        CHECK_EQ_INT(mw_law_init(&mass, &m, NULL), MW_OK);
        for (k = 0; k < NS; k++) {
            double want = c.K * (xs[k] - x0) + c.B * (xs[k] - (k ? xs[k - 1] : x0)) / T + mw_law_step(&mass, xs[k]);
            Fs[k] = mw_law_step(&wall, xs[k]);
            if (fabs(Fs[k] - want) > worst)
                worst = fabs(Fs[k] - want);
            if (fabs(want) > scale)
                scale = fabs(want);
        }
        CHECK(worst <= 1e-12 * scale);
        CHECK(mw_law_status(&wall) == 0u);
        CHECK_EQ_INT(mw_law_init(&wall, &c, NULL), MW_OK);
        CHECK_EQ_INT(mw_law_run(&wall, xs, Fr, NS), MW_OK);
        CHECK(same_bits(Fs, Fr, NS));
    }
}

/* the rest position: zero at x0, the spring alone once the mass and damper
 * terms have died out at x0 + d */
static void test_wall_reset(void)
{
    mw_law law;
    mw_law_config c;
    double x0 = 0.0123, d = 1e-3, F = 1.0;
    int k, zero = 1;
    cfg_base(&c, 0.3, 2);
    c.K = 400.0;
    c.B = 3.0;
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    mw_law_reset(&law, x0);
    for (k = 0; k < 100; k++)
        if (mw_law_step(&law, x0) != 0.0)
            zero = 0;
    CHECK(zero);
    for (k = 0; k < 5000; k++)
        F = mw_law_step(&law, x0 + d);
    CHECK_CLOSE(F, c.K * d, 1e-9 * c.K * d);
    /* an unprimed law takes its first input as the rest position */
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    CHECK(mw_law_step(&law, -0.02) == 0.0);
    for (k = 0; k < 5000; k++)
        F = mw_law_step(&law, -0.02 + d);
    CHECK_CLOSE(F, c.K * d, 1e-9 * c.K * d);
}

/* renderer.h's discretisation, written out */
static void test_indirect(void)
{
    static double Fs[NS], Fr[NS];
    mw_law law;
    mw_law_config c;
    double T, xp, vp, x1, worst = 0.0, scale = 0.0;
    int k;
    record(11);
    cfg_base(&c, 0.0, 2);
    c.renderer = MW_RENDERER_INDIRECT;
    c.Mp = 0.08;
    c.Kc = 900.0;
    c.Bc = 0.7;
    T = c.T;
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    mw_law_reset(&law, xs[0]);
    xp = x1 = xs[0];
    vp = 0.0;
    for (k = 0; k < NS; k++) {
        double Fc = c.Kc * (xs[k] - xp) + c.Bc * ((xs[k] - x1) / T - vp);
        vp = vp + T * Fc / c.Mp;
        xp = xp + T * vp;
        x1 = xs[k];
        Fs[k] = mw_law_step(&law, xs[k]);
        if (fabs(Fs[k] - Fc) > worst)
            worst = fabs(Fs[k] - Fc);
        if (fabs(Fc) > scale)
            scale = fabs(Fc);
    }
    CHECK(scale > 0.0);
    CHECK(worst <= 1e-10 * scale);
    mw_law_reset(&law, xs[0]);
    CHECK_EQ_INT(mw_law_run(&law, xs, Fr, NS), MW_OK);
    CHECK(same_bits(Fs, Fr, NS));
    /* at rest at x0: the proxy rests there, zero force, for ever */
    mw_law_reset(&law, -0.3);
    for (k = 0; k < 1000; k++)
        Fr[k] = -0.3;
    CHECK_EQ_INT(mw_law_run(&law, Fr, Fr, 1000), MW_OK);
    for (k = 0; k < 1000; k++)
        if (Fr[k] != 0.0)
            break;
    CHECK_EQ_INT(k, 1000);
    /* a step of d: the proxy follows, the force decays (stable proxy), and
     * the proxy integrates the coupling force: F_c's sum times T/Mp is v_p */
    {
        double sum = 0.0, F = 0.0;
        mw_law_reset(&law, 0.0);
        for (k = 0; k < 20000; k++) {
            F = mw_law_step(&law, 1e-3);
            sum += F;
        }
        CHECK(fabs(F) < 1e-9);
        CHECK_CLOSE(sum * T / c.Mp, 0.0, 1e-9);   /* the proxy at rest again: v_p = T/Mp sum F_c */
    }
}

/* the proxy's rest at x_q = 0 (law.h): a damped proxy after a move back to
 * 0 decays towards subnormal numbers; it ends exactly at rest instead, the
 * forces before that unchanged (a twin without the flush: the recurrence
 * here), and the step loop and the batch agree bit for bit across it */
static void test_indirect_rest(void)
{
    static double x[30000], Fs[30000], Fr[30000];
    mw_law law;
    mw_law_config c;
    double xp = 0.0, vp = 0.0, x1 = 0.0, T, worst = 0.0;
    int k, first_zero = -1;
    cfg_base(&c, 0.0, 2);
    c.renderer = MW_RENDERER_INDIRECT;
    c.Mp = 0.3;
    c.Kc = 2000.0;
    c.Bc = 30.0;                                  /* damping ratio 0.6: 1e-300 within 20 s */
    T = c.T;
    for (k = 0; k < 30000; k++)
        x[k] = k >= 5 && k < 10 ? 52.5e-6 : 0.0;
    CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
    mw_law_reset(&law, 0.0);
    for (k = 0; k < 30000; k++) {
        double Fc = c.Kc * (x[k] - xp) + c.Bc * ((x[k] - x1) / T - vp);
        vp = vp + T * Fc / c.Mp;
        xp = xp + T * vp;
        x1 = x[k];
        Fs[k] = mw_law_step(&law, x[k]);
        if (first_zero < 0 && k > 10 && Fs[k] == 0.0)
            first_zero = k;
        if (first_zero < 0 && fabs(Fs[k] - Fc) > worst)
            worst = fabs(Fs[k] - Fc);
    }
    CHECK(first_zero > 10);
    CHECK(worst <= 1e-12);                        /* the recurrence until the proxy rests */
    CHECK(fabs(vp) > 0.0 && fabs(vp) < 1e-300);   /* without the flush: subnormal by now */
    CHECK(law.xp == 0.0 && law.vp == 0.0);        /* with it: exactly at rest */
    for (k = first_zero < 0 ? 0 : first_zero; k < 30000; k++)
        if (Fs[k] != 0.0)
            break;
    CHECK_EQ_INT(k, 30000);
    mw_law_reset(&law, 0.0);
    CHECK_EQ_INT(mw_law_run(&law, x, Fr, 30000), MW_OK);
    CHECK(same_bits(Fs, Fr, 30000));
}

static void test_saturation_fault(void)
{
    static const int kinds[2] = { 0, 1 };
    int i, k;
    for (i = 0; i < 2; i++) {
        mw_law law;
        mw_law_config c;
        double F = 0.0, xin[3] = { 0.0, 0.0, 0.0 }, out[3];
        cfg_base(&c, 0.1, 2);
        c.F_max = 0.5;
        if (kinds[i]) {
            c.renderer = MW_RENDERER_INDIRECT;
            c.Mp = 0.1;
            c.Kc = 1000.0;
        } else {
            c.K = 1000.0;
        }
        CHECK_EQ_INT(mw_law_init(&law, &c, NULL), MW_OK);
        mw_law_reset(&law, 0.0);
        F = mw_law_step(&law, 0.01);          /* K 0.01 = 10 N > 0.5 N */
        CHECK(F == 0.5);
        CHECK(mw_law_status(&law) == MW_LAW_SATURATED);
        F = mw_law_step(&law, -0.01);
        CHECK(F == -0.5);
        CHECK(mw_law_saturations(&law) == 2u);
        CHECK(mw_law_step(&law, NAN) == 0.0);
        CHECK(mw_law_status(&law) == MW_LAW_FAULT);
        for (k = 0; k < 3; k++)
            CHECK(mw_law_step(&law, 0.01) == 0.0);
        CHECK_EQ_INT(mw_law_run(&law, xin, out, 3), MW_EFAULT);
        CHECK(out[0] == 0.0 && out[2] == 0.0);
        mw_law_reset(&law, 0.0);
        CHECK(mw_law_status(&law) == 0u);
        CHECK(mw_law_step(&law, 0.0) == 0.0);
        /* a fault inside a batch stops the batch's case, later samples 0 N */
        {
            double x4[4] = { 0.0, INFINITY, 0.0, 0.0 }, f4[4];
            CHECK_EQ_INT(mw_law_run(&law, x4, f4, 4), MW_EFAULT);
            CHECK(f4[1] == 0.0 && f4[2] == 0.0 && f4[3] == 0.0);
        }
    }
}

static void expect_bad(const mw_law_config *c, const char *field)
{
    mw_param_error e;
    memset(&e, 0, sizeof e);
    CHECK_EQ_INT(mw_law_config_check(c, &e), MW_EINVAL);
    CHECK(e.field && !strcmp(e.field, field));
}

static void test_validation(void)
{
    mw_law_config c, d;
    mw_renderer r;
    mw_law law;
    cfg_base(&c, 0.1, 2);
    d = c;
    d.renderer = (mw_renderer_kind)2;
    expect_bad(&d, "renderer");
    d = c;
    d.K = NAN;
    expect_bad(&d, "K");
    d = c;
    d.B = INFINITY;
    expect_bad(&d, "B");
    d = c;
    d.renderer = MW_RENDERER_INDIRECT;
    d.Mp = 0.1;
    d.Kc = 100.0;
    d.Bc = 0.0;
    CHECK_EQ_INT(mw_law_config_check(&d, NULL), MW_OK);
    d.Mp = 0.0;
    expect_bad(&d, "Mp");
    d.Mp = -1.0;
    expect_bad(&d, "Mp");
    d.Mp = 0.1;
    d.Kc = 0.0;
    expect_bad(&d, "Kc");
    d.Kc = 100.0;
    d.Bc = -1e-9;
    expect_bad(&d, "Bc");
    d.Bc = NAN;
    expect_bad(&d, "Bc");
    CHECK_EQ_INT(mw_law_init(&law, &d, NULL), MW_EINVAL);
    /* the analysis value */
    d.Bc = 2.5;
    d.K = 3.0;
    mw_law_renderer(&d, &r);
    CHECK(r.kind == MW_RENDERER_INDIRECT && r.Mp == 0.1 && r.Kc == 100.0 && r.Bc == 2.5 && r.K == 3.0 &&
          r.M == 0.1);
    CHECK_EQ_INT(mw_renderer_check(&r, NULL), MW_OK);
}

/* the gate: the pure mass renderer gives stability.h's range to the bit;
 * another renderer's verdict agrees with the closed-loop radius at its value
 * in every environment, and its noise force is (delta/2) ||C||_1 */
static void test_gate(void)
{
    mw_device dev;
    mw_env envs[4];
    mw_loop loop;
    mw_gate g;
    mw_renderer r;
    const char *names[4] = { "none", "soft", "medium", "rigid" };
    double lo = -HUGE_VAL, hi = HUGE_VAL, l1, tail;
    int i, j;
    CHECK_EQ_INT(mw_device_preset("phantom-l2", &dev), MW_OK);
    for (i = 0; i < 4; i++)
        CHECK_EQ_INT(mw_env_preset(names[i], &envs[i]), MW_OK);
    memset(&loop, 0, sizeof loop);
    loop.T = 1e-3;
    loop.n = 2;
    loop.w0 = 2.0 * PI * 30.0;
    loop.delay = 1;
    mw_renderer_default(&r);
    r.M = 0.05;
    CHECK_EQ_INT(mw_gate_run_renderer(&dev, envs, 4, &loop, &r, 0.1, &g, NULL), MW_OK);
    for (i = 0; i < 4; i++) {
        mw_bounds b;
        CHECK_EQ_INT(mw_stability_bounds(&dev, &envs[i], &loop, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
        if (b.M_min > lo) lo = b.M_min;
        if (b.M_max < hi) hi = b.M_max;
    }
    CHECK(g.M_min == lo && g.M_max == hi);
    CHECK(g.M_hi == hi - 0.1 * fabs(hi));
    CHECK(g.stable_ok == (0.05 >= g.M_lo && 0.05 <= g.M_hi));
    {
        mw_gate g0;
        CHECK_EQ_INT(mw_gate_run(&dev, envs, 4, &loop, 0.1, 0.05, &g0, NULL), MW_OK);
        CHECK(g0.M_min == g.M_min && g0.M_max == g.M_max && g0.M_noise_free == g.M_noise_free);
    }
    /* the wall and the indirect renderer at a few values */
    for (j = 0; j < 6; j++) {
        int stable = 1;
        mw_renderer_default(&r);
        if (j < 3) {
            r.K = 500.0 * (1 << (2 * j));      /* 500, 2000, 8000 N/m */
            r.B = 0.5;
            r.M = 0.02;
        } else {
            r.kind = MW_RENDERER_INDIRECT;
            r.Kc = 800.0;
            r.Bc = 0.3;
            r.Mp = j == 3 ? 0.1 : (j == 4 ? 1e-3 : 5e-4);
        }
        CHECK_EQ_INT(mw_gate_run_renderer(&dev, envs, 4, &loop, &r, 0.0, &g, NULL), MW_OK);
        for (i = 0; i < 4; i++) {
            double rad;
            CHECK_EQ_INT(mw_renderer_radius(&dev, &envs[i], &loop, &r, &rad, NULL), MW_OK);
            if (!(rad < 1.0))
                stable = 0;
        }
        CHECK_EQ_INT(g.stable_ok, stable);
        CHECK(g.M == (j < 3 ? r.M : r.Mp));
        if (mw_renderer_norm_l1(&loop, &r, 1e-9, &l1, &tail, NULL) == MW_OK) {
            CHECK_CLOSE(g.noise_force, 0.5 * dev.delta * l1, 1e-12 * g.noise_force);
            CHECK_EQ_INT(g.noise_ok, g.noise_force <= dev.c);
        }
        CHECK(isnan(g.M_noise_free));
    }
    /* a proxy unstable on its own coupling (Kc T^2 / Mp > 4): refused, naming Kc */
    {
        mw_param_error pe;
        r.Mp = 1e-4;
        memset(&pe, 0, sizeof pe);
        CHECK_EQ_INT(mw_gate_run_renderer(&dev, envs, 4, &loop, &r, 0.0, &g, &pe), MW_EINVAL);
        CHECK(pe.field && !strcmp(pe.field, "Kc"));
    }
}

int main(void)
{
    test_wall();
    test_wall_reset();
    test_indirect();
    test_indirect_rest();
    test_saturation_fault();
    test_validation();
    test_gate();
    return check_report("test_law_renderer");
}
