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
 *    second instance (the flock held) is refused;
 *  - on-device-law mode (serial.mode = law): the fake answers PARAM and MODE
 *    as the firmware does, runs mw_law on its counts and sends two TELEMETRY
 *    records (decim 5 at T = 100 us: 2 kHz) per OUT frame (1 kHz). A run: the set
 *    sent is the configuration's, at the device's T; every record logged with
 *    the device's counts and force; the summary names the set and the counts;
 *    the last OUT frame zero with the amplifier off, then STATS and MODE I/O.
 *    An M the gate refuses at T = 100 us: refused before the device is
 *    opened; serial.law_period_us = 0: the device's T from its IDENT first,
 *    the gate and the set at it; a NACKed set: refused, no MODE, no OUT frame; another law period
 *    or no law capability in the IDENT: refused before any PARAM; an e-stop
 *    bit, a law fault, a force over the limit in a record: a fault with zero
 *    force and the amplifier off; records missing from the seq: counted lost. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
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
#include "ring.h"
#include "rtd.h"
#include "mwidth.h"

#define T_US 2000
#define MAXOUT 4096

enum { K_NONE, K_DROP, K_DROP_DELIM, K_INSERT, K_INSERT_ZERO, K_FLIP, K_BURST, K_HANGUP, K_SILENT,
       K_RESTART, K_BADVER, K_SKIP, K_NOFIRST,
       /* law mode, at record `at` */
       K_ESTOP, K_LAWFAULT, K_FORCE, K_LOST };

#define LAW_T_US 100
#define LAW_DECIM 5
#define LAW_HOST_US 1000           /* the daemon supervises at 1 kHz */
#define LAW_PER_OUT 2              /* records per OUT frame: 2 x 0.5 ms = LAW_HOST_US */
#define MAXREC 4096

typedef struct fake {
    pthread_mutex_t lock;
    pthread_t th;
    int master, running;
    volatile int quit;
    volatile int idle;         /* polls in a row with nothing read */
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
    uint16_t stage_seq;            /* the OUT frame whose stage_un is added (0: none) */
    int kind, at;              /* fault kind, at IN frame number `at` */
    int excl_seen;             /* the tty was exclusive when the HELLO came */
    int nout, out_bad;
    mw_frame_out out[MAXOUT];
    uint16_t in_seq[MAXOUT];   /* seq of the IN frame each OUT answered (the last one sent before it) */
    uint16_t last_sent_seq;
    long hellos;
    /* law mode */
    int nparam, nmode_law, nmode_io, nstats;
    mw_link_param param;       /* the last PARAM received */
    int nack;                  /* the PARAM's answer (MW_LINK_ACK_OK or a NACK) */
    uint16_t nack_detail;
    int law_on, decim;
    uint32_t k;
    mw_law law;
    int nrec;                  /* records sent */
    mw_link_telem rec[MAXREC];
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

/* law mode: n TELEMETRY records, the law run on each period's counts */
static void send_records(int n)
{
    uint8_t m[MW_LINK_TELEM_LEN], w[LAW_PER_OUT * 64];
    size_t len = 0;
    int i, j;
    for (i = 0; i < n; i++) {
        mw_link_telem t;
        int32_t counts;
        double Fl = 0.0;
        int skip = F.kind == K_LOST && F.nrec + 1 == F.at ? 2 : 0;   /* two records never sent */
        F.seq = (uint16_t)(F.seq + skip);
        F.k += (uint32_t)(skip * F.decim);
        F.t_us += (uint32_t)(skip * F.decim) * F.ident.law_period_us;
        counts = 1000 + (int32_t)(F.k / 8);              /* a slow ramp: the law's force is not 0 */
        for (j = 0; j < F.decim; j++)
            Fl = mw_law_step(&F.law, (double)counts * F.ident.delta_m);
        F.k += (uint32_t)F.decim;
        F.t_us += (uint32_t)F.decim * F.ident.law_period_us;
        F.nrec++;
        memset(&t, 0, sizeof t);
        t.seq = F.seq++;
        t.k = F.k;
        t.t_us = F.t_us;
        t.counts = counts;
        t.decim = (uint8_t)F.decim;
        t.law_status = (uint8_t)(mw_law_status(&F.law) & (MW_LAW_SATURATED | MW_LAW_FAULT));
        t.counts_min = t.counts_max = counts;
        t.force_un = F.stage_on ? mw_force_to_un(-Fl) + F.stage_un : 0;
        t.out_seq = F.stage_seq;
        t.status = F.stage_on ? MW_IN_AMP_ENABLED : 0;
        if (F.nrec >= F.at && F.at > 0) {
            if (F.kind == K_ESTOP) {
                t.status = MW_IN_ESTOP;      /* the firmware: output off in the same period */
                t.force_un = 0;
            } else if (F.kind == K_LAWFAULT && F.nrec == F.at) {
                t.law_status |= MW_LAW_FAULT;
            } else if (F.kind == K_FORCE && F.nrec == F.at) {
                t.force_un = 20000000;       /* 20 N, over safety.force_limit */
            }
        }
        if (F.nrec <= MAXREC)
            F.rec[F.nrec - 1] = t;
        F.last_sent_seq = t.seq;
        mw_link_encode_telem(&t, m);
        len += mw_link_cobs_encode(m, sizeof m, w + len, sizeof w - len);
    }
    dev_write(w, len);
}

static void send_ack_msg(uint16_t id, uint8_t what, uint8_t result, uint16_t detail, uint32_t crc)
{
    mw_link_ack a;
    uint8_t m[MW_LINK_ACK_LEN], w[32];
    a.id = id;
    a.what = what;
    a.result = result;
    a.detail = detail;
    a.set_crc = crc;
    mw_link_encode_ack(&a, m);
    dev_write(w, mw_link_cobs_encode(m, sizeof m, w, sizeof w));
}

/* law mode: PARAM, MODE, TEST STATS as the firmware answers them */
static int on_law_msg(const uint8_t *m, size_t len)
{
    if (m[0] == MW_LINK_T_PARAM) {
        mw_link_param p;
        if (mw_link_parse_param(m, len, &p, NULL) != MW_OK)
            return 1;
        F.nparam++;
        F.param = p;
        send_ack_msg(p.set_id, MW_LINK_T_PARAM, (uint8_t)F.nack, F.nack_detail, p.set_crc);
        return 1;
    }
    if (m[0] == MW_LINK_T_MODE) {
        mw_link_mode mo;
        if (mw_link_parse_mode(m, len, &mo, NULL) != MW_OK)
            return 1;
        if (mo.mode == MW_LINK_MODE_IO) {
            F.nmode_io++;
            F.law_on = 0;
            send_ack_msg(mo.set_id, MW_LINK_T_MODE, MW_LINK_ACK_OK, 0, 0);
        } else if (F.nparam && F.nack == MW_LINK_ACK_OK && mo.set_id == F.param.set_id) {
            mw_law_config lc;
            mw_param_error e;
            F.nmode_law++;
            mw_law_config_default(&lc);
            lc.M = F.param.M;
            lc.n = F.param.filter_order;
            lc.f0 = F.param.f0;
            lc.T = F.param.T_us * 1e-6;
            lc.F_max = F.param.F_max;
            CHECK_EQ_INT(mw_law_init(&F.law, &lc, &e), 0);
            F.decim = mo.decim;
            F.k = 0;
            F.law_on = 1;
            send_ack_msg(mo.set_id, MW_LINK_T_MODE, MW_LINK_ACK_OK, 0, F.param.set_crc);
            send_records(LAW_PER_OUT);
        } else {
            send_ack_msg(mo.set_id, MW_LINK_T_MODE, MW_LINK_NACK_STATE, 0, 0);
        }
        return 1;
    }
    if (m[0] == MW_LINK_T_TEST) {
        mw_link_test t;
        if (mw_link_parse_test(m, len, &t, NULL) == MW_OK && t.command == MW_LINK_TEST_STATS) {
            mw_link_stats st;
            uint8_t sm[MW_LINK_STATS_LEN], w[64];
            memset(&st, 0, sizeof st);
            st.periods = F.k;
            st.out_frames = (uint32_t)F.nout;
            F.nstats++;
            mw_link_encode_stats(&st, sm);
            dev_write(w, mw_link_cobs_encode(sm, sizeof sm, w, sizeof w));
        }
        return 1;
    }
    return 0;
}

static void on_msg(const uint8_t *m, size_t len)
{
    if (on_law_msg(m, len))
        return;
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
        F.stage_seq = o.seq;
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
        if (F.law_on)
            send_records(LAW_PER_OUT);
        else if (!(F.ident.caps & MW_LINK_CAP_LAW))
            send_next();             /* a law-mode fake answers OUT frames only in law mode */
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
        if (poll(&p, 1, 5) <= 0) {
            F.idle++;
            continue;
        }
        n = read(F.master, buf, sizeof buf);
        if (n <= 0) {
            struct timespec ms = {0, 1000000};
            F.idle++;
            nanosleep(&ms, NULL);    /* slave not open (yet, or any more) */
            continue;
        }
        F.idle = 0;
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
    /* the daemon has returned: what it wrote last (the zero frame, MODE I/O)
     * is read before the fake stops, on a loaded machine too (10 quiet polls,
     * at most 2 s) */
    int i;
    for (i = 0; i < 400 && F.running && !F.quit && F.idle < 10; i++) {
        struct timespec ms = {0, 5000000};
        nanosleep(&ms, NULL);
    }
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

/* ---- on-device-law mode ------------------------------------------------ */

static void law_cfg(mw_rt_config *c, double duration_s)
{
    char msg[200];
    base_cfg(c, duration_s);
    c->period_us = LAW_HOST_US;
    c->serial_mode = MW_SERIAL_MODE_LAW;
    c->serial_law_period_us = LAW_T_US;
    c->serial_decim = LAW_DECIM;
    c->M = 0.05;
    c->n = 2;
    c->f0 = 25.0;
    c->F_max = 10.0;
    CHECK_EQ_INT(mw_rt_config_finish(c, msg, sizeof msg), 0);
}

static void law_fake_start(int kind, int at, const mw_rt_config *c)
{
    fake_start(kind, at, c);
    pthread_mutex_lock(&F.lock);
    F.ident.caps |= MW_LINK_CAP_LAW;
    pthread_mutex_unlock(&F.lock);
}

/* the daemon's CSV log: per data row its counts and F_e [uN] */
/* a unique path from a mkstemp template, the file removed again: the daemon
 * creates its log itself (O_EXCL); 1 on success */
static int unique_name(char *tmpl)
{
    int fd = mkstemp(tmpl);
    if (fd < 0)
        return 0;
    close(fd);
    unlink(tmpl);
    return 1;
}

static int read_log_rows(const char *path, long *counts, long *force_un, int max)
{
    FILE *f = fopen(path, "r");
    char line[512];
    int n = 0;
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f) && n < max) {
        unsigned long long cyc;
        double t, x, Fe, Fn, M, tw, lat;
        unsigned seq, flags;
        long cnt;
        if (sscanf(line, "%llu,%lf,%lf,%lf,%lf,%lf,%u,%ld,%lf,%lf,%u", &cyc, &t, &x, &Fe, &Fn, &M, &seq, &cnt,
                   &tw, &lat, &flags) != 11)
            continue;
        CHECK(flags & MW_REC_DEVICE);
        counts[n] = cnt;
        force_un[n] = lround(Fe * 1e6);
        n++;
    }
    fclose(f);
    return n;
}

static void test_law_run(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    char log[] = "/tmp/mw_test_law_XXXXXX";
    static long counts[MAXREC], force[MAXREC];
    int rows, i, bad = 0, amp = 0, nonzero = 0, echo_bad = 0;
    CHECK(unique_name(log));
    law_cfg(&c, 0.1);                       /* 100 wake-ups, 2 records each */
    snprintf(c.log, sizeof c.log, "%s", log);
    law_fake_start(K_NONE, 0, &c);
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    /* the set: the configuration's law at the device's T, sent once */
    CHECK_EQ_INT(F.nparam, 1);
    CHECK_EQ_INT(F.param.T_us, LAW_T_US);
    CHECK(F.param.M == 0.05 && F.param.f0 == 25.0 && F.param.F_max == 10.0);
    CHECK_EQ_INT(F.param.filter_kind, 0);
    CHECK_EQ_INT(F.param.filter_order, 2);
    CHECK_EQ_INT(F.nmode_law, 1);
    CHECK_EQ_INT(F.nmode_io, 1);            /* at close: the law stopped */
    CHECK_EQ_INT(F.nstats, 1);
    /* the summary */
    CHECK_EQ_INT(r.law_mode, 1);
    CHECK_EQ_INT(r.device_T_us, LAW_T_US);
    CHECK_EQ_INT(r.set_id, F.param.set_id);
    CHECK(r.set_id != 0);
    CHECK_EQ_INT(r.set_crc, F.param.set_crc);
    CHECK_EQ_INT(r.telem_lost, 0);
    CHECK_EQ_INT(r.telem_queue_dropped, 0);
    CHECK(r.telem_records >= 190 && r.telem_records <= 200);
    CHECK_EQ_INT(r.cycles, 100);
    /* every record supervised was logged with the device's counts and force */
    rows = read_log_rows(log, counts, force, MAXREC);
    CHECK_EQ_INT(rows, (long)r.telem_records);
    for (i = 0; i < rows && i < F.nrec; i++) {
        bad += counts[i] != F.rec[i].counts || force[i] != F.rec[i].force_un;
        amp += (F.rec[i].status & MW_IN_AMP_ENABLED) != 0;
        nonzero += F.rec[i].force_un != 0;
    }
    CHECK_EQ_INT(bad, 0);
    CHECK(amp > rows / 2);
    CHECK(nonzero > rows / 2);
    /* each OUT frame answers the newest record (echo_seq), the last says off */
    for (i = 0; i + 1 < F.nout && i < MAXOUT; i++)
        echo_bad += F.out[i].echo_seq != F.in_seq[i];
    CHECK_EQ_INT(echo_bad, 0);
    check_device_safe();
    CHECK_EQ_INT(mw_link_errors(&last_c), 0);
    printf("serial law run: set %u (T %u us), %llu records logged of %d sent, %llu lost, %d OUT frames, "
           "%d with the law's force != 0: %s\n", r.set_id, (unsigned)r.device_T_us,
           (unsigned long long)r.telem_records, F.nrec, (unsigned long long)r.telem_lost, F.nout, nonzero, r.message);
    unlink(log);
}

/* refused before any PARAM: want in the one-line message */
static void test_law_refusal(const char *what, const char *want)
{
    mw_rt_config c;
    mw_rtd_result r;
    law_cfg(&c, 0.1);
    law_fake_start(K_NONE, 0, &c);
    pthread_mutex_lock(&F.lock);
    if (strcmp(what, "gate") == 0)
        c.M = 20.0;                          /* stable up to about 8 kg at 100 us */
    else if (strcmp(what, "period") == 0)
        F.ident.law_period_us = 200;
    else if (strcmp(what, "nolaw") == 0)
        F.ident.caps &= ~MW_LINK_CAP_LAW;
    else if (strcmp(what, "nack") == 0) {
        F.nack = MW_LINK_NACK_RANGE;
        F.nack_detail = 16;                  /* the PARAM's M */
    } else if (strcmp(what, "filter") == 0)
        c.filter = MW_FILTER_BUTTER;
    else if (strcmp(what, "slow") == 0)
        c.period_us = 2000;                  /* supervision below 1 kHz */
    pthread_mutex_unlock(&F.lock);
    CHECK_EQ_INT(run(&c, &r), 2);
    fake_stop();
    CHECK(strstr(r.message, want) != NULL);
    if (!strstr(r.message, want))
        fprintf(stderr, "law refusal %s: message \"%s\", wanted \"%s\"\n", what, r.message, want);
    CHECK(strchr(r.message, '\n') == NULL);
    CHECK_EQ_INT(F.nparam, strcmp(what, "nack") == 0 ? 1 : 0);
    CHECK_EQ_INT(F.nmode_law, 0);
    CHECK_EQ_INT(F.nrec, 0);
    if (strcmp(what, "gate") == 0 || strcmp(what, "slow") == 0)
        CHECK_EQ_INT(F.hellos, 0);           /* the gate ran before the device was opened */
    if (F.nout > 0)                          /* at most the safe stop's zero */
        check_device_safe();
    printf("serial law refusal (%s): %s\n", what, r.message);
}

/* a fault in record `at`: zero force, amplifier off, then STATS and MODE I/O */
static void test_law_fault(int kind, int at, int want_code, const char *want_msg)
{
    mw_rt_config c;
    mw_rtd_result r;
    char log[] = "/tmp/mw_test_law_XXXXXX";
    static long counts[MAXREC], force[MAXREC];
    int rows;
    CHECK(unique_name(log));
    law_cfg(&c, 0.1);
    snprintf(c.log, sizeof c.log, "%s", log);
    law_fake_start(kind, at, &c);
    CHECK_EQ_INT(run(&c, &r), 1);
    fake_stop();
    /* one row per record supervised; the faulting record's force is the device's */
    rows = read_log_rows(log, counts, force, MAXREC);
    CHECK_EQ_INT(rows, (long)r.telem_records);
    if (rows > 0 && kind != K_ESTOP)
        CHECK_EQ_INT(force[rows - 1], F.rec[rows - 1].force_un);
    if (kind == K_FORCE && rows > 0)
        CHECK_EQ_INT(force[rows - 1], 20000000);
    unlink(log);
    CHECK_EQ_INT(r.fault, want_code);
    CHECK(strstr(r.message, want_msg) != NULL);
    if (!strstr(r.message, want_msg))
        fprintf(stderr, "law fault %d: message \"%s\", wanted \"%s\"\n", kind, r.message, want_msg);
    CHECK(strstr(r.message, "force zeroed, amplifier off") != NULL);
    CHECK_EQ_INT(r.amp_on_at_exit, 0);
    /* the records logged: a record the frame checks refuse (the e-stop bit)
     * has no data row; one refused after them (law fault, force) has one */
    CHECK_EQ_INT(r.telem_records, (uint64_t)(kind == K_ESTOP ? at - 1 : at));
    check_device_safe();
    CHECK_EQ_INT(F.nmode_io, 1);
    printf("serial law fault %d at record %d: exit %d: %s\n", kind, at, r.exit_code, r.message);
}

/* serial.law_period_us = 0: the device's T from a first open's IDENT, the
 * gate at it, the set sent at it; an M the gate refuses there: refused after
 * the identification, before any PARAM */
static void test_law_probe(uint32_t T_dev, double M, int want_exit)
{
    mw_rt_config c;
    mw_rtd_result r;
    law_cfg(&c, 0.1);
    c.serial_law_period_us = 0;
    c.M = M;
    law_fake_start(K_NONE, 0, &c);
    pthread_mutex_lock(&F.lock);
    F.ident.law_period_us = T_dev;
    pthread_mutex_unlock(&F.lock);
    CHECK_EQ_INT(run(&c, &r), want_exit);
    fake_stop();
    if (want_exit == 0) {
        CHECK_EQ_INT(F.hellos, 2);           /* the probe, then the run's open */
        CHECK_EQ_INT(F.nparam, 1);
        CHECK_EQ_INT(F.param.T_us, T_dev);
        CHECK_EQ_INT(r.device_T_us, T_dev);
        CHECK_EQ_INT(r.telem_lost, 0);
        CHECK(r.telem_records >= 190);
        check_device_safe();
    } else {
        CHECK_EQ_INT(F.hellos, 1);           /* identified, then refused by the gate */
        CHECK_EQ_INT(F.nparam, 0);
        CHECK_EQ_INT(F.nout, 0);
        CHECK(strstr(r.message, "outside the allowed range") != NULL);
    }
    printf("serial law probe (device T = %u us, M = %g kg): exit %d, set T %u us: %s\n", (unsigned)T_dev, M,
           r.exit_code, (unsigned)F.param.T_us, r.message);
}

static void test_law_lost(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    law_cfg(&c, 0.1);
    law_fake_start(K_LOST, 30, &c);
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    CHECK_EQ_INT(r.telem_lost, 2);
    CHECK_EQ_INT(r.frames_lost, 2);
    CHECK(r.telem_records >= 190 && r.telem_records <= 200);
    check_device_safe();
    printf("serial law lost records: %llu supervised, %llu lost: %s\n", (unsigned long long)r.telem_records,
           (unsigned long long)r.telem_lost, r.message);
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
    test_law_run();
    test_law_refusal("gate", "M = 20 kg is outside the allowed range");
    test_law_refusal("period", "the device's law period T = 200 us differs from serial.law_period_us = 100 us");
    test_law_refusal("nolaw", "serial.mode = law, but the device has no on-device-law mode");
    test_law_refusal("nack", "the device refused the parameter set: parameter out of the device's range "
                     "(field law.M, PARAM byte 16)");
    test_law_refusal("filter", "serial.mode = law runs only law.filter = cascade");
    test_law_refusal("slow", "daemon.period_us = 2000 us: in serial.mode = law the daemon supervises");
    test_law_fault(K_ESTOP, 20, MW_ESTOP, "emergency stop asserted");
    test_law_fault(K_LAWFAULT, 20, MW_EFAULT, "the device's law latched a fault");
    test_law_fault(K_FORCE, 20, MW_ERANGE, "");
    test_law_lost();
    test_law_probe(100, 0.05, 0);
    test_law_probe(200, 0.05, 0);
    test_law_probe(100, 20.0, 2);
    pthread_mutex_destroy(&F.lock);
    return check_report("test_rt_serial");
}
#endif
