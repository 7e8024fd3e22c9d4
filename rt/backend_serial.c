/* SPDX-License-Identifier: BSD-3-Clause */
/* backend_serial.c: a device on a tty (USB CDC-ACM such as the ST-LINK
 * virtual COM port, or a UART) speaking the byte-stream link of rt/link.h:
 * the IN/OUT frames of rt/frame.h, COBS-framed, one IN frame per period T.
 *
 * termios, not libserialport: the daemon needs raw mode, one speed, an
 * exclusive open and poll() on the descriptor, which termios gives with
 * nothing new to install or to lock into the real-time process;
 * libserialport's portability (Windows, macOS) is of no use to a PREEMPT_RT
 * daemon, and its enumeration is what udev already does (rt/60-mwidth-rtd.rules).
 *
 * open(): the node O_NONBLOCK, flock'ed (the instance lock: one daemon per
 * device, released when the process dies) and TIOCEXCL (no other opener but
 * root), raw 8N1 at serial.baud without flow control, the driver's
 * low-latency mode (ASYNC_LOW_LATENCY through TIOCSSERIAL; a pty or a driver
 * without it answers ENOTTY/EINVAL, ignored), input flushed, then a HELLO and
 * a wait of at most serial.ident_timeout_ms for the device's IDENT; any
 * mismatch with the configuration is refused with one line. The receive
 * buffer and the decoder live in the handle: the cycle allocates nothing.
 *
 * read_counts(): drains what the tty holds and keeps the newest valid IN
 * frame (a host that fell behind catches up at once; the frames it skipped
 * show as a sequence gap, counted as lost by the frame checks); without one
 * it polls for at most serial.wait_us (T/2 by default) and then gives the
 * last frame again: a repeat, which the loop holds (ZOH) and the frame checks
 * count, safety.stale_frames in a row being a fault. So a cycle never blocks
 * for long, and a device clock slower than the host's costs one repeat each
 * time the phase of its frames wraps instead of a wake-up latency that grows
 * without bound (the loop runs on the host's clock, the frames on the
 * device's). The first frame after the IDENT may take serial.ident_timeout_ms.
 * A bad packet (CRC, COBS, length) is counted by the decoder and
 * resynchronised at the next delimiter, never a fault by itself (the frame it
 * destroyed is a lost frame); a frame with a good CRC that frame.h rejects
 * (version, reserved bits) is MW_EPROTO.
 * EOF, POLLHUP, EIO (unplug, the peer closed) is MW_ENODEV: the daemon's safe
 * stop still tries the zero-force frame, and the device's watchdog stops the
 * output when it cannot arrive. An unsolicited IDENT mid-run means the device
 * restarted: MW_EIO.
 *
 * Law mode (serial.mode = law, backend.h): the device runs the law at its own
 * law period and sends TELEMETRY records; the IDENT's law period must equal
 * serial.law_period_us (the period the gate analysed), not daemon.period_us
 * (the host's supervision period). mw_serial_law_start sends the PARAM set
 * and the MODE, each waiting for the device's ACK. Every record received is
 * queued (TELEM_Q of them, in the handle) and read_counts gives them one at a
 * time, in order, so the loop supervises each one; a queue overflow drops the
 * oldest, which the frame checks then count as lost. At close the device is
 * asked for its STATS, which are reported (its own faults and counters). */
#include "backend.h"
#include "frame.h"
#include "journal.h"
#include "link.h"
#include "mwidth/errors.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>
#include <linux/serial.h>

#define RX_BUF 4096
#define HELLO_RETRY_MS 200   /* a device that booted after our HELLO gets another */
#define DRAIN_READS 16       /* reads per drain: a flooding device cannot hold the cycle */
#define TELEM_Q 512          /* law mode: records held for the loop (0.5 s at 1 kHz) */
#define STATS_WAIT_MS 300    /* law mode: the wait for the device's STATS at close */

/* why the last call failed, formatted by serial_error() after the loop
 * (E_TIMEOUT only before the first frame: later a missing frame is a repeat) */
enum { E_NONE = 0, E_TIMEOUT, E_GONE, E_PROTO, E_RESTART, E_WRITE };

struct mw_dev {
    int      fd;
    char     path[MW_CFG_STR];
    int64_t  wait_ns;          /* longest wait for a new IN frame in a cycle */
    int64_t  first_wait_ns;    /* longest wait for the first one */
    int64_t  write_wait_ns;    /* longest wait for room to write a frame */
    int      opened;           /* identified: the link's counts are reported at close */
    int      have_last;        /* last: the frame the loop got last */
    mw_sample last;
    uint16_t out_seq, last_in_seq, nonce;
    mw_link_decoder dec;
    mw_link_ident ident;
    uint64_t unexpected;       /* valid messages of a type I/O mode does not expect */
    uint64_t skipped;          /* older IN frames passed over for a newer one */
    int      gone;             /* EOF / hangup seen: the link is dead */
    int      err_kind, err_errno, err_why;
    int64_t  err_waited_ns;
    size_t   rx_pos, rx_end;   /* bytes read with the IDENT, not yet decoded */
    int      law;              /* law mode running: TELEMETRY records, not IN frames */
    size_t   q_head, q_tail;   /* law mode: records q[q_tail % TELEM_Q .. q_head) not yet given */
    uint64_t q_dropped;        /* records dropped by a full queue (also lost to the frame checks) */
    mw_link_telem cur;         /* the record given last */
    mw_link_param sent;        /* law mode: the set the device acknowledged (set_id 0: none) */
    mw_link_telem q[TELEM_Q];
    char     err[MW_CFG_STR + 256];
    uint8_t  rx[RX_BUF];
    uint8_t  tx[MW_LINK_WIRE_LEN(MW_LINK_MAX_MSG)];
};

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* the termios constant of a rate, 0 when it has none */
static speed_t baud_const(int baud)
{
    static const struct { int rate; speed_t c; } t[] = {
        {1200, B1200}, {2400, B2400}, {4800, B4800}, {9600, B9600}, {19200, B19200}, {38400, B38400},
        {57600, B57600}, {115200, B115200}, {230400, B230400}, {460800, B460800}, {500000, B500000},
        {576000, B576000}, {921600, B921600}, {1000000, B1000000}, {1152000, B1152000},
        {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
        {3500000, B3500000}, {4000000, B4000000},
    };
    size_t i;
    for (i = 0; i < sizeof t / sizeof t[0]; i++)
        if (t[i].rate == baud)
            return t[i].c;
    return 0;
}

static int send_msg(mw_dev *d, const uint8_t *m, size_t len, int64_t wait_ns);
static int wait_in(mw_dev *d, int64_t left_ns);
static ssize_t rx_some(mw_dev *d);

/* law mode, at close: the device's own counters and latched faults */
static void report_stats(mw_dev *d)
{
    mw_link_test t;
    mw_link_stats st;
    uint8_t m[MW_LINK_TEST_LEN];
    int64_t end = now_ns() + (int64_t)STATS_WAIT_MS * 1000000;
    t.command = MW_LINK_TEST_STATS;
    t.key = MW_LINK_TEST_KEY;
    mw_link_encode_test(&t, m);
    if (d->gone || send_msg(d, m, sizeof m, 100000000) != MW_OK)
        return;
    while (!d->gone && now_ns() < end) {
        ssize_t n, off = 0;
        if (wait_in(d, end - now_ns()) <= 0 || (n = rx_some(d)) <= 0)
            continue;
        while (off < n) {
            int ev;
            off += (ssize_t)mw_link_feed(&d->dec, d->rx + off, (size_t)(n - off), &ev);
            if (ev == MW_LINK_EV_MSG && d->dec.msg[0] == MW_LINK_T_STATS &&
                mw_link_parse_stats(d->dec.msg, d->dec.msg_len, &st, NULL) == MW_OK) {
                mw_say(stderr, st.faults || st.link_errors || st.tx_dropped ? MW_PRI_WARNING : MW_PRI_INFO,
                       "mwidth-rtd: serial %s: device STATS: latched faults 0x%x, %lu periods, %lu bad packets, "
                       "%lu OUT frames, %lu bytes dropped, %lu watchdog trips, period %lu..%lu cycles (mean %lu at "
                       "%lu Hz); host: %llu records dropped by a full queue\n", d->path, (unsigned)st.faults,
                       (unsigned long)st.periods, (unsigned long)st.link_errors, (unsigned long)st.out_frames,
                       (unsigned long)st.tx_dropped, (unsigned long)st.wd_trips, (unsigned long)st.cycles_last,
                       (unsigned long)st.cycles_max, (unsigned long)st.cycles_mean, (unsigned long)st.cycle_hz,
                       (unsigned long long)d->q_dropped);
                return;
            }
        }
    }
    mw_say(stderr, MW_PRI_WARNING, "mwidth-rtd: warning: serial %s: no STATS from the device within %d ms "
           "(its faults are unknown); %llu records dropped by a full queue\n", d->path, STATS_WAIT_MS,
           (unsigned long long)d->q_dropped);
}

static int exchange(mw_dev *d, const uint8_t *m, size_t len, uint8_t what, uint16_t id, int timeout_ms,
                    mw_link_ack *a, char *msg, size_t msglen);

/* law mode, at close: MODE I/O stops the device's law (its output is off
 * already, the last OUT frame said so); waits for the ACK, so that the
 * message is on the device before the tty closes */
static void leave_law(mw_dev *d)
{
    mw_link_mode mo;
    mw_link_ack a;
    uint8_t m[MW_LINK_MODE_LEN];
    char msg[MW_CFG_STR + 128];
    mo.set_id = 0;
    mo.mode = MW_LINK_MODE_IO;
    mo.decim = 0;
    mw_link_encode_mode(&mo, m);
    if (!d->gone && exchange(d, m, sizeof m, MW_LINK_T_MODE, 0, STATS_WAIT_MS, &a, msg, sizeof msg) != MW_OK)
        mw_say(stderr, MW_PRI_WARNING, "mwidth-rtd: warning: %s (the device's watchdog stops its output)\n", msg);
}

static void serial_close(mw_dev *d)
{
    if (!d)
        return;
    if (d->law) {
        report_stats(d);
        leave_law(d);
    }
    /* nothing counted is lost silently (a refusal says its own counts) */
    if (d->opened && (mw_link_errors(&d->dec.c) || d->unexpected))
        mw_say(stderr, MW_PRI_WARNING, "mwidth-rtd: warning: serial %s: link: %llu bytes, %llu messages, "
               "%llu bad packets (COBS %llu, overlong %llu, type %llu, length %llu, CRC %llu), "
               "%llu unexpected messages\n", d->path,
                (unsigned long long)d->dec.c.bytes, (unsigned long long)d->dec.c.msgs,
                (unsigned long long)mw_link_errors(&d->dec.c), (unsigned long long)d->dec.c.cobs,
                (unsigned long long)d->dec.c.overlong, (unsigned long long)d->dec.c.type,
                (unsigned long long)d->dec.c.length, (unsigned long long)d->dec.c.crc,
                (unsigned long long)d->unexpected);
    if (d->fd >= 0)
        close(d->fd);
    free(d);
}

/* the one-line refusal "serial: PATH: ..."; closes d */
#if defined(__GNUC__)
__attribute__((format(printf, 5, 6)))
#endif
static int refuse(mw_dev *d, int rc, char *msg, size_t msglen, const char *fmt, ...);
static int refuse(mw_dev *d, int rc, char *msg, size_t msglen, const char *fmt, ...)
{
    va_list ap;
    int n = snprintf(msg, msglen, "serial: %s: ", d->path);
    va_start(ap, fmt);
    if (n >= 0 && (size_t)n < msglen)
        vsnprintf(msg + n, msglen - (size_t)n, fmt, ap);
    va_end(ap);
    serial_close(d);
    return rc;
}

static int errno_rc(int e)
{
    switch (e) {
    case ENOENT: case ENODEV: case ENXIO: return MW_ENODEV;
    case EACCES: case EPERM: case EBUSY: return MW_EPERM;
    default: return MW_EIO;
    }
}

/* writes all of buf, waiting (poll) at most wait_ns for room */
static int write_all(mw_dev *d, const uint8_t *buf, size_t n, int64_t wait_ns)
{
    int64_t end = now_ns() + wait_ns;
    size_t done = 0;
    while (done < n) {
        ssize_t w = write(d->fd, buf + done, n - done);
        if (w > 0) {
            done += (size_t)w;
            continue;
        }
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0 && errno == EAGAIN) {
            struct pollfd p;
            int64_t left = end - now_ns();
            int rc;
            if (left <= 0) {
                d->err_kind = E_WRITE;
                d->err_errno = ETIMEDOUT;
                return MW_ETIMEDOUT;
            }
            p.fd = d->fd;
            p.events = POLLOUT;
            p.revents = 0;
            rc = poll(&p, 1, (int)((left + 999999) / 1000000));
            if (rc > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(p.revents & POLLOUT)) {
                d->gone = 1;
                d->err_kind = E_GONE;
                d->err_errno = EIO;
                return MW_ENODEV;
            }
            continue;
        }
        d->err_errno = w < 0 ? errno : EIO;
        if (w < 0 && (errno == EIO || errno == ENXIO || errno == ENODEV))
            d->gone = 1;
        d->err_kind = d->gone ? E_GONE : E_WRITE;
        return d->gone ? MW_ENODEV : MW_EIO;
    }
    return MW_OK;
}

/* one message onto the line (COBS + delimiter) */
static int send_msg(mw_dev *d, const uint8_t *m, size_t len, int64_t wait_ns)
{
    size_t n = mw_link_cobs_encode(m, len, d->tx, sizeof d->tx);
    return n ? write_all(d, d->tx, n, wait_ns) : MW_EINVAL;
}

static int send_hello(mw_dev *d)
{
    mw_link_hello h;
    uint8_t m[MW_LINK_HELLO_LEN];
    h.nonce = d->nonce;
    mw_link_encode_hello(&h, m);
    d->tx[0] = 0x00;       /* ends whatever partial packet the device holds */
    if (write_all(d, d->tx, 1, 100000000) != MW_OK)
        return MW_EIO;
    return send_msg(d, m, sizeof m, 100000000);
}

/* Reads what the tty holds: -1 EOF/gone (d->gone set), 0 nothing, n bytes. */
static ssize_t rx_some(mw_dev *d)
{
    ssize_t n;
    do
        n = read(d->fd, d->rx, sizeof d->rx);
    while (n < 0 && errno == EINTR);
    if (n > 0)
        return n;
    if (n < 0 && errno == EAGAIN)
        return 0;
    d->gone = 1;
    d->err_kind = E_GONE;
    d->err_errno = n == 0 ? 0 : errno;
    return -1;
}

/* waits for input at most left_ns: 1 readable, 0 timeout, -1 hangup */
static int wait_in(mw_dev *d, int64_t left_ns)
{
    struct pollfd p;
    int rc;
    p.fd = d->fd;
    p.events = POLLIN;
    p.revents = 0;
    do
        rc = poll(&p, 1, (int)((left_ns + 999999) / 1000000));
    while (rc < 0 && errno == EINTR);
    if (rc == 0)
        return 0;
    if (rc < 0 || ((p.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(p.revents & POLLIN))) {
        d->gone = 1;
        d->err_kind = E_GONE;
        d->err_errno = rc < 0 ? errno : 0;
        return -1;
    }
    return 1;
}

static int identify(mw_dev *d, int timeout_ms, char *msg, size_t msglen)
{
    int64_t start = now_ns(), end = start + (int64_t)timeout_ms * 1000000, next_hello;
    if (send_hello(d) != MW_OK)
        return refuse(d, MW_EIO, msg, msglen, "cannot send HELLO: %s", strerror(d->err_errno));
    next_hello = start + (int64_t)HELLO_RETRY_MS * 1000000;
    for (;;) {
        int64_t t = now_ns(), left = (end < next_hello ? end : next_hello) - t;
        ssize_t n, off = 0;
        int w;
        if (t >= end)
            break;
        if (t >= next_hello) {
            send_hello(d);
            next_hello = t + (int64_t)HELLO_RETRY_MS * 1000000;
            continue;
        }
        w = wait_in(d, left);
        if (w < 0)
            return refuse(d, MW_ENODEV, msg, msglen, "the device hung up during identification");
        if (w == 0)
            continue;
        if ((n = rx_some(d)) < 0)
            return refuse(d, MW_ENODEV, msg, msglen, "the device hung up during identification");
        while (off < n) {
            int ev;
            off += (ssize_t)mw_link_feed(&d->dec, d->rx + off, (size_t)(n - off), &ev);
            if (ev == MW_LINK_EV_MSG && d->dec.msg[0] == MW_LINK_T_IDENT &&
                mw_link_parse_ident(d->dec.msg, d->dec.msg_len, &d->ident, NULL) == MW_OK &&
                (d->ident.nonce == d->nonce || d->ident.nonce == 0)) {
                d->rx_pos = (size_t)off;     /* what came after it is the first read's */
                d->rx_end = (size_t)n;
                return MW_OK;
            }
            /* anything else (IN frames of a running device, noise) waits */
        }
    }
    return refuse(d, MW_ETIMEDOUT, msg, msglen,
                  "no IDENT from the device within serial.ident_timeout_ms = %d ms (%llu bytes received, "
                  "%llu bad packets): is it a device speaking rt/link.h, at serial.baud?", timeout_ms,
                  (unsigned long long)d->dec.c.bytes, (unsigned long long)mw_link_errors(&d->dec.c));
}

/* the device's IDENT against the configuration: one line per refusal */
static int check_ident(mw_dev *d, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    const mw_link_ident *id = &d->ident;
    mw_device dev;
    char dmsg[160];
    /* the longest gap between two OUT frames: a command early in one period,
     * the next after a full wait in the next */
    int64_t host_worst_us = d->wait_ns / 1000 + cfg->period_us;
    if (id->version != MW_LINK_VERSION)
        return refuse(d, MW_EPROTO, msg, msglen, "the device speaks link protocol version %u, this daemon "
                      "version %d (rt/link.h): refused", (unsigned)id->version, MW_LINK_VERSION);
    if (cfg->serial_mode == MW_SERIAL_MODE_LAW) {
        /* law mode: the device's law period is the one the gate analysed;
         * daemon.period_us is only the host's supervision period */
        if (!(id->caps & MW_LINK_CAP_LAW) || id->law_period_us == 0)
            return refuse(d, MW_EINVAL, msg, msglen, "serial.mode = law, but the device has no on-device-law mode "
                          "(IDENT caps 0x%lx): refused", (unsigned long)id->caps);
        /* serial.law_period_us = 0: the daemon's probe for the device's T
         * (rtd.c), which then opens it again with that T to compare */
        if (cfg->serial_law_period_us != 0 && id->law_period_us != (uint32_t)cfg->serial_law_period_us)
            return refuse(d, MW_EINVAL, msg, msglen, "the device's law period T = %lu us differs from "
                          "serial.law_period_us = %d us, the T the gate analysed: refused",
                          (unsigned long)id->law_period_us, cfg->serial_law_period_us);
    } else if (id->period_us != (uint32_t)cfg->period_us)
        return refuse(d, MW_EINVAL, msg, msglen, "the device's period T = %lu us differs from "
                      "daemon.period_us = %d us: refused", (unsigned long)id->period_us, cfg->period_us);
    if (mw_rt_device(cfg, &dev, dmsg, sizeof dmsg) != MW_OK)
        return refuse(d, MW_EINVAL, msg, msglen, "%s", dmsg);
    if (!(fabs(id->delta_m - dev.delta) <= 1e-9 * dev.delta))
        return refuse(d, MW_EINVAL, msg, msglen, "the device's encoder resolution %.9g m/count differs from "
                      "device.delta = %.9g m/count: refused", id->delta_m, dev.delta);
    if (id->force_scale_un != 1)
        return refuse(d, MW_EINVAL, msg, msglen, "the device's force unit is %lu uN, the OUT frame carries "
                      "1 uN (rt/frame.h): refused", (unsigned long)id->force_scale_un);
    if (id->watchdog_us == 0)
        return refuse(d, MW_EINVAL, msg, msglen, "the device reports no watchdog (watchdog_us = 0): refused, "
                      "nothing would stop its output if the host died");
    /* short is safe (the output stops early), only unreliable: a warning */
    if ((int64_t)id->watchdog_us <= host_worst_us)
        mw_say(stderr, MW_PRI_WARNING, "mwidth-rtd: warning: serial %s: the device's watchdog of %lu us is not "
               "longer than the host's longest gap between commands, T + serial.wait_us = %lld us: a wait for a "
               "frame can trip it (lower serial.wait_us)\n", d->path, (unsigned long)id->watchdog_us,
               (long long)host_worst_us);
    return MW_OK;
}

static int serial_open(mw_dev **out, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    mw_dev *d = calloc(1, sizeof *d);
    struct termios tio;
    speed_t sp;
    int e;
    *out = NULL;
    if (!d) {
        snprintf(msg, msglen, "serial: out of memory");
        return MW_ENOMEM;
    }
    d->fd = -1;
    snprintf(d->path, sizeof d->path, "%s", cfg->serial_path);
    mw_link_decoder_init(&d->dec);
    d->wait_ns = cfg->serial_wait_us > 0 ? (int64_t)cfg->serial_wait_us * 1000 : (int64_t)cfg->period_us * 500;
    d->first_wait_ns = (int64_t)cfg->serial_ident_timeout_ms * 1000000;
    d->write_wait_ns = (int64_t)cfg->period_us * 1000 + d->wait_ns;
    d->nonce = (uint16_t)((uint16_t)getpid() ^ (uint16_t)now_ns());
    if (d->nonce == 0)
        d->nonce = 1;                /* 0 is the unsolicited IDENT's */
    if (!d->path[0])
        return refuse(d, MW_EINVAL, msg, msglen, "serial.path is empty");
    if ((sp = baud_const(cfg->serial_baud)) == 0)
        return refuse(d, MW_EINVAL, msg, msglen, "serial.baud = %d is not a rate termios has (1200 2400 4800 "
                      "9600 19200 38400 57600 115200 230400 460800 500000 576000 921600 1000000 1152000 1500000 "
                      "2000000 2500000 3000000 3500000 4000000)", cfg->serial_baud);
    d->fd = open(d->path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (d->fd < 0) {
        e = errno;
        return refuse(d, errno_rc(e), msg, msglen, "%s%s", strerror(e),
                      e == EACCES ? " (the group of rt/60-mwidth-rtd.rules?)" :
                      e == EBUSY ? " (opened exclusively by another program)" : "");
    }
    if (!isatty(d->fd))
        return refuse(d, MW_EINVAL, msg, msglen, "not a tty");
    if (flock(d->fd, LOCK_EX | LOCK_NB) != 0) {
        e = errno;
        return refuse(d, MW_EPERM, msg, msglen, "%s",
                      e == EWOULDBLOCK ? "in use by another mwidth-rtd (locked)" : strerror(e));
    }
    if (ioctl(d->fd, TIOCEXCL) != 0) {
        e = errno;
        return refuse(d, MW_EIO, msg, msglen, "TIOCEXCL: %s", strerror(e));
    }
    if (tcgetattr(d->fd, &tio) != 0) {
        e = errno;
        return refuse(d, MW_EIO, msg, msglen, "tcgetattr: %s", strerror(e));
    }
    /* raw 8N1: no line editing, no translation, no signals, no flow control */
    tio.c_iflag &= ~(tcflag_t)(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF | IXANY |
                               INPCK);
    tio.c_oflag &= ~(tcflag_t)OPOST;
    tio.c_lflag &= ~(tcflag_t)(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    tio.c_cflag &= ~(tcflag_t)(CSIZE | PARENB | CSTOPB);
#ifdef CRTSCTS
    tio.c_cflag &= ~(tcflag_t)CRTSCTS;
#endif
    tio.c_cflag |= CS8 | CREAD | CLOCAL;
    /* VMIN 1 with O_NONBLOCK: an empty tty reads EAGAIN, so a read of 0 is EOF
     * (VMIN 0 would read 0 for "nothing yet" as well) */
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    if (cfsetispeed(&tio, sp) != 0 || cfsetospeed(&tio, sp) != 0 || tcsetattr(d->fd, TCSANOW, &tio) != 0) {
        e = errno;
        return refuse(d, MW_EIO, msg, msglen, "raw mode at %d bit/s: %s", cfg->serial_baud, strerror(e));
    }
    {   /* the driver's low-latency mode (8250, FTDI): a pty or CDC-ACM may not have it */
        struct serial_struct ss;
        if (ioctl(d->fd, TIOCGSERIAL, &ss) == 0) {
            ss.flags |= ASYNC_LOW_LATENCY;
            if (ioctl(d->fd, TIOCSSERIAL, &ss) != 0 && errno != ENOTTY && errno != EINVAL && errno != EPERM) {
                e = errno;
                return refuse(d, MW_EIO, msg, msglen, "TIOCSSERIAL low latency: %s", strerror(e));
            }
        } else if (errno != ENOTTY && errno != EINVAL) {
            e = errno;
            return refuse(d, MW_EIO, msg, msglen, "TIOCGSERIAL: %s", strerror(e));
        }
    }
    tcflush(d->fd, TCIOFLUSH);
    if ((e = identify(d, cfg->serial_ident_timeout_ms, msg, msglen)) != MW_OK)
        return e;                    /* refuse() closed d */
    if ((e = check_ident(d, cfg, msg, msglen)) != MW_OK)
        return e;
    d->opened = 1;
    *out = d;
    return MW_OK;
}

/* law mode: the TELEMETRY record the decoder holds into the queue */
static int enqueue(mw_dev *d)
{
    mw_link_telem t;
    int why;
    if (mw_link_parse_telem(d->dec.msg, d->dec.msg_len, &t, &why) != MW_OK) {
        d->err_kind = E_PROTO;
        d->err_why = why;
        return MW_EPROTO;
    }
    if (d->q_head - d->q_tail == TELEM_Q) {
        d->q_tail++;                 /* full: the oldest goes (a gap the frame checks count) */
        d->q_dropped++;
    }
    d->q[d->q_head++ % TELEM_Q] = t;
    return MW_OK;
}

/* rx[off, n) through the decoder; the newest IN frame into *f */
static int take(mw_dev *d, size_t off, size_t n, mw_frame_in *f, int *have)
{
    while (off < n) {
        int ev, why;
        mw_frame_in x;
        off += mw_link_feed(&d->dec, d->rx + off, n - off, &ev);
        if (ev != MW_LINK_EV_MSG)
            continue;            /* a bad packet: counted by the decoder, resynchronised */
        if (d->law && d->dec.msg[0] == MW_LINK_T_TELEM) {
            if (enqueue(d) != MW_OK)
                return MW_EPROTO;
            *have = 1;
            continue;
        }
        switch (d->law ? 0 : d->dec.msg[0]) {
        case MW_LINK_T_IN:
            if (mw_frame_parse_in(d->dec.msg, d->dec.msg_len, &x, &why) != MW_OK) {
                d->err_kind = E_PROTO;
                d->err_why = why;
                return MW_EPROTO;
            }
            if (*have)
                d->skipped++;
            *f = x;
            *have = 1;
            break;
        case MW_LINK_T_IDENT: {
            mw_link_ident id;
            if (mw_link_parse_ident(d->dec.msg, d->dec.msg_len, &id, NULL) == MW_OK && id.nonce == 0) {
                d->err_kind = E_RESTART;
                return MW_EIO;
            }
            break;               /* a late answer to a repeated HELLO */
        }
        default:
            if (d->law && d->dec.msg[0] == MW_LINK_T_IDENT && d->dec.msg_len == MW_LINK_IDENT_LEN &&
                d->dec.msg[2] == 0 && d->dec.msg[3] == 0) {
                d->err_kind = E_RESTART;     /* law mode: an unsolicited IDENT is a restart too */
                return MW_EIO;
            }
            d->unexpected++;
        }
    }
    return MW_OK;
}

/* law mode: the oldest record not yet given into *s */
static void give(mw_dev *d, mw_sample *s)
{
    const mw_link_telem *t = &d->q[d->q_tail++ % TELEM_Q];
    d->cur = *t;
    d->last_in_seq = t->seq;
    s->seq = t->seq;
    s->counts = t->counts;
    s->t_us = t->t_us;
    s->flags = ((t->status & MW_IN_AMP_ENABLED) ? MW_SAMPLE_AMP_ENABLED : 0u) |
               ((t->status & MW_IN_ESTOP) ? MW_SAMPLE_ESTOP : 0u) |
               ((t->status & MW_IN_FAULT) ? MW_SAMPLE_FAULT : 0u);
    d->last = *s;
    d->have_last = 1;
}

/* law mode: one queued record, else what the tty holds, else a bounded wait,
 * else a repeat of the last record */
static int serial_read_law(mw_dev *d, mw_sample *s)
{
    int64_t start = now_ns(), end = start + (d->have_last ? d->wait_ns : d->first_wait_ns);
    mw_frame_in unused;
    int have = 0, rc;
    for (;;) {
        ssize_t n = 0;
        int reads = 0;
        if (d->rx_pos < d->rx_end) {     /* bytes that came with the MODE's ACK */
            rc = take(d, d->rx_pos, d->rx_end, &unused, &have);
            d->rx_pos = d->rx_end = 0;
            if (rc != MW_OK)
                return rc;
        }
        if (d->q_head != d->q_tail) {
            give(d, s);
            return MW_OK;
        }
        while (reads++ < DRAIN_READS && (n = rx_some(d)) > 0)
            if ((rc = take(d, 0, (size_t)n, &unused, &have)) != MW_OK)
                return rc;
        if (n < 0)
            return MW_ENODEV;
        if (d->q_head == d->q_tail) {
            int64_t left = end - now_ns();
            if (left <= 0 && d->have_last) {
                *s = d->last;        /* no record this period: a repeat */
                return MW_OK;
            }
            if (left <= 0) {
                d->err_kind = E_TIMEOUT;
                d->err_waited_ns = now_ns() - start;
                return MW_ETIMEDOUT;
            }
            if (wait_in(d, left) < 0)
                return MW_ENODEV;
        }
    }
}

static int serial_read(mw_dev *d, mw_sample *s)
{
    int64_t start = now_ns(), end = start + (d->have_last ? d->wait_ns : d->first_wait_ns);
    mw_frame_in f;
    int have = 0, rc;
    if (d->gone)
        return MW_ENODEV;
    if (d->law)
        return serial_read_law(d, s);
    if (d->rx_pos < d->rx_end) {     /* bytes that came with the IDENT */
        rc = take(d, d->rx_pos, d->rx_end, &f, &have);
        d->rx_pos = d->rx_end = 0;
        if (rc != MW_OK)
            return rc;
    }
    for (;;) {
        ssize_t n = 0;
        int reads = 0;
        /* drain: what the tty holds now (bounded) */
        while (reads++ < DRAIN_READS && (n = rx_some(d)) > 0)
            if ((rc = take(d, 0, (size_t)n, &f, &have)) != MW_OK)
                return rc;
        if (n < 0)
            return MW_ENODEV;
        if (have)
            break;
        {
            int64_t left = end - now_ns();
            int w;
            if (left <= 0 && d->have_last) {
                *s = d->last;        /* nothing new this cycle: a repeat */
                return MW_OK;
            }
            if (left <= 0) {
                d->err_kind = E_TIMEOUT;
                d->err_waited_ns = now_ns() - start;
                return MW_ETIMEDOUT;
            }
            w = wait_in(d, left);
            if (w < 0)
                return MW_ENODEV;
        }
    }
    d->last_in_seq = f.seq;
    s->seq = f.seq;
    s->counts = f.counts;
    s->t_us = f.t_us;
    s->flags = ((f.status & MW_IN_AMP_ENABLED) ? MW_SAMPLE_AMP_ENABLED : 0u) |
               ((f.status & MW_IN_ESTOP) ? MW_SAMPLE_ESTOP : 0u) |
               ((f.status & MW_IN_FAULT) ? MW_SAMPLE_FAULT : 0u);
    d->last = *s;
    d->have_last = 1;
    return MW_OK;
}

static int serial_write(mw_dev *d, double F_act_N, int amp_on)
{
    mw_frame_out o;
    uint8_t m[MW_FRAME_LEN];
    if (d->gone)
        return MW_ENODEV;
    if (++d->out_seq == 0)
        d->out_seq = 1;        /* 0 is TELEMETRY's "none" (link.h) */
    o.seq = d->out_seq;
    /* law mode: F_act_N is the exogenous force the device adds to its law's */
    o.force_un = amp_on ? mw_force_to_un(F_act_N) : 0;
    o.flags = amp_on ? MW_OUT_AMP_ENABLE : 0;
    o.echo_seq = d->last_in_seq;
    mw_frame_encode_out(&o, m);
    return send_msg(d, m, sizeof m, d->write_wait_ns);
}

/* formatted here, after the loop, never on the fault path */
static const char *serial_error(mw_dev *d)
{
    const mw_link_counters *c;
    if (!d)
        return "no device";
    c = &d->dec.c;
    switch (d->err_kind) {
    case E_TIMEOUT:
        if (d->law) {
            snprintf(d->err, sizeof d->err, "serial %s: no valid TELEMETRY record for %lld us after the MODE",
                     d->path, (long long)(d->err_waited_ns / 1000));
            break;
        }
        snprintf(d->err, sizeof d->err, "serial %s: no valid IN frame for %lld us after the IDENT; link: "
                 "%llu bad packets (COBS %llu, length %llu, CRC %llu)", d->path, (long long)(d->err_waited_ns / 1000),
                 (unsigned long long)mw_link_errors(c), (unsigned long long)c->cobs,
                 (unsigned long long)c->length, (unsigned long long)c->crc);
        break;
    case E_GONE:
        snprintf(d->err, sizeof d->err, "serial %s: device gone (%s)", d->path,
                 d->err_errno ? strerror(d->err_errno) : "EOF/hangup");
        break;
    case E_PROTO:
        snprintf(d->err, sizeof d->err, "serial %s: %s: %s", d->path, d->law ? "TELEMETRY" : "IN frame",
                 mw_frame_reject_str(d->err_why));
        break;
    case E_RESTART:
        snprintf(d->err, sizeof d->err, "serial %s: the device identified itself again mid-run (it restarted)",
                 d->path);
        break;
    case E_WRITE:
        snprintf(d->err, sizeof d->err, "serial %s: write: %s", d->path, strerror(d->err_errno));
        break;
    default:
        return "no error";
    }
    return d->err;
}

void mw_serial_stats(const mw_dev *d, mw_link_counters *c, uint64_t *unexpected, uint64_t *skipped)
{
    if (c)
        *c = d->dec.c;
    if (unexpected)
        *unexpected = d->unexpected;
    if (skipped)
        *skipped = d->skipped;
}

const mw_link_ident *mw_serial_ident(const mw_dev *d)
{
    return &d->ident;
}

const mw_link_telem *mw_serial_telem(const mw_dev *d)
{
    return &d->cur;
}

uint16_t mw_serial_out_seq(const mw_dev *d)
{
    return d->out_seq;
}

size_t mw_serial_pending(const mw_dev *d)
{
    return d->q_head - d->q_tail;
}

/* the configuration key a PARAM byte offset stands for (a NACK's detail) */
static const char *param_key(unsigned off)
{
    static const struct { unsigned off; const char *key; } map[] = {
        {4, "law.filter"}, {5, "law.n"}, {6, "law.renderer"}, {8, "serial.law_period_us"}, {16, "law.M"},
        {24, "law.f0"}, {32, "law.K"}, {40, "law.B"}, {48, "law.Mp"}, {56, "law.Kc"}, {64, "law.Bc"},
        {72, "law.F_max"}, {80, "serial.x_min"}, {88, "serial.x_max"},
    };
    size_t i;
    for (i = 0; i < sizeof map / sizeof map[0]; i++)
        if (map[i].off == off)
            return map[i].key;
    return off >= 96 && off < 288 ? "law.sos" : "?";
}

/* sends m and waits for the ACK of type `what` and id; MW_OK with *a, or a
 * refusal in msg (the handle stays open: the caller closes it) */
static int exchange(mw_dev *d, const uint8_t *m, size_t len, uint8_t what, uint16_t id, int timeout_ms,
                    mw_link_ack *a, char *msg, size_t msglen)
{
    int64_t end = now_ns() + (int64_t)timeout_ms * 1000000;
    const char *name = what == MW_LINK_T_PARAM ? "PARAM" : "MODE";
    /* the bytes read with the IDENT or the last ACK go through the decoder
     * first: skipping them would cut the packet it holds (a bad packet) */
    while (d->rx_pos < d->rx_end) {
        int ev;
        d->rx_pos += mw_link_feed(&d->dec, d->rx + d->rx_pos, d->rx_end - d->rx_pos, &ev);
        if (ev == MW_LINK_EV_MSG && d->law && d->dec.msg[0] == MW_LINK_T_TELEM)
            (void)enqueue(d);
    }
    d->rx_pos = d->rx_end = 0;
    if (send_msg(d, m, len, 100000000) != MW_OK) {
        snprintf(msg, msglen, "serial: %s: cannot send the %s: %s", d->path, name, strerror(d->err_errno));
        return MW_EIO;
    }
    while (now_ns() < end) {
        ssize_t n, off = 0;
        int w = wait_in(d, end - now_ns());
        if (w < 0 || (w > 0 && (n = rx_some(d)) < 0)) {
            snprintf(msg, msglen, "serial: %s: the device hung up waiting for the %s's ACK", d->path, name);
            return MW_ENODEV;
        }
        if (w == 0)
            continue;
        while (off < n) {
            int ev;
            off += (ssize_t)mw_link_feed(&d->dec, d->rx + off, (size_t)(n - off), &ev);
            if (ev == MW_LINK_EV_MSG && d->dec.msg[0] == MW_LINK_T_ACK &&
                mw_link_parse_ack(d->dec.msg, d->dec.msg_len, a, NULL) == MW_OK && a->what == what && a->id == id) {
                d->rx_pos = (size_t)off;     /* what came after it (records) is the first read's */
                d->rx_end = (size_t)n;
                return MW_OK;
            }
            if (ev == MW_LINK_EV_MSG && d->law && d->dec.msg[0] == MW_LINK_T_TELEM)
                (void)enqueue(d);    /* the law's first records may precede the MODE's ACK */
            /* anything else before it (IN frames of the I/O mode) is dropped */
        }
    }
    snprintf(msg, msglen, "serial: %s: no ACK of the %s within serial.ident_timeout_ms = %d ms", d->path, name,
             timeout_ms);
    return MW_ETIMEDOUT;
}

int mw_serial_law_start(mw_dev *d, const mw_law_config *lc, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    mw_link_param p;
    mw_link_mode mo;
    mw_link_ack a;
    uint8_t m[MW_LINK_PARAM_LEN];
    int rc;
    /* the firmware designs the cascade of eq. (3) from (n, f0) itself; other
     * filters need filter.c, which the freestanding core does not have */
    if (lc->filter.kind != MW_FILTER_CASCADE || lc->filter.order != 0 || lc->w0 != 0.0) {
        snprintf(msg, msglen, "serial: %s: serial.mode = law runs only law.filter = cascade with law.f0 on the "
                 "device (the firmware's core has no filter design): refused before sending", d->path);
        return MW_EINVAL;
    }
    memset(&p, 0, sizeof p);
    p.set_id = (uint16_t)(d->nonce | 1u);
    p.filter_kind = 0;
    p.filter_order = (uint8_t)lc->n;
    p.renderer = (uint8_t)lc->renderer;
    p.T_us = (uint32_t)cfg->serial_law_period_us;
    p.M = lc->M;
    p.f0 = lc->f0;
    p.K = lc->K;
    p.B = lc->B;
    p.Mp = lc->Mp;
    p.Kc = lc->Kc;
    p.Bc = lc->Bc;
    p.F_max = lc->F_max;
    p.x_min = cfg->serial_x_min;
    p.x_max = cfg->serial_x_max;
    mw_link_encode_param(&p, m);
    if ((rc = exchange(d, m, MW_LINK_PARAM_LEN, MW_LINK_T_PARAM, p.set_id, cfg->serial_ident_timeout_ms, &a,
                       msg, msglen)) != MW_OK)
        return rc;
    if (a.result != MW_LINK_ACK_OK) {
        snprintf(msg, msglen, "serial: %s: the device refused the parameter set: %s (field %s, PARAM byte %u)",
                 d->path, mw_link_nack_str(a.result), param_key(a.detail), (unsigned)a.detail);
        return MW_ERANGE;
    }
    if (a.set_crc != p.set_crc) {
        snprintf(msg, msglen, "serial: %s: the device acknowledged set CRC-32 0x%08lx, sent 0x%08lx: refused",
                 d->path, (unsigned long)a.set_crc, (unsigned long)p.set_crc);
        return MW_EPROTO;
    }
    mo.set_id = p.set_id;
    mo.mode = MW_LINK_MODE_LAW;
    mo.decim = (uint8_t)cfg->serial_decim;
    mw_link_encode_mode(&mo, m);
    d->law = 1;                      /* records may follow the ACK at once: queued */
    if ((rc = exchange(d, m, MW_LINK_MODE_LEN, MW_LINK_T_MODE, mo.set_id, cfg->serial_ident_timeout_ms, &a,
                       msg, msglen)) != MW_OK)
        return rc;
    if (a.result != MW_LINK_ACK_OK || a.set_crc != p.set_crc) {
        d->law = 0;
        snprintf(msg, msglen, "serial: %s: the device refused MODE law for set %u: %s (running set CRC-32 0x%08lx)",
                 d->path, (unsigned)mo.set_id, mw_link_nack_str(a.result), (unsigned long)a.set_crc);
        return MW_EPROTO;
    }
    d->sent = p;
    return MW_OK;
}

const mw_link_param *mw_serial_param(const mw_dev *d)
{
    return &d->sent;
}

uint64_t mw_serial_dropped(const mw_dev *d)
{
    return d->q_dropped;
}

const struct mw_backend mw_backend_serial = {
    "serial", "tty (USB CDC-ACM, UART) speaking the byte-stream link of rt/link.h ([serial] keys)",
    MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    serial_open, serial_close, serial_read, serial_write, serial_error
};
