/* SPDX-License-Identifier: BSD-3-Clause */
/* law_n_timing.c: time per sample of the n-axis law (law_n.h) at n = m = 3,
 * mw_law_n_step with the Jacobian given each step (x = J q_q inside, tau =
 * J^T F), next to three mw_law_step calls on the same three Cartesian
 * positions (the 1-DOF law three times, no mapping), alternating within each
 * round on the same input: three quantized sinusoids (2, 3, 5 Hz, 20 mm,
 * delta = 52.5 um, T = 1 ms) and a Jacobian that changes every sample (one
 * of 64 precomputed, so its cost is the law's, not the kinematics').
 * Usage: law_n_timing [samples [reps]]. Prints one JSON object:
 * {"samples", "reps", "law_n3": [ns per sample...], "three_law": [...]}. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "mwidth.h"
#include "print_json.h"

#define MAX_REPS 101
#define NJ 64

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void run_n(mw_law_n *ln, double Js[][9], const double *q, size_t len, double *tau, double *sink)
{
    size_t i;
    for (i = 0; i < len; i++) {
        mw_law_n_step(ln, Js[i % NJ], &q[3 * i], NULL, tau);
        *sink += tau[0];
    }
}

static void run_3(mw_law *one, const double *x, size_t len, double *sink)
{
    size_t i;
    for (i = 0; i < len; i++) {
        *sink += mw_law_step(&one[0], x[3 * i]);
        *sink += mw_law_step(&one[1], x[3 * i + 1]);
        *sink += mw_law_step(&one[2], x[3 * i + 2]);
    }
}

int main(int argc, char **argv)
{
    size_t len = argc > 1 ? (size_t)atol(argv[1]) : 200000, i;
    int reps = argc > 2 ? atoi(argv[2]) : 101, r, k;
    double T = 1e-3, delta = 52.5e-6, sink = 0.0;
    double t_n[MAX_REPS], t_3[MAX_REPS], Js[NJ][9];
    double *q, *x;
    mw_law_config cfg;
    mw_law ch[3], one[3];
    mw_law_n ln;
    if (reps > MAX_REPS)
        reps = MAX_REPS;
    q = malloc(3 * len * sizeof *q);
    x = malloc(3 * len * sizeof *x);
    if (!q || !x)
        return 1;
    for (k = 0; k < NJ; k++)            /* near the identity, as a Jacobian in m/rad scaled */
        for (i = 0; i < 9; i++)
            Js[k][i] = (i % 4 == 0 ? 1.0 : 0.0) + 0.1 * sin(0.7 * (double)k + (double)i);
    for (i = 0; i < len; i++) {
        const double *J = Js[i % NJ];
        for (k = 0; k < 3; k++) {
            double v = 0.02 * sin(2.0 * 3.14159265358979 * (2.0 + k + (k == 2)) * (double)i * T);
            q[3 * i + k] = delta * floor(v / delta);
        }
        for (k = 0; k < 3; k++)
            x[3 * i + k] = (J[3 * k] * q[3 * i] + J[3 * k + 1] * q[3 * i + 1]) + J[3 * k + 2] * q[3 * i + 2];
    }
    mw_law_config_default(&cfg);
    cfg.M = 0.5;
    cfg.n = 3;
    cfg.F_max = 1e3;
    for (r = -2; r < reps; r++) {        /* two warm-up rounds */
        double t0, t1, t2, dn, d3, tau[3];
        if (mw_law_n_init(&ln, ch, 3, 3, &cfg, NULL) != MW_OK)
            return 1;
        for (k = 0; k < 3; k++)
            mw_law_init(&one[k], &cfg, NULL);
        /* the order alternates from round to round: neither always runs first */
        if (r % 2 == 0) {
            t0 = now_ns();
            run_n(&ln, Js, q, len, tau, &sink);
            t1 = now_ns();
            run_3(one, x, len, &sink);
            t2 = now_ns();
            dn = t1 - t0;
            d3 = t2 - t1;
        } else {
            t0 = now_ns();
            run_3(one, x, len, &sink);
            t1 = now_ns();
            run_n(&ln, Js, q, len, tau, &sink);
            t2 = now_ns();
            d3 = t1 - t0;
            dn = t2 - t1;
        }
        if (r >= 0) {
            t_n[r] = dn / (double)len;
            t_3[r] = d3 / (double)len;
        }
    }
    printf("{\"samples\": %zu, \"reps\": %d, \"sink\": %.3g, ", len, reps, sink);
    print_list("law_n3", t_n, reps, 0);
    print_list("three_law", t_3, reps, 1);
    printf("}\n");
    free(q);
    free(x);
    return 0;
}
