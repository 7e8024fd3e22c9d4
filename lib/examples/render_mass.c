/* SPDX-License-Identifier: BSD-3-Clause */
/* render_mass.c: embedding libmwidth in a controller. The law lives in static
 * storage (no heap); each 1 kHz tick turns the encoder count into a force.
 * Build against an installed libmwidth:
 *     cc render_mass.c $(pkg-config --cflags --libs mwidth) -o render_mass
 * Here a free 94 g mass is pushed by 0.1 N and the law adds M = 0.2 kg; the
 * program prints the force at a few ticks and exits 0 if all was well. */
#include <stdio.h>
#include <math.h>
#include <mwidth.h>

static mw_law law;                    /* static: works on a heap-less target */

int main(void)
{
    const double T = 1e-3, delta = 52.5e-6, m = 0.094, F_ext = 0.1;
    double x = 0.0, v = 0.0, F = 0.0;
    mw_law_config cfg;
    mw_param_error err;
    int k;

    mw_law_config_default(&cfg);
    cfg.M = 0.2;                      /* kg */
    cfg.n = 2;
    cfg.f0 = 25.0;                    /* Hz */
    cfg.T = T;                        /* s */
    cfg.F_max = 5.0;                  /* N */
    if (mw_law_init(&law, &cfg, &err) != MW_OK) {
        char msg[160];
        mw_param_error_format(&err, msg, sizeof msg);
        fprintf(stderr, "render_mass: %s\n", msg);
        return 1;
    }
    mw_law_reset(&law, 0.0);          /* device at rest at 0: first force is 0 N */
    for (k = 0; k < 1000; k++) {
        int32_t counts;
        double xq;
        if (mw_quantize_counts(x, delta, &counts) != MW_OK)
            return 1;
        xq = counts * delta;
        F = mw_law_step(&law, xq);    /* N */
        /* crude plant for the example: semi-implicit Euler, opposing force -F */
        v += T * (F_ext - F) / m;
        x += T * v;
        if (k % 250 == 0)
            printf("t = %.3f s  x = %.6f m  F = %+.4f N\n", k * T, x, F);
    }
    printf("libmwidth %s: status 0x%x\n", mw_version(), mw_law_status(&law));
    return mw_law_status(&law) & MW_LAW_FAULT ? 1 : 0;
}
