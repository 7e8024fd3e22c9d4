/* SPDX-License-Identifier: BSD-3-Clause */
/* accuracy.h: the closed-loop impedance the operator feels, eq. (40) of the
 * M-Width paper, and its effective mass and damping (Sec. VI, Figs. 12-13,
 * after Colonnese et al. 2014):
 *     Z(jw) = F_e/V = (1 + G D H^n M e)/(s G) = Mt s + Bt + K/s + M C(s)/s,
 * G of eq. (8) (Mt = m + me, Bt = b + be, K = ke), s = jw, and the control path
 *   continuous: C = D(s) H(s)^n e^{-s(T/2 + kT)}                  (eqs. 5-7)
 *   discrete:   C = D(e^{jwT}) H(e^{jwT})^n e^{-jwkT} (1 - e^{-jwT})/(jwT),
 *               the sampled law with the ZOH's fundamental response.
 * Written Z(jw) = E_D + j (w E_M - E_S / w): the signed effective mass
 * E_M = Im Z / w [kg] (stiffness folded in) and effective damping
 * E_D = Re Z [N*s/m]; E_D < 0 marks frequencies where the closed loop
 * generates energy (the paper's "effective jerk feedback", phase of Z beyond
 * 90 degrees). Units: w [rad/s], Z [N*s/m]. */
#ifndef MWIDTH_ACCURACY_H
#define MWIDTH_ACCURACY_H

#include "mwidth/errors.h"
#include "mwidth/stability.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The closed-loop impedance Z(j w[i]) of eq. (40) at len frequencies.
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param M      virtual mass M [kg], |M| <= 1000
 * @param w      angular frequencies w[i] [rad/s], > 0 (caller memory, len doubles, read only)
 * @param re     receives Re Z [N*s/m] (caller memory, len doubles)
 * @param im     receives Im Z [N*s/m] (caller memory, len doubles)
 * @param len    number of frequencies
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field (a bad w[i] stops there, the
 *         elements before it written); or MW_ERANGE when the loop's coefficients are not finite */
int mw_closed_loop_impedance(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                             mw_model model, double M, const double *w, double *re, double *im,
                             int len, mw_param_error *err);

/** The effective mass E_M(w) = Im Z / w and damping E_D(w) = Re Z at one
 * frequency (Sec. VI).
 * @param dev    the device, m [kg], b [N*s/m] (caller memory, read only)
 * @param env    the environment, me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param loop   T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param model  MW_MODEL_DISCRETE or MW_MODEL_CONTINUOUS
 * @param M      virtual mass M [kg], |M| <= 1000
 * @param w      angular frequency w [rad/s], > 0
 * @param E_M    receives E_M [kg] (caller memory, 1 double)
 * @param E_D    receives E_D [N*s/m] (caller memory, 1 double)
 * @param err    receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field (a bad w[i] stops there, the
 *         elements before it written); or MW_ERANGE when the loop's coefficients are not finite */
int mw_effective_mass_damping(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              mw_model model, double M, double w, double *E_M, double *E_D,
                              mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
