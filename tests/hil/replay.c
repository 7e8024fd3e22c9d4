/* SPDX-License-Identifier: BSD-3-Clause */
/* replay.c: the host library's force law on the counts the firmware reports,
 * for the on-device-law check of tests/hil/run_hil.py. Reads one line
 *     M n f0 T_us F_max delta
 * then one encoder count per line; for each count writes the commanded
 * F_act in uN, mw_force_to_un(-F) with F = mw_law_step(counts * delta), as
 * the firmware computes it (eq. 4, the eq. 40 sign; rt/frame.h's rounding).
 * The law is initialised as the firmware does (mw_law_init, cascade of n
 * sections at f0, unprimed). Exit 2 with one line on bad input. */
#include <stdio.h>
#include <stdlib.h>
#include "mwidth/law.h"
#include "frame.h"

int main(void)
{
    mw_law_config cfg;
    mw_law law;
    mw_param_error err;
    double delta;
    long c, T_us;
    mw_law_config_default(&cfg);
    if (scanf("%lf %d %lf %ld %lf %lf", &cfg.M, &cfg.n, &cfg.f0, &T_us, &cfg.F_max, &delta) != 6) {
        fprintf(stderr, "replay: first line must be: M n f0 T_us F_max delta\n");
        return 2;
    }
    cfg.T = (double)T_us * 1e-6;   /* as the firmware converts PARAM's T_us */
    if (mw_law_init(&law, &cfg, &err) != MW_OK) {
        fprintf(stderr, "replay: law refused: %s\n", err.field ? err.field : "?");
        return 2;
    }
    while (scanf("%ld", &c) == 1)
        printf("%ld\n", (long)mw_force_to_un(-mw_law_step(&law, (double)c * delta)));
    return 0;
}
