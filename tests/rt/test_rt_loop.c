/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_loop.c: the daemon loop (mw_rtd_run) against a scripted backend and
 * a GPIO table through the mw_gpio_ops seam: start-up (law reset at the
 * current position, amplifier only after valid frames), the force sign
 * F_act = -M a on a constant-acceleration ramp, and every fault path (e-stop,
 * stale sequence, encoder jump, unplug, force limit, overrun): each must end
 * with zero force and the amplifier off in the cycle that detected it.
 * The frame rows of the fault-injection table (sequence gap, reversal,
 * replay, the 2^16 sequence and 2^32 us clock wraps, device-time jump,
 * too-fast and too-slow frames, amplifier-bit mismatch, the jump limit after
 * repeated frames, e-stop at start, GPIO and backend write errors in the
 * stop) script the sample of one cycle through fk.edit. */
#include "check.h"
#include "rtd.h"
#include "rtsys.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#define MAXW 4096

typedef struct fake {
    /* script */
    int32_t c0, c_quad;       /* counts[k] = c0 + c_quad * k^2 */
    int stale_from, jump_at, err_at, err_code, estop_at, stop_at, sleep_at;
    long sleep_ns;
    int32_t jump;
    int32_t c_lin;            /* counts[k] += c_lin * k */
    uint16_t seq0;            /* seq[k] = seq0 + k + 1 */
    uint32_t t0;              /* t_us[k] = t0 + 1000 k */
    int amp_lag;              /* the device shows the command of amp_lag writes back (1 = next frame) */
    int amp_stuck;            /* 0: follows the command; 1: stuck off; 2: stuck on */
    int gpio_fail_on, gpio_fail_off, write_fail_stop;
    void (*edit)(int k, mw_sample *s);   /* per-cycle script, after the defaults */
    mw_sample sent[MAXW];     /* every sample delivered, by cycle */
    /* observed */
    int k;                    /* cycle of the next read */
    int nw;
    double F[MAXW];
    int amp[MAXW], wk[MAXW];
    int64_t t_write[MAXW];
    int gpio_amp, gpio_amp_off_k;
    int64_t t_estop_seen;
    int amp_seen;
    volatile sig_atomic_t stop;
} fake;

static fake fk;
struct mw_dev { int unused; };
static struct mw_dev the_dev;

static int f_open(mw_dev **d, const mw_rt_config *cfg, char *msg, size_t len)
{
    (void)cfg; (void)msg; (void)len;
    *d = &the_dev;
    return MW_OK;
}
static void f_close(mw_dev *d) { (void)d; }
static int amp_cmd_back(int lag)
{
    int i = fk.nw - lag;
    return i >= 0 ? fk.amp[i] : 0;
}

static int f_read(mw_dev *d, mw_sample *f)
{
    int k = fk.k++, on;
    (void)d;
    if (k == fk.stop_at)
        fk.stop = 1;
    if (k == fk.sleep_at) {
        struct timespec ts = {0, fk.sleep_ns};
        nanosleep(&ts, NULL);
    }
    if (k == fk.err_at)
        return fk.err_code;
    if (fk.stale_from >= 0 && k >= fk.stale_from) {   /* the same frame again */
        *f = fk.sent[fk.stale_from - 1];
        fk.sent[k] = *f;
        return MW_OK;
    }
    f->seq = (uint16_t)(fk.seq0 + k + 1);
    f->counts = fk.c0 + fk.c_quad * k * k + fk.c_lin * k + (fk.jump_at >= 0 && k >= fk.jump_at ? fk.jump : 0);
    f->t_us = fk.t0 + (uint32_t)k * 1000u;
    on = fk.amp_stuck == 1 ? 0 : fk.amp_stuck == 2 ? 1 : amp_cmd_back(fk.amp_lag);
    f->flags = on ? MW_SAMPLE_AMP_ENABLED : 0;
    if (fk.edit)
        fk.edit(k, f);
    if (k < MAXW)
        fk.sent[k] = *f;
    return MW_OK;
}
static int f_write(mw_dev *d, double F, int amp)
{
    (void)d;
    if (fk.write_fail_stop && amp == 0 && fk.amp_seen)
        return MW_ENODEV;
    if (fk.nw < MAXW) {
        fk.F[fk.nw] = F;
        fk.amp[fk.nw] = amp;
        fk.wk[fk.nw] = fk.k - 1;
        fk.t_write[fk.nw] = mw_now_ns();
        fk.nw++;
    }
    if (amp)
        fk.amp_seen = 1;
    return MW_OK;
}
static const char *f_err(mw_dev *d) { (void)d; return "scripted"; }
static const struct mw_backend fake_backend = {
    "fake", "scripted test device", MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    f_open, f_close, f_read, f_write, f_err
};

static int g_open(void **ctx, const mw_rt_config *cfg, char *msg, size_t len)
{
    (void)cfg; (void)msg; (void)len;
    *ctx = &fk;
    return MW_OK;
}
static void g_close(void *ctx) { (void)ctx; }
static int g_set_amp(void *ctx, int on)
{
    (void)ctx;
    if ((on && fk.gpio_fail_on) || (!on && fk.gpio_fail_off && fk.gpio_amp))
        return MW_EIO;
    if (fk.gpio_amp && !on)
        fk.gpio_amp_off_k = fk.k - 1;
    fk.gpio_amp = on;
    return MW_OK;
}
static int g_estop(void *ctx)
{
    (void)ctx;
    /* called before read in cycle fk.k */
    if (fk.estop_at >= 0 && fk.k >= fk.estop_at) {
        if (!fk.t_estop_seen)
            fk.t_estop_seen = mw_now_ns();
        return 1;
    }
    return 0;
}
static int n_strobe, strobe_level = -1, strobe_bad;
static int g_strobe(void *ctx, int level)
{
    (void)ctx;
    if (strobe_level >= 0 && level == strobe_level)
        strobe_bad++;                /* each cycle toggles the line */
    strobe_level = level;
    n_strobe++;
    return MW_OK;
}
static const mw_gpio_ops fake_gpio = { g_open, g_close, g_set_amp, g_estop, g_strobe };

static void base_cfg(mw_rt_config *c)
{
    char msg[200];
    mw_rt_config_default(c);
    strcpy(c->device, "custom");
    c->m = 0.1; c->b = 0.05; c->c = 0.02; c->delta = 1e-6;
    c->workspace_m = 1.0;          /* the scripted counts stay within 1 m of the start */
    c->M = 0.1;
    c->n = 0;
    c->duration_s = 0.06;
    c->dma_latency = 0;
    c->priority = 1;
    c->overrun_us = 100000;        /* this shared machine: only scripted overruns count */
    c->overrun_fault_us = 1000000;
    c->overrun_max_consecutive = 1000;
    c->force_limit = 5.0;
    c->v_max = 2.0;
    c->force_unsafe = 1;           /* the stability gate is tested elsewhere */
    mw_rt_config_finish(c, msg, sizeof msg);
}

static void reset_fake(void)
{
    memset(&fk, 0, sizeof fk);
    fk.stale_from = fk.jump_at = fk.err_at = fk.estop_at = fk.stop_at = fk.sleep_at = -1;
    fk.c0 = 12345;
    fk.amp_lag = 1;
}

static int run(const mw_rt_config *c, mw_rtd_result *res)
{
    mw_rtd_hooks h;
    FILE *devnull = fopen("/dev/null", "w");
    int rc;
    memset(&h, 0, sizeof h);
    h.backend = &fake_backend;
    h.gpio = &fake_gpio;
    h.stop = &fk.stop;
    h.out = devnull;
    h.err = devnull;
    rc = mw_rtd_run(c, &h, res);
    fclose(devnull);
    return rc;
}

/* the last write is zero force with the amplifier off, in cycle k */
static void check_safe_end(int k)
{
    CHECK(fk.nw > 0);
    CHECK_CLOSE(fk.F[fk.nw - 1], 0.0, 0.0);
    CHECK_EQ_INT(fk.amp[fk.nw - 1], 0);
    CHECK_EQ_INT(fk.wk[fk.nw - 1], k);
    CHECK_EQ_INT(fk.gpio_amp, 0);
}

static void test_startup_and_sign(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    int i, first_amp = -1, bad = 0;
    double a = 2.0 * 1 * 1e-6 / 1e-6;   /* x = delta k^2 -> a = 2 delta / T^2 = 2 m/s^2 */
    reset_fake();
    base_cfg(&c);
    c.valid_frames = 3;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.cycles, 60);
    CHECK(strstr(r.message, "duration") != NULL);
    /* device at rest at 12345 counts: the law was reset there, every force is 0 */
    for (i = 0; i < fk.nw; i++) {
        if (fk.F[i] != 0.0)
            bad++;
        if (fk.amp[i] && first_amp < 0)
            first_amp = fk.wk[i];
    }
    CHECK_EQ_INT(bad, 0);
    CHECK_EQ_INT(first_amp, 2);          /* third valid frame */
    CHECK_EQ_INT(fk.amp[0], 0);
    check_safe_end(59);

    reset_fake();
    fk.c_quad = 1;
    CHECK_EQ_INT(run(&c, &r), 0);
    /* n = 0: F = M D x_q = M a exactly from the third sample; F_act = -F (eq. 40) */
    bad = 0;
    for (i = 0; i < fk.nw - 1; i++)
        if (fk.wk[i] >= 2 && (fk.F[i] > -c.M * a + 1e-9 || fk.F[i] < -c.M * a - 1e-9))
            bad++;
    CHECK_EQ_INT(bad, 0);
    CHECK_CLOSE(fk.F[10], -0.2, 1e-9);
}

static void test_estop(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    reset_fake();
    base_cfg(&c);
    fk.c_quad = 1;
    fk.estop_at = 20;
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.fault_cycle, 20);
    CHECK(strstr(r.message, "emergency stop asserted") != NULL);
    /* cycle 19 still rendered force; cycle 20 is zero and amp off, within one period */
    CHECK(fk.amp[fk.nw - 2] == 1 && fk.F[fk.nw - 2] != 0.0);
    check_safe_end(19);     /* no read in the e-stop cycle: the write belongs to cycle 20 */
    CHECK_EQ_INT(fk.nw, 21);
    /* zero force is the first action of the cycle that saw the e-stop: within one
     * period by construction; the elapsed time is printed, not asserted (timing) */
    printf("e-stop seen -> zero force written: %.1f us\n", (fk.t_write[fk.nw - 1] - fk.t_estop_seen) / 1e3);

    /* e-stop already pressed at start: the amplifier is never enabled */
    reset_fake();
    base_cfg(&c);
    fk.estop_at = 0;
    CHECK_EQ_INT(run(&c, &r), 2);          /* refused: exit 2 */
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.fault_cycle, 0);
    CHECK(strstr(r.message, "refused: emergency stop asserted at start") != NULL);
    CHECK(strstr(r.message, "the amplifier was never enabled; force zeroed, amplifier off") != NULL);
    CHECK_EQ_INT(fk.nw, 1);
    CHECK_EQ_INT(fk.amp[0], 0);
    CHECK_EQ_INT(fk.gpio_amp, 0);
    printf("row e-stop at start: exit 2, %d write (0 N, amp off), amp line never on: %s\n", fk.nw, r.message);

    /* pressed in cycle 1, still before the enable of cycle 2: also refused */
    reset_fake();
    base_cfg(&c);
    fk.estop_at = 1;
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK_EQ_INT(fk.amp_seen, 0);
}

/* one row of the frame table: exit 1 with this code and message, zero force
 * and the amplifier off in cycle k */
static void frame_row(const char *row, const mw_rt_config *c, int code, int k, const char *want)
{
    mw_rtd_result r;
    CHECK_EQ_INT(run(c, &r), 1);
    CHECK_EQ_INT(r.fault, code);
    CHECK_EQ_INT(r.fault_cycle, k);
    CHECK(strstr(r.message, want) != NULL);
    if (!strstr(r.message, want))
        fprintf(stderr, "%s: message \"%s\", wanted \"%s\"\n", row, r.message, want);
    CHECK(strstr(r.message, "; force zeroed, amplifier off") != NULL);
    check_safe_end(k);
    printf("row %s: exit 1, cycle %d, zero force + amp off in cycle %d: %s\n", row, (int)r.fault_cycle,
           fk.wk[fk.nw - 1], r.message);
}

static void gap3(int k, mw_sample *s) { if (k >= 20) { s->seq += 2; s->t_us += 2000; } }      /* 2 lost */
static void gap4(int k, mw_sample *s) { if (k >= 20) { s->seq += 3; s->t_us += 3000; } }      /* 3 lost */
static void reverse(int k, mw_sample *s) { if (k >= 10) s->seq = (uint16_t)(19 - k); }  /* 10 -> 9 -> 8 */
static void replay(int k, mw_sample *s)   /* ... 9, 10, then the frame of cycle 8 again */
{
    if (k >= 10)
        *s = fk.sent[8 + (k - 10) % 2];
}
static void tjump(int k, mw_sample *s) { if (k >= 15) s->t_us += 1000000; }
static void tfast(int k, mw_sample *s) { if (k >= 15) s->t_us -= 500; }
static void tslow(int k, mw_sample *s) { if (k >= 15) s->t_us += 500; }
static void tslow_edge(int k, mw_sample *s) { if (k == 15) s->t_us += 100; }   /* exactly at the tolerance */
static void reused(int k, mw_sample *s) { if (k == 10) { s->seq = 10; } }

static void test_frames(void)
{
    mw_rt_config c;
    mw_rtd_result r;

    /* sequence gap: 2 frames lost at once pass (max_lost_frames = 2) and are counted */
    reset_fake(); base_cfg(&c);
    fk.edit = gap3;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.frames_lost, 2);
    printf("row sequence gap of 2 (max 2): exit 0, frames_lost = %llu\n", (unsigned long long)r.frames_lost);
    reset_fake(); base_cfg(&c);
    fk.edit = gap4;
    frame_row("sequence gap of 3", &c, MW_EIO, 20, "3 frames lost in a row (seq 24 after 20)");

    reset_fake(); base_cfg(&c);
    fk.edit = reverse;
    frame_row("reversal", &c, MW_ESTALE, 10, "sequence reversal: seq 9 is 1 behind the last seq 10");

    reset_fake(); base_cfg(&c);
    fk.edit = replay;
    frame_row("replay", &c, MW_ESTALE, 10, "replayed frame: seq 9 is 1 behind the last seq 10");

    /* a frame with the last sequence number but other data is not a repeat */
    reset_fake(); base_cfg(&c);
    fk.edit = reused;
    frame_row("sequence reused", &c, MW_ESTALE, 10, "sequence number reused: seq 10 again with different data");

    /* both wraps inside one run: seq 65530 -> 5 and t_us 2^32 - 20 ms -> 40 ms */
    reset_fake(); base_cfg(&c);
    fk.seq0 = 65530;
    fk.t0 = 4294967295u - 19999u;
    fk.c_quad = 1;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.cycles, 60);
    CHECK_EQ_INT(r.frames_lost, 0);
    CHECK_EQ_INT(fk.sent[5].seq, 0);
    CHECK(fk.sent[59].t_us < 40000u);

    reset_fake(); base_cfg(&c);
    fk.edit = tjump;
    frame_row("device-time jump", &c, MW_EPROTO, 15, "device time jump: frame spacing 1001000 us (seq 16 after 15)");
    reset_fake(); base_cfg(&c);
    fk.edit = tfast;
    frame_row("too-fast frames", &c, MW_EPROTO, 15,
              "frames too fast: device-time spacing 500 us (seq 16 after 15), bound 900..1100 us");
    reset_fake(); base_cfg(&c);
    fk.edit = tslow;
    frame_row("too-slow frames", &c, MW_EPROTO, 15,
              "frames too slow: device-time spacing 1500 us (seq 16 after 15), bound 900..1100 us");
    reset_fake(); base_cfg(&c);
    fk.edit = tslow_edge;          /* 1100 us then 900 us: both on the bound, both pass */
    CHECK_EQ_INT(run(&c, &r), 0);

    /* amplifier bit: a device one frame later than the lock-step one passes;
     * a device whose stage stays off (or comes on by itself) faults on the second frame */
    reset_fake(); base_cfg(&c);
    fk.amp_lag = 2;
    CHECK_EQ_INT(run(&c, &r), 0);
    reset_fake(); base_cfg(&c);
    fk.amp_stuck = 1;              /* enabled in cycle 2: frames 3 and 4 still say off */
    frame_row("amp-bit mismatch (stays off)", &c, MW_ESTATE, 4,
              "device amplifier disabled while commanded on, 2 frames in a row");
    reset_fake(); base_cfg(&c);
    fk.amp_stuck = 2;              /* on before anything was commanded: frames 0 and 1 */
    frame_row("amp-bit mismatch (on by itself)", &c, MW_ESTATE, 1,
              "device amplifier enabled while commanded off, 2 frames in a row");
}

static int catchup_counts;
/* cycles 10 and 11 repeat the frame of cycle 9 (the device had nothing new);
 * cycle 12 brings its next frame, seq + 1, 3 periods later in device time */
static void catchup(int k, mw_sample *s)
{
    if (k >= 10 && k < 12)
        *s = fk.sent[9];
    if (k >= 12) {
        s->seq = (uint16_t)(s->seq - 2);
        s->counts += catchup_counts - 3 * 1800;
    }
}

static void test_jump_scaled(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    reset_fake(); base_cfg(&c);
    c.M = 0.0;
    fk.c_lin = 1800;
    fk.edit = catchup;
    catchup_counts = 3 * 1800;     /* 0.9 v_max over the 3 periods since the last new frame */
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.cycles, 60);
    CHECK_EQ_INT(r.frames_lost, 0);
    printf("row jump limit after 2 repeats, 0.9 v_max: exit %d (%s)\n", r.exit_code, r.message);
    reset_fake(); base_cfg(&c);
    c.M = 0.0;
    fk.c_lin = 1800;
    fk.edit = catchup;
    catchup_counts = 3 * 2000 + 1; /* one count above 3 v_max T */
    frame_row("jump after 2 repeats above 3 v_max T", &c, MW_EJUMP, 12,
              "encoder jump larger than v_max*T: 6001 counts over 3 periods, limit 6000");
}

/* device.workspace_m in the loop: 1 mm per cycle (1000 counts of 1 um) from
 * the start; within 10.5 mm up to cycle 10, out in cycle 11, either way */
static void test_workspace(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    reset_fake(); base_cfg(&c);
    c.workspace_m = 0.0105;
    fk.c_lin = 1000;
    frame_row("workspace, moving +", &c, MW_ERANGE, 11,
              "left the workspace: x = 0.023345 m is 0.011 m from the start 0.012345 m, outside +-0.0105 m");
    reset_fake(); base_cfg(&c);
    c.workspace_m = 0.0105;
    fk.c_lin = -1000;
    frame_row("workspace, moving -", &c, MW_ERANGE, 11,
              "left the workspace: x = 0.001345 m is -0.011 m from the start 0.012345 m, outside +-0.0105 m");
    reset_fake(); base_cfg(&c);
    c.workspace_m = 0.0605;        /* 60 mm in the 60 cycles of the run: never out */
    fk.c_lin = 1000;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.cycles, 60);
}

/* the jump limit after two repeated frames: 3 periods elapsed, the limit is
 * 3 v_max T (it was v_max T: motion at 0.9 v_max tripped it) */
/* the stop itself failing: the message names what did not happen */
static void test_stop_failures(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    reset_fake(); base_cfg(&c);
    fk.gpio_fail_on = 1;           /* the enable line write fails in cycle 2 */
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_EIO);
    CHECK_EQ_INT(r.fault_cycle, 2);
    CHECK(strstr(r.message, "GPIO amplifier enable line: write failed (MW_EIO) at cycle 2; "
                            "force zeroed, amplifier off") != NULL);
    CHECK_EQ_INT(fk.amp_seen, 0);  /* the backend never got amp on */
    check_safe_end(2);
    printf("row GPIO write error (enable): exit 1, cycle 2: %s\n", r.message);

    reset_fake(); base_cfg(&c);
    fk.estop_at = 20;
    fk.gpio_fail_off = 1;          /* the line cannot be switched off */
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.stop_complete, 0);
    CHECK(strstr(r.message, "force zeroed and amplifier disabled on the device, but the GPIO amplifier "
                            "line did NOT switch off (MW_EIO)") != NULL);
    CHECK(strstr(r.message, "force zeroed, amplifier off") == NULL);
    CHECK_CLOSE(fk.F[fk.nw - 1], 0.0, 0.0);
    CHECK_EQ_INT(fk.amp[fk.nw - 1], 0);
    printf("row GPIO write error (stop): exit 1: %s\n", r.message);

    reset_fake(); base_cfg(&c);
    fk.estop_at = 20;
    fk.write_fail_stop = 1;        /* the zero-force write is refused by the device */
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.stop_complete, 0);
    CHECK(strstr(r.message, "zero-force command NOT delivered (MW_ENODEV); GPIO amplifier line off") != NULL);
    CHECK_EQ_INT(fk.gpio_amp, 0);
    printf("row backend write error (stop): exit 1: %s\n", r.message);
}

static void test_faults(void)
{
    mw_rt_config c;
    mw_rtd_result r;

    reset_fake(); base_cfg(&c);
    fk.stale_from = 10;        /* seq 10 again at k = 10, 11, 12 (stale_frames = 3) */
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_ESTALE);
    CHECK_EQ_INT(r.fault_cycle, 12);
    CHECK(strstr(r.message, "sequence number did not advance") != NULL);
    check_safe_end(12);

    reset_fake(); base_cfg(&c);
    fk.jump_at = 15;           /* jump limit v_max T / delta = 2000 counts */
    fk.jump = 2001;
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_EJUMP);
    CHECK_EQ_INT(r.fault_cycle, 15);
    check_safe_end(15);
    reset_fake(); base_cfg(&c);
    fk.jump_at = 15;
    fk.jump = 2000;            /* exactly at the limit: allowed (M = 0: a 2 mm step would
                                  otherwise command a force beyond the limit) */
    c.M = 0.0;
    CHECK_EQ_INT(run(&c, &r), 0);

    reset_fake(); base_cfg(&c);
    fk.err_at = 7;
    fk.err_code = MW_ENODEV;
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_ENODEV);
    CHECK(strstr(r.message, "device unplugged") != NULL);
    check_safe_end(7);

    reset_fake(); base_cfg(&c);
    c.experiment = MW_EXP_IMPULSE;   /* 6 N impulse at t = 10 ms > force_limit 5 N */
    c.exp_amplitude = 6.0;
    c.exp_start_s = 0.010;
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_ERANGE);
    CHECK_EQ_INT(r.fault_cycle, 10);
    check_safe_end(10);

    reset_fake(); base_cfg(&c);
    c.overrun_us = 1000;             /* 3 ms stall in cycle 5: cycle 6 wakes >= 2 ms late */
    c.overrun_fault_us = 1500;
    fk.sleep_at = 5;
    fk.sleep_ns = 3000000;
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_EOVERRUN);
    CHECK_EQ_INT(r.fault_cycle, 6);
    check_safe_end(5);               /* no read in the overrun cycle */

    reset_fake(); base_cfg(&c);
    c.overrun_us = 1000;             /* the same stall under a tolerant policy: counted only */
    fk.sleep_at = 5;
    fk.sleep_ns = 3000000;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK(r.overruns >= 1);

    reset_fake(); base_cfg(&c);
    c.duration_s = 0;                /* until the stop flag (what SIGTERM sets) */
    fk.stop_at = 30;
    fk.c_quad = 1;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK(strstr(r.message, "signal") != NULL);
    CHECK_EQ_INT(r.cycles, 31);          /* cycles 0..30; the flag is seen at the top of 31 */
    check_safe_end(30);
}

/* the registry: lookup by name and index, the generated choices, and an
 * unknown backend refused (exit 2) instead of silently simulated */
static void test_registry(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    mw_rtd_hooks h;
    char buf[64];
    FILE *devnull = fopen("/dev/null", "w");
    size_t i;
    CHECK_EQ_INT(mw_backend_count(), 3);
    CHECK(mw_backend_find("sim") == &mw_backend_sim);
    CHECK(mw_backend_find("usb") == &mw_backend_usb);
    CHECK(mw_backend_find("serial") == &mw_backend_serial);
    CHECK(mw_backend_find("nosuch") == NULL);
    CHECK(mw_backend_find(NULL) == NULL);
    CHECK(mw_backend_for(MW_BACKEND_SIM) == &mw_backend_sim);
    CHECK(mw_backend_for(MW_BACKEND_USB) == &mw_backend_usb);
    CHECK(mw_backend_for(MW_BACKEND_SERIAL) == &mw_backend_serial);
    CHECK(mw_backend_for(3) == NULL);
    CHECK(mw_backend_for(-1) == NULL);
    CHECK(mw_backend_at(3) == NULL);
    for (i = 0; i < mw_backend_count(); i++) {
        CHECK(mw_backend_at(i)->description[0] != '\0');
        CHECK(mw_backend_find(mw_backend_at(i)->name) == mw_backend_at(i));
    }
    CHECK(strcmp(mw_backend_choices(buf, sizeof buf), "sim|usb|serial") == 0);
    CHECK(strcmp(mw_backend_choices(buf, 6), "sim") == 0);     /* truncated at a whole name */
    base_cfg(&c);
    c.backend = 7;
    memset(&h, 0, sizeof h);
    h.out = devnull;
    h.err = devnull;
    CHECK_EQ_INT(mw_rtd_run(&c, &h, &r), 2);
    CHECK(strstr(r.message, "refused: daemon.backend: no backend with index 7") != NULL);
    fclose(devnull);
}

/* the frame check alone, at the edges of its bounds */
static int chk(mw_safety *s, uint16_t seq, int32_t counts, uint32_t t_us, uint32_t flags, int amp)
{
    mw_sample x;
    x.seq = seq;
    x.counts = counts;
    x.t_us = t_us;
    x.flags = flags;
    return mw_safety_frame(s, &x, amp);
}

static void test_frame_check_edges(void)
{
    mw_safety s;
    char msg[200];
    mw_frame_limits fl = {2.0, 1e-3, 1e-6, 3, 2, 100, MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS};
    mw_safety_init(&s, 5.0, 100000, 1000000, 3);
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(s.frame.jump_counts, 2000);
    /* 16-bit and 32-bit wraps in one step: 65535 -> 0, 2^32 - 500 us -> 500 us */
    CHECK_EQ_INT(chk(&s, 65535, 0, 4294966796u, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 0, 10, 500u, 0, 0), MW_OK);
    /* the farthest step still read as forward: 32767 ahead (32766 lost) */
    CHECK_EQ_INT(chk(&s, 32767, 10, 500u + 32767u * 1000u, 0, 0), MW_EIO);
    CHECK_EQ_INT((int)s.frame.f_value, 32766);
    /* exactly half the space ahead reads as behind */
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 100, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, (uint16_t)(100 + 32768), 0, 1000, 0, 0), MW_ESTALE);
    CHECK_EQ_INT(s.frame.fault, MW_FF_REVERSAL);
    CHECK_EQ_INT((int)s.frame.f_value, 32768);
    /* spacing bounds are inclusive: 900 and 1100 us pass, 899 and 1101 do not */
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 1, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 2, 0, 900, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 3, 0, 2000, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 4, 0, 2899, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TOO_FAST);
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 1, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 2, 0, 1101, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TOO_SLOW);
    /* a standing clock is a jump, not "too fast" */
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 1, 0, 7000, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 2, 0, 7000, 0, 0), MW_EPROTO);
    CHECK_EQ_INT(s.frame.fault, MW_FF_TIME_JUMP);
    /* amplifier: one mismatching frame (the command's latency) passes, two fault */
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 1, 0, 0, 0, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 2, 0, 1000, 0, 1), MW_OK);
    CHECK_EQ_INT(chk(&s, 3, 0, 2000, MW_SAMPLE_AMP_ENABLED, 1), MW_OK);
    CHECK_EQ_INT(chk(&s, 4, 0, 3000, 0, 1), MW_OK);
    CHECK_EQ_INT(chk(&s, 5, 0, 4000, 0, 1), MW_ESTATE);
    /* a backend without device time or amplifier status: those checks are off */
    fl.caps = MW_CAP_SEQ;
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(chk(&s, 1, 0, 0, MW_SAMPLE_AMP_ENABLED, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 2, 0, 0, MW_SAMPLE_AMP_ENABLED, 0), MW_OK);
    CHECK_EQ_INT(chk(&s, 3, 0, 123456, MW_SAMPLE_AMP_ENABLED, 0), MW_OK);
    /* bounds that cannot work are refused */
    fl.dt_tol_us = 500;
    CHECK_EQ_INT(mw_safety_frame_init(&s, &fl, msg, sizeof msg), MW_EINVAL);
    CHECK(strstr(msg, "safety.frame_dt_tol_us (500 us) must be below half the period T = 1000 us") != NULL);
}

/* the loop strobe: one toggle a cycle on gpio.strobe_line (line 0 is a line),
 * none without one */
static void test_strobe(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    char msg[200];
    int line;
    for (line = -1; line <= 0; line++) {
        base_cfg(&c);
        c.strobe_line = line;
        CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
        reset_fake();
        n_strobe = strobe_bad = 0;
        strobe_level = -1;
        CHECK_EQ_INT(run(&c, &r), 0);
        CHECK_EQ_INT(n_strobe, line >= 0 ? (int)r.cycles : 0);
        CHECK_EQ_INT(strobe_bad, 0);
    }
}

/* daemon.duration_s = 0 runs until a signal: the stop flag set during cycle 30
 * (as the handler would) ends the run before cycle 31, exit 0, zero force */
static void test_until_signal(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    char msg[200];
    base_cfg(&c);
    c.duration_s = 0.0;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    reset_fake();
    fk.stop_at = 30;
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.stop, MW_STOP_SIGNAL);
    CHECK_EQ_INT(r.cycles, 31);
    check_safe_end(30);
}

int main(void)
{
    test_startup_and_sign();
    test_estop();
    test_faults();
    test_frames();
    test_jump_scaled();
    test_workspace();
    test_stop_failures();
    test_registry();
    test_frame_check_edges();
    test_strobe();
    test_until_signal();
    return check_report("test_rt_loop");
}
