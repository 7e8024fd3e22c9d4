/* SPDX-License-Identifier: BSD-3-Clause */
/* experiment.h: the Sec. VII experiments of the M-Width paper, run on the
 * daemon's loop. Each adds an exogenous force F_exo [N] to the actuator
 * command (F_act = -F + F_exo):
 *   impulse  F_exo = A for start_s <= t < start_s + width_s
 *   chirp    F_exo = A sin(2 pi (f1 t' + (f2 - f1) t'^2 / (2 D))), t' = t - start_s in [0, D)
 *            (linear chirp f1 -> f2 over D = chirp_duration_s; 0.1 -> 5 Hz over 20 s in the paper)
 *   sweep    M stepped from sweep_M_start by sweep_M_step towards sweep_M_stop, one
 *            impulse (A, width_s) at the start of each dwell, then windows of
 *            sweep_window_s classified by the library's instability detector
 *            (monitor.h, the one mw_sweep/mw_classify use: each window against
 *            the first after the impulse, growth = sweep_growth, the encoder
 *            delta as quantum, any saturated sample is unstable). The dwell is
 *            the impulse plus a whole number (>= 2) of windows. The first
 *            UNSTABLE window stops the loop (zero force, amplifier off) and
 *            names M.
 * No allocation per cycle. */
#ifndef MW_RT_EXPERIMENT_H
#define MW_RT_EXPERIMENT_H

#include <stdint.h>
#include "config.h"
#include "mwidth.h"

typedef struct mw_exp {
    int    mode;
    double T, A, t0, width, f1, f2, dur;
    /* sweep */
    double M, M_stop, M_step;
    uint64_t n_dwell, n_pulse, k0;
    mw_monitor mon;       /* the library's detector, classify semantics */
    double *span;         /* its span memory (allocated by mw_exp_init) */
    int    finished;      /* experiment over: stop the loop */
    int    unstable;      /* sweep found an unstable M */
    mw_unstable_why why;  /* and why */
    double M_unstable, M_last_stable;
    int    steps;
} mw_exp;

/* lc: the law configuration of the loop (T, n, f0); delta [m/count]. May
 * allocate (the sweep's detector memory): release with mw_exp_release. */
int mw_exp_init(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, double delta_m,
                char *msg, size_t msglen);
void mw_exp_release(mw_exp *e);
/* Cycle k (0 at start) with quantized position x [m]: returns F_exo [N];
 * *set_M = 1 and *M_new when the sweep changes M this cycle. */
double mw_exp_step(mw_exp *e, uint64_t k, double x_m, int *set_M, double *M_new);
/* After the law's step of cycle k: its force F [N] and whether it was clipped
 * (the sweep's detector). */
void mw_exp_observe(mw_exp *e, uint64_t k, double x_m, double F_N, int saturated);

#endif
