/* SPDX-License-Identifier: BSD-3-Clause */
/* passivity.h: passivity of the uncoupled sampled-data robot rendering a
 * virtual mass, and its M-Width (Sec. III, eqs. 11-13, Appendix B of the
 * M-Width paper), after Colgate & Schenkel (1997):
 *     b > (T/2) / (1 - cos wT) * Re{ (1 - e^{-j w T}) Q(e^{j w T}) },  0 < w <= pi/T
 * with Q(z) = M D(z) H(z)^n z^-k the control law (force F_act = -Q x, the
 * sign of law.h). NOTE the exponent: the paper prints (1 - e^{+j w T}) in
 * eqs. 11/44; that form gives b > 2 M sin^2(wT/2)/T, i.e. eq. 12 but *every*
 * negative M passive, contradicting eq. 13. The e^{-j w T} form is Colgate &
 * Schenkel's (it reproduces b > K T/2 for a spring and b > K T (1/2 + k) with
 * k samples of delay) and yields the paper's own eq. 46,
 *     b > (M/T) s^2 (8 s^2 - 6),  s = sin(wT/2)   (n = 0, k = 0),
 * hence eq. 12 (M > 0: M < bT/2, worst case w = pi/T) and eq. 13 (M < 0:
 * |M| < 8bT/9, worst case s^2 = 3/8, w = 2 asin(sqrt(3/8))/T = 1.3181/T;
 * Appendix B's "4/(3T)" = 1.3333/T is 1.2 % off the arg max).
 * Units: b [N*s/m], M [kg], T [s], w [rad/s]; R(w) below in [1/s]. */
#ifndef MWIDTH_PASSIVITY_H
#define MWIDTH_PASSIVITY_H

#include "mwidth/errors.h"
#include "mwidth/stability.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mw_passivity {
    double M_min, M_max;     /* passive virtual mass range [kg]; +-HUGE_VAL if unbounded */
    double m_width;          /* M_max - M_min [kg] (HUGE_VAL if either side is unbounded) */
    double omega_neg, omega_pos; /* worst-case frequency [rad/s] limiting each side, NAN if none */
} mw_passivity;

/** R(w) per unit M: the right side of eq. 11 for M = 1 kg at w[i] (the limit
 * at w -> 0 is 0). Passive iff b > M R(w) for all w.
 * @param loop  T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param w     angular frequencies w[i] [rad/s], 0 <= w[i] <= pi/T (caller memory,
 *              len doubles, read only)
 * @param R     receives R(w[i]) [1/s] (caller memory, len doubles)
 * @param len   number of frequencies
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field (a bad w[i] stops there, the
 *         elements before it written) */
int mw_passivity_rhs(const mw_loop *loop, const double *w, double *R, int len,
                     mw_param_error *err);

/** The passive range (eqs. 12-13) and M-Width for damping b: M_max = b / max R,
 * M_min = -b / max(-R) over 0 < w <= pi/T (scan of 4096 points, then golden-
 * section refinement to 1e-12 in w T). loop->delay is honoured (z^-k).
 * @param b     device damping b [N*s/m], finite, >= 0
 * @param loop  T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param out   receives the range [kg] and the limiting frequencies [rad/s]
 *              (caller memory)
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_passivity_bounds(double b, const mw_loop *loop, mw_passivity *out, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
