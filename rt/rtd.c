/* rtd.c: the daemon core (rtd.h), following cyclictest's structure: validate,
 * lock memory, hold /dev/cpu_dma_latency, allocate and touch every buffer,
 * start the writer thread, then affinity + SCHED_FIFO and the
 * clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) loop. Inside the loop: no
 * allocation, no blocking call except the backend's bounded transfer, no
 * printing. On any fault the first action is zero force with the amplifier
 * disabled (backend, then GPIO line), the message is formatted afterwards. */
#include "rtd.h"
#include "experiment.h"
#include "hist.h"
#include "logger.h"
#include "preflight.h"
#include "ring.h"
#include "rtsys.h"
#include "safety.h"
#include "mwidth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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

static int refuse(mw_rtd_result *res, FILE *err, int code, const char *msg)
{
    res->exit_code = 2;
    res->fault = code;
    snprintf(res->message, sizeof res->message, "mwidth-rtd: refused: %s", msg);
    fprintf(err, "%s\n", res->message);
    return 2;
}

typedef struct loop_ctx {
    const mw_rt_config *cfg;
    const struct mw_backend *be;
    mw_dev *dev;
    const mw_gpio_ops *gops;
    void *gctx;
    mw_law law;
    mw_safety safety;
    mw_exp exp;
    mw_hist hist;
    mw_ring ring;
    double delta;
    int amp_on;
    int amp_ever_on;              /* the amplifier was enabled at least once */
    const char *fault_src;        /* a fault outside the frame checks: what failed */
    int stop_be_rc, stop_gpio_rc; /* the last safe_stop's two results */
    int64_t t_stopped;            /* when it returned [ns, CLOCK_MONOTONIC] */
} loop_ctx;

/* what safe_stop achieved */
enum { MW_STOP_FORCE_ZEROED = 1,  /* the backend took the zero-force, amplifier-off command */
       MW_STOP_AMP_LINE_OFF = 2   /* the GPIO enable line is off, or there is none */ };

/* zero force and amplifier off, backend first, then the GPIO enable line;
 * both are tried whatever the first returns */
static unsigned safe_stop(loop_ctx *c)
{
    unsigned done = 0;
    c->stop_be_rc = c->be->write_force(c->dev, 0.0, 0);
    c->stop_gpio_rc = c->gops ? c->gops->set_amp(c->gctx, 0) : MW_OK;
    c->amp_on = 0;
    c->t_stopped = mw_now_ns();
    if (c->stop_be_rc == MW_OK)
        done |= MW_STOP_FORCE_ZEROED;
    if (c->stop_gpio_rc == MW_OK)
        done |= MW_STOP_AMP_LINE_OFF;
    return done;
}

/* the truth about the last safe_stop, for the exit message */
static void stop_text(const loop_ctx *c, unsigned done, char *buf, size_t len)
{
    const char *be = mw_error_name(c->stop_be_rc), *gp = mw_error_name(c->stop_gpio_rc);
    if (done == (MW_STOP_FORCE_ZEROED | MW_STOP_AMP_LINE_OFF))
        snprintf(buf, len, "force zeroed, amplifier off");
    else if (done == MW_STOP_FORCE_ZEROED)
        snprintf(buf, len, "force zeroed and amplifier disabled on the device, but the GPIO amplifier "
                 "line did NOT switch off (%s)", gp);
    else if (done == MW_STOP_AMP_LINE_OFF && c->gops)
        snprintf(buf, len, "zero-force command NOT delivered (%s); GPIO amplifier line off", be);
    else if (done == MW_STOP_AMP_LINE_OFF)
        snprintf(buf, len, "zero-force, amplifier-off command NOT delivered (%s) and no GPIO amplifier "
                 "line configured: only the device watchdog can stop the output", be);
    else
        snprintf(buf, len, "zero-force command NOT delivered (%s) and the GPIO amplifier line did NOT "
                 "switch off (%s): only the device watchdog can stop the output", be, gp);
}

/* the summary as JSON, keys with units (cyclictest's --json layout: a header,
 * then the non-zero histogram bins) */
static void write_json(FILE *f, const mw_rt_config *cfg, const mw_rtd_result *res, const mw_hist *h,
                       const mw_rt_status *rts, const char *backend)
{
    int i, first = 1;
    fprintf(f, "{\n  \"file_version\": 1,\n  \"program\": \"mwidth-rtd\",\n");
    fprintf(f, "  \"return_code\": %d,\n  \"fault\": \"%s\",\n", res->exit_code,
            res->fault ? mw_error_name(res->fault) : "MW_OK");
    fprintf(f, "  \"realtime_kernel\": %s,\n  \"sched_fifo\": %s,\n  \"mlocked\": %s,\n",
            rts->preempt_rt ? "true" : "false", rts->fifo ? "true" : "false", rts->mlocked ? "true" : "false");
    fprintf(f, "  \"backend\": \"%s\",\n  \"period_us\": %d,\n  \"priority\": %d,\n  \"M_kg\": %.17g,\n",
            backend, cfg->period_us, cfg->priority, cfg->M);
    fprintf(f, "  \"cycles\": %llu,\n  \"overruns\": %llu,\n  \"frames_lost\": %llu,\n"
               "  \"log_written\": %llu,\n  \"log_dropped\": %llu,\n",
            (unsigned long long)res->cycles, (unsigned long long)res->overruns,
            (unsigned long long)res->frames_lost,
            (unsigned long long)res->log_written, (unsigned long long)res->log_dropped);
    fprintf(f, "  \"min_latency_us\": %.3f,\n  \"avg_latency_us\": %.3f,\n  \"max_latency_us\": %.3f,\n",
            h->count ? (double)h->min_ns / 1000.0 : 0.0, mw_hist_avg_us(h),
            h->count ? (double)h->max_ns / 1000.0 : 0.0);
    fprintf(f, "  \"p50_latency_us\": %d,\n  \"p99_latency_us\": %d,\n  \"p999_latency_us\": %d,\n",
            res->p50_us, res->p99_us, res->p999_us);
    fprintf(f, "  \"histogram_overflows\": %llu,\n  \"histogram_us\": {", (unsigned long long)h->overflow);
    for (i = 0; i < h->nbins; i++)
        if (h->bins[i]) {
            fprintf(f, "%s\"%d\": %llu", first ? "" : ", ", i, (unsigned long long)h->bins[i]);
            first = 0;
        }
    fprintf(f, "}\n}\n");
}

int mw_rtd_run(const mw_rt_config *cfg, const mw_rtd_hooks *hooks, mw_rtd_result *res)
{
    FILE *out = hooks->out ? hooks->out : stdout, *err = hooks->err ? hooks->err : stderr;
    char msg[400], line[160], stoptxt[200];
    loop_ctx c;
    mw_law_config lc;
    mw_param_error perr;
    mw_device dev;
    mw_preflight pf;
    mw_rt_status rts;
    mw_logger *lg = NULL;
    mw_log_record *storage = NULL;
    uint64_t *bins = NULL;
    uint64_t k, n_cycles, valid = 0;
    struct timespec next, now;
    int64_t period_ns = (int64_t)cfg->period_us * 1000, t_start, t_fault;
    int rc, fault = 0, strobe = 0, stop_reason = 0;
    unsigned stopped = 0;
    double M_gate, F_prev = 0.0;
    mw_frame_limits fl;

    memset(res, 0, sizeof *res);
    memset(&c, 0, sizeof c);
    c.cfg = cfg;
    c.be = hooks->backend ? hooks->backend : mw_backend_for(cfg->backend);
    if (!c.be) {
        snprintf(msg, sizeof msg, "daemon.backend: no backend with index %d in the registry", cfg->backend);
        return refuse(res, err, MW_EINVAL, msg);
    }

    /* 1. validate */
    mw_rt_law_config(cfg, &lc);
    if (mw_law_init(&c.law, &lc, &perr)) {
        mw_param_error_format(&perr, line, sizeof line);
        snprintf(msg, sizeof msg, "law.%s", line);
        return refuse(res, err, MW_EINVAL, msg);
    }
    if (mw_rt_device(cfg, &dev, msg, sizeof msg))
        return refuse(res, err, MW_EINVAL, msg);
    c.delta = dev.delta;
    fl.v_max_m_s = cfg->v_max;
    fl.T_s = lc.T;
    fl.delta_m = dev.delta;
    fl.stale_frames = cfg->stale_frames;
    fl.max_lost = cfg->max_lost_frames;
    fl.dt_tol_us = (uint32_t)cfg->frame_dt_tol_us;
    fl.caps = c.be->caps;
    if (mw_safety_frame_init(&c.safety, &fl, msg, sizeof msg))
        return refuse(res, err, MW_EINVAL, msg);
    if (mw_exp_init(&c.exp, cfg, &lc, dev.delta, msg, sizeof msg))
        return refuse(res, err, MW_EINVAL, msg);
    M_gate = cfg->experiment == MW_EXP_SWEEP ? cfg->sweep_M_start : cfg->M;
    rc = mw_preflight_run(cfg, M_gate, &pf, msg, sizeof msg);
    if (rc)
        return refuse(res, err, rc, msg);
    if (hooks->dry_run) {
        fprintf(out, "# effective configuration\n");
        mw_rt_config_print(cfg, out);
        fprintf(out, "\n");
    }
    mw_preflight_print(&pf, hooks->dry_run ? out : err);
    if (cfg->experiment == MW_EXP_SWEEP)
        fprintf(hooks->dry_run ? out : err,
                "# preflight: M-sweep %g -> %g kg; predicted stable range [%.6g, %.6g] kg\n",
                cfg->sweep_M_start, cfg->sweep_M_stop, pf.M_min, pf.M_max);
    if (!pf.noise_ok)
        fprintf(err, "mwidth-rtd: warning: |M| = %g kg exceeds the noise-free bound %g kg of eq. 37: "
                     "quantization limit cycles are possible\n", fabs(M_gate), pf.M_noise_free);
    if (!pf.stable_ok) {
        if (!cfg->force_unsafe) {
            snprintf(msg, sizeof msg, "M = %g kg is outside the allowed range [%g, %g] kg "
                     "(stability over envs %.120s, margin %g); --force-unsafe overrides",
                     M_gate, pf.M_lo, pf.M_hi, cfg->envs, cfg->margin);
            if (hooks->dry_run)
                fprintf(out, "# verdict: REFUSE\n");
            return refuse(res, err, MW_ERANGE, msg);
        }
        fprintf(err, "mwidth-rtd: WARNING: --force-unsafe: M = %g kg is OUTSIDE the stable range "
                     "[%g, %g] kg; the device may oscillate\n", M_gate, pf.M_lo, pf.M_hi);
    }
    if (hooks->dry_run) {
        fprintf(out, "# verdict: %s\n", pf.stable_ok ? "OK" : "UNSAFE (forced)");
        res->exit_code = 0;
        snprintf(res->message, sizeof res->message, "dry run");
        return 0;
    }

    /* 2-3. lock memory, hold cpu_dma_latency */
    mw_rt_lock(&rts, cfg->dma_latency);
    if (cfg->require_rt && (!rts.preempt_rt || !rts.mlocked)) {
        mw_rt_teardown(&rts);
        snprintf(msg, sizeof msg, "--require-rt: %s", rts.warnings);
        return refuse(res, err, MW_EPERM, msg);
    }

    /* 5. allocate and touch buffers (locked by MCL_FUTURE) */
    bins = calloc((size_t)cfg->histogram_us, sizeof *bins);
    storage = calloc((size_t)cfg->ring_records, sizeof *storage);
    lg = calloc(1, sizeof *lg);
    if (!bins || !storage || !lg) {
        free(bins); free(storage); free(lg);
        mw_rt_teardown(&rts);
        return refuse(res, err, MW_ENOMEM, "out of memory for histogram/log ring");
    }
    memset(storage, 0, sizeof *storage * (size_t)cfg->ring_records);
    mw_hist_init(&c.hist, bins, cfg->histogram_us);
    mw_ring_init(&c.ring, storage, (size_t)cfg->ring_records);
    mw_safety_init(&c.safety, cfg->force_limit, (int64_t)cfg->overrun_us * 1000,
                   (int64_t)cfg->overrun_fault_us * 1000, cfg->overrun_max_consecutive);

    /* devices: amplifier lines start disabled */
    rc = c.be->open(&c.dev, cfg, msg, sizeof msg);
    if (rc) {
        free(bins); free(storage); free(lg);
        mw_rt_teardown(&rts);
        return refuse(res, err, rc, msg);
    }
    c.gops = hooks->gpio ? hooks->gpio : (cfg->gpio_chip[0] ? &mw_gpio_libgpiod : NULL);
    if (c.gops) {
        rc = c.gops->open(&c.gctx, cfg, msg, sizeof msg);
        if (rc == MW_OK)
            rc = c.gops->set_amp(c.gctx, 0);
        if (rc) {
            c.be->write_force(c.dev, 0.0, 0);
            c.be->close(c.dev);
            free(bins); free(storage); free(lg);
            mw_rt_teardown(&rts);
            return refuse(res, err, rc, msg);
        }
    }
    {   /* the writer thread must not take the signals nor inherit SCHED_FIFO */
        sigset_t all, old;
        sigfillset(&all);
        pthread_sigmask(SIG_BLOCK, &all, &old);
        rc = mw_logger_start(lg, &c.ring, cfg->log);
        pthread_sigmask(SIG_SETMASK, &old, NULL);
        if (rc) {
            snprintf(msg, sizeof msg, "log %s: %s", cfg->log, strerror(errno));
            safe_stop(&c);
            if (c.gops) c.gops->close(c.gctx);
            c.be->close(c.dev);
            free(bins); free(storage); free(lg);
            mw_rt_teardown(&rts);
            return refuse(res, err, MW_EIO, msg);
        }
    }
    /* 6. affinity and SCHED_FIFO for this (the loop) thread */
    mw_rt_sched(&rts, cfg->priority, cfg->cpu);
    if (cfg->require_rt && !rts.fifo) {
        mw_logger_stop(lg);
        safe_stop(&c);
        if (c.gops) c.gops->close(c.gctx);
        c.be->close(c.dev);
        free(bins); free(storage); free(lg);
        mw_rt_teardown(&rts);
        snprintf(msg, sizeof msg, "--require-rt: %s", rts.warnings);
        return refuse(res, err, MW_EPERM, msg);
    }
    if (rts.warnings[0])
        fprintf(err, "mwidth-rtd: warning: running DEGRADED (no hard real-time): %s\n", rts.warnings);
    fflush(err);

    /* 7. the loop */
    n_cycles = cfg->duration_s > 0 ? (uint64_t)(cfg->duration_s / lc.T + 0.5) : UINT64_MAX;
    clock_gettime(CLOCK_MONOTONIC, &next);
    ts_add_ns(&next, period_ns);
    t_start = ts_ns(&next);
    for (k = 0; k < n_cycles; k++) {
        mw_sample f;
        mw_log_record rec;
        int64_t lat, t_now;
        int late = 0, set_M = 0;
        double x, F = 0.0, F_act = 0.0, exo = 0.0, M_new = 0.0;

        if (hooks->stop && *hooks->stop) {
            stop_reason = 1;
            break;
        }
        while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL)) == EINTR &&
               !(hooks->stop && *hooks->stop))
            ;
        if (rc == EINTR) {       /* a signal asked to stop during the sleep */
            stop_reason = 1;
            break;
        }
        clock_gettime(CLOCK_MONOTONIC, &now);
        t_now = ts_ns(&now);
        lat = t_now - ts_ns(&next);
        mw_hist_add(&c.hist, lat, k);
        rec.flags = 0;
        if ((rc = mw_safety_latency(&c.safety, lat, &late)) != MW_OK)
            fault = rc;
        if (late)
            rec.flags |= MW_REC_OVERRUN;
        if (!fault && c.gops) {
            rc = c.gops->estop(c.gctx);
            if (rc)
                fault = rc > 0 ? MW_ESTOP : rc;
        }
        if (!fault && (rc = c.be->read_counts(c.dev, &f)) != MW_OK)
            fault = rc;
        if (!fault && (rc = mw_safety_frame(&c.safety, &f, c.amp_on)) != MW_OK)
            fault = rc;
        if (fault) {
            t_fault = t_now;
            stopped = safe_stop(&c);
            res->fault_to_zero_ns = c.t_stopped - t_fault;
            res->fault_cycle = k;
            rec.flags |= MW_REC_FAULT;
            rec.cycle = k; rec.t_ns = t_now - t_start; rec.counts = 0; rec.seq = 0;
            rec.latency_ns = (int32_t)(lat > INT32_MAX ? INT32_MAX : lat);
            rec.x_m = NAN; rec.F_N = 0; rec.F_act_N = 0; rec.M = c.law.M;
            mw_ring_push(&c.ring, &rec);
            break;
        }
        x = (double)f.counts * c.delta;
        if (valid == 0)
            mw_law_reset(&c.law, x);   /* first valid frame: zero force at the current position */
        valid++;
        exo = mw_exp_step(&c.exp, k, x, &set_M, &M_new);
        if (set_M)
            mw_law_set_M(&c.law, M_new, NULL);
        /* a repeated frame carries no new sample: hold the last force (ZOH) */
        F = c.safety.repeated ? F_prev : mw_law_step(&c.law, x);
        F_prev = F;
        if (mw_law_status(&c.law) & MW_LAW_FAULT)
            fault = MW_EFAULT;
        if (c.exp.finished)
            stop_reason = 2;
        if (!c.amp_on && !fault && !stop_reason && valid >= (uint64_t)cfg->valid_frames) {
            if (!c.gops || (rc = c.gops->set_amp(c.gctx, 1)) == MW_OK)
                c.amp_on = c.amp_ever_on = 1;
            else {
                fault = rc;
                c.fault_src = "GPIO amplifier enable line: write failed";
            }
        }
        F_act = c.amp_on ? -F + exo : 0.0;   /* eq. 40 sign: F_act = -F */
        if (!fault && (rc = mw_safety_force(&c.safety, F_act)) != MW_OK)
            fault = rc;
        if (fault || stop_reason == 2) {
            t_fault = t_now;
            stopped = safe_stop(&c);
            res->fault_to_zero_ns = c.t_stopped - t_fault;
            res->fault_cycle = k;
            F_act = 0.0;
        } else if ((rc = c.be->write_force(c.dev, F_act, c.amp_on)) != MW_OK) {
            fault = rc;
            t_fault = mw_now_ns();
            stopped = safe_stop(&c);
            res->fault_to_zero_ns = c.t_stopped - t_fault;
            res->fault_cycle = k;
        }
        if (c.gops && cfg->strobe_line >= 0)
            c.gops->strobe(c.gctx, strobe ^= 1);
        rec.cycle = k;
        rec.t_ns = t_now - t_start;
        rec.counts = f.counts;
        rec.seq = f.seq;
        rec.latency_ns = (int32_t)(lat > INT32_MAX ? INT32_MAX : lat);
        rec.x_m = x;
        rec.F_N = F;
        rec.F_act_N = F_act;
        rec.M = c.law.M;
        if (c.amp_on) rec.flags |= MW_REC_AMP;
        if (mw_law_status(&c.law) & MW_LAW_SATURATED) rec.flags |= MW_REC_SATURATED;
        if (exo != 0.0) rec.flags |= MW_REC_EXCITE;
        if (fault) rec.flags |= MW_REC_FAULT;
        mw_ring_push(&c.ring, &rec);
        res->last_F_act = F_act;
        if (fault || stop_reason)
            break;
        /* advance; skip forward over missed periods (cyclictest) */
        ts_add_ns(&next, period_ns);
        while (ts_ns(&next) < t_now)
            ts_add_ns(&next, period_ns);
    }
    /* cycles run: a stop request is seen at the top of cycle k, before its wake-up */
    res->cycles = k >= n_cycles ? n_cycles : stop_reason == 1 ? k : k + 1;
    if (stop_reason == 1 || k >= n_cycles)
        stopped = safe_stop(&c);   /* 8. orderly stop: zero force, amplifier off */
    res->amp_on_at_exit = c.amp_on;
    if (!fault && stop_reason != 2)
        res->last_F_act = 0.0;
    mw_rt_teardown(&rts);

    stop_text(&c, stopped, stoptxt, sizeof stoptxt);
    res->frames_lost = c.safety.frame.lost;
    res->stop_complete = stopped == (MW_STOP_FORCE_ZEROED | MW_STOP_AMP_LINE_OFF);
    if (fault == MW_ESTOP && !c.amp_ever_on) {
        /* e-stop asserted at start: refused, the amplifier was never enabled */
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: refused: emergency stop asserted at start (cycle %llu): release it before "
                 "starting; the amplifier was never enabled; %s", (unsigned long long)res->fault_cycle, stoptxt);
        res->fault = fault;
        res->exit_code = 2;
    } else if (fault) {
        const char *be_err = c.be->last_error(c.dev);
        int be_said = strcmp(be_err, "no error") != 0 && !c.fault_src;
        snprintf(res->message, sizeof res->message,
                 "mwidth-rtd: fault: %s (%s%s%s) at cycle %llu; %s",
                 c.fault_src ? c.fault_src : mw_safety_reason(&c.safety, fault, msg, sizeof msg),
                 mw_error_name(fault), be_said ? "; " : "", be_said ? be_err : "",
                 (unsigned long long)res->fault_cycle, stoptxt);
        res->fault = fault;
        res->exit_code = 1;
    } else if (stop_reason == 2 && c.exp.mode == MW_EXP_SWEEP) {
        res->sweep_unstable = c.exp.unstable;
        res->sweep_M = c.exp.unstable ? c.exp.M_unstable : c.exp.M_last_stable;
        if (c.exp.unstable)
            snprintf(res->message, sizeof res->message,
                     "mwidth-rtd: M-sweep: growing oscillation at M = %.6g kg (last stable M = %.6g kg, "
                     "predicted range [%.6g, %.6g] kg); force zeroed, amplifier off",
                     c.exp.M_unstable, c.exp.M_last_stable, pf.M_min, pf.M_max);
        else
            snprintf(res->message, sizeof res->message,
                     "mwidth-rtd: M-sweep: no instability up to M = %.6g kg (%d steps)",
                     c.exp.M_last_stable, c.exp.steps);
        res->exit_code = 0;
    } else {
        snprintf(res->message, sizeof res->message, "mwidth-rtd: stopped (%s) after %llu cycles%s%s",
                 stop_reason == 1 ? "signal" : stop_reason == 2 ? "experiment finished" : "duration",
                 (unsigned long long)res->cycles, res->stop_complete ? "" : "; WARNING: ",
                 res->stop_complete ? "" : stoptxt);
        res->exit_code = 0;
    }

    mw_logger_stop(lg);
    res->log_written = lg->written;
    res->log_dropped = mw_ring_dropped(&c.ring);
    res->log_max_used = lg->max_used;
    res->overruns = c.safety.overruns;
    res->p50_us = mw_hist_percentile_us(&c.hist, 0.5);
    res->p99_us = mw_hist_percentile_us(&c.hist, 0.99);
    res->p999_us = mw_hist_percentile_us(&c.hist, 0.999);
    res->max_ns = c.hist.max_ns;

    fprintf(err, "%s\n", res->message);
    fprintf(out, "# mwidth-rtd %s backend, T = %d us, M = %g kg, n = %d, f0 = %g Hz\n",
            c.be->name, cfg->period_us, c.law.M, cfg->n, cfg->f0);
    mw_hist_print(&c.hist, out, hooks->histogram_rows);
    fprintf(out, "# Overruns: %llu\n", (unsigned long long)res->overruns);
    fprintf(out, "# Frames: %llu lost, %llu repeated\n", (unsigned long long)res->frames_lost,
            (unsigned long long)c.safety.frame.repeats);
    fprintf(out, "# Log: %llu records written, %llu dropped, ring peak %zu of %d%s\n",
            (unsigned long long)res->log_written, (unsigned long long)res->log_dropped,
            res->log_max_used, cfg->ring_records, lg->io_error ? " (WRITE ERROR)" : "");
    if (res->log_dropped)
        fprintf(err, "mwidth-rtd: warning: %llu log records dropped (disk too slow)\n",
                (unsigned long long)res->log_dropped);
    fprintf(out, "# Exit: %d %s\n", res->exit_code, res->fault ? mw_error_name(res->fault) : "MW_OK");
    fflush(out);
    if (hooks->json) {
        FILE *jf = strcmp(hooks->json, "-") == 0 ? out : fopen(hooks->json, "w");
        if (jf) {
            write_json(jf, cfg, res, &c.hist, &rts, c.be->name);
            if (jf != out)
                fclose(jf);
            else
                fflush(out);
        } else {
            fprintf(err, "mwidth-rtd: warning: --json %s: %s\n", hooks->json, strerror(errno));
        }
    }

    if (c.gops)
        c.gops->close(c.gctx);
    c.be->close(c.dev);
    free(bins);
    free(storage);
    free(lg);
    return res->exit_code;
}
