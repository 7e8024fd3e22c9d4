/* SPDX-License-Identifier: BSD-3-Clause */
/* gate.c: the preflight gate (gate.h): the stable range of eq. 21 (with the
 * renderer's C(z)) over the environments, less the margin, and the
 * noise-free bound of eq. 37 (its generalisation, (delta/2) ||C||_1 <= c). */
#include "mwidth/gate.h"
#include "mwidth/norm.h"
#include "internal.h"
#include "loop.h"

/* the tail of ||C||_1 below this share of the sum: the verdict's precision */
#define GATE_L1_REL_TOL 1e-9

MW_API int mw_gate_run_renderer(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                                const mw_renderer *r, double margin, mw_gate *out, mw_param_error *err)
{
    size_t i;
    mw_filter f;
    double tail;
    int pure = r->kind == MW_RENDERER_DIRECT && r->K == 0.0 && r->B == 0.0;
    int rc = mw__check_range(err, "n_envs", "", (double)n_envs, 1, MW_GATE_ENVS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "margin", "", margin, 0.0, 0.99, 0, 0);
    if (rc == MW_OK)
        rc = mw_renderer_check(r, err);
    if (rc != MW_OK)
        return rc;
    out->renderer = *r;
    out->M = r->kind == MW_RENDERER_INDIRECT ? r->Mp : r->M;
    out->M_min = -HUGE_VAL;
    out->M_max = HUGE_VAL;
    out->env_min = out->env_max = -1;
    for (i = 0; i < n_envs; i++) {
        mw_range b;
        /* the pure mass renderer: mw_stability_bounds's range, to the bit */
        rc = mw_renderer_bounds(dev, &envs[i], loop, r, MW_VARY_M, MW_BOUNDS_DEFAULT, &b, err);
        if (rc != MW_OK)
            return rc;
        if (b.min != b.min || b.max != b.max) {   /* the configured value is unstable here */
            out->M_min = out->M_max = NAN;
            out->env_min = out->env_max = (int)i;
            break;
        }
        if (b.min > out->M_min) {
            out->M_min = b.min;
            out->env_min = (int)i;
        }
        if (b.max < out->M_max) {
            out->M_max = b.max;
            out->env_max = (int)i;
        }
    }
    out->M_lo = MW_FINITE(out->M_min) ? out->M_min + margin * fabs(out->M_min) : out->M_min;
    out->M_hi = MW_FINITE(out->M_max) ? out->M_max - margin * fabs(out->M_max) : out->M_max;
    out->stable_ok = out->M >= out->M_lo && out->M <= out->M_hi;   /* false for NAN */
    rc = mw_renderer_norm_l1(loop, r, GATE_L1_REL_TOL, &out->C_l1, &tail, err);
    if (rc == MW_ERANGE) {            /* C itself unstable (the proxy against a held device) */
        out->C_l1 = HUGE_VAL;
        rc = MW_OK;
    }
    if (rc != MW_OK)
        return rc;
    out->noise_force = 0.5 * dev->delta * out->C_l1;
    if (!pure) {
        out->M_noise_free = NAN;
        out->noise_ok = out->noise_force <= dev->c;
        return MW_OK;
    }
    rc = mw__loop_filter(loop, &f, err);
    if (rc == MW_OK)
        rc = mw_noise_free_mass_filter(dev->c, dev->delta, &f, &out->M_noise_free, err);
    if (rc != MW_OK)
        return rc;
    out->noise_ok = fabs(out->M) <= out->M_noise_free;
    return MW_OK;
}

MW_API int mw_gate_run(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                       double margin, double M, mw_gate *out, mw_param_error *err)
{
    mw_renderer r;
    mw_renderer_default(&r);     /* direct, K = B = 0 */
    r.M = M;
    return mw_gate_run_renderer(dev, envs, n_envs, loop, &r, margin, out, err);
}
