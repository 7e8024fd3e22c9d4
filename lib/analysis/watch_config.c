/* SPDX-License-Identifier: BSD-3-Clause */
/* watch_config.c: the live detector's thresholds from a law and a device
 * (mw_watch_config_for of monitor.h). Apart from monitor.c because F_noise =
 * delta ||C||_1 needs the renderer's l1 norm, and with it the analysis (and
 * LAPACK): a program that only runs the detector (mwidth-rtd, which takes
 * this configuration from its gate helper) links monitor.c without it.
 * m, N, s. */
#include "mwidth/monitor.h"
#include "internal.h"
#include "mwidth/renderer.h"

#include <math.h>
#include <string.h>

#define WATCH_L1_REL_TOL 1e-6

/* the loop value of a law configuration, for the renderer's norm */
static int law_loop(const mw_law_config *law, mw_loop *loop, mw_param_error *err)
{
    mw_filter h;
    int rc;
    memset(loop, 0, sizeof *loop);
    loop->T = law->T;
    if (law->filter.T != 0.0) {
        loop->filter = law->filter;
        return MW_OK;
    }
    rc = mw_filter_resolve(&h, NULL, law->n, law->f0, law->w0, law->T, err);
    if (rc != MW_OK)
        return rc;
    loop->n = law->n;
    loop->w0 = h.w0;
    return MW_OK;
}

MW_API int mw_watch_config_for(mw_watch_config *cfg, const mw_law_config *law, const mw_device *dev,
                               mw_param_error *err)
{
    mw_renderer r;
    mw_loop loop;
    double l1 = 0.0, tail = 0.0;
    int rc = mw_law_config_check(law, err);
    if (rc == MW_OK)
        rc = mw_device_check(dev, err);
    if (rc == MW_OK)
        rc = law_loop(law, &loop, err);
    if (rc != MW_OK)
        return rc;
    mw_law_renderer(law, &r);
    cfg->T = law->T;
    cfg->delta = dev->delta;
    cfg->c = dev->c;
    cfg->b = dev->b;
    cfg->F_max = law->F_max;
    cfg->K = r.kind == MW_RENDERER_DIRECT ? r.K : 0.0;
    if (r.kind == MW_RENDERER_DIRECT && r.K == 0.0 && r.B == 0.0 && r.M == 0.0) {
        cfg->F_noise = 0.0;                 /* no force at all */
    } else {
        rc = mw_renderer_norm_l1(&loop, &r, WATCH_L1_REL_TOL, &l1, &tail, err);
        if (rc == MW_ERANGE || (rc == MW_EINVAL && r.kind == MW_RENDERER_INDIRECT)) {
            l1 = HUGE_VAL;                  /* C unstable on its own (a proxy against a held device) */
            rc = MW_OK;
            if (err)
                memset(err, 0, sizeof *err);
        }
        if (rc != MW_OK)
            return rc;
        cfg->F_noise = dev->delta * (l1 + tail);
        if (!(cfg->F_noise < law->F_max))
            cfg->F_noise = law->F_max;      /* the rumble rule is off: see monitor.h */
    }
    cfg->f_human = 15.0;
    if (cfg->f_human > 0.125 / law->T)
        cfg->f_human = 0.125 / law->T;
    cfg->rumble_factor = 3.0;
    cfg->rumble_cycles = 4;
    cfg->energy_cycles = 2;
    cfg->hyst_counts = 2.0;
    cfg->div_window_s = 0.01 > 2.0 * law->T ? 0.01 : 2.0 * law->T;
    cfg->div_windows = 4;
    cfg->div_growth = 1.1;
    cfg->sat_window_s = 0.1 > 2.0 * law->T ? 0.1 : 2.0 * law->T;
    cfg->sat_fraction = 0.2;
    cfg->sat_windows = 5;
    cfg->sigma_min = 2.0;
    cfg->m = dev->m;
    cfg->sat_alt_s = 0.01 > 2.0 * law->T ? 0.01 : 2.0 * law->T;
    return mw_watch_config_check(cfg, err);
}

