/* SPDX-License-Identifier: BSD-3-Clause */
/* gate.c: the preflight gate (gate.h): the stable range of eq. 21 over the
 * environments, less the margin, and the noise-free bound of eq. 37. */
#include "mwidth/gate.h"
#include "mwidth/norm.h"
#include "internal.h"
#include "loop.h"

MW_API int mw_gate_run(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                       double margin, double M, mw_gate *out, mw_param_error *err)
{
    size_t i;
    mw_filter f;
    int rc = mw__check_range(err, "n_envs", "", (double)n_envs, 1, MW_GATE_ENVS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "margin", "", margin, 0.0, 0.99, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    out->M = M;
    out->M_min = -HUGE_VAL;
    out->M_max = HUGE_VAL;
    out->env_min = out->env_max = -1;
    for (i = 0; i < n_envs; i++) {
        mw_bounds b;
        rc = mw_stability_bounds(dev, &envs[i], loop, MW_MODEL_DISCRETE, &b, err);
        if (rc != MW_OK)
            return rc;
        if (b.M_min > out->M_min) {
            out->M_min = b.M_min;
            out->env_min = (int)i;
        }
        if (b.M_max < out->M_max) {
            out->M_max = b.M_max;
            out->env_max = (int)i;
        }
    }
    out->M_lo = MW_FINITE(out->M_min) ? out->M_min + margin * fabs(out->M_min) : out->M_min;
    out->M_hi = MW_FINITE(out->M_max) ? out->M_max - margin * fabs(out->M_max) : out->M_max;
    out->stable_ok = M >= out->M_lo && M <= out->M_hi;
    rc = mw__loop_filter(loop, &f, err);
    if (rc == MW_OK)
        rc = mw_noise_free_mass_filter(dev->c, dev->delta, &f, &out->M_noise_free, err);
    if (rc != MW_OK)
        return rc;
    out->noise_ok = fabs(M) <= out->M_noise_free;
    return MW_OK;
}
