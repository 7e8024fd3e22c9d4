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

/** Fills the default configuration: mw_detector_default() with sat_fraction
 * 0, env_floor 0, env_max 0, ref_previous 0, require_reversals 0: exactly
 * mw_classify's rules.
 * @param cfg  the configuration to fill (caller memory) */
void   mw_monitor_config_default(mw_monitor_config *cfg);
/** Checks a configuration: window_s > 0 with T, growth > 0, min_reversals
 * >= 1, quantum 0..1 m, sat_fraction 0..1, env_floor and env_max >= 0 and
 * finite, T in the library's range.
 * @param cfg  the configuration (caller memory, read only)
 * @param T_s  sample period T [s], in [1e-6, 1]
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int    mw_monitor_config_check(const mw_monitor_config *cfg, double T_s, mw_param_error *err);
/** The span memory the monitor needs, for mw_monitor_init.
 * @param cfg  the configuration (caller memory, read only)
 * @param T_s  sample period T [s]
 * @return the number of doubles, 2h + 1; 0 if the configuration is invalid */
size_t mw_monitor_work_len(const mw_monitor_config *cfg, double T_s);
/** Validates cfg (as mw_monitor_config_check) and initialises the monitor
 * at the start of a series.
 * @param m         the monitor state (caller memory; no allocation)
 * @param cfg       the configuration, copied (caller memory, read only)
 * @param T_s       sample period T [s], in [1e-6, 1]
 * @param work      span buffer of positions [m] (caller memory of work_len doubles, kept by the
 *                  monitor for its life: do not free or reuse it before)
 * @param work_len  size of work [doubles], >= mw_monitor_work_len(cfg, T_s)
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field ("work_len" when work is NULL
 *         or too short) */
int    mw_monitor_init(mw_monitor *m, const mw_monitor_config *cfg, double T_s,
                       double *work, size_t work_len, mw_param_error *err);
/** A new series: forgets the reference window (a new M, a new impulse).
 * @param m  the monitor state, initialised by mw_monitor_init (caller memory) */
void   mw_monitor_restart(mw_monitor *m);
/** One sample. The window's statistics are then in m->last, the reason of an
 * UNSTABLE verdict in m->why. O(1), no allocation.
 * @param m          the monitor state, initialised by mw_monitor_init (caller memory)
 * @param xq_m       quantized position x_q [m]
 * @param F_N        force F [N]
 * @param saturated  1: the force was clipped at F_max in this sample; 0: not
 * @return MW_RESP_NONE, or the verdict (MW_RESP_*) of the window this sample
 *         ended (or made UNSTABLE through saturation) */
int    mw_monitor_step(mw_monitor *m, double xq_m, double F_N, int saturated);
/** The verdict rule alone, for a window against a reference.
 * @param m    the monitor, for its configuration (caller memory, read only)
 * @param ref  the reference window (caller memory, read only; NULL: none)
 * @param win  the window judged (caller memory, read only)
 * @param why  receives the reason of an UNSTABLE verdict, MW_WHY_NONE
 *             otherwise (caller memory; may be NULL)
 * @return MW_RESP_UNSTABLE, MW_RESP_LIMIT_CYCLE or MW_RESP_QUIET */
int    mw_monitor_verdict(const mw_monitor *m, const mw_window_stats *ref,
                          const mw_window_stats *win, mw_unstable_why *why);
/** The name of a reason.
 * @param why  MW_WHY_*
 * @return a static string: "saturation", "growth", "envelope" or "none" */
const char *mw_unstable_why_name(mw_unstable_why why);

#ifdef __cplusplus
}
#endif
#endif
