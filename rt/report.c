/* SPDX-License-Identifier: BSD-3-Clause */
/* report.c: text and JSON summaries of a run (report.h). */
#include "report.h"
#include "preflight.h"
#include "mwidth.h"

#include <errno.h>
#include <math.h>

static int status(FILE *f)
{
    if (fflush(f) == 0 && !ferror(f))
        return 0;
    return errno ? errno : EIO;
}

int mw_report_text(const mw_report *r, FILE *out)
{
    const mw_rtd_result *res = r->res;
    const mw_rt_config *cfg = r->cfg;
    char filter[96], what[128];
    mw_renderer rd = { MW_RENDERER_DIRECT, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    rd.kind = cfg->renderer == MW_RENDERER_INDIRECT ? MW_RENDERER_INDIRECT : MW_RENDERER_DIRECT;
    rd.K = cfg->K;
    rd.B = cfg->B;
    rd.M = r->M;   /* the law's M at the end (a sweep's last step) */
    rd.Mp = cfg->Mp;
    rd.Kc = cfg->Kc;
    rd.Bc = cfg->Bc;
    fprintf(out, "# mwidth-rtd %s backend, T = %d us, %s, filter %s\n",
            r->backend, cfg->period_us, mw_rt_renderer_text(&rd, what, sizeof what),
            mw_rt_filter_text(cfg, filter, sizeof filter));
    mw_hist_print(r->hist, out, r->histogram_rows);
    fprintf(out, "# Overruns: %llu\n", (unsigned long long)res->overruns);
    fprintf(out, "# Frames: %llu lost, %llu repeated\n", (unsigned long long)res->frames_lost,
            (unsigned long long)res->frames_repeated);
    if (res->law_mode)
        fprintf(out, "# On-device law: device T = %lu us, set %u (CRC-32 0x%08lx), %llu TELEMETRY records, "
                "%llu lost (%llu by a full host queue)\n", (unsigned long)res->device_T_us, res->set_id,
                (unsigned long)res->set_crc, (unsigned long long)res->telem_records,
                (unsigned long long)res->telem_lost, (unsigned long long)res->telem_queue_dropped);
    fprintf(out, "# Log: %llu records written, %llu dropped, %llu lost, ring peak %zu of %d\n",
            (unsigned long long)res->log_written, (unsigned long long)res->log_dropped,
            (unsigned long long)res->log_lost, res->log_max_used, cfg->ring_records);
    if (cfg->experiment == MW_EXP_SWEEP) {
        if (res->sweep_unstable)
            fprintf(out, "# M-sweep: unstable at M = %.6g kg\n", res->sweep_M);
        else
            fprintf(out, "# M-sweep: no unstable M%s\n",
                    res->stop == MW_STOP_EXPERIMENT ? " in the swept range" : " before the run ended");
    }
    fprintf(out, "# Exit: %d %s\n", res->exit_code, res->fault ? mw_error_name(res->fault) : "MW_OK");
    return status(out);
}

static const char *stop_name(mw_rtd_stop s)
{
    switch (s) {
    case MW_STOP_SIGNAL:     return "signal";
    case MW_STOP_DURATION:   return "duration";
    case MW_STOP_EXPERIMENT: return "experiment";
    case MW_STOP_FAULT:      return "fault";
    default:                 return "none";
    }
}

/* "filter": {"kind": "butter", "order": 2, "f0": 25} as the law runs it; sos:
 * the rows b0 b1 b2 a0 a1 a2 of the filter (each divided by its a0) */
static void filter_json(const mw_rt_config *cfg, FILE *f)
{
    mw_law_config lc;
    char msg[200], v[32];
    int i, j;
    fprintf(f, "  \"filter\": {\"kind\": \"%s\", ", mw_filter_kind_name(cfg->filter));
    if (cfg->filter != MW_FILTER_SOS) {
        fprintf(f, "\"order\": %d, \"f0\": %s},\n", cfg->n, mw_rt_number_text(cfg->f0, v, sizeof v));
        return;
    }
    if (mw_rt_law_config(cfg, &lc, msg, sizeof msg) != MW_OK) {   /* not after mw_rt_config_finish */
        fprintf(f, "\"order\": null, \"sections\": null},\n");
        return;
    }
    fprintf(f, "\"order\": %d, \"sections\": [", lc.filter.order);
    for (i = 0; i < lc.filter.n_sections; i++)
        for (j = 0; j < 6; j++)
            fprintf(f, "%s%s%s", j ? ", " : i ? ", [" : "[", mw_rt_number_text(lc.filter.sos[i][j], v, sizeof v),
                    j == 5 ? "]" : "");
    fprintf(f, "]},\n");
}

/* "renderer": {"kind": "direct", "K": .., "B": .., "M": ..} or
 * {"kind": "indirect", "Mp": .., "Kc": .., "Bc": ..}: the law's renderer */
static void renderer_json(const mw_rt_config *cfg, double M, FILE *f)
{
    if (cfg->renderer == MW_RENDERER_INDIRECT)
        fprintf(f, "  \"renderer\": {\"kind\": \"indirect\", \"Mp\": %.17g, \"Kc\": %.17g, \"Bc\": %.17g},\n",
                cfg->Mp, cfg->Kc, cfg->Bc);
    else
        fprintf(f, "  \"renderer\": {\"kind\": \"direct\", \"K\": %.17g, \"B\": %.17g, \"M\": %.17g},\n",
                cfg->K, cfg->B, M);
}

/* cyclictest's --json layout: a header, then keys with units, then the
 * non-zero histogram bins */
int mw_report_json(const mw_report *r, FILE *f)
{
    const mw_rtd_result *res = r->res;
    const mw_rt_config *cfg = r->cfg;
    const mw_hist *h = r->hist;
    int i, first = 1;
    fprintf(f, "{\n  \"file_version\": 2,\n  \"program\": \"mwidth-rtd\",\n");
    fprintf(f, "  \"return_code\": %d,\n  \"stop\": \"%s\",\n  \"fault\": \"%s\",\n", res->exit_code,
            stop_name(res->stop), res->fault ? mw_error_name(res->fault) : "MW_OK");
    fprintf(f, "  \"message\": \"");
    for (i = 0; res->message[i]; i++) {
        char ch = res->message[i];
        if (ch == '"' || ch == '\\')
            fputc('\\', f);
        fputc((unsigned char)ch < 0x20 ? ' ' : ch, f);
    }
    fprintf(f, "\",\n");
    fprintf(f, "  \"force_zeroed\": %s,\n  \"amplifier_line_off\": %s,\n",
            res->safe & MW_SAFE_FORCE_ZERO ? "true" : "false", res->safe & MW_SAFE_AMP_LINE ? "true" : "false");
    fprintf(f, "  \"realtime_kernel\": %s,\n  \"sched_fifo\": %s,\n  \"mlocked\": %s,\n",
            r->rts->preempt_rt ? "true" : "false", r->rts->fifo ? "true" : "false",
            r->rts->mlocked ? "true" : "false");
    fprintf(f, "  \"backend\": \"%s\",\n  \"period_us\": %d,\n  \"priority\": %d,\n  \"M_kg\": %.17g,\n",
            r->backend, cfg->period_us, cfg->priority, r->M);   /* as the text: the law's M at the end */
    filter_json(cfg, f);
    renderer_json(cfg, r->M, f);
    fprintf(f, "  \"cycles\": %llu,\n  \"overruns\": %llu,\n  \"frames_lost\": %llu,\n  \"log_written\": %llu,\n"
               "  \"log_dropped\": %llu,\n  \"log_records_lost\": %llu,\n",
            (unsigned long long)res->cycles, (unsigned long long)res->overruns,
            (unsigned long long)res->frames_lost, (unsigned long long)res->log_written, (unsigned long long)res->log_dropped,
            (unsigned long long)res->log_lost);
    /* the mode; in law mode the device's T, the set it runs, the telemetry */
    if (res->law_mode)
        fprintf(f, "  \"mode\": \"law\",\n  \"device_T_us\": %lu,\n  \"set_id\": %u,\n  \"set_crc\": %lu,\n"
                   "  \"telemetry\": {\"records\": %llu, \"lost\": %llu, \"repeated\": %llu, \"queue_dropped\": %llu},\n",
                (unsigned long)res->device_T_us, res->set_id, (unsigned long)res->set_crc,
                (unsigned long long)res->telem_records, (unsigned long long)res->telem_lost,
                (unsigned long long)res->frames_repeated, (unsigned long long)res->telem_queue_dropped);
    else
        fprintf(f, "  \"mode\": \"io\",\n  \"device_T_us\": null,\n  \"set_id\": null,\n  \"set_crc\": null,\n"
                   "  \"telemetry\": null,\n");
    fprintf(f, "  \"monitor\": \"%s\",\n", cfg->monitor ? "on" : "off");
    fprintf(f, "  \"unstable_reason\": \"%s\",\n", mw_unstable_why_name((mw_unstable_why)res->unstable_why));
    if (res->sweep_unstable)
        fprintf(f, "  \"sweep_unstable_M_kg\": %.17g,\n", res->sweep_M);
    else
        fprintf(f, "  \"sweep_unstable_M_kg\": null,\n");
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
    return status(f);
}

/* a number, or null where it is none (NAN: an empty range, no noise bound) */
static const char *num(double v, char *buf, size_t len)
{
    if (v != v || v - v != 0.0)
        snprintf(buf, len, "null");
    else
        snprintf(buf, len, "%.17g", v);
    return buf;
}

int mw_report_dry_json(const mw_rt_config *cfg, const mw_preflight *pf, const char *backend,
                       const char *verdict, FILE *f)
{
    char a[32], b[32], c[32];
    fprintf(f, "{\n  \"file_version\": 2,\n  \"program\": \"mwidth-rtd\",\n  \"dry_run\": true,\n");
    fprintf(f, "  \"verdict\": \"%s\",\n  \"backend\": \"%s\",\n  \"period_us\": %d,\n  \"M_kg\": %.17g,\n",
            verdict, backend, cfg->period_us, pf->M);
    filter_json(cfg, f);
    renderer_json(cfg, cfg->M, f);
    fprintf(f, "  \"monitor\": \"%s\",\n", cfg->monitor ? "on" : "off");
    fprintf(f, "  \"preflight\": {\"param\": \"%s\", \"value\": %s, \"T_us\": %d, \"delay\": %d,\n",
            pf->param ? pf->param : "M", num(pf->M, a, sizeof a), pf->T_us, pf->delay);
    fprintf(f, "    \"stable_range\": [%s, %s], ", num(pf->M_min, a, sizeof a), num(pf->M_max, b, sizeof b));
    fprintf(f, "\"allowed\": [%s, %s], \"margin\": %.17g,\n", num(pf->M_lo, a, sizeof a), num(pf->M_hi, b, sizeof b),
            cfg->margin);
    fprintf(f, "    \"env_min\": \"%s\", \"env_max\": \"%s\",\n", pf->env_min, pf->env_max);
    fprintf(f, "    \"noise_free_M\": %s, \"noise_force_N\": %s, \"c_N\": %s,\n", num(pf->M_noise_free, a, sizeof a),
            num(pf->noise_force, b, sizeof b), num(pf->c, c, sizeof c));
    fprintf(f, "    \"stable\": %s, \"noise_free\": %s}\n}\n", pf->stable_ok ? "true" : "false",
            pf->noise_ok ? "true" : "false");
    return status(f);
}
