/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_usb.c: the libusb backend of mwidth-rtd against an emulated USB
 * encoder+actuator. umockdev presents a device (VID:PID 1209:4d57, one vendor
 * interface, interrupt endpoints 0x81 IN and 0x01 OUT, 16-byte packets) to the
 * real, unmodified libusb and answers its usbfs ioctls from a handler: IN URBs
 * get encoder frames of rt/frame.h with the counts of the library's plant
 * simulator, OUT URBs are parsed and their force advances the plant by one
 * period (lock-step, T = 10 ms because an emulated round trip takes ~1 ms;
 * the device clock in the frames advances by exactly T per frame).
 * The emulated firmware keeps the device side of the contract in rt/frame.h:
 * its output stage follows the last valid OUT frame (force, amplifier enable),
 * its IN status reports the stage (MW_IN_AMP_ENABLED), and its watchdog thread
 * zeroes the stage when no valid OUT frame has arrived for WATCHDOG_MS.
 * Faults injected at cycle 8: unplug, IN stall, IN timeout, short frame,
 * corrupt frame, stale sequence, device e-stop, sequence gap, reversal,
 * replay, device-time jump, too-fast and too-slow frames, an output stage
 * that does not follow the enable, OUT stall, OUT timeout; e-stop asserted
 * from the first frame. Each must end with the right fault and message and,
 * where the device still takes commands, a last OUT frame with zero force and
 * the amplifier-enable flag clear; where it does not, the device watchdog
 * must zero the stage. Then > 65 536 cycles in fast mode (T = 50 us, overruns
 * tolerated: the loop runs back to back) across the 2^16 sequence wrap and
 * the 2^32 us clock wrap; and a daemon killed with SIGKILL in a child
 * process: the watchdog must zero the device's output within WATCHDOG_MS.
 * Run with build/tests/rt/libmwalloc.so preloaded (before umockdev's, as
 * `make test-rt` does), it also counts every allocation of the loop thread,
 * libusb's and libc's included, over 50 emulated cycles: there must be none.
 * Must run under umockdev-wrapper (exit 77 = skipped, as libfprint does). */
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <linux/usbdevice_fs.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>
#include <glib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/file.h>
#include <umockdev.h>
#include <dlfcn.h>
#include <libusb.h>

#include "check.h"
#include "timescale.h"
#include "frame.h"
#include "rtd.h"
#include "mwidth.h"
#include "mwidth/plant.h"

enum { F_NONE, F_UNPLUG, F_STALL, F_TIMEOUT, F_SHORT, F_CORRUPT, F_STALE, F_ESTOP,
       F_GAP_OK, F_GAP, F_REVERSE, F_REPLAY, F_TJUMP, F_TFAST, F_TSLOW, F_AMP_DEAD,
       F_OUT_STALL, F_OUT_TIMEOUT, F_ESTOP_START };
#define MAXQ 8
#define MAXOUT 4096
/* the emulated firmware's watchdog [ms]: 100 times the time scale (timescale.h:
 * the gate's factor, at least 5 under valgrind, where one emulated cycle of
 * the daemon takes ~20 ms, or the machine's measured slowness), measured
 * again for each row; it and the daemon's transfer timeout are the test's
 * only wall-clock deadlines: the faults themselves are counted in frames */
static int WATCHDOG_MS = 100;
static double SCALE = 1.0, SCALE_MIN = 1.0, SCALE_MAX = 1.0;
static int slack_ms(int nominal) { return (int)(nominal * SCALE + 0.5); }
#ifndef WRAP_CYCLES
#define WRAP_CYCLES 65600            /* > 2^16 */
#endif

typedef struct emu {
    GMutex lock;
    int fault, fault_at;
    int cycle;                       /* IN frames produced */
    uint16_t seq;
    uint32_t devk;                   /* device periods elapsed (lost frames included) */
    uint32_t t0_us, T_us;            /* device clock: t0 + devk T, modulo 2^32 */
    mw_frame_in hist[4];             /* the last IN frames sent (replay) */
    mw_plant plant;
    double T;
    /* the output stage and its watchdog */
    int stage_on;                    /* amplifier enabled */
    int32_t stage_un;                /* force applied [uN] */
    int64_t t_last_out_ns;           /* last valid OUT frame [CLOCK_MONOTONIC ns], 0: none yet */
    int wd_trips;
    int64_t wd_trip_ns, wd_trip_elapsed_ns;
    long nout_total;
    mw_frame_out last_out;           /* the last valid OUT frame */
    UMockdevIoctlData *ready[MAXQ];  /* completed URBs waiting for REAP */
    int ready_status[MAXQ], ready_len[MAXQ], nready;
    UMockdevIoctlData *discarded[MAXQ];
    int ndiscarded;
    UMockdevIoctlData *pending;      /* an IN URB held back (timeout fault) */
    int nout;
    mw_frame_out out[MAXOUT];
    int out_bad;                     /* OUT frames that failed to parse */
    int nin;
    int32_t in_counts[MAXOUT];       /* counts sent in each IN frame */
} emu;

static emu E;
static volatile int wd_quit;

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* the firmware watchdog: every millisecond, a stage not refreshed by a valid
 * OUT frame for WATCHDOG_MS is zeroed (force 0, amplifier disabled) */
static gpointer watchdog(gpointer unused)
{
    (void)unused;
    while (!wd_quit) {
        struct timespec ms = {0, 1000000};
        int64_t t;
        nanosleep(&ms, NULL);
        g_mutex_lock(&E.lock);
        t = now_ns();
        if (E.t_last_out_ns && (E.stage_on || E.stage_un) &&
            t - E.t_last_out_ns > (int64_t)WATCHDOG_MS * 1000000) {
            E.stage_on = 0;
            E.stage_un = 0;
            E.wd_trips++;
            E.wd_trip_ns = t;
            E.wd_trip_elapsed_ns = t - E.t_last_out_ns;
        }
        g_mutex_unlock(&E.lock);
    }
    return NULL;
}

static void push_ready(UMockdevIoctlData *d, int status, int len)
{
    if (E.nready < MAXQ) {
        E.ready[E.nready] = umockdev_ioctl_data_ref(d);
        E.ready_status[E.nready] = status;
        E.ready_len[E.nready] = len;
        E.nready++;
    }
}

static void fill_in_frame(unsigned char *buf, int *len)
{
    mw_frame_in f;
    int k = E.cycle++;
    int faulty = E.fault != F_NONE && k >= E.fault_at;
    if (faulty && E.fault == F_STALE) {
        f = E.hist[0];                       /* the same frame again */
    } else {
        int lost = faulty && k == E.fault_at ? (E.fault == F_GAP_OK ? 2 : E.fault == F_GAP ? 3 : 0) : 0;
        E.seq = (uint16_t)(E.seq + 1 + lost);      /* F_GAP_OK: within max_lost_frames = 2 */
        E.devk += (uint32_t)(1 + lost);
        f.seq = E.seq;
        if (faulty && E.fault == F_REVERSE)
            f.seq = (uint16_t)(E.seq - 2 * (k - E.fault_at + 1));   /* 108 -> 107 -> 106 */
        f.counts = mw_plant_counts(&E.plant);
        f.t_us = E.t0_us + E.devk * E.T_us;
        if (faulty && E.fault == F_TJUMP)
            f.t_us += 1000000u;
        if (faulty && E.fault == F_TFAST)
            f.t_us -= E.T_us / 2;
        if (faulty && E.fault == F_TSLOW)
            f.t_us += E.T_us / 2;
        f.status = E.stage_on ? MW_IN_AMP_ENABLED : 0;
        if ((faulty && E.fault == F_ESTOP) || E.fault == F_ESTOP_START)
            f.status |= MW_IN_ESTOP;
        if (faulty && E.fault == F_REPLAY)
            f = E.hist[1];                   /* the frame before the last one, again */
    }
    if (E.nin < MAXOUT)
        E.in_counts[E.nin++] = f.counts;
    memmove(&E.hist[1], &E.hist[0], 3 * sizeof E.hist[0]);
    E.hist[0] = f;
    mw_frame_encode_in(&f, buf);
    *len = MW_FRAME_LEN;
    if (faulty && E.fault == F_SHORT)
        *len = 10;
    if (faulty && E.fault == F_CORRUPT)
        buf[5] ^= 0x40;
}

static gboolean on_ioctl(UMockdevIoctlBase *h, UMockdevIoctlClient *client, gpointer user)
{
    gulong req = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData *arg = umockdev_ioctl_client_get_arg(client);
    (void)h; (void)user;
    g_mutex_lock(&E.lock);
    switch (req) {
    case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData *d = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), NULL);
        *(guint32 *)d->data = USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                              USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        umockdev_ioctl_data_unref(d);
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    case USBDEVFS_CLAIMINTERFACE:
    case USBDEVFS_RELEASEINTERFACE:
    case USBDEVFS_CLEAR_HALT:
    case USBDEVFS_RESET:
    case USBDEVFS_RESETEP:
    case USBDEVFS_DISCONNECT_CLAIM:
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    case USBDEVFS_IOCTL:
    case USBDEVFS_CONNECTINFO:
    case USBDEVFS_GETDRIVER:
        umockdev_ioctl_client_complete(client, -1, ENODATA);
        break;
    case USBDEVFS_SUBMITURB: {
        UMockdevIoctlData *ud = umockdev_ioctl_data_resolve(arg, 0, sizeof(struct usbdevfs_urb), NULL);
        struct usbdevfs_urb *urb = ud ? (struct usbdevfs_urb *)ud->data : NULL;
        UMockdevIoctlData *bd = urb ? umockdev_ioctl_data_resolve(ud, G_STRUCT_OFFSET(struct usbdevfs_urb, buffer),
                                                                  (gsize)urb->buffer_length, NULL) : NULL;
        int faulty = E.fault != F_NONE && E.cycle >= E.fault_at;
        if (!bd) {             /* the client went away mid-request (the SIGKILL row) */
            if (ud)
                umockdev_ioctl_data_unref(ud);
            umockdev_ioctl_client_complete(client, -1, ENODEV);
            break;
        }
        if (E.fault == F_UNPLUG && faulty) {
            umockdev_ioctl_client_complete(client, -1, ENODEV);
        } else if (urb->endpoint == 0x81) {
            if (faulty && E.fault == F_TIMEOUT) {
                E.pending = umockdev_ioctl_data_ref(ud);   /* never answered */
            } else if (faulty && E.fault == F_STALL) {
                E.cycle++;
                push_ready(ud, -EPIPE, 0);
            } else {
                int len;
                fill_in_frame((unsigned char *)bd->data, &len);
                push_ready(ud, 0, len);
            }
            umockdev_ioctl_client_complete(client, 0, 0);
        } else if (urb->endpoint == 0x01) {
            mw_frame_out o;
            if (faulty && E.fault == F_OUT_TIMEOUT) {
                E.pending = umockdev_ioctl_data_ref(ud);   /* never answered, never applied */
            } else if (faulty && E.fault == F_OUT_STALL) {
                push_ready(ud, -EPIPE, 0);                 /* endpoint halted: not applied */
            } else {
                if (mw_frame_parse_out((const uint8_t *)bd->data, (size_t)urb->buffer_length, &o, NULL) == MW_OK) {
                    /* the output stage follows every valid OUT frame (and feeds the watchdog) */
                    E.stage_on = (o.flags & MW_OUT_AMP_ENABLE) && !(faulty && E.fault == F_AMP_DEAD);
                    E.stage_un = E.stage_on ? o.force_un : 0;
                    E.t_last_out_ns = now_ns();
                    if (E.nout < MAXOUT)
                        E.out[E.nout++] = o;
                    E.nout_total++;
                    E.last_out = o;
                    mw_plant_advance(&E.plant, E.stage_un / MW_FORCE_UN_PER_N, 0.0);
                } else {
                    E.out_bad++;
                }
                push_ready(ud, 0, urb->buffer_length);
            }
            umockdev_ioctl_client_complete(client, 0, 0);
        } else {
            umockdev_ioctl_client_complete(client, -1, EINVAL);
        }
        umockdev_ioctl_data_unref(bd);
        umockdev_ioctl_data_unref(ud);
        break;
    }
    case USBDEVFS_REAPURB:
    case USBDEVFS_REAPURBNDELAY: {
        UMockdevIoctlData *ud = NULL, *p;
        int status = 0, len = 0, i;
        if (E.ndiscarded) {
            ud = E.discarded[0];
            status = -ENOENT;
            for (i = 1; i < E.ndiscarded; i++) E.discarded[i - 1] = E.discarded[i];
            E.ndiscarded--;
        } else if (E.nready) {
            ud = E.ready[0];
            status = E.ready_status[0];
            len = E.ready_len[0];
            for (i = 1; i < E.nready; i++) {
                E.ready[i - 1] = E.ready[i];
                E.ready_status[i - 1] = E.ready_status[i];
                E.ready_len[i - 1] = E.ready_len[i];
            }
            E.nready--;
        }
        if (!ud) {
            umockdev_ioctl_client_complete(client, -1, EAGAIN);
            break;
        }
        ((struct usbdevfs_urb *)ud->data)->status = status;
        ((struct usbdevfs_urb *)ud->data)->actual_length = len;
        p = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpointer), NULL);
        if (!p) {
            umockdev_ioctl_data_unref(ud);
            umockdev_ioctl_client_complete(client, -1, ENODEV);
            break;
        }
        umockdev_ioctl_data_set_ptr(p, 0, ud);
        umockdev_ioctl_data_unref(p);
        umockdev_ioctl_data_unref(ud);
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    case USBDEVFS_DISCARDURB:
        if (E.pending && arg && E.pending->client_addr == (gulong)(*(void **)arg->data)) {
            if (E.ndiscarded < MAXQ)
                E.discarded[E.ndiscarded++] = E.pending;
            E.pending = NULL;
            umockdev_ioctl_client_complete(client, 0, 0);
        } else {
            umockdev_ioctl_client_complete(client, -1, EINVAL);
        }
        break;
    default:
        g_mutex_unlock(&E.lock);
        return FALSE;
    }
    g_mutex_unlock(&E.lock);
    return TRUE;
}

static void emu_reset_T(int fault, double T)
{
    mw_plant_config pc;
    double sc = mw_test_time_scale();     /* the load of the moment, before the row */
    int i;
    g_mutex_lock(&E.lock);
    SCALE = sc > SCALE_MIN ? sc : SCALE_MIN;
    if (SCALE > SCALE_MAX)
        SCALE_MAX = SCALE;
    WATCHDOG_MS = slack_ms(100);
    for (i = 0; i < E.nready; i++)
        umockdev_ioctl_data_unref(E.ready[i]);
    for (i = 0; i < E.ndiscarded; i++)
        umockdev_ioctl_data_unref(E.discarded[i]);
    if (E.pending)
        umockdev_ioctl_data_unref(E.pending);
    E.fault = fault;
    E.fault_at = 8;
    E.cycle = 0;
    E.seq = 100;
    E.devk = 0;
    E.t0_us = 5000000u;
    E.T_us = (uint32_t)(T * 1e6 + 0.5);
    memset(E.hist, 0, sizeof E.hist);
    E.nout = 0;
    E.nout_total = 0;
    memset(&E.last_out, 0, sizeof E.last_out);
    E.nin = 0;
    E.out_bad = 0;
    E.nready = E.ndiscarded = 0;
    E.pending = NULL;
    E.stage_on = 0;
    E.stage_un = 0;
    E.t_last_out_ns = 0;
    E.wd_trips = 0;
    E.wd_trip_ns = E.wd_trip_elapsed_ns = 0;
    E.T = T;
    mw_plant_config_default(&pc);
    mw_device_preset("phantom-l2", &pc.dev);
    mw_env_preset("none", &pc.env);
    pc.T = E.T;
    pc.F_act_max = 12.0;
    mw_plant_init(&E.plant, &pc, NULL);
    mw_plant_reset(&E.plant, 0.01, 0.0);     /* start off zero: 10 mm */
    g_mutex_unlock(&E.lock);
}

static void emu_reset(int fault)
{
    emu_reset_T(fault, 0.01);
}

static void base_cfg(mw_rt_config *c, double duration_s)
{
    char msg[200];
    mw_rt_config_default(c);
    c->backend = MW_BACKEND_USB;
    c->period_us = 10000;
    c->timeout_ms = slack_ms(30);          /* an emulated round trip on a loaded machine */
    c->duration_s = duration_s;
    c->dma_latency = 0;
    c->priority = 1;
    c->overrun_us = 9000;
    c->overrun_fault_us = slack_ms(1000) * 1000 < 10000000 ? slack_ms(1000) * 1000 : 10000000;
    c->overrun_max_consecutive = 100000;
    c->M = 0.0;
    mw_rt_config_finish(c, msg, sizeof msg);
}

static int run(const mw_rt_config *c, mw_rtd_result *r)
{
    mw_rtd_hooks h;
    FILE *devnull = fopen("/dev/null", "w");
    int rc;
    memset(&h, 0, sizeof h);
    h.out = devnull;
    h.err = devnull;
    rc = mw_rtd_run(c, &h, r);
    fclose(devnull);
    return rc;
}

/* the device's last command: zero force, amplifier-enable clear */
static void check_device_safe(void)
{
    CHECK(E.nout > 0);
    if (E.nout > 0) {
        CHECK_EQ_INT(E.out[E.nout - 1].force_un, 0);
        CHECK_EQ_INT(E.out[E.nout - 1].flags, 0);
    }
    CHECK_EQ_INT(E.out_bad, 0);
}

static void test_closed_loop(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    long sum_un = 0;
    int i, amp_first = -1, echo_bad = 0;
    base_cfg(&c, 0.4);
    c.experiment = MW_EXP_IMPULSE;         /* 0.2 N for 2 periods at t = 0.1 s */
    c.exp_amplitude = 0.2;
    c.exp_start_s = 0.1;
    c.exp_width_s = 0.02;
    emu_reset(F_NONE);
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.cycles, 40);
    CHECK_EQ_INT(E.nout, 41);              /* one command per cycle plus the final zero */
    for (i = 0; i < E.nout; i++) {
        sum_un += E.out[i].force_un;
        if ((E.out[i].flags & MW_OUT_AMP_ENABLE) && amp_first < 0)
            amp_first = i;
        if (i < 40 && E.out[i].echo_seq != (uint16_t)(101 + i))
            echo_bad++;
    }
    /* M = 0: the law gives 0 N, the device receives exactly the impulse, 2 x 0.2 N */
    CHECK_EQ_INT(sum_un, 400000);
    CHECK_EQ_INT(amp_first, 2);            /* after valid_frames = 3 IN frames */
    CHECK_EQ_INT(echo_bad, 0);
    CHECK(mw_plant_position(&E.plant) > 0.01);   /* pushed in +x */
    printf("usb closed loop: %d cycles, %d OUT frames, sum F = %.6f N, device x = %.6f m, p99.9 %d us\n",
           (int)r.cycles, E.nout, sum_un * 1e-6, mw_plant_position(&E.plant), r.p999_us);
    check_device_safe();
}

/* eq. 4 written out here, independently of lib/: D(z) primed at the first
 * sample (device at rest), two first-order sections y = a y + (1 - a) u,
 * a = exp(-2 pi f0 T); then the actuator command F_act = -F (eq. 40) */
static void test_rendered_mass(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    const double M = 0.03, T = 0.01, f0 = 5.0, delta = 52.5e-6, A = 0.2;
    double a = exp(-2 * 3.14159265358979323846 * f0 * T), x1, x2, y1 = 0, y2 = 0;
    int i, bad = 0, moving = 0;
    base_cfg(&c, 0.5);
    c.M = M;
    c.f0 = f0;
    c.experiment = MW_EXP_IMPULSE;
    c.exp_amplitude = A;
    c.exp_start_s = 0.1;
    c.exp_width_s = 0.02;
    emu_reset(F_NONE);
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(E.nin, 50);
    x1 = x2 = E.in_counts[0] * delta;
    for (i = 0; i < 50 && i < E.nout; i++) {
        double x = E.in_counts[i] * delta, acc = (x - 2 * x1 + x2) / (T * T), F, want;
        y1 = a * y1 + (1 - a) * acc;
        y2 = a * y2 + (1 - a) * y1;
        F = M * y2;
        want = (i >= 2 ? -F : 0.0) + (i >= 10 && i < 12 ? A : 0.0);
        if (fabs(E.out[i].force_un * 1e-6 - want) > 1e-6)
            bad++;
        if (F != 0.0)
            moving++;
        x2 = x1;
        x1 = x;
    }
    CHECK_EQ_INT(bad, 0);
    CHECK(moving > 20);          /* the law really rendered a force after the impulse */
    check_device_safe();
}

enum { DEV_SAFE, DEV_UNPLUGGED, DEV_WATCHDOG };

/* waits (bounded) for the firmware watchdog and checks it zeroed the stage
 * WATCHDOG_MS after the last valid OUT frame; the slack covers the 1 ms tick
 * and thread scheduling under valgrind */
static void check_watchdog_zeroed(const char *row)
{
    int i, trips = 0;
    for (i = 0; i < WATCHDOG_MS + 3000 && !trips; i++) {
        struct timespec ms = {0, 1000000};
        nanosleep(&ms, NULL);
        g_mutex_lock(&E.lock);
        trips = E.wd_trips;
        g_mutex_unlock(&E.lock);
    }
    g_mutex_lock(&E.lock);
    CHECK_EQ_INT(E.wd_trips, 1);
    CHECK_EQ_INT(E.stage_on, 0);
    CHECK_EQ_INT(E.stage_un, 0);
    CHECK(E.wd_trip_elapsed_ns > (int64_t)WATCHDOG_MS * 1000000);
    CHECK(E.wd_trip_elapsed_ns < (int64_t)(WATCHDOG_MS + slack_ms(200)) * 1000000);
    printf("%s: device watchdog zeroed the output %.1f ms after the last valid OUT frame\n", row,
           E.wd_trip_elapsed_ns / 1e6);
    g_mutex_unlock(&E.lock);
}

static void test_fault_exit(int fault, int want_exit, int want_code, int want_cycle, const char *want_msg,
                            int device)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.4);
    emu_reset(fault);
    CHECK_EQ_INT(run(&c, &r), want_exit);
    CHECK_EQ_INT(r.fault, want_code);
    if (want_cycle >= 0)
        CHECK_EQ_INT(r.fault_cycle, want_cycle);
    CHECK(strstr(r.message, want_msg) != NULL);
    if (!strstr(r.message, want_msg))
        fprintf(stderr, "fault %d: message \"%s\", wanted \"%s\"\n", fault, r.message, want_msg);
    CHECK_EQ_INT(r.amp_on_at_exit, 0);
    printf("usb fault %d: exit %d, cycle %d: %s\n", fault, r.exit_code, (int)r.fault_cycle, r.message);
    if (device == DEV_SAFE) {
        /* the zero command is the OUT frame of the fault cycle: within one period */
        check_device_safe();
        CHECK_EQ_INT(E.nout, (int)r.fault_cycle + 1);
        CHECK(strstr(r.message, "force zeroed, amplifier off") != NULL);
        g_mutex_lock(&E.lock);
        CHECK_EQ_INT(E.stage_on, 0);
        CHECK_EQ_INT(E.stage_un, 0);
        CHECK_EQ_INT(E.wd_trips, 0);
        g_mutex_unlock(&E.lock);
    } else if (device == DEV_UNPLUGGED) {   /* nothing reached the device after the fault cycle */
        CHECK(E.nout <= 8);
    } else {   /* the OUT pipe is gone: the daemon says so, the watchdog stops the stage */
        CHECK(strstr(r.message, "NOT delivered") != NULL);
        CHECK(strstr(r.message, "only the device watchdog can stop the output") != NULL);
        CHECK(E.nout > 0 && (E.out[E.nout - 1].flags & MW_OUT_AMP_ENABLE));   /* last valid: amp on */
        check_watchdog_zeroed(fault == F_OUT_STALL ? "usb OUT stall" : "usb OUT timeout");
    }
}

static void test_fault(int fault, int want_code, const char *want_msg, int device_reachable)
{
    test_fault_exit(fault, 1, want_code, -1, want_msg, device_reachable ? DEV_SAFE : DEV_UNPLUGGED);
}

static void test_gap_within_bound(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.2);
    emu_reset(F_GAP_OK);
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.frames_lost, 2);
    CHECK_EQ_INT(r.cycles, 20);
    printf("usb sequence gap of 2: exit 0, %llu frames lost\n", (unsigned long long)r.frames_lost);
    check_device_safe();
}

/* more than 2^16 cycles back to back: T = 50 us, the emulated round trip is
 * longer, so every cycle overruns (tolerated) and the loop runs as fast as the
 * emulation answers; the device clock starts 1 s before its 2^32 us wrap */
/* a second instance: the device node is flock'ed by the first; here the test
 * holds the lock itself (flock conflicts between two open files, in one
 * process as in two) */
/* allocations inside shared libraries, on the loop thread, while running:
 * the LD_PRELOAD counter (tests/rt/alloc_preload.c) */
typedef void (*alloc_arm_fn)(int);
typedef long (*alloc_count_fn)(void);
static alloc_arm_fn alloc_arm;
static alloc_count_fn alloc_count, alloc_emulated;
static int alloc_cycle;
static long alloc_seen = -1, alloc_seen_emulated = -1;
enum { ALLOC_ARM_AT = 5, ALLOC_END_AT = 55 };

static int a_open(mw_dev **d, const mw_rt_config *cfg, char *msg, size_t len)
{
    return mw_backend_usb.open(d, cfg, msg, len);
}
static void a_close(mw_dev *d) { mw_backend_usb.close(d); }
static int a_read(mw_dev *d, mw_sample *f)
{
    if (alloc_cycle == ALLOC_ARM_AT)
        alloc_arm(1);
    if (alloc_cycle == ALLOC_END_AT) {
        alloc_seen = alloc_count();
        alloc_seen_emulated = alloc_emulated();
        alloc_arm(0);
    }
    alloc_cycle++;
    return mw_backend_usb.read_counts(d, f);
}
static int a_write(mw_dev *d, double F, int amp) { return mw_backend_usb.write_force(d, F, amp); }
static const char *a_err(mw_dev *d) { return mw_backend_usb.last_error(d); }

static void test_loop_allocations(void)
{
    static const struct mw_backend counting_usb = {
        "usb", "usb backend, allocations counted", MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
        a_open, a_close, a_read, a_write, a_err
    };
    mw_rt_config c;
    mw_rtd_hooks h;
    mw_rtd_result r;
    libusb_context *ctx = NULL;
    FILE *devnull;
    alloc_arm = (alloc_arm_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "mw_alloc_counter_arm");
    alloc_count = (alloc_count_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "mw_alloc_counter_count");
    alloc_emulated = (alloc_count_fn)(uintptr_t)dlsym(RTLD_DEFAULT, "mw_alloc_counter_emulated");
    if (!alloc_arm || !alloc_count || !alloc_emulated) {
        printf("usb loop allocations: SKIP (run with LD_PRELOAD=build/tests/rt/libmwalloc.so first)\n");
        return;
    }
    /* the counter sees allocations made inside a shared library */
    alloc_arm(1);
    if (libusb_init(&ctx) == 0)
        libusb_exit(ctx);
    alloc_arm(0);
    CHECK(alloc_count() > 0);
    base_cfg(&c, 0.6);
    c.M = 0.02;
    emu_reset(F_NONE);
    devnull = fopen("/dev/null", "w");
    memset(&h, 0, sizeof h);
    h.backend = &counting_usb;
    h.out = devnull;
    h.err = devnull;
    CHECK_EQ_INT(mw_rtd_run(&c, &h, &r), 0);
    fclose(devnull);
    CHECK_EQ_INT(r.cycles, 60);
    CHECK_EQ_INT(alloc_seen, 0);
    printf("usb loop allocations in cycles %d..%d: %ld (on the loop thread, libusb and libc included; "
           "%ld more inside the emulator's ioctl handling)\n", ALLOC_ARM_AT, ALLOC_END_AT, alloc_seen,
           alloc_seen_emulated);
}

static void test_device_lock(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    int fd = open("/dev/bus/usb/001/002", O_RDONLY | O_NONBLOCK);
    CHECK(fd >= 0);
    if (fd < 0)
        return;
    CHECK_EQ_INT(flock(fd, LOCK_EX | LOCK_NB), 0);
    base_cfg(&c, 0.1);
    emu_reset(F_NONE);
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK(strstr(r.message, "usb: device /dev/bus/usb/001/002: in use by another mwidth-rtd (locked)") != NULL);
    CHECK_EQ_INT(E.nout, 0);               /* nothing was commanded */
    printf("usb second instance: %s\n", r.message);
    close(fd);
    /* released: the daemon runs */
    emu_reset(F_NONE);
    CHECK_EQ_INT(run(&c, &r), 0);
}

static void test_wraps(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    char msg[200];
    const char *pre = getenv("LD_PRELOAD");
    /* under valgrind (~20 ms per emulated cycle), or with MW_RT_USB_SHORT set
     * (`make test`, the fast suite; `make test-all` runs the full 2^16), the
     * run starts 1000 frames before both wraps and lasts 1500 cycles: the same
     * two wraps, not 2^16 cycles back to back */
    const int valgrind = pre && strstr(pre, "vgpreload") != NULL;
    const int vg = valgrind || getenv("MW_RT_USB_SHORT") != NULL;
    const long N = vg ? 1500 : WRAP_CYCLES;
    uint32_t t_before_wrap_us = vg ? 1000u * 50u : 1000000u;
    int64_t t0;
    mw_rt_config_default(&c);
    c.backend = MW_BACKEND_USB;
    c.period_us = 50;
    c.frame_dt_tol_us = 10;
    c.timeout_ms = 1000;
    c.duration_s = N * 50e-6;
    c.dma_latency = 0;
    c.priority = 1;
    c.overrun_us = 1000000;
    c.overrun_fault_us = 10000000;
    c.overrun_max_consecutive = 1000000;
    c.histogram_us = 100;
    c.ring_records = 64;
    c.M = 0.0;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    emu_reset_T(F_NONE, 50e-6);
    g_mutex_lock(&E.lock);
    E.t0_us = 4294967295u - (t_before_wrap_us - 1u);
    if (vg)
        E.seq = 65535 - 1000;
    g_mutex_unlock(&E.lock);
    t0 = now_ns();
    CHECK_EQ_INT(run(&c, &r), 0);
    CHECK_EQ_INT(r.fault, 0);
    CHECK_EQ_INT(r.cycles, N);
    CHECK_EQ_INT(r.frames_lost, 0);
    g_mutex_lock(&E.lock);
    CHECK_EQ_INT(E.cycle, N);
    CHECK_EQ_INT(E.nout_total, N + 1);          /* one per cycle plus the final zero */
    CHECK_EQ_INT(E.out_bad, 0);
    CHECK_EQ_INT(E.seq, ((vg ? 64535 : 100) + N) % 65536);     /* wrapped once */
    CHECK(E.hist[0].t_us < 4000000u);           /* the device clock wrapped too */
    CHECK_EQ_INT(E.last_out.echo_seq, ((vg ? 64535 : 100) + N) % 65536);
    CHECK_EQ_INT(E.last_out.force_un, 0);
    CHECK_EQ_INT(E.last_out.flags, 0);
    g_mutex_unlock(&E.lock);
    printf("usb wrap%s: %ld cycles across the 2^16 sequence and 2^32 us clock wraps in %.1f s: %s\n",
           valgrind ? " (valgrind: short run)" : vg ? " (short run)" : "", (long)r.cycles, (now_ns() - t0) / 1e9, r.message);
}

/* host death: the daemon runs in a forked child on the same testbed and is
 * killed with SIGKILL while it commands 0.01 N with the amplifier on; nothing
 * more reaches the device, and its watchdog must zero the output within
 * WATCHDOG_MS */
static void test_host_death(void)
{
    mw_rt_config c;
    pid_t pid;
    int st = 0, i, ready = 0;
    long n_at_kill = 0;
    int64_t t_kill = 0;
    base_cfg(&c, 0);                         /* until killed */
    c.experiment = MW_EXP_IMPULSE;
    c.exp_amplitude = 0.01;
    c.exp_start_s = 0.0;
    c.exp_width_s = 10.0;
    emu_reset(F_NONE);
    fflush(stdout);
    fflush(stderr);
    pid = fork();
    if (pid == 0) {
        mw_rtd_result r;
        run(&c, &r);
        _exit(3);                            /* not reached: killed first */
    }
    CHECK(pid > 0);
    if (pid <= 0)
        return;
    for (i = 0; i < 60000 && !ready; i++) {  /* at most 60 s for 20 commands */
        struct timespec ms = {0, 1000000};
        nanosleep(&ms, NULL);
        g_mutex_lock(&E.lock);
        ready = E.nout_total >= 20 && E.stage_on && E.stage_un == 10000;
        if (ready) {                         /* killed in the state just checked */
            n_at_kill = E.nout_total;
            CHECK_EQ_INT(E.wd_trips, 0);     /* the running daemon fed the watchdog */
            t_kill = now_ns();
            kill(pid, SIGKILL);
        }
        g_mutex_unlock(&E.lock);
    }
    CHECK(ready);
    if (!ready)
        kill(pid, SIGKILL);
    waitpid(pid, &st, 0);
    CHECK(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL);
    if (!ready)
        return;
    check_watchdog_zeroed("usb host death (SIGKILL)");
    g_mutex_lock(&E.lock);
    /* nothing after the death but a command already on its way */
    CHECK(E.nout_total - n_at_kill <= 1);
    CHECK_EQ_INT(E.last_out.force_un, 10000);   /* the daemon's last word was 0.01 N, amp on */
    CHECK(E.last_out.flags & MW_OUT_AMP_ENABLE);
    CHECK(E.wd_trip_ns - t_kill < (int64_t)(WATCHDOG_MS + slack_ms(200)) * 1000000);
    printf("usb host death: %ld OUT frames, SIGKILL, output zeroed %.1f ms after the kill\n",
           n_at_kill, (E.wd_trip_ns - t_kill) / 1e6);
    g_mutex_unlock(&E.lock);
}

int main(void)
{
    UMockdevTestbed *tb;
    UMockdevIoctlBase *handler;
    GThread *wd;
    GError *gerr = NULL;
    const char *pre = getenv("LD_PRELOAD");
    if (!pre || !strstr(pre, "libumockdev-preload")) {
        fprintf(stderr, "test_rt_usb: SKIP: not running under umockdev-wrapper\n");
        return 77;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (strstr(pre, "vgpreload") && SCALE_MIN < 5.0)
        SCALE_MIN = 5.0;
    if (mw_test_env_scale() > SCALE_MIN)
        SCALE_MIN = mw_test_env_scale();
    g_mutex_init(&E.lock);
    wd = g_thread_new("watchdog", watchdog, NULL);
    tb = umockdev_testbed_new();
    handler = umockdev_ioctl_base_new();
    g_signal_connect(handler, "handle-ioctl", G_CALLBACK(on_ioctl), NULL);
    if (!umockdev_testbed_attach_ioctl(tb, "/dev/bus/usb/001/002", handler, &gerr)) {
        fprintf(stderr, "test_rt_usb: attach_ioctl: %s\n", gerr ? gerr->message : "?");
        return 1;
    }
    umockdev_testbed_add_from_string(tb,
        "P: /devices/pci0000:00/usb1/1-1\n"
        "N: bus/usb/001/002\n"
        "E: SUBSYSTEM=usb\n"
        "E: DEVNAME=/dev/bus/usb/001/002\n"
        "E: DEVTYPE=usb_device\n"
        "E: BUSNUM=001\n"
        "E: DEVNUM=002\n"
        "A: busnum=1\\n\n"
        "A: devnum=2\\n\n"
        "A: bConfigurationValue=1\\n\n"
        "A: speed=12\\n\n"
        "A: idVendor=1209\\n\n"
        "A: idProduct=4d57\\n\n"
        "H: descriptors=12010002000000400912574d000101020001"
        "090220000101008032" "0904000002ff000000" "07058103100001" "07050103100001\n",
        &gerr);
    if (gerr) {
        fprintf(stderr, "test_rt_usb: add device: %s\n", gerr->message);
        return 1;
    }
    test_closed_loop();
    test_rendered_mass();
    test_fault(F_STALL, MW_EIO, "LIBUSB_ERROR_PIPE", 1);
    test_fault(F_TIMEOUT, MW_ETIMEDOUT, "transfer timed out", 1);
    test_fault(F_SHORT, MW_EPROTO, "short frame", 1);
    test_fault(F_CORRUPT, MW_EPROTO, "CRC mismatch", 1);
    test_fault(F_STALE, MW_ESTALE, "sequence number did not advance", 1);
    test_fault(F_ESTOP, MW_ESTOP, "emergency stop asserted", 1);
    test_fault_exit(F_UNPLUG, 1, MW_ENODEV, 7, "device unplugged (MW_ENODEV; LIBUSB_ERROR_NO_DEVICE) at cycle 7; "
                    "zero-force, amplifier-off command NOT delivered (MW_ENODEV) and no GPIO amplifier line "
                    "configured: only the device watchdog can stop the output", DEV_UNPLUGGED);
    test_gap_within_bound();
    test_fault_exit(F_GAP, 1, MW_EIO, 8, "3 frames lost in a row (seq 112 after 108), more than "
                    "safety.max_lost_frames = 2", DEV_SAFE);
    test_fault_exit(F_REVERSE, 1, MW_ESTALE, 8, "sequence reversal: seq 107 is 1 behind the last seq 108", DEV_SAFE);
    test_fault_exit(F_REPLAY, 1, MW_ESTALE, 8, "replayed frame: seq 107 is 1 behind the last seq 108", DEV_SAFE);
    test_fault_exit(F_TJUMP, 1, MW_EPROTO, 8, "device time jump: frame spacing 1010000 us (seq 109 after 108)",
                    DEV_SAFE);
    test_fault_exit(F_TFAST, 1, MW_EPROTO, 8, "frames too fast: device-time spacing 5000 us (seq 109 after 108), "
                    "bound 9900..10100 us", DEV_SAFE);
    test_fault_exit(F_TSLOW, 1, MW_EPROTO, 8, "frames too slow: device-time spacing 15000 us (seq 109 after 108), "
                    "bound 9900..10100 us", DEV_SAFE);
    test_fault_exit(F_AMP_DEAD, 1, MW_ESTATE, 9, "device amplifier disabled while commanded on, 2 frames in a row",
                    DEV_SAFE);
    test_fault_exit(F_ESTOP_START, 2, MW_ESTOP, 0, "refused: emergency stop asserted at start (cycle 0)", DEV_SAFE);
    test_fault_exit(F_OUT_STALL, 1, MW_EIO, 7, "LIBUSB_ERROR_PIPE (endpoint stalled)) at cycle 7; zero-force, "
                    "amplifier-off command NOT delivered (MW_EIO)", DEV_WATCHDOG);
    test_fault_exit(F_OUT_TIMEOUT, 1, MW_ETIMEDOUT, 7, "transfer timed out (MW_ETIMEDOUT; LIBUSB_ERROR_TIMEOUT) at "
                    "cycle 7; zero-force, amplifier-off command NOT delivered (MW_ETIMEDOUT)", DEV_WATCHDOG);
    test_device_lock();
    test_loop_allocations();
    test_wraps();
    test_host_death();
    wd_quit = 1;
    g_thread_join(wd);
    g_object_unref(handler);
    g_object_unref(tb);
    printf("usb time scale (timescale.h): %.2f to %.2f (watchdog %d ms at the last row)\n",
           SCALE_MIN, SCALE_MAX, WATCHDOG_MS);
    return check_report("test_rt_usb");
}
