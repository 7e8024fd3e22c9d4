/* SPDX-License-Identifier: BSD-3-Clause */
/* sweep.c: the virtual M-sweep of Sec. VII-A/B of the M-Width paper, with the
 * growing-oscillation and sustained-oscillation detectors of sweep.h.
 * kg, s, N, m. */
#include "mwidth/sweep.h"
#include "mwidth/monitor.h"
#include "internal.h"

#include <stdlib.h>

static int check_det(const mw_detector *det, mw_param_error *err)
{
    int rc = mw__check_range(err, "window_s", "s", det->window_s, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "growth", "", det->growth, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "min_reversals", "", (double)det->min_reversals, 1.0, 1e9, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "quantum", "m", det->quantum, 0.0, 1.0, 0, 0);
    return rc;
}

/* one window [lo, hi) of the record through the streaming monitor */
static void window_pass(mw_monitor *m, const double *xq, const double *F_a,
                        const unsigned char *flags, size_t lo, size_t hi)
{
    size_t i;
    mw_monitor_restart(m);
    for (i = lo; i < hi; i++)
        mw_monitor_step(m, xq[i], F_a[i], (flags[i] & MW_SIM_SATURATED) != 0);
}

MW_API int mw_classify(const mw_detector *det, double T, const double *xq, const double *F_a,
                       const unsigned char *flags, size_t n, size_t i_end, int diverged,
                       mw_response *res, mw_param_error *err)
{
    mw_monitor_config mc;
    mw_monitor m;
    mw_window_stats first, last;
    double *span;
    size_t w, len;
    int rc = check_det(det, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    mw_monitor_config_default(&mc);
    mc.det = *det;
    w = (size_t)(det->window_s / T + 0.5);
    if (w < 2)
        w = 2;
    res->diverged = diverged ? 1 : 0;
    res->ptp_first = res->ptp_last = 0.0;
    res->env_first = res->env_last = 0.0;
    res->saturated_last = 0;
    res->reversals = 0;
    res->freq_hz = 0.0;
    res->amp_m = 0.0;
    if (diverged) {
        res->cls = MW_RESP_UNSTABLE;
        return MW_OK;
    }
    if (n < i_end + 2 * w)
        return mw__param_fail(err, "duration", "the run must hold the impulse and two detector windows", (double)n * T);
    len = mw_monitor_work_len(&mc, T);
    span = malloc(len * sizeof *span);
    if (span == NULL)
        return MW_ENOMEM;
    rc = mw_monitor_init(&m, &mc, T, span, len, err);
    if (rc == MW_OK) {
        /* the first window after the impulse and the last window of the run */
        window_pass(&m, xq, F_a, flags, i_end, i_end + w);
        first = m.last;
        window_pass(&m, xq, F_a, flags, n - w, n);
        last = m.last;
        res->cls = mw_monitor_verdict(&m, &first, &last, NULL);
        res->ptp_first = first.F_max - first.F_min;
        res->ptp_last = last.F_max - last.F_min;
        res->env_first = first.env;
        res->env_last = last.env;
        res->amp_m = 0.5 * (last.x_max - last.x_min);
        res->saturated_last = last.saturated > 0;
        res->reversals = last.reversals;
        res->freq_hz = (double)last.reversals / (2.0 * (double)w * T);
    }
    free(span);
    return rc;
}

MW_API void mw_sweep_config_default(mw_sweep_config *cfg)
{
    mw_sim_config_default(&cfg->sim);
    cfg->sim.exc.kind = MW_EXC_IMPULSE;
    cfg->sim.exc.area = 0.02;
    cfg->sim.exc.width = 2e-3;
    cfg->sim.exc.t_start = 0.01;
    cfg->M_step = 0.005;
    cfg->M_limit = 1.0;
    cfg->duration = 3.0;
    mw_detector_default(&cfg->det);
    cfg->stop_at_unstable = 1;
}

MW_API size_t mw_sweep_samples(const mw_sweep_config *cfg)
{
    double n = cfg->duration / cfg->sim.plant.T + 0.5;
    return (MW_FINITE(n) && n > 0.0 && n < 1e9) ? (size_t)n : 0;
}

MW_API int mw_sweep(const mw_sweep_config *cfg, double *xq_work, double *Fa_work, unsigned char *flags_work,
                    double *M_out, mw_response *resp_out, size_t max_steps,
                    mw_sweep_result *res, mw_param_error *err)
{
    mw_sim_config sc = cfg->sim;
    mw_detector det;
    mw_sim_out out = { 0, 0, 0, 0, 0, 0, 0 };
    size_t n = mw_sweep_samples(cfg), i_end, k;
    double T = cfg->sim.plant.T;
    int rc = mw__check_range(err, "M_step", "kg", cfg->M_step, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    res->steps = 0;
    res->M_unstable = 0.0;
    res->M_noise = 0.0;
    if (rc == MW_OK && cfg->M_step == 0.0)
        rc = mw__param_fail(err, "M_step", "must be non-zero", 0.0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "M_limit", "kg", cfg->M_limit, fabs(cfg->M_step), MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "duration", "s", cfg->duration, 0.0, 1e5, 1, 0);
    if (rc == MW_OK)
        rc = check_det(&cfg->det, err);
    det = cfg->det;
    if (det.quantum == 0.0 && sc.quantize)
        det.quantum = sc.plant.dev.delta;
    if (rc == MW_OK && sc.exc.kind != MW_EXC_IMPULSE)
        rc = mw__param_fail(err, "kind", "the sweep excitation must be an impulse", (double)sc.exc.kind);
    if (rc == MW_OK)
        rc = mw_sim_config_check(&sc, err);
    if (rc != MW_OK)
        return rc;
    i_end = (size_t)ceil((sc.exc.t_start + sc.exc.width) / T);
    out.xq = xq_work;
    out.F_a = Fa_work;
    out.flags = flags_work;
    for (k = 1; ; k++) {
        double M = (double)k * cfg->M_step;
        size_t done = 0;
        mw_response r;
        if (fabs(M) > cfg->M_limit * (1.0 + 1e-12))
            break;
        sc.law.M = M;
        rc = mw_simulate(&sc, n, &out, &done, err);
        if (rc != MW_OK && rc != MW_EDIVERGED)
            return rc;
        rc = mw_classify(&det, T, xq_work, Fa_work, flags_work, done, i_end,
                         rc == MW_EDIVERGED, &r, err);
        if (rc != MW_OK)
            return rc;
        if (res->steps < max_steps) {
            if (M_out)
                M_out[res->steps] = M;
            if (resp_out)
                resp_out[res->steps] = r;
        }
        res->steps++;
        if (r.cls != MW_RESP_QUIET && res->M_noise == 0.0)
            res->M_noise = M;
        if (r.cls == MW_RESP_UNSTABLE) {
            if (res->M_unstable == 0.0)
                res->M_unstable = M;
            if (cfg->stop_at_unstable)
                break;
        }
    }
    return MW_OK;
}
