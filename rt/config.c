/* SPDX-License-Identifier: BSD-3-Clause */
/* config.c: the key table of mwidth-rtd (section, key, type, range, unit,
 * default, documentation), the INI reader on libinih, the setters built on the
 * table, the finish-time checks through libmwidth and the printers (config.h).
 * Defaults: the sim backend at T = 1 ms, M = 0 kg on the Phantom joint of
 * Table IV with n = 2, f0 = 30 Hz (Fig. 17), force limit = F_max = 10 N.
 *
 * Adding a key: one field in mw_rt_config (config.h) and one row below; the
 * setters, the defaults, --print-keys, --print-config, the example file and
 * the fuzz target follow from the row. */
#include "config.h"

#include <ini.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MW_CFG_FILE_MAX (1L << 20)   /* a configuration is at most 1 MiB */

enum {
    T_DOUBLE,   /* decimal number */
    T_INT,      /* decimal integer */
    T_HEX,      /* integer, decimal or 0x... hexadecimal */
    T_BOOL,     /* true/false, yes/no, on/off, 1/0 */
    T_STR,      /* text */
    T_ENUM,     /* one of names(i); stored as the index */
    T_NAME,     /* text that is one of names(i) (or `extra`) */
    T_NAMES,    /* comma-separated list of names(i) */
    T_NUMS      /* law.sos: 6 k decimal numbers (sos_numbers), stored as written */
};

/* where a number's range comes from */
enum {
    LIB_NONE,    /* the row's [lo, hi] */
    LIB_LAW,     /* mw_law_init: the law configuration's field lib_field */
    LIB_LAW_AS,  /* mw_law_config_check, the value put in the law's field lib_field */
    LIB_DEVICE,  /* mw_device_check: the device's field lib_field; empty = the preset's */
    LIB_AUTO     /* the row's [lo, hi], or empty (NaN): a preset's or the workspace rule's value */
};

typedef const char *(*name_fn)(int i);

typedef struct key_def {
    const char *section, *key;
    int type;
    size_t off, size;        /* field of mw_rt_config */
    double lo, hi;           /* closed range of a LIB_NONE number */
    const char *unit;
    name_fn names;           /* T_ENUM, T_NAME, T_NAMES */
    const char *extra;       /* T_NAME: one more accepted name, or NULL */
    int lib;                 /* LIB_* */
    const char *lib_field;
    const char *def;         /* default, in the key's own syntax */
    const char *doc;
} key_def;

#define FIELD(f) offsetof(mw_rt_config, f), sizeof(((mw_rt_config *)0)->f)
#define ROW(s, k, t, f, lo, hi, u, nm, ex, lib, lf, def, doc) \
    {s, k, t, FIELD(f), lo, hi, u, nm, ex, lib, lf, def, doc}
#define INT_KEY(s, k, f, lo, hi, u, def, doc)  ROW(s, k, T_INT, f, lo, hi, u, NULL, NULL, LIB_NONE, NULL, def, doc)
#define HEX_KEY(s, k, f, lo, hi, def, doc)     ROW(s, k, T_HEX, f, lo, hi, "", NULL, NULL, LIB_NONE, NULL, def, doc)
#define NUM_KEY(s, k, f, lo, hi, u, def, doc)  ROW(s, k, T_DOUBLE, f, lo, hi, u, NULL, NULL, LIB_NONE, NULL, def, doc)
#define BOOL_KEY(s, k, f, def, doc)            ROW(s, k, T_BOOL, f, 0, 1, "", NULL, NULL, LIB_NONE, NULL, def, doc)
#define STR_KEY(s, k, f, def, doc)             ROW(s, k, T_STR, f, 0, 0, "", NULL, NULL, LIB_NONE, NULL, def, doc)
#define ENUM_KEY(s, k, f, nm, def, doc)        ROW(s, k, T_ENUM, f, 0, 0, "", nm, NULL, LIB_NONE, NULL, def, doc)
#define NAME_KEY(s, k, f, nm, ex, def, doc)    ROW(s, k, T_NAME, f, 0, 0, "", nm, ex, LIB_NONE, NULL, def, doc)
#define NAMES_KEY(s, k, f, nm, def, doc)       ROW(s, k, T_NAMES, f, 0, 0, "", nm, NULL, LIB_NONE, NULL, def, doc)
#define NUMS_KEY(s, k, f, def, doc)            ROW(s, k, T_NUMS, f, 0, 0, "", NULL, NULL, LIB_NONE, NULL, def, doc)
#define AUTO_KEY(s, k, f, lo, hi, u, doc)      ROW(s, k, T_DOUBLE, f, lo, hi, u, NULL, NULL, LIB_AUTO, NULL, "", doc)
/* a number whose range is the library's (lib: LIB_LAW, LIB_LAW_AS, LIB_DEVICE) */
#define LIB_KEY(s, k, t, f, u, lib, lf, def, doc) ROW(s, k, t, f, 0, 0, u, NULL, NULL, lib, lf, def, doc)

static const char *exp_mode_name(int i)
{
    static const char *const n[] = {"none", "impulse", "chirp", "sweep", "shake", "hold"};
    return i >= 0 && i < (int)(sizeof n / sizeof n[0]) ? n[i] : NULL;
}

/* law.renderer, index = mw_renderer_kind */
static const char *renderer_name(int i)
{
    static const char *const n[] = {"direct", "indirect"};
    return i >= 0 && i < (int)(sizeof n / sizeof n[0]) ? n[i] : NULL;
}

/* the names of the backend registry (rt/backend.c), index = kind: the parser
 * stays free of the backends' libraries (it is fuzzed alone); test_rt_units
 * checks the two agree row for row */
const char *mw_rt_backend_name(int i)
{
    static const char *const n[] = {"sim", "usb", "serial"};
    return i >= 0 && i < (int)(sizeof n / sizeof n[0]) ? n[i] : NULL;
}

/* serial.mode, index = enum mw_serial_mode */
static const char *serial_mode_name(int i)
{
    static const char *const n[] = {"io", "law"};
    return i >= 0 && i < (int)(sizeof n / sizeof n[0]) ? n[i] : NULL;
}

/* the defaults shared with the analysis live in lib/include/mwidth/gate.h */
#define MW_STR_(x) #x
#define MW_XSTR(x) MW_STR_(x)

static const key_def keys[] = {
    ENUM_KEY("daemon", "backend", backend, mw_rt_backend_name, "sim",
             "device backend, a name of the registry (rt/backend.c; --help describes each)"),
    INT_KEY("daemon", "period_us", period_us, 50, 100000, "us", MW_XSTR(MW_DEFAULT_PERIOD_US), "loop period T"),
    INT_KEY("daemon", "priority", priority, 1, 99, "", "80", "SCHED_FIFO priority of the loop thread"),
    INT_KEY("daemon", "cpu", cpu, -1, 1023, "", "-1", "CPU the loop thread is pinned to; -1 = no affinity"),
    NUM_KEY("daemon", "duration_s", duration_s, 0, 1e7, "s", "0", "run time; 0 = until SIGINT/SIGTERM"),
    BOOL_KEY("daemon", "require_rt", require_rt, "false",
             "refuse to start without a PREEMPT_RT kernel, SCHED_FIFO and mlockall"),
    STR_KEY("daemon", "log", log, "",
            "CSV log: a regular file, or - for stdout (cycle,t,x,F_e,F_N,M_kg,seq,counts,t_wake_s,latency_us,flags; "
            "t = k T, F_e = force applied to the device); empty = no log"),
    INT_KEY("daemon", "ring_records", ring_records, 64, 16777216, "", "65536",
            "log ring buffer capacity in records (power of two)"),
    INT_KEY("daemon", "histogram_us", histogram_us, 10, 100000, "us", "1000",
            "latency histogram range, 1 us bins; later wake-ups count as overflow"),
    INT_KEY("daemon", "overrun_us", overrun_us, 1, 1000000, "us", "500",
            "a wake-up later than this counts as an overrun"),
    INT_KEY("daemon", "overrun_fault_us", overrun_fault_us, 1, 10000000, "us", "5000",
            "a single overrun later than this is a fault (at least overrun_us)"),
    INT_KEY("daemon", "overrun_max_consecutive", overrun_max_consecutive, 1, 1000000, "", "3",
            "this many overruns in a row is a fault (one late cycle is only counted)"),
    BOOL_KEY("daemon", "dma_latency", dma_latency, "true", "hold /dev/cpu_dma_latency at 0 while running"),
    INT_KEY("daemon", "shutdown_timeout_ms", shutdown_timeout_ms, 10, 60000, "ms", "2000",
            "longest wait for the log writer at shutdown; records it did not write are counted as lost"),
    LIB_KEY("law", "M", T_DOUBLE, M, "kg", LIB_LAW, "M", "0", "virtual mass M of eq. 4 (M < 0 compensates mass)"),
    ENUM_KEY("law", "filter", filter, mw_filter_kind_name, "cascade",
             "low-pass family (libmwidth's mw_filter): cascade = the paper's n first-order sections H(z)^n "
             "(eq. 3); butter, bessel = the Butterworth / phase-normalised Bessel low-pass of order n at f0 "
             "that scipy.signal.butter / bessel(n, f0, fs=1/T) design; sos = the sections of law.sos"),
    LIB_KEY("law", "n", T_INT, n, "", LIB_LAW, "n", MW_XSTR(MW_DEFAULT_N),
            "low-pass order: n of H(z)^n (eq. 3) for cascade, 1..8 for butter and bessel; unused for sos"),
    LIB_KEY("law", "f0", T_DOUBLE, f0, "Hz", LIB_LAW, "f0", MW_XSTR(MW_DEFAULT_F0_HZ),
            "low-pass cut-off f0 (w0 = 2 pi f0), below Nyquist 1/(2T); unused for sos"),
    NUMS_KEY("law", "sos", sos, "",
             "with law.filter = sos only: second-order sections as scipy's output='sos' gives them, 1 to 4 "
             "rows of 6 numbers b0 b1 b2 a0 a1 a2 (each row is divided by its a0), row after row on this one "
             "line, the numbers separated by commas and/or blanks; the product must be stable and a low-pass of "
             "DC gain 1 within 1e-9, or within what rounding explains for numbers given to fewer digits (then "
             "normalised to 1 on row 1's b0 b1 b2: libmwidth's mw_filter_init_sos); at most 767 characters "
             "(a line may have 1023), enough for 4 rows of scipy's 17-digit numbers. "
             "scipy.signal.butter(2, 25, fs=1000, output='sos') is "
             "sos = 0.005542717210280682, 0.011085434420561363, 0.005542717210280682, 1, "
             "-1.7786317778245846, 0.8008026466657073 (later rows of scipy's sections are often 1, 2, 1, 1, "
             "a1, a2)"),
    LIB_KEY("law", "F_max", T_DOUBLE, F_max, "N", LIB_LAW, "F_max", MW_XSTR(MW_DEFAULT_F_MAX_N), "saturation of the law output"),
    ENUM_KEY("law", "renderer", renderer, renderer_name, "direct",
             "direct: F = K (x - x0) + B (x - x[k-1])/T + M H D x (a wall plus the mass); indirect: a virtual "
             "coupling Kc, Bc to a proxy mass Mp (M and the filter do not enter)"),
    LIB_KEY("law", "K", T_DOUBLE, K, "N/m", LIB_LAW, "K", "0", "direct: wall stiffness, on x from the start position"),
    LIB_KEY("law", "B", T_DOUBLE, B, "N*s/m", LIB_LAW, "B", "0", "direct: wall damping, on the backward difference"),
    LIB_KEY("law", "Mp", T_DOUBLE, Mp, "kg", LIB_LAW, "Mp", "1", "indirect: proxy mass"),
    LIB_KEY("law", "Kc", T_DOUBLE, Kc, "N/m", LIB_LAW, "Kc", "1000", "indirect: coupling stiffness"),
    LIB_KEY("law", "Bc", T_DOUBLE, Bc, "N*s/m", LIB_LAW, "Bc", "0", "indirect: coupling damping"),
    NAME_KEY("device", "preset", device, mw_device_preset_name, "custom", MW_DEFAULT_DEVICE,
             "device preset of libmwidth (Tables III and IV), or custom (then m, b, c and delta are required)"),
    LIB_KEY("device", "m", T_DOUBLE, m, "kg", LIB_DEVICE, "m", "", "moving mass m; empty = the preset's"),
    LIB_KEY("device", "b", T_DOUBLE, b, "N*s/m", LIB_DEVICE, "b", "", "viscous damping b; empty = the preset's"),
    LIB_KEY("device", "c", T_DOUBLE, c, "N", LIB_DEVICE, "c", "", "Coulomb friction c; empty = the preset's"),
    LIB_KEY("device", "delta", T_DOUBLE, delta, "m", LIB_DEVICE, "delta", "",
            "encoder resolution delta [m/count]; empty = the preset's"),
    AUTO_KEY("device", "workspace_m", workspace_m, 1e-4, 100, "m",
             "workspace half-width: |x - x_start| above it is a fault (zero force, amplifier off; x_start = "
             "the position at the first valid frame); empty = the preset's (libmwidth's "
             "mw_device_preset_workspace: 0.19 m); required with preset = custom"),
    NAMES_KEY("preflight", "envs", envs, mw_env_preset_name, MW_DEFAULT_ENVS,
              "comma-separated environment presets of libmwidth the gate must be stable for"),
    NUM_KEY("preflight", "margin", margin, 0, 0.99, "", MW_XSTR(MW_DEFAULT_MARGIN),
            "M must lie within (1 - margin) of each stability bound"),
    INT_KEY("preflight", "delay", delay, 0, 16, "samples", MW_XSTR(MW_DEFAULT_DELAY),
            "loop delay k of eq. 22 used by the gate: the lock-step sim backend has 0; "
            "1 (default) covers a USB device applying each command within the next period"),
    BOOL_KEY("preflight", "force_unsafe", force_unsafe, "false",
             "start even when the gate refuses (prints a loud warning)"),
    NUM_KEY("safety", "force_limit", force_limit, 1e-6, 1e4, "N", MW_XSTR(MW_DEFAULT_F_MAX_N),
            "|F_act| above this is a fault; at most law.F_max (the law saturates there)"),
    NUM_KEY("safety", "v_max", v_max, 1e-6, 1e3, "m/s", "2",
            "encoder jump limit: a step larger than v_max*T is a fault"),
    INT_KEY("safety", "stale_frames", stale_frames, 1, 100000, "", "3",
            "sequence number not advancing for this many cycles is a fault"),
    BOOL_KEY("safety", "monitor", monitor, "on",
             "the instability detector (libmwidth's mw_watch: rumble, energy, divergence); off is warned about "
             "on every start and named in the JSON report"),
    NUM_KEY("safety", "monitor_f_human_hz", mon_f_human, 0.5, 1000, "Hz", "15",
            "fastest motion a person makes: a force oscillation with shorter half-cycles than 1/(2 f) can be a "
            "rumble (taken as 1/(8T) if above)"),
    NUM_KEY("safety", "monitor_rumble_factor", mon_rumble_factor, 1, 100, "", "3",
            "a rumble's force swing is at least this times delta ||C||_1, the force the quantizer alone makes"),
    INT_KEY("safety", "monitor_rumble_cycles", mon_rumble_cycles, 2, 100, "", "4",
            "rumble half-cycles in a row, none of whose cycles shrinks, that are a fault"),
    INT_KEY("safety", "monitor_energy_cycles", mon_energy_cycles, 1, 100, "", "2",
            "half-cycles of x_q in a row whose renderer energy exceeds the device's dissipation and the "
            "quantization bound, with a growing swing, that are a fault"),
    NUM_KEY("safety", "monitor_growth_rate", mon_sigma_min, 0, 1000, "1/s", "2",
            "an energy half-cycle's swing grows at this rate or faster (1 + rate t over its duration t): "
            "an excitation that widens a stable motion slowly does not count"),
    NUM_KEY("safety", "monitor_hyst_counts", mon_hyst_counts, 1, 100, "counts", "2",
            "a reversal of x_q, for the energy half-cycles"),
    NUM_KEY("safety", "monitor_divergence_window_s", mon_div_window_s, 1e-4, 1, "s", "0.01",
            "divergence window (taken as 2 T if below)"),
    INT_KEY("safety", "monitor_divergence_windows", mon_div_windows, 2, 100, "", "4",
            "windows in a row whose displacement keeps its sign and grows while the renderer drives it"),
    NUM_KEY("safety", "monitor_divergence_growth", mon_div_growth, 1.001, 10, "", "1.1",
            "the displacement's growth per divergence window"),
    INT_KEY("safety", "valid_frames", valid_frames, 1, 100000, "", "3",
            "valid frames required before the amplifier is enabled"),
    INT_KEY("safety", "max_lost_frames", max_lost_frames, 0, 32766, "frames", "2",
            "more frames than this missing in one sequence gap is a fault (every lost frame is counted)"),
    INT_KEY("safety", "frame_dt_tol_us", frame_dt_tol_us, 0, 49999, "us", "100",
            "device-time spacing of two frames may differ from k*T by this much; must be below T/2"),
    HEX_KEY("usb", "vid", vid, 0, 0xFFFF, "0x1209", "USB vendor id"),
    HEX_KEY("usb", "pid", pid, 0, 0xFFFF, "0x4d57", "USB product id"),
    INT_KEY("usb", "interface", interface, 0, 255, "", "0", "interface number"),
    HEX_KEY("usb", "ep_in", ep_in, 0x81, 0x8F, "0x81", "interrupt IN endpoint address"),
    HEX_KEY("usb", "ep_out", ep_out, 0x01, 0x0F, "0x01", "interrupt OUT endpoint address"),
    INT_KEY("usb", "timeout_ms", timeout_ms, 1, 10000, "ms", "5", "per-transfer timeout; a timeout is a fault"),
    STR_KEY("serial", "path", serial_path, "/dev/ttyACM0",
            "tty of a device speaking the byte-stream link of rt/link.h (USB CDC-ACM or a UART)"),
    INT_KEY("serial", "baud", serial_baud, 1200, 4000000, "bit/s", "921600",
            "line rate, one termios supports (a UART; USB CDC-ACM ignores it)"),
    INT_KEY("serial", "ident_timeout_ms", serial_ident_timeout_ms, 1, 60000, "ms", "1000",
            "longest wait at open for the device's IDENT (refused without one), and then for its first IN frame"),
    INT_KEY("serial", "wait_us", serial_wait_us, 0, 10000000, "us", "0",
            "longest wait for a new IN frame (law mode: TELEMETRY record) in a cycle, then the last one counts again (a repeat: the force is "
            "held, safety.stale_frames in a row is a fault); 0 = T/2"),
    ENUM_KEY("serial", "mode", serial_mode, serial_mode_name, "io",
             "io: the law runs here, one IN/OUT frame per device period; law: the device runs the law at "
             "serial.law_period_us (the gate's T, checked against its IDENT) and the daemon supervises its "
             "TELEMETRY every daemon.period_us"),
    INT_KEY("serial", "law_period_us", serial_law_period_us, 0, 100000, "us", "0",
            "law mode: the law period T at which the gate analyses the law; 0 = the device's, read from its "
            "IDENT before the gate (the dry run opens the device too); a device whose IDENT says another is "
            "refused"),
    INT_KEY("serial", "decim", serial_decim, 1, 255, "periods", "10",
            "law mode: law periods per TELEMETRY record; a record every decim * law_period_us <= 1000 us"),
    NUM_KEY("serial", "x_min", serial_x_min, -10.0, 10.0, "m", "0",
            "law mode: workspace lower bound about the start position, enforced by the device and by the "
            "daemon on the records' count extremes; x_min = x_max = 0: the device's own (+-0.1 m)"),
    NUM_KEY("serial", "x_max", serial_x_max, -10.0, 10.0, "m", "0", "law mode: workspace upper bound (see x_min)"),
    STR_KEY("gpio", "chip", gpio_chip, "", "GPIO character device (e.g. /dev/gpiochip0); empty = no GPIO lines"),
    INT_KEY("gpio", "amp_line", amp_line, -1, 1023, "", "-1", "amplifier enable output line offset; -1 = none"),
    BOOL_KEY("gpio", "amp_active_low", amp_active_low, "false", "amplifier enable is active low"),
    INT_KEY("gpio", "estop_line", estop_line, -1, 1023, "", "-1",
            "emergency stop input line offset (edge events); -1 = none"),
    BOOL_KEY("gpio", "estop_active_low", estop_active_low, "true",
             "e-stop is asserted when the line is low (normally-closed switch to ground)"),
    INT_KEY("gpio", "strobe_line", strobe_line, -1, 1023, "", "-1",
            "loop strobe output toggled every cycle (scope timing); -1 = none"),
    NAME_KEY("sim", "env", sim_env, mw_env_preset_name, NULL, "none",
             "environment preset of libmwidth coupled to the simulated device"),
    NUM_KEY("sim", "x0", sim_x0, -1, 1, "m", "0", "initial position of the simulated device"),
    ENUM_KEY("experiment", "mode", experiment, exp_mode_name, "none",
             "Sec. VII experiment on the loop: none, impulse, chirp (A cos, f1 -> f2), sweep (M-sweep), shake "
             "(A cos at shake_f_hz) or hold (a constant push A). Each is sized so that its predicted excursion stays within half of "
             "device.workspace_m, for the device (m, b, c) coupled to sim.env (sim backend; free on others) with "
             "law.K, law.B and law.M < 0: impulse: the coast of p = A width_s against b and c; chirp, shake: "
             "twice the steady amplitude at the worst frequency (friction as describing function) plus the coast "
             "from the last velocity; hold: the push over hold_duration_s plus its coast; sweep: one impulse "
             "per step (rt/experiment.h)"),
    AUTO_KEY("experiment", "amplitude", exp_amplitude, 0, 1e3, "N",
             "exogenous force amplitude (impulse height, chirp, shake and hold amplitude), at most "
             "safety.force_limit; empty = 1 N, or less where the workspace rule needs it; an explicit value "
             "the rule finds too large is refused naming the largest allowed (--force-unsafe: a warning)"),
    NUM_KEY("experiment", "start_s", exp_start_s, 0, 1e6, "s", "0.5",
            "time of the impulse / start of the chirp, shake or hold"),
    NUM_KEY("experiment", "width_s", exp_width_s, 0, 10, "s", "0.005", "impulse width"),
    AUTO_KEY("experiment", "chirp_f1", chirp_f1, 1e-3, 1e4, "Hz",
             "chirp start frequency, below Nyquist 1/(2T); empty = the lowest in [0.1 Hz, 0.8 chirp_f2] whose "
             "predicted excursion stays within half of device.workspace_m"),
    NUM_KEY("experiment", "chirp_f2", chirp_f2, 1e-3, 1e4, "Hz", "5", "chirp end frequency, below Nyquist 1/(2T)"),
    NUM_KEY("experiment", "chirp_duration_s", chirp_duration_s, 1e-3, 1e6, "s", "20",
            "chirp length (linear sweep f1 -> f2)"),
    NUM_KEY("experiment", "shake_f_hz", shake_f_hz, 1e-3, 1e4, "Hz", "5",
            "shake frequency, below Nyquist 1/(2T)"),
    NUM_KEY("experiment", "shake_duration_s", shake_duration_s, 1e-3, 1e6, "s", "2", "shake length"),
    AUTO_KEY("experiment", "hold_duration_s", hold_duration_s, 1e-3, 1e6, "s",
             "hold length; empty = the longest in [0.5, 2] s whose predicted excursion stays within half of "
             "device.workspace_m (A is reduced if even 0.5 s does not fit)"),
    LIB_KEY("experiment", "sweep_M_start", T_DOUBLE, sweep_M_start, "kg", LIB_LAW_AS, "M", "0",
            "M-sweep first virtual mass (a law.M)"),
    LIB_KEY("experiment", "sweep_M_stop", T_DOUBLE, sweep_M_stop, "kg", LIB_LAW_AS, "M", "0.5",
            "M-sweep last virtual mass (a law.M)"),
    NUM_KEY("experiment", "sweep_M_step", sweep_M_step, 1e-9, 1000, "kg", "0.01",
            "M-sweep increment (magnitude; the sign follows start -> stop)"),
    NUM_KEY("experiment", "sweep_dwell_s", sweep_dwell_s, 0.01, 1e4, "s", "1",
            "time at each M; an impulse is applied at the start of each step"),
    NUM_KEY("experiment", "sweep_window_s", sweep_window_s, 0.01, 100, "s", "0.25",
            "M-sweep detector window: each dwell is the impulse plus at least two windows"),
    NUM_KEY("experiment", "sweep_growth", sweep_growth, 0.01, 1e6, "", "1",
            "unstable when a window's x_q envelope exceeds this times the first window's after the impulse "
            "(the rule of mw_classify)"),
};
#define NKEYS (sizeof keys / sizeof keys[0])

/* ---- values as text ------------------------------------------------------ */

/* the first of %.15g, %.16g, %.17g that reads back to the same double:
 * 0.1, not 0.10000000000000001 (%.17g), and 50, not 5e+01 (%.1g) */
const char *mw_rt_number_text(double v, char *buf, size_t len)
{
    int p;
    for (p = 15; p <= 17; p++) {
        snprintf(buf, len, "%.*g", p, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    return buf;
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* [+-] digits, no leading zero ("0" itself is fine); *lz = 1 if that is why it failed */
static int decimal_int(const char *s, long *out, int *lz)
{
    const char *d = s + (*s == '-' || *s == '+');
    char *end;
    *lz = 0;
    if (!is_digit(*d))
        return -1;
    if (d[0] == '0' && is_digit(d[1])) {
        *lz = 1;
        return -1;
    }
    errno = 0;
    *out = strtol(s, &end, 10);
    return *end != '\0' || errno == ERANGE ? -1 : 0;
}

/* [+-] (digits [. digits*] | . digits) [(e|E) [+-] digits]; the integer part
 * has no leading zero; finite; no hex, inf or nan */
static int decimal_double(const char *s, double *out, int *lz)
{
    const char *p = s + (*s == '-' || *s == '+');
    int nd = 0;
    char *end;
    *lz = 0;
    if (p[0] == '0' && is_digit(p[1])) {
        *lz = 1;
        return -1;
    }
    while (is_digit(*p)) { p++; nd++; }
    if (*p == '.') {
        p++;
        while (is_digit(*p)) { p++; nd++; }
    }
    if (nd == 0)
        return -1;
    if (*p == 'e' || *p == 'E') {
        p++;
        p += (*p == '-' || *p == '+');
        if (!is_digit(*p))
            return -1;
        while (is_digit(*p))
            p++;
    }
    if (*p != '\0')
        return -1;
    errno = 0;
    *out = strtod(s, &end);
    /* overflow, or a non-zero value lost to underflow; a subnormal result is kept
     * (the library decides whether it is in range) */
    if (*end != '\0' || !isfinite(*out) || (errno == ERANGE && *out == 0.0 && strpbrk(s, "123456789")))
        return -1;
    return 0;
}

/* 0x followed by 1..8 hex digits */
static int hex_int(const char *s, long *out)
{
    const char *p = s + 2;
    char *end;
    size_t n = 0;
    if (s[0] != '0' || (s[1] != 'x' && s[1] != 'X'))
        return -1;
    while (is_digit(p[n]) || (p[n] >= 'a' && p[n] <= 'f') || (p[n] >= 'A' && p[n] <= 'F'))
        n++;
    if (n == 0 || n > 8 || p[n] != '\0')
        return -1;
    *out = strtol(s, &end, 16);
    return 0;
}

static int name_index(name_fn names, const char *v, size_t n)
{
    int i;
    const char *s;
    for (i = 0; (s = names(i)) != NULL; i++)
        if (strlen(s) == n && strncmp(s, v, n) == 0)
            return i;
    return -1;
}

/* "a, b or c" into buf */
static const char *name_list(name_fn names, const char *extra, char *buf, size_t len)
{
    size_t used = 0;
    int i, n = 0;
    const char *s;
    buf[0] = '\0';
    while (names(n))
        n++;
    for (i = 0; i < n + (extra != NULL); i++) {
        s = i < n ? names(i) : extra;
        if (used < len)
            used += (size_t)snprintf(buf + used, len - used, "%s%s", i == 0 ? "" : i == n + (extra != NULL) - 1 ? " or " : ", ", s);
    }
    return buf;
}

/* law.sos: 6 k numbers (k = 1..MW_FILTER_MAX_SECTIONS), each separated from
 * the next by blanks, a comma, or a comma with blanks, into out; the count (0
 * for ""), or -1 */
static int sos_numbers(const char *s, double *out)
{
    const char *p = s;
    char tok[64];
    int n = 0, lz;
    if (*p == '\0')
        return 0;
    for (;;) {
        size_t len = strcspn(p, " ,");
        if (len == 0 || len >= sizeof tok || n == 6 * MW_FILTER_MAX_SECTIONS)
            return -1;
        memcpy(tok, p, len);
        tok[len] = '\0';
        if (decimal_double(tok, &out[n], &lz))
            return -1;
        n++;
        p += len;
        if (*p == '\0')
            break;
        while (*p == ' ')
            p++;
        if (*p == ',')
            p++;
        while (*p == ' ')
            p++;
        if (*p == '\0')
            return -1;      /* a separator at the end */
    }
    return n % 6 ? -1 : n;
}

/* ---- the library's ranges --------------------------------------------------- */

static int law_put(mw_law_config *lc, const char *field, double v)
{
    if (!strcmp(field, "M")) lc->M = v;
    else if (!strcmp(field, "n")) lc->n = v >= INT_MIN && v <= INT_MAX ? (int)v : -1;
    else if (!strcmp(field, "f0")) lc->f0 = v;
    else if (!strcmp(field, "F_max")) lc->F_max = v;
    else if (!strcmp(field, "K")) { lc->K = v; lc->renderer = MW_RENDERER_DIRECT; }
    else if (!strcmp(field, "B")) { lc->B = v; lc->renderer = MW_RENDERER_DIRECT; }
    else if (!strcmp(field, "Mp")) { lc->Mp = v; lc->renderer = MW_RENDERER_INDIRECT; }
    else if (!strcmp(field, "Kc")) { lc->Kc = v; lc->renderer = MW_RENDERER_INDIRECT; }
    else if (!strcmp(field, "Bc")) { lc->Bc = v; lc->renderer = MW_RENDERER_INDIRECT; }
    else return -1;
    return 0;
}

static int dev_put(mw_device *d, const char *field, double v)
{
    if (!strcmp(field, "m")) d->m = v;
    else if (!strcmp(field, "b")) d->b = v;
    else if (!strcmp(field, "c")) d->c = v;
    else if (!strcmp(field, "delta")) d->delta = v;
    else return -1;
    return 0;
}

/* [law] and the period as the law's own fields, the filter left all zero:
 * the paper's cascade of law.n sections at law.f0 */
static void law_cascade(const mw_rt_config *cfg, mw_law_config *lc)
{
    mw_law_config_default(lc);
    memset(&lc->filter, 0, sizeof lc->filter);
    lc->M = cfg->M;
    lc->n = cfg->n;
    lc->f0 = cfg->f0;
    lc->w0 = 0.0;
    lc->T = cfg->period_us * 1e-6;
    lc->F_max = cfg->F_max;
    lc->renderer = (mw_renderer_kind)cfg->renderer;
    lc->K = cfg->K;
    lc->B = cfg->B;
    lc->Mp = cfg->Mp;
    lc->Kc = cfg->Kc;
    lc->Bc = cfg->Bc;
}

/* law.n or law.f0 of a filter mw_filter_init designs (butter, bessel) */
static int designed_cutoff(const key_def *k, const mw_rt_config *cfg)
{
    /* every designed family (not the cascade, not user sections) */
    return k->lib == LIB_LAW && cfg->filter != MW_FILTER_CASCADE && cfg->filter != MW_FILTER_SOS &&
           (!strcmp(k->lib_field, "n") || !strcmp(k->lib_field, "f0"));
}

/* The library's range for k (a LIB_* row) with the other fields as in cfg:
 * the check is run with the field made invalid, and it reports its range. */
static int lib_range(const key_def *k, const mw_rt_config *cfg, mw_param_error *e)
{
    double bad = k->type == T_INT ? -1.0 : NAN;
    memset(e, 0, sizeof *e);
    if (designed_cutoff(k, cfg)) {
        /* the order and cut-off of a designed filter: mw_filter_init's ranges */
        int order = !strcmp(k->lib_field, "n");
        mw_filter f;
        return mw_filter_init(&f, (mw_filter_kind)cfg->filter, order ? -1 : cfg->n, order ? cfg->f0 : NAN, 0.0,
                              cfg->period_us * 1e-6, e) != MW_OK && e->field &&
               !strcmp(e->field, order ? "order" : "f0") ? 0 : -1;
    }
    if (k->lib == LIB_LAW || k->lib == LIB_LAW_AS) {
        mw_law_config lc;      /* M and F_max do not depend on the filter: the cascade's ranges */
        law_cascade(cfg, &lc);
        if (law_put(&lc, k->lib_field, bad))
            return -1;
        return mw_law_config_check(&lc, e) != MW_OK && e->field && !strcmp(e->field, k->lib_field) ? 0 : -1;
    }
    if (k->lib == LIB_DEVICE) {
        mw_device d;
        if (mw_device_preset(cfg->device, &d) && mw_device_preset(mw_device_preset_name(0), &d))
            return -1;
        dev_put(&d, k->lib_field, bad);
        return mw_device_check(&d, e) != MW_OK && e->field && !strcmp(e->field, k->lib_field) ? 0 : -1;
    }
    return -1;
}

static void interval(char *buf, size_t len, double lo, double hi, int lo_open, int hi_open, const char *unit)
{
    snprintf(buf, len, "%c%.6g, %.6g%c%s%s", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']',
             *unit ? " " : "", unit);
}

/* the row's own range as text: "[50, 100000] us", "[0x81, 0x8f]" */
static void table_range(const key_def *k, char *buf, size_t len)
{
    if (k->type == T_HEX)
        snprintf(buf, len, "[0x%02lx, 0x%02lx]", (long)k->lo, (long)k->hi);
    else
        interval(buf, len, k->lo, k->hi, 0, 0, k->unit);
}

/* a number's range as text, the library's for a LIB_* row: "[0.0159155, 500) Hz" */
static void range_text(const key_def *k, const mw_rt_config *cfg, char *buf, size_t len)
{
    mw_param_error e;
    if (k->lib == LIB_NONE || k->lib == LIB_AUTO) {
        table_range(k, buf, len);
    } else if (lib_range(k, cfg, &e) == 0) {
        interval(buf, len, e.lo, e.hi, e.lo_open, e.hi_open, k->unit);
    } else {
        snprintf(buf, len, "as libmwidth checks it");
    }
}

/* "law.f0 must be in [0.0159155, 500) Hz (T = 1000 us), got 700" from a library error */
static void lib_message(char *msg, size_t len, const char *name, const mw_param_error *e, const mw_rt_config *cfg)
{
    char r[96], g[32], t[48] = "";
    if (e->why) {
        snprintf(msg, len, "%s: %s, got %s", name, e->why, mw_rt_number_text(e->got, g, sizeof g));
        return;
    }
    interval(r, sizeof r, e->lo, e->hi, e->lo_open, e->hi_open, e->unit);
    if (!strcmp(e->field, "f0") || !strcmp(e->field, "w0"))
        snprintf(t, sizeof t, " at daemon.period_us = %d", cfg->period_us);
    if (isnan(e->got))
        snprintf(msg, len, "%s must be set to a number in %s%s", name, r, t);
    else
        snprintf(msg, len, "%s must be in %s%s, got %s", name, r, t, mw_rt_number_text(e->got, g, sizeof g));
}

/* ---- setting a key ----------------------------------------------------------- */

static const key_def *find_key(const char *section, const char *key)
{
    size_t i;
    for (i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].key, key) == 0)
            return &keys[i];
    return NULL;
}

static int known_section(const char *section)
{
    size_t i;
    for (i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0)
            return 1;
    return 0;
}

static int fail(char *msg, size_t len, const key_def *k, const char *what, const char *value)
{
    if (msg && len)
        snprintf(msg, len, "%s.%s must be %s, got \"%s\"", k->section, k->key, what, value);
    return -1;
}

static int set_number(const key_def *k, char *field, const char *value, char *msg, size_t msglen)
{
    char what[200], r[96];
    const char *nz = " without leading zeros";
    long iv = 0;
    double dv = 0;
    int lz = 0, bad;
    if ((k->lib == LIB_DEVICE || k->lib == LIB_AUTO) && *value == '\0') {   /* empty: the preset's value */
        *(double *)(void *)field = NAN;
        return 0;
    }
    if (k->type == T_DOUBLE)
        bad = decimal_double(value, &dv, &lz);
    else if (k->type == T_HEX)
        bad = hex_int(value, &iv) && decimal_int(value, &iv, &lz);
    else
        bad = decimal_int(value, &iv, &lz);
    if (k->type != T_DOUBLE && !bad && (iv < INT_MIN || iv > INT_MAX))
        bad = 1;
    if (k->lib == LIB_NONE || k->lib == LIB_AUTO) {
        if (k->type == T_DOUBLE)
            bad = bad || dv < k->lo || dv > k->hi;
        else
            bad = bad || iv < (long)k->lo || iv > (long)k->hi;
        table_range(k, r, sizeof r);
        snprintf(what, sizeof what, "a decimal %s in %s%s%s%s",
                 k->type == T_DOUBLE ? "number" : k->type == T_HEX ? "or 0x... hexadecimal integer" : "integer",
                 r, k->lib == LIB_AUTO ? " (or empty)" : "", lz ? nz : "", lz ? " (numbers are not octal)" : "");
    } else {   /* the range is the library's, checked in mw_rt_config_finish */
        snprintf(what, sizeof what, "a decimal %s%s%s%s", k->type == T_DOUBLE ? "number" : "integer",
                 k->lib == LIB_DEVICE ? " (or empty: the preset's)" : "", lz ? nz : "",
                 lz ? " (numbers are not octal)" : "");
    }
    if (bad)
        return fail(msg, msglen, k, what, value);
    if (k->type == T_DOUBLE)
        *(double *)(void *)field = dv;
    else
        *(int *)(void *)field = (int)iv;
    return 0;
}

/* text the INI file can hold: no quotes, ';' (comments), control characters
 * or blanks at the ends (the reader trims them) */
static int plain_text(const char *v)
{
    const char *q;
    size_t n = strlen(v);
    if (n && (v[0] == ' ' || v[0] == '\t' || v[n - 1] == ' ' || v[n - 1] == '\t'))
        return 0;
    for (q = v; *q; q++)
        if (*q == '"' || *q == ';' || (unsigned char)*q < 0x20 || *q == 0x7f)
            return 0;
    return 1;
}

static int set_text(const key_def *k, char *field, const char *value, char *msg, size_t msglen)
{
    char what[300], list[200];
    if (strlen(value) >= k->size) {
        snprintf(what, sizeof what, "at most %d characters", (int)k->size - 1);
        return fail(msg, msglen, k, what, value);
    }
    if (!plain_text(value))
        return fail(msg, msglen, k, "text without quotes, ';', control characters or blanks at the ends", value);
    if (k->type == T_NAME && name_index(k->names, value, strlen(value)) < 0 &&
        !(k->extra && !strcmp(value, k->extra))) {
        snprintf(what, sizeof what, "%s", name_list(k->names, k->extra, list, sizeof list));
        return fail(msg, msglen, k, what, value);
    }
    if (k->type == T_NUMS) {
        double rows[6 * MW_FILTER_MAX_SECTIONS];
        if (sos_numbers(value, rows) < 0) {
            snprintf(what, sizeof what, "6, 12, 18 or 24 decimal numbers (rows b0 b1 b2 a0 a1 a2) separated by "
                     "commas and/or blanks, or empty");
            return fail(msg, msglen, k, what, value);
        }
    }
    if (k->type == T_NAMES) {
        const char *p = value;
        int n = 0;
        for (;;) {
            const char *comma = strchr(p, ',');
            size_t len = comma ? (size_t)(comma - p) : strlen(p);
            while (len && (*p == ' ' || *p == '\t')) { p++; len--; }
            while (len && (p[len - 1] == ' ' || p[len - 1] == '\t')) len--;
            if (++n > MW_CFG_ENVS_MAX || name_index(k->names, p, len) < 0) {
                snprintf(what, sizeof what, "1 to %d comma-separated names out of %s", MW_CFG_ENVS_MAX,
                         name_list(k->names, NULL, list, sizeof list));
                return fail(msg, msglen, k, what, value);
            }
            if (!comma)
                break;
            p = comma + 1;
        }
    }
    strcpy(field, value);
    return 0;
}

int mw_rt_config_set(mw_rt_config *cfg, const char *section, const char *key,
                     const char *value, char *msg, size_t msglen)
{
    const key_def *k = find_key(section, key);
    char what[200], list[160];
    char *field;
    int idx;
    if (!k) {
        if (msg && msglen) {
            if (!known_section(section))
                snprintf(msg, msglen, "unknown section [%s] (mwidth-rtd --print-keys lists the keys)", section);
            else
                snprintf(msg, msglen, "unknown key %s.%s (mwidth-rtd --print-keys lists them)", section, key);
        }
        return -1;
    }
    field = (char *)cfg + k->off;
    switch (k->type) {
    case T_DOUBLE:
    case T_INT:
    case T_HEX:
        return set_number(k, field, value, msg, msglen);
    case T_BOOL:
        if (!strcmp(value, "1") || !strcmp(value, "true") || !strcmp(value, "yes") || !strcmp(value, "on"))
            *(int *)(void *)field = 1;
        else if (!strcmp(value, "0") || !strcmp(value, "false") || !strcmp(value, "no") || !strcmp(value, "off"))
            *(int *)(void *)field = 0;
        else
            return fail(msg, msglen, k, "a boolean (true/false, yes/no, on/off, 1/0)", value);
        return 0;
    case T_STR:
    case T_NAME:
    case T_NAMES:
    case T_NUMS:
        return set_text(k, field, value, msg, msglen);
    case T_ENUM:
        idx = name_index(k->names, value, strlen(value));
        if (idx < 0) {
            snprintf(what, sizeof what, "%s", name_list(k->names, NULL, list, sizeof list));
            return fail(msg, msglen, k, what, value);
        }
        *(int *)(void *)field = idx;
        return 0;
    }
    return -1;
}

void mw_rt_config_default(mw_rt_config *cfg)
{
    size_t i;
    char msg[300];
    memset(cfg, 0, sizeof *cfg);
    for (i = 0; i < NKEYS; i++)
        if (mw_rt_config_set(cfg, keys[i].section, keys[i].key, keys[i].def, msg, sizeof msg)) {
            fprintf(stderr, "mwidth-rtd: the key table's default is invalid: %s\n", msg);
            abort();   /* a bug in the table, caught by the first run of any test */
        }
}

int mw_rt_config_set_arg(mw_rt_config *cfg, const char *arg, char *msg, size_t msglen)
{
    char section[64], key[64];
    const char *dot = strchr(arg, '.'), *eq = strchr(arg, '=');
    size_t ns, nk;
    if (!dot || !eq || dot > eq || (ns = (size_t)(dot - arg)) == 0 || (nk = (size_t)(eq - dot - 1)) == 0 ||
        ns >= sizeof section || nk >= sizeof key) {
        if (msg && msglen)
            snprintf(msg, msglen, "override must be SECTION.KEY=VALUE, got \"%s\"", arg);
        return -1;
    }
    memcpy(section, arg, ns);
    section[ns] = '\0';
    memcpy(key, dot + 1, nk);
    key[nk] = '\0';
    return mw_rt_config_set(cfg, section, key, eq + 1, msg, msglen);
}

/* ---- INI text through libinih ---------------------------------------------- */

typedef struct parse_ctx {
    mw_rt_config *cfg;
    const char *p;          /* unread text */
    size_t left;
    int line;               /* lines handed to libinih so far */
    int bad_line;           /* first line the reader refused (too long, NUL byte) */
    int err_line;           /* first line a key was refused on */
    int first[NKEYS];       /* line each key was set on, 0 = not yet */
    char reader_msg[80];
    char msg[400];
    /* a key line longer than libinih's buffer: libinih gets "key = LONG_MARK"
     * and the handler the value kept here */
    int long_pending;
    char long_value[MW_CFG_LINE_MAX + 1];
} parse_ctx;

#define LONG_MARK "\x1f"   /* a control character: never a value of its own (plain_text) */

/* a line of more than libinih's num - 3 characters: a comment or a key line
 * of at most MW_CFG_LINE_MAX, split as libinih splits it (the key before the
 * first '=' or ':', the value after, up to a ';' after a blank, blanks
 * stripped); into str the line libinih reads instead. 0, or -1 (a section or
 * syntax line that long) */
static int long_line(parse_ctx *c, const char *t, size_t n, char *str, int num)
{
    size_t k = 0, v, e;
    if (t[0] == ';' || t[0] == '#') {
        snprintf(str, (size_t)num, ";\n");
        return 0;
    }
    while (k < n && t[k] != '=' && t[k] != ':' && !(t[k] == ';' && k && (t[k - 1] == ' ' || t[k - 1] == '\t')))
        k++;
    if (t[0] == '[' || k == n || t[k] == ';' || k + 8 > (size_t)num)
        return -1;
    for (v = k + 1; v < n && (t[v] == ' ' || t[v] == '\t'); v++)
        ;
    for (e = v; e < n && !(t[e] == ';' && (t[e - 1] == ' ' || t[e - 1] == '\t')); e++)
        ;
    while (e > v && (t[e - 1] == ' ' || t[e - 1] == '\t' || t[e - 1] == '\r'))
        e--;
    memcpy(c->long_value, t + v, e - v);
    c->long_value[e - v] = '\0';
    c->long_pending = 1;
    memcpy(str, t, k);
    snprintf(str + k, (size_t)num - k, "= " LONG_MARK "\n");
    return 0;
}

/* fgets for libinih over the text; leading blanks are dropped so that an
 * indented line is a key of its own, never a continuation of the previous
 * value (libinih's multi-line values are not part of the format) */
static char *text_reader(char *str, int num, void *stream)
{
    parse_ctx *c = stream;
    const char *nl;
    size_t n, skip = 0;
    if (c->left == 0 || c->bad_line)
        return NULL;
    nl = memchr(c->p, '\n', c->left);
    n = nl ? (size_t)(nl - c->p) : c->left;
    c->line++;
    if (memchr(c->p, '\0', n)) {
        c->bad_line = c->line;
        snprintf(c->reader_msg, sizeof c->reader_msg, "NUL byte");
        return NULL;
    }
    while (skip < n && (c->p[skip] == ' ' || c->p[skip] == '\t' || c->p[skip] == '\r' ||
                        c->p[skip] == '\f' || c->p[skip] == '\v'))
        skip++;
    c->long_pending = 0;   /* a long line libinih did not hand to the handler */
    if (num < 3 || n - skip > MW_CFG_LINE_MAX) {
        c->bad_line = c->line;
        snprintf(c->reader_msg, sizeof c->reader_msg, "longer than %d characters", MW_CFG_LINE_MAX);
        return NULL;
    }
    if (n - skip > (size_t)num - 3) {   /* libinih's buffer: line, "\r\n" and NUL */
        if (long_line(c, c->p + skip, n - skip, str, num)) {
            c->bad_line = c->line;
            snprintf(c->reader_msg, sizeof c->reader_msg, "longer than %d characters (only key lines "
                     "may be)", num - 3);
            return NULL;
        }
    } else {
        memcpy(str, c->p + skip, n - skip);
        str[n - skip] = '\n';
        str[n - skip + 1] = '\0';
    }
    c->p += nl ? n + 1 : n;
    c->left -= nl ? n + 1 : n;
    return str;
}

static int key_handler(void *user, const char *section, const char *key, const char *value)
{
    parse_ctx *c = user;
    const key_def *k;
    char inner[300], unq[MW_CFG_STR + 2];
    size_t n = strlen(value);
    if (c->long_pending && !strcmp(value, LONG_MARK)) {
        value = c->long_value;   /* the value of a long line (long_line) */
        n = strlen(value);
    }
    c->long_pending = 0;
    if (c->err_line)
        return 1;           /* libinih reads on after an error; the first one counts */
    if (*section == '\0') {
        snprintf(c->msg, sizeof c->msg, "line %d: key %s outside a [section]", c->line, key);
        c->err_line = c->line;
        return 0;
    }
    k = find_key(section, key);
    if (k && c->first[k - keys]) {
        snprintf(c->msg, sizeof c->msg, "line %d: duplicate key %s.%s (first set on line %d)",
                 c->line, section, key, c->first[k - keys]);
        c->err_line = c->line;
        return 0;
    }
    if (n >= 2 && value[0] == '"' && value[n - 1] == '"' && n - 2 < sizeof unq) {
        memcpy(unq, value + 1, n - 2);   /* "quoted" -> quoted (older files quote strings) */
        unq[n - 2] = '\0';
        value = unq;
    }
    if (mw_rt_config_set(c->cfg, section, key, value, inner, sizeof inner)) {
        snprintf(c->msg, sizeof c->msg, "line %d: %s", c->line, inner);
        c->err_line = c->line;
        return 0;
    }
    c->first[k - keys] = c->line;
    return 1;
}

int mw_rt_config_parse(mw_rt_config *cfg, const char *text, size_t len, char *msg, size_t msglen)
{
    parse_ctx *c = calloc(1, sizeof *c);
    int rc, first;
    if (!c) {
        snprintf(msg, msglen, "out of memory");
        return -1;
    }
    c->cfg = cfg;
    c->p = text;
    c->left = text ? len : 0;
    rc = ini_parse_stream(text_reader, c, key_handler, c);
    /* the first of: libinih's first bad line, the reader's, a refused key's */
    first = rc > 0 ? rc : 0;
    if (c->bad_line && (!first || c->bad_line < first))
        first = c->bad_line;
    if (rc < 0 && !first) {
        snprintf(msg, msglen, "cannot parse (libinih error %d)", rc);
        free(c);
        return -1;
    }
    if (first) {
        if (first == c->err_line)
            snprintf(msg, msglen, "%s", c->msg);
        else if (first == c->bad_line && (rc <= 0 || rc >= c->bad_line))
            snprintf(msg, msglen, "line %d: %s", first, c->reader_msg);
        else
            snprintf(msg, msglen, "line %d: syntax error (expected [section], key = value or a ; comment)", first);
        free(c);
        return -1;
    }
    free(c);
    return 0;
}

int mw_rt_config_load(mw_rt_config *cfg, const char *path, char *msg, size_t msglen)
{
    struct stat st;
    char *buf;
    char inner[400];
    size_t got = 0;
    int rc, fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);   /* a FIFO must not block */
    if (fd < 0) {
        snprintf(msg, msglen, "%s: %s", path, strerror(errno));
        return -1;
    }
    if (fstat(fd, &st) || !S_ISREG(st.st_mode)) {
        snprintf(msg, msglen, "%s: not a regular file (a configuration must be a file, not a device, FIFO "
                 "or directory)", path);
        close(fd);
        return -1;
    }
    if (st.st_size > MW_CFG_FILE_MAX) {
        snprintf(msg, msglen, "%s: larger than 1 MiB", path);
        close(fd);
        return -1;
    }
    buf = malloc((size_t)MW_CFG_FILE_MAX + 1);
    if (!buf) {
        close(fd);
        snprintf(msg, msglen, "%s: out of memory", path);
        return -1;
    }
    for (;;) {   /* one byte past the cap tells a file that grew since fstat */
        ssize_t r = read(fd, buf + got, (size_t)MW_CFG_FILE_MAX + 1 - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            snprintf(msg, msglen, "%s: %s", path, strerror(errno));
            free(buf);
            close(fd);
            return -1;
        }
        if (r == 0 || (got += (size_t)r) > (size_t)MW_CFG_FILE_MAX)
            break;
    }
    close(fd);
    if (got > (size_t)MW_CFG_FILE_MAX) {
        snprintf(msg, msglen, "%s: larger than 1 MiB", path);
        free(buf);
        return -1;
    }
    rc = mw_rt_config_parse(cfg, buf, got, inner, sizeof inner);
    free(buf);
    if (rc)
        snprintf(msg, msglen, "%s: %s", path, inner);
    return rc;
}

/* ---- the checks that need every key ---------------------------------------- */

static const key_def *lib_key(int lib, const char *field)
{
    size_t i;
    for (i = 0; i < NKEYS; i++)
        if (keys[i].lib == lib && !strcmp(keys[i].lib_field, field))
            return &keys[i];
    return NULL;
}

static int key_fail(char *msg, size_t msglen, const key_def *k, const mw_param_error *e, const mw_rt_config *cfg)
{
    char name[80];
    if (k)
        snprintf(name, sizeof name, "%s.%s", k->section, k->key);
    else   /* T: the period, which the daemon's own range keeps inside the library's */
        snprintf(name, sizeof name, "%s", !strcmp(e->field, "T") ? "daemon.period_us (as T)" : "law");
    lib_message(msg, msglen, name, e, cfg);
    return -1;
}

/* the key a field of mw_filter_init / mw_filter_init_sos stands for */
static const char *filter_key(const mw_rt_config *cfg, const char *field, char *buf, size_t len)
{
    if (!strcmp(field, "T"))
        snprintf(buf, len, "daemon.period_us (as T)");
    else if (!strcmp(field, "kind"))
        snprintf(buf, len, "law.filter");
    else if (cfg->filter == MW_FILTER_SOS && !strncmp(field, "sos[", 4))
        snprintf(buf, len, "law.sos row %d", atoi(field + 4) + 1);   /* sos[i]: the i-th row from 0 */
    else if (cfg->filter == MW_FILTER_SOS)
        snprintf(buf, len, "law.sos");
    else if (!strcmp(field, "order"))
        snprintf(buf, len, "law.n");
    else
        snprintf(buf, len, "law.f0");
    return buf;
}

int mw_rt_law_config(const mw_rt_config *cfg, mw_law_config *lc, char *msg, size_t msglen)
{
    double rows[6 * MW_FILTER_MAX_SECTIONS];
    char name[64];
    mw_param_error e;
    int k, rc;
    law_cascade(cfg, lc);
    if (cfg->filter != MW_FILTER_SOS && cfg->sos[0]) {
        snprintf(msg, msglen, "law.sos is given, but law.filter = %s: set law.filter = sos to use the sections, "
                 "or remove law.sos", mw_filter_kind_name(cfg->filter) ? mw_filter_kind_name(cfg->filter) : "?");
        return MW_EINVAL;
    }
    if (cfg->filter == MW_FILTER_CASCADE)
        return MW_OK;          /* the law's own n and f0: bit-identical to the paper's H(z)^n */
    memset(&e, 0, sizeof e);
    if (cfg->filter == MW_FILTER_SOS) {
        k = sos_numbers(cfg->sos, rows);
        if (k <= 0) {
            snprintf(msg, msglen, "law.sos must give the sections (6 numbers per row) with law.filter = sos");
            return MW_EINVAL;
        }
        rc = mw_filter_init_sos(&lc->filter, rows, k / 6, lc->T, &e);
    } else {
        rc = mw_filter_init(&lc->filter, (mw_filter_kind)cfg->filter, cfg->n, cfg->f0, 0.0, lc->T, &e);
    }
    if (rc != MW_OK) {
        lib_message(msg, msglen, filter_key(cfg, e.field ? e.field : "", name, sizeof name), &e, cfg);
        memset(&lc->filter, 0, sizeof lc->filter);
        return MW_EINVAL;
    }
    lc->n = 0;                 /* the filter counts, not the cascade's fields (mw_filter_resolve) */
    lc->f0 = lc->w0 = 0.0;
    return MW_OK;
}

int mw_rt_loop(const mw_rt_config *cfg, mw_loop *loop, char *msg, size_t msglen)
{
    mw_law_config lc;
    mw_filter h;
    mw_param_error e;
    memset(loop, 0, sizeof *loop);
    if (mw_rt_law_config(cfg, &lc, msg, msglen))
        return MW_EINVAL;
    loop->T = lc.T;
    loop->delay = cfg->delay;
    if (lc.filter.T != 0.0) {  /* a designed or given filter: the analyses take it as it is */
        loop->filter = lc.filter;
        return MW_OK;
    }
    /* the cascade: the loop's n and w0, the cut-off as the library converts it */
    if (mw_filter_resolve(&h, NULL, lc.n, lc.f0, lc.w0, lc.T, &e)) {
        key_fail(msg, msglen, lib_key(LIB_LAW, e.field ? e.field : ""), &e, cfg);
        return MW_EINVAL;
    }
    loop->n = lc.n;
    loop->w0 = h.w0;
    return MW_OK;
}

const char *mw_rt_filter_text(const mw_rt_config *cfg, char *buf, size_t len)
{
    const char *kind = mw_filter_kind_name(cfg->filter);
    char f0[32], msg[200];
    mw_law_config lc;
    if (cfg->filter != MW_FILTER_SOS)
        snprintf(buf, len, "%s, order %d, f0 = %s Hz", kind ? kind : "?", cfg->n, mw_rt_number_text(cfg->f0, f0, sizeof f0));
    else if (mw_rt_law_config(cfg, &lc, msg, sizeof msg) == MW_OK) {
        double rows[6 * MW_FILTER_MAX_SECTIONS], gain = 1.0;
        int j, used = snprintf(buf, len, "sos, order %d, %d section%s", lc.filter.order, lc.filter.n_sections,
                               lc.filter.n_sections == 1 ? "" : "s");
        /* rounded rows normalised by the library (mw_filter_init_sos): row 1's
         * numerator as given over the one run is the given DC gain */
        if (sos_numbers(cfg->sos, rows) > 0)
            for (j = 0; j < 3 && gain == 1.0; j++)
                if (lc.filter.sos[0][j] != 0.0)
                    gain = (rows[j] / rows[3]) / lc.filter.sos[0][j];
        if (gain != 1.0 && used > 0 && (size_t)used < len)
            snprintf(buf + used, len - (size_t)used, " (DC gain %.9g of the rounded rows normalised to 1)", gain);
    } else
        snprintf(buf, len, "sos (invalid)");
    return buf;
}

int mw_rt_device(const mw_rt_config *cfg, mw_device *dev, char *msg, size_t msglen)
{
    mw_param_error e;
    char list[160];
    int custom = strcmp(cfg->device, "custom") == 0;
    size_t i;
    if (custom) {
        dev->m = dev->b = dev->c = dev->delta = NAN;
    } else if (mw_device_preset(cfg->device, dev)) {
        snprintf(msg, msglen, "device.preset must be %s, got \"%s\"",
                 name_list(mw_device_preset_name, "custom", list, sizeof list), cfg->device);
        return MW_EINVAL;
    }
    for (i = 0; i < NKEYS; i++)
        if (keys[i].lib == LIB_DEVICE) {
            double v = *(const double *)(const void *)((const char *)cfg + keys[i].off);
            if (!isnan(v))
                dev_put(dev, keys[i].lib_field, v);
        }
    if (mw_device_check(dev, &e)) {
        key_fail(msg, msglen, lib_key(LIB_DEVICE, e.field), &e, cfg);
        if (custom && isnan(e.got))
            snprintf(msg + strlen(msg), msglen - strlen(msg), " (device.preset = custom needs m, b, c and delta)");
        return MW_EINVAL;
    }
    return MW_OK;
}

int mw_rt_workspace(const mw_rt_config *cfg, double *workspace_m, char *msg, size_t msglen)
{
    if (!isnan(cfg->workspace_m)) {
        *workspace_m = cfg->workspace_m;
        return MW_OK;
    }
    if (mw_device_preset_workspace(cfg->device, workspace_m) == MW_OK)
        return MW_OK;
    snprintf(msg, msglen, "device.workspace_m must be set with device.preset = %s (a number in [0.0001, 100] m)",
             cfg->device);
    return MW_EINVAL;
}

int mw_rt_config_finish(mw_rt_config *cfg, char *msg, size_t msglen)
{
    const char *p = cfg->envs;
    char a[32], b[32];
    double nyq = 0.5e6 / cfg->period_us;
    int r = cfg->ring_records;
    mw_law_config lc;
    mw_param_error e;
    mw_law law;
    mw_device dev;
    double ws;
    size_t i;

    /* the environment list first: the preflight of a caller that ignores the
     * result still sees every name */
    cfg->n_envs = 0;
    while (*p && cfg->n_envs < MW_CFG_ENVS_MAX) {
        const char *comma = strchr(p, ',');
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        while (n && (*p == ' ' || *p == '\t')) { p++; n--; }
        while (n && (p[n - 1] == ' ' || p[n - 1] == '\t')) n--;
        if (n == 0 || n >= sizeof cfg->env_names[0]) {
            snprintf(msg, msglen, "preflight.envs must be 1 to %d comma-separated preset names, got \"%s\"",
                     MW_CFG_ENVS_MAX, cfg->envs);
            return -1;
        }
        memcpy(cfg->env_names[cfg->n_envs], p, n);
        cfg->env_names[cfg->n_envs][n] = '\0';
        cfg->n_envs++;
        if (!comma)
            break;
        p = comma + 1;
    }
    if (cfg->n_envs == 0) {
        snprintf(msg, msglen, "preflight.envs must name at least one environment preset");
        return -1;
    }
    if (r & (r - 1)) {
        snprintf(msg, msglen, "daemon.ring_records must be a power of two, got %d", r);
        return -1;
    }
    if (cfg->overrun_fault_us < cfg->overrun_us) {
        snprintf(msg, msglen, "daemon.overrun_fault_us (%d) must be >= daemon.overrun_us (%d)",
                 cfg->overrun_fault_us, cfg->overrun_us);
        return -1;
    }
    /* the law as the loop will build it, and every other virtual mass */
    if (mw_rt_law_config(cfg, &lc, msg, msglen))
        return -1;
    if (mw_law_init(&law, &lc, &e))
        return key_fail(msg, msglen, lib_key(LIB_LAW, e.field), &e, cfg);
    for (i = 0; i < NKEYS; i++)
        if (keys[i].lib == LIB_LAW_AS) {
            mw_law_config alt = lc;
            law_put(&alt, keys[i].lib_field, *(const double *)(const void *)((const char *)cfg + keys[i].off));
            if (mw_law_config_check(&alt, &e))
                return key_fail(msg, msglen, &keys[i], &e, cfg);
        }
    if (mw_rt_device(cfg, &dev, msg, msglen))
        return -1;
    if (cfg->force_limit > cfg->F_max) {
        snprintf(msg, msglen, "safety.force_limit (%s N) must be <= law.F_max (%s N): the law saturates at F_max, "
                 "so a larger limit never trips", mw_rt_number_text(cfg->force_limit, a, sizeof a),
                 mw_rt_number_text(cfg->F_max, b, sizeof b));
        return -1;
    }
    if (cfg->experiment != MW_EXP_NONE && cfg->exp_amplitude > cfg->force_limit) {
        snprintf(msg, msglen, "experiment.amplitude (%s N) must be <= safety.force_limit (%s N): a larger "
                 "excitation would trip the force limit", mw_rt_number_text(cfg->exp_amplitude, a, sizeof a),
                 mw_rt_number_text(cfg->force_limit, b, sizeof b));
        return -1;
    }
    if (mw_rt_workspace(cfg, &ws, msg, msglen))
        return -1;
    if (cfg->experiment == MW_EXP_SHAKE && cfg->shake_f_hz >= nyq) {
        snprintf(msg, msglen, "experiment.shake_f_hz must be below the Nyquist frequency 1/(2T) = %s Hz at "
                 "daemon.period_us = %d, got %s", mw_rt_number_text(nyq, a, sizeof a), cfg->period_us,
                 mw_rt_number_text(cfg->shake_f_hz, b, sizeof b));
        return -1;
    }
    if (cfg->experiment == MW_EXP_CHIRP && (cfg->chirp_f1 >= nyq || cfg->chirp_f2 >= nyq)) {
        int f1 = cfg->chirp_f1 >= nyq;
        snprintf(msg, msglen, "experiment.%s must be below the Nyquist frequency 1/(2T) = %s Hz at "
                 "daemon.period_us = %d, got %s", f1 ? "chirp_f1" : "chirp_f2", mw_rt_number_text(nyq, a, sizeof a),
                 cfg->period_us, mw_rt_number_text(f1 ? cfg->chirp_f1 : cfg->chirp_f2, b, sizeof b));
        return -1;
    }
    if (cfg->experiment == MW_EXP_SWEEP && cfg->sweep_M_start == cfg->sweep_M_stop) {
        snprintf(msg, msglen, "experiment.sweep_M_stop must differ from sweep_M_start (%s kg)",
                 mw_rt_number_text(cfg->sweep_M_start, a, sizeof a));
        return -1;
    }
    if (cfg->experiment == MW_EXP_SWEEP && cfg->renderer == MW_RENDERER_INDIRECT) {
        snprintf(msg, msglen, "experiment.mode = sweep varies law.M, which law.renderer = indirect does not render: "
                 "set law.renderer = direct");
        return -1;
    }
    return 0;
}

/* ---- printing ------------------------------------------------------------------ */

/* the value as the INI file holds it ("" for an empty string or a NaN device value) */
static const char *value_text(const key_def *k, const mw_rt_config *cfg, char *buf, size_t len)
{
    const char *field = (const char *)cfg + k->off;
    int iv = k->type == T_DOUBLE || k->size != sizeof(int) ? 0 : *(const int *)(const void *)field;
    buf[0] = '\0';
    switch (k->type) {
    case T_DOUBLE: {
        double v = *(const double *)(const void *)field;
        if (!isnan(v))      /* NaN: a device value left to the preset */
            mw_rt_number_text(v, buf, len);
        break;
    }
    case T_INT:
        snprintf(buf, len, "%d", iv);
        break;
    case T_HEX:
        snprintf(buf, len, k->hi > 0xFF ? "0x%04x" : "0x%02x", (unsigned)iv);
        break;
    case T_BOOL:
        snprintf(buf, len, "%s", iv ? "true" : "false");
        break;
    case T_STR:
    case T_NAME:
    case T_NAMES:
    case T_NUMS:
        snprintf(buf, len, "%s", field);
        break;
    case T_ENUM:
        snprintf(buf, len, "%s", k->names(iv) ? k->names(iv) : "?");
        break;
    }
    return buf;
}

static void print_pair(const key_def *k, const mw_rt_config *cfg, FILE *out)
{
    char v[MW_CFG_SOS_TEXT + 32];   /* the longest value: law.sos */
    value_text(k, cfg, v, sizeof v);
    fprintf(out, "%s =%s%s\n", k->key, *v ? " " : "", v);
}

void mw_rt_config_print(const mw_rt_config *cfg, FILE *out)
{
    size_t i;
    const char *sec = "";
    for (i = 0; i < NKEYS; i++) {
        if (strcmp(sec, keys[i].section)) {
            sec = keys[i].section;
            fprintf(out, "%s[%s]\n", i ? "\n" : "", sec);
        }
        print_pair(&keys[i], cfg, out);
    }
}

/* "doc. Range: ...; default: ..." (cfg: whose other keys set a library range) */
static void describe(const key_def *k, const mw_rt_config *cfg, char *buf, size_t len)
{
    char r[320], list[200];
    switch (k->type) {
    case T_DOUBLE:
    case T_INT:
    case T_HEX:
        range_text(k, cfg, list, sizeof list);
        snprintf(r, sizeof r, "%s in %s%s", k->type == T_DOUBLE ? "number" : "integer", list,
                 k->lib == LIB_NONE || k->lib == LIB_AUTO ? "" : k->lib == LIB_DEVICE ? " (libmwidth's mw_device_check)" :
                 designed_cutoff(k, cfg) ? " (libmwidth's mw_filter_init)" :
                 k->lib == LIB_LAW ? " (libmwidth's mw_law_init)" : " (libmwidth's mw_law_config_check)");
        break;
    case T_BOOL:
        snprintf(r, sizeof r, "true or false");
        break;
    case T_STR:
        snprintf(r, sizeof r, "text");
        break;
    case T_ENUM:
    case T_NAME:
        snprintf(r, sizeof r, "one of %s", name_list(k->names, k->extra, list, sizeof list));
        break;
    case T_NAMES:
        snprintf(r, sizeof r, "names out of %s", name_list(k->names, NULL, list, sizeof list));
        break;
    case T_NUMS:
        snprintf(r, sizeof r, "6, 12, 18 or 24 numbers, or empty");
        break;
    default:
        r[0] = '\0';
    }
    snprintf(buf, len, "%s; %s; default %s", k->doc, r, *k->def ? k->def : "empty");
}

int mw_rt_config_describe(const char *section, const char *key, char *buf, size_t len)
{
    const key_def *k = find_key(section, key);
    mw_rt_config d;
    if (!k)
        return -1;
    mw_rt_config_default(&d);
    describe(k, &d, buf, len);
    return 0;
}

/* text as ';' comment lines of at most 78 columns */
static void comment(FILE *out, const char *text)
{
    const char *p = text;
    while (*p) {
        size_t n = strlen(p), cut = n;
        if (n > 76) {
            cut = 76;
            while (cut > 0 && p[cut] != ' ')
                cut--;
            if (cut == 0)
                cut = 76;
        }
        fprintf(out, "; %.*s\n", (int)cut, p);
        p += cut;
        while (*p == ' ')
            p++;
    }
}

void mw_rt_config_print_doc(const mw_rt_config *cfg, FILE *out)
{
    size_t i;
    const char *sec = "";
    char d[1024];
    comment(out, "mwidth-rtd configuration, as printed by `mwidth-rtd --print-config`: every key with its "
                 "value, documentation, range and default. Install as /etc/mwidth-rtd.ini. Command-line "
                 "options override it (--set SECTION.KEY=VALUE reaches every key); `mwidth-rtd --dry-run -c "
                 "FILE` runs every configuration and preflight check without opening a device. SI units "
                 "unless the key names one. Numbers are decimal (a leading zero is an error); the USB ids "
                 "and endpoints also take 0x... hexadecimal.");
    for (i = 0; i < NKEYS; i++) {
        if (strcmp(sec, keys[i].section)) {
            sec = keys[i].section;
            fprintf(out, "\n[%s]\n", sec);
        }
        describe(&keys[i], cfg, d, sizeof d);
        comment(out, d);
        print_pair(&keys[i], cfg, out);
    }
}

void mw_rt_config_print_keys(FILE *out)
{
    static const char *const tn[] = {"number", "integer", "integer", "boolean", "string", "choice", "name", "names",
                                     "numbers"};
    mw_rt_config d;
    char r[200], list[200];
    size_t i;
    mw_rt_config_default(&d);
    for (i = 0; i < NKEYS; i++) {
        const key_def *k = &keys[i];
        fprintf(out, "%s.%s\t%s", k->section, k->key, tn[k->type]);
        if (k->type == T_DOUBLE || k->type == T_INT || k->type == T_HEX) {
            range_text(k, &d, r, sizeof r);
            fprintf(out, " %s", r);
        }
        if (k->names)
            fprintf(out, " %s", name_list(k->names, k->extra, list, sizeof list));
        fprintf(out, "\t%s (default %s)\n", k->doc, *k->def ? k->def : "empty");
    }
}
