/* SPDX-License-Identifier: BSD-3-Clause */
/* test_analysis.c: C unit tests of the analysis API (stability.h and friends).
 * Expected values are derived here from closed forms, never from the code. */
#include <string.h>
#include "mwidth.h"
#include "check.h"

static mw_device dev_of(double m, double b)
{
    mw_device d;
    d.m = m; d.b = b; d.c = 0.0; d.delta = 1e-5;
    return d;
}

static mw_env env_of(double me, double be, double ke)
{
    mw_env e;
    e.me = me; e.be = be; e.ke = ke;
    return e;
}

static mw_loop loop_of(double T, int n, double w0, int k)
{
    mw_loop l = {0};
    l.T = T; l.n = n; l.w0 = w0; l.delay = k;
    return l;
}

/* ZOH of 1/(m s^2 + b s): G(z) = (n1 z + n0)/((z-1)(z-p)), a = b/m, p = e^{-aT},
 * n1 = (aT - 1 + p)/(m a^2), n0 = (1 - p - aT p)/(m a^2)  (Franklin et al.) */
static void test_plant_zoh(void)
{
    mw_device d = dev_of(0.2, 0.15);
    mw_env e = env_of(0.0, 0.0, 0.0);
    double num[2], den[2], T = 1e-3, a = 0.15 / 0.2, p = exp(-a * T);
    CHECK_EQ_INT(mw_plant_zoh(&d, &e, T, num, den, NULL), MW_OK);
    CHECK_CLOSE(num[1], (a * T - 1 + p) / (0.2 * a * a), 1e-9 * num[1]);
    CHECK_CLOSE(num[0], (1 - p - a * T * p) / (0.2 * a * a), 1e-9 * num[0]);
    CHECK_CLOSE(den[1], -(1 + p), 1e-15);
    CHECK_CLOSE(den[0], p, 1e-15);
    /* undamped: T^2/(2m) (z + 1)/(z - 1)^2 */
    d = dev_of(0.5, 0.0);
    CHECK_EQ_INT(mw_plant_zoh(&d, &e, T, num, den, NULL), MW_OK);
    CHECK_CLOSE(num[1], T * T / 1.0, 1e-20);
    CHECK_CLOSE(num[0], T * T / 1.0, 1e-20);
    CHECK(den[1] == -2.0 && den[0] == 1.0);
    /* spring: poles of e^{A T}: z^2 - 2 e^{-zeta wn T} cos(wd T) z + e^{-2 zeta wn T} */
    d = dev_of(0.05, 0.05); e = env_of(0.05, 1.0, 1000.0);
    CHECK_EQ_INT(mw_plant_zoh(&d, &e, T, num, den, NULL), MW_OK);
    {
        double Mt = 0.1, Bt = 1.05, K = 1000.0, sig = Bt / (2 * Mt), wd = sqrt(K / Mt - sig * sig);
        CHECK_CLOSE(den[1], -2 * exp(-sig * T) * cos(wd * T), 1e-14);
        CHECK_CLOSE(den[0], exp(-2 * sig * T), 1e-14);
        /* DC gain of G(z) equals G(0) = 1/K */
        CHECK_CLOSE((num[1] + num[0]) / (1 + den[1] + den[0]), 1.0 / K, 1e-9 / K);
    }
}

/* n = 0, no delay, uncoupled undamped device: Lbar(z) = (z+1)/(2 m z^2), and
 * 1 + M Lbar = 0 <=> 2 m z^2 + M z + M = 0. Roots on |z| = 1: z = -1 gives
 * 2m - M + M = 2m != 0 (never); complex pair with |z|^2 = M/(2m) = 1 -> M = 2m;
 * z = 1 gives 2m + 2M = 0 -> M = -m. So (M_min, M_max) = (-m, 2m), with
 * omega_star_pos from z^2 + z + 1 = 0: z = e^{+-j 2pi/3}, omega = 2pi/(3T). */
static void test_bounds_closed_form(void)
{
    mw_device d = dev_of(0.3, 0.0);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 0, 0.0, 0);
    mw_bounds b, c, p;
    int model;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
    CHECK_CLOSE(b.M_max, 0.6, 1e-12);
    CHECK_CLOSE(b.M_min, -0.3, 1e-12);
    CHECK_CLOSE(b.omega_star_pos, 2 * 3.14159265358979 / 3 / 1e-3, 1e-6);
    CHECK_CLOSE(b.omega_star_neg, 0.0, 1e-9);
    /* the two ways agree, discrete and continuous, with damping, filter, delay */
    for (model = 0; model <= 1; model++) {
        d = dev_of(0.2, 0.15); e = env_of(0.2, 5.0, 500.0); l = loop_of(1e-3, 2, 180.0, 1);
        CHECK_EQ_INT(mw_stability_bounds_crossings(&d, &e, &l, model, &c, NULL), MW_OK);
        CHECK_EQ_INT(mw_stability_bounds_poles(&d, &e, &l, model, &p, NULL), MW_OK);
        CHECK_CLOSE(c.M_max, p.M_max, 1e-6 * c.M_max);
        CHECK_CLOSE(c.M_min, p.M_min, 1e-6 * fabs(c.M_min));
        CHECK_CLOSE(c.omega_star_pos, p.omega_star_pos, 1e-4 * c.omega_star_pos);
        CHECK(c.M_min < 0.0 && c.M_max > 0.0);
    }
}

/* The closed-loop radius changes sign of (radius - 1) across the bound. */
static void test_radius(void)
{
    mw_device d = dev_of(0.2, 0.15);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 2, 2 * 3.14159265358979 * 25, 0);
    mw_bounds b;
    double r;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
    CHECK_EQ_INT(mw_closed_loop_radius(&d, &e, &l, MW_MODEL_DISCRETE, 0.99 * b.M_max, &r, NULL), MW_OK);
    CHECK(r < 1.0);
    CHECK_EQ_INT(mw_closed_loop_radius(&d, &e, &l, MW_MODEL_DISCRETE, 1.01 * b.M_max, &r, NULL), MW_OK);
    CHECK(r > 1.0);
    CHECK_EQ_INT(mw_closed_loop_radius(&d, &e, &l, MW_MODEL_DISCRETE, 1.01 * b.M_min, &r, NULL), MW_OK);
    CHECK(r > 1.0);
    /* undamped spring-mass: no stable interval */
    d = dev_of(0.2, 0.0); e = env_of(0.0, 0.0, 100.0);
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
    CHECK(b.M_min == 0.0 && b.M_max == 0.0 && isnan(b.omega_star_pos));
}

static void test_invalid(void)
{
    mw_device d = dev_of(0.2, 0.15);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 2, 150.0, 0);
    mw_bounds b;
    mw_param_error pe;
    memset(&pe, 0, sizeof pe);
    l.delay = MW_MAX_DELAY + 1;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "delay") == 0);
    l.delay = 0; l.w0 = 4000.0;   /* above pi/T */
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "w0") == 0);
    l.w0 = 150.0; l.n = 9;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "n") == 0);
    l.n = 2; l.T = NAN;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "T") == 0);
    l.T = 1e-3; e.ke = -1.0;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "ke") == 0);
    e.ke = 0.0; d.m = 0.0;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "m") == 0);
    d.m = 0.2;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 2, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "model") == 0);
    e.ke = 1e308;   /* finite, but ke T^2/(m+me) overflows the ZOH exponential */
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, 0, &b, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "ke") == 0);
}

/* eqs. 12-13: n = 0 passive range (-8bT/9, bT/2), worst cases pi/T and
 * 2 asin(sqrt(3/8))/T */
static void test_passivity(void)
{
    mw_loop l = loop_of(1e-3, 0, 0.0, 0);
    mw_passivity p;
    mw_param_error pe;
    double w = 1000.0, R, s2 = pow(sin(0.5), 2);
    CHECK_EQ_INT(mw_passivity_bounds(0.13, &l, &p, NULL), MW_OK);
    CHECK_CLOSE(p.M_max, 0.13e-3 / 2, 1e-15);
    CHECK_CLOSE(p.M_min, -8 * 0.13e-3 / 9, 1e-15);
    CHECK_CLOSE(p.m_width, p.M_max - p.M_min, 1e-18);
    CHECK_CLOSE(p.omega_pos, 3.14159265358979 / 1e-3, 1e-6);
    CHECK_CLOSE(p.omega_neg, 2 * asin(sqrt(3.0 / 8.0)) / 1e-3, 1e-3);
    /* eq. 46 at w T = 1: (1/T) s^2 (8 s^2 - 6) */
    CHECK_EQ_INT(mw_passivity_rhs(&l, &w, &R, 1, NULL), MW_OK);
    CHECK_CLOSE(R, s2 * (8 * s2 - 6) / 1e-3, 1e-9);
    CHECK_EQ_INT(mw_passivity_bounds(-0.1, &l, &p, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "b") == 0);
}

static void test_describing_function_and_limit_cycle(void)
{
    double N;
    mw_device d = dev_of(0.3, 0.0);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 0, 0.0, 0);
    mw_limit_cycle lc;
    mw_param_error pe;
    CHECK_EQ_INT(mw_describing_function(0.5, &N, NULL), MW_OK);
    CHECK_CLOSE(N, 4 / 3.14159265358979, 1e-12);               /* relay +-1/2 */
    CHECK_EQ_INT(mw_describing_function(2.0, &N, NULL), MW_OK);
    CHECK_CLOSE(N, 1 / 3.14159265358979 + sqrt(3.0) / 3.14159265358979, 1e-12);
    CHECK_EQ_INT(mw_describing_function(-1.0, &N, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "A") == 0);
    /* discrete closed form above: M_max = 2m at 2pi/(3T): A = 2M/(pi 2m) */
    CHECK_EQ_INT(mw_limit_cycle_predict(&d, &e, &l, MW_MODEL_DISCRETE, 0.3, 1e-5, &lc, NULL), MW_OK);
    CHECK(lc.exists && lc.loop_stable);
    CHECK_CLOSE(lc.A, 2 * 0.3 / (3.14159265358979 * 0.6), 1e-12);
    CHECK_CLOSE(lc.amplitude_m, lc.A * 1e-5, 1e-20);
    CHECK_CLOSE(lc.frequency_hz, 1.0 / (3 * 1e-3), 1e-6);
    CHECK_EQ_INT(mw_limit_cycle_predict(&d, &e, &l, MW_MODEL_DISCRETE, 0.7, 1e-5, &lc, NULL), MW_OK);
    CHECK(!lc.exists && !lc.loop_stable && isnan(lc.amplitude_m));
    CHECK_EQ_INT(mw_limit_cycle_predict(&d, &e, &l, MW_MODEL_DISCRETE, 0.3, 0.0, &lc, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "delta") == 0);
}

/* Lbar = (z + 1)/(2 m z^2) (pure mass, n = 0): Im = -(sin t + sin 2t)/(2m) is zero
 * inside (0, pi) only at t = 2pi/3, where Lbar = -1/(2m) and d Im/dt = 1.5/(2m) > 0.
 * At M = 0.95 M_i, N(A) = 1/0.95 has three roots: 2/(pi r) < 1, then the rise and
 * the fall of N on (1, 2) (N(1) = 2/pi, N(1.24) = 1.12, N(2) = 0.87 < r). */
static void test_every_intersection(void)
{
    mw_device d = dev_of(0.3, 0.0);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 0, 0.0, 0);
    double w[4], M[4], N, pi = 3.14159265358979323846;
    int dir[4], cnt = -1, i;
    mw_lc_branch br[8];
    mw_param_error pe;
    CHECK_EQ_INT(mw_phase_crossovers(&d, &e, &l, MW_MODEL_DISCRETE, w, M, dir, 4, &cnt, NULL), MW_OK);
    CHECK_EQ_INT(cnt, 1);
    CHECK_CLOSE(w[0], 2 * pi / 3e-3, 1e-6);
    CHECK_CLOSE(M[0], 0.6, 1e-12);
    CHECK_EQ_INT(dir[0], 1);
    CHECK_EQ_INT(mw_limit_cycles(&d, &e, &l, MW_MODEL_DISCRETE, 0.57, 1e-5, 20.0, NULL, 0, &cnt, NULL), MW_OK);
    CHECK_EQ_INT(cnt, 3);
    CHECK_EQ_INT(mw_limit_cycles(&d, &e, &l, MW_MODEL_DISCRETE, 0.57, 1e-5, 20.0, br, 8, &cnt, NULL), MW_OK);
    CHECK_EQ_INT(cnt, 3);
    CHECK_CLOSE(br[0].A, 2 * 0.95 / pi, 1e-12);
    CHECK(br[1].A > 1.0 && br[1].A < 1.24 && br[2].A > 1.24 && br[2].A < 2.0);
    for (i = 0; i < 3; i++) {
        CHECK_EQ_INT(mw_describing_function(br[i].A, &N, NULL), MW_OK);
        CHECK_CLOSE(N, 1 / 0.95, 1e-9);
        CHECK_CLOSE(br[i].frequency_hz, 1 / 3e-3, 1e-6);
        CHECK_CLOSE(br[i].amplitude_m, br[i].A * 1e-5, 1e-18);
    }
    CHECK(br[0].stable == 1 && br[1].stable == 0 && br[2].stable == 1);
    /* M of the other sign: no same-sign crossover, nothing */
    CHECK_EQ_INT(mw_limit_cycles(&d, &e, &l, MW_MODEL_DISCRETE, -0.1, 1e-5, 20.0, br, 8, &cnt, NULL), MW_OK);
    CHECK_EQ_INT(cnt, 0);
    CHECK_EQ_INT(mw_limit_cycles(&d, &e, &l, MW_MODEL_DISCRETE, 0.57, 1e-5, 0.5, br, 8, &cnt, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "A_max") == 0);
    CHECK_EQ_INT(mw_limit_cycles(&d, &e, &l, MW_MODEL_DISCRETE, 0.57, 1e-5, 20.0, NULL, 8, &cnt, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "out") == 0);
}

/* eq. 40, n = 0, continuous, no delay beyond the ZOH: Z = m s + b + M C/s,
 * C = 4 s^2/(sT + 2)^2 e^{-sT/2}, evaluated here by hand at w = 10 rad/s */
static void test_impedance(void)
{
    mw_device d = dev_of(0.2, 0.15);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1e-3, 0, 0.0, 0);
    double w = 10.0, re, im, EM, ED, T = 1e-3;
    /* C/s = 4 j w / (2 + j w T)^2 e^{-j w T/2} */
    double ph = -w * T / 2, den_re = 4 - w * w * T * T, den_im = 4 * w * T;
    double dm = den_re * den_re + den_im * den_im;
    double q_re = (0 * den_re + 4 * w * den_im) / dm, q_im = (4 * w * den_re - 0 * den_im) / dm;
    double c_re = q_re * cos(ph) - q_im * sin(ph), c_im = q_re * sin(ph) + q_im * cos(ph);
    CHECK_EQ_INT(mw_closed_loop_impedance(&d, &e, &l, MW_MODEL_CONTINUOUS, 0.5, &w, &re, &im, 1, NULL), MW_OK);
    CHECK_CLOSE(re, 0.15 + 0.5 * c_re, 1e-12);
    CHECK_CLOSE(im, 0.2 * w + 0.5 * c_im, 1e-12);
    CHECK_EQ_INT(mw_effective_mass_damping(&d, &e, &l, MW_MODEL_CONTINUOUS, 0.5, w, &EM, &ED, NULL), MW_OK);
    CHECK_CLOSE(EM, im / w, 1e-15);
    CHECK_CLOSE(ED, re, 1e-15);
    w = 0.0;
    CHECK_EQ_INT(mw_closed_loop_impedance(&d, &e, &l, MW_MODEL_CONTINUOUS, 0.5, &w, &re, &im, 1, NULL), MW_EINVAL);
}

/* Fast sampling, 4 filters, a light device: the poles at M = 0 are the plant's
 * p = e^{-b T/m}, 1 - p = 2.4e-7, and the 4-fold a = e^{-w0 T}, so the
 * open-loop radius is p exactly and 1 - radius must come out as -expm1(-bT/m)
 * (the z-domain companion matrix gave 1.000033: "nothing is stable"). */
static void test_near_z1(void)
{
    mw_device d = dev_of(5.0, 0.01);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(1.2e-4, 4, 2 * 3.14159265358979 * 5.0, 2);
    mw_bounds b, p;
    double r, want = -expm1(-0.01 / 5.0 * 1.2e-4);
    CHECK_EQ_INT(mw_closed_loop_radius(&d, &e, &l, MW_MODEL_DISCRETE, 0.0, &r, NULL), MW_OK);
    CHECK_CLOSE(1.0 - r, want, 1e-6 * want);
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
    CHECK_EQ_INT(mw_stability_bounds_poles(&d, &e, &l, MW_MODEL_DISCRETE, &p, NULL), MW_OK);
    CHECK(b.M_min < 0.0 && b.M_max > 0.0);
    CHECK_CLOSE(b.M_max, p.M_max, 1e-10 * p.M_max);
    CHECK_CLOSE(b.M_min, p.M_min, 1e-10 * fabs(p.M_min));
}

/* A fast plant pole (z ~ e^{-1300}) with 4 samples of delay at T = 0.78 s:
 * the z = -1 gain lies between two pair crossings (305.108 and 305.65 kg), so
 * a pole count past the first that skips it sees 3 unstable poles, not 2;
 * with the endpoint gains among the candidates the bound is the crossing's,
 * and equals the pole method's. */
static void test_endpoint_gain_between_crossings(void)
{
    mw_device d = dev_of(0.011638319386817971, 19.553457477138);
    mw_env e = env_of(0.0, 0.0, 0.0);
    mw_loop l = loop_of(0.7774111995399048, 1, 0.06417522950236117, 4);
    mw_bounds b, c, p;
    CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &b, NULL), MW_OK);
    CHECK_EQ_INT(mw_stability_bounds_crossings(&d, &e, &l, MW_MODEL_DISCRETE, &c, NULL), MW_OK);
    CHECK_EQ_INT(mw_stability_bounds_poles(&d, &e, &l, MW_MODEL_DISCRETE, &p, NULL), MW_OK);
    CHECK_CLOSE(b.M_max, p.M_max, 1e-12 * p.M_max);
    CHECK_CLOSE(b.M_max, c.M_max, 1e-12 * c.M_max);
    CHECK_CLOSE(b.M_min, p.M_min, 1e-12 * fabs(p.M_min));
}

/* The grid gives the single call's numbers for every element, on any number
 * of threads, and names the bad element. */
static void test_grid(void)
{
    enum { N = 100 };
    double m[N], b[N], me[N], be[N], ke[N], T[N], w0[N];
    int n[N], k[N], i, th, used;
    size_t idx;
    mw_bounds out[N], one;
    mw_bounds_grid g = {0};        /* fields added later (kind) default to zero */
    mw_param_error pe;
    for (i = 0; i < N; i++) {
        m[i] = 0.05 + 0.01 * i; b[i] = 0.1 + 0.02 * (i % 7); me[i] = (i % 3) * 0.1;
        be[i] = (i % 3) * 2.0; ke[i] = (i % 3) * 300.0; T[i] = i % 2 ? 1e-3 : 2.5e-4;
        w0[i] = 2 * 3.14159265358979 * (10.0 + i); n[i] = i % 5; k[i] = i % 3;
    }
    g.count = N; g.m = m; g.b = b; g.me = me; g.be = be; g.ke = ke; g.T = T; g.w0 = w0;
    g.n = n; g.delay = k;
    for (th = 0; th <= 3; th++) {
        CHECK_EQ_INT(mw_stability_bounds_grid(&g, MW_MODEL_DISCRETE, MW_BOUNDS_DEFAULT, th, out,
                                              &idx, &used, NULL), MW_OK);
        CHECK(used >= 1 && used <= 4 && (th == 0 || used <= th));
        for (i = 0; i < N; i++) {
            mw_device d = dev_of(m[i], b[i]);
            mw_env e = env_of(me[i], be[i], ke[i]);
            mw_loop l = loop_of(T[i], n[i], w0[i], k[i]);
            CHECK_EQ_INT(mw_stability_bounds(&d, &e, &l, MW_MODEL_DISCRETE, &one, NULL), MW_OK);
            CHECK(out[i].M_min == one.M_min && out[i].M_max == one.M_max);
        }
    }
    b[57] = -1.0;
    memset(&pe, 0, sizeof pe);
    CHECK_EQ_INT(mw_stability_bounds_grid(&g, MW_MODEL_DISCRETE, MW_BOUNDS_POLES, 0, out, &idx, &used,
                                          &pe), MW_EINVAL);
    CHECK(idx == 57 && strcmp(pe.field, "b") == 0);
    b[57] = 0.1;
    CHECK_EQ_INT(mw_stability_bounds_grid(&g, MW_MODEL_DISCRETE, 7, 0, out, NULL, NULL, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "method") == 0);
    CHECK_EQ_INT(mw_stability_bounds_grid(&g, MW_MODEL_DISCRETE, 0, -1, out, NULL, NULL, &pe), MW_EINVAL);
    CHECK(strcmp(pe.field, "threads") == 0);
    g.count = 0;
    CHECK_EQ_INT(mw_stability_bounds_grid(&g, MW_MODEL_DISCRETE, 0, 0, out, NULL, &used, NULL), MW_OK);
}

int main(void)
{
    test_near_z1();
    test_endpoint_gain_between_crossings();
    test_grid();
    test_passivity();
    test_describing_function_and_limit_cycle();
    test_every_intersection();
    test_impedance();
    test_plant_zoh();
    test_bounds_closed_form();
    test_radius();
    test_invalid();
    return check_report("test_analysis");
}
