/* SPDX-License-Identifier: BSD-3-Clause */
/* sweep.h: the virtual M-sweep experiment of Sec. VII-A/B of the M-Width
 * paper: the virtual mass is increased in small steps from 0 (either sign),
 * the closed loop (simulate.h) answers one strong impulse per step, and each
 * response is classified by two documented detectors:
 *
 *   UNSTABLE ("growing oscillation", Sec. VII-A): the run diverged (|x| or |v|
 *     bound), or the force was saturated somewhere in the last window, or the
 *     oscillation envelope of the encoder position in the last window exceeds
 *     growth x the one in the first window after the impulse (growth = 1: not
 *     decaying at all). The envelope of a window is max |x_q(i) - mean| with
 *     the mean centred on i over 2h + 1 samples, h = window / 8 (samples
 *     within h of the window's edges are not evaluated): the drift of a free
 *     body after the impulse is removed (to its curvature x'' h^2 / 6), and the
 *     ratio of the two envelopes of a growing or decaying sinusoid is that of
 *     its amplitudes whatever its frequency. The position, not the force, is
 *     compared: with n = 1 one encoder count is a force step of
 *     M (1 - a) delta / T^2 (about 5 N at M = 0.6 kg, 30 Hz), so the force of a
 *     drift across counts does not decay although the loop is stable. A
 *     record quantized to `quantum` (the encoder delta) has a staircase
 *     residual below one quantum whatever its drift, so growth counts only
 *     when env_last also exceeds 2 quantum.
 *   LIMIT_CYCLE ("sustained bounded oscillation", Sec. VII-B): not unstable,
 *     and the encoder count still reverses direction at least min_reversals
 *     times in the last window (a drift without oscillation has none; a body
 *     held by static friction has none).
 *   QUIET: neither.
 *
 * Windows: "first" = [end of the impulse, + window_s), "last" = the final
 * window_s of the run. Units: kg, s, N, m. */
#ifndef MWIDTH_SWEEP_H
#define MWIDTH_SWEEP_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/simulate.h"
#include "mwidth/monitor.h"   /* mw_detector, MW_RESP_* */

#ifdef __cplusplus
extern "C" {
#endif


typedef struct mw_response {
    int    cls;            /* MW_RESP_* */
    int    diverged;       /* 1 if the run hit the |x|/|v| bound */
    double ptp_first;      /* peak-to-peak F_a in the first window [N] */
    double ptp_last;       /* peak-to-peak F_a in the last window [N] (reported, not a criterion) */
    int    saturated_last; /* 1 if any sample of the last window saturated */
    int    reversals;      /* encoder-count direction reversals in the last window */
    double freq_hz;        /* oscillation frequency in the last window: reversals / (2 window) [Hz],
                            * within 1 / (2 window) of the true one (window edges) */
    double amp_m;          /* half the peak-to-peak x_q in the last window [m] */
    double env_first;      /* x_q oscillation envelope about its local mean, first window [m] */
    double env_last;       /* the same in the last window [m] */
} mw_response;

typedef struct mw_sweep_config {
    mw_sim_config sim;     /* the base run (its law.M is replaced; its excitation is the impulse) */
    double M_step;         /* [kg] != 0, signed: the direction of the sweep */
    double M_limit;        /* largest |M| tried [kg], >= |M_step| */
    double duration;       /* each run [s]: > impulse end + 2 windows */
    mw_detector det;
    int    stop_at_unstable;  /* 1: stop at the first UNSTABLE step */
} mw_sweep_config;

typedef struct mw_sweep_result {
    size_t steps;          /* runs made */
    double M_unstable;     /* first M classified UNSTABLE [kg], or 0 if none */
    double M_noise;        /* first M classified LIMIT_CYCLE (or UNSTABLE, if it came first) [kg], or 0 */
} mw_sweep_result;

/** Classifies one recorded run by the two detectors (see above); allocates
 * its scratch memory (an analysis call, not for the 1 kHz path).
 * @param det       the detector (caller memory, read only)
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param xq        quantized position x_q [m] (caller memory, n doubles, read only)
 * @param F_a       actuator force F_a [N] (caller memory, n doubles, read only)
 * @param flags     MW_SIM_* bits per sample (caller memory, n bytes, read only)
 * @param n         samples in the run
 * @param i_end     the sample where the impulse ended
 * @param diverged  1: the run stopped early (diverged): UNSTABLE without looking
 * @param res       receives the class and the window statistics (caller memory)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field ("duration" when n < i_end + 2
 *         windows); or MW_ENOMEM */
int  mw_classify(const mw_detector *det, double T_s, const double *xq, const double *F_a,
                 const unsigned char *flags, size_t n, size_t i_end, int diverged,
                 mw_response *res, mw_param_error *err);
/** Fills the default sweep: mw_sim_config_default with an impulse of
 * 0.02 N*s over 2 ms at 0.01 s, M_step 0.005 kg, M_limit 1 kg, duration 3 s,
 * default detector, stop_at_unstable 1.
 * @param cfg  the configuration to fill (caller memory) */
void mw_sweep_config_default(mw_sweep_config *cfg);
/** The number of samples one run needs, to size the workspace of mw_sweep.
 * @param cfg  the configuration (caller memory, read only)
 * @return round(duration / T) [samples]; 0 if that is not a positive finite
 *         number below 1e9 */
size_t mw_sweep_samples(const mw_sweep_config *cfg);
/** Runs the sweep M = M_step, 2 M_step, ... up to |M_limit|, classifying each
 * run (mw_classify).
 * @param cfg         the configuration (caller memory, read only)
 * @param xq_work     workspace for x_q [m] (caller memory, mw_sweep_samples() doubles)
 * @param Fa_work     workspace for F_a [N] (caller memory, mw_sweep_samples() doubles)
 * @param flags_work  workspace for the MW_SIM_* flags (caller memory, mw_sweep_samples() bytes)
 * @param M_out       receives M of step i [kg] (caller memory, max_steps doubles; may be NULL)
 * @param resp_out    receives the response of step i (caller memory, max_steps
 *                    elements; may be NULL)
 * @param max_steps   capacity of M_out and resp_out [steps]; further steps still run
 * @param res         receives the number of steps and the first M of each class
 *                    [kg] (caller memory)
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field (M_step, M_limit, duration,
 *         detector, excitation kind, simulation); or MW_ENOMEM from mw_classify */
int  mw_sweep(const mw_sweep_config *cfg, double *xq_work, double *Fa_work, unsigned char *flags_work,
              double *M_out, mw_response *resp_out, size_t max_steps,
              mw_sweep_result *res, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
