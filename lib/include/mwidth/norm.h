/* SPDX-License-Identifier: BSD-3-Clause */
/* norm.h: the l1 norm of the impulse response of D(z) H(z)^n [1/s^2] and the
 * quantization noise-free mass bound of eqs. (36)-(37) of the M-Width paper:
 *     c >= ||D H^n||_1 |M| delta / 2   <=>   |M| <= 2 c / (delta ||D H^n||_1)
 * c Coulomb friction [N], delta encoder resolution [m], M [kg], T [s],
 * w0 [rad/s]. The impulse response g[k] of D H^n (response to a unit impulse
 * of position, in 1/s^2) is
 *     g[k] = (h[k] - 2 h[k-1] + h[k-2]) / T^2,
 *     h[k] = (1-a)^n C(k+n-1, n-1) a^k  (n >= 1),   h = delta[k] (n = 0),
 * a = exp(-w0 T). */
#ifndef MWIDTH_NORM_H
#define MWIDTH_NORM_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/filter.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The norm ||D H^n||_1 [1/s^2] of eq. (36), in closed form.
 * g changes sign exactly twice (h is a Polya frequency sequence,
 * so convolving it with (1, -2, 1) cannot add sign changes), and sum g =
 * sum k g = 0, hence with f[k] = h[k] - h[k-1] (the impulse response of
 * (1 - z^-1) H^n):
 *     ||D H^n||_1 = 2 (max_k f[k] - min_k f[k]) / T^2.
 * n = 0: 4/T^2; n = 1: 2 (1-a)(2-a)/T^2. For n >= 2 the extremes of the closed
 * form f are located exactly (f rises once more after its minimum), no tail.
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param w0_rad_s  cut-off w0 [rad/s], in [1e-4/T, pi/T) (ignored for n = 0)
 * @param n         low-pass order, 0..8
 * @param l1        receives ||D H^n||_1 [1/s^2] (caller memory, 1 double)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_norm_l1(double T_s, double w0_rad_s, int n, double *l1, mw_param_error *err);

/** The same norm as the truncated sum of |g[k]|, g computed by running the
 * library's own D(z) and H(z)^n blocks on a unit impulse. After the second
 * sign change every remaining g[k] is positive and they add up to -f[K] (f -> 0),
 * so the truncation error is known exactly: *tail_bound = |f[K]|/T^2 and
 *     *l1 <= ||D H^n||_1 <= *l1 + *tail_bound.
 * (in exact arithmetic; the second difference of a slow impulse response loses
 * about eps/(w0 T)^2 of relative precision, 1e-8 at the floor w0 T = 1e-4).
 * @param T_s         sample period T [s], in [1e-6, 1]
 * @param w0_rad_s    cut-off w0 [rad/s], in [1e-4/T, pi/T) (ignored for n = 0)
 * @param n           low-pass order, 0..8
 * @param rel_tol     stop when tail_bound <= rel_tol * l1 [1], in [1e-16, 1)
 * @param max_terms   most samples summed
 * @param l1          receives the truncated sum [1/s^2] (caller memory, 1 double)
 * @param tail_bound  receives the bound on the rest [1/s^2] (caller memory, 1 double)
 * @param terms       receives the number of samples summed (caller memory; may be NULL)
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ENOCONV after max_terms
 *         samples, with l1, tail_bound and terms still set */
int mw_norm_l1_sum(double T_s, double w0_rad_s, int n, double rel_tol,
                   size_t max_terms, double *l1, double *tail_bound, size_t *terms,
                   mw_param_error *err);

/** The analytic impulse response g[0..len-1] of D(z) H(z)^n (formula above).
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param w0_rad_s  cut-off w0 [rad/s], in [1e-4/T, pi/T) (ignored for n = 0)
 * @param n         low-pass order, 0..8
 * @param g         receives g[k] [1/s^2] (caller memory, len doubles)
 * @param len       number of samples
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_impulse_response(double T_s, double w0_rad_s, int n, double *g, size_t len,
                        mw_param_error *err);

/** The quantization noise-free mass of eq. (37): the largest |M| for which
 * Coulomb friction c dissipates the worst-case quantization energy,
 * 2 c / (delta ||D H^n||_1).
 * @param c_N       Coulomb friction c [N], in [0, 1e4] (as mw_device_check)
 * @param delta_m   encoder resolution delta [m], in [1e-12, 1]
 * @param T_s       sample period T [s], as mw_norm_l1()
 * @param w0_rad_s  cut-off w0 [rad/s], as mw_norm_l1()
 * @param n         low-pass order, as mw_norm_l1()
 * @param M_max_kg  receives the bound on |M| [kg] (caller memory, 1 double)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE if the result is not finite */
int mw_noise_free_mass(double c_N, double delta_m, double T_s, double w0_rad_s,
                       int n, double *M_max_kg, mw_param_error *err);

/* ---- any filter (filter.h) ------------------------------------------------
 * For a filter that is not the cascade the sign pattern above does not hold,
 * so the norm is summed with a certified tail. The filter is a linear state
 * machine s' = A s + B u, y = C s + D u (its own step, state dimension d =
 * order for the cascade, 2 per row otherwise). Once the input has ended,
 * the rest of the output from the state s_K is C A^j s_K, j >= 0; with P a
 * power of two such that q = ||A^P||_inf <= 1/2 and S = sum_{r<P} ||C A^r||_1,
 *     sum_{j>=0} |C A^j s_K| <= S ||s_K||_inf / (1 - q),
 * since A^(r + mP) = A^r (A^P)^m. The sum stops when that bound is below
 * rel_tol times the sum (the constants S, q are computed in floating point
 * and inflated by 1e-10 relative). P <= 2^23 (MW_ENOCONV beyond: a pole
 * radius so close to 1 that the decay takes longer).
 * What is certified is the truncation: [l1, l1 + tail_bound] holds the sum
 * of the recurrence as run in double precision. The rounding of that
 * recurrence is not bounded: against the norm summed in 34 digits, l1 +
 * tail_bound falls short by up to 6e-11 relative (Butterworth and Bessel of
 * orders 5-6 at w0 T = 2e-3 to 5e-3, tests/test_analysis_edges.py; Bessel 6
 * at 2e-3 the most); a
 * worst-case bound of that rounding (the state updates' |terms| carried on
 * by S/(1 - q)) is 1e-10 to 1e-9 relative, far above the error itself. */

/** ||D H||_1 [1/s^2] of eq. (36) for any filter: the closed form of
 * mw_norm_l1() for the cascade (tail 0, bit-identical), the certified sum
 * above otherwise.
 * @param f           the filter (caller memory, read only)
 * @param rel_tol     stop when tail_bound <= rel_tol * l1 [1], in [1e-15, 1)
 * @param l1          receives the sum [1/s^2] (caller memory, 1 double)
 * @param tail_bound  receives the bound on the rest [1/s^2]: the norm lies in
 *                    [l1, l1 + tail_bound] (caller memory, 1 double)
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ENOCONV if the tail could
 *         not be bounded (see above) */
int mw_filter_norm_l1(const mw_filter *f, double rel_tol, double *l1, double *tail_bound,
                      mw_param_error *err);

/** The certified sum for any filter, the cascade included (to check the
 * closed form against).
 * @param f           the filter (caller memory, read only)
 * @param rel_tol     stop when tail_bound <= rel_tol * l1 [1], in [1e-15, 1)
 * @param l1          receives the sum [1/s^2] (caller memory, 1 double)
 * @param tail_bound  receives the bound on the rest [1/s^2] (caller memory, 1 double)
 * @param terms       receives the number of samples summed (caller memory; may be NULL)
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ENOCONV as mw_filter_norm_l1() */
int mw_filter_norm_l1_sum(const mw_filter *f, double rel_tol, double *l1, double *tail_bound,
                          size_t *terms, mw_param_error *err);

/** The noise-free mass of eq. (37) for any filter, 2 c / (delta ||D H||_1),
 * with the norm's upper end l1 + tail_bound at rel_tol 1e-12 (so the bound is
 * not optimistic by the truncation; by the rounding, some 1e-11 relative at
 * most in the cases measured: see above); bit-identical to mw_noise_free_mass() for the cascade.
 * @param c_N       Coulomb friction c [N], in [0, 1e4]
 * @param delta_m   encoder resolution delta [m], in [1e-12, 1]
 * @param f         the filter (caller memory, read only)
 * @param M_max_kg  receives the bound on |M| [kg] (caller memory, 1 double)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ERANGE if the result is not
 *         finite; MW_ENOCONV as mw_filter_norm_l1() */
int mw_noise_free_mass_filter(double c_N, double delta_m, const mw_filter *f, double *M_max_kg,
                              mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
