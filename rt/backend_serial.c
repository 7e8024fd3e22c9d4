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
 * restarted: MW_EIO. */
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

static void serial_close(mw_dev *d)
{
    if (!d)
        return;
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
    if (id->period_us != (uint32_t)cfg->period_us)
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

/* rx[off, n) through the decoder; the newest IN frame into *f */
static int take(mw_dev *d, size_t off, size_t n, mw_frame_in *f, int *have)
{
    while (off < n) {
        int ev, why;
        mw_frame_in x;
        off += mw_link_feed(&d->dec, d->rx + off, n - off, &ev);
        if (ev != MW_LINK_EV_MSG)
            continue;            /* a bad packet: counted by the decoder, resynchronised */
        switch (d->dec.msg[0]) {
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
            d->unexpected++;
        }
    }
    return MW_OK;
}

static int serial_read(mw_dev *d, mw_sample *s)
{
    int64_t start = now_ns(), end = start + (d->have_last ? d->wait_ns : d->first_wait_ns);
    mw_frame_in f;
    int have = 0, rc;
    if (d->gone)
        return MW_ENODEV;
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
    o.seq = ++d->out_seq;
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
        snprintf(d->err, sizeof d->err, "serial %s: IN frame: %s", d->path, mw_frame_reject_str(d->err_why));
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

const struct mw_backend mw_backend_serial = {
    "serial", "tty (USB CDC-ACM, UART) speaking the byte-stream link of rt/link.h ([serial] keys)",
    MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    serial_open, serial_close, serial_read, serial_write, serial_error
};
