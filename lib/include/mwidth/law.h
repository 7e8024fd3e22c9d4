/* SPDX-License-Identifier: BSD-3-Clause */
/* law.h: the direct virtual-mass force law, eq. (4) of the M-Width paper:
 *     F_a(k) = M * H(z)^n * D(z) * x_q(k)          [N]
 * x_q quantized position [m], D(z) eq. (2), H(z) eq. (3), M virtual mass [kg]
 * (M > 0 adds mass, M < 0 compensates it). The output saturates at +-F_max [N].
 *
 * Sign: F is the force of the feedback path of Fig. 1(b), which enters the plant
 * with a minus sign (characteristic polynomial 1 + L, eqs. 14 and 22; closed-loop
 * impedance (1 + G D H^n M)/(s G) -> (m + M) s at low frequency, eq. 40). The
 * actuator therefore applies  F_act = -F : with M > 0 it pushes against the
 * measured acceleration and the robot feels heavier.
 *
 * All checking is in mw_law_init(); the per-sample path only guards its input:
 * a non-finite x_q (or an internal overflow) latches a fault and the output is
 * 0 N until mw_law_reset(). No allocation, no globals: `static mw_law law;`
 * works on a controller with no heap.
 *
 * The low-pass is H(z)^n of eq. (3) (cfg.filter all zero), or any filter of
 * filter.h (cfg.filter from mw_filter_init*(), n = f0 = w0 = 0): F = M H D x_q.
 *
 * At rest the low-pass state (filtered accelerations, m/s^2) decays
 * towards 0 and would sink into subnormal numbers, which are 40-100x slower
 * to compute on. When the output is below MW_LAW_FLUSH_ACC = eps and every
 * state entry is below its threshold, the law sets the whole state (and that
 * sample's force) to exact 0. What that drops, for ever, without input:
 *  - the cascade (threshold eps per section): its state's future is bounded
 *    by the sum of its sections (each a positive filter of DC gain 1), so at
 *    most n * eps * |M| <= 8 * 1e-30 * 1000 = 8e-27 N;
 *  - sections (direct form II transposed, z1 z2 per row): row i's free
 *    response is g_i * (z1 + z2 z^-1), g_i the impulse response of
 *    1/(1 + a1 z^-1 + a2 z^-2), and passes the rows after it, so z1, z2 of
 *    row i are flushed below eps / (2 ns G_i H_i), with G_i >= ||g_i||_1 and
 *    H_i >= ||h_{i+1} ... h_last||_1 bounded at init from the coefficients
 *    (law.c); a flush drops at most eps * |M| <= 1e-27 N. (An absolute
 *    threshold would not do: a design puts its gain, (w0 T)^order, in the
 *    first row, whose state the later rows amplify by up to 1e30.) The
 *    thresholds are above 1e-69 for Butterworth and Bessel orders 1..8 at
 *    any cut-off the law accepts; a user filter whose bound overflows gets
 *    threshold 0 for that row (never flushed: the plain recurrence).
 * Both are some 20 orders of magnitude under one encoder count of any device
 * (delta/T^2 * M with delta >= 1e-9 m, T <= 1 s), and over 200 decades above
 * the subnormal range, so the flush comes long before any subnormal. Whenever
 * nothing is flushed the forces are bit-identical to the unflushed recurrence.
 * The caller's floating-point environment (FTZ/DAZ) is never changed.
 *
 * Renderers (renderer.h's equations; cfg.renderer, all zero = the above):
 *  - direct with a wall, K != 0 or B != 0 [N/m, N*s/m]:
 *        F(k) = K (x_q(k) - x_0) + (B/T) (x_q(k) - x_q(k-1)) + M H(z) D(z) x_q(k)
 *    the spring on x_q, the damper on the unfiltered backward difference
 *    (B/T computed once at init), the mass term as above. x_0 is the wall's
 *    rest position, the x0 of mw_law_reset (or the first input of an
 *    UNPRIMED law): the spring force is K (x - x0), zero at rest there.
 *    K = B = 0 runs today's path, bit-identical.
 *  - indirect (a virtual coupling Kc, Bc to a proxy mass Mp), per sample:
 *        F_c(k)   = Kc (x_q(k) - x_p(k)) + Bc ((x_q(k) - x_q(k-1)) (1/T) - v_p(k))
 *        v_p(k+1) = v_p(k) + (T/Mp) F_c(k)        (semi-implicit Euler)
 *        x_p(k+1) = x_p(k) + T v_p(k+1)
 *        F(k)     = F_c(k), saturated at +-F_max
 *    (1/T and T/Mp computed once at init). At rest the damped proxy decays
 *    towards x_q, and at x_q = 0 into subnormal numbers: after a sample with
 *    0 < |F_c| < MW_LAW_FLUSH_ACC, if |x_q - x_p| < MW_LAW_FLUSH_ACC [m] and
 *    |v_p| < MW_LAW_FLUSH_ACC [m/s], the proxy is set exactly at rest at that
 *    x_q before the next sample: a state 20 orders of magnitude under one
 *    encoder count, whose force is at most (Kc + Bc) 1e-30 <= 2e-21 N.
 *    The proxy integrates the
 *    unsaturated F_c: it is the virtual object of the analysis (renderer.h),
 *    and the actuator's limit does not act on it. mw_law_reset(x0) puts the
 *    proxy at x0 at rest (zero force). M and the filter (checked as above)
 *    do not enter; mw_law_set_M changes M only.
 * A non-finite force latches the fault as above (a proxy state that
 * overflows gives one on the next sample at the latest). */
#ifndef MWIDTH_LAW_H
#define MWIDTH_LAW_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/diff.h"
#include "mwidth/lowpass.h"
#include "mwidth/filter.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum mw_renderer_kind {
    MW_RENDERER_DIRECT   = 0,   /* K + B (1 - z^-1)/T + M H D */
    MW_RENDERER_INDIRECT = 1    /* virtual coupling Kc, Bc to a proxy mass Mp */
} mw_renderer_kind;

/* a renderer's parameters, the value the analyses of renderer.h take */
typedef struct mw_renderer {
    mw_renderer_kind kind;
    double K, B, M;             /* direct: [N/m], [N*s/m], [kg], finite (|M| <= 1000) */
    double Mp, Kc, Bc;          /* indirect: [kg] > 0, [N/m] > 0, [N*s/m] >= 0, finite */
} mw_renderer;

typedef struct mw_law_config {
    double M;      /* virtual mass [kg], either sign, |M| <= 1000 kg */
    int    n;      /* number of first-order low-pass sections, 0..8 */
    double f0;     /* filter cut-off [Hz], 1e-4/(2 pi T) <= f0 < 1/(2T); or 0 to use w0 */
    double w0;     /* filter cut-off [rad/s], 1e-4/T <= w0 < pi/T; or 0 to use f0 */
    double T;      /* sample period [s], 1e-6..1 */
    double F_max;  /* force limit [N], > 0: output saturates at +-F_max */
    mw_filter filter; /* the low-pass in place of H(z)^n: all zero (the default) for
                    * the cascade of n sections at f0 / w0; else a filter from
                    * mw_filter_init*() with filter.T == T, and n = f0 = w0 = 0
                    * (mw_filter_resolve) */
    /* the renderer (see above); all zero: the mass law of eq. (4) alone */
    mw_renderer_kind renderer; /* MW_RENDERER_DIRECT or MW_RENDERER_INDIRECT */
    double K;      /* direct: wall stiffness [N/m], finite, |K| <= 1e9 */
    double B;      /* direct: wall damping [N*s/m], finite, |B| <= 1e9 */
    double Mp;     /* indirect: proxy mass [kg], 0 < Mp <= 1000 */
    double Kc;     /* indirect: coupling stiffness [N/m], 0 < Kc <= 1e9 */
    double Bc;     /* indirect: coupling damping [N*s/m], 0 <= Bc <= 1e9 */
} mw_law_config;

/* flush threshold of the filter state [m/s^2], see above */
#define MW_LAW_FLUSH_ACC 1e-30

/* status bits of mw_law_status() */
#define MW_LAW_SATURATED 0x1u  /* the last output was clipped to +-F_max */
#define MW_LAW_FAULT     0x2u  /* fault latched: output is 0 N until reset */
#define MW_LAW_UNPRIMED  0x4u  /* no history yet: the next step primes at its input */

typedef struct mw_law {
    /* private: */
    double     M, F_max;
    double     K, B_T, x0;     /* direct wall: K [N/m], B/T [N/m], rest position [m] */
    double     Kc, Bc, inv_T, T, T_Mp;   /* indirect: [N/m], [N*s/m], 1/T, T [s], T/Mp [s/kg] */
    double     xp, vp;         /* indirect: proxy position [m] and velocity [m/s] */
    mw_diff2   d;
    mw_filter  f;          /* the configured low-pass (mw_filter_resolve) */
    mw_filter_state s;     /* its state: filtered accelerations [m/s^2] */
    int        cascade;    /* f is the cascade (1) or sections (0) */
    int        count;      /* its sections: the cascade's n, else rows */
    double     flush[2 * MW_FILTER_MAX_SECTIONS];  /* per state entry [m/s^2], see above */
    unsigned   mode;           /* the renderer's bits of status (law.c) */
    unsigned   status;
    unsigned long long saturations;   /* saturated samples since init */
} mw_law;

/** The default: direct, K = B = M = 0 (no force); Mp = 1 kg, Kc = 1000 N/m, Bc = 0.
 * @param r  the renderer to fill (caller memory) */
void mw_renderer_default(mw_renderer *r);
/** Checks kind and the parameters the kind uses.
 * @param r    the renderer (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming "kind", "K", "B", "M", "Mp", "Kc" or "Bc" */
int mw_renderer_check(const mw_renderer *r, mw_param_error *err);
/** Fills the default configuration: M = 0 kg, n = 2, f0 = 25 Hz, w0 = 0,
 * T = 1 ms, F_max = 10 N, filter all zero (the cascade), the direct renderer
 * with K = B = 0 and Mp = Kc = Bc = 0.
 * @param cfg  the configuration to fill (caller memory) */
void   mw_law_config_default(mw_law_config *cfg);
/** Checks a configuration against the ranges of mw_law_config's fields; a
 * given filter by mw_filter_resolve (mw_filter_validate: stable, unit DC
 * gain, consistent; filter.T == T; n = f0 = w0 = 0), naming the filter's
 * field as mw_filter_validate does ("sos[i]", "sos", ...; "filter.T").
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field and its range */
int    mw_law_config_check(const mw_law_config *cfg, mw_param_error *err);
/** The analysis value of a law configuration (renderer.h): kind, K, B, M
 * (direct), Mp, Kc, Bc (indirect), as configured (not checked: see
 * mw_law_config_check).
 * @param cfg  the configuration (caller memory, read only)
 * @param r    receives the renderer (caller memory) */
void   mw_law_renderer(const mw_law_config *cfg, mw_renderer *r);
/** Validates cfg (as mw_law_config_check) and initialises the law UNPRIMED:
 * the first mw_law_step() primes the history at its own input, so starting on
 * a device at rest gives 0 N wherever it is.
 * @param law  the law state (caller memory, e.g. `static mw_law law;`; no allocation)
 * @param cfg  the configuration, copied (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field (then the law is not usable) */
int    mw_law_init(mw_law *law, const mw_law_config *cfg, mw_param_error *err);
/** Primes differentiator and filter history at x0 (device at rest there):
 * stepping x_q = x0 gives exactly 0 N, for every renderer (a wall's rest
 * position becomes x0; the indirect proxy rests at x0). Clears a latched fault. A law primed at
 * 0 instead and started at x0 would kick with M*(1-a)^n*x0/T^2 newtons.
 * @param law   the law state, initialised by mw_law_init (caller memory)
 * @param x0_m  position x0 [m] */
void   mw_law_reset(mw_law *law, double x0_m);
/** One sample of eq. (4): the force from the quantized position.
 * @param law   the law state, initialised by mw_law_init (caller memory)
 * @param xq_m  quantized position x_q [m]
 * @return force F [N], saturated at +-F_max (sets MW_LAW_SATURATED); a
 *         non-finite x_q or an internal overflow gives 0 N and latches
 *         MW_LAW_FAULT (0 N until mw_law_reset) */
double mw_law_step(mw_law *law, double xq_m);
/** Batch form of mw_law_step, bit-identical to the step loop.
 * @param law      the law state, initialised by mw_law_init (caller memory)
 * @param xq_m     quantized positions x_q [m] (caller memory, len doubles, read only)
 * @param force_n  receives the forces F [N] (caller memory, len doubles;
 *                 in-place, force_n == xq_m, is allowed)
 * @param len      number of samples
 * @return MW_OK, or MW_EFAULT if a fault is latched at the end */
int    mw_law_run(mw_law *law, const double *xq_m, double *force_n, size_t len);
/** Changes M keeping the filter state.
 * @param law   the law state, initialised by mw_law_init (caller memory)
 * @param M_kg  virtual mass M [kg], finite, |M| <= 1000
 * @param err   receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming M (M unchanged) */
int    mw_law_set_M(mw_law *law, double M_kg, mw_param_error *err);
/** The energy the renderer stores after the last step [J]: for the indirect
 * renderer its coupling spring and proxy, 1/2 Kc (x_q - x_p)^2 + 1/2 Mp v_p^2;
 * for the direct one the wall's spring, 1/2 K (x_q - x0)^2 (negative for
 * K < 0; the rendered mass's kinetic energy, zero at rest, is not counted).
 * 0 J unprimed or faulted. For an energy observer (mw_watch_step_stored).
 * @param law  the law state (caller memory, read only)
 * @return the stored energy [J] */
double mw_law_stored_energy(const mw_law *law);
/** The status bits of the last step.
 * @param law  the law state (caller memory, read only)
 * @return MW_LAW_* bits (MW_LAW_SATURATED, MW_LAW_FAULT, MW_LAW_UNPRIMED) */
unsigned mw_law_status(const mw_law *law);
/** Number of saturated samples since init.
 * @param law  the law state (caller memory, read only)
 * @return the count [samples] */
unsigned long long mw_law_saturations(const mw_law *law);

#ifdef __cplusplus
}
#endif
#endif
