/* SPDX-License-Identifier: BSD-3-Clause */
/* renderer.h: Z-Width. The map C(z) from the quantized position x_q [m] to
 * the feedback force F [N] (law.h's sign: the actuator applies F_act = -F),
 * for two renderers, and the paper's analyses with C(z) in place of
 * M D(z) H(z) (the loop's filter, mw_loop.filter):
 *
 * direct (Colgate & Schenkel's virtual wall plus the eq. 4 mass term):
 *     F(k) = K x_q(k) + B (1 - z^-1)/T x_q(k) + M H(z) D(z) x_q(k)
 *   K [N/m] on x_q, B [N*s/m] on the unfiltered backward difference, M [kg].
 *
 * indirect (a virtual coupling to a proxy mass, Brown & Colgate; Adams &
 * Hannaford), exactly this discretisation:
 *     F_c(k)   = Kc (x_q(k) - x_p(k)) + Bc ((x_q(k) - x_q(k-1))/T - v_p(k))
 *     v_p(k+1) = v_p(k) + T F_c(k)/Mp        (semi-implicit Euler)
 *     x_p(k+1) = x_p(k) + T v_p(k+1)
 *     F(k)     = F_c(k)                      (the actuator applies -F_c)
 *   so C(z) = Mp (z-1)^2 (Kc T z + Bc (z-1)) / (T z (Mp (z-1)^2 + Bc T (z-1) + Kc T^2 z)),
 *   Mp > 0 [kg], Kc > 0 [N/m], Bc >= 0 [N*s/m]; the filter does not enter.
 *
 * Each analysis varies one parameter p with the others fixed: K, B or M for
 * the direct renderer, Mp, Kc or Bc (MW_VARY_M, _K, _B) for the indirect one.
 * The closed loop 1 + G(z) z^-k C(z) = 0 (G the exact ZOH plant, k the
 * delay) is affine in p for both: Q0(v) + p Q1(v) in v = (z - 1)/(z + 1).
 * Factors common to every term at v = 0 (z = 1) are removed exactly: they
 * are the free translation of a device not held by the environment (ke = 0)
 * that the renderer does not hold either (no K; for the indirect renderer
 * device and proxy translate together), one closed-loop eigenvalue at
 * exactly 1 per free integrator, which neither rendering nor delay can move.
 * The loop model is the discrete one (eq. 22); MW_MODEL_CONTINUOUS is for the
 * M renderer of stability.h alone. */
#ifndef MWIDTH_RENDERER_H
#define MWIDTH_RENDERER_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/device.h"
#include "mwidth/stability.h"
#include "mwidth/noise.h"
#include "mwidth/law.h"

#ifdef __cplusplus
extern "C" {
#endif

/* mw_renderer_kind and mw_renderer: law.h (the law renders the same value) */

typedef enum mw_vary {
    MW_VARY_M = 0,              /* direct: M [kg]; indirect: Mp [kg] */
    MW_VARY_K = 1,              /* direct: K [N/m]; indirect: Kc [N/m] */
    MW_VARY_B = 2               /* direct: B [N*s/m]; indirect: Bc [N*s/m] */
} mw_vary;

/* a range of the varied parameter, in its unit */
typedef struct mw_range {
    double min, max;            /* -HUGE_VAL / +HUGE_VAL if unbounded; NAN if the given value is not in any */
    double omega_min, omega_max; /* the frequency [rad/s] that limits each side, NAN if none */
    int    given_ok;            /* 1: the renderer's own value of p lies inside (min, max) */
} mw_range;

/* mw_renderer_default and mw_renderer_check: law.h */
/** The name of the varied parameter, as the CLI spells it.
 * @param kind  an mw_renderer_kind
 * @param vary  an mw_vary
 * @return "K", "B", "M" (direct) or "Kc", "Bc", "Mp" (indirect), static; NULL if out of range */
const char *mw_vary_name(int kind, int vary);

/** C(e^{j w T}) [N/m], the renderer's force per unit position (the loop's filter for M).
 * @param loop  T [s], filter, delay (not applied here) (caller memory, read only)
 * @param r     the renderer (caller memory, read only)
 * @param w     len angular frequencies [rad/s], 0 < w <= pi/T (caller memory, read only)
 * @param re    receives Re C [N/m] (caller memory, len doubles)
 * @param im    receives Im C [N/m] (caller memory, len doubles)
 * @param len   the number of frequencies
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_renderer_response(const mw_loop *loop, const mw_renderer *r, const double *w, double *re,
                         double *im, size_t len, mw_param_error *err);

/** The stable range of the varied parameter with the others fixed (eq. 21
 * with C(z)): the interval of p around the renderer's own value in which the
 * closed loop is stable. If that value is itself unstable, given_ok = 0 and
 * min = max = NAN.
 * @param dev     the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env     the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop    T [s], filter, delay [samples] (caller memory, read only)
 * @param r       the renderer (caller memory, read only)
 * @param vary    MW_VARY_M, MW_VARY_K or MW_VARY_B
 * @param method  MW_BOUNDS_DEFAULT (crossings confirmed by poles), MW_BOUNDS_CROSSINGS or MW_BOUNDS_POLES
 * @param out     receives the range (caller memory)
 * @param err     receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ERANGE / MW_ENOCONV if the computation fails */
int mw_renderer_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                       const mw_renderer *r, mw_vary vary, int method, mw_range *out,
                       mw_param_error *err);

/** The spectral radius of the closed loop for the renderer as given (< 1: stable;
 * the eigenvalues at exactly 1 of the free translation excluded, see above).
 * @param dev     the device (caller memory, read only)
 * @param env     the environment (caller memory, read only)
 * @param loop    T [s], filter, delay [samples] (caller memory, read only)
 * @param r       the renderer (caller memory, read only)
 * @param radius  receives max |z| [1] (caller memory, 1 double)
 * @param err     receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ERANGE / MW_ENOCONV if the roots fail */
int mw_renderer_radius(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                       const mw_renderer *r, double *radius, mw_param_error *err);

/** The passive range of the varied parameter (eq. 11 with C(z)):
 *     b > (T/2)/(1 - cos wT) Re{(1 - e^{-j w T}) C(e^{j w T}) e^{-j k w T}},  0 < w <= pi/T.
 * For the direct renderer C is affine in p and the range is exact from the
 * worst frequency of each side; for K + B with no delay it is Colgate and
 * Schenkel's b > K T/2 + |B|. For the indirect renderer the range around the
 * given value is found by bisection on the worst-case margin. The test on
 * 0 < w <= pi/T misses what lies on the unit circle's ends and off it, so:
 * a spring K < 0 is never passive (its impedance K T/(1 - z^-1) has a pole
 * at z = 1 with residue K; varying K, min >= 0 with omega_min = 0), and an indirect
 * renderer is passive only with a strictly stable proxy recursion
 * (Kc T^2 + 2 Bc T < 4 Mp and 0 < Bc T < 2 Mp). given_ok = 0
 * (min = max = NAN) if the given value is not passive.
 * @param b     the device's physical damping b [N*s/m], >= 0
 * @param loop  T [s], filter, delay [samples] (caller memory, read only)
 * @param r     the renderer (caller memory, read only)
 * @param vary  MW_VARY_M, MW_VARY_K or MW_VARY_B
 * @param out   receives the range (caller memory)
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_renderer_passivity(double b, const mw_loop *loop, const mw_renderer *r, mw_vary vary,
                          mw_range *out, mw_param_error *err);

/** ||C||_1 [N/m], the l1 norm of the renderer's impulse response from x_q to
 * F, and the noise condition generalised from eqs. 34-37: quantization is
 * dissipated by Coulomb friction when (delta/2) ||C||_1 <= c. Summed with the
 * certified tail of norm.h (for the direct renderer K, B and the filter's
 * closed form combine exactly only when K = B = 0; the sum is used always).
 * @param loop        T [s], filter (caller memory, read only)
 * @param r           the renderer (caller memory, read only)
 * @param rel_tol     stop when tail_bound <= rel_tol * l1 [1], in [1e-15, 1)
 * @param l1          receives the sum [N/m] (caller memory, 1 double)
 * @param tail_bound  receives the bound on the rest [N/m] (caller memory, 1 double)
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ERANGE if C is unstable (the
 *         indirect proxy against a fixed device: its own poles outside the circle);
 *         MW_ENOCONV as mw_filter_norm_l1() */
int mw_renderer_norm_l1(const mw_loop *loop, const mw_renderer *r, double rel_tol, double *l1,
                        double *tail_bound, mw_param_error *err);

/** Effective impedance of the closed loop, eq. (40) with C(z):
 *     Z(jw) = Mt jw + Bt + ke/(jw) + C(e^{jwT}) e^{-jwkT} (1 - e^{-jwT})/(jwT) / (jw)
 * (ZOH and delay as in accuracy.h); effective mass Im Z / w [kg], damping Re Z [N*s/m].
 * @param dev   the device (caller memory, read only)
 * @param env   the environment (caller memory, read only)
 * @param loop  T [s], filter, delay [samples] (caller memory, read only)
 * @param r     the renderer (caller memory, read only)
 * @param w     len angular frequencies [rad/s], > 0 (caller memory, read only)
 * @param re    receives Re Z [N*s/m] (caller memory, len doubles)
 * @param im    receives Im Z [N*s/m] (caller memory, len doubles)
 * @param len   the number of frequencies
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_renderer_impedance(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                          const mw_renderer *r, const double *w, double *re, double *im,
                          size_t len, mw_param_error *err);

/** The describing-function limit cycle of eqs. (27)-(28) with C(z): the
 * quantizer's gain N(A) scales the whole loop, so a cycle sits at a phase
 * crossover w_i of L = G z^-k C with N(A) = g_i, g_i = -1/L(e^{j w_i T}) the
 * crossing's critical gain (> 0); out->A is the small-amplitude branch
 * 2/(pi g_i) (g_i > 2/pi), from the crossing nearest the loop's own gain 1
 * from above (the one that limits stability: g_max of the gain's range).
 * @param dev    the device (caller memory, read only)
 * @param env    the environment (caller memory, read only)
 * @param loop   T [s], filter, delay [samples] (caller memory, read only)
 * @param r      the renderer (caller memory, read only)
 * @param delta  encoder resolution delta [m], > 0
 * @param out    receives the prediction (caller memory)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_renderer_limit_cycle(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                            const mw_renderer *r, double delta, mw_limit_cycle *out,
                            mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
