/* experiment.c: impulse, chirp and M-sweep on the loop (experiment.h). */
#include "experiment.h"

#include <math.h>
#include <stdio.h>

#define PI 3.14159265358979323846

int mw_exp_init(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, double delta_m,
                char *msg, size_t msglen)
{
    mw_law_config u = *lc;
    mw_param_error err;
    double l1;
    char line[160];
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
    e->growth = cfg->sweep_growth;
    e->n_dwell = (uint64_t)(cfg->sweep_dwell_s / lc->T + 0.5);
    e->n_pulse = (uint64_t)(cfg->exp_width_s / lc->T + 0.5);
    if (e->n_pulse < 1)
        e->n_pulse = 1;
    e->k0 = 0;
    e->p1 = e->p2 = 0;
    e->finished = e->unstable = 0;
    e->M_unstable = NAN;
    e->M_last_stable = NAN;
    e->steps = 0;
    e->a_floor = 0;
    if (e->mode != MW_EXP_SWEEP)
        return 0;
    if (e->n_dwell < 4 * e->n_pulse) {
        snprintf(msg, msglen, "experiment.sweep_dwell_s must be at least 4 impulse widths (%g s)",
                 4 * e->n_pulse * lc->T);
        return -1;
    }
    u.M = 1.0;
    u.F_max = 1e12;
    if (mw_law_init(&e->unit, &u, &err) ||
        mw_norm_l1(lc->T, lc->w0 > 0 ? lc->w0 : 2 * PI * lc->f0, lc->n, &l1, &err)) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "experiment: %s", line);
        return -1;
    }
    e->a_floor = l1 * delta_m / 2.0;   /* eq. (36): worst-case noise acceleration */
    return 0;
}

double mw_exp_step(mw_exp *e, uint64_t k, double x_m, int *set_M, double *M_new)
{
    double t = (double)k * e->T, a, tp;
    uint64_t j;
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
        a = fabs(mw_law_step(&e->unit, x_m));
        j = k - e->k0;
        if (k == 0 || j >= e->n_dwell) {
            if (k) {
                e->steps++;
                if (e->p2 > e->growth * e->p1 && e->p2 > e->a_floor) {
                    e->unstable = 1;
                    e->M_unstable = e->M;
                    e->finished = 1;
                    return 0.0;
                }
                e->M_last_stable = e->M;
                if ((e->M_step > 0 && e->M + e->M_step > e->M_stop + 1e-12) ||
                    (e->M_step < 0 && e->M + e->M_step < e->M_stop - 1e-12)) {
                    e->finished = 1;
                    return 0.0;
                }
                e->M += e->M_step;
            }
            e->k0 = k;
            j = 0;
            e->p1 = e->p2 = 0;
            *set_M = 1;
            *M_new = e->M;
        }
        if (j >= 2 * e->n_pulse && j < e->n_dwell / 2) {
            if (a > e->p1)
                e->p1 = a;
        } else if (j >= e->n_dwell / 2) {
            if (a > e->p2)
                e->p2 = a;
            if (e->p2 > e->growth * e->p1 && e->p2 > e->a_floor) {
                /* growing: stop now rather than at the end of the dwell */
                e->steps++;
                e->unstable = 1;
                e->M_unstable = e->M;
                e->finished = 1;
                return 0.0;
            }
        }
        return j < e->n_pulse ? e->A : 0.0;
    default:
        return 0.0;
    }
}
