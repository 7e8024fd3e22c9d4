/* SPDX-License-Identifier: BSD-3-Clause */
/* backend_sim.c: the default backend, the library's hybrid plant simulator
 * (lib/include/mwidth/plant.h): the configured device coupled to sim.env,
 * advanced by one period T under zero-order hold of F_act on every
 * write_force(), encoder counts floor(x/delta). Lock-step with the loop, so it
 * runs out of the box on any machine. The amplifier flag gates the force:
 * with the amplifier off the plant sees 0 N. The simulated device has all of
 * a sample's fields: its own frame counter, a clock advanced by T per period
 * and an output stage whose state (the last command's amplifier flag) it
 * reports, as a real device does one frame after the command. */
#include "backend.h"
#include "mwidth.h"
#include "mwidth/plant.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

struct mw_dev {
    mw_plant plant;
    uint16_t seq;
    uint32_t t_us;
    uint32_t period_us;
    int      amp_on;       /* the output stage: the last command's amplifier flag */
    int      diverged;
};

int mw_rt_device(const mw_rt_config *cfg, mw_device *dev, char *msg, size_t msglen);

static int sim_open(mw_dev **out, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    mw_plant_config pc;
    mw_param_error err;
    char line[160];
    mw_dev *d;
    int rc;
    *out = NULL;
    mw_plant_config_default(&pc);
    rc = mw_rt_device(cfg, &pc.dev, msg, msglen);
    if (rc)
        return rc;
    if (mw_env_preset(cfg->sim_env, &pc.env)) {
        snprintf(msg, msglen, "sim.env: unknown environment preset \"%s\"", cfg->sim_env);
        return MW_EINVAL;
    }
    pc.T = cfg->period_us * 1e-6;
    pc.F_act_max = cfg->force_limit;
    d = calloc(1, sizeof *d);
    if (!d) {
        snprintf(msg, msglen, "sim: out of memory");
        return MW_ENOMEM;
    }
    rc = mw_plant_init(&d->plant, &pc, &err);
    if (rc) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "sim: plant: %s", line);
        free(d);
        return rc;
    }
    mw_plant_reset(&d->plant, cfg->sim_x0, 0.0);
    d->period_us = (uint32_t)cfg->period_us;
    *out = d;
    return MW_OK;
}

static void sim_close(mw_dev *d)
{
    free(d);
}

static int sim_read(mw_dev *d, mw_sample *s)
{
    if (d->diverged)
        return MW_EIO;
    s->seq = ++d->seq;
    s->counts = mw_plant_counts(&d->plant);
    s->t_us = d->t_us;
    s->flags = d->amp_on ? MW_SAMPLE_AMP_ENABLED : 0;
    return MW_OK;
}

static int sim_write(mw_dev *d, double F_act_N, int amp_on)
{
    int rc = mw_plant_advance(&d->plant, amp_on ? F_act_N : 0.0, 0.0);
    d->amp_on = amp_on != 0;
    d->t_us += d->period_us;
    if (rc < 0) {
        d->diverged = 1;
        return rc;
    }
    return MW_OK;
}

static const char *sim_error(mw_dev *d)
{
    return d && d->diverged ? "simulation diverged" : "no error";
}

const struct mw_backend mw_backend_sim = {
    "sim", "the library's plant simulator, lock-step with the loop (default)",
    MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    sim_open, sim_close, sim_read, sim_write, sim_error
};
