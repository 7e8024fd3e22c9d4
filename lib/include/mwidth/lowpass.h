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

/* The cut-off as one value in rad/s from exactly one of f0 [Hz] / w0 [rad/s]
 * (the other 0), checked against Nyquist: 1e-4/T <= w0 < pi/T (below that a
 * section is hardly a filter: a = 1 - 1e-4). T in [1e-6, 1] s. */
int    mw_cutoff_w0(double f0_hz, double w0_rad_s, double T_s, double *w0_out,
                    mw_param_error *err);
/* n in 0..8, w0 in [1e-4/T, pi/T) rad/s, T in [1e-6, 1] s. State primed at 0. */
int    mw_lowpass_init(mw_lowpass *h, int n, double w0_rad_s, double T_s,
                       mw_param_error *err);
/* Prime every section at the steady state of a constant input u0 (y_i = u0). */
void   mw_lowpass_reset(mw_lowpass *h, double u0);
/* One sample through all n sections (n = 0: identity). */
double mw_lowpass_step(mw_lowpass *h, double u);
/* The pole a = exp(-w0 T) of eq. (3) (no checks). */
double mw_lowpass_pole(double w0_rad_s, double T_s);

#ifdef __cplusplus
}
#endif
#endif
