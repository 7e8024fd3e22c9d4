/* SPDX-License-Identifier: BSD-3-Clause */
/* preflight.c: stability range over the configured environments and the
 * eq. (37) noise-free bound (preflight.h), for the loop of mw_rt_loop: the
 * configured filter, never a copy of its design. */
#include "preflight.h"
#include "journal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int mw_preflight_run(const mw_rt_config *cfg, double M, mw_preflight *pf, char *msg, size_t msglen)
{
    mw_device dev;
    mw_env envs[MW_CFG_ENVS_MAX];
    mw_loop loop;
    mw_gate g;
    mw_law_config lc;
    mw_renderer r;
    mw_param_error err;
    char line[160];
    int i, rc = mw_rt_device(cfg, &dev, msg, msglen);
    if (rc)
        return rc;
    for (i = 0; i < cfg->n_envs; i++)
        if (mw_env_preset(cfg->env_names[i], &envs[i])) {
            snprintf(msg, msglen, "preflight.envs: unknown environment \"%s\" (none, soft, medium, rigid)",
                     cfg->env_names[i]);
            return MW_EINVAL;
        }
    rc = mw_rt_loop(cfg, &loop, msg, msglen);   /* the law's filter, as the loop runs it */
    if (rc)
        return rc;
    rc = mw_rt_law_config(cfg, &lc, msg, msglen);
    if (rc)
        return rc;
    mw_law_renderer(&lc, &r);
    r.M = M;
    rc = mw_gate_run_renderer(&dev, envs, (size_t)cfg->n_envs, &loop, &r, cfg->margin, &g, &err);
    if (rc) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "preflight: %s (%s)", mw_error_name(rc), line);
        return rc;
    }
    memset(pf, 0, sizeof *pf);
    mw_rt_filter_text(cfg, pf->filter, sizeof pf->filter);
    pf->T_us = cfg->period_us;
    pf->delay = cfg->delay;
    pf->renderer = r;
    pf->param = r.kind == MW_RENDERER_INDIRECT ? "Mp" : "M";
    pf->M = g.M;
    pf->M_min = g.M_min;
    pf->M_max = g.M_max;
    pf->M_lo = g.M_lo;
    pf->M_hi = g.M_hi;
    snprintf(pf->env_min, sizeof pf->env_min, "%s", g.env_min >= 0 ? cfg->env_names[g.env_min] : "-");
    snprintf(pf->env_max, sizeof pf->env_max, "%s", g.env_max >= 0 ? cfg->env_names[g.env_max] : "-");
    pf->M_noise_free = g.M_noise_free;
    pf->C_l1 = g.C_l1;
    pf->noise_force = g.noise_force;
    pf->c = dev.c;
    pf->stable_ok = g.stable_ok;
    pf->noise_ok = g.noise_ok;
    return MW_OK;
}

const char *mw_rt_renderer_text(const mw_renderer *r, char *buf, size_t len)
{
    if (r->kind == MW_RENDERER_INDIRECT)
        snprintf(buf, len, "Mp = %.6g kg, Kc = %.6g N/m, Bc = %.6g N*s/m", r->Mp, r->Kc, r->Bc);
    else if (r->K == 0.0 && r->B == 0.0)
        snprintf(buf, len, "M = %.6g kg", r->M);
    else
        snprintf(buf, len, "K = %.6g N/m, B = %.6g N*s/m, M = %.6g kg", r->K, r->B, r->M);
    return buf;
}

const char *mw_rt_range_text(double lo, double hi, char *buf, size_t len)
{
    if (lo != lo || hi != hi)   /* NAN: the gate found no stable value */
        snprintf(buf, len, "empty");
    else
        snprintf(buf, len, "[%.6g, %.6g] kg", lo, hi);
    return buf;
}

void mw_preflight_print(const mw_preflight *pf, FILE *out)
{
    const mw_renderer *r = &pf->renderer;
    char what[128], stable[64], allowed[64];
    int pure = r->kind == MW_RENDERER_DIRECT && r->K == 0.0 && r->B == 0.0;
    mw_say(out, MW_PRI_INFO, "# preflight: loop T = %d us, filter %s, delay %d sample%s\n", pf->T_us, pf->filter,
           pf->delay, pf->delay == 1 ? "" : "s");
    if (r->kind == MW_RENDERER_INDIRECT)
        mw_say(out, MW_PRI_INFO, "# preflight: renderer indirect, Mp = %.6g kg, Kc = %.6g N/m, Bc = %.6g N*s/m\n",
               r->Mp, r->Kc, r->Bc);
    else if (!pure)
        mw_say(out, MW_PRI_INFO, "# preflight: renderer direct, K = %.6g N/m, B = %.6g N*s/m, M = %.6g kg\n",
               r->K, r->B, r->M);
    if (pf->M_min != pf->M_min)   /* no stable value: the renderer's other keys are the cause */
        mw_say(out, MW_PRI_INFO, "# preflight: stable range of %s empty: no %s is stable with %s "
                                 "(in environment %s)\n", pf->param, pf->param,
               mw_rt_renderer_text(r, what, sizeof what), pf->env_min);
    else
        mw_say(out, MW_PRI_INFO, "# preflight: stable range %s in %s (bounds set by env %s / %s), "
                                 "allowed with margin %s\n", pf->param,
               mw_rt_range_text(pf->M_min, pf->M_max, stable, sizeof stable), pf->env_min, pf->env_max,
               mw_rt_range_text(pf->M_lo, pf->M_hi, allowed, sizeof allowed));
    if (pure)
        mw_say(out, MW_PRI_INFO, "# preflight: noise-free |M| <= %.6g kg (eq. 37)\n", pf->M_noise_free);
    else
        mw_say(out, MW_PRI_INFO, "# preflight: noise (delta/2) ||C||_1 = %.6g N against c = %.6g N "
                                 "(||C||_1 = %.6g N/m, eqs. 34-37)\n", pf->noise_force, pf->c, pf->C_l1);
    mw_say(out, MW_PRI_INFO, "# preflight: %s: %s, %s\n", mw_rt_renderer_text(r, what, sizeof what),
            pf->stable_ok ? "stable" : "OUTSIDE the stable range",
            pf->noise_ok ? "noise-free" : "outside the noise-free region (limit cycles possible)");
}
