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
#include "mwidth/law.h"
#include "mwidth/device.h"

#ifdef __cplusplus
extern "C" {
#endif

/* the verdicts of a window (mw_monitor_step) and of a recorded run
 * (mw_classify, sweep.h) */
#define MW_RESP_QUIET       0
#define MW_RESP_LIMIT_CYCLE 1
#define MW_RESP_UNSTABLE    2

typedef struct mw_detector {
    double window_s;       /* window length [s] > 0 (default 0.5 s) */
    double growth;         /* UNSTABLE if env_last > growth * env_first (x_q envelopes); > 0 (default 1) */
    int    min_reversals;  /* LIMIT_CYCLE if >= this many count reversals in the last window, >= 1 (default 4) */
    double quantum;        /* position resolution of x_q [m], 0..1 (default 0: unquantized); mw_sweep
                            * uses the encoder delta when this is 0 and the run quantizes */
} mw_detector;

/** Fills the default detector: window 0.5 s, growth 1, 4 reversals, quantum 0.
 * @param det  the detector to fill (caller memory) */
void mw_detector_default(mw_detector *det);

/* mw_monitor_step's answer when no window ended in this sample */
#define MW_RESP_NONE (-1)

/* why a window was UNSTABLE */
typedef enum mw_unstable_why {
    MW_WHY_NONE = 0,
    MW_WHY_SATURATION,     /* force at F_max for the set fraction of a window */
    MW_WHY_GROWTH,         /* envelope grew past growth x the reference window */
    MW_WHY_ENVELOPE,       /* sustained oscillation with an envelope above env_max */
    MW_WHY_RUMBLE,         /* live detector: a force oscillation above the noise bound that does not decay */
    MW_WHY_ENERGY,         /* live detector: renderer energy beyond dissipation while the swing grows */
    MW_WHY_DIVERGENCE      /* live detector: a monotonic runaway the renderer drives */
} mw_unstable_why;

typedef struct mw_monitor_config {
    mw_detector det;        /* window_s, growth, min_reversals, quantum (above) */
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
 * @return a static string: "saturation", "growth", "envelope", "rumble",
 *         "energy", "divergence" or "none" */
const char *mw_unstable_why_name(mw_unstable_why why);

/* ---- the live detector: mwidth-rtd's safety monitor ----------------------
 *
 * Fed the loop's own samples (x_q [m], the law's force F [N], F_act = -F
 * held over the sample), it stops a loop whose motion grows by itself. Four
 * rules, each for a way a sampled renderer goes unstable, each with its
 * thresholds from the configuration (mw_watch_config_for):
 *
 *  rumble      the force's swings between reversals (hysteresis F_noise / 2)
 *              of half-cycles shorter than 1/(2 f_human) [s], each at least
 *              rumble_factor F_noise, each cycle (two swings) larger than the
 *              one before by F_noise (each swing is the quantizer's jitter
 *              of F_noise / 2 uncertain: a slowly decaying ring does not
 *              count), rumble_cycles in a row. F_noise = delta ||C||_1 (eq. 37
 *              generalised, renderer.h) bounds the force the quantizer alone
 *              makes, so noise cannot trip it; a person's motion is slower
 *              than f_human. Catches oscillatory instabilities above the
 *              human band (omega* of eq. 21 for M, K, B, Kc, Bc above their
 *              upper bound), saturated or not. Off when F_noise >= F_max: the
 *              quantizer alone saturates the actuator both ways and a swing
 *              of 2 F_max tells nothing (mw_watch.rumble_on says which).
 *  energy      Hannaford & Ryu's passivity observer per half-cycle of x_q
 *              (reversals with a hysteresis of hyst_counts counts): the
 *              renderer's work into the device port E = sum -F(j) (x_q(j+1)
 *              - x_q(j)) plus the change of the wall spring's storage
 *              K (x - x0)^2 / 2 (the kinetic storages vanish at a reversal),
 *              minus what the device's own damping and friction dissipate,
 *              sum b dx^2/T + c |dx|, minus the quantization bound delta
 *              (sum |F(j) - F(j-1)| + |F_first| + |F_last|) (summation by
 *              parts with the +-delta quantizer error). Positive in
 *              energy_cycles half-cycles in a row whose swings (>= 3 counts)
 *              each grow by at least a count and by sigma_min t or more (t
 *              the half-cycle's duration; 1 + sigma t <= e^{sigma t}): the
 *              renderer is the source of a growing motion (a stable renderer
 *              outside its passive range generates energy too, but into a
 *              motion that does not grow, or that an excitation such as a
 *              chirp through a resonance widens slowly). Catches low-frequency oscillatory instabilities in the
 *              human band (negative M against an environment, negative B).
 *  divergence  windows of div_window_s: the displacement keeps its sign,
 *              is at least 2 counts and grows by div_growth per window, the
 *              law's force grows by div_growth too (or is at F_max), and
 *              the renderer's work in each window exceeds its quantization
 *              bound (it pushes along the motion), div_windows in a row. In
 *              a runaway the renderer's force grows with the motion, or
 *              drives it alone: the external force that the device's own
 *              dynamics leave, m a + F + b v + c sgn v per window, is within
 *              the quantizer's error 4 delta (m/t^2 + b/t) (t the window);
 *              under a person's push or a chirp neither holds. Two window lengths,
 *              div_window_s and div_windows times it (the first's whole
 *              span), either trips: the short one stops a fast runaway
 *              before the velocity limit, the long one sees one too slow
 *              to grow by div_growth within a short window.
 *              Catches a monotonic runaway (m + M < 0, K below -ke) without
 *              reversals; a person's push from rest saturates, so its
 *              displacement per window stops growing.
 *  saturation  in sat_windows windows of sat_window_s in a row the force
 *              was clipped at +F_max and at -F_max, in at least sat_fraction
 *              of each window's samples together: the force chatters between
 *              the limits (a saturated oscillation, whose amplitude no longer
 *              grows). A person's push into a wall saturates one way; a tap's
 *              ring on a stiff wall, both ways but briefly. With F_noise >=
 *              F_max (outside the noise-free region, eq. 37 generalised; the
 *              preflight warns) one count of x_q already swings the force
 *              across the range, so a window also needs two flips between
 *              the limits over at least hyst_counts counts each: chatter that
 *              the quantizer alone explains does not count. Clipped at every
 *              sample with alternating sign for sat_alt_s (a full-force
 *              oscillation at f_s / 2) trips at once.
 * Per sample: O(1), no allocation, no library call but fabs. SI units. */

typedef struct mw_watch_config {
    double T;              /* sample period [s], in [1e-6, 1] */
    double delta;          /* encoder resolution [m/count], > 0 */
    double c;              /* device Coulomb friction [N], >= 0 */
    double b;              /* device viscous damping [N*s/m], >= 0 */
    double F_max;          /* the law's force limit [N], > 0 */
    double K;              /* the direct wall's spring [N/m] (its storage enters the energy), finite */
    double F_noise;        /* delta ||C||_1 [N], >= 0: the quantizer's force bound */
    double f_human;        /* [Hz] in [0.5, 1/(8T)]: a rumble half-cycle is shorter than 1/(2 f_human) */
    double rumble_factor;  /* [1] in [1, 100]: a rumble swing is at least this times F_noise */
    int    rumble_cycles;  /* [half-cycles] in [2, 100] */
    int    energy_cycles;  /* [half-cycles] in [1, 100] */
    double hyst_counts;    /* [counts] in [1, 100]: a reversal of x_q */
    double div_window_s;   /* [s], 2 T .. 1 s */
    int    div_windows;    /* in [2, 100] */
    double div_growth;     /* [1] in (1, 10] */
    double sat_window_s;   /* [s], 2 T .. 10 s */
    double sat_fraction;   /* [1] in [0.01, 0.5] */
    int    sat_windows;    /* in [1, 100] */
    double sigma_min;      /* [1/s] in [0, 1000]: the slowest growth the energy rule counts */
    double m;              /* device mass [kg], >= 0 (0: unknown, no external-force estimate) */
    double sat_alt_s;      /* [s], 2 T .. 10 s: clipped with alternating sign every sample this long trips */
} mw_watch_config;

/* one window length of the divergence rule (part of mw_watch) */
typedef struct mw_watch_div {
    /* private: */
    size_t dw, dt;
    double x0, E, Q, F0, Fs, prev, ratio, S0;
    int    count;
} mw_watch_div;

typedef struct mw_watch {
    /* private: */
    mw_watch_config cfg;
    double hyst_x, hyst_F, rumble_min, half_max;
    int    rumble_on;
    unsigned long long k;
    double x0, x_prev, F_prev, F_prev2;
    /* energy: half-cycles of x_q */
    int    xdir;
    double x_ext, x_last_ext, hc_E, hc_D, hc_Q, hc_F0, swing_prev;
    double S_ext, S_last_ext;   /* the renderer's storage at those extremes [J] */
    unsigned long long x_ext_k, x_last_k;
    int    e_count;
    /* rumble: half-cycles of F */
    int    Fdir;
    double F_ext, F_last_ext, rswing_prev, rcyc_prev, rcyc_prev2;
    unsigned long long F_ext_k, F_last_k;
    int    r_count;
    /* divergence: windows of two lengths */
    mw_watch_div div[2];
    /* saturation: windows */
    size_t sw, sa, st, s_pos, s_neg, s_need, s_wide, s_alt;
    int    s_count, s_sign;
    double s_x;
    mw_unstable_why why;
} mw_watch;

/** The detector's configuration for a loop, the one derivation mwidth-rtd
 * and the Python replay (mwidth.monitor) share: T, F_max and K from the law,
 * delta, c, b, m from the device, F_noise = delta ||C||_1 of the law's renderer
 * (mw_renderer_norm_l1, upper end; F_max if C is unstable on its own), and
 * the rules' defaults: f_human 15 Hz, rumble_factor 3, rumble_cycles 4,
 * energy_cycles 2, hyst_counts 2, div_window_s 0.01 s, div_windows 4,
 * div_growth 1.1, sat_window_s 0.1 s, sat_fraction 0.2, sat_windows 5,
 * sigma_min 2 /s, sat_alt_s 0.01 s
 * (chosen on the corpus of tests/test_monitor_corpus.py). Not for the real-time path (it computes a norm).
 * @param cfg  receives the configuration (caller memory)
 * @param law  the law configuration (caller memory, read only; checked)
 * @param dev  the device: delta [m], c [N], b [N*s/m] (caller memory, read only; checked)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int  mw_watch_config_for(mw_watch_config *cfg, const mw_law_config *law, const mw_device *dev,
                         mw_param_error *err);
/** Checks every field against its range above (none of which turns a rule off).
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int  mw_watch_config_check(const mw_watch_config *cfg, mw_param_error *err);
/** Validates cfg and starts the detector (the first step primes it).
 * @param w    the detector state (caller memory; no allocation)
 * @param cfg  the configuration, copied (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int  mw_watch_init(mw_watch *w, const mw_watch_config *cfg, mw_param_error *err);
/** A new series at the current position (a new M in a sweep): forgets all history.
 * @param w  the detector state, initialised by mw_watch_init (caller memory) */
void mw_watch_restart(mw_watch *w);
/** The quantizer's force bound for a new virtual mass, without a norm: F_noise
 * [N] given by the caller (delta ||C||_1 computed off the loop), then restart.
 * @param w        the detector state, initialised by mw_watch_init (caller memory)
 * @param F_noise  delta ||C||_1 [N], >= 0 and finite (else F_max) */
void mw_watch_set_noise(mw_watch *w, double F_noise);
/** One sample. O(1), no allocation.
 * @param w          the detector state, initialised by mw_watch_init (caller memory)
 * @param xq_m       quantized position x_q [m]
 * @param F_N        the law's force F [N] of this sample (the actuator applies -F)
 * @param saturated  1: F was clipped at +-F_max in this sample; 0: not
 * @return MW_WHY_NONE, or the rule that tripped (MW_WHY_RUMBLE, _ENERGY,
 *         _DIVERGENCE, _SATURATION); it keeps returning it until mw_watch_restart */
mw_unstable_why mw_watch_step(mw_watch *w, double xq_m, double F_N, int saturated);
/** One sample with the renderer's stored energy from its law, for a renderer
 * that stores energy away from x_q's extremes (the indirect coupling: spring
 * and proxy). The energy rule subtracts its change over each half-cycle from
 * the work the law did, in place of the configuration's wall spring
 * 1/2 K (x_q - x_0)^2 that mw_watch_step uses. O(1), no allocation.
 * @param w          the detector state, initialised by mw_watch_init (caller memory)
 * @param xq_m       quantized position x_q [m]
 * @param F_N        the law's force F [N] of this sample (the actuator applies -F)
 * @param saturated  1: F was clipped at +-F_max in this sample; 0: not
 * @param stored_J   the renderer's stored energy after this sample [J]
 *                   (mw_law_stored_energy); a non-finite value counts as 0 J
 * @return as mw_watch_step */
mw_unstable_why mw_watch_step_stored(mw_watch *w, double xq_m, double F_N, int saturated,
                                     double stored_J);
/** Whether the rumble rule can fire for this configuration (F_noise < F_max).
 * @param w  the detector state (caller memory, read only)
 * @return 1 or 0 */
int  mw_watch_rumble_on(const mw_watch *w);

#ifdef __cplusplus
}
#endif
#endif
