/* SPDX-License-Identifier: BSD-3-Clause */
/* stability.h: stability boundary of direct virtual-mass rendering, eqs. (14)-(22)
 * of the M-Width paper: the range (M_min, M_max) of virtual mass M [kg] around 0
 * for which the loop  1 + M Lbar  is stable, with
 *   discrete   (eq. 22):  Lbar(z) = G(z) D(z) H(z)^n z^-k,  G(z) the exact ZOH
 *                         equivalent (eq. 9) of G(s) = 1/((m+me)s^2 + (b+be)s + ke)
 *   continuous (eq. 15):  Lbar(s) = G(s) D(s) H(s)^n e^{-s(T/2 + k T)}, D(s) eq. 5,
 *                         H(s) eq. 6 (the ZOH as the half-sample delay of eq. 7).
 * With ke = 0 the position integrator of G cancels exactly (symbolically, in the
 * polynomial construction) against one zero of D at z = 1 (s = 0); with
 * ke = b+be = 0 against both. The cancelled mode is the position itself: it
 * stays at z = 1 for every M and is not counted (velocity/force stability).
 *
 * Numerics of the discrete model: at fast sampling the poles that matter sit
 * next to z = 1 (the plant's e^{-(b+be) T/(m+me)}, the n-fold filter pole
 * a = e^{-w0 T}), where polynomials in z lose them (1 - a to cancellation, an
 * n-fold root to eps^(1/n)): a stable open loop came back with radius
 * 1.000033 from the z-domain companion matrix. So the boundary is computed in
 * the Cayley (bilinear) variable v = (z - 1)/(z + 1) = tanh(sT/2), the
 * delta-operator's relative that keeps the unit circle exact: z = 1 is v = 0,
 * |z| = 1 is Re v = 0, |z| < 1 is Re v < 0. Lbar is built there factor by
 * factor with no cancellation (1 - a = -expm1(-w0 T), Phi - I from an expm1
 * of the plant matrix), the pole test is Re v < 0 (radius - 1 =
 * 4 Re v / (|1 - v| (|1 + v| + |1 - v|))), and every phase crossover is a
 * positive real root of one real polynomial in tan^2(wT/2), each refined on
 * the factored Lbar. Measured on 200 random cases with T 1e-4..3e-4, n 3..4,
 * delay 0..2 and every preset environment, against a 60-digit pole-radius
 * bisection (tests/test_stability_stress.py): the default and way b within
 * 1.4e-14 relative, way a within 1.3e-13, never (0, 0) (the z-domain
 * companion matrix gave (0, 0) on 9 of them); the two ways agree within
 * 1.3e-13 there and 6e-13 on 2000 random cases with T 1e-4..1e-2, n 0..4.
 *
 * Units: m, me [kg], b, be [N*s/m], ke [N/m], T [s], w0 [rad/s], M [kg],
 * omega_star [rad/s]. Every function validates its input and returns MW_OK or a
 * negative MW_* code with *err (may be NULL) naming the field. No allocation:
 * scratch memory is fixed-size stack arrays of polynomial degree at most
 * MW_POLY_MAX_DEGREE (at most about 16 kB of stack: the 40 x 40 companion
 * matrix of the pole method). */
#ifndef MWIDTH_STABILITY_H
#define MWIDTH_STABILITY_H

#include "mwidth/errors.h"
#include "mwidth/device.h"
#include "mwidth/filter.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_MAX_DELAY        16   /* actuator delay bound [samples] */
#define MW_PADE_ORDER       12   /* Pade order of the delay in the continuous pole method */
#define MW_POLY_MAX_DEGREE  40   /* bound on every loop polynomial's degree */

typedef struct mw_loop {
    double T;      /* sample period [s], 1e-6..1 */
    int    n;      /* low-pass order 0..8 */
    double w0;     /* cut-off [rad/s], 1e-4/T <= w0 < pi/T (ignored for n = 0) */
    int    delay;  /* actuator delay k [samples], 0..MW_MAX_DELAY */
    mw_filter filter; /* the low-pass in place of H(z)^n: all zero (the default) for
                    * the cascade of n sections at w0; else a filter from
                    * mw_filter_init*() with filter.T == T, and n = w0 = 0
                    * (mw_filter_resolve) */
} mw_loop;

typedef struct mw_bounds {
    double M_min, M_max;            /* stable virtual mass range [kg]; -HUGE_VAL / +HUGE_VAL if unbounded */
    double omega_star_neg, omega_star_pos; /* phase-crossover frequency [rad/s] limiting M_min / M_max, NAN if none */
} mw_bounds;

/* the loop model of an analysis */
typedef enum mw_model {
    MW_MODEL_DISCRETE = 0,     /* the sampled loop: eqs. 14, 21-22 (z = e^{j w T}) */
    MW_MODEL_CONTINUOUS = 1    /* the paper's continuous approximation: eq. 23 (s = j w, Pade delay) */
} mw_model;

/** Checks a loop: T, n, w0 (n >= 1) and delay in the ranges of mw_loop's fields.
 * @param loop  the loop (caller memory, read only)
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_loop_check(const mw_loop *loop, mw_param_error *err);

/** The stability boundary (eq. 21): the real-axis crossings of M Lbar (phase
 * crossovers, way b below), then confirmed by the closed-loop poles (way a).
 * Discrete: every crossing gain M_i of one sign, in increasing |M_i|; just
 * past it (1.001 M_i, or halfway to the next gain) the count of unstable
 * poles must be the crossing's (2 for a pair on the circle, 1 at z = +-1):
 * then M_i is the bound; none unstable (a pole touching the circle) skips to
 * the next gain; any other count means a crossing was missed, and that side
 * is bracketed by the poles on a 2x grid merged with the crossing gains and
 * solved by Illinois regula falsi on (radius - 1) to 1e-14 relative.
 * Continuous: a 2048-point scan (below), confirmed stable at 0.999 x and
 * unstable at 1.001 x each finite bound, else the pole bisection of way a.
 * The open loop must be strictly stable at M = 0: with b + be = 0 and ke > 0
 * (an undamped spring-mass) there is no stable interval and the result is
 * M_min = M_max = 0 with both omega_star NAN.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param out    receives M_min, M_max [kg] and omega_star [rad/s] (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_stability_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        mw_model model, mw_bounds *out, mw_param_error *err);

/** Way b alone: every frequency where Im Lbar = 0 (z = e^{j w T}, 0 <= w <= pi/T
 * discrete; s = j w, w > 0 continuous) gives M_i = -1/Lbar(w_i); M_max is the
 * smallest positive M_i, M_min the largest negative one, omega_star their w_i.
 * Discrete: all at once, the positive real roots s = tan^2(wT/2) of
 *   R(s) = Im{num(jt) den(-jt)} / t,  t = tan(wT/2)
 * in the v form (one companion eigenvalue problem), each bracketed on the
 * factored Lbar and refined by Illinois regula falsi to 1e-15 relative in t.
 * Continuous (the delay makes it transcendental): a scan of 2048 log-spaced
 * points in w T plus bisection to 1e-15 relative.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param out    receives M_min, M_max [kg] and omega_star [rad/s] (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_stability_bounds_crossings(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                  mw_model model, mw_bounds *out, mw_param_error *err);

/** Every phase crossover of way b with 0 < w < pi/T (discrete) or w > 0
 * (continuous, up to where the scan of way b stops: beyond it every crossing
 * has |M_i| above both bounds), in increasing w: w[i] [rad/s], the critical
 * gain M[i] = -1/Lbar(w_i) [kg] and dir[i] = sign of d Im Lbar/dw there (with
 * a simple crossing, the closed-loop pole pair at e^{j w_i T} / j w_i moves out
 * of the stable region as M increases through M_i when dir > 0, into it when
 * dir < 0). The endpoints w = 0 and w = pi/T (real-axis poles, no
 * oscillation at w_i) are not listed.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param w      receives w_i [rad/s] (caller memory, max doubles; may be NULL when max = 0)
 * @param M      receives M_i [kg] (caller memory, max doubles; may be NULL when max = 0)
 * @param dir    receives dir_i, the sign of d Im Lbar/dw at w_i (caller memory, max ints;
 *               may be NULL when max = 0)
 * @param max    capacity of the arrays [elements], 0..1e9: at most max are written
 * @param count  receives the number found, which may exceed max (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_phase_crossovers(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        mw_model model, double *w, double *M, int *dir, int max, int *count,
                        mw_param_error *err);

/** Way a alone: roots of the characteristic polynomial Den + M Num (balanced
 * companion matrix eigenvalues, LAPACKE dhseqr; discrete in the v form); the
 * bound is where the pole radius (discrete) or the largest real part
 * (continuous, the delay as a [MW_PADE_ORDER/MW_PADE_ORDER] Pade approximant)
 * reaches the stability limit, bracketed by steps of 1.25x from 1e-4 (m+me)
 * and solved by Illinois regula falsi on (radius - 1) to 1e-14 relative.
 * omega_star is the angle (|Im s|) of the critical root. Unbounded (HUGE_VAL)
 * past 1e8 (m+me).
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param out    receives M_min, M_max [kg] and omega_star [rad/s] (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_stability_bounds_poles(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              mw_model model, mw_bounds *out, mw_param_error *err);

/** The spectral radius (discrete) or the largest real part times 1/T
 * (continuous) of the closed loop for one M: < 1, resp. < 0, is stable.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param M      virtual mass M [kg]
 * @param radius receives the radius [1] (discrete) or the real part [rad/s]
 *               (continuous) (caller memory, 1 double)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_closed_loop_radius(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                          mw_model model, double M, double *radius, mw_param_error *err);

/* Many boundaries in one call: element i of each array is one loop (a device
 * m[i] [kg], b[i] [N*s/m]; an environment me[i] [kg], be[i] [N*s/m], ke[i]
 * [N/m]; a controller T[i] [s], n[i], w0[i] [rad/s], delay[i] [samples], each
 * in the range of mw_device_check / mw_env_check / mw_loop_check). The
 * filter of loop i is the cascade of n[i] sections at w0[i], or, with kind
 * given, mw_filter_init(kind[i], n[i], 0, w0[i], T[i]): order n[i], cut-off
 * w0[i], kind[i] MW_FILTER_CASCADE, MW_FILTER_BUTTER or MW_FILTER_BESSEL.
 * Start from an all-zero value (`mw_bounds_grid g = {0};`): a field added in
 * a later release then keeps its default. */
typedef struct mw_bounds_grid {
    size_t count;                              /* number of loops, 0 allowed */
    const double *m, *b, *me, *be, *ke, *T, *w0;
    const int *n, *delay;
    const int *kind;                           /* mw_filter_kind per loop; NULL: all cascade */
} mw_bounds_grid;

#define MW_BOUNDS_DEFAULT   0   /* mw_stability_bounds */
#define MW_BOUNDS_CROSSINGS 1   /* mw_stability_bounds_crossings */
#define MW_BOUNDS_POLES     2   /* mw_stability_bounds_poles */

/** out[i] = the bounds of loop i by method (MW_BOUNDS_*), the same numbers the
 * single call gives. Runs on a pool of POSIX threads created and joined within
 * the call: threads = 0 uses one per online CPU, k > 0 at most k (0..256)
 * and never more than the online CPUs (no oversubscription);
 * never more than one per 32 loops; *threads_used (may be NULL) says how many
 * ran, the caller's thread included. The caller may run it off its own locks
 * (the Python binding releases the GIL). Every element is validated before any
 * work: MW_EINVAL with *err naming the field and *index (may be NULL) the
 * element. A computation failing on some element (MW_ENOCONV, MW_ERANGE) leaves
 * NaN there, finishes the others and returns the code of the lowest such
 * element in *index.
 * @param grid          the loops: count and the parameter arrays (caller
 *                      memory, grid->count elements each, read only)
 * @param model         MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param method        MW_BOUNDS_DEFAULT, MW_BOUNDS_CROSSINGS or MW_BOUNDS_POLES
 * @param threads       0: one per online CPU; k in 1..256: at most k
 * @param out           receives the bounds of each loop (caller memory, grid->count elements)
 * @param index         receives the element that failed (caller memory; may be NULL)
 * @param threads_used  receives the number of threads that ran (caller memory; may be NULL)
 * @param err           receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field (nothing computed); MW_ENOMEM
 *         (threads); or MW_ENOCONV / MW_ERANGE of the lowest failing element */
int mw_stability_bounds_grid(const mw_bounds_grid *grid, mw_model model, int method, int threads,
                             mw_bounds *out, size_t *index, int *threads_used,
                             mw_param_error *err);

/** The frequency response of Lbar as real and imaginary parts: discrete at
 * z = e^{j w T}, continuous at s = j w.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param w      angular frequencies w[i] [rad/s] (caller memory, len doubles, read only)
 * @param re     receives Re Lbar [1/kg] (caller memory, len doubles)
 * @param im     receives Im Lbar [1/kg] (caller memory, len doubles)
 * @param len    number of frequencies
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_loop_response(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                     mw_model model, const double *w, double *re, double *im, int len,
                     mw_param_error *err);

/** Lbar = L/M [1/kg] as the rational function the analysis uses, with the
 * z = 1 (s = 0) cancellation already made: ascending coefficients, num[j] and
 * den[j] multiply z^j (discrete, delay z^-k included) or s^j (continuous, the
 * delay exp(-s *delay_s) with delay_s = T/2 + k T kept apart; discrete: 0).
 * This is what python-control users get as a TransferFunction.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param num      receives the numerator coefficients, num/den = Lbar [1/kg]
 *                 (caller memory, MW_POLY_MAX_DEGREE + 1 doubles)
 * @param num_deg  receives the numerator degree (caller memory)
 * @param den      receives the denominator coefficients, num/den = Lbar [1/kg]
 *                 (caller memory, MW_POLY_MAX_DEGREE + 1 doubles)
 * @param den_deg  receives the denominator degree (caller memory)
 * @param delay_s  receives the continuous delay T/2 + k T [s], 0 for discrete
 *                 (caller memory, 1 double)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE / MW_ENOCONV when
 *         the computation fails (a non-finite coefficient, a root or
 *         eigenvalue iteration that does not converge) */
int mw_loop_polynomials(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        mw_model model, double *num, int *num_deg, double *den, int *den_deg,
                        double *delay_s, mw_param_error *err);

/** The exact ZOH equivalent (eq. 9) of G(s) = 1/((m+me)s^2 + (b+be)s + ke):
 * G(z) = (num[1] z + num[0]) / (z^2 + den[1] z + den[0]) [m/N], before any
 * cancellation (with ke = 0, den has the root z = 1 exactly).
 * @param dev  the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env  the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param T    sample period T [s], in [1e-6, 1]
 * @param num  receives num[0], num[1] [m/N] (caller memory, 2 doubles)
 * @param den  receives den[0], den[1] of the monic denominator [1] (caller memory, 2 doubles)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; or MW_ERANGE when a coefficient
 *         is not finite */
int mw_plant_zoh(const mw_device *dev, const mw_env *env, double T, double num[2],
                 double den[2], mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
