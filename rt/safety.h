/* SPDX-License-Identifier: BSD-3-Clause */
/* safety.h: the per-cycle safety checks of mwidth-rtd. Each returns MW_OK or
 * the fault code that makes the loop command zero force and disable the
 * amplifier before anything else:
 *   MW_ESTOP     e-stop asserted (device status bit or GPIO line)
 *   MW_EIO       device reports a fault, or more than max_lost frames lost in a row
 *   MW_ESTALE    sequence number not advancing for stale_frames cycles, going
 *                backwards (reversal, replay) or reused with different data
 *   MW_EPROTO    device-time spacing of two frames out of its bound
 *   MW_EJUMP     |counts[k] - counts[j]| * delta > v_max * T * (periods since j)
 *   MW_ESTATE    the device's amplifier-enabled bit differs from the command
 *                for two frames in a row
 *   MW_ERANGE    |F_act| > force_limit [N], or F_act not finite; or the device
 *                left its workspace: |x - x_start| > workspace [m] (x_start the
 *                position of the first checked sample), or x not finite
 *   MW_EOVERRUN  one wake-up later than overrun_fault [ns], or
 *                overrun_max_consecutive overruns (> overrun [ns]) in a row
 * The frame checks (mw_safety_frame_*) keep their own state in s->frame.
 * Dependency-free, no allocation; nothing is formatted on the fault path (the
 * reason text is made afterwards by mw_safety_reason). */
#ifndef MW_RT_SAFETY_H
#define MW_RT_SAFETY_H

#include <stddef.h>
#include <stdint.h>
#include "sample.h"

/* Frame checks, in the order they run on a sample (first failure wins):
 *   1. status: e-stop, device fault.
 *   2. sequence (MW_CAP_SEQ): d = seq - last (mod 2^16).
 *      d = 0, every field equal to the last frame: a REPEAT (the device or the
 *        link delivered the same frame again; nothing new was measured). The
 *        loop holds its last force (ZOH); stale_frames repeats in a row fault.
 *      d = 0 with any field different: a sequence number REUSED -> fault.
 *      d in [1, 32767]: forward; d - 1 frames were lost (counted), more than
 *        max_lost in one gap -> fault.
 *      d in [32768, 65535]: behind by 65536 - d (half the space or less).
 *        With the device time also not ahead of the last frame's it is a
 *        REPLAY (an old frame delivered again), otherwise a REVERSAL (the
 *        counter ran backwards while time went on); both fault.
 *   3. device time (MW_CAP_TIME): dt = t_us - last (mod 2^32, as signed).
 *      The device period T times the frames it advanced (d) is the least
 *      spacing; the host periods elapsed since the last new frame (repeats in
 *      between) may stretch it: lo = d*T, hi = max(d, cycles)*T.
 *        dt <= 0 or dt > 2*hi:       JUMP of the device clock
 *        0 < dt < lo - tol:          frames TOO FAST
 *        hi + tol < dt <= 2*hi:      frames TOO SLOW
 *   4. encoder jump: |delta counts| <= jump_counts * max(d, cycles), the
 *      limit v_max*T scaled by the periods elapsed since the last new frame.
 *   5. amplifier state (MW_CAP_AMP_STATUS): the device's enabled bit against
 *      the host's last command; a command takes effect at most one frame
 *      later, so one mismatching frame is tolerated, two in a row fault. */
enum mw_frame_fault {
    MW_FF_NONE = 0, MW_FF_ESTOP, MW_FF_DEVICE, MW_FF_STALE, MW_FF_REUSED, MW_FF_LOST,
    MW_FF_REPLAY, MW_FF_REVERSAL, MW_FF_TIME_JUMP, MW_FF_TOO_FAST, MW_FF_TOO_SLOW,
    MW_FF_JUMP, MW_FF_AMP
};

typedef struct mw_frame_limits {
    double   v_max_m_s;       /* encoder speed limit [m/s] */
    double   T_s;             /* period [s] */
    double   delta_m;         /* encoder resolution [m/count] */
    int      stale_frames;    /* repeats in a row that fault, >= 1 */
    int      max_lost;        /* frames lost in one gap that still pass, [0, 32766] */
    uint32_t dt_tol_us;       /* device-time spacing tolerance [us], < T/2 */
    unsigned caps;            /* MW_CAP_* of the backend */
} mw_frame_limits;

typedef struct mw_frame_check {
    /* limits */
    int64_t  jump_counts;          /* largest allowed |delta counts| per period */
    int      stale_frames, max_lost;
    int64_t  period_us, tol_us;
    unsigned caps;
    /* state */
    int      have_frame;
    mw_sample last;
    int      stale_run;
    int      cycles;               /* host cycles since the last new frame */
    int      amp_mismatch_run;
    /* counters */
    uint64_t lost;                 /* frames lost in gaps (accepted and fatal) */
    uint64_t repeats;              /* repeated frames */
    /* the fault, for the message (set on the fault path, formatted later) */
    int      fault;                /* enum mw_frame_fault */
    uint16_t f_seq, f_last_seq;
    int64_t  f_value, f_lo, f_hi;  /* the measured value and its bounds */
} mw_frame_check;

typedef struct mw_safety {
    /* limits */
    double   force_limit_N;
    int64_t  overrun_ns, overrun_fault_ns;
    int      overrun_max_consecutive;
    /* state */
    int      repeated;             /* the last frame repeated the previous one */
    int      overrun_run;
    uint64_t overruns;             /* total late wake-ups */
    /* workspace (mw_safety_workspace) */
    double   workspace_m;          /* half-width [m]; INFINITY until mw_safety_workspace_init */
    int      have_start;
    double   x_start_m;            /* position of the first checked sample [m] */
    int      left_workspace;       /* the fault came from mw_safety_workspace */
    double   x_left_m;             /* the position that left it [m] */
    mw_frame_check frame;
} mw_safety;

/* The non-frame limits (no workspace limit: mw_safety_workspace_init); leaves
 * s->frame alone (mw_safety_frame_init). */
void mw_safety_init(mw_safety *s, double force_limit_N, int64_t overrun_ns,
                    int64_t overrun_fault_ns, int overrun_max_consecutive);
/* The frame checks' limits and a fresh state: MW_OK, or MW_EINVAL with a
 * one-line reason in msg (a bound that cannot work, e.g. dt_tol_us >= T/2
 * would let a frame at twice the rate pass). jump_counts = floor(v_max T / delta). */
int  mw_safety_frame_init(mw_safety *s, const mw_frame_limits *lim, char *msg, size_t msglen);
/* Checks one sample against the last accepted one; amp_cmd is the amplifier
 * state of the host's last command (0 before the first). MW_OK with
 * s->repeated = 1 for a repeat: its counts are not new and the caller holds
 * its output. */
int  mw_safety_frame(mw_safety *s, const mw_sample *x, int amp_cmd);
int  mw_safety_force(const mw_safety *s, double F_act_N);
/* The workspace half-width [m] (> 0) and a fresh start position. */
void mw_safety_workspace_init(mw_safety *s, double workspace_m);
/* The position x [m] of this cycle: the first call takes it as x_start;
 * MW_ERANGE when |x - x_start| > workspace_m (equal passes) or x is not
 * finite. */
int  mw_safety_workspace(mw_safety *s, double x_m);
/* *late = 1 when this wake-up counts as an overrun. */
int  mw_safety_latency(mw_safety *s, int64_t latency_ns, int *late);
/* Generic text for a fault code ("encoder jump larger than v_max*T"). */
const char *mw_fault_reason(int code);
/* The reason of the fault code as the frame check saw it, with its numbers
 * ("sequence reversal: seq 9 after 10"), or mw_fault_reason(code) when the
 * fault did not come from the frame check. Writes buf, returns it. */
const char *mw_safety_reason(const mw_safety *s, int code, char *buf, size_t len);

#endif
