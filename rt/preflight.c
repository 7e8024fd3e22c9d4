/* preflight.c: stability range over the configured environments and the
 * eq. (37) noise-free bound (preflight.h). */
#include "preflight.h"
#include "journal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

int mw_preflight_run(const mw_rt_config *cfg, double M, mw_preflight *pf, char *msg, size_t msglen)
{
    mw_device dev;
    mw_env env;
    mw_loop loop;
    mw_bounds b;
    mw_param_error err;
    char line[160];
    int i, rc = mw_rt_device(cfg, &dev, msg, msglen);
    if (rc)
        return rc;
    memset(pf, 0, sizeof *pf);
    pf->M = M;
    pf->M_min = -HUGE_VAL;
    pf->M_max = HUGE_VAL;
    strcpy(pf->env_min, "-");
    strcpy(pf->env_max, "-");
    loop.T = cfg->period_us * 1e-6;
    loop.n = cfg->n;
    loop.w0 = 2 * PI * cfg->f0;
    loop.delay = cfg->delay;
    for (i = 0; i < cfg->n_envs; i++) {
        if (mw_env_preset(cfg->env_names[i], &env)) {
            snprintf(msg, msglen, "preflight.envs: unknown environment \"%s\" (none, soft, medium, rigid)",
                     cfg->env_names[i]);
            return MW_EINVAL;
        }
        rc = mw_stability_bounds(&dev, &env, &loop, MW_MODEL_DISCRETE, &b, &err);
        if (rc) {
            mw_param_error_format(&err, line, sizeof line);
            snprintf(msg, msglen, "preflight: stability bounds for env %s: %s (%s)",
                     cfg->env_names[i], mw_error_name(rc), line);
            return rc;
        }
        if (b.M_min > pf->M_min) {
            pf->M_min = b.M_min;
            strcpy(pf->env_min, cfg->env_names[i]);
        }
        if (b.M_max < pf->M_max) {
            pf->M_max = b.M_max;
            strcpy(pf->env_max, cfg->env_names[i]);
        }
    }
    pf->M_lo = isfinite(pf->M_min) ? pf->M_min + cfg->margin * fabs(pf->M_min) : pf->M_min;
    pf->M_hi = isfinite(pf->M_max) ? pf->M_max - cfg->margin * fabs(pf->M_max) : pf->M_max;
    pf->stable_ok = M >= pf->M_lo && M <= pf->M_hi;
    rc = mw_noise_free_mass(dev.c, dev.delta, loop.T, loop.w0, loop.n, &pf->M_noise_free, &err);
    if (rc) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "preflight: noise-free mass: %s", line);
        return rc;
    }
    pf->noise_ok = fabs(M) <= pf->M_noise_free;
    return MW_OK;
}

void mw_preflight_print(const mw_preflight *pf, FILE *out)
{
    mw_say(out, MW_PRI_INFO, "# preflight: stable range M in [%.6g, %.6g] kg (bounds set by env %s / %s), "
                 "allowed with margin [%.6g, %.6g] kg\n",
            pf->M_min, pf->M_max, pf->env_min, pf->env_max, pf->M_lo, pf->M_hi);
    mw_say(out, MW_PRI_INFO, "# preflight: noise-free |M| <= %.6g kg (eq. 37)\n", pf->M_noise_free);
    mw_say(out, MW_PRI_INFO, "# preflight: M = %.6g kg: %s, %s\n", pf->M,
            pf->stable_ok ? "stable" : "OUTSIDE the stable range",
            pf->noise_ok ? "noise-free" : "outside the noise-free region (limit cycles possible)");
}
