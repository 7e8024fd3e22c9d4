/* SPDX-License-Identifier: BSD-3-Clause */
/* filter_timing.c: time per sample of the force law F = M H(z) D(z) x_q (eq. 4)
 * with H a second-order Butterworth (mw_filter, 25 Hz at T = 1 ms), computed
 * law-style -- the law's structure (mw_law_run: a local copy of the state,
 * D(z) of eq. 2, the filter through the inline kernel mw__filter_step of
 * lib/core/filter_step.h with its kind and sections read at run time, times M,
 * the law's saturation and fault test) -- next to a bare biquad recurrence:
 * the same arithmetic with the coefficients and the state in local variables,
 * one section fixed at compile time. Also the cascade n = 2 both ways, and the
 * exported mw_filter_step called per sample. Both variants of each pair are
 * compiled in this one file with the same flags and timed alternately on the
 * same input (a quantized 2 Hz sinusoid of 20 mm, delta = 52.5 um); their
 * forces must agree bit for bit (exit 1 otherwise).
 *
 * The law-style loop comes twice: with the kind and section count read at run
 * time ("law", "law_cascade") and, as mw_law_run does for n today, with one
 * case per (kind, count) fixed at compile time ("law_fixed",
 * "law_fixed_cascade").
 *
 * Usage: filter_timing [samples [reps]]. Prints one JSON object of ns per
 * sample for every repetition: "law", "law_fixed", "bare" (butter 2),
 * "law_cascade", "law_fixed_cascade", "bare_cascade" (cascade n = 2),
 * "lib_step" (butter 2, mw_filter_step called per sample). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "mwidth.h"
#include "filter_step.h"
#include "print_json.h"

#define MAX_REPS 201

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* what mw_law holds, with an mw_filter in place of mw_lowpass */
typedef struct lawlike {
    double M, F_max, x1, x2, inv_T2;
    mw_filter f;
    mw_filter_state s;
    unsigned status;
    unsigned long long saturations;
} lawlike;

/* law.c's law_fast with the filter step of filter_step.h; cascade < 0: kind
 * and sections read from the filter at run time, else fixed by the caller */
static inline double law_fast(lawlike *l, double x, int cascade, int n)
{
    double acc = ((x - l->x1) - (l->x1 - l->x2)) * l->inv_T2, f;
    l->x2 = l->x1;
    l->x1 = x;
    f = l->M * (cascade < 0 ? mw__filter_step(&l->f, &l->s, acc)
                            : mw__filter_step_n(&l->f, &l->s, acc, cascade, n));
    if (fabs(f) <= l->F_max) {
        l->status = 0u;
        return f;
    }
    if (!isfinite(f)) {
        l->status = 2u;
        return 0.0;
    }
    l->status = 1u;
    l->saturations++;
    return f > 0.0 ? l->F_max : -l->F_max;
}

/* mw_law_run's loop: a local copy, stop at a fault */
static void law_run(lawlike *law, const double *x, double *F, size_t len)
{
    lawlike s = *law;
    size_t i;
    for (i = 0; i < len; i++) {
        F[i] = law_fast(&s, x[i], -1, 0);
        if (s.status > 1u)
            break;
    }
    *law = s;
}

/* mw_law_run as law.c writes it: one case per (kind, count), fixed at
 * compile time, so the sections unroll and the state stays in registers */
#define RUN_CASE(C, N) \
    case 2 * (N) + (C): \
        for (i = 0; i < len; i++) { \
            F[i] = law_fast(&s, x[i], C, N); \
            if (s.status > 1u) \
                break; \
        } \
        break;

static void law_run_fixed(lawlike *law, const double *x, double *F, size_t len)
{
    lawlike s = *law;
    size_t i = 0;
    int cascade = s.f.kind == MW_FILTER_CASCADE;
    switch (2 * (cascade ? s.f.order : s.f.n_sections) + cascade) {
        RUN_CASE(1, 0) RUN_CASE(1, 1) RUN_CASE(1, 2) RUN_CASE(1, 3) RUN_CASE(1, 4)
        RUN_CASE(1, 5) RUN_CASE(1, 6) RUN_CASE(1, 7) RUN_CASE(1, 8)
        RUN_CASE(0, 1) RUN_CASE(0, 2) RUN_CASE(0, 3) RUN_CASE(0, 4)
        default:
            s.status = 2u;
            break;
    }
    *law = s;
}

static void lib_step_run(lawlike *law, const double *x, double *F, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++) {
        double acc = ((x[i] - law->x1) - (law->x1 - law->x2)) * law->inv_T2, f;
        law->x2 = law->x1;
        law->x1 = x[i];
        f = law->M * mw_filter_step(&law->f, &law->s, acc);
        F[i] = f > law->F_max ? law->F_max : (f < -law->F_max ? -law->F_max : f);
    }
}

typedef struct bare_cfg { double M, F_max, inv_T2, c[6], a, b; } bare_cfg;

/* one biquad, direct form II transposed, everything in locals */
static void bare_biquad(const bare_cfg *c, const double *x, double *F, size_t len)
{
    double x1 = x[0], x2 = x[0], z1 = 0.0, z2 = 0.0;
    const double b0 = c->c[0], b1 = c->c[1], b2 = c->c[2], a1 = c->c[4], a2 = c->c[5];
    const double M = c->M, k = c->inv_T2, Fm = c->F_max;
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

/* two first-order sections of eq. 3, everything in locals */
static void bare_cascade2(const bare_cfg *c, const double *x, double *F, size_t len)
{
    double x1 = x[0], x2 = x[0], y0 = 0.0, y1 = 0.0;
    const double a = c->a, b = c->b, M = c->M, k = c->inv_T2, Fm = c->F_max;
    size_t i;
    for (i = 0; i < len; i++) {
        double u = ((x[i] - x1) - (x1 - x2)) * k, f;
        x2 = x1; x1 = x[i];
        y0 = a * y0 + b * u;
        y1 = a * y1 + b * y0;
        f = M * y1;
        F[i] = f > Fm ? Fm : (f < -Fm ? -Fm : f);
    }
}

static void prime(lawlike *l, const mw_filter *f, double x0)
{
    memset(l, 0, sizeof *l);
    l->M = 0.3;
    l->F_max = 10.0;
    l->inv_T2 = 1.0 / (1e-3 * 1e-3);
    l->x1 = l->x2 = x0;
    l->f = *f;
    mw_filter_reset(f, &l->s, 0.0);
}

int main(int argc, char **argv)
{
    size_t len = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 200000;
    int reps = argc > 2 ? atoi(argv[2]) : 51, r;
    double *x = malloc(len * sizeof *x), *F = malloc(len * sizeof *F), *G = malloc(len * sizeof *G);
    static double t_law[MAX_REPS], t_bare[MAX_REPS], t_lc[MAX_REPS], t_bc[MAX_REPS], t_lib[MAX_REPS];
    static double t_fix[MAX_REPS], t_fixc[MAX_REPS];
    double T = 1e-3, delta = 52.5e-6;
    mw_filter fb, fc;
    bare_cfg bc;
    lawlike l;
    size_t i;
    if (!x || !F || !G || len < 16 || reps < 1 || reps > MAX_REPS) {
        fprintf(stderr, "usage: filter_timing [samples >= 16 [reps 1..%d]]\n", MAX_REPS);
        return 2;
    }
    for (i = 0; i < len; i++)
        x[i] = delta * floor(0.02 * sin(2.0 * 3.14159265358979323846 * 2.0 * (double)i * T) / delta);
    if (mw_filter_init(&fb, MW_FILTER_BUTTER, 2, 25.0, 0.0, T, NULL) != MW_OK
        || mw_filter_init(&fc, MW_FILTER_CASCADE, 2, 25.0, 0.0, T, NULL) != MW_OK)
        return 2;
    bc.M = 0.3; bc.F_max = 10.0; bc.inv_T2 = 1.0 / (T * T);
    memcpy(bc.c, fb.sos[0], sizeof bc.c);
    bc.a = fc.a; bc.b = fc.b;

    /* the same forces, bit for bit, before any timing */
    prime(&l, &fb, x[0]); law_run(&l, x, F, len); bare_biquad(&bc, x, G, len);
    if (memcmp(F, G, len * sizeof *F) != 0) { fprintf(stderr, "butter: law-style != bare\n"); return 1; }
    prime(&l, &fb, x[0]); lib_step_run(&l, x, F, len);
    if (memcmp(F, G, len * sizeof *F) != 0) { fprintf(stderr, "butter: mw_filter_step != bare\n"); return 1; }
    prime(&l, &fb, x[0]); law_run_fixed(&l, x, F, len);
    if (memcmp(F, G, len * sizeof *F) != 0) { fprintf(stderr, "butter: law-style fixed != bare\n"); return 1; }
    prime(&l, &fc, x[0]); law_run(&l, x, F, len); bare_cascade2(&bc, x, G, len);
    if (memcmp(F, G, len * sizeof *F) != 0) { fprintf(stderr, "cascade: law-style != bare\n"); return 1; }
    prime(&l, &fc, x[0]); law_run_fixed(&l, x, F, len);
    if (memcmp(F, G, len * sizeof *F) != 0) { fprintf(stderr, "cascade: law-style fixed != bare\n"); return 1; }

    for (r = -1; r < reps; r++) {   /* r = -1: warm-up */
        double t0;
        prime(&l, &fb, x[0]);
        t0 = now_ns(); law_run(&l, x, F, len); t0 = now_ns() - t0;
        if (r >= 0) t_law[r] = t0 / (double)len;
        t0 = now_ns(); bare_biquad(&bc, x, G, len); t0 = now_ns() - t0;
        if (r >= 0) t_bare[r] = t0 / (double)len;
        prime(&l, &fc, x[0]);
        t0 = now_ns(); law_run(&l, x, F, len); t0 = now_ns() - t0;
        if (r >= 0) t_lc[r] = t0 / (double)len;
        t0 = now_ns(); bare_cascade2(&bc, x, G, len); t0 = now_ns() - t0;
        if (r >= 0) t_bc[r] = t0 / (double)len;
        prime(&l, &fb, x[0]);
        t0 = now_ns(); lib_step_run(&l, x, F, len); t0 = now_ns() - t0;
        if (r >= 0) t_lib[r] = t0 / (double)len;
        prime(&l, &fb, x[0]);
        t0 = now_ns(); law_run_fixed(&l, x, F, len); t0 = now_ns() - t0;
        if (r >= 0) t_fix[r] = t0 / (double)len;
        prime(&l, &fc, x[0]);
        t0 = now_ns(); law_run_fixed(&l, x, F, len); t0 = now_ns() - t0;
        if (r >= 0) t_fixc[r] = t0 / (double)len;
    }
    printf("{\"samples\": %zu, \"reps\": %d, ", len, reps);
    print_list("law", t_law, reps, 0);
    print_list("bare", t_bare, reps, 0);
    print_list("law_cascade", t_lc, reps, 0);
    print_list("bare_cascade", t_bc, reps, 0);
    print_list("lib_step", t_lib, reps, 0);
    print_list("law_fixed", t_fix, reps, 0);
    print_list("law_fixed_cascade", t_fixc, reps, 1);
    printf("}\n");
    free(x); free(F); free(G);
    return 0;
}
