/* SPDX-License-Identifier: BSD-3-Clause */
/* experiment.h: the Sec. VII experiments of the M-Width paper, run on the
 * daemon's loop, sized to the device's workspace. Each adds an exogenous
 * force F_exo [N] to the actuator command (F_act = -F + F_exo). With
 * t = k T the time of cycle k, t' = t - start_s, A = experiment.amplitude:
 *   impulse  F_exo = A for the n = max(1, round(width_s / T)) cycles from
 *            k0 = round(start_s / T) (exactly: k >= k0 and t >= start_s - T/2)
 *   chirp    F_exo = A cos(2 pi (f1 t' + (f2 - f1) t'^2 / (2 D))) for t' in [0, D),
 *            D = chirp_duration_s (linear chirp f1 -> f2; 0.1 -> 5 Hz over 20 s
 *            in the paper, which gives no phase); it ends the run at t' = D
 *   shake    F_exo = A cos(2 pi f_s t') for t' in [0, D), f_s = shake_f_hz,
 *            D = shake_duration_s; ends the run at t' = D
 *   hold     F_exo = A for t' in [0, D), D = hold_duration_s (a person leaning
 *            on the handle); ends the run at t' = D
 *   sweep    M stepped from sweep_M_start by sweep_M_step towards sweep_M_stop, one
 *            impulse (A, width_s) at the start of each dwell, then windows of
 *            sweep_window_s classified by the library's instability detector
 *            (monitor.h, the one mw_sweep/mw_classify use: each window against
 *            the first after the impulse, growth = sweep_growth, the encoder
 *            delta as quantum, any saturated sample is unstable). The dwell is
 *            the impulse plus a whole number (>= 2) of windows. The first
 *            UNSTABLE window stops the loop (zero force, amplifier off) and
 *            names M.
 * Chirp and shake start at their peak (cosine phase): the force then carries
 * no mean impulse, so a free damped mass does not drift. A sine start gives
 * it the mean momentum A/w and a drift A/(w b): 12 m for the Phantom at
 * 0.1 Hz.
 *
 * Workspace rule. The predicted excursion |x - x_start| of the experiment must
 * stay within half of device.workspace_m (W/2). It is computed for the
 * device m [kg], b [N*s/m], c [N] coupled to the environment me, be, ke of
 * sim.env on the sim backend (no environment on the others: the free device,
 * the farthest it can go), with the direct renderer's law.K [N/m] and law.B
 * [N*s/m] and a negative law.M (the smallest M of a sweep) as part of the
 * plant: m' = m + me + min(M, 0), b' = b + be + B, k' = ke + K, c. A positive M
 * and the indirect renderer's proxy only add inertia and are left out.
 *   coast(v)  the distance from speed v until friction and damping stop the
 *             body: (m'/b')(v - (c/b') ln(1 + b' v / c)); m' v / b' for c = 0;
 *             m' v^2 / (2 c) for b' = 0; unbounded for b' = c = 0
 *   V(w)      the steady velocity amplitude under A cos(w t), Coulomb friction
 *             as its describing function with c for 4c/pi (larger V):
 *             V = (sqrt(b'^2 c^2 + |Z|^2 (A^2 - c^2)) - b' c) / |Z|^2,
 *             |Z|^2 = b'^2 + (m' w - k'/w)^2; 0 for A <= c (static friction
 *             holds the body); the displacement amplitude is V/w
 *   impulse   A <= c: 0; else v0 w_p + coast(v0), v0 = A w_p / m' (w_p = n T):
 *             the speed the pulse can give and its coast; at most p/b' (p =
 *             A w_p: m' v + b' x <= p until the body first stops)
 *   chirp     2 max V(w)/w over [f1, f_end] (the steady amplitude and the
 *             onset transient, which for the free damped mass is at most the
 *             amplitude again) + coast(V(w_end)): the force stops at any phase
 *             and the body coasts. f_end is the frequency at the chirp's end
 *             or at daemon.duration_s, whichever comes first
 *   shake     2 V(w_s)/w_s + coast(V(w_s))
 *   hold      A <= c: 0; else with A' = A - c, tau = m'/b' and D the whole
 *             periods it pushes, ceil(D/T) + 1 of T: x(D) + coast(v(D)),
 *             v(D) = (A'/b')(1 - e^(-D/tau)), x(D) = (A'/b')(D - tau (1 - e^(-D/tau)))
 *             (A' D / m', A' D^2 / (2 m') for b' = 0); at most 2 A'/k' for k' > 0
 *   sweep     the impulse's, once per M step (every impulse pushes the same way)
 * With k' < 0 or b' < 0 (a renderer that pushes away) every prediction is
 * unbounded for A > c: the default amplitude becomes c, which never moves it.
 * Defaults: an empty experiment.amplitude is min(1 N, safety.force_limit), or
 * less where the rule needs it (the largest A that keeps the prediction within
 * W/2). An empty chirp_f1 is the lowest frequency in [0.1 Hz, 0.8 f2] that keeps
 * it (then A is reduced if even 0.8 f2 does not); an empty hold_duration_s the
 * longest in [0.5, 2] s (then A is reduced if even 0.5 s does not). An explicit amplitude whose prediction exceeds W/2 is
 * refused naming the largest allowed; with preflight.force_unsafe it is a
 * warning (the run-time workspace fault still stops the device).
 * No allocation per cycle. */
#ifndef MW_RT_EXPERIMENT_H
#define MW_RT_EXPERIMENT_H

#include <stdint.h>
#include "config.h"
#include "mwidth.h"

typedef struct mw_exp {
    int    mode;
    double T, A, t0, width, f1, f2, dur;
    double workspace_m;   /* device.workspace_m or the preset's [m] */
    double predicted_m;   /* the rule's predicted excursion [m] */
    int    unsafe;        /* an explicit amplitude beyond the rule, forced */
    char   plan[400];     /* what was chosen, or the forced warning, one line */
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

/* lc: the law configuration of the loop (T, n, f0); dev: the device. Resolves
 * the defaults by the workspace rule (above) and refuses (-1, one line in msg)
 * an explicit amplitude beyond it. May allocate (the sweep's detector
 * memory): release with mw_exp_release. */
int mw_exp_init(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, const mw_device *dev,
                char *msg, size_t msglen);
/* The rule's predicted excursion [m] of mode (MW_EXP_*) at amplitude A [N]:
 * f1, f2 [Hz] and D [s] are the chirp's (f2, D unused for shake: f1 is f_s;
 * hold: D its length), t_end [s] the time of the run after start_s at which
 * it stops (INFINITY: none); p: m', b', k', c of the rule [kg, N*s/m, N/m, N];
 * w_p [s] the impulse width, n_steps the sweep's impulses. */
typedef struct mw_exp_plant { double m, b, k, c; } mw_exp_plant;
double mw_exp_predict(int mode, const mw_exp_plant *p, double A, double f1, double f2, double D,
                      double t_end, double w_p, int n_steps);
void mw_exp_release(mw_exp *e);
/* Cycle k (0 at start) with quantized position x [m]: returns F_exo [N];
 * *set_M = 1 and *M_new when the sweep changes M this cycle. */
double mw_exp_step(mw_exp *e, uint64_t k, double x_m, int *set_M, double *M_new);
/* After the law's step of cycle k: its force F [N] and whether it was clipped
 * (the sweep's detector). */
void mw_exp_observe(mw_exp *e, uint64_t k, double x_m, double F_N, int saturated);

#endif
