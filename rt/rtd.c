/* SPDX-License-Identifier: BSD-3-Clause */
/* rtd.c: the daemon core (rtd.h), following cyclictest's structure. prepare()
 * runs every check; setup() acquires, in order, the output files (before any
 * signal is masked, never with a blocking open), the memory lock, the
 * buffers, the device, the GPIO lines, the writer thread and SCHED_FIFO, and
 * teardown() releases the same ladder backwards; cycle() is one period:
 * read -> check -> law -> write -> log. Inside the loop: no allocation, no
 * blocking call except the backend's bounded transfer, no printing. On any
 * fault the first action is zero force with the amplifier disabled (backend,
 * then GPIO line); the message is formatted afterwards. In on-device-law mode
 * (serial.mode = law) the device runs the law: prepare() gates it at the
 * device's law period, setup() sends the set and the MODE, and law_cycle()
 * supervises the device's TELEMETRY records in place of read -> law -> write. */
#include "rtd.h"
#include "backend.h"
#include "experiment.h"
#include "hist.h"
#include "journal.h"
#include "logger.h"
#include "outfile.h"
#include "preflight.h"
#include "report.h"
#include "ring.h"
#include "rtsys.h"
#include "safety.h"
#include "mwidth.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* how far setup() got: teardown() releases exactly these, backwards */
enum stage { ST_NONE = 0, ST_FILES, ST_LOCKED, ST_BUFFERS, ST_DEVICE, ST_GPIO, ST_LOGGER };

/* law mode: the OUT frames whose exogenous force a record can still name
 * (TELEMETRY out_seq): more than one frame per cycle over the device's
 * watchdog (its frames come at most every daemon.period_us) */
#define LAW_EXO_RING 4096u

typedef struct rtd {
    const mw_rt_config *cfg;
    const mw_rtd_hooks *hooks;
    mw_rtd_result *res;
    FILE *out, *err;
    enum stage stage;
    /* prepare */
    mw_law_config lc;
    mw_device dev_params;
    mw_preflight pf;
    double M_gate;
    mw_watch_config watch_cfg;
    double l1_M, l1_wall;         /* ||C||_1 of the mass term per kg and of the rest [N/m] (the sweep) */
    /* setup */
    int log_fd, json_fd;          /* the two outputs' descriptors (-1: none) */
    mw_outfile log_of, json_of;
    int discard_files;            /* refused in setup: remove what it created */
    mw_rt_status rts;
    uint64_t *bins;
    mw_log_record *storage;
    mw_logger *lg;
    const struct mw_backend *be;
    mw_dev *dev;
    const mw_gpio_ops *gops;
    void *gctx;
    /* loop */
    mw_law law;
    mw_safety safety;
    mw_watch watch;
    mw_exp exp;
    mw_hist hist;
    mw_ring ring;
    int64_t period_ns, t_start;
    uint64_t valid;
    double F_prev;
    int amp_on, strobe;
    int amp_ever_on;              /* the amplifier was enabled at least once */
    const char *fault_src;        /* a fault outside the safety checks: what failed */
    int stop_be_rc, stop_gpio_rc; /* the last safe_stop's two results */
    /* on-device-law mode (serial.mode = law): the law runs on the device at
     * serial.law_period_us, lc.T; the loop supervises its TELEMETRY records,
     * one every T_sup = serial.decim * lc.T, at daemon.period_us */
    int law_mode;
    mw_rt_config law_cfg;         /* cfg with period_us = serial.law_period_us: the gate's T */
    mw_rt_config dev_cfg;         /* cfg with serial.law_period_us = the device's (the open compares) */
    double T_sup;                 /* the supervised samples' period [s]: lc.T in I/O mode */
    uint64_t k_rec;               /* records supervised */
    uint64_t since_enable;        /* records since the amplifier permission was given */
    double exo_sent;              /* the exogenous force of the last OUT frame [N] */
    int32_t exo_un[LAW_EXO_RING]; /* the exogenous force [uN] of OUT frame seq, at seq % LAW_EXO_RING */
    int32_t ws_start;             /* counts of the first record: the workspace's origin */
} rtd;

/* law mode: records after the permission during which the device may still
 * report its output off (the records in flight: the host queue and the tty) */
#define LAW_AMP_LAG_RECORDS 1024u
/* law mode: the most records one wake-up supervises */
#define LAW_RECORDS_PER_CYCLE 256

static void ts_add_ns(struct timespec *t, int64_t ns)
{
    t->tv_nsec += (long)(ns % 1000000000);
    t->tv_sec += (time_t)(ns / 1000000000);
    if (t->tv_nsec >= 1000000000) {
        t->tv_nsec -= 1000000000;
        t->tv_sec++;
    }
}

static int64_t ts_ns(const struct timespec *t)
{
    return (int64_t)t->tv_sec * 1000000000 + t->tv_nsec;
}

static int stop_requested(const rtd *r)
{
    return r->hooks->stop && *r->hooks->stop;
}

static int refuse(rtd *r, int code, const char *msg)
{
    r->res->exit_code = 2;
    r->res->fault = code;
    snprintf(r->res->message, sizeof r->res->message, "mwidth-rtd: refused: %s", msg);
    mw_say(r->err, MW_PRI_ERR, "%s\n", r->res->message);
    return 2;
}

/* --dry-run --json FILE: the verdict as JSON, under the output-file rules
 * (outfile.h: created new, or replacing by rename with --overwrite). 0, or 1
 * when the file could not be written (said on stderr). */
static int dry_json(rtd *r, const char *verdict)
{
    char msg[400];
    FILE *jf;
    int e;
    if (!r->hooks->json)
        return 0;
    if (mw_outfile_open(&r->json_of, "--json", r->hooks->json, r->hooks->overwrite, msg, sizeof msg) != MW_OK) {
        mw_say(r->err, MW_PRI_ERR, "mwidth-rtd: error: %s\n", msg);
        return 1;
    }
    jf = r->json_of.fd == STDOUT_FILENO ? r->out : fdopen(r->json_of.fd, "w");
    e = jf ? mw_report_dry_json(r->cfg, &r->pf, r->be ? r->be->name : "?", verdict, jf) : errno;
    if (jf && jf != r->out && !e && fsync(fileno(jf)) != 0)
        e = errno ? errno : EIO;
    if (jf && jf != r->out && fclose(jf) != 0 && !e)
        e = errno ? errno : EIO;
    snprintf(msg, sizeof msg, "%s", e ? strerror(e) : "");
    if (!e && mw_outfile_publish(&r->json_of, msg, sizeof msg) != MW_OK)
        e = EIO;
    if (e) {
        mw_say(r->err, MW_PRI_ERR, "mwidth-rtd: error: --json %s: %s\n", r->hooks->json, msg);
        mw_outfile_close(&r->json_of, jf != NULL && jf != r->out, 1);
        return 1;
    }
    mw_outfile_close(&r->json_of, jf != NULL && jf != r->out, 0);
    return 0;
}

/* every check of the run, the dry run's included: the output files, the
 * configuration of the law, the device, the experiment and the detector, the
 * preflight gate */
static int prepare(rtd *r)
{
    const mw_rt_config *cfg = r->cfg;
    FILE *info = r->hooks->dry_run ? r->out : r->err;
    char msg[400], line[160];
    mw_param_error perr;
    int rc;
    const mw_rt_config *lawc = cfg;   /* the configuration at the law's T */

    /* the files first, checked without side effects (setup opens them for real,
     * outfile.h): a refusal of an output is the only line printed */
    if (cfg->log[0] && r->hooks->json && mw_outfile_same(cfg->log, r->hooks->json)) {
        snprintf(msg, sizeof msg, "--log %s and --json %s are the same output: give each its own",
                 cfg->log, r->hooks->json);
        return refuse(r, MW_EINVAL, msg);
    }
    if (cfg->log[0] && (rc = mw_outfile_check("log", cfg->log, r->hooks->overwrite, msg, sizeof msg)) != MW_OK)
        return refuse(r, rc, msg);
    if (r->hooks->json && (rc = mw_outfile_check("--json", r->hooks->json, r->hooks->overwrite, msg, sizeof msg)) != MW_OK)
        return refuse(r, rc, msg);
    r->law_mode = cfg->serial_mode == MW_SERIAL_MODE_LAW;
    if (r->law_mode) {
        const struct mw_backend *be = r->hooks->backend ? r->hooks->backend : mw_backend_for(cfg->backend);
        long T_us = cfg->serial_law_period_us, t_rec_us;
        if (cfg->backend != MW_BACKEND_SERIAL || !be || be->open != mw_backend_serial.open)
            return refuse(r, MW_EINVAL, "serial.mode = law needs daemon.backend = serial");
        if (cfg->period_us > 1000) {   /* the supervision of a device's law at 1 kHz or faster */
            snprintf(msg, sizeof msg, "daemon.period_us = %d us: in serial.mode = law the daemon supervises the "
                     "device's law at 1 kHz or faster (at most 1000 us)", cfg->period_us);
            return refuse(r, MW_EINVAL, msg);
        }
        if (cfg->experiment == MW_EXP_SWEEP)
            return refuse(r, MW_EINVAL, "experiment.mode = sweep changes law.M while it runs, which "
                          "serial.mode = law does not (the device runs one accepted set)");
        if (T_us == 0) {
            /* the device's law period from its IDENT, before the gate: the
             * device is opened, identified (nothing commanded) and closed */
            mw_dev *pd = NULL;
            if ((rc = be->open(&pd, cfg, msg, sizeof msg)) != MW_OK)
                return refuse(r, rc, msg);
            T_us = (long)mw_serial_ident(pd)->law_period_us;
            be->close(pd);
            if (T_us < 50 || T_us > 100000) {
                snprintf(msg, sizeof msg, "the device's law period T = %ld us is outside [50, 100000] us", T_us);
                return refuse(r, MW_EINVAL, msg);
            }
            mw_say(info, MW_PRI_INFO, "# law mode: the device's law period T = %ld us (its IDENT)\n", T_us);
        }
        r->dev_cfg = *cfg;
        r->dev_cfg.serial_law_period_us = (int)T_us;
        t_rec_us = (long)cfg->serial_decim * T_us;
        if (t_rec_us > 1000) {
            snprintf(msg, sizeof msg, "serial.decim * serial.law_period_us = %ld us: the daemon supervises the "
                     "device's law from at least 1 kHz of TELEMETRY (at most 1000 us)", t_rec_us);
            return refuse(r, MW_EINVAL, msg);
        }
        r->law_cfg = r->dev_cfg;
        r->law_cfg.period_us = (int)T_us;
        lawc = &r->law_cfg;
        r->res->law_mode = 1;           /* a dry run's summary says the mode and T too */
        r->res->device_T_us = (uint32_t)T_us;
    }
    if (mw_rt_law_config(lawc, &r->lc, msg, sizeof msg))
        return refuse(r, MW_EINVAL, msg);
    if (mw_law_init(&r->law, &r->lc, &perr)) {
        mw_param_error_format(&perr, line, sizeof line);
        snprintf(msg, sizeof msg, "law.%s", line);
        return refuse(r, MW_EINVAL, msg);
    }
    if (mw_rt_device(cfg, &r->dev_params, msg, sizeof msg))
        return refuse(r, MW_EINVAL, msg);
    r->T_sup = r->law_mode ? cfg->serial_decim * r->lc.T : r->lc.T;
    {
        mw_law_config elc = r->lc;     /* the experiment runs once per supervised sample */
        elc.T = r->T_sup;
        if (mw_exp_init(&r->exp, cfg, &elc, &r->dev_params, msg, sizeof msg))
            return refuse(r, MW_EINVAL, msg);
    }
    if (r->exp.plan[0])
        mw_say(r->exp.unsafe ? r->err : info, r->exp.unsafe ? MW_PRI_WARNING : MW_PRI_INFO, "%s\n", r->exp.plan);
    if (!cfg->monitor)
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: safety.monitor = off: the instability detector "
               "is OFF, a growing oscillation or a runaway is stopped only by the velocity and force limits\n");
    r->be = r->hooks->backend ? r->hooks->backend : mw_backend_for(cfg->backend);
    if (!r->be) {
        snprintf(msg, sizeof msg, "daemon.backend: no backend with index %d in the registry", cfg->backend);
        return refuse(r, MW_EINVAL, msg);
    }
    {
        mw_frame_limits fl;
        fl.v_max_m_s = cfg->v_max;
        fl.T_s = r->T_sup;
        fl.delta_m = r->dev_params.delta;
        fl.stale_frames = cfg->stale_frames;
        fl.max_lost = cfg->max_lost_frames;
        fl.dt_tol_us = (uint32_t)cfg->frame_dt_tol_us;
        fl.caps = r->be->caps;
        if (mw_safety_frame_init(&r->safety, &fl, msg, sizeof msg))
            return refuse(r, MW_EINVAL, msg);
    }

    r->M_gate = cfg->experiment == MW_EXP_SWEEP ? cfg->sweep_M_start : cfg->M;
    rc = mw_preflight_run(lawc, r->M_gate, &r->pf, msg, sizeof msg);
    if (rc)
        return refuse(r, rc, msg);
    /* the instability detector: thresholds from the law and the device
     * (monitor.h), derived in the gate's process (preflight.h), then the keys */
    r->watch_cfg = r->pf.watch;
    r->l1_M = r->pf.l1_M;
    r->l1_wall = r->pf.l1_wall;
    /* a half-cycle of at least 4 samples and a window of at least 2: longer
     * periods T take the key at that bound (more sensitive, never off) */
    /* law mode: the detector watches the records, one every T_sup */
    r->watch_cfg.T = r->T_sup;
    r->watch_cfg.sat_window_s = fmax(r->watch_cfg.sat_window_s, 2.0 * r->T_sup);
    r->watch_cfg.f_human = fmin(cfg->mon_f_human, 0.125 / r->T_sup);
    r->watch_cfg.rumble_factor = cfg->mon_rumble_factor;
    r->watch_cfg.rumble_cycles = cfg->mon_rumble_cycles;
    r->watch_cfg.energy_cycles = cfg->mon_energy_cycles;
    r->watch_cfg.sigma_min = cfg->mon_sigma_min;
    r->watch_cfg.hyst_counts = cfg->mon_hyst_counts;
    r->watch_cfg.div_window_s = fmax(cfg->mon_div_window_s, 2.0 * r->T_sup);
    r->watch_cfg.div_windows = cfg->mon_div_windows;
    r->watch_cfg.div_growth = cfg->mon_div_growth;
    if (mw_watch_config_check(&r->watch_cfg, &perr)) {
        mw_param_error_format(&perr, line, sizeof line);
        snprintf(msg, sizeof msg, "safety.monitor_%s", line);
        return refuse(r, MW_EINVAL, msg);
    }
    if (r->hooks->dry_run) {
        fprintf(r->out, "# effective configuration\n");
        mw_rt_config_print(cfg, r->out);
        fprintf(r->out, "\n");
    }
    mw_preflight_print(&r->pf, info);
    if (cfg->experiment == MW_EXP_SWEEP)
        mw_say(info, MW_PRI_INFO, "# preflight: M-sweep %g -> %g kg; predicted stable range %s\n",
                cfg->sweep_M_start, cfg->sweep_M_stop, mw_rt_range_text(r->pf.M_min, r->pf.M_max, msg, sizeof msg));
    if (!r->pf.noise_ok && r->pf.M_noise_free == r->pf.M_noise_free)
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: |M| = %g kg exceeds the noise-free bound %g kg of eq. 37: "
                        "quantization limit cycles are possible\n", fabs(r->M_gate), r->pf.M_noise_free);
    else if (!r->pf.noise_ok)   /* a renderer other than the pure mass: the l1 condition */
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: (delta/2) ||C||_1 = %g N exceeds the Coulomb friction "
                        "c = %g N: quantization limit cycles are possible\n", r->pf.noise_force, r->pf.c);
    if (!r->pf.stable_ok) {
        if (!cfg->force_unsafe) {
            if (r->pf.M_lo != r->pf.M_lo)   /* NAN: the renderer as configured is unstable */
                snprintf(msg, sizeof msg, "%s: the configured renderer is unstable in environment %s "
                         "(law.renderer and its keys); --force-unsafe overrides",
                         mw_rt_renderer_text(&r->pf.renderer, line, sizeof line), r->pf.env_min);
            else
                snprintf(msg, sizeof msg, "%s = %g kg is outside the allowed range [%g, %g] kg "
                         "(stability over envs %.120s, margin %g); --force-unsafe overrides",
                         r->pf.param, r->pf.M, r->pf.M_lo, r->pf.M_hi, cfg->envs, cfg->margin);
            if (r->hooks->dry_run) {
                fprintf(r->out, "# verdict: REFUSE\n");
                dry_json(r, "REFUSE");
            }
            return refuse(r, MW_ERANGE, msg);
        }
        char what[128], range[64];
        if (r->pf.M_lo != r->pf.M_lo)   /* NAN: no value of M (Mp) is stable */
            mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: WARNING: --force-unsafe: %s: the configured renderer is "
                            "unstable (no %s is stable); the device may oscillate\n",
                            mw_rt_renderer_text(&r->pf.renderer, what, sizeof what), r->pf.param);
        else
            mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: WARNING: --force-unsafe: %s is OUTSIDE the stable range "
                            "%s; the device may oscillate\n", mw_rt_renderer_text(&r->pf.renderer, what, sizeof what),
                            mw_rt_range_text(r->pf.M_lo, r->pf.M_hi, range, sizeof range));
    }
    return 0;
}

/* zero force and amplifier off, backend first, then the GPIO enable line;
 * both are tried whatever the first returns; says what it achieved (MW_SAFE_*) */
static unsigned safe_stop(rtd *r)
{
    unsigned done = 0;
    r->stop_be_rc = r->be->write_force(r->dev, 0.0, 0);
    r->stop_gpio_rc = r->gops ? r->gops->set_amp(r->gctx, 0) : MW_OK;
    r->amp_on = 0;
    if (r->stop_be_rc == MW_OK)
        done |= MW_SAFE_FORCE_ZERO;
    if (r->stop_gpio_rc == MW_OK)
        done |= MW_SAFE_AMP_LINE;
    r->res->safe = done;
    return done;
}

static void teardown(rtd *r)
{
    switch (r->stage) {
    case ST_LOGGER:
        mw_logger_stop(r->lg, r->cfg->shutdown_timeout_ms);
        /* fall through */
    case ST_GPIO:
        if (r->gops)
            r->gops->close(r->gctx);
        /* fall through */
    case ST_DEVICE:
        r->be->close(r->dev);
        /* fall through */
    case ST_BUFFERS:
        free(r->bins);
        free(r->storage);
        free(r->lg);
        /* fall through */
    case ST_LOCKED:
        mw_rt_teardown(&r->rts);
        /* fall through */
    case ST_FILES:
        mw_outfile_close(&r->log_of, 0, r->discard_files);
        mw_outfile_close(&r->json_of, r->json_fd < 0, r->discard_files);
        r->log_fd = r->json_fd = -1;
        /* fall through */
    case ST_NONE:
        break;
    }
    mw_exp_release(&r->exp);
    r->stage = ST_NONE;
}

static int setup(rtd *r)
{
    const mw_rt_config *cfg = r->cfg;
    char msg[400];
    int rc;
    sigset_t all, old;

    /* 1. the files, before any signal is masked (outfile.h: never through a link) */
    if (cfg->log[0] && (rc = mw_outfile_open(&r->log_of, "log", cfg->log, r->hooks->overwrite, msg, sizeof msg)) != MW_OK)
        goto refused;
    r->log_fd = r->log_of.fd;
    r->stage = ST_FILES;
    if (r->hooks->json && (rc = mw_outfile_open(&r->json_of, "--json", r->hooks->json, r->hooks->overwrite,
                                                msg, sizeof msg)) != MW_OK)
        goto refused;
    r->json_fd = r->json_of.fd;
    /* 2-3. lock memory, hold cpu_dma_latency */
    mw_rt_lock(&r->rts, cfg->dma_latency);
    r->stage = ST_LOCKED;
    if (cfg->require_rt && (!r->rts.preempt_rt || !r->rts.mlocked)) {
        snprintf(msg, sizeof msg, "--require-rt: %s", r->rts.warnings);
        rc = MW_EPERM;
        goto refused;
    }
    /* 5. allocate and touch buffers (locked by MCL_FUTURE) */
    r->bins = calloc((size_t)cfg->histogram_us, sizeof *r->bins);
    r->storage = calloc((size_t)cfg->ring_records, sizeof *r->storage);
    r->lg = calloc(1, sizeof *r->lg);
    r->stage = ST_BUFFERS;
    if (!r->bins || !r->storage || !r->lg) {
        snprintf(msg, sizeof msg, "out of memory for histogram/log ring");
        rc = MW_ENOMEM;
        goto refused;
    }
    memset(r->storage, 0, sizeof *r->storage * (size_t)cfg->ring_records);
    mw_hist_init(&r->hist, r->bins, cfg->histogram_us);
    mw_ring_init(&r->ring, r->storage, (size_t)cfg->ring_records);
    mw_watch_init(&r->watch, &r->watch_cfg, NULL);
    mw_safety_init(&r->safety, cfg->force_limit, (int64_t)cfg->overrun_us * 1000,
                   (int64_t)cfg->overrun_fault_us * 1000, cfg->overrun_max_consecutive);
    mw_safety_workspace_init(&r->safety, r->exp.workspace_m);
    /* devices: amplifier lines start disabled */
    /* law mode: the T the gate analysed, which the device's IDENT must repeat */
    if ((rc = r->be->open(&r->dev, r->law_mode ? &r->dev_cfg : cfg, msg, sizeof msg)) != MW_OK)
        goto refused;
    r->stage = ST_DEVICE;
    r->gops = r->hooks->gpio ? r->hooks->gpio : (cfg->gpio_chip[0] ? &mw_gpio_libgpiod : NULL);
    if (r->gops) {
        rc = r->gops->open(&r->gctx, cfg, msg, sizeof msg);
        if (rc != MW_OK) {
            r->gops = NULL;
            safe_stop(r);
            goto refused;
        }
        r->stage = ST_GPIO;
        if ((rc = r->gops->set_amp(r->gctx, 0)) != MW_OK) {
            snprintf(msg, sizeof msg, "gpio: cannot drive the amplifier line off: %s", mw_strerror(rc));
            safe_stop(r);
            goto refused;
        }
    }
    r->stage = ST_GPIO;
    /* law mode: the set the gate accepted (prepare), then the MODE */
    if (r->law_mode && (rc = mw_serial_law_start(r->dev, &r->lc, &r->dev_cfg, msg, sizeof msg)) != MW_OK) {
        safe_stop(r);
        goto refused;
    }
    /* the writer thread must not take the signals nor inherit SCHED_FIFO */
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &old);
    rc = mw_logger_start(r->lg, &r->ring, r->log_fd, r->T_sup);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc) {
        snprintf(msg, sizeof msg, "log %s: %s", cfg->log[0] ? cfg->log : "(none)", strerror(errno));
        rc = MW_EIO;
        safe_stop(r);
        goto refused;
    }
    r->stage = ST_LOGGER;
    /* 6. affinity and SCHED_FIFO for this (the loop) thread */
    mw_rt_sched(&r->rts, cfg->priority, cfg->cpu);
    if (cfg->require_rt && !r->rts.fifo) {
        snprintf(msg, sizeof msg, "--require-rt: %s", r->rts.warnings);
        rc = MW_EPERM;
        mw_logger_stop(r->lg, cfg->shutdown_timeout_ms);
        safe_stop(r);
        goto refused;
    }
    /* a replaced log goes under its name as the run starts: from the first
     * record on, a crash or a SIGKILL leaves it where it is looked for */
    if ((rc = mw_outfile_publish(&r->log_of, msg, sizeof msg)) != MW_OK) {
        mw_logger_stop(r->lg, cfg->shutdown_timeout_ms);
        safe_stop(r);
        goto refused;
    }
    if (r->rts.warnings[0])
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: running DEGRADED (no hard real-time): %s\n", r->rts.warnings);
    fflush(r->err);
    return 0;

refused:
    r->discard_files = 1;
    teardown(r);
    return refuse(r, rc, msg);
}

/* the cycle's log record */
static void fill_record(mw_log_record *rec, uint64_t k, int64_t t_ns, int64_t lat, const mw_sample *s,
                        double x, double F, double F_act, double M)
{
    rec->cycle = k;
    rec->t_ns = t_ns;
    rec->counts = s ? s->counts : 0;
    rec->seq = s ? s->seq : 0;
    rec->latency_ns = (int32_t)(lat > INT32_MAX ? INT32_MAX : lat);
    rec->x_m = x;
    rec->F_N = F;
    rec->F_act_N = F_act;
    rec->M = M;
}

/* a fault: zero force and amplifier off first, then the bookkeeping */
static int fault_stop(rtd *r, uint64_t k, int64_t t_detect, int code)
{
    safe_stop(r);
    r->res->fault_to_zero_ns = mw_now_ns() - t_detect;
    r->res->fault_cycle = k;
    r->res->fault = code;
    r->res->stop = MW_STOP_FAULT;
    return code;
}

/* read and check: the wake-up, the e-stop, the device's sample and its frame
 * checks, the log writer; MW_OK or the fault */
static int read_checked(rtd *r, int64_t lat, int *late, mw_sample *s)
{
    int rc = mw_safety_latency(&r->safety, lat, late);
    if (rc == MW_OK && r->gops)
        rc = (rc = r->gops->estop(r->gctx)) > 0 ? MW_ESTOP : rc;
    if (rc == MW_OK)
        rc = r->be->read_counts(r->dev, s);
    if (rc == MW_OK)
        rc = mw_safety_frame(&r->safety, s, r->amp_on);
    if (rc == MW_OK && r->log_fd >= 0 && mw_logger_error(r->lg))
        rc = MW_EIO;
    return rc;
}

/* the instability detector on this sample, the sweep's and the live loop's
 * (monitor.h): MW_EUNSTABLE when either calls it unstable. law: the host's
 * law on this sample, whose stored energy (a coupling's spring and proxy)
 * the energy rule takes; NULL for the device's law (law mode: records may be
 * decimated), whose wall spring the configuration gives */
static int watch(rtd *r, const mw_law *law, uint64_t k, double x, double F, int sat)
{
    mw_unstable_why why = MW_WHY_NONE;
    mw_exp_observe(&r->exp, k, x, F, sat);
    if (r->cfg->monitor)
        why = law ? mw_watch_step_stored(&r->watch, x, F, sat, mw_law_stored_energy(law))
                  : mw_watch_step(&r->watch, x, F, sat);
    if (why == MW_WHY_NONE && !r->exp.unstable)
        return MW_OK;
    r->res->unstable_why = r->exp.unstable ? (int)r->exp.why : (int)why;
    return MW_EUNSTABLE;
}

/* the amplifier, once valid_frames frames have passed every check */
static int enable_when_ready(rtd *r)
{
    int rc = MW_OK;
    if (r->amp_on || r->exp.finished || r->valid < (uint64_t)r->cfg->valid_frames)
        return MW_OK;
    if (!r->gops || (rc = r->gops->set_amp(r->gctx, 1)) == MW_OK)
        r->amp_on = r->amp_ever_on = 1;
    else
        r->fault_src = "GPIO amplifier enable line: write failed";
    return rc;
}

/* law mode, one wake-up: every TELEMETRY record received since the last
 * (read_counts gives them in order) through the frame checks, the device's
 * status, the workspace, the force limit and the instability monitor, one log
 * row each (MW_REC_DEVICE: the force is the device's); then one OUT frame, the
 * amplifier permission and the exogenous force. A record not new (none came
 * within serial.wait_us) is a repeat, counted, not logged. MW_OK, 1 or the
 * fault, as cycle(). */
static int law_cycle(rtd *r, uint64_t k, int64_t t_now, int64_t lat)
{
    mw_log_record rec;
    mw_sample s;
    int late = 0, rc, n = 0, fresh = 0, set_M = 0;
    double exo = r->exo_sent, M_new = 0.0;
    const mw_rt_config *cfg = r->cfg;

    do {
        const mw_link_telem *t;
        double x, F, F_act;
        int sat, amp_seen;
        /* as read_checked, with the device's amplifier state allowed to lag */
        rc = n == 0 ? mw_safety_latency(&r->safety, lat, &late) : MW_OK;
        if (rc == MW_OK && n == 0 && r->gops)
            rc = (rc = r->gops->estop(r->gctx)) > 0 ? MW_ESTOP : rc;
        if (rc == MW_OK)
            rc = r->be->read_counts(r->dev, &s);
        if (rc == MW_OK) {
            /* the device reports its output off until our permission reached it */
            amp_seen = r->amp_on && ((s.flags & MW_SAMPLE_AMP_ENABLED) || r->since_enable >= LAW_AMP_LAG_RECORDS);
            rc = mw_safety_frame(&r->safety, &s, amp_seen);
        }
        if (rc == MW_OK && n == 0 && r->log_fd >= 0 && mw_logger_error(r->lg))
            rc = MW_EIO;
        rec.flags = (n == 0 && late) ? MW_REC_OVERRUN : 0;
        n++;
        if (rc != MW_OK) {
            fault_stop(r, k, t_now, rc);
            fill_record(&rec, k, t_now - r->t_start, lat, NULL, NAN, 0.0, 0.0, r->law.M);
            rec.flags |= MW_REC_FAULT | MW_REC_DEVICE;
            mw_ring_push(&r->ring, &rec);
            return rc;
        }
        if (r->safety.repeated)
            break;                       /* nothing new this period */
        fresh++;
        t = mw_serial_telem(r->dev);
        x = (double)s.counts * r->dev_params.delta;
        if (r->valid++ == 0)
            r->ws_start = s.counts;
        F_act = (double)t->force_un * 1e-6;
        /* the law's share (eq. 40 sign: F_act = -F + exo), with the exogenous
         * force of the OUT frame the device says it added (a late frame's
         * record still carries the one before), in its micro-newtons */
        F = (double)(r->exo_un[t->out_seq % LAW_EXO_RING] - t->force_un) * 1e-6;
        sat = (t->law_status & MW_LAW_SATURATED) != 0;
        if (t->law_status & MW_LAW_FAULT) {
            rc = MW_EFAULT;
            r->fault_src = "the device's law latched a fault (TELEMETRY law_status)";
        } else if ((cfg->serial_x_min != 0.0 || cfg->serial_x_max != 0.0) &&
                   ((double)(t->counts_min - r->ws_start) * r->dev_params.delta < cfg->serial_x_min ||
                    (double)(t->counts_max - r->ws_start) * r->dev_params.delta > cfg->serial_x_max)) {
            rc = MW_ERANGE;
            r->fault_src = "workspace: the records' counts left serial.x_min..x_max about the first record";
        }
        if (rc == MW_OK)
            rc = mw_safety_workspace(&r->safety, x);
        if (rc == MW_OK)
            rc = mw_safety_force(&r->safety, F_act);
        if (rc == MW_OK)
            rc = watch(r, NULL, r->k_rec, x, F, sat);
        exo = mw_exp_step(&r->exp, r->k_rec, x, &set_M, &M_new);
        r->k_rec++;
        if (rc == MW_OK && !r->amp_on) {
            rc = enable_when_ready(r);
            r->since_enable = 0;
        } else if (r->amp_on) {
            r->since_enable++;
        }
        if (rc != MW_OK)
            fault_stop(r, k, t_now, rc);
        /* the row's cycle is the device's record number (k / decim): t = cycle
         * decim T is device time, and a lost record is a gap */
        /* F_e is the device's force in that period, a faulting one's too (the
         * zero command reaches it after) */
        fill_record(&rec, t->decim ? t->k / t->decim : t->k, t_now - r->t_start, lat, &s, x, F, F_act,
                    r->law.M);
        rec.flags |= MW_REC_DEVICE | (r->amp_on ? MW_REC_AMP : 0) | (sat ? MW_REC_SATURATED : 0) |
                     (r->exo_sent != 0.0 ? MW_REC_EXCITE : 0) | (rc != MW_OK ? MW_REC_FAULT : 0);
        mw_ring_push(&r->ring, &rec);
        if (rc != MW_OK)
            return rc;
    } while (n < LAW_RECORDS_PER_CYCLE && mw_serial_pending(r->dev) > 0);
    /* the OUT frame: the permission, and the exogenous force added on the
     * device; one per wake-up that brought records (link.h: at most one per
     * record), so that a slow device is not flooded with frames it must parse */
    if (r->exp.finished) {
        safe_stop(r);
    } else if (fresh > 0) {
        r->exo_sent = r->amp_on ? exo : 0.0;
        if ((rc = r->be->write_force(r->dev, r->exo_sent, r->amp_on)) != MW_OK)
            return fault_stop(r, k, mw_now_ns(), rc);
        /* as serial_write puts it in the frame */
        r->exo_un[mw_serial_out_seq(r->dev) % LAW_EXO_RING] = r->amp_on ? mw_force_to_un(r->exo_sent) : 0;
    }
    if (r->gops && r->cfg->strobe_line >= 0)
        r->gops->strobe(r->gctx, r->strobe ^= 1);
    r->res->last_F_act = r->amp_on ? (double)mw_serial_telem(r->dev)->force_un * 1e-6 : 0.0;
    return r->exp.finished ? 1 : MW_OK;
}

/* one period: read -> check -> law -> write -> log. Returns MW_OK to go on,
 * 1 when the experiment ended, or the fault code (force already zeroed). */
static int cycle(rtd *r, uint64_t k, int64_t t_now, int64_t lat)
{
    mw_log_record rec;
    mw_sample s;
    int late = 0, set_M = 0, sat, rc;
    double x, F, F_act, exo, M_new = 0.0;

    if (r->law_mode)
        return law_cycle(r, k, t_now, lat);
    /* read, check */
    rc = read_checked(r, lat, &late, &s);
    rec.flags = late ? MW_REC_OVERRUN : 0;
    if (rc != MW_OK) {
        fault_stop(r, k, t_now, rc);
        fill_record(&rec, k, t_now - r->t_start, lat, NULL, NAN, 0.0, 0.0, r->law.M);
        rec.flags |= MW_REC_FAULT;
        mw_ring_push(&r->ring, &rec);
        return rc;
    }
    /* law */
    x = (double)s.counts * r->dev_params.delta;
    if (r->valid++ == 0)
        mw_law_reset(&r->law, x);   /* first valid frame: zero force at the current position */
    exo = mw_exp_step(&r->exp, k, x, &set_M, &M_new);
    if (set_M) {
        mw_law_set_M(&r->law, M_new, NULL);
        mw_watch_set_noise(&r->watch, r->dev_params.delta * (fabs(M_new) * r->l1_M + r->l1_wall));
    }
    /* a repeated frame carries no new sample: hold the last force (ZOH) */
    F = r->safety.repeated ? r->F_prev : mw_law_step(&r->law, x);
    r->F_prev = F;
    sat = (mw_law_status(&r->law) & MW_LAW_SATURATED) != 0;
    rc = (mw_law_status(&r->law) & MW_LAW_FAULT) ? MW_EFAULT : MW_OK;
    rc = rc == MW_OK ? mw_safety_workspace(&r->safety, x) : rc;
    if (rc == MW_OK && !r->safety.repeated)
        rc = watch(r, &r->law, k, x, F, sat);
    if (rc == MW_OK)
        rc = enable_when_ready(r);
    F_act = r->amp_on ? -F + exo : 0.0;   /* eq. 40 sign: F_act = -F */
    if (rc == MW_OK)
        rc = mw_safety_force(&r->safety, F_act);
    /* write */
    if (rc != MW_OK) {
        fault_stop(r, k, t_now, rc);
        F_act = 0.0;
    } else if (r->exp.finished) {
        safe_stop(r);
        F_act = 0.0;
    } else if ((rc = r->be->write_force(r->dev, F_act, r->amp_on)) != MW_OK) {
        fault_stop(r, k, mw_now_ns(), rc);
    }
    if (r->gops && r->cfg->strobe_line >= 0)
        r->gops->strobe(r->gctx, r->strobe ^= 1);
    /* log */
    fill_record(&rec, k, t_now - r->t_start, lat, &s, x, F, F_act, r->law.M);
    rec.flags |= (r->amp_on ? MW_REC_AMP : 0) | (sat ? MW_REC_SATURATED : 0) |
                 (exo != 0.0 ? MW_REC_EXCITE : 0) | (rc != MW_OK ? MW_REC_FAULT : 0);
    mw_ring_push(&r->ring, &rec);
    r->res->last_F_act = F_act;
    return rc != MW_OK ? rc : r->exp.finished ? 1 : MW_OK;
}

/* 7. the loop: clock_nanosleep(TIMER_ABSTIME) one period at a time */
static void loop(rtd *r)
{
    mw_rtd_result *res = r->res;
    struct timespec next, now;
    uint64_t k, n = r->cfg->duration_s > 0 ? (uint64_t)(r->cfg->duration_s / (r->cfg->period_us * 1e-6) + 0.5)
                                           : UINT64_MAX;
    int rc;

    r->period_ns = (int64_t)r->cfg->period_us * 1000;
    clock_gettime(CLOCK_MONOTONIC, &next);
    ts_add_ns(&next, r->period_ns);
    r->t_start = ts_ns(&next);
    res->stop = MW_STOP_DURATION;
    for (k = 0; k < n; k++) {
        int64_t t_now;
        if (stop_requested(r)) {
            res->stop = MW_STOP_SIGNAL;
            break;
        }
        while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL)) == EINTR &&
               !stop_requested(r))
            ;
        if (rc == EINTR) {       /* a signal asked to stop during the sleep */
            res->stop = MW_STOP_SIGNAL;
            break;
        }
        clock_gettime(CLOCK_MONOTONIC, &now);
        t_now = ts_ns(&now);
        mw_hist_add(&r->hist, t_now - ts_ns(&next), k);
        rc = cycle(r, k, t_now, t_now - ts_ns(&next));
        if (rc != MW_OK) {
            if (rc == 1)
                res->stop = MW_STOP_EXPERIMENT;
            k++;
            break;
        }
        /* advance; skip forward over missed periods (cyclictest) */
        ts_add_ns(&next, r->period_ns);
        while (ts_ns(&next) < t_now)
            ts_add_ns(&next, r->period_ns);
    }
    res->cycles = k;
    if (res->stop == MW_STOP_SIGNAL || res->stop == MW_STOP_DURATION) {
        safe_stop(r);            /* 8. orderly stop: zero force, amplifier off */
        res->last_F_act = 0.0;
    }
    res->amp_on_at_exit = r->amp_on;
}

/* the truth about the last safe_stop, for the exit message */
static void say_safe(const rtd *r, char *buf, size_t len)
{
    unsigned done = r->res->safe;
    const char *be = mw_error_name(r->stop_be_rc), *gp = mw_error_name(r->stop_gpio_rc);
    if (done == (MW_SAFE_FORCE_ZERO | MW_SAFE_AMP_LINE))
        snprintf(buf, len, "force zeroed, amplifier off");
    else if (done == MW_SAFE_FORCE_ZERO)
        snprintf(buf, len, "force zeroed and amplifier disabled on the device, but the GPIO amplifier "
                 "line did NOT switch off (%s)", gp);
    else if (done == MW_SAFE_AMP_LINE && r->gops)
        snprintf(buf, len, "zero-force command NOT delivered (%s); GPIO amplifier line off", be);
    else if (done == MW_SAFE_AMP_LINE)
        snprintf(buf, len, "zero-force, amplifier-off command NOT delivered (%s) and no GPIO amplifier "
                 "line configured: only the device watchdog can stop the output", be);
    else
        snprintf(buf, len, "zero-force command NOT delivered (%s) and the GPIO amplifier line did NOT "
                 "switch off (%s): only the device watchdog can stop the output", be, gp);
}

/* the one-line exit message and the exit code */
static void conclude(rtd *r)
{
    mw_rtd_result *res = r->res;
    char safe[256], why[200];
    say_safe(r, safe, sizeof safe);
    res->frames_lost = r->safety.frame.lost;
    res->frames_repeated = r->safety.frame.repeats;
    if (r->law_mode && r->dev) {
        const mw_link_param *p = mw_serial_param(r->dev);
        res->device_T_us = mw_serial_ident(r->dev)->law_period_us;
        res->set_id = p->set_id;
        res->set_crc = p->set_crc;
        res->telem_records = r->k_rec;
        res->telem_lost = r->safety.frame.lost;
        res->telem_queue_dropped = mw_serial_dropped(r->dev);
    }
    res->stop_complete = res->safe == (MW_SAFE_FORCE_ZERO | MW_SAFE_AMP_LINE);
    if (r->exp.mode == MW_EXP_SWEEP) {
        res->sweep_unstable = res->fault == MW_EUNSTABLE;
        res->sweep_M = res->sweep_unstable ? r->exp.M : r->exp.M_last_stable;
    }
    if (res->fault == MW_ESTOP && !r->amp_ever_on) {
        /* e-stop asserted at start: refused, the amplifier was never enabled */
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: refused: emergency stop asserted at start (cycle %llu): release it before "
                 "starting; the amplifier was never enabled; %s", (unsigned long long)res->fault_cycle, safe);
        res->exit_code = 2;
        return;
    }
    if (res->fault == MW_EUNSTABLE && r->exp.mode == MW_EXP_SWEEP) {
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: M-sweep: unstable at M = %.6g kg (%s; last stable M = %.6g kg, predicted "
                 "range [%.6g, %.6g] kg) at cycle %llu; %s", r->exp.M,
                 mw_unstable_why_name((mw_unstable_why)res->unstable_why), r->exp.M_last_stable,
                 r->pf.M_min, r->pf.M_max, (unsigned long long)res->fault_cycle, safe);
    } else if (res->fault == MW_EUNSTABLE) {
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: fault: loop unstable (%s: %s) at cycle %llu, M = %g kg; %s",
                 mw_error_name(res->fault), mw_unstable_why_name((mw_unstable_why)res->unstable_why),
                 (unsigned long long)res->fault_cycle, r->law.M, safe);
    } else if (res->fault == MW_EIO && res->log_errno) {
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: fault: log %s: write failed: %s at cycle %llu; %s; %llu records lost",
                 r->cfg->log, strerror(res->log_errno), (unsigned long long)res->fault_cycle, safe,
                 (unsigned long long)res->log_lost);
    } else if (res->fault) {
        const char *be_err = r->be->last_error(r->dev);
        int be_said = strcmp(be_err, "no error") != 0 && !r->fault_src;
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: fault: %s (%s%s%s) at cycle %llu; %s",
                 r->fault_src ? r->fault_src : mw_safety_reason(&r->safety, res->fault, why, sizeof why),
                 mw_error_name(res->fault), be_said ? "; " : "",
                 be_said ? be_err : "", (unsigned long long)res->fault_cycle, safe);
    } else if (r->exp.mode == MW_EXP_SWEEP && res->stop == MW_STOP_EXPERIMENT) {
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: M-sweep: no instability up to M = %.6g kg (%d steps)",
                 r->exp.M_last_stable, r->exp.steps);
    } else {
        snprintf(res->message, sizeof res->message, "mwidth-rtd: stopped (%s) after %llu cycles%s%s",
                 res->stop == MW_STOP_SIGNAL ? "signal" : res->stop == MW_STOP_EXPERIMENT ?
                 "experiment finished" : "duration", (unsigned long long)res->cycles,
                 res->stop_complete ? "" : "; WARNING: ", res->stop_complete ? "" : safe);
    }
    res->exit_code = res->fault ? 1 : 0;
}

static void report(rtd *r)
{
    mw_rtd_result *res = r->res;
    mw_report rep;
    int e;
    res->overruns = r->safety.overruns;
    res->p50_us = mw_hist_percentile_us(&r->hist, 0.5);
    res->p99_us = mw_hist_percentile_us(&r->hist, 0.99);
    res->p999_us = mw_hist_percentile_us(&r->hist, 0.999);
    res->max_ns = r->hist.max_ns;
    mw_say(r->err, res->exit_code ? MW_PRI_ERR : MW_PRI_INFO, "%s\n", res->message);
    if (res->log_dropped)
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: %llu log records dropped (disk too slow)\n",
                (unsigned long long)res->log_dropped);
    if (res->log_lost && !res->log_errno)
        mw_say(r->err, MW_PRI_WARNING, "mwidth-rtd: warning: %llu log records lost (writer did not finish within %d ms)\n",
                (unsigned long long)res->log_lost, r->cfg->shutdown_timeout_ms);
    rep.cfg = r->cfg;
    rep.res = res;
    rep.hist = &r->hist;
    rep.rts = &r->rts;
    rep.backend = r->be->name;
    rep.M = r->law.M;
    rep.histogram_rows = r->hooks->histogram_rows;
    mw_report_text(&rep, r->out);
    if (r->hooks->json) {
        /* written whole, on disk, then renamed over an old file (--overwrite):
         * a reader finds the old summary or the new one, never half of one */
        char why[300];
        FILE *jf = r->json_fd == STDOUT_FILENO ? r->out : fdopen(r->json_fd, "w");
        e = jf ? mw_report_json(&rep, jf) : errno;
        if (jf && jf != r->out && !e && fsync(fileno(jf)) != 0)
            e = errno ? errno : EIO;
        if (jf && jf != r->out && fclose(jf) != 0 && !e)
            e = errno ? errno : EIO;
        if (jf && jf != r->out)
            r->json_fd = -1;        /* closed with its FILE */
        snprintf(why, sizeof why, "%s", e ? strerror(e) : "");
        if (!e && mw_outfile_publish(&r->json_of, why, sizeof why) != MW_OK)
            e = EIO;
        if (e) {                    /* an output the caller asked for is missing: exit 1 */
            mw_say(r->err, MW_PRI_ERR, "mwidth-rtd: error: --json %s: %s\n", r->hooks->json, why);
            mw_outfile_close(&r->json_of, r->json_fd < 0, 1);
            if (res->exit_code == 0)
                res->exit_code = 1;
        }
    }
}

int mw_rtd_run(const mw_rt_config *cfg, const mw_rtd_hooks *hooks, mw_rtd_result *res)
{
    rtd r;
    int rc;

    memset(res, 0, sizeof *res);
    memset(&r, 0, sizeof r);
    r.cfg = cfg;
    r.hooks = hooks;
    r.res = res;
    r.out = hooks->out ? hooks->out : stdout;
    r.err = hooks->err ? hooks->err : stderr;
    r.log_fd = r.json_fd = -1;
    mw_outfile_init(&r.log_of);
    mw_outfile_init(&r.json_of);

    if ((rc = prepare(&r)) != 0) {
        mw_exp_release(&r.exp);
        return rc;
    }
    if (hooks->dry_run) {
        const char *verdict = r.pf.stable_ok ? "OK" : "UNSAFE (forced)";
        fprintf(r.out, "# verdict: %s\n", verdict);
        snprintf(res->message, sizeof res->message, "dry run");
        rc = dry_json(&r, verdict);     /* --json: the file the caller asked for, or exit 1 */
        mw_exp_release(&r.exp);
        return rc;
    }
    if ((rc = setup(&r)) != 0)
        return rc;
    mw_notify("READY=1\nSTATUS=rendering: preflight passed, device open");
    loop(&r);
    mw_notify("STOPPING=1");
    mw_rt_teardown(&r.rts);     /* 8. back to SCHED_OTHER before anything is printed */
    /* the writer: drain within the deadline; what it did not write is lost.
     * A writer stuck on a stalled stdout pipe means the summary would block
     * there too: stdout becomes non-blocking, so it fails instead. */
    if (mw_logger_stop(r.lg, cfg->shutdown_timeout_ms) == ETIMEDOUT && r.log_fd == STDOUT_FILENO)
        fcntl(STDOUT_FILENO, F_SETFL, fcntl(STDOUT_FILENO, F_GETFL) | O_NONBLOCK);
    res->log_written = r.lg->written;
    res->log_dropped = mw_ring_dropped(&r.ring);
    res->log_lost = r.ring.head - r.lg->written;
    res->log_max_used = r.lg->max_used;
    res->log_errno = mw_logger_error(r.lg);
    if (res->log_errno && !res->fault) {
        res->fault = MW_EIO;    /* the last records failed after the loop ended */
        res->fault_cycle = res->cycles;
    }
    conclude(&r);
    report(&r);
    teardown(&r);
    return res->exit_code;
}
