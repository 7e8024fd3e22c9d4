/* SPDX-License-Identifier: BSD-3-Clause */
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
 * Those are the best cases: on a random set (devices, soft/medium/rigid
 * environments, n = 2-4, f0 10-40 Hz, 0.3-0.9 M_max; tests/test_claims.py)
 * the discrete form is off by median 2 % / p90 13 % in frequency and median
 * 11 % / p90 49 % in amplitude (mostly too small).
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

/** The quantizer's describing function N(A) of eq. (26).
 * @param A    amplitude A [quantization intervals], finite, in (0, 1e6]
 * @param N    receives N(A) [1] (caller memory, 1 double)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming A */
int mw_describing_function(double A, double *N, mw_param_error *err);

/** The predicted quantization limit cycle of eqs. (27)-(28): the largest one,
 * at the crossover that limits stability (see above).
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param M      virtual mass M [kg], |M| <= 1000
 * @param delta  encoder resolution delta [m], > 0
 * @param out    receives the prediction (caller memory); exists = 0 and NAN
 *               amplitude and frequency when there is none
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the stability analysis fails */
int mw_limit_cycle_predict(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                           mw_model model, double M, double delta, mw_limit_cycle *out,
                           mw_param_error *err);

#define MW_LC_MAX_CROSSINGS 128   /* phase crossovers considered by mw_limit_cycles */

typedef struct mw_lc_branch {
    double A;             /* amplitude [quantization intervals] */
    double amplitude_m;   /* A * delta [m] */
    double omega;         /* the phase crossover w_i [rad/s] */
    double frequency_hz;  /* omega / (2 pi) [Hz] */
    double M_i;           /* critical gain -1/Lbar(w_i) [kg]; N(A) = M_i / M */
    int    stable;        /* 1: Loeb's criterion says stable (see mw_limit_cycles) */
} mw_lc_branch;

/** Every solution of eq. (27) with A <= A_max (1..200 intervals): for each phase
 * crossover w_i of mw_phase_crossovers with M_i / M > 0, every A with
 * N(A) = M_i / M: on A < 1 the one root A = 2 M / (pi M_i) when M_i / M > 2/pi,
 * on A >= 1 (where N rises after each integer and tends to 1, |N - 1| <= 2/(pi
 * floor A)) the roots found on 64 points per unit interval and bisected. Loeb's
 * criterion: an amplitude increase changes the describing gain M N(A) by
 * M N'(A) dA, and the pole pair at w_i leaves the stable region when the gain
 * increases through M_i iff dir_i > 0 (d Im Lbar / dw > 0), so the cycle is
 * stable iff dir_i M N'(A) < 0 (local: the other modes at gain M_i are not
 * examined). Ordered by crossover frequency, then A. At most
 * MW_LC_MAX_CROSSINGS crossovers (the lowest in frequency) are used.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param M      virtual mass M [kg], |M| <= 1000
 * @param delta  encoder resolution delta [m], > 0
 * @param A_max  largest amplitude searched [quantization intervals], 1..200
 * @param out    receives at most max branches (caller memory, max elements;
 *               may be NULL when max = 0)
 * @param max    capacity of out [elements], >= 0
 * @param count  receives the number found, which may exceed max (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the phase-crossover search fails */
int mw_limit_cycles(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                    mw_model model, double M, double delta, double A_max,
                    mw_lc_branch *out, int max, int *count, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
