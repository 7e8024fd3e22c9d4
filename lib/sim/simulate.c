/* SPDX-License-Identifier: BSD-3-Clause */
/* simulate.c: closed-loop run of the nonlinear hybrid model of Fig. 1(b):
 * plant (eqs. 1, 8) -> quantizer -> force law F = M H^n D x_q (eq. 4; or
 * law.h's other renderers) ->
 * delay z^-k (eq. 10) -> ZOH actuator F_act = -F -> plant, with an external
 * force excitation. s, m, m/s, N. */
#include "mwidth/simulate.h"
#include "internal.h"

MW_API void mw_sim_config_default(mw_sim_config *cfg)
{
    mw_plant_config_default(&cfg->plant);
    mw_law_config_default(&cfg->law);
    cfg->delay = 0;
    cfg->quantize = 1;
    cfg->x0 = 0.0;
    cfg->v0 = 0.0;
    cfg->exc.kind = MW_EXC_NONE;
    cfg->exc.t_start = 0.0;
    cfg->exc.area = 0.0;
    cfg->exc.width = 0.0;
    cfg->exc.f_start = 0.0;
    cfg->exc.f_end = 0.0;
    cfg->exc.duration = 0.0;
    cfg->exc.amplitude = 0.0;
    cfg->exc.samples = NULL;
    cfg->exc.n_samples = 0;
}

static int check_exc(const mw_excitation *e, double T, mw_param_error *err)
{
    int rc = MW_OK;
    size_t i;
    switch (e->kind) {
    case MW_EXC_NONE:
        return MW_OK;
    case MW_EXC_IMPULSE:
        rc = mw__check_range(err, "t_start", "s", e->t_start, 0.0, HUGE_VAL, 0, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "area", "N*s", e->area, -HUGE_VAL, HUGE_VAL, 1, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "width", "s", e->width, T, HUGE_VAL, 0, 1);
        return rc;
    case MW_EXC_CHIRP:
        rc = mw__check_range(err, "t_start", "s", e->t_start, 0.0, HUGE_VAL, 0, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "f_start", "Hz", e->f_start, 0.0, 0.5 / T, 1, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "f_end", "Hz", e->f_end, 0.0, 0.5 / T, 1, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "duration", "s", e->duration, 0.0, HUGE_VAL, 1, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "amplitude", "N", e->amplitude, 0.0, HUGE_VAL, 0, 1);
        return rc;
    case MW_EXC_ARRAY:
        if (e->n_samples > 0 && e->samples == NULL)
            return mw__param_fail(err, "samples", "NULL array with n_samples > 0", (double)e->n_samples);
        for (i = 0; i < e->n_samples; i++)
            if (!MW_FINITE(e->samples[i]))
                return mw__param_fail(err, "samples", "every sample must be finite", e->samples[i]);
        return MW_OK;
    default:
        return mw__param_fail(err, "kind", "excitation kind must be 0..3", (double)e->kind);
    }
}

MW_API int mw_sim_config_check(const mw_sim_config *cfg, mw_param_error *err)
{
    int rc = mw_plant_config_check(&cfg->plant, err);
    if (rc == MW_OK)
        rc = mw_law_config_check(&cfg->law, err);
    if (rc == MW_OK && cfg->law.T != cfg->plant.T)
        rc = mw__param_fail(err, "T", "the law and the plant must share the sample period", cfg->law.T);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delay", "samples", (double)cfg->delay, 0.0, MW_SIM_MAX_DELAY, 0, 0);
    if (rc == MW_OK && cfg->quantize != 0 && cfg->quantize != 1)
        rc = mw__param_fail(err, "quantize", "must be 0 or 1", (double)cfg->quantize);
    if (rc == MW_OK)
        rc = mw__check_range(err, "x0", "m", cfg->x0, -HUGE_VAL, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "v0", "m/s", cfg->v0, -HUGE_VAL, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = check_exc(&cfg->exc, cfg->plant.T, err);
    return rc;
}

MW_API double mw_excitation_value(const mw_excitation *e, double T, size_t k)
{
    double t0 = (double)k * T, t1 = t0 + T, tau, lo, hi;
    switch (e->kind) {
    case MW_EXC_IMPULSE:
        lo = t0 > e->t_start ? t0 : e->t_start;
        hi = t1 < e->t_start + e->width ? t1 : e->t_start + e->width;
        return hi > lo ? e->area / e->width * (hi - lo) / T : 0.0;
    case MW_EXC_CHIRP:
        tau = t0 - e->t_start;
        if (tau < 0.0 || tau >= e->duration)
            return 0.0;
        return e->amplitude * sin(2.0 * MW_PI * tau * (e->f_start + 0.5 * (e->f_end - e->f_start) * tau / e->duration));
    case MW_EXC_ARRAY:
        return k < e->n_samples ? e->samples[k] : 0.0;
    default:
        return 0.0;
    }
}

MW_API int mw_simulate(const mw_sim_config *cfg, size_t n, const mw_sim_out *out,
                       size_t *n_done, mw_param_error *err)
{
    mw_plant plant;
    mw_law law;
    double line[MW_SIM_MAX_DELAY + 1];   /* F[k - j], j = 0..delay */
    double T = cfg->plant.T, delta = cfg->plant.dev.delta, Fmax;
    int rc, d, j, head = 0;
    size_t k;
    if (n_done)
        *n_done = 0;
    rc = mw_sim_config_check(cfg, err);
    if (rc == MW_OK)
        rc = mw_plant_init(&plant, &cfg->plant, err);
    if (rc == MW_OK)
        rc = mw_law_init(&law, &cfg->law, err);
    if (rc != MW_OK)
        return rc;
    mw_plant_reset(&plant, cfg->x0, cfg->v0);
    d = cfg->delay;
    for (j = 0; j <= d; j++)
        line[j] = 0.0;
    Fmax = cfg->plant.F_act_max;
    for (k = 0; k < n; k++) {
        double x = mw_plant_position(&plant), v = mw_plant_velocity(&plant);
        double xq = cfg->quantize ? delta * floor(x / delta) : x;
        double F = mw_law_step(&law, xq), Fa, Fe;
        unsigned flags = (mw_law_status(&law) & MW_LAW_SATURATED) ? MW_SIM_SATURATED : 0u;
        if (mw_plant_stuck(&plant))
            flags |= MW_SIM_STUCK;
        if (mw_law_status(&law) & MW_LAW_FAULT)
            flags |= MW_SIM_LAW_FAULT;
        line[head] = F;                          /* ring buffer of the last d+1 outputs */
        Fa = 0.0 - line[(head + 1) % (d + 1)];   /* F[k - d] (0 before the start) */
        head = (head + 1) % (d + 1);
        if (Fa > Fmax || Fa < -Fmax) {
            Fa = Fa > 0.0 ? Fmax : -Fmax;
            flags |= MW_SIM_SATURATED;
        }
        Fe = mw_excitation_value(&cfg->exc, T, k);
        rc = mw_plant_advance(&plant, Fa, Fe);
        if (out->t)     out->t[k] = (double)k * T;
        if (out->x)     out->x[k] = x;
        if (out->xq)    out->xq[k] = xq;
        if (out->v)     out->v[k] = v;
        if (out->F_a)   out->F_a[k] = Fa;
        if (out->F_e)   out->F_e[k] = Fe;
        if (out->flags) out->flags[k] = (unsigned char)flags;
        if (n_done)
            *n_done = k + 1;
        if (rc != MW_OK)
            return rc;
    }
    return MW_OK;
}
