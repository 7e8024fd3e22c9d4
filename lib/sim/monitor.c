/* SPDX-License-Identifier: BSD-3-Clause */
/* monitor.c: the streaming instability detector of monitor.h (Sec. VII-A/B of
 * the M-Width paper). The envelope's running sum is updated in exactly the
 * order of a batch pass over the window, so mw_classify() on a record and
 * mwidth-rtd on the live loop give bit-identical statistics. m, N, s. */
#include "mwidth/monitor.h"
#include "internal.h"

#include <string.h>

MW_API void mw_detector_default(mw_detector *det)
{
    det->window_s = 0.5;
    det->growth = 1.0;
    det->min_reversals = 4;
    det->quantum = 0.0;
}

MW_API void mw_monitor_config_default(mw_monitor_config *cfg)
{
    mw_detector_default(&cfg->det);
    cfg->sat_fraction = 0.0;
    cfg->env_floor = 0.0;
    cfg->env_max = 0.0;
    cfg->ref_previous = 0;
    cfg->require_reversals = 0;
}

MW_API int mw_monitor_config_check(const mw_monitor_config *cfg, double T, mw_param_error *err)
{
    const mw_detector *d = &cfg->det;
    int rc = mw__check_range(err, "T", "s", T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "window_s", "s", d->window_s, 0.0, 1e4, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "growth", "", d->growth, 0.0, 1e12, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "min_reversals", "", (double)d->min_reversals, 1.0, 1e9, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "quantum", "m", d->quantum, 0.0, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sat_fraction", "", cfg->sat_fraction, 0.0, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "env_floor", "m", cfg->env_floor, 0.0, 1e3, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "env_max", "m", cfg->env_max, 0.0, 1e3, 0, 0);
    if (rc == MW_OK && d->window_s / T > 1e8)
        rc = mw__param_fail(err, "window_s", "must hold at most 1e8 samples of T", d->window_s);
    return rc;
}

static size_t window_len(const mw_detector *d, double T)
{
    size_t w = (size_t)(d->window_s / T + 0.5);
    return w < 2 ? 2 : w;
}

static size_t half_span(size_t w)
{
    return w / 8 > 0 ? w / 8 : 1;
}

MW_API size_t mw_monitor_work_len(const mw_monitor_config *cfg, double T)
{
    if (mw_monitor_config_check(cfg, T, NULL) != MW_OK)
        return 0;
    return 2 * half_span(window_len(&cfg->det, T)) + 1;
}

static void window_open(mw_monitor *m, double x)
{
    m->t = 0;
    m->x0 = x;
    m->s = 0.0;
    m->dir = 0;
    m->tripped = 0;
    m->cur.n = 0;
    m->cur.env = 0.0;
    m->cur.reversals = 0;
    m->cur.saturated = 0;
    m->cur.x_min = m->cur.x_max = x;
    m->cur.F_min = HUGE_VAL;
    m->cur.F_max = -HUGE_VAL;
}

MW_API void mw_monitor_restart(mw_monitor *m)
{
    m->windows = 0;
    m->t = 0;
    m->why = MW_WHY_NONE;
    m->cur.n = 0;
}

MW_API int mw_monitor_init(mw_monitor *m, const mw_monitor_config *cfg, double T,
                           double *work, size_t work_len, mw_param_error *err)
{
    int rc = mw_monitor_config_check(cfg, T, err);
    double need;
    if (rc != MW_OK)
        return rc;
    m->cfg = *cfg;
    m->w = window_len(&cfg->det, T);
    m->h = half_span(m->w);
    m->span = 2 * m->h + 1;
    if (work == NULL || work_len < m->span)
        return mw__param_fail(err, "work_len", "must be at least mw_monitor_work_len()", (double)work_len);
    need = cfg->sat_fraction > 0.0 ? ceil(cfg->sat_fraction * (double)m->w) : 1.0;
    m->sat_needed = need < 1.0 ? 1 : (size_t)need;
    m->buf = work;
    m->x_last = 0.0;
    memset(&m->ref, 0, sizeof m->ref);
    memset(&m->last, 0, sizeof m->last);
    mw_monitor_restart(m);
    return MW_OK;
}

MW_API int mw_monitor_verdict(const mw_monitor *m, const mw_window_stats *ref,
                              const mw_window_stats *win, mw_unstable_why *why)
{
    const mw_monitor_config *c = &m->cfg;
    int oscillating = win->reversals >= c->det.min_reversals;
    mw_unstable_why y = MW_WHY_NONE;
    if (win->saturated >= m->sat_needed)
        y = MW_WHY_SATURATION;
    else if (ref && win->env > c->det.growth * ref->env + 2.0 * c->det.quantum
             && win->env > c->env_floor && (oscillating || !c->require_reversals))
        y = MW_WHY_GROWTH;
    else if (c->env_max > 0.0 && win->env > c->env_max && oscillating)
        y = MW_WHY_ENVELOPE;
    if (why)
        *why = y;
    if (y != MW_WHY_NONE)
        return MW_RESP_UNSTABLE;
    return oscillating ? MW_RESP_LIMIT_CYCLE : MW_RESP_QUIET;
}

MW_API int mw_monitor_step(mw_monitor *m, double x, double F, int saturated)
{
    mw_window_stats *c = &m->cur;
    size_t t, slot;
    double old;
    int verdict = MW_RESP_NONE;
    if (m->cur.n == 0)
        window_open(m, x);
    t = m->t;
    slot = t % m->span;
    /* envelope: running sum of x - x0 over the centred span, in a batch pass's order */
    old = m->buf[slot];
    m->buf[slot] = x;
    if (t < m->span)
        m->s += x - m->x0;
    else
        m->s += (x - m->x0) - (old - m->x0);
    if (t + 1 >= m->span) {
        double xc = m->buf[(t - m->h) % m->span];
        double d = fabs((xc - m->x0) - m->s / (double)m->span);
        c->env = d > c->env ? d : c->env;
    }
    /* direction reversals of the count */
    if (t > 0) {
        double dx = x - m->x_last;
        int s = dx > 0.0 ? 1 : (dx < 0.0 ? -1 : 0);
        if (s != 0) {
            if (m->dir != 0 && s != m->dir)
                c->reversals++;
            m->dir = s;
        }
    }
    m->x_last = x;
    c->x_min = x < c->x_min ? x : c->x_min;
    c->x_max = x > c->x_max ? x : c->x_max;
    c->F_min = F < c->F_min ? F : c->F_min;
    c->F_max = F > c->F_max ? F : c->F_max;
    if (saturated && ++c->saturated == m->sat_needed && !m->tripped) {
        m->tripped = 1;
        m->why = MW_WHY_SATURATION;
        m->last = *c;
        m->last.n = t + 1;
        verdict = MW_RESP_UNSTABLE;
    }
    c->n = t + 1;
    m->t = t + 1;
    if (m->t == m->w) {
        mw_unstable_why why;
        int v = mw_monitor_verdict(m, m->windows > 0 ? &m->ref : NULL, c, &why);
        m->last = *c;
        if (m->windows == 0 || m->cfg.ref_previous)
            m->ref = *c;
        m->windows++;
        if (v == MW_RESP_UNSTABLE)
            m->why = why;
        c->n = 0;              /* the next sample opens a new window */
        verdict = v;
    }
    return verdict;
}

MW_API const char *mw_unstable_why_name(mw_unstable_why why)
{
    switch (why) {
    case MW_WHY_SATURATION: return "saturation";
    case MW_WHY_GROWTH:     return "growth";
    case MW_WHY_ENVELOPE:   return "envelope";
    case MW_WHY_RUMBLE:     return "rumble";
    case MW_WHY_ENERGY:     return "energy";
    case MW_WHY_DIVERGENCE: return "divergence";
    default:                return "none";
    }
}

/* ---- the live detector (monitor.h) --------------------------------------- */

MW_API int mw_watch_config_check(const mw_watch_config *c, mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", c->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", c->delta, 0.0, 1.0, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "c", "N", c->c, 0.0, 1e6, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "b", "N*s/m", c->b, 0.0, 1e9, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_max", "N", c->F_max, 0.0, 1e9, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "K", "N/m", c->K, -1e9, 1e9, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_noise", "N", c->F_noise, 0.0, 1e12, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "f_human", "Hz", c->f_human, 0.5, 0.125 / c->T, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "rumble_factor", "", c->rumble_factor, 1.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "rumble_cycles", "", (double)c->rumble_cycles, 2.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "energy_cycles", "", (double)c->energy_cycles, 1.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "hyst_counts", "counts", c->hyst_counts, 1.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "div_window_s", "s", c->div_window_s, 2.0 * c->T, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "div_windows", "", (double)c->div_windows, 2.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "div_growth", "", c->div_growth, 1.0, 10.0, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sat_window_s", "s", c->sat_window_s, 2.0 * c->T, 10.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sat_fraction", "", c->sat_fraction, 0.01, 0.5, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sat_windows", "", (double)c->sat_windows, 1.0, 100.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sigma_min", "1/s", c->sigma_min, 0.0, 1000.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "kg", c->m, 0.0, 1e6, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "sat_alt_s", "s", c->sat_alt_s, 2.0 * c->T, 10.0, 0, 0);
    return rc;
}

static void watch_derive(mw_watch *w)
{
    const mw_watch_config *c = &w->cfg;
    w->hyst_x = c->hyst_counts * c->delta * (1.0 - 1e-9);
    w->hyst_F = 0.5 * c->F_noise;
    w->rumble_min = c->rumble_factor * c->F_noise;
    w->rumble_on = c->F_noise < c->F_max;
    w->half_max = 0.5 / (c->f_human * c->T);
}

MW_API int mw_watch_init(mw_watch *w, const mw_watch_config *cfg, mw_param_error *err)
{
    size_t dw;
    int rc = mw_watch_config_check(cfg, err);
    if (rc != MW_OK)
        return rc;
    memset(w, 0, sizeof *w);
    w->cfg = *cfg;
    dw = (size_t)(cfg->div_window_s / cfg->T + 0.5);
    w->div[0].dw = dw < 2 ? 2 : dw;
    w->div[1].dw = w->div[0].dw * (size_t)cfg->div_windows;
    dw = (size_t)(cfg->sat_window_s / cfg->T + 0.5);
    w->sw = dw < 2 ? 2 : dw;
    dw = (size_t)(cfg->sat_alt_s / cfg->T + 0.5);
    w->sa = dw < 2 ? 2 : dw;
    w->s_need = (size_t)ceil(cfg->sat_fraction * (double)w->sw - 1e-9);
    if (w->s_need < 1)
        w->s_need = 1;
    watch_derive(w);
    mw_watch_restart(w);
    return MW_OK;
}

MW_API void mw_watch_restart(mw_watch *w)
{
    w->k = 0;
    w->why = MW_WHY_NONE;
}

MW_API void mw_watch_set_noise(mw_watch *w, double F_noise)
{
    w->cfg.F_noise = (F_noise >= 0.0 && F_noise < w->cfg.F_max) ? F_noise : w->cfg.F_max;
    watch_derive(w);
    mw_watch_restart(w);
}

MW_API int mw_watch_rumble_on(const mw_watch *w)
{
    return w->rumble_on;
}

/* the first sample of a series: every rule starts from here */
static void watch_prime(mw_watch *w, double x, double F, double S)
{
    int i;
    w->x0 = w->x_prev = x;
    w->F_prev = w->F_prev2 = F;
    w->xdir = 0;
    w->x_ext = w->x_last_ext = x;
    w->x_ext_k = w->x_last_k = 0;
    w->S_ext = w->S_last_ext = S;
    w->hc_E = w->hc_D = w->hc_Q = 0.0;
    w->hc_F0 = F;
    w->swing_prev = 0.0;
    w->e_count = 0;
    w->Fdir = 0;
    w->F_ext = w->F_last_ext = F;
    w->F_ext_k = w->F_last_k = 0;
    w->rswing_prev = w->rcyc_prev = w->rcyc_prev2 = 0.0;
    w->r_count = 0;
    for (i = 0; i < 2; i++) {
        mw_watch_div *d = &w->div[i];
        d->dt = 0;
        d->x0 = x;
        d->E = d->Q = d->Fs = 0.0;
        d->F0 = F;
        d->S0 = S;
        d->prev = d->ratio = 0.0;
        d->count = 0;
    }
    w->st = w->s_pos = w->s_neg = w->s_wide = w->s_alt = 0;
    w->s_count = w->s_sign = 0;
    w->s_x = x;
}

/* energy: a reversal of x_q ended a half-cycle */
static int energy_half(mw_watch *w, double x, double F, double S)
{
    const mw_watch_config *c = &w->cfg;
    double swing = fabs(w->x_ext - w->x_last_ext);
    double dur = (double)(w->x_ext_k - w->x_last_k) * c->T;
    /* the work the law did, less what it took from its own storage over
     * the half-cycle (a wall spring's, or a coupling's spring and proxy) */
    double gen = w->hc_E + (w->S_ext - w->S_last_ext) - w->hc_D
               - c->delta * (w->hc_Q + fabs(F) + fabs(w->hc_F0));
    /* growth at sigma_min or faster over the half-cycle: e^{sigma t} >= 1 + sigma t
     * (a forced swing that the excitation widens slowly does not count) */
    int grows = w->swing_prev > 0.0 && swing >= w->swing_prev + c->delta * (1.0 - 1e-9) &&
                swing >= w->swing_prev * (1.0 + c->sigma_min * dur) &&
                swing >= 3.0 * c->delta * (1.0 - 1e-9);
    w->e_count = (grows && gen > 0.0) ? w->e_count + 1 : 0;
    w->swing_prev = swing;
    w->x_last_ext = w->x_ext;
    w->x_last_k = w->x_ext_k;
    w->S_last_ext = w->S_ext;
    w->x_ext = x;
    w->x_ext_k = w->k;
    w->S_ext = S;
    w->xdir = -w->xdir;
    w->hc_E = w->hc_D = w->hc_Q = 0.0;
    w->hc_F0 = F;
    return w->e_count >= c->energy_cycles;
}

/* rumble: a reversal of F ended a half-cycle. A cycle's amplitude (this
 * swing and the one before) must exceed the cycle's before it by F_noise:
 * a ring of a stable loop decays, however slowly, and each of the two
 * swings may gain a quantum of F_noise / 2 from the encoder alone (a
 * near-bound damper's Nyquist ring after a hard tap does); asymmetric
 * half-cycles of a force with an offset cancel in the sum. */
static int rumble_half(mw_watch *w, double F)
{
    double swing = fabs(w->F_ext - w->F_last_ext);
    double dur = (double)(w->F_ext_k - w->F_last_k);
    double cyc = swing + w->rswing_prev;
    int fast = swing >= w->rumble_min && dur <= w->half_max;
    int ok = fast && w->rswing_prev > 0.0 && (w->rcyc_prev <= 0.0 || cyc >= w->rcyc_prev + 2.0 * w->hyst_F);
    w->r_count = ok ? w->r_count + 1 : 0;
    w->rcyc_prev = fast && w->rswing_prev > 0.0 ? w->rcyc_prev2 : 0.0;
    w->rcyc_prev2 = fast && w->rswing_prev > 0.0 ? cyc : 0.0;
    w->rswing_prev = fast ? swing : 0.0;
    w->F_last_ext = w->F_ext;
    w->F_last_k = w->F_ext_k;
    w->F_ext = F;
    w->F_ext_k = w->k;
    w->Fdir = -w->Fdir;
    return w->rumble_on && w->r_count >= w->cfg.rumble_cycles;
}

/* divergence: a window of div_window_s ended. The renderer's work in the
 * window must exceed its quantization bound (it drives the motion), less
 * what it took from a storage that is never negative (a coupling's spring
 * and proxy dragging the device along give back what they held; a negative
 * spring's runaway releases a storage without a floor, which is
 * generation, so it is not subtracted), and the displacement per window must grow by div_growth
 * at a ratio that does not fall by more than 10 % (an exponential keeps its
 * ratio; a push from rest, t^2, has ratios falling towards 1). The law's
 * force must grow by div_growth too, unless clipped at F_max: a runaway's
 * renderer force grows with the motion, the force under a constant push or
 * a chirp does not (the 10 % alone lets a t^2 push through from its third
 * window). */
static int divergence_window(const mw_watch_config *c, mw_watch_div *d, double x, double F, double S)
{
    double disp = x - d->x0;
    double S1 = S > 0.0 ? S : 0.0, S0 = d->S0 > 0.0 ? d->S0 : 0.0;
    int pushes = d->E + (S1 - S0) > c->delta * (d->Q + fabs(F) + fabs(d->F0));
    double ratio = d->prev != 0.0 ? disp / d->prev : 0.0;
    double Tw = (double)d->dw * c->T, v = disp / Tw, Fa = d->Fs / (double)d->dw;
    /* the external force that the device's own dynamics leave, m a + F + b v
     * + c sgn v (the actuator applies -F), within the quantizer's error on
     * m a and b v: near 0 when the renderer alone drives the motion (a tap
     * has ended and the loop runs away), the person's force under a push */
    double Fext = c->m * (disp - d->prev) / (Tw * Tw) + Fa + c->b * v + (v > 0.0 ? c->c : v < 0.0 ? -c->c : 0.0);
    double Ftol = 4.0 * c->delta * (c->m / (Tw * Tw) + c->b / Tw);
    int alone = c->m > 0.0 && d->prev != 0.0 && fabs(Fext) <= Ftol && fabs(Fa) > Ftol;
    int force_grows = alone || fabs(F) >= c->div_growth * fabs(d->F0) || fabs(F) >= c->F_max * (1.0 - 1e-9);
    /* the ratio may fall by what one count on each displacement explains,
     * or by 10 % (the filter's lag as a runaway starts; an excitation on
     * top of a slow one); a t^2 push passes that from its third window, so
     * the force's growth is what tells it from a runaway */
    double tol = d->prev != 0.0 && disp != 0.0 ? 1.0 - c->delta * (1.0 / fabs(disp) + 1.0 / fabs(d->prev)) : 0.0;
    int grows;
    if (tol > 0.9)
        tol = 0.9;
    grows = fabs(disp) >= 2.0 * c->delta * (1.0 - 1e-9) && ratio >= c->div_growth &&
            (d->ratio <= 0.0 || ratio >= tol * d->ratio) && force_grows;
    d->count = (grows && pushes) ? d->count + 1 : 0;
    d->ratio = grows && pushes ? ratio : 0.0;
    d->prev = disp;
    d->x0 = x;
    d->E = d->Q = d->Fs = 0.0;
    d->F0 = F;
    d->S0 = S;
    d->dt = 0;
    return d->count >= c->div_windows;
}

MW_API mw_unstable_why mw_watch_step(mw_watch *w, double x, double F, int saturated)
{
    /* the configuration's wall spring, at rest where the series began */
    double e = w->k == 0 ? 0.0 : x - w->x0;
    return mw_watch_step_stored(w, x, F, saturated, 0.5 * w->cfg.K * e * e);
}

MW_API mw_unstable_why mw_watch_step_stored(mw_watch *w, double x, double F, int saturated, double S)
{
    const mw_watch_config *c = &w->cfg;
    double dx, e, q;
    int i;
    if (w->why != MW_WHY_NONE)
        return w->why;
    if (!MW_FINITE(S))
        S = 0.0;
    if (w->k++ == 0) {
        watch_prime(w, x, F, S);
        return MW_WHY_NONE;
    }
    dx = x - w->x_prev;
    e = -w->F_prev * dx;                 /* the held force F_act = -F over the sample's motion */
    q = fabs(w->F_prev - w->F_prev2);
    /* energy: the half-cycle's sums, reversals of x_q with hysteresis */
    w->hc_E += e;
    w->hc_D += c->b * dx * dx / c->T + c->c * fabs(dx);
    w->hc_Q += q;
    if (w->xdir == 0) {
        if (fabs(x - w->x_last_ext) >= w->hyst_x) {
            w->xdir = x > w->x_last_ext ? 1 : -1;
            w->x_ext = x;
            w->x_ext_k = w->k;
            w->S_ext = S;
        }
    } else if ((double)w->xdir * (x - w->x_ext) > 0.0) {
        w->x_ext = x;
        w->x_ext_k = w->k;
        w->S_ext = S;
    } else if ((double)w->xdir * (w->x_ext - x) >= w->hyst_x && energy_half(w, x, F, S)) {
        w->why = MW_WHY_ENERGY;
    }
    /* rumble: reversals of F with hysteresis F_noise / 2 */
    if (w->Fdir == 0) {
        if (fabs(F - w->F_last_ext) > w->hyst_F) {
            w->Fdir = F > w->F_last_ext ? 1 : -1;
            w->F_ext = F;
            w->F_ext_k = w->k;
        }
    } else if ((double)w->Fdir * (F - w->F_ext) >= 0.0) {
        w->F_ext = F;
        w->F_ext_k = w->k;
    } else if ((double)w->Fdir * (w->F_ext - F) > w->hyst_F && rumble_half(w, F) &&
               w->why == MW_WHY_NONE) {
        w->why = MW_WHY_RUMBLE;
    }
    /* divergence: windows */
    for (i = 0; i < 2; i++) {
        mw_watch_div *d = &w->div[i];
        d->E += e;
        d->Q += q;
        d->Fs += w->F_prev;
        if (++d->dt >= d->dw && divergence_window(c, d, x, F, S) && w->why == MW_WHY_NONE)
            w->why = MW_WHY_DIVERGENCE;
    }
    /* saturation: clipped both ways in sat_windows windows in a row */
    /* a run of sat_alt_s of samples each clipped with the sign opposite the
     * last: a full-force oscillation at f_s / 2, which no person's motion and
     * no decaying ring makes (nor the quantizer alone: its chatter skips
     * samples), trips at once */
    w->s_alt = saturated && (F > 0.0 ? 1 : -1) == -w->s_sign ? w->s_alt + 1 : (saturated ? 1 : 0);
    if (w->s_alt >= w->sa && w->why == MW_WHY_NONE)
        w->why = MW_WHY_SATURATION;
    if (saturated) {
        int sg = F > 0.0 ? 1 : -1;
        if (sg > 0)
            w->s_pos++;
        else
            w->s_neg++;
        /* a flip between the limits over fewer than hyst_counts counts is
         * what the quantizer alone does when F_noise >= F_max: one count
         * already swings the force across the whole range */
        if (w->s_sign != 0 && sg != w->s_sign && fabs(x - w->s_x) >= w->hyst_x)
            w->s_wide++;
        if (sg != w->s_sign)
            w->s_x = x;
        w->s_sign = sg;
    }
    if (++w->st >= w->sw) {
        int both = w->s_pos > 0 && w->s_neg > 0 && w->s_pos + w->s_neg >= w->s_need &&
                   (w->rumble_on || w->s_wide >= 2);
        w->s_count = both ? w->s_count + 1 : 0;
        if (w->s_count >= c->sat_windows && w->why == MW_WHY_NONE)
            w->why = MW_WHY_SATURATION;
        w->st = w->s_pos = w->s_neg = w->s_wide = 0;
    }
    w->F_prev2 = w->F_prev;
    w->F_prev = F;
    w->x_prev = x;
    return w->why;
}
