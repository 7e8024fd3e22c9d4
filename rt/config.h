/* SPDX-License-Identifier: BSD-3-Clause */
/* config.h: the effective configuration of mwidth-rtd, its INI keys and the
 * command-line overrides. Every key lives once in the table of config.c with
 * its type, unit, range, default and one line of documentation; `mwidth-rtd
 * --print-keys` lists them, `mwidth-rtd --print-config` prints the effective
 * configuration (rt/mwidth-rtd.ini.example is that output for the defaults,
 * `make rt-config-example` regenerates it).
 *
 * Syntax: INI read by libinih ([section], key = value, ';' comments, leading
 * blanks ignored, no multi-line values, lines of at most MW_CFG_LINE_MAX
 * characters: libinih's 197 and, for key lines, up to 1023 through the
 * reader of config.c, for a law.sos of four rows of 17-digit numbers), at
 * most 1 MiB, from a regular file only; a key given twice in one file is an
 * error. Numbers are decimal ("01000" is an error, not octal 512); the USB
 * ids and endpoint addresses also take hexadecimal 0x... . Strings take no
 * quotes, ';' or control characters (surrounding double quotes in the file are
 * removed). Law and device values are range-checked by libmwidth itself
 * (mw_law_init, mw_device_check) in mw_rt_config_finish(), so the daemon
 * accepts exactly what the library accepts, and preset names are checked
 * against the library's presets when they are set.
 * SI units unless the name carries one (period_us, timeout_ms).
 * Depends on libc, libinih and libmwidth only: also built into the fuzz targets. */
#ifndef MW_RT_CONFIG_H
#define MW_RT_CONFIG_H

#include <stddef.h>
#include <stdio.h>
#include "mwidth.h"

#define MW_CFG_STR 128
#define MW_CFG_ENVS_MAX 8
/* the longest line of a configuration file [characters] */
#define MW_CFG_LINE_MAX 1023
/* law.sos as written, at most 767 characters: 24 numbers of up to 23
 * characters (scipy's repr, "-1.2345678901234567e-05") with their separators
 * take 598, and "sos = " and the value fit one line */
#define MW_CFG_SOS_TEXT 768

/* daemon.backend: the value is the index of the name in mw_rt_backend_name(),
 * the one place that maps backend names to kinds. */
enum mw_backend_kind { MW_BACKEND_SIM = 0, MW_BACKEND_USB = 1, MW_BACKEND_SERIAL = 2 };
enum mw_overrun_policy { MW_OVERRUN_FAULT = 0, MW_OVERRUN_COUNT = 1 };
enum mw_serial_mode { MW_SERIAL_MODE_IO = 0, MW_SERIAL_MODE_LAW };
enum mw_experiment { MW_EXP_NONE = 0, MW_EXP_IMPULSE, MW_EXP_CHIRP, MW_EXP_SWEEP, MW_EXP_SHAKE, MW_EXP_HOLD };

typedef struct mw_rt_config {
    /* [daemon] */
    int    backend;            /* MW_BACKEND_* */
    int    period_us;          /* loop period T [us] */
    int    priority;           /* SCHED_FIFO priority 1..99 */
    int    cpu;                /* CPU to pin the loop to, -1: no affinity */
    double duration_s;         /* stop after this long [s]; 0: until SIGINT/SIGTERM */
    int    require_rt;         /* refuse to run without PREEMPT_RT and RT privileges */
    char   log[MW_CFG_STR];    /* CSV log path, "" = no log */
    int    ring_records;       /* log ring capacity [records], power of two */
    int    histogram_us;       /* latency histogram bins of 1 us */
    int    overrun_us;         /* a wake-up later than this is an overrun [us] */
    int    overrun_fault_us;   /* one overrun later than this is a fault [us] */
    int    overrun_max_consecutive; /* this many overruns in a row is a fault */
    int    dma_latency;        /* hold /dev/cpu_dma_latency at 0 */
    int    shutdown_timeout_ms;/* longest wait for the log writer at shutdown [ms] */
    /* [law] */
    double M;                  /* virtual mass [kg] */
    int    filter;             /* low-pass family, an mw_filter_kind (MW_FILTER_*) */
    int    n;                  /* low-pass order (cascade: sections; unused for sos) */
    double f0;                 /* low-pass cut-off [Hz] (unused for sos) */
    char   sos[MW_CFG_SOS_TEXT]; /* filter = sos: 6 k numbers, rows b0 b1 b2 a0 a1 a2; "" = none */
    double F_max;              /* law saturation [N] */
    int    renderer;           /* an mw_renderer_kind: direct (K + B + M H D) or indirect */
    double K, B;               /* direct: wall stiffness [N/m] and damping [N*s/m] */
    double Mp, Kc, Bc;         /* indirect: proxy mass [kg], coupling [N/m], [N*s/m] */
    /* [device] */
    char   device[MW_CFG_STR]; /* preset name, or "custom" */
    double m, b, c, delta;     /* overrides [kg, N*s/m, N, m/count]; NaN = preset */
    double workspace_m;        /* |x - x_start| above this is a fault [m]; NaN = preset */
    /* [preflight] */
    char   envs[MW_CFG_STR];   /* comma-separated environment presets */
    double margin;             /* M must lie within (1 - margin) of each stability bound */
    int    delay;              /* loop delay [samples] for the stability analysis */
    int    force_unsafe;       /* start even when the gate refuses */
    /* [safety] */
    double force_limit;        /* |F_act| above this is a fault [N] */
    double v_max;              /* encoder jump limit v_max*T [m/s] */
    int    stale_frames;       /* sequence not advancing this many cycles is a fault */
    int    valid_frames;       /* valid frames before the amplifier is enabled */
    /* frame checks (rt/safety.h) */
    int    max_lost_frames;    /* more frames than this missing in one sequence gap is a fault */
    int    frame_dt_tol_us;    /* device-time spacing tolerance around k*T [us] */
    /* instability detector (lib/include/mwidth/monitor.h, mw_watch); the
     * thresholds follow from the law and the device (mw_watch_config_for) */
    int    monitor;            /* 1: on; 0: off (a warning on every start) */
    double mon_f_human;        /* a rumble half-cycle is shorter than 1/(2 f) [Hz] */
    double mon_rumble_factor;  /* a rumble swing is this times delta ||C||_1 */
    int    mon_rumble_cycles;  /* rumble half-cycles in a row */
    int    mon_energy_cycles;  /* energy half-cycles in a row */
    double mon_hyst_counts;    /* x_q reversal hysteresis [counts] */
    double mon_div_window_s;   /* divergence window [s] */
    int    mon_div_windows;    /* divergence windows in a row */
    double mon_div_growth;     /* divergence growth per window */
    double mon_sigma_min;      /* slowest growth rate the energy rule counts [1/s] */
    /* [usb] */
    int    vid, pid, interface, ep_in, ep_out;
    int    timeout_ms;         /* per-transfer timeout [ms] */
    /* [serial] */
    char   serial_path[MW_CFG_STR]; /* tty device node, e.g. /dev/ttyACM0 */
    int    serial_baud;        /* line rate [bit/s] (a UART; ignored by CDC-ACM) */
    int    serial_ident_timeout_ms; /* longest wait for the device's IDENT at open [ms] */
    int    serial_wait_us;     /* longest wait for a new IN frame in a cycle [us]; 0: T/2 */
    int    serial_mode;        /* MW_SERIAL_MODE_IO or MW_SERIAL_MODE_LAW */
    int    serial_law_period_us; /* law mode: the device's law period, the gate's T [us]; 0: its IDENT's */
    int    serial_decim;       /* law mode: law periods per TELEMETRY record */
    double serial_x_min, serial_x_max; /* law mode: the device's workspace about the start [m]; 0, 0: its own */
    /* [gpio] */
    char   gpio_chip[MW_CFG_STR]; /* "/dev/gpiochip0"; "" = no GPIO lines */
    int    amp_line, amp_active_low;
    int    estop_line, estop_active_low;
    int    strobe_line;        /* -1 = none */
    /* [sim] */
    char   sim_env[MW_CFG_STR];/* environment preset coupled to the simulated device */
    double sim_x0;             /* initial position [m] */
    /* [experiment] */
    int    experiment;         /* MW_EXP_* */
    double exp_amplitude;      /* exogenous force amplitude [N]; NaN = by the workspace rule */
    double exp_start_s;        /* impulse time / chirp start [s] */
    double exp_width_s;        /* impulse width [s] */
    double chirp_f1, chirp_f2; /* chirp start (NaN = by the workspace rule) and end frequency [Hz] */
    double chirp_duration_s;   /* [s] */
    double shake_f_hz;         /* shake frequency [Hz] */
    double shake_duration_s;   /* [s] */
    double hold_duration_s;    /* [s]; NaN = by the workspace rule */
    double sweep_M_start, sweep_M_stop, sweep_M_step; /* [kg] */
    double sweep_dwell_s;      /* time at each M, impulse at its start [s] */
    double sweep_window_s;     /* detector window of the sweep [s] */
    double sweep_growth;       /* unstable: a window's envelope above this times the first's */
    /* environments parsed from envs */
    int    n_envs;
    char   env_names[MW_CFG_ENVS_MAX][32];
} mw_rt_config;

/* The i-th backend name ("sim", "usb", "serial"), NULL past the last. */
const char *mw_rt_backend_name(int i);

/* Every key at the default of its table row. */
void mw_rt_config_default(mw_rt_config *cfg);
/* Sets one key ("section", "key") from text. 0, or -1 with a one-line reason
 * in msg ("daemon.period_us must be a decimal integer in [50, 100000] us
 * without leading zeros, got \"01000\""). */
int  mw_rt_config_set(mw_rt_config *cfg, const char *section, const char *key,
                      const char *value, char *msg, size_t msglen);
/* "section.key=value" (a CLI --set argument). */
int  mw_rt_config_set_arg(mw_rt_config *cfg, const char *arg, char *msg, size_t msglen);
/* INI text; 0, or -1 with "line N: reason" in msg (a duplicate key names
 * both lines). */
int  mw_rt_config_parse(mw_rt_config *cfg, const char *text, size_t len,
                        char *msg, size_t msglen);
/* Reads and parses an INI file: a regular file of at most 1 MiB (opened
 * without blocking, so a FIFO or a device is refused, not waited on). */
int  mw_rt_config_load(mw_rt_config *cfg, const char *path, char *msg, size_t msglen);
/* The checks that need every key, after all overrides: the law through
 * mw_law_init and the device through mw_device_check (the error names the
 * key), safety.force_limit <= law.F_max, experiment.amplitude <=
 * safety.force_limit, chirp and shake frequencies below Nyquist
 * 1/(2T), ring a power of two, overrun limits ordered, the preflight.envs
 * list (fills n_envs, env_names). 0, or -1 with a one-line reason. */
int  mw_rt_config_finish(mw_rt_config *cfg, char *msg, size_t msglen);
/* The configuration as INI text, key = value only (parses back to the same
 * configuration). */
void mw_rt_config_print(const mw_rt_config *cfg, FILE *out);
/* The same with a header and each key's documentation, range and default as
 * comments (--print-config; parses back to the same configuration). */
void mw_rt_config_print_doc(const mw_rt_config *cfg, FILE *out);
/* Every key with type, range and documentation, one per line. */
void mw_rt_config_print_keys(FILE *out);
/* One line for --help about section.key: documentation, range, default.
 * 0, or -1 for an unknown key. */
int  mw_rt_config_describe(const char *section, const char *key, char *buf, size_t len);

/* Device from [device]: preset, then the m/b/c/delta overrides, checked by
 * mw_device_check (the message names the key). MW_OK or MW_EINVAL. */
int  mw_rt_device(const mw_rt_config *cfg, mw_device *dev, char *msg, size_t msglen);
/* device.workspace_m, or the preset's (libmwidth's mw_device_preset_workspace);
 * device.preset = custom needs it. MW_OK or MW_EINVAL. */
int  mw_rt_workspace(const mw_rt_config *cfg, double *workspace_m, char *msg, size_t msglen);
/* Law configuration from [law] and the [daemon] period: the one place the
 * configured low-pass is built. cascade: n and f0 in the law's own fields,
 * lc->filter all zero (the paper's H(z)^n, eq. 3); butter, bessel:
 * mw_filter_init(kind, n, f0, T); sos: mw_filter_init_sos of law.sos; then
 * lc->n = lc->f0 = lc->w0 = 0 (mw_filter_resolve). MW_OK, or MW_EINVAL with
 * a one-line reason naming the key (law.filter, law.n, law.f0, law.sos). */
int  mw_rt_law_config(const mw_rt_config *cfg, mw_law_config *lc, char *msg, size_t msglen);
/* The loop the analyses see (the preflight gate): T, the law's filter of
 * mw_rt_law_config (cascade: n and w0 of mw_filter_resolve) and
 * preflight.delay. MW_OK, or MW_EINVAL with msg naming the key. */
int  mw_rt_loop(const mw_rt_config *cfg, mw_loop *loop, char *msg, size_t msglen);
/* v as the configuration prints it: the shortest of %.15g, %.16g, %.17g that
 * reads back to the same double (0.1, 50, 3.123897691708262e-05), into buf. */
const char *mw_rt_number_text(double v, char *buf, size_t len);
/* The configured low-pass in words, "butter, order 2, f0 = 25 Hz" (sos: "sos,
 * order 4, 2 sections"), into buf. */
const char *mw_rt_filter_text(const mw_rt_config *cfg, char *buf, size_t len);

#endif
