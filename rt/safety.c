/* SPDX-License-Identifier: BSD-3-Clause */
/* safety.c: per-cycle fault checks of mwidth-rtd (safety.h). */
#include "safety.h"
#include "mwidth/errors.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void mw_safety_init(mw_safety *s, double force_limit_N, int64_t overrun_ns,
                    int64_t overrun_fault_ns, int overrun_max_consecutive)
{
    s->force_limit_N = force_limit_N;
    s->overrun_ns = overrun_ns;
    s->overrun_fault_ns = overrun_fault_ns;
    s->overrun_max_consecutive = overrun_max_consecutive;
    s->repeated = 0;
    s->overrun_run = 0;
    s->overruns = 0;
    s->frame.fault = MW_FF_NONE;        /* no frame fault yet (mw_safety_reason reads it) */
    mw_safety_workspace_init(s, INFINITY);
}

/* ---- frame checks ------------------------------------------------------- */

int mw_safety_frame_init(mw_safety *s, const mw_frame_limits *lim, char *msg, size_t msglen)
{
    mw_frame_check *fc = &s->frame;
    double period_us = lim->T_s * 1e6, j;
    s->repeated = 0;
    memset(fc, 0, sizeof *fc);
    if (!(lim->T_s > 0) || !(lim->delta_m > 0) || !(lim->v_max_m_s > 0) || period_us > 1e9) {
        snprintf(msg, msglen, "frame check: T, delta and v_max must be positive");
        return MW_EINVAL;
    }
    if (lim->stale_frames < 1 || lim->max_lost < 0 || lim->max_lost > 32766) {
        snprintf(msg, msglen, "safety.stale_frames must be >= 1 and safety.max_lost_frames in [0, 32766]");
        return MW_EINVAL;
    }
    if ((double)lim->dt_tol_us * 2.0 >= period_us) {
        snprintf(msg, msglen, "safety.frame_dt_tol_us (%u us) must be below half the period T = %.0f us, "
                 "or a frame at twice the rate would pass", lim->dt_tol_us, period_us);
        return MW_EINVAL;
    }
    j = floor(lim->v_max_m_s * lim->T_s / lim->delta_m * (1.0 + 1e-12));   /* 2 m/s * 1 ms / 1 um is 2000, not 1999 */
    fc->jump_counts = j > 2e9 ? (int64_t)2000000000 : (int64_t)j;
    fc->stale_frames = lim->stale_frames;
    fc->max_lost = lim->max_lost;
    fc->period_us = (int64_t)(period_us + 0.5);
    fc->tol_us = lim->dt_tol_us;
    fc->caps = lim->caps;
    return MW_OK;
}

static int frame_fault(mw_frame_check *fc, int kind, int code, const mw_sample *x,
                       int64_t value, int64_t lo, int64_t hi)
{
    fc->fault = kind;
    fc->f_seq = x->seq;
    fc->f_last_seq = fc->last.seq;
    fc->f_value = value;
    fc->f_lo = lo;
    fc->f_hi = hi;
    return code;
}

static int same_frame(const mw_sample *a, const mw_sample *b)
{
    return a->seq == b->seq && a->counts == b->counts && a->t_us == b->t_us && a->flags == b->flags;
}

/* step 5 of safety.h; runs on every non-repeated frame, the first included */
static int check_amp(mw_frame_check *fc, const mw_sample *x, int amp_cmd)
{
    int on = (x->flags & MW_SAMPLE_AMP_ENABLED) != 0;
    if (!(fc->caps & MW_CAP_AMP_STATUS) || on == (amp_cmd != 0)) {
        fc->amp_mismatch_run = 0;
        return MW_OK;
    }
    if (++fc->amp_mismatch_run > 1)
        return frame_fault(fc, MW_FF_AMP, MW_ESTATE, x, on, amp_cmd != 0, fc->amp_mismatch_run);
    return MW_OK;
}

int mw_safety_frame(mw_safety *s, const mw_sample *x, int amp_cmd)
{
    mw_frame_check *fc = &s->frame;
    int64_t d = 1, periods, dc;
    int rc;
    s->repeated = 0;
    if (x->flags & MW_SAMPLE_ESTOP)
        return frame_fault(fc, MW_FF_ESTOP, MW_ESTOP, x, 0, 0, 0);
    if (x->flags & MW_SAMPLE_FAULT)
        return frame_fault(fc, MW_FF_DEVICE, MW_EIO, x, 0, 0, 0);
    if (!fc->have_frame) {
        if ((rc = check_amp(fc, x, amp_cmd)) != MW_OK)
            return rc;
        fc->have_frame = 1;
        fc->last = *x;
        fc->cycles = 0;
        return MW_OK;
    }
    fc->cycles++;
    if (fc->caps & MW_CAP_SEQ) {
        d = (uint16_t)(x->seq - fc->last.seq);
        if (d == 0) {
            if (!same_frame(x, &fc->last))
                return frame_fault(fc, MW_FF_REUSED, MW_ESTALE, x, 0, 0, 0);
            s->repeated = 1;
            fc->repeats++;
            if (++fc->stale_run >= fc->stale_frames)
                return frame_fault(fc, MW_FF_STALE, MW_ESTALE, x, fc->stale_run, 0, fc->stale_frames);
            return MW_OK;     /* repeated frame: the caller holds its last output */
        }
        if (d >= 32768) {     /* behind by 65536 - d, half the 16-bit space or less */
            uint32_t u = x->t_us - fc->last.t_us;
            int back = !(fc->caps & MW_CAP_TIME) || u == 0 || u > 0x7FFFFFFFu;
            return frame_fault(fc, back && (fc->caps & MW_CAP_TIME) ? MW_FF_REPLAY : MW_FF_REVERSAL,
                               MW_ESTALE, x, 65536 - d, 0, 0);
        }
        if (d > 1) {
            fc->lost += (uint64_t)(d - 1);
            if (d - 1 > fc->max_lost)
                return frame_fault(fc, MW_FF_LOST, MW_EIO, x, d - 1, 0, fc->max_lost);
        }
    }
    periods = d > fc->cycles ? d : fc->cycles;
    if (fc->caps & MW_CAP_TIME) {
        uint32_t u = x->t_us - fc->last.t_us;   /* modulo 2^32: the wrap is harmless */
        int64_t dt = u <= 0x7FFFFFFFu ? (int64_t)u : (int64_t)u - 4294967296LL;
        int64_t lo = d * fc->period_us, hi = periods * fc->period_us;
        if (dt <= 0 || dt > 2 * hi)
            return frame_fault(fc, MW_FF_TIME_JUMP, MW_EPROTO, x, dt, lo, hi);
        if (dt < lo - fc->tol_us)
            return frame_fault(fc, MW_FF_TOO_FAST, MW_EPROTO, x, dt, lo - fc->tol_us, hi + fc->tol_us);
        if (dt > hi + fc->tol_us)
            return frame_fault(fc, MW_FF_TOO_SLOW, MW_EPROTO, x, dt, lo - fc->tol_us, hi + fc->tol_us);
    }
    dc = (int64_t)x->counts - (int64_t)fc->last.counts;
    if (dc > fc->jump_counts * periods || -dc > fc->jump_counts * periods)
        return frame_fault(fc, MW_FF_JUMP, MW_EJUMP, x, dc, periods, fc->jump_counts * periods);
    if ((rc = check_amp(fc, x, amp_cmd)) != MW_OK)
        return rc;
    fc->stale_run = 0;
    fc->cycles = 0;
    fc->last = *x;
    return MW_OK;
}

/* ---- force and timing --------------------------------------------------- */

int mw_safety_force(const mw_safety *s, double F_act_N)
{
    if (!isfinite(F_act_N) || fabs(F_act_N) > s->force_limit_N)
        return MW_ERANGE;
    return MW_OK;
}

void mw_safety_workspace_init(mw_safety *s, double workspace_m)
{
    s->workspace_m = workspace_m;
    s->have_start = 0;
    s->x_start_m = 0.0;
    s->left_workspace = 0;
    s->x_left_m = 0.0;
}

int mw_safety_workspace(mw_safety *s, double x_m)
{
    if (!s->have_start && isfinite(x_m)) {
        s->have_start = 1;
        s->x_start_m = x_m;
    }
    /* written so that NaN fails: only a finite distance within the limit passes */
    if (fabs(x_m - s->x_start_m) <= s->workspace_m)
        return MW_OK;
    s->left_workspace = 1;
    s->x_left_m = x_m;
    return MW_ERANGE;
}

int mw_safety_latency(mw_safety *s, int64_t latency_ns, int *late)
{
    *late = latency_ns > s->overrun_ns;
    if (!*late) {
        s->overrun_run = 0;
        return MW_OK;
    }
    s->overruns++;
    s->overrun_run++;
    if (latency_ns > s->overrun_fault_ns || s->overrun_run >= s->overrun_max_consecutive)
        return MW_EOVERRUN;
    return MW_OK;
}

const char *mw_fault_reason(int code)
{
    switch (code) {
    case MW_ESTALE:    return "stale frame: sequence number did not advance";
    case MW_EJUMP:     return "encoder jump larger than v_max*T";
    case MW_ESTOP:     return "emergency stop asserted";
    case MW_EIO:       return "device I/O error or device-side fault";
    case MW_ERANGE:    return "actuator force above safety.force_limit or not finite";
    case MW_EOVERRUN:  return "deadline overrun beyond the overrun policy";
    case MW_ENODEV:    return "device unplugged";
    case MW_ETIMEDOUT: return "transfer timed out";
    case MW_EPROTO:    return "malformed frame";
    case MW_EFAULT:    return "non-finite position or force in the law";
    case MW_ESTATE:    return "device amplifier state differs from the command";
    default:           return mw_strerror(code);
    }
}

const char *mw_safety_reason(const mw_safety *s, int code, char *buf, size_t len)
{
    const mw_frame_check *fc = &s->frame;
    unsigned seq = fc->f_seq, last = fc->f_last_seq;
    long long v = (long long)fc->f_value, lo = (long long)fc->f_lo, hi = (long long)fc->f_hi;
    if (code == MW_ERANGE && s->left_workspace) {
        snprintf(buf, len, "left the workspace: x = %.6g m is %.6g m from the start %.6g m, outside +-%.6g m "
                 "(device.workspace_m)", s->x_left_m, s->x_left_m - s->x_start_m, s->x_start_m, s->workspace_m);
        return buf;
    }
    switch (code == MW_OK ? MW_FF_NONE : fc->fault) {
    case MW_FF_STALE:
        snprintf(buf, len, "stale frame: sequence number did not advance (seq %u repeated %lld times, "
                 "safety.stale_frames = %lld)", seq, v, hi);
        break;
    case MW_FF_REUSED:
        snprintf(buf, len, "sequence number reused: seq %u again with different data", seq);
        break;
    case MW_FF_LOST:
        snprintf(buf, len, "%lld frames lost in a row (seq %u after %u), more than safety.max_lost_frames = %lld",
                 v, seq, last, hi);
        break;
    case MW_FF_REPLAY:
        snprintf(buf, len, "replayed frame: seq %u is %lld behind the last seq %u and its device time "
                 "is not ahead", seq, v, last);
        break;
    case MW_FF_REVERSAL:
        snprintf(buf, len, "sequence reversal: seq %u is %lld behind the last seq %u", seq, v, last);
        break;
    case MW_FF_TIME_JUMP:
        snprintf(buf, len, "device time jump: frame spacing %lld us (seq %u after %u), expected %lld..%lld us",
                 v, seq, last, lo, hi);
        break;
    case MW_FF_TOO_FAST:
        snprintf(buf, len, "frames too fast: device-time spacing %lld us (seq %u after %u), bound %lld..%lld us",
                 v, seq, last, lo, hi);
        break;
    case MW_FF_TOO_SLOW:
        snprintf(buf, len, "frames too slow: device-time spacing %lld us (seq %u after %u), bound %lld..%lld us",
                 v, seq, last, lo, hi);
        break;
    case MW_FF_JUMP:
        snprintf(buf, len, "encoder jump larger than v_max*T: %lld counts over %lld periods, limit %lld",
                 v, lo, hi);
        break;
    case MW_FF_AMP:
        snprintf(buf, len, "device amplifier %s while commanded %s, %lld frames in a row",
                 v ? "enabled" : "disabled", lo ? "on" : "off", hi);
        break;
    default:
        snprintf(buf, len, "%s", mw_fault_reason(code));
        break;
    }
    return buf;
}
