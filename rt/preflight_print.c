/* SPDX-License-Identifier: BSD-3-Clause */
/* preflight_print.c: the preflight's report (preflight.h), shared by the
 * daemon and the tests whichever process ran the gate. */
#include "preflight.h"
#include "journal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

const char *mw_preflight_param_name(const mw_renderer *r)
{
    return r->kind == MW_RENDERER_INDIRECT ? "Mp" : "M";
}

int mw_gate_read_all(int fd, void *p, size_t n)
{
    char *c = p;
    while (n > 0) {
        ssize_t r = read(fd, c, n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return -1;
        c += r;
        n -= (size_t)r;
    }
    return 0;
}

void mw_gate_wire_init(mw_gate_wire *w)
{
    memset(w, 0, sizeof *w);
    w->magic = MW_GATE_MAGIC;
    w->cfg_size = (uint32_t)sizeof(mw_rt_config);
    w->pf_size = (uint32_t)sizeof(mw_preflight);
    snprintf(w->build, sizeof w->build, "libmwidth %.20s", mw_version());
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
