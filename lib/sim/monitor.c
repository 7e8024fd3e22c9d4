/* SPDX-License-Identifier: BSD-3-Clause */
/* monitor.c: the streaming instability detector of monitor.h (Sec. VII-A/B of
 * the M-Width paper). The envelope's running sum is updated in exactly the
 * order of a batch pass over the window, so mw_classify() on a record and
 * mwidth-rtd on the live loop give bit-identical statistics. m, N, s. */
#include "mwidth/monitor.h"
#include "internal.h"

#include <string.h>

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
    default:                return "none";
    }
}
