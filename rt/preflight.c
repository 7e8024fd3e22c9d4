/* SPDX-License-Identifier: BSD-3-Clause */
/* preflight.c: stability range over the configured environments and the
 * eq. (37) noise-free bound (preflight.h), for the loop of mw_rt_loop: the
 * configured filter, never a copy of its design. This is the gate in the
 * calling process (LAPACK through libmwidth's analysis): the tests and the
 * gate helper mwidth-rtd-gate link it; the daemon links preflight_child.c,
 * which runs this code in that helper. */
#include "preflight.h"
#include "journal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The sweep changes M in the loop: the detector's quantization bound then
 * follows |M| ||C_M||_1 + ||C_rest||_1 (>= the norm of the sum), from two
 * norms computed before the loop. */
static int watch_sweep_norms(const mw_rt_config *cfg, const mw_law_config *lc, mw_preflight *pf,
                             char *msg, size_t len)
{
    mw_loop loop;
    mw_renderer m, w;
    mw_param_error perr;
    double tail = 0.0;
    char line[160];
    int rc;
    if ((rc = mw_rt_loop(cfg, &loop, msg, len)) != MW_OK)
        return rc;
    loop.delay = 0;
    mw_law_renderer(lc, &w);
    m = w;
    m.K = m.B = 0.0;
    m.M = 1.0;
    w.M = 0.0;
    rc = mw_renderer_norm_l1(&loop, &m, 1e-6, &pf->l1_M, &tail, &perr);
    pf->l1_M += tail;
    pf->l1_wall = 0.0;
    if (rc == MW_OK && (w.K != 0.0 || w.B != 0.0)) {
        rc = mw_renderer_norm_l1(&loop, &w, 1e-6, &pf->l1_wall, &tail, &perr);
        pf->l1_wall += tail;
    }
    if (rc != MW_OK) {
        mw_param_error_format(&perr, line, sizeof line);
        snprintf(msg, len, "safety: instability detector: the sweep's renderer norm: %s", line);
    }
    return rc;
}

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
    pf->param = mw_preflight_param_name(&r);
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
    /* the instability detector: thresholds from the law and the device (monitor.h) */
    if ((rc = mw_watch_config_for(&pf->watch, &lc, &dev, &err)) != MW_OK) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "safety: instability detector: %s", line);
        return rc;
    }
    if (cfg->experiment == MW_EXP_SWEEP)
        return watch_sweep_norms(cfg, &lc, pf, msg, msglen);
    return MW_OK;
}
