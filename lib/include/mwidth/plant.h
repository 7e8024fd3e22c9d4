/* SPDX-License-Identifier: BSD-3-Clause */
/* plant.h: the continuous part of the nonlinear hybrid model of Fig. 1(b) of
 * the M-Width paper, advanced one sample period T at a time:
 *
 *     (m + me) x'' = F_act + F_ext - (b + be) x' - ke x - c sgn(x')      (eqs. 1, 8)
 *
 * device m [kg], b [N*s/m], Coulomb friction c [N], encoder delta [m/count];
 * rigidly coupled environment me [kg], be [N*s/m], ke [N/m] (spring at rest
 * at x = 0). F_act and F_ext [N] are held constant over the sample (ZOH).
 *
 * Sign convention (used by the simulator, the analysis and the daemon alike):
 * positive F_act and F_ext push in +x. The force law's output
 * F = M H(z)^n D(z) x_q (eq. 4, law.h) is the feedback force of Fig. 1(b),
 * which enters the plant with a minus sign, so the actuator is commanded
 *     F_act = -F.
 * Then x = G (F_ext - M D H^n x), the loop is 1 + G D H^n z^-k M (eq. 22) and
 * the closed-loop impedance (1 + G D H^n M)/(s G) (eq. 40) tends to (m + M) s
 * at low frequency: M > 0 adds mass, M < 0 compensates it.
 *
 * Integration is exact: between friction events the motion is linear with a
 * constant input, integrated with the matrix exponential of the 2x2 state
 * matrix (computed at init for T, and on demand for a fraction of T). Friction
 * is Karnopp's stick-slip model with the velocity zero crossing located inside
 * the sample (no velocity window is needed because the crossing is found, to
 * ~1e-15 s, by a bracketed root search on the exact solution): at v = 0 the
 * body sticks while |F_act + F_ext - ke x| <= c (the static friction holds it,
 * v stays exactly 0) and otherwise slides in the direction of the net force.
 * The actuator force is clipped to +-F_act_max first.
 *
 * Encoder: counts = floor(x / delta), as mw_quantize_counts() (quantize.h),
 * clamped to the int32 range. No allocation, no globals: `static mw_plant p;`
 * works.
 *
 * At rest without friction the state decays exponentially towards 0 and
 * would sink into subnormal numbers (40-100x slower arithmetic): in the
 * linear case a position below MW_PLANT_FLUSH_X or a velocity below
 * MW_PLANT_FLUSH_V is set to exact 0. Both are 1e-30 (m, m/s), some 20
 * orders of magnitude under one encoder count or any measurable speed and
 * far above the subnormal range; the trajectory is bit-identical whenever
 * nothing is flushed. The floating-point environment is never changed. */
#ifndef MWIDTH_PLANT_H
#define MWIDTH_PLANT_H

#include <stdint.h>
#include "mwidth/errors.h"
#include "mwidth/device.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_PLANT_FLUSH_X 1e-30   /* [m], see above */
#define MW_PLANT_FLUSH_V 1e-30   /* [m/s], see above */

typedef struct mw_plant_config {
    mw_device dev;       /* m [kg], b [N*s/m], c [N] Coulomb, delta [m/count] encoder */
    mw_env    env;       /* me [kg], be [N*s/m], ke [N/m]: rigidly coupled environment */
    double    T;         /* sample period [s], 1e-6..1: the interval one mw_plant_advance() integrates */
    double    F_act_max; /* actuator force limit [N] > 0 (the plant clips what it is given) */
    double    x_max;     /* divergence bound on |x| [m] > 0; 0 selects the default 1 m */
    double    v_max;     /* divergence bound on |v| [m/s] > 0; 0 selects the default 100 m/s */
} mw_plant_config;

/* mw_plant_stuck() and mw_plant_clipped() */
typedef struct mw_plant {
    /* private: */
    double mt, bt, ke, c, delta, T, F_act_max, x_max, v_max;
    double A10, A11;          /* state matrix [[0, 1], [A10, A11]] = [[0,1],[-ke/mt, -bt/mt]] */
    double Phi[4], g[2];      /* exp(A h) row-major and its input column for u = 1 N, h = T/nsub */
    double h;                 /* sub-step [s]: h < pi/omega_d so v has at most one zero per sub-step */
    int    nsub;              /* sub-steps per sample, >= 1 */
    double x, v;              /* state: position [m], velocity [m/s] */
    int    stuck;             /* 1 while static friction holds the body (v == 0) */
    int    clipped;           /* 1 if the last F_act was clipped to +-F_act_max */
    unsigned long long events;/* friction events (stops, breakaways) since reset */
} mw_plant;

/** Fills the default configuration: the Phantom-l2 device of Table IV
 * (m = 0.094 kg, b = 0.13 N*s/m, c = 0.11 N, delta = 52.5 um), no environment,
 * T = 1 ms, F_act_max = 10 N, default bounds.
 * @param cfg  the configuration to fill (caller memory) */
void    mw_plant_config_default(mw_plant_config *cfg);
/** Checks the device (mw_device_check), environment (mw_env_check), T in
 * [1e-6, 1] s, F_act_max > 0, x_max, v_max >= 0, all finite.
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int     mw_plant_config_check(const mw_plant_config *cfg, mw_param_error *err);
/** Validates cfg (as mw_plant_config_check) and initialises the plant, which
 * starts at rest at x = 0.
 * @param p    the plant state (caller memory, e.g. `static mw_plant p;`; no allocation)
 * @param cfg  the configuration, copied (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int     mw_plant_init(mw_plant *p, const mw_plant_config *cfg, mw_param_error *err);
/** Sets the state; v0 = 0 starts stuck if the spring force is within c.
 * @param p       the plant state, initialised by mw_plant_init (caller memory)
 * @param x0_m    position x0 [m]
 * @param v0_m_s  velocity v0 [m/s] */
void    mw_plant_reset(mw_plant *p, double x0_m, double v0_m_s);
/** Integrates one period T, exact for the linear part, friction events inside
 * the sample.
 * @param p        the plant state, initialised by mw_plant_init (caller memory)
 * @param F_act_N  actuator force F_act [N], held (ZOH), clipped to +-F_act_max
 * @param F_ext_N  external force F_ext [N], held (ZOH)
 * @return MW_OK; MW_EDIVERGED when |x| > x_max or |v| > v_max afterwards (the
 *         state is kept, the next call integrates on); or MW_EINVAL for a
 *         non-finite input (state unchanged) */
int     mw_plant_advance(mw_plant *p, double F_act_N, double F_ext_N);
/** The true position.
 * @param p  the plant state (caller memory, read only)
 * @return x [m] */
double  mw_plant_position(const mw_plant *p);
/** The velocity.
 * @param p  the plant state (caller memory, read only)
 * @return v [m/s] */
double  mw_plant_velocity(const mw_plant *p);
/** The encoder count.
 * @param p  the plant state (caller memory, read only)
 * @return floor(x/delta) [counts], clamped to the int32 range */
int32_t mw_plant_counts(const mw_plant *p);
/** Whether static friction holds the body.
 * @param p  the plant state (caller memory, read only)
 * @return 1 while static friction holds it (v == 0), else 0 */
int     mw_plant_stuck(const mw_plant *p);
/** Whether the last actuator force was clipped.
 * @param p  the plant state (caller memory, read only)
 * @return 1 if the last F_act was clipped to +-F_act_max, else 0 */
int     mw_plant_clipped(const mw_plant *p);
/** Friction events (stops and breakaways) since the last reset.
 * @param p  the plant state (caller memory, read only)
 * @return the count [events] */
unsigned long long mw_plant_events(const mw_plant *p);
/** The exact flow of the linear part with constant input, (x, v) -> (x', v'),
 * ignoring friction switching. For tests and analysis; not on the per-sample path.
 * @param p      the plant state, for its matrices (caller memory, read only;
 *               its own x, v are not used)
 * @param t_s    time t [s], in [0, 1]
 * @param u_N    constant input u [N] (= F_act + F_ext - c sgn v of the phase)
 * @param x_m    in: x [m]; out: x' [m] (caller memory, 1 double)
 * @param v_m_s  in: v [m/s]; out: v' [m/s] (caller memory, 1 double) */
void    mw_plant_flow(const mw_plant *p, double t_s, double u_N, double *x_m, double *v_m_s);

#ifdef __cplusplus
}
#endif
#endif
