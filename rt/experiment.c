/* SPDX-License-Identifier: BSD-3-Clause */
/* experiment.c: impulse, chirp, shake, hold and M-sweep on the loop, sized
 * by the workspace rule (experiment.h). */
#include "experiment.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define A_DEFAULT 1.0       /* N: the default amplitude where the workspace allows it */
#define F1_LOWEST 0.1       /* Hz: the paper's chirp start */
#define F1_HIGHEST 0.8    /* of f2: the highest default chirp start, a band f1 -> f2 remains */
#define HOLD_SHORTEST 0.5   /* s: the shortest default hold (a lean, not a tap); A yields first */
#define HOLD_LONGEST 2.0    /* s: the default hold where the workspace allows it */

/* ---- the workspace rule (experiment.h) -------------------------------------- */

static double coast(const mw_exp_plant *p, double v)
{
    if (v <= 0)
        return 0.0;
    if (p->b > 0 && p->c > 0)
        return p->m / p->b * (v - p->c / p->b * log1p(p->b * v / p->c));
    if (p->b > 0)
        return p->m * v / p->b;
    if (p->c > 0)
        return p->m * v * v / (2 * p->c);
    return INFINITY;
}

/* the describing-function velocity amplitude under A cos(w t) */
static double vel_amp(const mw_exp_plant *p, double A, double w)
{
    double zi = p->m * w - p->k / w, z2 = p->b * p->b + zi * zi;
    if (A <= p->c)
        return 0.0;
    if (!(z2 > 0))
        return INFINITY;
    return (sqrt(p->b * p->b * p->c * p->c + z2 * (A * A - p->c * p->c)) - p->b * p->c) / z2;
}

/* and never beyond p/b': m v + b' x <= p until the body first stops */
static double impulse_pred(const mw_exp_plant *p, double A, double w_p)
{
    double v0 = A * w_p / p->m, x = v0 * w_p + coast(p, v0);
    if (p->b > 0 && A * w_p / p->b < x)
        x = A * w_p / p->b;
    return A <= p->c ? 0.0 : x;
}

double mw_exp_predict(int mode, const mw_exp_plant *p, double A, double f1, double f2, double D,
                      double t_end, double w_p, int n_steps)
{
    double x = 0.0, w, fe, lo, hi, An, tau, v, e;
    int i;
    if (p->k < 0 || p->b < 0)         /* the renderer pushes away: any motion runs on */
        return A <= p->c ? 0.0 : INFINITY;
    switch (mode) {
    case MW_EXP_IMPULSE:
        return impulse_pred(p, A, w_p);
    case MW_EXP_SWEEP:
        return n_steps * impulse_pred(p, A, w_p);
    case MW_EXP_SHAKE:
        w = 2 * PI * f1;
        v = vel_amp(p, A, w);
        return 2 * v / w + coast(p, v);
    case MW_EXP_CHIRP:
        fe = f1 + (f2 - f1) * (t_end < D ? t_end : D) / D;
        lo = fe < f1 ? fe : f1;
        hi = fe < f1 ? f1 : fe;
        for (i = 0; i <= 64; i++) {   /* log grid: the free mass peaks at lo, a spring inside */
            double f = lo * pow(hi / lo, i / 64.0), xa = vel_amp(p, A, 2 * PI * f) / (2 * PI * f);
            if (!(xa <= x))
                x = xa;
        }
        if (p->k > 0 && p->m > 0) {   /* and the resonance itself, when inside */
            double fr = sqrt(p->k / p->m) / (2 * PI), xa;
            if (fr > lo && fr < hi && !((xa = vel_amp(p, A, 2 * PI * fr) / (2 * PI * fr)) <= x))
                x = xa;
        }
        return 2 * x + coast(p, vel_amp(p, A, 2 * PI * fe));
    case MW_EXP_HOLD:
        if (A <= p->c)
            return 0.0;
        An = A - p->c;
        if (p->b > 0) {
            tau = p->m / p->b;
            e = -expm1(-D / tau);
            v = An / p->b * e;
            x = An / p->b * (D - tau * e) + coast(p, v);
        } else {
            x = An * D * D / (2 * p->m) + coast(p, An * D / p->m);
        }
        return p->k > 0 && 2 * An / p->k < x ? 2 * An / p->k : x;
    default:
        return 0.0;
    }
}

/* the largest v in [lo, hi] with pred(v) <= lim for a pred rising in v; lo if none */
typedef struct plan_args {
    int mode;
    mw_exp_plant p;
    double A, f1, f2, D, t_end, w_p, T;
    int n_steps;
} plan_args;

/* the hold pushes in every cycle with 0 <= t' < D: ceil(D/T) of them, one more
 * when start_s is off the grid of T or k T - start_s rounds below D */
static double pred_of(const plan_args *a)
{
    double D = a->mode == MW_EXP_HOLD ? (ceil(a->D / a->T - 1e-9) + 1) * a->T : a->D;
    return mw_exp_predict(a->mode, &a->p, a->A, a->f1, a->f2, D, a->t_end, a->w_p, a->n_steps);
}

/* bisection on *v in [lo, hi] (geometric when lo > 0): rising = 1 when the
 * prediction grows with *v (amplitude, hold length), 0 when it falls (f1);
 * returns the extreme value whose prediction stays <= lim (lo, or hi, when
 * none does) */
static double solve(plan_args *a, double *v, double lo, double hi, int rising, double lim)
{
    double good = rising ? lo : hi, bad = rising ? hi : lo, mid;
    int i;
    *v = bad;
    if (pred_of(a) <= lim)
        return bad;
    *v = good;
    if (!(pred_of(a) <= lim))
        return good;
    for (i = 0; i < 60; i++) {
        mid = good > 0 && bad > 0 ? sqrt(good * bad) : 0.5 * (good + bad);
        *v = mid;
        if (pred_of(a) <= lim)
            good = mid;
        else
            bad = mid;
    }
    *v = good;
    return good;
}

static const char *mode_name(int mode)
{
    static const char *const n[] = {"none", "impulse", "chirp", "sweep", "shake", "hold"};
    return mode >= 0 && mode <= MW_EXP_HOLD ? n[mode] : "?";
}

/* the rule: resolves A, f1 and the hold length, refuses an explicit A beyond it */
static int plan(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, const mw_device *dev,
                char *msg, size_t msglen)
{
    plan_args a;
    mw_env env = {0.0, 0.0, 0.0};
    double lim, A0, M_lo, A_max;
    int direct = lc->renderer == MW_RENDERER_DIRECT, given = !isnan(cfg->exp_amplitude);
    if (cfg->backend == MW_BACKEND_SIM)
        mw_env_preset(cfg->sim_env, &env);
    lim = 0.5 * e->workspace_m;
    M_lo = e->mode == MW_EXP_SWEEP ? fmin(cfg->sweep_M_start, cfg->sweep_M_stop) : cfg->M;
    memset(&a, 0, sizeof a);
    a.mode = e->mode;
    a.p.m = dev->m + env.me + (direct && M_lo < 0 ? M_lo : 0.0);
    if (!(a.p.m > 1e-9))
        a.p.m = 1e-9;                 /* no inertia left: the damping bounds alone */
    a.p.b = dev->b + env.be + (direct ? cfg->B : 0.0);
    a.p.k = env.ke + (direct ? cfg->K : 0.0);
    a.p.c = dev->c;
    a.T = e->T;
    a.w_p = (double)e->n_pulse * e->T;
    a.t_end = cfg->duration_s > 0 ? fmax(cfg->duration_s - cfg->exp_start_s, 0.0) : INFINITY;
    a.n_steps = e->mode == MW_EXP_SWEEP
                ? (int)floor(fabs(cfg->sweep_M_stop - cfg->sweep_M_start) / cfg->sweep_M_step + 1e-9) + 1 : 1;
    a.f1 = e->mode == MW_EXP_SHAKE ? cfg->shake_f_hz : cfg->chirp_f1;
    a.f2 = cfg->chirp_f2;
    a.D = e->mode == MW_EXP_HOLD ? cfg->hold_duration_s : e->mode == MW_EXP_SHAKE ? cfg->shake_duration_s
                                                                                   : cfg->chirp_duration_s;
    A0 = given ? cfg->exp_amplitude : fmin(A_DEFAULT, cfg->force_limit);
    a.A = A0;
    if (e->mode == MW_EXP_CHIRP && isnan(a.f1))
        solve(&a, &a.f1, fmin(F1_LOWEST, F1_HIGHEST * a.f2), F1_HIGHEST * a.f2, 0, lim);
    if (e->mode == MW_EXP_HOLD && isnan(a.D))
        solve(&a, &a.D, HOLD_SHORTEST, HOLD_LONGEST, 1, lim);
    a.A = A0;
    A_max = solve(&a, &a.A, 0.0, A0, 1, lim);
    e->unsafe = 0;
    if (given && A_max < A0) {
        char s1[32], s2[32];
        a.A = A0;
        snprintf(msg, msglen, "experiment.amplitude = %s N: the %s's predicted excursion %.4g m exceeds half of "
                 "device.workspace_m = %s m; at most %.6g N (rt/experiment.h states the rule)",
                 mw_rt_number_text(A0, s1, sizeof s1), mode_name(e->mode), pred_of(&a),
                 mw_rt_number_text(e->workspace_m, s2, sizeof s2), A_max);
        if (!cfg->force_unsafe)
            return -1;
        e->unsafe = 1;
        snprintf(e->plan, sizeof e->plan, "mwidth-rtd: WARNING: --force-unsafe: %.340s", msg);
    }
    e->A = given ? A0 : A_max;
    a.A = e->A;
    e->predicted_m = pred_of(&a);
    if (e->mode == MW_EXP_CHIRP || e->mode == MW_EXP_SHAKE)
        e->f1 = a.f1;
    if (e->mode == MW_EXP_SHAKE || e->mode == MW_EXP_HOLD)
        e->dur = a.D;
    if (!e->unsafe) {
        char what[120] = "";
        if (e->mode == MW_EXP_CHIRP)
            snprintf(what, sizeof what, ", %.6g -> %g Hz over %g s", e->f1, e->f2, e->dur);
        else if (e->mode == MW_EXP_SHAKE)
            snprintf(what, sizeof what, " at %g Hz for %g s", e->f1, e->dur);
        else if (e->mode == MW_EXP_HOLD)
            snprintf(what, sizeof what, " for %.6g s", e->dur);
        snprintf(e->plan, sizeof e->plan, "# experiment: %s, A = %.6g N%s; predicted excursion %.4g m, within "
                 "half of the workspace +-%g m", mode_name(e->mode), e->A, what, e->predicted_m, e->workspace_m);
    }
    return 0;
}

int mw_exp_init(mw_exp *e, const mw_rt_config *cfg, const mw_law_config *lc, const mw_device *dev,
                char *msg, size_t msglen)
{
    double delta_m = dev->delta;
    mw_monitor_config mc;
    mw_param_error err;
    char line[160];
    size_t len;
    uint64_t w, nwin;
    e->mode = cfg->experiment;
    e->T = lc->T;
    e->A = cfg->exp_amplitude;
    e->t0 = cfg->exp_start_s;
    e->width = cfg->exp_width_s;
    e->f1 = cfg->chirp_f1;
    e->f2 = cfg->chirp_f2;
    e->dur = cfg->chirp_duration_s;
    e->M = cfg->sweep_M_start;
    e->M_stop = cfg->sweep_M_stop;
    e->M_step = cfg->sweep_M_stop >= cfg->sweep_M_start ? cfg->sweep_M_step : -cfg->sweep_M_step;
    e->n_pulse = (uint64_t)(cfg->exp_width_s / lc->T + 0.5);
    if (e->n_pulse < 1)
        e->n_pulse = 1;
    e->k0 = 0;
    e->finished = e->unstable = 0;
    e->why = MW_WHY_NONE;
    e->M_unstable = NAN;
    e->M_last_stable = NAN;
    e->steps = 0;
    e->span = NULL;
    e->n_dwell = 0;
    e->workspace_m = INFINITY;
    e->predicted_m = 0.0;
    e->unsafe = 0;
    e->plan[0] = '\0';
    if (mw_rt_workspace(cfg, &e->workspace_m, msg, msglen))
        return -1;
    if (e->mode != MW_EXP_NONE && plan(e, cfg, lc, dev, msg, msglen))
        return -1;
    if (e->mode != MW_EXP_SWEEP)
        return 0;
    mw_monitor_config_default(&mc);
    mc.det.window_s = cfg->sweep_window_s;
    mc.det.growth = cfg->sweep_growth;
    mc.det.quantum = delta_m;
    len = mw_monitor_work_len(&mc, lc->T);
    w = (uint64_t)(cfg->sweep_window_s / lc->T + 0.5);
    nwin = (uint64_t)(cfg->sweep_dwell_s / lc->T + 0.5) > e->n_pulse
           ? ((uint64_t)(cfg->sweep_dwell_s / lc->T + 0.5) - e->n_pulse) / (w ? w : 1) : 0;
    if (len == 0 || w < 2 || nwin < 2) {
        snprintf(msg, msglen, "experiment.sweep_dwell_s (%g s) must hold the impulse (%g s) and two "
                 "windows of experiment.sweep_window_s (%g s)", cfg->sweep_dwell_s,
                 (double)e->n_pulse * lc->T, cfg->sweep_window_s);
        return -1;
    }
    e->n_dwell = e->n_pulse + nwin * w;
    e->span = malloc(len * sizeof *e->span);
    if (!e->span) {
        snprintf(msg, msglen, "experiment: out of memory");
        return -1;
    }
    if (mw_monitor_init(&e->mon, &mc, lc->T, e->span, len, &err)) {
        mw_param_error_format(&err, line, sizeof line);
        snprintf(msg, msglen, "experiment: %s", line);
        mw_exp_release(e);
        return -1;
    }
    return 0;
}

void mw_exp_release(mw_exp *e)
{
    free(e->span);
    e->span = NULL;
}

double mw_exp_step(mw_exp *e, uint64_t k, double x_m, int *set_M, double *M_new)
{
    double t = (double)k * e->T, tp;
    (void)x_m;
    *set_M = 0;
    switch (e->mode) {
    case MW_EXP_IMPULSE:
        return (t >= e->t0 - 0.5 * e->T && k < (uint64_t)(e->t0 / e->T + 0.5) + e->n_pulse) ? e->A : 0.0;
    case MW_EXP_CHIRP:
        tp = t - e->t0;
        if (tp < 0)
            return 0.0;
        if (tp >= e->dur) {
            e->finished = 1;
            return 0.0;
        }
        return e->A * cos(2 * PI * (e->f1 * tp + (e->f2 - e->f1) * tp * tp / (2 * e->dur)));
    case MW_EXP_SHAKE:
    case MW_EXP_HOLD:
        tp = t - e->t0;
        if (tp < 0)
            return 0.0;
        if (tp >= e->dur) {
            e->finished = 1;
            return 0.0;
        }
        return e->mode == MW_EXP_HOLD ? e->A : e->A * cos(2 * PI * e->f1 * tp);
    case MW_EXP_SWEEP:
        if (k == 0 || k - e->k0 >= e->n_dwell) {
            if (k) {                  /* a dwell ended without an unstable window */
                e->steps++;
                e->M_last_stable = e->M;
                if ((e->M_step > 0 && e->M + e->M_step > e->M_stop + 1e-12) ||
                    (e->M_step < 0 && e->M + e->M_step < e->M_stop - 1e-12)) {
                    e->finished = 1;
                    return 0.0;
                }
                e->M += e->M_step;
            }
            e->k0 = k;
            mw_monitor_restart(&e->mon);
            *set_M = 1;
            *M_new = e->M;
        }
        return k - e->k0 < e->n_pulse ? e->A : 0.0;
    default:
        return 0.0;
    }
}

void mw_exp_observe(mw_exp *e, uint64_t k, double x_m, double F_N, int saturated)
{
    if (e->mode != MW_EXP_SWEEP || e->finished || k - e->k0 < e->n_pulse)
        return;
    if (mw_monitor_step(&e->mon, x_m, F_N, saturated) == MW_RESP_UNSTABLE) {
        e->steps++;
        e->unstable = 1;
        e->why = e->mon.why;
        e->M_unstable = e->M;
        e->finished = 1;
    }
}
