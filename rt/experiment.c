/* SPDX-License-Identifier: BSD-3-Clause */
/* experiment.c: impulse, chirp and M-sweep on the loop (experiment.h). */
#include "experiment.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define PI 3.14159265358979323846

int mw_exp_init(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, double delta_m,
                char *msg, size_t msglen)
{
    mw_monitor_config mc;
    mw_param_error err;
    char line[160];
    size_t len;
    uint64_t w, nwin;
    e->mode = cfg->experiment;
    e->T = lc->T;
    e->A = cfg->exp_amplitude;
    e->t0 = cfg->exp_start_s;
    e->width = cfg->exp_width_s;
    e->f1 = cfg->chirp_f1;
    e->f2 = cfg->chirp_f2;
    e->dur = cfg->chirp_duration_s;
    e->M = cfg->sweep_M_start;
    e->M_stop = cfg->sweep_M_stop;
    e->M_step = cfg->sweep_M_stop >= cfg->sweep_M_start ? cfg->sweep_M_step : -cfg->sweep_M_step;
    e->n_pulse = (uint64_t)(cfg->exp_width_s / lc->T + 0.5);
    if (e->n_pulse < 1)
        e->n_pulse = 1;
    e->k0 = 0;
    e->finished = e->unstable = 0;
    e->why = MW_WHY_NONE;
    e->M_unstable = NAN;
    e->M_last_stable = NAN;
    e->steps = 0;
    e->span = NULL;
    e->n_dwell = 0;
    if (e->mode != MW_EXP_SWEEP)
        return 0;
    mw_monitor_config_default(&mc);
    mc.det.window_s = cfg->sweep_window_s;
    mc.det.growth = cfg->sweep_growth;
    mc.det.quantum = delta_m;
    len = mw_monitor_work_len(&mc, lc->T);
    w = (uint64_t)(cfg->sweep_window_s / lc->T + 0.5);
    nwin = (uint64_t)(cfg->sweep_dwell_s / lc->T + 0.5) > e->n_pulse
           ? ((uint64_t)(cfg->sweep_dwell_s / lc->T + 0.5) - e->n_pulse) / (w ? w : 1) : 0;
    if (len == 0 || w < 2 || nwin < 2) {
        snprintf(msg, msglen, "experiment.sweep_dwell_s (%g s) must hold the impulse (%g s) and two "
                 "windows of experiment.sweep_window_s (%g s)", cfg->sweep_dwell_s,
                 (double)e->n_pulse * lc->T, cfg->sweep_window_s);
        return -1;
    }
    e->n_dwell = e->n_pulse + nwin * w;
    e->span = malloc(len * sizeof *e->span);
    if (!e->span) {
        snprintf(msg, msglen, "experiment: out of memory");
        return -1;
    }
    if (mw_monitor_init(&e->mon, &mc, lc->T, e->span, len, &err)) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "experiment: %s", line);
        mw_exp_release(e);
        return -1;
    }
    return 0;
}

void mw_exp_release(mw_exp *e)
{
    free(e->span);
    e->span = NULL;
}

double mw_exp_step(mw_exp *e, uint64_t k, double x_m, int *set_M, double *M_new)
{
    double t = (double)k * e->T, tp;
    (void)x_m;
    *set_M = 0;
    switch (e->mode) {
    case MW_EXP_IMPULSE:
        return (t >= e->t0 - 0.5 * e->T && k < (uint64_t)(e->t0 / e->T + 0.5) + e->n_pulse) ? e->A : 0.0;
    case MW_EXP_CHIRP:
        tp = t - e->t0;
        if (tp < 0)
            return 0.0;
        if (tp >= e->dur) {
            e->finished = 1;
            return 0.0;
        }
        return e->A * sin(2 * PI * (e->f1 * tp + (e->f2 - e->f1) * tp * tp / (2 * e->dur)));
    case MW_EXP_SWEEP:
        if (k == 0 || k - e->k0 >= e->n_dwell) {
            if (k) {                  /* a dwell ended without an unstable window */
                e->steps++;
                e->M_last_stable = e->M;
                if ((e->M_step > 0 && e->M + e->M_step > e->M_stop + 1e-12) ||
                    (e->M_step < 0 && e->M + e->M_step < e->M_stop - 1e-12)) {
                    e->finished = 1;
                    return 0.0;
                }
                e->M += e->M_step;
            }
            e->k0 = k;
            mw_monitor_restart(&e->mon);
            *set_M = 1;
            *M_new = e->M;
        }
        return k - e->k0 < e->n_pulse ? e->A : 0.0;
    default:
        return 0.0;
    }
}

void mw_exp_observe(mw_exp *e, uint64_t k, double x_m, double F_N, int saturated)
{
    if (e->mode != MW_EXP_SWEEP || e->finished || k - e->k0 < e->n_pulse)
        return;
    if (mw_monitor_step(&e->mon, x_m, F_N, saturated) == MW_RESP_UNSTABLE) {
        e->steps++;
        e->unstable = 1;
        e->why = e->mon.why;
        e->M_unstable = e->M;
        e->finished = 1;
    }
}
