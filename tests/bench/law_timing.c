/* SPDX-License-Identifier: BSD-3-Clause */
/* law_timing.c: time per sample of the force law F = M H(z)^n D(z) x_q (eq. 4)
 * through the library's mw_law_step, next to a bare hand-written recurrence of
 * the same arithmetic (eq. 2: second back-difference over T^2; eq. 3: n
 * first-order sections y = a y + (1-a) u; times M; clipped at +-F_max) with its
 * state in local variables and n fixed at compile time: the physical limit of
 * this machine for that arithmetic. Both are compiled in the same build with the
 * same flags and timed alternately on the same input, a quantized 2 Hz
 * sinusoid of 20 mm amplitude (delta = 52.5 um, T = 1 ms).
 *
 * At rest: the same law on a device that moves one count and then rests
 * (x_q = 0, then delta for ever). Without a flush the filter state decays
 * into subnormal numbers after about 4500 samples and stays there, and every
 * sample would take the processor's slow subnormal path; "law_rest" and
 * "run_rest" time that input in the same rounds as the moving one; after the
 * rest, the law's filter state and the last force must be exactly 0.0
 * ("rest_state_zero": 1, checked outside the timing for both mw_law_step and
 * mw_law_run; 0 otherwise, which the bench reports as a failed row).
 * "bare_rest" times the bare recurrence (no flush) on the same rest input:
 * its state sinks into subnormals and stays there ("bare_rest_subnormal": 1
 * when its last force is subnormal), so bare_rest / bare is this CPU's
 * subnormal penalty, which depends on the processor (a few x on some, next
 * to nothing on others).
 *
 * Any filter (law.h: cfg.filter): the same law with a second-order
 * Butterworth (mw_filter_init, 25 Hz) next to a bare biquad recurrence (D(z),
 * one direct-form-II-transposed section with coefficients and state in
 * locals, times M, clipped), timed alternately in the same rounds.
 *
 * The renderers (law.h): the wall K + B with the mass term (n = 2) and the
 * indirect virtual coupling, each next to its bare recurrence (the same
 * arithmetic in locals, bit-identical forces), and the pure mass law (n = 2)
 * in the same rounds: members "wall2" and "indirect".
 *
 * Usage: law_timing [samples [reps]]. Prints one JSON object: for each n in
 * 0..4 the ns per sample of every repetition, for "law" (mw_law_step in a
 * loop), "run" (mw_law_run on the whole array), "bare", "law_rest" and
 * "run_rest"; and "butter2" with "law", "run" and "bare" (the biquad). The
 * moving outputs are compared: the bare recurrence must give the very same
 * forces, bit for bit (exit 1 otherwise), so both really compute the same
 * arithmetic. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "mwidth.h"
#include "print_json.h"

#define MAX_REPS 101

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

typedef struct bare_cfg { double M, a, b, inv_T2, F_max; } bare_cfg;

/* x history primed at x[0], filter state at 0: what mw_law does on its first sample */
#define BARE(N) \
static void bare_n##N(const bare_cfg *c, const double *x, double *F, size_t len) \
{ \
    double x1 = x[0], x2 = x[0], y[N + 1]; \
    const double a = c->a, b = c->b, M = c->M, k = c->inv_T2, Fm = c->F_max; \
    size_t i; \
    int j; \
    for (j = 0; j <= N; j++) y[j] = 0.0; \
    for (i = 0; i < len; i++) { \
        double u = ((x[i] - x1) - (x1 - x2)) * k, f; \
        x2 = x1; x1 = x[i]; \
        for (j = 0; j < N; j++) { u = a * y[j] + b * u; y[j] = u; } \
        f = M * u; \
        F[i] = f > Fm ? Fm : (f < -Fm ? -Fm : f); \
    } \
}
BARE(0)
BARE(1)
BARE(2)
BARE(3)
BARE(4)

/* one biquad c = b0 b1 b2 1 a1 a2, direct form II transposed as sosfilt (and
 * the law) order it, everything in locals */
static void bare_biquad(const bare_cfg *bc, const double *c, const double *x, double *F, size_t len)
{
    double x1 = x[0], x2 = x[0], z1 = 0.0, z2 = 0.0;
    const double b0 = c[0], b1 = c[1], b2 = c[2], a1 = c[4], a2 = c[5];
    const double M = bc->M, k = bc->inv_T2, Fm = bc->F_max;
    size_t i;
    for (i = 0; i < len; i++) {
        double u = ((x[i] - x1) - (x1 - x2)) * k, y, f;
        x2 = x1; x1 = x[i];
        y = b0 * u + z1;
        z1 = b1 * u - a1 * y + z2;
        z2 = b2 * u - a2 * y;
        f = M * y;
        F[i] = f > Fm ? Fm : (f < -Fm ? -Fm : f);
    }
}

/* mw_law_step and mw_law_run with a Butterworth order 2 next to the bare
 * biquad, alternating in each round; prints the "butter2" member */
static int butter2(const double *x, double *F, double *G, size_t len, int reps, double T)
{
    double t_law[MAX_REPS], t_run[MAX_REPS], t_bare[MAX_REPS];
    mw_law_config cfg;
    mw_law law;
    bare_cfg bc;
    size_t i;
    int r;
    mw_law_config_default(&cfg);
    cfg.M = 0.3; cfg.n = 0; cfg.f0 = 0.0; cfg.T = T; cfg.F_max = 5.0;
    if (mw_filter_init(&cfg.filter, MW_FILTER_BUTTER, 2, 25.0, 0.0, T, NULL) != MW_OK
        || mw_law_init(&law, &cfg, NULL) != MW_OK)
        return 1;
    bc.M = cfg.M; bc.inv_T2 = 1.0 / (T * T); bc.F_max = cfg.F_max;
    for (r = -1; r < reps; r++) {          /* r = -1: warm-up, not kept */
        double t0, t1, t2, t3;
        mw_law_init(&law, &cfg, NULL);
        t0 = now_ns();
        for (i = 0; i < len; i++)
            F[i] = mw_law_step(&law, x[i]);
        t1 = now_ns();
        bare_biquad(&bc, cfg.filter.sos[0], x, G, len);
        t2 = now_ns();
        mw_law_init(&law, &cfg, NULL);
        mw_law_run(&law, x, G, len);
        t3 = now_ns();
        if (r >= 0) {
            t_law[r] = (t1 - t0) / (double)len;
            t_bare[r] = (t2 - t1) / (double)len;
            t_run[r] = (t3 - t2) / (double)len;
        }
    }
    if (memcmp(F, G, len * sizeof *F) != 0) {
        fprintf(stderr, "butter 2: mw_law_run differs from mw_law_step\n");
        return 1;
    }
    bare_biquad(&bc, cfg.filter.sos[0], x, G, len);
    for (i = 0; i < len; i++)
        if (memcmp(&F[i], &G[i], sizeof F[i]) != 0) {
            fprintf(stderr, "butter 2: bare biquad differs at %zu: %.17g vs %.17g\n", i, G[i], F[i]);
            return 1;
        }
    printf(", \"butter2\": {");
    print_list("law", t_law, reps, 0);
    print_list("run", t_run, reps, 0);
    print_list("bare", t_bare, reps, 1);
    printf("}");
    return 0;
}

/* the wall K (x - x0) + (B/T) (x - x[k-1]) + M H^2 D x, x0 = x[0] */
static void bare_wall2(const bare_cfg *c, double K, double B_T, const double *x, double *F, size_t len)
{
    double x0 = x[0], x1 = x[0], x2 = x[0], y0 = 0.0, y1 = 0.0;
    const double a = c->a, b = c->b, M = c->M, k = c->inv_T2, Fm = c->F_max;
    size_t i;
    for (i = 0; i < len; i++) {
        double u = ((x[i] - x1) - (x1 - x2)) * k, f;
        double d = x[i] - x1;
        x2 = x1; x1 = x[i];
        u = a * y0 + b * u; y0 = u;
        u = a * y1 + b * u; y1 = u;
        f = (K * (x[i] - x0) + B_T * d) + M * u;
        F[i] = f > Fm ? Fm : (f < -Fm ? -Fm : f);
    }
}

/* renderer.h's virtual coupling, proxy at rest at x[0] */
static void bare_indirect(double Kc, double Bc, double inv_T, double T, double T_Mp, double Fm,
                          const double *x, double *F, size_t len)
{
    double xp = x[0], vp = 0.0, x1 = x[0];
    size_t i;
    for (i = 0; i < len; i++) {
        double f = Kc * (x[i] - xp) + Bc * ((x[i] - x1) * inv_T - vp);
        x1 = x[i];
        vp += T_Mp * f;
        xp += T * vp;
        F[i] = f > Fm ? Fm : (f < -Fm ? -Fm : f);
    }
}

/* one renderer (wall: 0, indirect: 1) next to its bare recurrence and the
 * pure mass law n = 2, alternating in each round; prints its member */
static int renderer(int which, const double *x, double *F, double *G, size_t len, int reps, double T)
{
    double t_law[MAX_REPS], t_run[MAX_REPS], t_bare[MAX_REPS], t_mlaw[MAX_REPS], t_mrun[MAX_REPS];
    mw_law_config cfg, mcfg;
    mw_law law;
    bare_cfg bc;
    double w0;
    size_t i;
    int r;
    mw_law_config_default(&cfg);
    cfg.M = 0.3; cfg.n = 2; cfg.f0 = 25.0; cfg.T = T; cfg.F_max = 5.0;
    mcfg = cfg;
    if (which == 0) {
        cfg.K = 150.0; cfg.B = 0.8;
    } else {
        cfg.renderer = MW_RENDERER_INDIRECT;
        cfg.Mp = 0.3; cfg.Kc = 2000.0; cfg.Bc = 1.0;
    }
    if (mw_law_init(&law, &cfg, NULL) != MW_OK || mw_cutoff_w0(cfg.f0, 0.0, T, &w0, NULL) != MW_OK)
        return 1;
    bc.M = cfg.M; bc.a = exp(-w0 * T); bc.b = -expm1(-w0 * T);
    bc.inv_T2 = 1.0 / (T * T); bc.F_max = cfg.F_max;
#define BARE_RENDERER(out) (which == 0 ? bare_wall2(&bc, cfg.K, cfg.B / T, x, out, len) \
    : bare_indirect(cfg.Kc, cfg.Bc, 1.0 / T, T, T / cfg.Mp, cfg.F_max, x, out, len))
    for (r = -1; r < reps; r++) {          /* r = -1: warm-up, not kept */
        double t0, t1, t2, t3, t4, t5;
        mw_law_init(&law, &cfg, NULL);
        t0 = now_ns();
        for (i = 0; i < len; i++)
            F[i] = mw_law_step(&law, x[i]);
        t1 = now_ns();
        BARE_RENDERER(G);
        t2 = now_ns();
        mw_law_init(&law, &cfg, NULL);
        mw_law_run(&law, x, G, len);
        t3 = now_ns();
        mw_law_init(&law, &mcfg, NULL);
        for (i = 0; i < len; i++)
            G[i] = mw_law_step(&law, x[i]);
        t4 = now_ns();
        mw_law_init(&law, &mcfg, NULL);
        mw_law_run(&law, x, G, len);
        t5 = now_ns();
        if (r >= 0) {
            t_law[r] = (t1 - t0) / (double)len;
            t_bare[r] = (t2 - t1) / (double)len;
            t_run[r] = (t3 - t2) / (double)len;
            t_mlaw[r] = (t4 - t3) / (double)len;
            t_mrun[r] = (t5 - t4) / (double)len;
        }
    }
    mw_law_init(&law, &cfg, NULL);
    mw_law_run(&law, x, G, len);
    if (memcmp(F, G, len * sizeof *F) != 0) {
        fprintf(stderr, "renderer %d: mw_law_run differs from mw_law_step\n", which);
        return 1;
    }
    BARE_RENDERER(G);
#undef BARE_RENDERER
    for (i = 0; i < len; i++)
        if (memcmp(&F[i], &G[i], sizeof F[i]) != 0) {
            fprintf(stderr, "renderer %d: bare recurrence differs at %zu: %.17g vs %.17g\n", which, i, G[i], F[i]);
            return 1;
        }
    printf(", \"%s\": {", which == 0 ? "wall2" : "indirect");
    print_list("law", t_law, reps, 0);
    print_list("run", t_run, reps, 0);
    print_list("bare", t_bare, reps, 0);
    print_list("mass_law", t_mlaw, reps, 0);
    print_list("mass_run", t_mrun, reps, 1);
    printf("}");
    return 0;
}

typedef void (*bare_fn)(const bare_cfg *, const double *, double *, size_t);

int main(int argc, char **argv)
{
    static const bare_fn bare[5] = { bare_n0, bare_n1, bare_n2, bare_n3, bare_n4 };
    size_t len = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 1000000;
    int reps = argc > 2 ? atoi(argv[2]) : 21, n, r;
    double *x = malloc(len * sizeof *x), *F = malloc(len * sizeof *F), *G = malloc(len * sizeof *G);
    double *xr = malloc(len * sizeof *xr);
    double T = 1e-3, delta = 52.5e-6, t_law[MAX_REPS], t_run[MAX_REPS], t_bare[MAX_REPS];
    double t_law_rest[MAX_REPS], t_run_rest[MAX_REPS], t_bare_rest[MAX_REPS];
    size_t i;
    if (!x || !F || !G || !xr || len < 16 || reps < 1 || reps > MAX_REPS) {
        fprintf(stderr, "usage: law_timing [samples >= 16 [reps 1..%d]]\n", MAX_REPS);
        return 2;
    }
    for (i = 0; i < len; i++) {
        double t = (double)i * T;
        x[i] = delta * floor(0.02 * sin(2.0 * 3.14159265358979323846 * 2.0 * t) / delta);
        xr[i] = i ? delta : 0.0;          /* one count step, then at rest */
    }
    /* where the filter state lies in mw_law, for the Python bench's check of ForceLaw after a rest */
    printf("{\"samples\": %zu, \"reps\": %d, \"T\": %g, \"delta\": %g, \"sizeof_law\": %zu, "
           "\"state_offset\": %zu, \"state_len\": %d, \"n\": {", len, reps, T, delta, sizeof(mw_law),
           offsetof(mw_law, s), 2 * MW_FILTER_MAX_SECTIONS);
    for (n = 0; n <= 4; n++) {
        mw_law_config cfg;
        mw_law law;
        bare_cfg bc;
        double w0;
        int rest_zero, bare_sub;
        mw_law_config_default(&cfg);
        cfg.M = 0.3; cfg.n = n; cfg.f0 = 25.0; cfg.T = T; cfg.F_max = 5.0;
        if (mw_law_init(&law, &cfg, NULL) != MW_OK || mw_cutoff_w0(cfg.f0, 0.0, T, &w0, NULL) != MW_OK)
            return 1;
        bc.M = cfg.M; bc.a = exp(-w0 * T); bc.b = -expm1(-w0 * T);
        bc.inv_T2 = 1.0 / (T * T); bc.F_max = cfg.F_max;
        for (r = -1; r < reps; r++) {          /* r = -1: warm-up, not kept */
            double t0, t1, t2, t3, t4, t5, t6;
            mw_law_init(&law, &cfg, NULL);
            t0 = now_ns();
            for (i = 0; i < len; i++)
                F[i] = mw_law_step(&law, x[i]);
            t1 = now_ns();
            bare[n](&bc, x, G, len);
            t2 = now_ns();
            mw_law_init(&law, &cfg, NULL);
            mw_law_run(&law, x, G, len);
            t3 = now_ns();
            mw_law_init(&law, &cfg, NULL);
            for (i = 0; i < len; i++)
                G[i] = mw_law_step(&law, xr[i]);
            t4 = now_ns();
            mw_law_init(&law, &cfg, NULL);
            mw_law_run(&law, xr, G, len);
            t5 = now_ns();
            bare[n](&bc, xr, G, len);
            t6 = now_ns();
            if (r >= 0) {
                t_law[r] = (t1 - t0) / (double)len;
                t_bare[r] = (t2 - t1) / (double)len;
                t_run[r] = (t3 - t2) / (double)len;
                t_law_rest[r] = (t4 - t3) / (double)len;
                t_run_rest[r] = (t5 - t4) / (double)len;
                t_bare_rest[r] = (t6 - t5) / (double)len;
            }
        }
        /* at rest: the bare recurrence's state is subnormal at the end (what
         * the flush prevents); the law's state and last force are exactly 0 */
        bare[n](&bc, xr, G, len);
        bare_sub = fpclassify(G[len - 1]) == FP_SUBNORMAL;
        rest_zero = 1;
        for (int pass = 0; pass < 2; pass++) {
            int j;
            mw_law_init(&law, &cfg, NULL);
            if (pass == 0) {
                for (i = 0; i < len; i++)
                    G[i] = mw_law_step(&law, xr[i]);
            } else {
                mw_law_run(&law, xr, G, len);
            }
            if (G[len - 1] != 0.0)
                rest_zero = 0;
            for (j = 0; j < 2 * MW_FILTER_MAX_SECTIONS; j++)
                if (law.s.s[j] != 0.0)
                    rest_zero = 0;
            if (!rest_zero)
                fprintf(stderr, "n = %d: %s at rest: state not exactly 0 (last force %.17g)\n", n,
                        pass ? "mw_law_run" : "mw_law_step", G[len - 1]);
        }
        /* the bare recurrence gives the very same forces, bit for bit */
        bare[n](&bc, x, G, len);
        for (i = 0; i < len; i++)
            if (memcmp(&F[i], &G[i], sizeof F[i]) != 0) {
                fprintf(stderr, "n = %d: bare recurrence differs at %zu: %.17g vs %.17g\n", n, i, G[i], F[i]);
                return 1;
            }
        printf("%s\"%d\": {", n ? ", " : "", n);
        print_list("law", t_law, reps, 0);
        print_list("run", t_run, reps, 0);
        print_list("bare", t_bare, reps, 0);
        print_list("law_rest", t_law_rest, reps, 0);
        print_list("run_rest", t_run_rest, reps, 0);
        print_list("bare_rest", t_bare_rest, reps, 0);
        printf("\"rest_state_zero\": %d, \"bare_rest_subnormal\": %d}", rest_zero, bare_sub);
    }
    printf("}");
    if (butter2(x, F, G, len, reps, T))
        return 1;
    if (renderer(0, x, F, G, len, reps, T) || renderer(1, x, F, G, len, reps, T))
        return 1;
    printf("}\n");
    free(x); free(F); free(G); free(xr);
    return 0;
}
