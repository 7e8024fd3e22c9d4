/* SPDX-License-Identifier: BSD-3-Clause */
/* law_n.h: the force law of law.h over m Cartesian channels of an n-joint
 * device, the multi-DOF law of mdof.h with M_v = M I:
 *     x   = x_q (the caller's fk of the quantized joints) or J q_q   [m]
 *     F_k = mw_law_step(channel k, x_k),  k = 0..m-1                  [N]
 *     tau = J^T F                                                     [N m or N]
 * J [m/rad or 1] the m x n row-major Jacobian at the quantized joints,
 * supplied by the caller every step (it changes with the configuration).
 * Sign as law.h: tau is the feedback torque; the actuators are commanded
 * tau_act = -tau. Each channel is a whole mw_law (its own filter state,
 * renderer, saturation at +-F_max and fault latch), so a fault on one axis
 * gives 0 N on that axis only.
 * No allocation, no globals: the caller owns the channels (an array of m
 * mw_law) and the mw_law_n; mw_law_n_init is the explicit init. At n = m = 1
 * with J = 1 the torque is bit-identical to mw_law_step's force (tests). */
#ifndef MWIDTH_LAW_N_H
#define MWIDTH_LAW_N_H

#include "mwidth/errors.h"
#include "mwidth/law.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_LAW_N_MAX 6    /* joints and Cartesian channels */

typedef struct mw_law_n {
    /* private: */
    mw_law *ch;           /* m channels (caller memory) */
    int     n, m;
    unsigned status;      /* OR of the channels' MW_LAW_* bits at the last step */
} mw_law_n;

/** Initialises m channels, each with cfg (mw_law_init), UNPRIMED.
 * @param law       the n-axis law (caller memory)
 * @param channels  storage for m laws (caller memory, kept by the law)
 * @param n         joints, 1..MW_LAW_N_MAX
 * @param m         Cartesian channels, 1..MW_LAW_N_MAX
 * @param cfg       the configuration of every channel, copied (caller memory, read only)
 * @param err       receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming n, m or the cfg field */
int mw_law_n_init(mw_law_n *law, mw_law *channels, int n, int m, const mw_law_config *cfg,
                  mw_param_error *err);

/** Primes every channel at x0 (mw_law_reset per channel).
 * @param law  the n-axis law (caller memory)
 * @param x0   Cartesian positions [m] (caller memory, m doubles, read only) */
void mw_law_n_reset(mw_law_n *law, const double *x0);

/** One sample: F_k = mw_law_step(channel k, x_k), tau = J^T F.
 * @param law  the n-axis law (caller memory)
 * @param J    the Jacobian at the quantized joints [m/rad or 1] (caller memory, m x n
 *             row-major, read only)
 * @param qq   quantized joint positions [rad or m] (caller memory, n doubles, read
 *             only); used only when x is NULL: x = J qq
 * @param x    the channels' positions [m] (caller memory, m doubles, read only), or NULL
 * @param tau  receives the feedback torques [N m or N] (caller memory, n doubles)
 * @return the OR of the channels' MW_LAW_* status bits */
unsigned mw_law_n_step(mw_law_n *law, const double *J, const double *qq, const double *x,
                       double *tau);

/** Changes M on every channel, keeping the filter states.
 * @param law   the n-axis law (caller memory)
 * @param M_kg  virtual mass [kg], finite, |M| <= 1000
 * @param err   receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming M (M unchanged) */
int mw_law_n_set_M(mw_law_n *law, double M_kg, mw_param_error *err);

/** The OR of the channels' status bits at the last step.
 * @param law  the n-axis law (caller memory, read only)
 * @return MW_LAW_* bits */
unsigned mw_law_n_status(const mw_law_n *law);

#ifdef __cplusplus
}
#endif
#endif
