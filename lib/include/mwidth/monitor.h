/* SPDX-License-Identifier: BSD-3-Clause */
/* monitor.h: the instability detector of Sec. VII-A/B of the M-Width paper in
 * streaming form, one sample at a time with no allocation: the one
 * implementation behind mw_classify() (sweep.h, a recorded run) and the
 * safety layer of mwidth-rtd (a live loop).
 *
 * The quantized position x_q [m] and the force F [N] are cut into consecutive
 * windows of w = round(window_s / T) samples (at least 2). Per window the
 * monitor keeps (mw_window_stats):
 *   env        max |x_q(i) - mean(x_q(i-h .. i+h))| over the i whose centred
 *              span of 2h + 1 samples (h = w / 8, at least 1) lies inside the
 *              window: the oscillation envelope about the local mean, with a
 *              drift removed to its curvature x'' h^2 / 6;
 *   reversals  direction reversals of the encoder count;
 *   saturated  samples whose force was clipped at F_max;
 *   x and F extremes.
 * Each window ends with a verdict (MW_RESP_*) against a reference window (the
 * first of the series, as mw_classify compares the last window with the
 * first after the impulse; or the previous one, for a live loop):
 *   UNSTABLE     saturated >= max(1, ceil(sat_fraction w))     "saturation"
 *                (returned in the very sample that reaches the count), or
 *                env > growth env_ref + 2 quantum and env > env_floor, with
 *                reversals >= min_reversals if require_reversals  "growth", or
 *                env_max > 0, env > env_max and reversals >= min_reversals
 *                                                                "envelope";
 *   LIMIT_CYCLE  reversals >= min_reversals;
 *   QUIET        otherwise.
 * Units: m, N, s. */
#ifndef MWIDTH_MONITOR_H
#define MWIDTH_MONITOR_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/sweep.h"

#ifdef __cplusplus
extern "C" {
#endif

/* mw_monitor_step's answer when no window ended in this sample */
#define MW_RESP_NONE (-1)

/* why a window was UNSTABLE */
typedef enum mw_unstable_why {
    MW_WHY_NONE = 0,
    MW_WHY_SATURATION,     /* force at F_max for the set fraction of a window */
    MW_WHY_GROWTH,         /* envelope grew past growth x the reference window */
    MW_WHY_ENVELOPE        /* sustained oscillation with an envelope above env_max */
} mw_unstable_why;

typedef struct mw_monitor_config {
    mw_detector det;        /* window_s, growth, min_reversals, quantum (sweep.h) */
    double sat_fraction;    /* 0..1: saturated share of a window that is UNSTABLE; 0 = any sample */
    double env_floor;       /* [m] >= 0: growth counts only above this envelope */
    double env_max;         /* [m] >= 0: sustained oscillation bound; 0 = off */
    int    ref_previous;    /* 0: reference = first window of the series; 1: the previous window */
    int    require_reversals; /* 1: growth needs min_reversals reversals in the window too */
} mw_monitor_config;

typedef struct mw_window_stats {
    size_t n;               /* samples in the window so far */
    double env;             /* envelope about the centred local mean [m] */
    int    reversals;       /* encoder-count direction reversals */
    size_t saturated;       /* samples with the force clipped */
    double x_min, x_max;    /* [m] */
    double F_min, F_max;    /* [N] */
} mw_window_stats;

/* State (fields private). The span buffer is caller memory of
 * mw_monitor_work_len() doubles, kept for the monitor's life. */
typedef struct mw_monitor {
    mw_monitor_config cfg;
    size_t w, h, span, sat_needed;
    double *buf;
    size_t t;               /* sample index inside the current window */
    double x0, s;           /* window origin and the running sum of x - x0 over the span */
    double x_last;
    int    dir;             /* last non-zero count direction */
    size_t windows;         /* windows completed since mw_monitor_restart */
    int    tripped;         /* the current window already returned UNSTABLE */
    mw_window_stats cur, ref, last;
    mw_unstable_why why;    /* reason of the last UNSTABLE verdict */
} mw_monitor;

/* mw_detector_default() with sat_fraction 0, env_floor 0, env_max 0,
 * ref_previous 0, require_reversals 0: exactly mw_classify's rules. */
void   mw_monitor_config_default(mw_monitor_config *cfg);
/* MW_OK or MW_EINVAL naming the field (window_s > 0 with T, growth > 0,
 * min_reversals >= 1, quantum 0..1 m, sat_fraction 0..1, env_floor and
 * env_max >= 0 and finite, T in the library's range). */
int    mw_monitor_config_check(const mw_monitor_config *cfg, double T_s, mw_param_error *err);
/* Doubles of span memory the monitor needs (0 if the configuration is invalid). */
size_t mw_monitor_work_len(const mw_monitor_config *cfg, double T_s);
int    mw_monitor_init(mw_monitor *m, const mw_monitor_config *cfg, double T_s,
                       double *work, size_t work_len, mw_param_error *err);
/* A new series: forgets the reference window (a new M, a new impulse). */
void   mw_monitor_restart(mw_monitor *m);
/* One sample: x_q [m], F [N], saturated (the force was clipped). Returns
 * MW_RESP_NONE, or the verdict of the window this sample ended (or made
 * UNSTABLE through saturation). The window's statistics are then in m->last,
 * the reason of an UNSTABLE verdict in m->why. O(1), no allocation. */
int    mw_monitor_step(mw_monitor *m, double xq_m, double F_N, int saturated);
/* The verdict rule alone, for a window against a reference (NULL: none). */
int    mw_monitor_verdict(const mw_monitor *m, const mw_window_stats *ref,
                          const mw_window_stats *win, mw_unstable_why *why);
/* "saturation", "growth", "envelope" or "none". */
const char *mw_unstable_why_name(mw_unstable_why why);

#ifdef __cplusplus
}
#endif
#endif
