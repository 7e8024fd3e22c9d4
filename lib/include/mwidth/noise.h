/* noise.h: quantization limit cycles by describing function, Sec. V-A of the
 * M-Width paper. The quantizer's describing function, eq. (26),
 *     N(A) = 2/(pi A) + 4/(pi A^2) sum_{l=1}^{floor A} sqrt(A^2 - l^2),
 * A > 0 in quantization intervals (switching points at the integers), and the
 * harmonic-balance condition of eqs. (27)-(28), Lbar(jw) M N(A) = -1. N is real,
 * so a solution sits at a phase crossover w_i of Lbar (Im Lbar = 0) with
 * N(A) = M_i / M, M_i = -1/Lbar(w_i) (the critical gains of stability.h). For M
 * inside the stable range every same-sign crossover has M_i / M > 1, met on the
 * branch A < 1 where N = 2/(pi A) falls monotonically (the stable limit cycles
 * of Sec. V-A): A = 2 M / (pi M_i). The predicted cycle is the one with the
 * largest amplitude, at the crossover that limits stability (omega_star). For M
 * outside the stable range the loop diverges (no stable cycle is reported).
 * Coulomb friction is not in eq. 27 (see norm.h, eq. 37, for its bound).
 * model: MW_MODEL_CONTINUOUS is the paper's Sec. V-A form, Lbar(jw) of eq. 23;
 * MW_MODEL_DISCRETE balances the sampled loop, where the quantizer sits before
 * the law: x(t_k) -> N(A) -> M D(z) H(z)^n z^-k -> ZOH -> G, i.e.
 * Lbar(e^{jwT}) of eq. 22 (0 < w <= pi/T). On the hybrid simulation (c = 0,
 * the medium environment, n = 3-4, 0.5-0.7 M_max) the discrete form predicts
 * the limit-cycle frequency within 5 % and its amplitude within 10 %; the
 * continuous one is 10-25 % low in frequency and 25-45 % high in amplitude.
 * Units: delta [m], amplitude [m], frequency [Hz], omega [rad/s], M [kg]. */
#ifndef MWIDTH_NOISE_H
#define MWIDTH_NOISE_H

#include "mwidth/errors.h"
#include "mwidth/stability.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mw_limit_cycle {
    int    exists;        /* 1: a stable quantization limit cycle is predicted */
    int    loop_stable;   /* 1: M is inside the stable range (stability.h) */
    double A;             /* amplitude [quantization intervals], NAN if none */
    double amplitude_m;   /* A * delta [m], NAN if none */
    double omega;         /* [rad/s], NAN if none */
    double frequency_hz;  /* omega / (2 pi) [Hz], NAN if none */
} mw_limit_cycle;

/* eq. (26): N(A) for A > 0 (finite, <= 1e6 intervals). */
int mw_describing_function(double A, double *N, mw_param_error *err);

/* eqs. (27)-(28) for virtual mass M [kg] (|M| <= 1000) and encoder resolution
 * delta [m] > 0 on the given loop model. */
int mw_limit_cycle_predict(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                           int model, double M, double delta, mw_limit_cycle *out,
                           mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
