/* safety.c: per-cycle fault checks of mwidth-rtd (safety.h). */
#include "safety.h"
#include "frame.h"
#include "mwidth/errors.h"

#include <math.h>

void mw_safety_init(mw_safety *s, double force_limit_N, double v_max_m_s, double T_s,
                    double delta_m, int stale_frames, int64_t overrun_ns,
                    int64_t overrun_fault_ns, int overrun_max_consecutive)
{
    double j = floor(v_max_m_s * T_s / delta_m * (1.0 + 1e-12));   /* 2 m/s * 1 ms / 1 um is 2000, not 1999 */
    s->force_limit_N = force_limit_N;
    s->jump_counts = j > 2e9 ? (int64_t)2000000000 : (int64_t)j;
    s->stale_frames = stale_frames;
    s->overrun_ns = overrun_ns;
    s->overrun_fault_ns = overrun_fault_ns;
    s->overrun_max_consecutive = overrun_max_consecutive;
    s->have_frame = 0;
    s->last_seq = 0;
    s->last_counts = 0;
    s->stale_run = 0;
    s->repeated = 0;
    s->overrun_run = 0;
    s->overruns = 0;
}

int mw_safety_frame(mw_safety *s, uint16_t seq, int32_t counts, uint16_t status)
{
    if (status & MW_IN_ESTOP)
        return MW_ESTOP;
    if (status & MW_IN_FAULT)
        return MW_EIO;
    s->repeated = 0;
    if (s->have_frame) {
        int64_t d = (int64_t)counts - (int64_t)s->last_counts;
        if (seq == s->last_seq) {
            s->repeated = 1;
            if (++s->stale_run >= s->stale_frames)
                return MW_ESTALE;
            return MW_OK;     /* repeated frame: the caller holds its last output */
        }
        s->stale_run = 0;
        if (d > s->jump_counts || -d > s->jump_counts)
            return MW_EJUMP;
    }
    s->have_frame = 1;
    s->last_seq = seq;
    s->last_counts = counts;
    return MW_OK;
}

int mw_safety_force(const mw_safety *s, double F_act_N)
{
    if (!isfinite(F_act_N) || fabs(F_act_N) > s->force_limit_N)
        return MW_ERANGE;
    return MW_OK;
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
    default:           return mw_strerror(code);
    }
}
