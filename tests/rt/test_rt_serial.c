/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_serial.c: the serial backend of mwidth-rtd against a fake device
 * on a pty. A thread holds the pty master and speaks rt/link.h as a device
 * does: it answers each HELLO with an IDENT, starts its IN frames then, and
 * answers every OUT frame with the next IN frame (lock-step: the test does not
 * depend on timing; T = 2 ms). Its output stage follows the last valid OUT
 * frame and its IN status reports it, as rt/frame.h asks.
 * The real daemon (mw_rtd_run, --backend serial) runs against it for:
 *  - identification: accepted; each mismatch (period, delta, protocol
 *    version, force unit, no watchdog, no IDENT at all) refused with its line
 *    before any OUT frame;
 *  - a clean run: every IN frame answered by one OUT frame echoing its seq, the
 *    impulse delivered exactly, the final zero-force frame;
 *  - byte errors on the device's line (a dropped data byte, a dropped
 *    delimiter, an inserted byte, an inserted 0x00, a flipped bit): the run
 *    goes on, the frames lost and the link's bad packets counted exactly as
 *    worked out here from the frame layout; three frames destroyed in a row,
 *    more than safety.max_lost_frames = 2: a fault with zero force commanded;
 *  - hangup mid-run (the master closed): MW_ENODEV, amplifier off, the zero
 *    command reported as not delivered; one OUT frame left unanswered: a
 *    repeat (force held) after serial.wait_us, nothing lost; a device that
 *    goes silent: stale after safety.stale_frames repeats; no first frame
 *    after the IDENT: a timeout; an unsolicited IDENT (a device restart): a
 *    fault; an IN frame of another version with a good CRC: MW_EPROTO;
 *  - exclusive open: the tty is TIOCEXCL while the daemon has it, and a
 *    second instance (the flock held) is refused. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "backend.h"
#include "config.h"
#include "frame.h"
#include "link.h"
#include "rtd.h"
#include "mwidth.h"

#define T_US 2000
#define MAXOUT 4096

enum { K_NONE, K_DROP, K_DROP_DELIM, K_INSERT, K_INSERT_ZERO, K_FLIP, K_BURST, K_HANGUP, K_SILENT,
       K_RESTART, K_BADVER, K_SKIP, K_NOFIRST };

typedef struct fake {
    pthread_mutex_t lock;
    pthread_t th;
    int master, running;
    volatile int quit;
    char slave[128];
    /* what it says it is */
    mw_link_ident ident;
    int mute;                  /* never answers a HELLO */
    /* the device */
    int started;
    uint16_t seq;
    uint32_t t_us;
    int nin;                   /* IN frames produced (destroyed ones included) */
    int stage_on;
    int32_t stage_un;
    int kind, at;              /* fault kind, at IN frame number `at` */
    int excl_seen;             /* the tty was exclusive when the HELLO came */
    int nout, out_bad;
    mw_frame_out out[MAXOUT];
    uint16_t in_seq[MAXOUT];   /* seq of the IN frame each OUT answered (the last one sent before it) */
    uint16_t last_sent_seq;
    long hellos;
} fake;

static fake F;

static void dev_write(const uint8_t *b, size_t n)
{
    size_t done = 0;
    while (done < n) {
        ssize_t w = write(F.master, b + done, n - done);
        if (w > 0)
            done += (size_t)w;
        else if (w < 0 && errno != EINTR && errno != EAGAIN)
            return;
    }
}

/* one IN frame's wire image (18 bytes) */
static size_t in_wire(uint8_t *w, int version)
{
    mw_frame_in f;
    uint8_t m[MW_FRAME_LEN];
    F.seq++;
    F.t_us += T_US;
    F.nin++;
    f.seq = F.seq;
    f.counts = 1000 + F.nin / 4;            /* a slow ramp: 13 um per period */
    f.t_us = F.t_us;
    f.status = F.stage_on ? MW_IN_AMP_ENABLED : 0;
    mw_frame_encode_in(&f, m);
    if (version != MW_FRAME_VERSION) {      /* good CRC, another version */
        m[1] = (uint8_t)version;
        m[14] = (uint8_t)mw_crc16(m, 14);
        m[15] = (uint8_t)(mw_crc16(m, 14) >> 8);
    }
    return mw_link_cobs_encode(m, MW_FRAME_LEN, w, 32);
}

/* the next IN frame, or at frame `at` the fault: the damaged frame and as
 * many following frames as the damage destroys plus one intact one, in one
 * write, as a free-running device would have sent them one period apart */
static void send_next(void)
{
    uint8_t w[256];
    size_t n = 0, k;
    if (F.kind == K_NONE || F.nin + 1 != F.at) {
        n = in_wire(w, MW_FRAME_VERSION);
        F.last_sent_seq = F.seq;
        dev_write(w, n);
        return;
    }
    switch (F.kind) {
    case K_DROP:                /* frame at loses byte 5 */
        n = in_wire(w, 1);
        memmove(w + 5, w + 6, n - 6);
        n--;
        n += in_wire(w + n, 1);
        break;
    case K_DROP_DELIM:          /* frame at loses its delimiter: glued to the next */
        n = in_wire(w, 1) - 1;
        n += in_wire(w + n, 1);
        n += in_wire(w + n, 1);
        break;
    case K_INSERT:              /* 0x55 inserted before byte 5 */
    case K_INSERT_ZERO:         /* 0x00 inserted: cut in two */
        n = in_wire(w, 1);
        memmove(w + 6, w + 5, n - 5);
        w[5] = F.kind == K_INSERT ? 0x55 : 0x00;
        n++;
        n += in_wire(w + n, 1);
        break;
    case K_FLIP:                /* one bit of the counts */
        n = in_wire(w, 1);
        w[7] ^= 0x10;
        n += in_wire(w + n, 1);
        break;
    case K_BURST:               /* three frames in a row damaged, then one intact */
        for (k = 0; k < 3; k++) {
            size_t m0 = n;
            n += in_wire(w + n, 1);
            w[m0 + 9] ^= 0x01;
        }
        n += in_wire(w + n, 1);
        break;
    case K_SILENT:
        return;                 /* never another frame */
    case K_SKIP:                /* this OUT frame gets no answer; the next one does */
        F.kind = K_NONE;
        return;
    case K_RESTART: {           /* boots again: the unsolicited IDENT */
        uint8_t m[MW_LINK_IDENT_LEN];
        mw_link_ident id = F.ident;
        id.nonce = 0;
        mw_link_encode_ident(&id, m);
        n = mw_link_cobs_encode(m, sizeof m, w, sizeof w);
        break;
    }
    case K_BADVER:
        n = in_wire(w, 2);
        break;
    default:
        n = in_wire(w, 1);
    }
    F.last_sent_seq = F.seq;
    dev_write(w, n);
}

static void on_msg(const uint8_t *m, size_t len)
{
    if (m[0] == MW_LINK_T_HELLO) {
        mw_link_hello h;
        uint8_t im[MW_LINK_IDENT_LEN], w[80];
        F.hellos++;
        if (F.mute || mw_link_parse_hello(m, len, &h, NULL) != MW_OK)
            return;
        {   /* the host holds the tty exclusively now: a second open fails (or,
             * for root, which TIOCEXCL lets through, TIOCGEXCL says so) */
            int fd = open(F.slave, O_RDWR | O_NOCTTY | O_NONBLOCK), v = 0;
            if (fd < 0)
                F.excl_seen = errno == EBUSY;
            else {
                F.excl_seen = ioctl(fd, TIOCGEXCL, &v) == 0 && v == 1;
                close(fd);
            }
        }
        F.ident.nonce = h.nonce;
        mw_link_encode_ident(&F.ident, im);
        dev_write(w, mw_link_cobs_encode(im, sizeof im, w, sizeof w));
        if (!F.started) {
            F.started = 1;
            if (F.kind != K_NOFIRST)
                send_next();
        }
    } else if (m[0] == MW_LINK_T_OUT) {
        mw_frame_out o;
        if (mw_frame_parse_out(m, len, &o, NULL) != MW_OK) {
            F.out_bad++;
            return;
        }
        F.stage_on = (o.flags & MW_OUT_AMP_ENABLE) != 0;
        F.stage_un = F.stage_on ? o.force_un : 0;
        if (F.nout < MAXOUT) {
            F.in_seq[F.nout] = F.last_sent_seq;
            F.out[F.nout] = o;
        }
        F.nout++;
        if (F.kind == K_HANGUP && F.nout == F.at) {
            close(F.master);        /* unplugged */
            F.master = -1;
            F.quit = 1;
            return;
        }
        send_next();
    }
}

static void *device(void *unused)
{
    mw_link_decoder d;
    uint8_t buf[512];
    (void)unused;
    mw_link_decoder_init(&d);
    while (!F.quit) {
        struct pollfd p;
        ssize_t n, i;
        p.fd = F.master;
        p.events = POLLIN;
        if (poll(&p, 1, 5) <= 0)
            continue;
        n = read(F.master, buf, sizeof buf);
        if (n <= 0) {
            struct timespec ms = {0, 1000000};
            nanosleep(&ms, NULL);    /* slave not open (yet, or any more) */
            continue;
        }
        pthread_mutex_lock(&F.lock);
        for (i = 0; i < n && !F.quit; i++)
            if (mw_link_push(&d, buf[i]) == MW_LINK_EV_MSG)
                on_msg(d.msg, d.msg_len);
        pthread_mutex_unlock(&F.lock);
    }
    return NULL;
}

static void fake_start(int kind, int at, const mw_rt_config *c)
{
    mw_device dev;
    char msg[160];
    pthread_mutex_destroy(&F.lock);
    memset(&F, 0, sizeof F);
    pthread_mutex_init(&F.lock, NULL);
    F.master = posix_openpt(O_RDWR | O_NOCTTY);
    CHECK(F.master >= 0);
    CHECK_EQ_INT(grantpt(F.master), 0);
    CHECK_EQ_INT(unlockpt(F.master), 0);
    snprintf(F.slave, sizeof F.slave, "%s", ptsname(F.master));
    F.kind = kind;
    F.at = at;
    F.seq = 500;
    F.t_us = 4000000000u;                   /* the device clock wraps during a run */
    CHECK_EQ_INT(mw_rt_device(c, &dev, msg, sizeof msg), 0);
    F.ident.version = MW_LINK_VERSION;
    F.ident.period_us = T_US;
    F.ident.law_period_us = 100;
    F.ident.delta_m = dev.delta;
    F.ident.force_scale_un = 1;
    F.ident.watchdog_us = 500000;
    F.ident.caps = MW_LINK_CAP_VIRTUAL;
    F.ident.build_id = 0x5e71a1u;
    strcpy(F.ident.fw_version, "fake 1");
    F.running = pthread_create(&F.th, NULL, device, NULL) == 0;
    CHECK(F.running);
}

static void fake_stop(void)
{
    F.quit = 1;
    if (F.running)
        pthread_join(F.th, NULL);
    F.running = 0;
    if (F.master >= 0)
        close(F.master);
    F.master = -1;
}

/* the backend, with its link counters kept when the daemon closes it */
static struct mw_backend wrapped;
static mw_link_counters last_c;
static uint64_t last_unexpected, last_skipped;

/* a read wrapper (test_rt_serial_alloc counts allocations there), or NULL */
static int (*serial_read_wrap)(mw_dev *d, mw_sample *s);

static void wrapped_close(mw_dev *d)
{
    if (d)
        mw_serial_stats(d, &last_c, &last_unexpected, &last_skipped);
    mw_backend_serial.close(d);
}

static void base_cfg(mw_rt_config *c, double duration_s)
{
    char msg[200];
    mw_rt_config_default(c);
    c->backend = MW_BACKEND_SERIAL;
    c->period_us = T_US;
    c->duration_s = duration_s;
    c->dma_latency = 0;
    c->priority = 1;
    c->overrun_us = 1000000;                /* a loaded test machine, valgrind */
    c->overrun_fault_us = 10000000;
    c->overrun_max_consecutive = 1000000;
    c->serial_wait_us = 200000;             /* lock-step: the frame comes when the device has run */
    c->serial_ident_timeout_ms = 2000;
    c->M = 0.0;
    CHECK_EQ_INT(mw_rt_config_finish(c, msg, sizeof msg), 0);
}

static int run(mw_rt_config *c, mw_rtd_result *r)
{
    mw_rtd_hooks h;
    FILE *devnull = fopen("/dev/null", "w");
    int rc;
    snprintf(c->serial_path, sizeof c->serial_path, "%s", F.slave);
    memset(&last_c, 0, sizeof last_c);
    last_unexpected = last_skipped = 0;
    wrapped = mw_backend_serial;
    wrapped.close = wrapped_close;
    if (serial_read_wrap)
        wrapped.read_counts = serial_read_wrap;
    memset(&h, 0, sizeof h);
    h.backend = &wrapped;
    h.out = devnull;
    h.err = devnull;
    rc = mw_rtd_run(c, &h, r);
    fclose(devnull);
    return rc;
}

/* the device's last command: zero force, amplifier-enable clear */
static void check_device_safe(void)
{
    CHECK(F.nout > 0);
    if (F.nout > 0 && F.nout <= MAXOUT) {
        CHECK_EQ_INT(F.out[F.nout - 1].force_un, 0);
        CHECK_EQ_INT(F.out[F.nout - 1].flags, 0);
    }
    CHECK_EQ_INT(F.out_bad, 0);
    CHECK_EQ_INT(F.stage_on, 0);
}

static void test_clean_run(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    long sum_un = 0;
    int i, echo_bad = 0, amp_first = -1;
    base_cfg(&c, 0.1);                      /* 50 cycles */
    c.experiment = MW_EXP_IMPULSE;          /* 0.2 N for 2 periods at t = 40 ms */
    c.exp_amplitude = 0.2;
    c.exp_start_s = 0.04;
    c.exp_width_s = 0.004;
    fake_start(K_NONE, 0, &c);
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    CHECK_EQ_INT(r.cycles, 50);
    CHECK_EQ_INT(r.frames_lost, 0);
    CHECK_EQ_INT(F.hellos, 1);
    CHECK(F.excl_seen);
    /* 50 answers and the final zero; the device produced one more frame for each */
    CHECK_EQ_INT(F.nout, 51);
    CHECK_EQ_INT(F.nin, 52);
    for (i = 0; i < F.nout && i < MAXOUT; i++) {
        sum_un += F.out[i].force_un;
        if ((F.out[i].flags & MW_OUT_AMP_ENABLE) && amp_first < 0)
            amp_first = i;
        if (F.out[i].echo_seq != F.in_seq[i] - (i == 50 ? 1 : 0) || F.out[i].seq != (uint16_t)(i + 1))
            echo_bad++;
    }
    CHECK_EQ_INT(echo_bad, 0);
    CHECK_EQ_INT(sum_un, 400000);          /* M = 0: exactly the impulse, 2 x 0.2 N */
    CHECK_EQ_INT(amp_first, 2);            /* after valid_frames = 3 */
    CHECK_EQ_INT(mw_link_errors(&last_c), 0);
    CHECK_EQ_INT(last_c.msgs, 51);         /* the IDENT and 50 IN frames */
    CHECK_EQ_INT(last_unexpected, 0);
    CHECK_EQ_INT(last_skipped, 0);
    check_device_safe();
    printf("serial clean run: %d cycles, %d OUT frames, %d IN frames, sum F = %.6f N, p99.9 %d us: %s\n",
           (int)r.cycles, F.nout, F.nin, sum_un * 1e-6, r.p999_us, r.message);
}

/* a byte error at IN frame 10: the run goes on; `lost` frames and `errors`
 * bad packets, both worked out from the frame layout */
static void test_byte_error(int kind, const char *name, int lost, int errors)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.1);
    fake_start(kind, 10, &c);
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    CHECK_EQ_INT(r.fault, 0);
    CHECK_EQ_INT(r.cycles, 50);
    CHECK_EQ_INT(r.frames_lost, lost);
    CHECK_EQ_INT(mw_link_errors(&last_c), errors);
    CHECK_EQ_INT(last_c.msgs, 1 + 50);     /* every intact frame reached the loop */
    CHECK_EQ_INT(F.nin, 52 + lost);
    CHECK_EQ_INT(F.nout, 51);
    check_device_safe();
    printf("serial %s at frame 10: %llu frames lost, %llu bad packets (COBS %llu, length %llu, CRC %llu), "
           "resynchronised: %s\n", name, (unsigned long long)r.frames_lost,
           (unsigned long long)mw_link_errors(&last_c), (unsigned long long)last_c.cobs,
           (unsigned long long)last_c.length, (unsigned long long)last_c.crc, r.message);
}

static void test_fault(int kind, int at, int want_exit, int want_code, const char *want_msg, int reachable)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.1);
    if (kind == K_SILENT)
        c.serial_wait_us = 20000;
    if (kind == K_NOFIRST)
        c.serial_ident_timeout_ms = 300;
    fake_start(kind, at, &c);
    CHECK_EQ_INT(run(&c, &r), want_exit);
    fake_stop();
    CHECK_EQ_INT(r.fault, want_code);
    CHECK(strstr(r.message, want_msg) != NULL);
    if (!strstr(r.message, want_msg))
        fprintf(stderr, "kind %d: message \"%s\", wanted \"%s\"\n", kind, r.message, want_msg);
    CHECK_EQ_INT(r.amp_on_at_exit, 0);
    if (reachable) {
        check_device_safe();
        CHECK(strstr(r.message, "force zeroed, amplifier off") != NULL);
    } else {
        CHECK(strstr(r.message, "NOT delivered") != NULL);
        CHECK(strstr(r.message, "only the device watchdog can stop the output") != NULL);
    }
    printf("serial fault %d: exit %d, cycle %d: %s\n", kind, r.exit_code, (int)r.fault_cycle, r.message);
}

/* one OUT frame without an answer (a device that fell a frame behind): the
 * wait ends, the last frame counts again (a repeat, force held), and the
 * next frame is new: nothing lost, one repeat, every cycle commanded */
static void test_skipped_answer(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    int i, held = 0;
    base_cfg(&c, 0.1);
    c.serial_wait_us = 100000;            /* long against an answer, also under valgrind */
    fake_start(K_SKIP, 11, &c);
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    CHECK_EQ_INT(r.cycles, 50);
    CHECK_EQ_INT(r.frames_repeated, 1);
    CHECK_EQ_INT(r.frames_lost, 0);
    CHECK_EQ_INT(F.nout, 51);
    CHECK_EQ_INT(F.nin, 51);
    for (i = 1; i < F.nout && i < MAXOUT; i++)     /* the repeat cycle echoes the same IN frame */
        held += F.out[i].echo_seq == F.out[i - 1].echo_seq;
    CHECK_EQ_INT(held, 1 + 1);                     /* that cycle, and the final zero after the last */
    check_device_safe();
    printf("serial skipped answer: %llu repeated, %llu lost: %s\n", (unsigned long long)r.frames_repeated,
           (unsigned long long)r.frames_lost, r.message);
}

/* identification: each mismatch refused with its line, nothing commanded */
static void test_refusal(const char *what, const char *want)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.1);
    fake_start(K_NONE, 0, &c);
    pthread_mutex_lock(&F.lock);
    if (strcmp(what, "period") == 0)
        F.ident.period_us = 1000;
    else if (strcmp(what, "delta") == 0)
        F.ident.delta_m *= 2;
    else if (strcmp(what, "version") == 0)
        F.ident.version = 2;
    else if (strcmp(what, "scale") == 0)
        F.ident.force_scale_un = 1000;
    else if (strcmp(what, "nowatchdog") == 0)
        F.ident.watchdog_us = 0;
    else if (strcmp(what, "mute") == 0)
        F.mute = 1;
    pthread_mutex_unlock(&F.lock);
    if (F.mute)
        c.serial_ident_timeout_ms = 300;
    CHECK_EQ_INT(run(&c, &r), 2);
    fake_stop();
    CHECK(strstr(r.message, want) != NULL);
    if (!strstr(r.message, want))
        fprintf(stderr, "refusal %s: message \"%s\", wanted \"%s\"\n", what, r.message, want);
    CHECK_EQ_INT(F.nout, 0);
    CHECK(strchr(r.message, '\n') == NULL);
    if (F.mute)
        CHECK(F.hellos >= 2);                /* asked again every 200 ms */
    printf("serial refusal (%s): %s\n", what, r.message);
}

static void test_second_instance(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    int fd;
    base_cfg(&c, 0.02);
    fake_start(K_NONE, 0, &c);
    fd = open(F.slave, O_RDWR | O_NOCTTY | O_NONBLOCK);
    CHECK(fd >= 0);
    CHECK_EQ_INT(flock(fd, LOCK_EX | LOCK_NB), 0);
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK(strstr(r.message, "in use by another mwidth-rtd (locked)") != NULL);
    CHECK_EQ_INT(F.hellos, 0);
    printf("serial second instance: %s\n", r.message);
    close(fd);
    CHECK_EQ_INT(run(&c, &r), 0);            /* released: it runs */
    CHECK_EQ_INT(r.cycles, 10);
    fake_stop();
}

static void test_open_errors(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.02);
    fake_start(K_NONE, 0, &c);
    c.serial_baud = 12345;
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK(strstr(r.message, "serial.baud = 12345 is not a rate termios has") != NULL);
    fake_stop();
    snprintf(F.slave, sizeof F.slave, "/dev/null");
    c.serial_baud = 115200;
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK(strstr(r.message, "serial: /dev/null: not a tty") != NULL);
    snprintf(F.slave, sizeof F.slave, "/nonexistent/tty");
    CHECK_EQ_INT(run(&c, &r), 2);
    CHECK(strstr(r.message, "serial: /nonexistent/tty: No such file or directory") != NULL);
    printf("serial open errors: %s\n", r.message);
}

#ifndef MW_SERIAL_NO_MAIN
int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    pthread_mutex_init(&F.lock, NULL);
    F.master = -1;
    test_clean_run();
    test_refusal("period", "the device's period T = 1000 us differs from daemon.period_us = 2000 us: refused");
    test_refusal("delta", "the device's encoder resolution 0.000105 m/count differs from device.delta = "
                 "5.25e-05 m/count: refused");
    test_refusal("version", "the device speaks link protocol version 2, this daemon version 1");
    test_refusal("scale", "the device's force unit is 1000 uN, the OUT frame carries 1 uN");
    test_refusal("nowatchdog", "the device reports no watchdog (watchdog_us = 0): refused");
    test_refusal("mute", "no IDENT from the device within serial.ident_timeout_ms = 300 ms");
    /* one damaged frame: lost 1; a lost delimiter glues two frames: lost 2;
     * each damage is one bad packet, except a 0x00 inside a frame: two */
    test_byte_error(K_DROP, "dropped byte", 1, 1);
    test_byte_error(K_DROP_DELIM, "dropped delimiter", 2, 1);
    test_byte_error(K_INSERT, "inserted byte", 1, 1);
    test_byte_error(K_INSERT_ZERO, "inserted 0x00", 1, 2);
    test_byte_error(K_FLIP, "flipped bit", 1, 1);
    test_fault(K_BURST, 10, 1, MW_EIO, "3 frames lost in a row (seq 513 after 509), more than "
               "safety.max_lost_frames = 2", 1);
    test_fault(K_HANGUP, 20, 1, MW_ENODEV, "device gone", 0);
    /* silent: no new frame for 3 waits is stale_frames = 3 repeats; the zero command still reaches it */
    test_fault(K_SILENT, 20, 1, MW_ESTALE, "stale frame: sequence number did not advance (seq 519 repeated 3 times", 1);
    test_fault(K_NOFIRST, 0, 1, MW_ETIMEDOUT, "no valid IN frame for", 1);
    test_skipped_answer();
    test_fault(K_RESTART, 20, 1, MW_EIO, "the device identified itself again mid-run (it restarted)", 1);
    test_fault(K_BADVER, 20, 1, MW_EPROTO, "IN frame: unsupported protocol version", 1);
    test_second_instance();
    test_open_errors();
    pthread_mutex_destroy(&F.lock);
    return check_report("test_rt_serial");
}
#endif
