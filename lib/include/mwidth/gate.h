/* SPDX-License-Identifier: BSD-3-Clause */
/* gate.h: the preflight gate of the M-Width analysis, one computation for the
 * daemon (mwidth-rtd refuses to start outside it) and the analysis
 * (`mwidth analyze --config` answers with it):
 *  - stability: mw_stability_bounds() in the discrete model (eqs. 14, 21-22)
 *    of the device with the loop (T, n, w0, delay) for every environment; the
 *    stable range is their intersection [M_min, M_max]; with margin mu the
 *    allowed range is [M_min + mu |M_min|, M_max - mu |M_max|] (unbounded
 *    sides stay unbounded);
 *  - noise: eq. (37), |M| <= 2 c / (delta ||D H^n||_1) (mw_noise_free_mass).
 * For any renderer of renderer.h (mw_gate_run_renderer; mw_gate_run is the
 * pure mass renderer, K = B = 0), the same with the renderer's main parameter
 * in place of M, the others as configured: M (direct, with its K and B) or
 * the proxy mass Mp (indirect, with its Kc and Bc), its stable range over the
 * environments by mw_renderer_bounds (for the pure mass renderer exactly the
 * numbers above), and the noise condition generalised from eqs. 34-37,
 * (delta/2) ||C||_1 <= c (mw_renderer_norm_l1; the pure mass renderer keeps
 * eq. 37's form). If the configured value is unstable in an environment, the
 * range is NAN there (min = max = NAN, env_min = env_max = that one).
 * Also the one table of defaults the daemon's configuration and the analysis
 * share. Units: kg, s, rad/s. */
#ifndef MWIDTH_GATE_H
#define MWIDTH_GATE_H

#include <stddef.h>
#include "mwidth/device.h"
#include "mwidth/errors.h"
#include "mwidth/stability.h"
#include "mwidth/renderer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Defaults of the daemon (rt/config.c) and of `mwidth analyze` */
#define MW_DEFAULT_PERIOD_US 1000        /* T = 1 ms */
#define MW_DEFAULT_N         2           /* low-pass order */
#define MW_DEFAULT_F0_HZ     30          /* cut-off [Hz] (Fig. 17's 30 Hz) */
#define MW_DEFAULT_F_MAX_N   10          /* law saturation [N] */
#define MW_DEFAULT_DELAY     1           /* loop delay [samples]: a USB device applies a command within the next period */
#define MW_DEFAULT_MARGIN    0.1         /* relative stability margin on M */
#define MW_DEFAULT_DEVICE    "phantom-l2"
#define MW_DEFAULT_ENVS      "none,soft,medium,rigid"

#define MW_GATE_ENVS_MAX 16

typedef struct mw_gate {
    double M;                /* virtual mass checked [kg] (indirect: the proxy mass Mp) */
    double M_min, M_max;     /* stable for every environment [kg] (+-HUGE_VAL: unbounded; NAN: M unstable) */
    double M_lo, M_hi;       /* allowed with the margin [kg] */
    int    env_min, env_max; /* index of the environment setting each bound, -1 if none */
    double M_noise_free;     /* eq. (37) [kg]; NAN unless the pure mass renderer */
    int    stable_ok;        /* M_lo <= M <= M_hi */
    int    noise_ok;         /* |M| <= M_noise_free; other renderers: (delta/2) ||C||_1 <= c */
    mw_renderer renderer;    /* the renderer checked */
    double C_l1;             /* ||C||_1 [N/m] (mw_renderer_norm_l1); HUGE_VAL if C is unstable */
    double noise_force;      /* (delta/2) ||C||_1 [N], the force quantization excites, against c */
} mw_gate;

/** The preflight gate for virtual mass M over a set of environments (see above).
 * @param dev     the device, m [kg], b [N*s/m], c [N], delta [m] (caller memory, read only)
 * @param envs    the environments (caller memory, n_envs elements, read only)
 * @param n_envs  number of environments, 1..MW_GATE_ENVS_MAX
 * @param loop    T [s], n, w0 [rad/s], delay [samples] (caller memory, read only)
 * @param margin  relative stability margin mu [1], in [0, 0.99]
 * @param M       virtual mass checked [kg], |M| <= 1000
 * @param out     receives the ranges [kg], the bounding environments and the
 *                verdicts (caller memory)
 * @param err     receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK (the verdicts are in out->stable_ok and out->noise_ok), or
 *         the MW_E* code of the failing analysis (MW_EINVAL, MW_ERANGE,
 *         MW_ENOCONV) with *err naming the parameter */
int mw_gate_run(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                double margin, double M, mw_gate *out, mw_param_error *err);
/** The preflight gate for a renderer (see above): its main parameter (M
 * direct, Mp indirect) over the environments, and the noise condition.
 * @param dev     the device, m [kg], b [N*s/m], c [N], delta [m] (caller memory, read only)
 * @param envs    the environments (caller memory, n_envs elements, read only)
 * @param n_envs  number of environments, 1..MW_GATE_ENVS_MAX
 * @param loop    T [s], filter, delay [samples] (caller memory, read only)
 * @param r       the renderer (mw_renderer_check's ranges) (caller memory, read only)
 * @param margin  relative stability margin mu [1], in [0, 0.99]
 * @param out     receives the ranges, the bounding environments and the verdicts (caller memory)
 * @param err     receives the rejected field and its range (caller memory; may be NULL)
 * @return as mw_gate_run */
int mw_gate_run_renderer(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                         const mw_renderer *r, double margin, mw_gate *out, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
