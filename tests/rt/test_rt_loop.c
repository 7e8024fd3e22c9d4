/* test_rt_loop.c: the daemon loop (mw_rtd_run) against a scripted backend and
 * a GPIO table through the mw_gpio_ops seam: start-up (law reset at the
 * current position, amplifier only after valid frames), the force sign
 * F_act = -M a on a constant-acceleration ramp, and every fault path (e-stop,
 * stale sequence, encoder jump, unplug, force limit, overrun): each must end
 * with zero force and the amplifier off in the cycle that detected it. */
#include "check.h"
#include "rtd.h"
#include "rtsys.h"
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
    /* observed */
    int k;                    /* cycle of the next read */
    int nw;
    double F[MAXW];
    int amp[MAXW], wk[MAXW];
    int64_t t_write[MAXW];
    int gpio_amp, gpio_amp_off_k;
    int64_t t_estop_seen;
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
static int f_read(mw_dev *d, mw_frame_in *f)
{
    int k = fk.k++;
    (void)d;
    if (k == fk.stop_at)
        fk.stop = 1;
    if (k == fk.sleep_at) {
        struct timespec ts = {0, fk.sleep_ns};
        nanosleep(&ts, NULL);
    }
    if (k == fk.err_at)
        return fk.err_code;
    f->seq = (uint16_t)(fk.stale_from >= 0 && k >= fk.stale_from ? fk.stale_from : k + 1);
    f->counts = fk.c0 + fk.c_quad * k * k + (fk.jump_at >= 0 && k >= fk.jump_at ? fk.jump : 0);
    f->t_us = (uint32_t)k * 1000u;
    f->status = 0;
    return MW_OK;
}
static int f_write(mw_dev *d, double F, int amp)
{
    (void)d;
    if (fk.nw < MAXW) {
        fk.F[fk.nw] = F;
        fk.amp[fk.nw] = amp;
        fk.wk[fk.nw] = fk.k - 1;
        fk.t_write[fk.nw] = mw_now_ns();
        fk.nw++;
    }
    return MW_OK;
}
static const char *f_err(mw_dev *d) { (void)d; return "scripted"; }
static const struct mw_backend fake_backend = { "fake", f_open, f_close, f_read, f_write, f_err };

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
static int g_strobe(void *ctx, int level) { (void)ctx; (void)level; return MW_OK; }
static const mw_gpio_ops fake_gpio = { g_open, g_close, g_set_amp, g_estop, g_strobe };

static void base_cfg(mw_rt_config *c)
{
    char msg[200];
    mw_rt_config_default(c);
    strcpy(c->device, "custom");
    c->m = 0.1; c->b = 0.05; c->c = 0.02; c->delta = 1e-6;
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
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.fault_cycle, 0);
    CHECK_EQ_INT(fk.nw, 1);
    CHECK_EQ_INT(fk.amp[0], 0);
    CHECK_EQ_INT(fk.gpio_amp, 0);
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

int main(void)
{
    test_startup_and_sign();
    test_estop();
    test_faults();
    return check_report("test_rt_loop");
}
