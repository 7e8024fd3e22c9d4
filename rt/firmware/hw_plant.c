/* SPDX-License-Identifier: BSD-3-Clause */
/* hw_plant.c: the virtual-plant variant's device (hw.h): the library's own
 * plant model (lib/sim/plant.c, compiled freestanding for the MCU: exact ZOH
 * integration, Karnopp Coulomb friction, the encoder quantizer floor(x/delta))
 * with the Phantom-l2 device of Table IV and no environment, the defaults of
 * mw_plant_config_default, as the host's sim backend. The amplifier enable
 * pin is still driven (board.c), so the output path is the board's. */
#include "board.h"
#include "hw.h"
#include "mwidth/plant.h"

const uint8_t hw_variant = FW_VARIANT_VIRTUAL;
const double  hw_delta_m = 52.5e-6;   /* the Phantom-l2 encoder [m/count] */

static mw_plant plant;
static double   f_act, f_ext;
static int      diverged;

int hw_init(double period_s)
{
    mw_plant_config cfg;
    mw_plant_config_default(&cfg);
    cfg.T = period_s;
    cfg.F_act_max = FW_FORCE_FULL_N;
    f_act = 0.0;
    diverged = 0;
    return mw_plant_init(&plant, &cfg, 0);
}

void hw_begin(void)
{
    /* the force held over the last period moves the plant to now */
    if (mw_plant_advance(&plant, f_act, f_ext) != MW_OK)
        diverged = 1;
}

int32_t hw_counts(void)
{
    return mw_plant_counts(&plant);
}

void hw_output(int32_t force_un, int enable)
{
    f_act = enable ? (double)force_un * 1e-6 : 0.0;
    board_amp(enable);
}

void hw_test_force_ext(double f_n)
{
    f_ext = f_n;
}

int hw_fault(void)
{
    return diverged;
}
