/* SPDX-License-Identifier: BSD-3-Clause */
/* watch_timing.c: time per sample of the daemon's instability detector
 * (monitor.h, mw_watch_step) next to the force law's mw_law_step (n = 2,
 * 30 Hz cascade, M = 0.5 kg, the daemon's default filter) in the same rounds,
 * on the same input: a quantized 2 Hz sinusoid of 20 mm amplitude (delta =
 * 52.5 um, T = 1 ms) and the law's force on it, so that every rule of the
 * detector runs its reversal and window bookkeeping. The detector is
 * configured by mw_watch_config_for, as the daemon configures it; it never
 * trips on this input (checked: exit 1 otherwise).
 *
 * Usage: watch_timing [samples [reps]]. Prints one JSON object with the ns
 * per sample of every repetition for "watch" and "law". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "mwidth.h"

#define MAX_REPS 101
#define PI 3.14159265358979323846

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void print_list(const char *name, const double *v, int n, int last)
{
    int i;
    printf("  \"%s\": [", name);
    for (i = 0; i < n; i++)
        printf("%s%.4f", i ? ", " : "", v[i]);
    printf("]%s\n", last ? "" : ",");
}

int main(int argc, char **argv)
{
    size_t n = argc > 1 ? (size_t)atol(argv[1]) : 200000, i;
    int reps = argc > 2 ? atoi(argv[2]) : 21, r;
    double *x = malloc(n * sizeof *x), *F = malloc(n * sizeof *F), sink = 0.0;
    double t_watch[MAX_REPS], t_law[MAX_REPS];
    mw_law_config lc;
    mw_law law;
    mw_watch_config wc;
    mw_watch w;
    mw_device dev = { 0.094, 0.13, 0.11, 52.5e-6 };
    if (!x || !F || reps < 1 || reps > MAX_REPS)
        return 2;
    mw_law_config_default(&lc);
    lc.M = 0.5;
    lc.f0 = 30.0;
    if (mw_law_init(&law, &lc, NULL) || mw_watch_config_for(&wc, &lc, &dev, NULL))
        return 2;
    for (i = 0; i < n; i++)
        x[i] = dev.delta * floor(0.02 * sin(2 * PI * 2.0 * (double)i * 1e-3) / dev.delta);
    mw_law_reset(&law, x[0]);
    for (i = 0; i < n; i++)
        F[i] = mw_law_step(&law, x[i]);
    for (r = 0; r < reps; r++) {
        double t0 = now_ns();
        mw_watch_init(&w, &wc, NULL);
        for (i = 0; i < n; i++)
            if (mw_watch_step(&w, x[i], F[i], 0) != MW_WHY_NONE) {
                fprintf(stderr, "watch_timing: the detector tripped on a legitimate motion at %zu\n", i);
                return 1;
            }
        t_watch[r] = (now_ns() - t0) / (double)n;
        t0 = now_ns();
        mw_law_reset(&law, x[0]);
        for (i = 0; i < n; i++)
            sink += mw_law_step(&law, x[i]);
        t_law[r] = (now_ns() - t0) / (double)n;
    }
    printf("{\n  \"samples\": %zu,\n  \"reps\": %d,\n  \"sink\": %.17g,\n", n, reps, sink);
    print_list("watch", t_watch, reps, 0);
    print_list("law", t_law, reps, 1);
    printf("}\n");
    free(x);
    free(F);
    return 0;
}
