/* SPDX-License-Identifier: BSD-3-Clause */
/* simulate.h: the closed loop of the nonlinear hybrid model, Fig. 1(b) of the
 * M-Width paper: plant (plant.h) -> encoder quantizer x_q = delta floor(x/delta)
 * -> the library's own force law F = M H(z)^n D(z) x_q (eq. 4, law.h, the same
 * mw_law_step the daemon runs; or its other renderers, law.renderer: a wall
 * K + B added, or the indirect virtual coupling) -> pure delay of k samples (eq. 10) -> ZOH
 * actuator F_act = -F clipped to +-F_act_max -> plant. An external force F_ext
 * (impulse, chirp or sampled array, held over each sample) drives it.
 *
 * Sample k covers [kT, (k+1)T): at t_k = kT the encoder is read, the law
 * stepped, and F_act[k] = -F[k - delay] and F_ext[k] are held over the sample
 * (F[j < 0] = 0). The outputs of sample k are the state at t_k and the forces
 * held after it. Units: s, m, m/s, N. */
#ifndef MWIDTH_SIMULATE_H
#define MWIDTH_SIMULATE_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/law.h"
#include "mwidth/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_SIM_MAX_DELAY 64        /* samples: bound of the fixed delay line */

enum mw_excitation_kind {
    MW_EXC_NONE    = 0,            /* F_ext = 0 */
    MW_EXC_IMPULSE = 1,            /* rectangle of area [N*s] and width [s] >= T from t_start */
    MW_EXC_CHIRP   = 2,            /* amplitude sin(2 pi (f_start t + (f_end - f_start) t^2 / (2 duration))) */
    MW_EXC_ARRAY   = 3             /* samples[k] [N] for k < n_samples, then 0 */
};

typedef struct mw_excitation {
    int           kind;            /* enum mw_excitation_kind */
    double        t_start;         /* impulse / chirp start [s] >= 0 */
    double        area;            /* impulse area [N*s], finite */
    double        width;           /* impulse width [s] >= T */
    double        f_start, f_end;  /* chirp start / end frequency [Hz], in (0, 1/(2T)) */
    double        duration;        /* chirp duration [s] > 0 (then 0 N) */
    double        amplitude;       /* chirp amplitude [N] >= 0 */
    const double *samples;         /* MW_EXC_ARRAY: F_ext [N] per sample (not copied) */
    size_t        n_samples;
} mw_excitation;

typedef struct mw_sim_config {
    mw_plant_config plant;         /* device, environment, T, actuator limit, bounds */
    mw_law_config   law;           /* M, n, f0/w0, F_max, the renderer; law.T must equal plant.T */
    int             delay;         /* k: actuator delay in samples, 0..MW_SIM_MAX_DELAY */
    int             quantize;      /* 1: the law reads x_q = delta floor(x/delta); 0: the
                                    * true x (the linear hybrid model: no quantization;
                                    * delta then only scales the reported counts) */
    double          x0, v0;        /* initial state [m], [m/s]; the law is primed at x_q(0)
                                    * (a wall's rest position, the proxy's start) */
    mw_excitation   exc;
} mw_sim_config;

/* per-sample flag bits */
#define MW_SIM_SATURATED 0x1u      /* the law clipped to +-F_max or the actuator to +-F_act_max */
#define MW_SIM_STUCK     0x2u      /* static friction held the body at t_k */
#define MW_SIM_LAW_FAULT 0x4u      /* the law's fault is latched (0 N): mwidth-rtd stops on it (MW_EFAULT) */

/* Caller-provided output arrays of length >= n; any may be NULL. */
typedef struct mw_sim_out {
    double        *t;              /* t_k = k T [s] */
    double        *x;              /* true position x(t_k) [m] */
    double        *xq;             /* what the law read [m] */
    double        *v;              /* velocity v(t_k) [m/s] */
    double        *F_a;            /* actuator force held over sample k, after delay and clip [N] */
    double        *F_e;            /* external force held over sample k [N] */
    unsigned char *flags;          /* MW_SIM_* bits */
} mw_sim_out;

/** Fills the default configuration: mw_plant_config_default,
 * mw_law_config_default (M = 0, n = 2, f0 = 25 Hz, T = 1 ms, F_max = 10 N),
 * no delay, quantize = 1, at rest at 0, no excitation.
 * @param cfg  the configuration to fill (caller memory) */
void mw_sim_config_default(mw_sim_config *cfg);
/** Checks a configuration: plant and law fields, delay, T mismatch,
 * excitation fields (width >= T, frequencies below Nyquist, finite array samples).
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int  mw_sim_config_check(const mw_sim_config *cfg, mw_param_error *err);
/** The external force held over sample k (an impulse as its exact average
 * over the sample, so the area is exact for any width >= T). No checks.
 * @param e    the excitation (caller memory, read only; its samples array too)
 * @param T_s  sample period T [s]
 * @param k    sample index
 * @return F_ext [N] */
double mw_excitation_value(const mw_excitation *e, double T_s, size_t k);
/** Runs n samples of the closed loop. No allocation: the law, the plant and
 * the delay line live on the stack.
 * @param cfg     the configuration (caller memory, read only)
 * @param n       number of samples
 * @param out     the output arrays, each of >= n elements or NULL (caller memory)
 * @param n_done  receives the number of samples written (caller memory; may be NULL)
 * @param err     receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL (config, nothing run); or MW_EDIVERGED when
 *         |x(t_{k+1})| or |v| exceeded the plant bounds: samples 0..k are
 *         written and *n_done = k + 1 (the first sample whose state broke the
 *         bound) */
int  mw_simulate(const mw_sim_config *cfg, size_t n, const mw_sim_out *out,
                 size_t *n_done, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
