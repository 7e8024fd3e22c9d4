/* config.c: the key table of mwidth-rtd (section, key, type, range, unit,
 * documentation), the INI/CLI setters built on it and the effective-config
 * printer. Defaults: the sim backend at T = 1 ms, M = 0 kg on the Phantom
 * joint of Table IV with n = 2, f0 = 30 Hz (Fig. 17). */
#include "config.h"
#include "ini.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T_DOUBLE, T_INT, T_BOOL, T_STR, T_ENUM };

typedef struct key_def {
    const char *section, *key;
    int type;
    size_t off;
    double lo, hi;           /* closed range for numbers */
    const char *unit;
    const char *choices;     /* T_ENUM: "a|b|c", index = value */
    const char *doc;
} key_def;

#define OFF(f) offsetof(mw_rt_config, f)

static const key_def keys[] = {
    {"daemon", "backend", T_ENUM, OFF(backend), 0, 0, "", "sim|usb",
     "device backend: sim (plant simulator, default) or usb (vendor protocol in rt/frame.h)"},
    {"daemon", "period_us", T_INT, OFF(period_us), 50, 100000, "us", NULL,
     "loop period T"},
    {"daemon", "priority", T_INT, OFF(priority), 1, 99, "", NULL,
     "SCHED_FIFO priority of the loop thread"},
    {"daemon", "cpu", T_INT, OFF(cpu), -1, 1023, "", NULL,
     "CPU the loop thread is pinned to; -1 = no affinity"},
    {"daemon", "duration_s", T_DOUBLE, OFF(duration_s), 0, 1e7, "s", NULL,
     "run time; 0 = until SIGINT/SIGTERM"},
    {"daemon", "require_rt", T_BOOL, OFF(require_rt), 0, 1, "", NULL,
     "refuse to start without a PREEMPT_RT kernel, SCHED_FIFO and mlockall"},
    {"daemon", "log", T_STR, OFF(log), 0, 0, "", NULL,
     "CSV log file (cycle,t_s,seq,counts,x_m,F_N,F_act_N,M_kg,latency_us,flags); empty = no log"},
    {"daemon", "ring_records", T_INT, OFF(ring_records), 64, 16777216, "", NULL,
     "log ring buffer capacity in records (power of two)"},
    {"daemon", "histogram_us", T_INT, OFF(histogram_us), 10, 100000, "us", NULL,
     "latency histogram range, 1 us bins; later wake-ups count as overflow"},
    {"daemon", "overrun_us", T_INT, OFF(overrun_us), 1, 1000000, "us", NULL,
     "a wake-up later than this counts as an overrun"},
    {"daemon", "overrun_fault_us", T_INT, OFF(overrun_fault_us), 1, 10000000, "us", NULL,
     "a single overrun later than this is a fault"},
    {"daemon", "overrun_max_consecutive", T_INT, OFF(overrun_max_consecutive), 1, 1000000, "", NULL,
     "this many overruns in a row is a fault (one late cycle is only counted)"},
    {"daemon", "dma_latency", T_BOOL, OFF(dma_latency), 0, 1, "", NULL,
     "hold /dev/cpu_dma_latency at 0 while running"},
    {"law", "M", T_DOUBLE, OFF(M), -1000, 1000, "kg", NULL,
     "virtual mass M of eq. 4 (M < 0 compensates mass)"},
    {"law", "n", T_INT, OFF(n), 0, 8, "", NULL, "low-pass order n of H(z)^n, eq. 3"},
    {"law", "f0", T_DOUBLE, OFF(f0), 1e-3, 1e6, "Hz", NULL, "low-pass cut-off f0 (w0 = 2 pi f0)"},
    {"law", "F_max", T_DOUBLE, OFF(F_max), 1e-6, 1e4, "N", NULL, "saturation of the law output"},
    {"device", "preset", T_STR, OFF(device), 0, 0, "", NULL,
     "device preset (small, medium, large, phantom-l2, phantom-l1) or custom"},
    {"device", "m", T_DOUBLE, OFF(m), 1e-6, 1e4, "kg", NULL, "moving mass m; empty = preset"},
    {"device", "b", T_DOUBLE, OFF(b), 0, 1e4, "N*s/m", NULL, "viscous damping b; empty = preset"},
    {"device", "c", T_DOUBLE, OFF(c), 0, 1e4, "N", NULL, "Coulomb friction c; empty = preset"},
    {"device", "delta", T_DOUBLE, OFF(delta), 1e-12, 1, "m", NULL,
     "encoder resolution delta [m/count]; empty = preset"},
    {"preflight", "envs", T_STR, OFF(envs), 0, 0, "", NULL,
     "comma-separated environment presets the gate must be stable for"},
    {"preflight", "margin", T_DOUBLE, OFF(margin), 0, 0.99, "", NULL,
     "M must lie within (1 - margin) of each stability bound"},
    {"preflight", "delay", T_INT, OFF(delay), 0, 16, "samples", NULL,
     "loop delay k of eq. 22 used by the gate: the lock-step sim backend has 0; 1 (default) covers a USB device applying each command within the next period"},
    {"preflight", "force_unsafe", T_BOOL, OFF(force_unsafe), 0, 1, "", NULL,
     "start even when the gate refuses (prints a loud warning)"},
    {"safety", "force_limit", T_DOUBLE, OFF(force_limit), 1e-6, 1e4, "N", NULL,
     "|F_act| above this is a fault"},
    {"safety", "v_max", T_DOUBLE, OFF(v_max), 1e-6, 1e3, "m/s", NULL,
     "encoder jump limit: a step larger than v_max*T is a fault"},
    {"safety", "stale_frames", T_INT, OFF(stale_frames), 1, 100000, "", NULL,
     "sequence number not advancing for this many cycles is a fault"},
    {"safety", "valid_frames", T_INT, OFF(valid_frames), 1, 100000, "", NULL,
     "valid frames required before the amplifier is enabled"},
    /* frame checks (rt/safety.h): sequence gaps and device-time spacing */
    {"safety", "max_lost_frames", T_INT, OFF(max_lost_frames), 0, 32766, "frames", NULL,
     "more frames than this missing in one sequence gap is a fault (every lost frame is counted)"},
    {"safety", "frame_dt_tol_us", T_INT, OFF(frame_dt_tol_us), 0, 49999, "us", NULL,
     "device-time spacing of two frames may differ from k*T by this much; must be below T/2"},
    {"usb", "vid", T_INT, OFF(vid), 0, 0xFFFF, "", NULL, "USB vendor id"},
    {"usb", "pid", T_INT, OFF(pid), 0, 0xFFFF, "", NULL, "USB product id"},
    {"usb", "interface", T_INT, OFF(interface), 0, 255, "", NULL, "interface number"},
    {"usb", "ep_in", T_INT, OFF(ep_in), 0x81, 0x8F, "", NULL, "interrupt IN endpoint address"},
    {"usb", "ep_out", T_INT, OFF(ep_out), 0x01, 0x0F, "", NULL, "interrupt OUT endpoint address"},
    {"usb", "timeout_ms", T_INT, OFF(timeout_ms), 1, 10000, "ms", NULL,
     "per-transfer timeout; a timeout is a fault"},
    {"gpio", "chip", T_STR, OFF(gpio_chip), 0, 0, "", NULL,
     "GPIO character device (e.g. /dev/gpiochip0); empty = no GPIO lines"},
    {"gpio", "amp_line", T_INT, OFF(amp_line), -1, 1023, "", NULL,
     "amplifier enable output line offset; -1 = none"},
    {"gpio", "amp_active_low", T_BOOL, OFF(amp_active_low), 0, 1, "", NULL,
     "amplifier enable is active low"},
    {"gpio", "estop_line", T_INT, OFF(estop_line), -1, 1023, "", NULL,
     "emergency stop input line offset (edge events); -1 = none"},
    {"gpio", "estop_active_low", T_BOOL, OFF(estop_active_low), 0, 1, "", NULL,
     "e-stop is asserted when the line is low (normally-closed switch to ground)"},
    {"gpio", "strobe_line", T_INT, OFF(strobe_line), -1, 1023, "", NULL,
     "loop strobe output toggled every cycle (scope timing); -1 = none"},
    {"sim", "env", T_STR, OFF(sim_env), 0, 0, "", NULL,
     "environment preset coupled to the simulated device"},
    {"sim", "x0", T_DOUBLE, OFF(sim_x0), -1, 1, "m", NULL, "initial position of the simulated device"},
    {"experiment", "mode", T_ENUM, OFF(experiment), 0, 0, "", "none|impulse|chirp|sweep",
     "Sec. VII experiment on the loop: none, impulse, chirp or M-sweep"},
    {"experiment", "amplitude", T_DOUBLE, OFF(exp_amplitude), 0, 1e3, "N", NULL,
     "exogenous force amplitude (impulse height, chirp amplitude)"},
    {"experiment", "start_s", T_DOUBLE, OFF(exp_start_s), 0, 1e6, "s", NULL,
     "time of the impulse / start of the chirp"},
    {"experiment", "width_s", T_DOUBLE, OFF(exp_width_s), 0, 10, "s", NULL, "impulse width"},
    {"experiment", "chirp_f1", T_DOUBLE, OFF(chirp_f1), 1e-3, 1e4, "Hz", NULL, "chirp start frequency"},
    {"experiment", "chirp_f2", T_DOUBLE, OFF(chirp_f2), 1e-3, 1e4, "Hz", NULL, "chirp end frequency"},
    {"experiment", "chirp_duration_s", T_DOUBLE, OFF(chirp_duration_s), 1e-3, 1e6, "s", NULL,
     "chirp length (linear sweep f1 -> f2)"},
    {"experiment", "sweep_M_start", T_DOUBLE, OFF(sweep_M_start), -1000, 1000, "kg", NULL,
     "M-sweep first virtual mass"},
    {"experiment", "sweep_M_stop", T_DOUBLE, OFF(sweep_M_stop), -1000, 1000, "kg", NULL,
     "M-sweep last virtual mass"},
    {"experiment", "sweep_M_step", T_DOUBLE, OFF(sweep_M_step), 1e-9, 1000, "kg", NULL,
     "M-sweep increment (magnitude; the sign follows start -> stop)"},
    {"experiment", "sweep_dwell_s", T_DOUBLE, OFF(sweep_dwell_s), 0.01, 1e4, "s", NULL,
     "time at each M; an impulse is applied at the start of each step"},
    {"experiment", "sweep_growth", T_DOUBLE, OFF(sweep_growth), 0.01, 1e6, "", NULL,
     "unstable when the peak filtered acceleration in the second half of a step exceeds this times the first half"},
};
#define NKEYS (sizeof keys / sizeof keys[0])

void mw_rt_config_default(mw_rt_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->backend = MW_BACKEND_SIM;
    cfg->period_us = 1000;
    cfg->priority = 80;
    cfg->cpu = -1;
    cfg->duration_s = 0;
    cfg->require_rt = 0;
    cfg->ring_records = 1 << 16;
    cfg->histogram_us = 1000;
    cfg->overrun_us = 500;
    cfg->overrun_fault_us = 5000;
    cfg->overrun_max_consecutive = 3;
    cfg->dma_latency = 1;
    cfg->M = 0.0;
    cfg->n = 2;
    cfg->f0 = 30.0;
    cfg->F_max = 10.0;
    strcpy(cfg->device, "phantom-l2");
    cfg->m = cfg->b = cfg->c = cfg->delta = NAN;
    strcpy(cfg->envs, "none,soft,medium,rigid");
    cfg->margin = 0.1;
    cfg->delay = 1;
    cfg->force_unsafe = 0;
    cfg->force_limit = 12.0;
    cfg->v_max = 2.0;
    cfg->stale_frames = 3;
    cfg->valid_frames = 3;
    /* frame checks (rt/safety.h) */
    cfg->max_lost_frames = 2;
    cfg->frame_dt_tol_us = 100;
    cfg->vid = 0x1209;
    cfg->pid = 0x4D57;
    cfg->interface = 0;
    cfg->ep_in = 0x81;
    cfg->ep_out = 0x01;
    cfg->timeout_ms = 5;
    cfg->amp_line = -1;
    cfg->amp_active_low = 0;
    cfg->estop_line = -1;
    cfg->estop_active_low = 1;
    cfg->strobe_line = -1;
    strcpy(cfg->sim_env, "none");
    cfg->sim_x0 = 0.0;
    cfg->experiment = MW_EXP_NONE;
    cfg->exp_amplitude = 1.0;
    cfg->exp_start_s = 0.5;
    cfg->exp_width_s = 0.005;
    cfg->chirp_f1 = 0.1;
    cfg->chirp_f2 = 5.0;
    cfg->chirp_duration_s = 20.0;
    cfg->sweep_M_start = 0.0;
    cfg->sweep_M_stop = 0.5;
    cfg->sweep_M_step = 0.01;
    cfg->sweep_dwell_s = 1.0;
    cfg->sweep_growth = 2.0;
}

static const key_def *find_key(const char *section, const char *key)
{
    size_t i;
    for (i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].key, key) == 0)
            return &keys[i];
    return NULL;
}

/* index of value in "a|b|c", or -1 */
static int enum_index(const char *choices, const char *value)
{
    const char *p = choices;
    int i = 0;
    size_t vl = strlen(value);
    while (*p) {
        const char *bar = strchr(p, '|');
        size_t n = bar ? (size_t)(bar - p) : strlen(p);
        if (n == vl && strncmp(p, value, n) == 0)
            return i;
        if (!bar)
            break;
        p = bar + 1;
        i++;
    }
    return -1;
}

static const char *enum_name(const char *choices, int idx, char *buf, size_t len)
{
    const char *p = choices;
    int i = 0;
    while (p) {
        const char *bar = strchr(p, '|');
        size_t n = bar ? (size_t)(bar - p) : strlen(p);
        if (i == idx) {
            if (n >= len)
                n = len - 1;
            memcpy(buf, p, n);
            buf[n] = '\0';
            return buf;
        }
        p = bar ? bar + 1 : NULL;
        i++;
    }
    return "?";
}

static int fail(char *msg, size_t len, const key_def *k, const char *what, const char *value)
{
    if (msg && len)
        snprintf(msg, len, "%s.%s must be %s, got \"%s\"", k->section, k->key, what, value);
    return -1;
}

static int is_device_override(const key_def *k)
{
    return strcmp(k->section, "device") == 0 && strcmp(k->key, "preset") != 0;
}

int mw_rt_config_set(mw_rt_config *cfg, const char *section, const char *key,
                     const char *value, char *msg, size_t msglen)
{
    const key_def *k = find_key(section, key);
    char what[160];
    char *end;
    char *field;
    if (!k) {
        if (msg && msglen)
            snprintf(msg, msglen, "unknown key %s.%s (mwidth-rtd --print-keys lists them)", section, key);
        return -1;
    }
    field = (char *)cfg + k->off;
    switch (k->type) {
    case T_DOUBLE: {
        double v;
        if (*value == '\0' && is_device_override(k)) {
            *(double *)(void *)field = NAN;
            return 0;
        }
        errno = 0;
        v = strtod(value, &end);
        snprintf(what, sizeof what, "a number in [%g, %g] %s", k->lo, k->hi, k->unit);
        if (*value == '\0' || *end != '\0' || errno == ERANGE || !isfinite(v) || v < k->lo || v > k->hi)
            return fail(msg, msglen, k, what, value);
        *(double *)(void *)field = v;
        return 0;
    }
    case T_INT: {
        long v;
        errno = 0;
        v = strtol(value, &end, 0);
        snprintf(what, sizeof what, "an integer in [%.0f, %.0f]%s%s", k->lo, k->hi,
                 *k->unit ? " " : "", k->unit);
        if (*value == '\0' || *end != '\0' || errno == ERANGE || v < (long)k->lo || v > (long)k->hi)
            return fail(msg, msglen, k, what, value);
        *(int *)(void *)field = (int)v;
        return 0;
    }
    case T_BOOL:
        if (!strcmp(value, "1") || !strcmp(value, "true") || !strcmp(value, "yes") || !strcmp(value, "on"))
            *(int *)(void *)field = 1;
        else if (!strcmp(value, "0") || !strcmp(value, "false") || !strcmp(value, "no") || !strcmp(value, "off"))
            *(int *)(void *)field = 0;
        else
            return fail(msg, msglen, k, "a boolean (true/false, yes/no, on/off, 1/0)", value);
        return 0;
    case T_STR: {
        const char *q;
        if (strlen(value) >= MW_CFG_STR) {
            snprintf(what, sizeof what, "at most %d characters", MW_CFG_STR - 1);
            return fail(msg, msglen, k, what, value);
        }
        for (q = value; *q; q++)
            if (*q == '"' || (unsigned char)*q < 0x20 || *q == 0x7f)
                return fail(msg, msglen, k, "text without quotes or control characters", value);
        strcpy(field, value);
        return 0;
    }
    case T_ENUM: {
        int idx = enum_index(k->choices, value);
        if (idx < 0) {
            snprintf(what, sizeof what, "one of %s", k->choices);
            return fail(msg, msglen, k, what, value);
        }
        *(int *)(void *)field = idx;
        return 0;
    }
    }
    return -1;
}

int mw_rt_config_set_arg(mw_rt_config *cfg, const char *arg, char *msg, size_t msglen)
{
    char section[64], key[64];
    const char *dot = strchr(arg, '.'), *eq = strchr(arg, '=');
    size_t ns, nk;
    if (!dot || !eq || dot > eq) {
        if (msg && msglen)
            snprintf(msg, msglen, "override must be section.key=value, got \"%s\"", arg);
        return -1;
    }
    ns = (size_t)(dot - arg);
    nk = (size_t)(eq - dot - 1);
    if (ns == 0 || nk == 0 || ns >= sizeof section || nk >= sizeof key) {
        if (msg && msglen)
            snprintf(msg, msglen, "override must be section.key=value, got \"%s\"", arg);
        return -1;
    }
    memcpy(section, arg, ns);
    section[ns] = '\0';
    memcpy(key, dot + 1, nk);
    key[nk] = '\0';
    return mw_rt_config_set(cfg, section, key, eq + 1, msg, msglen);
}

typedef struct parse_ctx {
    mw_rt_config *cfg;
    char *msg;
    size_t msglen;
} parse_ctx;

static int ini_cb(void *user, const char *section, const char *key, const char *value, int line)
{
    parse_ctx *p = user;
    char inner[200];
    if (mw_rt_config_set(p->cfg, section, key, value, inner, sizeof inner)) {
        if (p->msg && p->msglen)
            snprintf(p->msg, p->msglen, "line %d: %s", line, inner);
        return 1;
    }
    return 0;
}

int mw_rt_config_parse(mw_rt_config *cfg, const char *text, size_t len, char *msg, size_t msglen)
{
    parse_ctx p;
    int line;
    p.cfg = cfg;
    p.msg = msg;
    p.msglen = msglen;
    if (msg && msglen)
        msg[0] = '\0';
    line = mw_ini_parse(text, len, ini_cb, &p);
    if (line) {
        if (msg && msglen && msg[0] == '\0')
            snprintf(msg, msglen, "line %d: syntax error (expected [section], key = value or a ; comment)", line);
        return -1;
    }
    return 0;
}

int mw_rt_config_load(mw_rt_config *cfg, const char *path, char *msg, size_t msglen)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    size_t got;
    char inner[240];
    int rc;
    if (!f) {
        snprintf(msg, msglen, "%s: %s", path, strerror(errno));
        return -1;
    }
    if (fseek(f, 0, SEEK_END) || (n = ftell(f)) < 0 || n > (1L << 20) || fseek(f, 0, SEEK_SET)) {
        snprintf(msg, msglen, "%s: not a readable file under 1 MiB", path);
        fclose(f);
        return -1;
    }
    buf = malloc((size_t)n + 1);
    if (!buf) {
        fclose(f);
        snprintf(msg, msglen, "%s: out of memory", path);
        return -1;
    }
    got = fread(buf, 1, (size_t)n, f);
    fclose(f);
    rc = mw_rt_config_parse(cfg, buf, got, inner, sizeof inner);
    free(buf);
    if (rc)
        snprintf(msg, msglen, "%s: %s", path, inner);
    return rc;
}

int mw_rt_config_finish(mw_rt_config *cfg, char *msg, size_t msglen)
{
    const char *p = cfg->envs;
    int r = cfg->ring_records;
    if (r & (r - 1)) {
        snprintf(msg, msglen, "daemon.ring_records must be a power of two, got %d", r);
        return -1;
    }
    if (cfg->overrun_fault_us < cfg->overrun_us) {
        snprintf(msg, msglen, "daemon.overrun_fault_us (%d) must be >= daemon.overrun_us (%d)",
                 cfg->overrun_fault_us, cfg->overrun_us);
        return -1;
    }
    if (cfg->f0 >= 0.5e6 / cfg->period_us) {
        snprintf(msg, msglen, "law.f0 must be below the Nyquist frequency %g Hz for period_us = %d, got %g",
                 0.5e6 / cfg->period_us, cfg->period_us, cfg->f0);
        return -1;
    }
    if (cfg->experiment == MW_EXP_SWEEP && cfg->sweep_M_start == cfg->sweep_M_stop) {
        snprintf(msg, msglen, "experiment.sweep_M_stop must differ from sweep_M_start (%g kg)", cfg->sweep_M_start);
        return -1;
    }
    if (cfg->experiment == MW_EXP_CHIRP && cfg->chirp_f2 >= 0.5e6 / cfg->period_us) {
        snprintf(msg, msglen, "experiment.chirp_f2 must be below %g Hz, got %g",
                 0.5e6 / cfg->period_us, cfg->chirp_f2);
        return -1;
    }
    cfg->n_envs = 0;
    while (*p) {
        const char *comma = strchr(p, ',');
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        while (n && (*p == ' ' || *p == '\t')) { p++; n--; }
        while (n && (p[n - 1] == ' ' || p[n - 1] == '\t')) n--;
        if (n == 0 || n >= sizeof cfg->env_names[0] || cfg->n_envs >= MW_CFG_ENVS_MAX) {
            snprintf(msg, msglen, "preflight.envs must be 1..%d comma-separated preset names, got \"%s\"",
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
    return 0;
}

static void print_value(const key_def *k, const mw_rt_config *cfg, FILE *out)
{
    const char *field = (const char *)cfg + k->off;
    char buf[64];
    switch (k->type) {
    case T_DOUBLE: {
        double v = *(const double *)(const void *)field;
        if (isnan(v))
            fputs("", out);
        else {              /* shortest form that reads back to the same double */
            snprintf(buf, sizeof buf, "%.15g", v);
            if (strtod(buf, NULL) != v)
                snprintf(buf, sizeof buf, "%.17g", v);
            fputs(buf, out);
        }
        break;
    }
    case T_INT:
        if (!strcmp(k->section, "usb") && strcmp(k->key, "timeout_ms") && strcmp(k->key, "interface"))
            fprintf(out, "0x%04x", *(const int *)(const void *)field);
        else
            fprintf(out, "%d", *(const int *)(const void *)field);
        break;
    case T_BOOL:
        fputs(*(const int *)(const void *)field ? "true" : "false", out);
        break;
    case T_STR:   /* quoted, so ';' '#' and edge blanks survive a round trip */
        if (*field)
            fprintf(out, "\"%s\"", field);
        break;
    case T_ENUM:
        fputs(enum_name(k->choices, *(const int *)(const void *)field, buf, sizeof buf), out);
        break;
    }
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
        fprintf(out, "%s = ", keys[i].key);
        print_value(&keys[i], cfg, out);
        fputc('\n', out);
    }
}

void mw_rt_config_print_keys(FILE *out)
{
    size_t i;
    static const char *const tn[] = {"number", "integer", "boolean", "string", "choice"};
    for (i = 0; i < NKEYS; i++) {
        const key_def *k = &keys[i];
        fprintf(out, "%s.%s\t%s", k->section, k->key, tn[k->type]);
        if (k->type == T_DOUBLE || k->type == T_INT)
            fprintf(out, " [%g, %g]%s%s", k->lo, k->hi, *k->unit ? " " : "", k->unit);
        if (k->type == T_ENUM)
            fprintf(out, " %s", k->choices);
        fprintf(out, "\t%s\n", k->doc);
    }
}
