/* SPDX-License-Identifier: BSD-3-Clause */
/* lowpass.h: cascade of n identical first-order low-pass filters, eq. (3):
 *     H(z) = (1 - a) z / (z - a),   a = exp(-w0 T)
 *     y[k] = a y[k-1] + (1 - a) u[k]
 * Unit DC gain; the exponential mapping puts the continuous pole -w0 at
 * z = a exactly, so the step response reaches 1 - 1/e at t = 1/w0 (on the grid).
 * w0 [rad/s], f0 [Hz], T [s]; 0 <= n <= MW_LOWPASS_MAX_ORDER. */
#ifndef MWIDTH_LOWPASS_H
#define MWIDTH_LOWPASS_H

#include "mwidth/errors.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_LOWPASS_MAX_ORDER 8

typedef struct mw_lowpass {
    /* private: */
    int    n;                          /* number of sections, 0..8 */
    double a, b;                       /* pole a = exp(-w0 T), gain b = 1 - a */
    double y[MW_LOWPASS_MAX_ORDER];    /* section outputs y_i[k-1] */
} mw_lowpass;

/** The cut-off as one value in rad/s from exactly one of f0 / w0 (the other
 * 0), checked against Nyquist: 1e-4/T <= w0 < pi/T (below that a section is
 * hardly a filter: a = 1 - 1e-4).
 * @param f0_hz     cut-off f0 [Hz], or 0 to use w0_rad_s
 * @param w0_rad_s  cut-off w0 [rad/s], or 0 to use f0_hz
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param w0_out    receives w0 [rad/s] (caller memory, 1 double)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field (T out of range, both given,
 *         or the one given out of range: neither given fails on f0 = 0) */
int    mw_cutoff_w0(double f0_hz, double w0_rad_s, double T_s, double *w0_out,
                    mw_param_error *err);
/** Initialises the cascade H(z)^n of eq. (3), state primed at 0.
 * @param h         the state (caller memory, no allocation)
 * @param n         number of sections, 0..MW_LOWPASS_MAX_ORDER (8)
 * @param w0_rad_s  cut-off w0 [rad/s], in [1e-4/T, pi/T)
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int    mw_lowpass_init(mw_lowpass *h, int n, double w0_rad_s, double T_s,
                       mw_param_error *err);
/** Primes every section at the steady state of a constant input u0 (y_i = u0).
 * @param h   the state, initialised by mw_lowpass_init (caller memory)
 * @param u0  the constant input [unit of u, m/s^2 in the law] */
void   mw_lowpass_reset(mw_lowpass *h, double u0);
/** One sample through all n sections (n = 0: identity).
 * @param h  the state, initialised by mw_lowpass_init (caller memory)
 * @param u  input u[k] [any unit; m/s^2 in the law]
 * @return the output y_n[k], in the unit of u (unit DC gain) */
double mw_lowpass_step(mw_lowpass *h, double u);
/** The pole a = exp(-w0 T) of eq. (3) (no checks).
 * @param w0_rad_s  cut-off w0 [rad/s]
 * @param T_s       sample period T [s]
 * @return a, dimensionless, in (0, 1) for w0 T > 0 */
double mw_lowpass_pole(double w0_rad_s, double T_s);

#ifdef __cplusplus
}
#endif
#endif
