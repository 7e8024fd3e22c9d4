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

int main(void)
{
    test_jump_both_sides();
    test_config_overrun_bound();
    test_logger_accounting();
    return check_report("test_rt_bounds");
}
