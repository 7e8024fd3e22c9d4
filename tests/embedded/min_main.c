/* SPDX-License-Identifier: BSD-3-Clause */
/* min_main.c: the smallest firmware that renders a mass: mw_law_init,
 * mw_law_reset and mw_law_step on a law in static storage. Its size less
 * null_main.c's is what the law costs in flash, the compiler's run-time
 * helpers and newlib's exp/expm1 included (bench-embedded reports it). */
#include "mwidth/law.h"
#include "target.h"

static mw_law law;
static volatile double encoder_m;   /* stands in for the encoder and the amplifier */
static volatile double force_n;

int main(void)
{
    mw_law_config cfg;
    int k;
    mw_law_config_default(&cfg);
    cfg.M = 0.2;
    if (mw_law_init(&law, &cfg, NULL) != MW_OK)
        return 1;
    mw_law_reset(&law, encoder_m);
    for (k = 0; k < 1000; k++)
        force_n = mw_law_step(&law, encoder_m);
    return 0;
}
