/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_bounds.c: every comparison of the daemon's safety checks at its
 * boundary, from both sides, with the limits computed here (v_max T / delta
 * counts per period, the overrun bounds, the force limit, the frame spacing
 * window), so that a one-line mutant of a comparison (tests/gates/
 * mutate_safety.py, make check-mutants) changes an outcome: the encoder jump
 * forward and backward, over one period and over several; the configuration's
 * overrun_fault_us >= overrun_us at equality; and the log writer's accounting
 * without a file, and after a write error cut inside a record (a file-size
 * limit), against a reference run of the same records without the limit. */
#include "check.h"
#include "config.h"
#include "logger.h"
#include "ring.h"
#include "rtd.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

static mw_sample smp(uint16_t seq, int32_t counts, uint32_t t_us, uint32_t flags)
{
    mw_sample x;
    x.seq = seq;
    x.counts = counts;
    x.t_us = t_us;
    x.flags = flags;
    return x;
}

static int fr(mw_safety *s, uint16_t seq, int32_t counts, uint32_t t_us, int amp)
{
    mw_sample x = smp(seq, counts, t_us, amp ? MW_SAMPLE_AMP_ENABLED : 0);
    return mw_safety_frame(s, &x, amp);
}

/* v_max 0.5 m/s, T 1 ms, delta 1 um: 500 counts a period; 2 frames may be
 * lost; 3 repeats make a stale fault; spacing tolerance 100 us */
static void init(mw_safety *s, unsigned caps)
{
    mw_frame_limits fl = {0.5, 1e-3, 1e-6, 3, 2, 100, 0};
    char msg[200];
    fl.caps = caps;
    mw_safety_init(s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_frame_init(s, &fl, msg, sizeof msg), MW_OK);
}

static void test_jump_both_sides(void)
{
    const int64_t J = (int64_t)floor(0.5 * 1e-3 / 1e-6 + 1e-9);   /* 500 counts a period */
    mw_safety s;
    int sign;
    for (sign = -1; sign <= 1; sign += 2) {
        /* one period: exactly J passes, J + 1 does not */
        init(&s, MW_CAP_SEQ);
        CHECK_EQ_INT(fr(&s, 1, 10000, 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 2, (int32_t)(10000 + sign * J), 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 3, (int32_t)(10000 + sign * J + sign * (J + 1)), 0, 0), MW_EJUMP);
        CHECK_EQ_INT(s.frame.fault, MW_FF_JUMP);
        CHECK_EQ_INT(s.frame.f_value, sign * (J + 1));   /* the step, signed */
        CHECK_EQ_INT(s.frame.f_hi, J);
        /* two lost frames: 3 periods since the last one, 3 J allowed */
        init(&s, MW_CAP_SEQ);
        CHECK_EQ_INT(fr(&s, 1, 0, 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 4, (int32_t)(sign * 3 * J), 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 7, (int32_t)(sign * 3 * J + sign * (3 * J + 1)), 0, 0), MW_EJUMP);
        CHECK_EQ_INT(s.frame.f_lo, 3);
        /* a repeated frame held: the next new frame covers 2 periods */
        init(&s, MW_CAP_SEQ);
        CHECK_EQ_INT(fr(&s, 1, 0, 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 1, 0, 0, 0), MW_OK);
        CHECK_EQ_INT(s.repeated, 1);
        CHECK_EQ_INT(fr(&s, 2, (int32_t)(sign * 2 * J), 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 2, (int32_t)(sign * 2 * J), 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 3, (int32_t)(sign * 2 * J + sign * (2 * J + 1)), 0, 0), MW_EJUMP);
        /* no sequence numbers: one period per frame */
        init(&s, 0);
        CHECK_EQ_INT(fr(&s, 0, 0, 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 0, (int32_t)(sign * J), 0, 0), MW_OK);
        CHECK_EQ_INT(fr(&s, 0, (int32_t)(sign * J + sign * (J + 1)), 0, 0), MW_EJUMP);
    }
}

/* mw_safety_frame_init's ranges at their edges: T, delta, v_max > 0, the
 * period at most 1e9 us, stale_frames >= 1, max_lost in [0, 32766], the
 * spacing tolerance below half the period */
static int finit(double v, double T, double delta, int stale, int lost, unsigned tol)
{
    mw_frame_limits fl;
    mw_safety s;
    char msg[200];
    fl.v_max_m_s = v;
    fl.T_s = T;
    fl.delta_m = delta;
    fl.stale_frames = stale;
    fl.max_lost = lost;
    fl.dt_tol_us = tol;
    fl.caps = MW_CAP_SEQ | MW_CAP_TIME;
    return mw_safety_frame_init(&s, &fl, msg, sizeof msg);
}

static void test_frame_init_ranges(void)
{
    mw_frame_limits fl = {0.5, 0.0, 1e-6, 3, 2, 0, MW_CAP_SEQ};
    mw_safety s;
    char msg[200] = "";
    /* T = 0 is refused as T, not through the tolerance check that follows it */
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_EINVAL);
    CHECK(strstr(msg, "T, delta and v_max must be positive") != NULL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 2, 100), MW_OK);
    CHECK_EQ_INT(finit(0.5, 0.0, 1e-6, 3, 2, 0), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-6, 1e-6, 3, 2, 0), MW_OK);         /* a 1 us period */
    CHECK_EQ_INT(finit(0.5, 1e-3, 0.0, 3, 2, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-12, 3, 2, 100), MW_OK);
    CHECK_EQ_INT(finit(0.0, 1e-3, 1e-6, 3, 2, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(1e-9, 1e-3, 1e-6, 3, 2, 100), MW_OK);
    CHECK_EQ_INT(finit(0.5, 1000.0, 1e-6, 3, 2, 100), MW_OK);      /* exactly 1e9 us */
    CHECK_EQ_INT(finit(0.5, 1000.001, 1e-6, 3, 2, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 1, 2, 100), MW_OK);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 0, 2, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 0, 100), MW_OK);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, -1, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 32766, 100), MW_OK);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 32767, 100), MW_EINVAL);
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 2, 499), MW_OK);       /* 2 x 499 < 1000 us */
    CHECK_EQ_INT(finit(0.5, 1e-3, 1e-6, 3, 2, 500), MW_EINVAL);
}

/* a frame with all fields given (caps SEQ | TIME | AMP_STATUS checks) */
static int frx(mw_safety *s, uint16_t seq, int32_t counts, uint32_t t_us, uint32_t flags, int amp)
{
    mw_sample x = smp(seq, counts, t_us, flags);
    return mw_safety_frame(s, &x, amp);
}

#define ALL (MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS)

static void test_frame_edges(void)
{
    mw_safety s;
    char why[300];
    const uint32_t t0 = 5000000u, P = 1000u, TOL = 100u;   /* T = 1 ms, tolerance 100 us */
    /* a repeated sequence number is a repeat only if every field is the same */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(s.repeated, 1);
    CHECK_EQ_INT(frx(&s, 1, 11, t0, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REUSED);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0 + 1, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REUSED);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, MW_SAMPLE_AMP_ENABLED, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REUSED);
    /* stale: the 3rd repeat in a row (stale_frames = 3), not the 2nd */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 1, 10, t0, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_STALE);
    CHECK_EQ_INT(s.frame.f_value, 3);
    /* ahead by 32767 is a gap (lost frames), behind by 32768 a reversal */
    init(&s, MW_CAP_SEQ);
    CHECK_EQ_INT(frx(&s, 100, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, (uint16_t)(100 + 32767), 0, 0, 0, 0), MW_EIO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_LOST);
    CHECK_EQ_INT(s.frame.f_value, 32766);
    init(&s, MW_CAP_SEQ);
    CHECK_EQ_INT(frx(&s, 100, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, (uint16_t)(100 + 32768), 0, 0, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REVERSAL);
    CHECK_EQ_INT(s.frame.f_value, 32768);
    /* lost frames: max_lost = 2 pass (3 periods), 3 do not; 1 step is no gap */
    init(&s, MW_CAP_SEQ);
    CHECK_EQ_INT(frx(&s, 100, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 101, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(s.frame.lost, 0);
    CHECK_EQ_INT(frx(&s, 104, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(s.frame.lost, 2);
    CHECK_EQ_INT(frx(&s, 108, 0, 0, 0, 0), MW_EIO);
    CHECK_EQ_INT(s.frame.f_value, 3);
    /* behind, with device time: not ahead (same time, or more than 2^31 us "ahead",
     * i.e. behind) is a replay, ahead by up to 2^31 - 1 us a reversal */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 100, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 99, 0, t0, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REPLAY);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 100, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 99, 0, t0 + 0x7FFFFFFFu, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REVERSAL);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 100, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 99, 0, t0 + 0x80000000u, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REPLAY);
    init(&s, MW_CAP_SEQ);                 /* no device time: a reversal */
    CHECK_EQ_INT(frx(&s, 100, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 99, 0, 0, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REVERSAL);
    /* device-time spacing, one period: [P - TOL, P + TOL] passes, one microsecond out does not */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P - TOL, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 3, 0, t0 + P - TOL + P + TOL, 0, 0), MW_OK);   /* spacing P + TOL */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P - TOL - 1, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TOO_FAST);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P + TOL + 1, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TOO_SLOW);
    /* a jump: no time passed, or more than twice the expected spacing; 2 P + 1 us
     * with one period is a jump, the same after a repeat (2 periods) only too slow */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TIME_JUMP);
    CHECK_EQ_INT(s.frame.f_value, 0);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + 2 * P, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TOO_SLOW);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + 2 * P + 1, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TIME_JUMP);
    /* the signed spacing: 2^31 - 1 us ahead, and 2^31 us ahead read as behind */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + 0x7FFFFFFFu, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.f_value, 2147483647LL);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + 0x80000000u, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.f_value, -2147483648LL);
    /* the amplifier bit: one frame of lag is allowed, two in a row are a fault,
     * whichever way; a matching frame resets the run; any nonzero command is "on" */
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 1), MW_OK);                          /* lag 1 */
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P, MW_SAMPLE_AMP_ENABLED, 1), MW_OK);
    CHECK_EQ_INT(frx(&s, 3, 0, t0 + 2 * P, 0, 1), MW_OK);
    CHECK_EQ_INT(frx(&s, 4, 0, t0 + 3 * P, MW_SAMPLE_AMP_ENABLED, 2), MW_OK);
    CHECK_EQ_INT(frx(&s, 5, 0, t0 + 4 * P, 0, 1), MW_OK);
    CHECK_EQ_INT(frx(&s, 6, 0, t0 + 5 * P, 0, 1), MW_ESTATE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_AMP);
    CHECK_EQ_INT(s.frame.f_value, 0);
    CHECK_EQ_INT(s.frame.f_lo, 1);
    init(&s, ALL);
    CHECK_EQ_INT(frx(&s, 1, 0, t0, MW_SAMPLE_AMP_ENABLED, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P, MW_SAMPLE_AMP_ENABLED, 0), MW_ESTATE);
    CHECK_EQ_INT(s.frame.f_value, 1);
    CHECK_EQ_INT(s.frame.f_lo, 0);
    CHECK_EQ_INT(s.frame.f_hi, 2);
    init(&s, MW_CAP_SEQ | MW_CAP_TIME);   /* no status bit: never checked */
    CHECK_EQ_INT(frx(&s, 1, 0, t0, 0, 1), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 0, t0 + P, 0, 1), MW_OK);
    CHECK_EQ_INT(frx(&s, 3, 0, t0 + 2 * P, 0, 1), MW_OK);
    /* the reason: the last fault's details for its code, the generic text for MW_OK */
    init(&s, MW_CAP_SEQ);
    CHECK_EQ_INT(frx(&s, 1, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(frx(&s, 2, 501, 0, 0, 0), MW_EJUMP);
    CHECK(strstr(mw_safety_reason(&s, MW_EJUMP, why, sizeof why), "501 counts over 1 periods, limit 500") != NULL);
    CHECK(strstr(mw_safety_reason(&s, MW_OK, why, sizeof why), "counts over") == NULL);
}

static void test_force_and_latency_edges(void)
{
    mw_safety s;
    int late = -1;
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_force(&s, 5.0), MW_OK);
    CHECK_EQ_INT(mw_safety_force(&s, -5.0), MW_OK);
    CHECK_EQ_INT(mw_safety_force(&s, nextafter(5.0, 6.0)), MW_ERANGE);
    CHECK_EQ_INT(mw_safety_force(&s, nextafter(-5.0, -6.0)), MW_ERANGE);
    CHECK_EQ_INT(mw_safety_force(&s, INFINITY), MW_ERANGE);
    /* late: above overrun_ns, not at it */
    CHECK_EQ_INT(mw_safety_latency(&s, 200000, &late), MW_OK);
    CHECK_EQ_INT(late, 0);
    CHECK_EQ_INT(s.overruns, 0);
    CHECK_EQ_INT(mw_safety_latency(&s, 200001, &late), MW_OK);
    CHECK_EQ_INT(late, 1);
    CHECK_EQ_INT(s.overruns, 1);
    /* a fault: above overrun_fault_ns, not at it (the run is broken in between) */
    CHECK_EQ_INT(mw_safety_latency(&s, 0, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 2000000, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 0, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 2000001, &late), MW_EOVERRUN);
    /* consecutive: the 3rd late cycle in a row, not the 2nd */
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_latency(&s, 300000, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 300000, &late), MW_OK);
    CHECK_EQ_INT(s.overrun_run, 2);
    CHECK_EQ_INT(mw_safety_latency(&s, 300000, &late), MW_EOVERRUN);
}

static void test_config_overrun_bound(void)
{
    mw_rt_config c;
    char msg[300];
    /* equal bounds are allowed (">= overrun_us"), one microsecond below is not */
    mw_rt_config_default(&c);
    c.overrun_us = 300;
    c.overrun_fault_us = 300;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    mw_rt_config_default(&c);
    c.overrun_us = 300;
    c.overrun_fault_us = 299;
    msg[0] = '\0';
    CHECK(mw_rt_config_finish(&c, msg, sizeof msg) != 0);
    CHECK(strstr(msg, "daemon.overrun_fault_us (299) must be >= daemon.overrun_us (300)") != NULL);
}

/* N records into a ring, then a logger on fd drains them; returns written */
#define NREC 600
static mw_log_record store[1024];
static mw_logger lg;

static void fill(mw_ring *r)
{
    mw_log_record rec;
    int i;
    mw_ring_init(r, store, 1024);
    memset(&rec, 0, sizeof rec);
    for (i = 0; i < NREC; i++) {
        rec.cycle = (uint64_t)(100 + i);    /* three digits: every row as long as the next */
        rec.counts = 1234;
        rec.x_m = 1.234e-3;
        rec.M = 0.03;
        rec.seq = 7;
        rec.flags = MW_REC_AMP;
        CHECK_EQ_INT(mw_ring_push(r, &rec), 1);
    }
}

static char *slurp(const char *path, long *n)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    *n = 0;
    if (!f)
        return NULL;
    buf = calloc(1, 1 << 16);
    if (buf)
        *n = (long)fread(buf, 1, (1 << 16) - 1, f);
    fclose(f);
    return buf;
}

static void test_logger_accounting(void)
{
    char path[] = "/tmp/mwidth-bounds-XXXXXX";
    struct rlimit old, lim;
    mw_ring ring;
    long n_ref, n_cut, H, R, i;
    char *ref, *cut, *nl;
    int fd;

    /* no file: every record is drained and counted as written, none lost */
    fill(&ring);
    CHECK_EQ_INT(mw_logger_start(&lg, &ring, -1, 1e-3), 0);
    CHECK_EQ_INT(mw_logger_stop(&lg, 5000), 0);
    CHECK_EQ_INT(lg.written, NREC);
    CHECK_EQ_INT(lg.lost, 0);
    CHECK_EQ_INT(mw_logger_error(&lg), 0);

    /* the reference: the same records, no limit */
    fd = mkstemp(path);
    CHECK(fd >= 0);
    if (fd < 0)
        return;
    fill(&ring);
    CHECK_EQ_INT(mw_logger_start(&lg, &ring, fd, 1e-3), 0);
    CHECK_EQ_INT(mw_logger_stop(&lg, 5000), 0);
    CHECK_EQ_INT(lg.written, NREC);
    CHECK_EQ_INT(lg.lost, 0);
    close(fd);
    ref = slurp(path, &n_ref);
    CHECK(ref != NULL);
    if (!ref)
        return;
    nl = strchr(ref, '\n');
    H = nl ? (long)(nl - ref) + 1 : 0;             /* the header line */
    nl = nl ? strchr(nl + 1, '\n') : NULL;
    R = nl ? (long)(nl - ref) + 1 - H : 0;         /* one row */
    CHECK(H > 20 && R > 20);
    CHECK_EQ_INT(n_ref, H + NREC * R);             /* every row the same length */

    /* a file-size limit 2.5 rows after the header: the first batch's write is
     * cut inside the third row; that row and everything after it are lost */
    signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old);
    lim = old;
    lim.rlim_cur = (rlim_t)(H + 2 * R + R / 2);
    unlink(path);
    fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0600);
    CHECK(fd >= 0);
    fill(&ring);
    setrlimit(RLIMIT_FSIZE, &lim);
    CHECK_EQ_INT(mw_logger_start(&lg, &ring, fd, 1e-3), 0);
    mw_logger_stop(&lg, 5000);
    setrlimit(RLIMIT_FSIZE, &old);
    close(fd);
    CHECK_EQ_INT(mw_logger_error(&lg), EFBIG);
    CHECK_EQ_INT(lg.written, 2);
    CHECK_EQ_INT(lg.lost, NREC - 2);
    CHECK_EQ_INT(lg.written + lg.lost, NREC);
    cut = slurp(path, &n_cut);
    CHECK(cut != NULL);
    if (cut) {
        /* the two whole rows, byte for byte the reference's, then at most one '#' line */
        CHECK(n_cut >= H + 2 * R && n_cut <= (long)lim.rlim_cur);
        CHECK(memcmp(cut, ref, (size_t)(H + 2 * R)) == 0);
        if (n_cut > H + 2 * R) {
            CHECK_EQ_INT(cut[H + 2 * R], '#');
            CHECK_EQ_INT(cut[n_cut - 1], '\n');
            for (i = H + 2 * R; i < n_cut - 1; i++)
                if (cut[i] == '\n')
                    CHECK(0);              /* one line only */
        }
        printf("log cut %ld bytes after the header (rows of %ld bytes): %llu written, %llu lost, "
               "file ends with \"%.*s\"\n", (long)(lim.rlim_cur - (rlim_t)H), R, (unsigned long long)lg.written,
               (unsigned long long)lg.lost, (int)(n_cut - H - 2 * R > 1 ? n_cut - H - 2 * R - 1 : 0),
               cut + H + 2 * R);
    }
    free(ref);
    free(cut);
    unlink(path);
}

/* a log write that fails mid-run stops the run in the loop (read_checked sees
 * the writer's error), long before the duration: exit 1, MW_EIO, zero force,
 * and every cycle either written, lost or dropped */
static void test_log_error_stops_the_loop(void)
{
    char dir[] = "/tmp/mwidth-bounds-run-XXXXXX", msg[300];
    struct rlimit old, lim;
    mw_rt_config c;
    mw_rtd_hooks h;
    mw_rtd_result res;
    FILE *devnull = fopen("/dev/null", "w");
    int rc;
    if (!mkdtemp(dir) || !devnull) {
        CHECK(0);
        return;
    }
    mw_rt_config_default(&c);
    c.duration_s = 3.0;                     /* 3000 cycles if nothing stops it */
    c.dma_latency = 0;
    c.overrun_fault_us = 10000000;
    c.overrun_max_consecutive = 1000000;
    snprintf(c.log, sizeof c.log, "%s/run.csv", dir);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    memset(&h, 0, sizeof h);
    h.out = devnull;
    h.err = devnull;
    signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old);
    lim = old;
    lim.rlim_cur = 4096;                    /* ~70 rows */
    setrlimit(RLIMIT_FSIZE, &lim);
    rc = mw_rtd_run(&c, &h, &res);
    setrlimit(RLIMIT_FSIZE, &old);
    CHECK_EQ_INT(rc, 1);
    CHECK_EQ_INT(res.fault, MW_EIO);
    CHECK_EQ_INT(res.log_errno, EFBIG);
    CHECK_EQ_INT(res.stop, MW_STOP_FAULT);
    CHECK(res.cycles < 1500);               /* stopped in the loop, not at the end */
    CHECK(res.fault_cycle + 1 == res.cycles);
    CHECK(res.last_F_act == 0.0);
    CHECK_EQ_INT(res.amp_on_at_exit, 0);
    CHECK(res.log_written > 0 && res.log_lost > 0);
    CHECK_EQ_INT(res.log_written + res.log_lost + res.log_dropped, res.cycles);
    printf("log write error mid-run: stopped at cycle %llu of 3000 (%llu written, %llu lost)\n",
           (unsigned long long)res.fault_cycle, (unsigned long long)res.log_written,
           (unsigned long long)res.log_lost);
    remove(c.log);
    rmdir(dir);
    fclose(devnull);
}

/* the instability detector runs on every new frame of the live loop: M = 5 kg,
 * 2.5 times past the stable range of the sim device, after an impulse, is a
 * fault of its own (not the force or jump limit): exit 1, zero force */
static void test_detector_runs_in_the_loop(void)
{
    char msg[300], dir[] = "/tmp/mwidth-bounds-det-XXXXXX", line[400];
    mw_rt_config c;
    mw_rtd_hooks h;
    mw_rtd_result res;
    FILE *devnull = fopen("/dev/null", "w"), *f;
    long rows = 0, excite = 0, first_excite = -1, faults = 0, last_flags = -1, sat = 0, sat_early = 0;
    double last_F = -1.0;
    if (!devnull || !mkdtemp(dir))
        return;
    mw_rt_config_default(&c);
    snprintf(c.log, sizeof c.log, "%s/det.csv", dir);
    c.exp_start_s = 0.1;                    /* 0.5 N for 5 ms: cycles 100 to 104 */
    c.exp_width_s = 0.005;
    c.exp_amplitude = 0.5;
    c.duration_s = 3.0;
    c.dma_latency = 0;
    c.overrun_fault_us = 10000000;
    c.overrun_max_consecutive = 1000000;
    c.M = 5.0;
    c.force_unsafe = 1;
    c.experiment = MW_EXP_IMPULSE;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    memset(&h, 0, sizeof h);
    h.out = devnull;
    h.err = devnull;
    CHECK_EQ_INT(mw_rtd_run(&c, &h, &res), 1);
    CHECK_EQ_INT(res.fault, MW_EUNSTABLE);
    CHECK(res.cycles < 3000);
    CHECK(res.last_F_act == 0.0);
    CHECK_EQ_INT(res.amp_on_at_exit, 0);
    /* the log's flags: MW_REC_EXCITE in the 5 impulse cycles only, MW_REC_FAULT
     * in the last row only, which applied 0 N with the amplifier off */
    f = fopen(c.log, "r");
    CHECK(f != NULL);
    while (f && fgets(line, sizeof line, f)) {
        unsigned long long k;
        double t, x, F;
        const char *comma = strrchr(line, ',');
        long fl;
        if (line[0] == '#' || sscanf(line, "%llu,%lf,%lf,%lf", &k, &t, &x, &F) != 4 || !comma)
            continue;                         /* the header, comments */
        fl = strtol(comma + 1, NULL, 10);
        rows++;
        if (fl & MW_REC_EXCITE) {
            excite++;
            if (first_excite < 0)
                first_excite = (long)k;
        }
        if (fl & MW_REC_FAULT)
            faults++;
        if ((fl & MW_REC_SATURATED) && k < 100)
            sat_early++;                      /* at rest before the impulse: 0 N, not clipped */
        if (fl & MW_REC_SATURATED)
            sat++;
        last_flags = fl;
        last_F = F;
    }
    if (f)
        fclose(f);
    CHECK_EQ_INT(rows, (long)res.cycles);
    CHECK_EQ_INT(excite, 5);
    CHECK_EQ_INT(first_excite, 100);
    CHECK_EQ_INT(faults, 1);
    CHECK_EQ_INT(sat_early, 0);
    CHECK(sat > 0);                           /* M = 5 kg drives the law into F_max */
    CHECK(last_flags >= 0 && (last_flags & MW_REC_FAULT) && !(last_flags & MW_REC_AMP));
    CHECK(last_F == 0.0);
    remove(c.log);
    rmdir(dir);
    fclose(devnull);
}

int main(void)
{
    test_jump_both_sides();
    test_frame_init_ranges();
    test_frame_edges();
    test_force_and_latency_edges();
    test_config_overrun_bound();
    test_logger_accounting();
    test_log_error_stops_the_loop();
    test_detector_runs_in_the_loop();
    return check_report("test_rt_bounds");
}
