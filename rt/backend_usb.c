/* SPDX-License-Identifier: BSD-3-Clause */
/* backend_usb.c: USB backend for an encoder+actuator speaking the vendor
 * protocol of rt/frame.h (interrupt IN encoder frames, interrupt OUT force
 * commands). VID/PID, interface and endpoints come from [usb].
 *
 * libusb-1.0 finds the device (enumeration, descriptors); the daemon then
 * opens its usbfs node itself, claims the interface on that descriptor and
 * runs each cycle's two interrupt transfers as usbfs URBs (SUBMITURB, poll,
 * REAPURBNDELAY) that live in the device handle. libusb_submit_transfer()
 * allocates the URB array of its Linux backend on every call (and frees it on
 * completion): two calloc and two free per cycle on the real-time thread.
 * These URBs are allocated once, in open(); a cycle makes only system calls.
 * A missing frame is a bounded MW_ETIMEDOUT (poll up to usb.timeout_ms, then
 * DISCARDURB), never a hang. Unplug shows up as ENODEV/ESHUTDOWN -> MW_ENODEV;
 * a stall as EPIPE. Messages keep libusb's error names. */
#include "backend.h"
#include "frame.h"
#include "mwidth/errors.h"

#include <sys/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <errno.h>
#include <fcntl.h>
#include <libusb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

#define USB_BUF 64   /* IN buffer larger than a frame: overlong frames are seen and rejected */

struct mw_dev {
    int  fd;                          /* the usbfs node, O_RDWR, flock'ed: one daemon per device */
    struct usbdevfs_urb *urb_in, *urb_out;  /* allocated in open (a flexible array member ends the struct) */
    unsigned char inbuf[USB_BUF], outbuf[MW_FRAME_LEN];
    unsigned char ep_in, ep_out;
    int  interface, claimed;
    int  timeout_ms;
    uint16_t out_seq, last_in_seq;
    int  last_err;                    /* a LIBUSB_ERROR_* for the message */
    char err[96];
};

static int map_libusb(int rc)
{
    switch (rc) {
    case LIBUSB_SUCCESS:          return MW_OK;
    case LIBUSB_ERROR_TIMEOUT:    return MW_ETIMEDOUT;
    case LIBUSB_ERROR_NO_DEVICE:  return MW_ENODEV;
    case LIBUSB_ERROR_ACCESS:     return MW_EPERM;
    case LIBUSB_ERROR_NOT_FOUND:  return MW_ENODEV;
    default:                      return MW_EIO;
    }
}

/* an errno of usbfs (or a URB's negative status) as libusb names it */
static int errno_libusb(int e)
{
    switch (e) {
    case ENODEV: case ESHUTDOWN: return LIBUSB_ERROR_NO_DEVICE;
    case EPIPE:                  return LIBUSB_ERROR_PIPE;
    case ETIMEDOUT:              return LIBUSB_ERROR_TIMEOUT;
    case EACCES: case EPERM:     return LIBUSB_ERROR_ACCESS;
    case EOVERFLOW:              return LIBUSB_ERROR_OVERFLOW;
    case ENOENT:                 return LIBUSB_ERROR_NOT_FOUND;
    default:                     return LIBUSB_ERROR_IO;
    }
}

static void usb_close(mw_dev *d)
{
    if (!d)
        return;
    if (d->fd >= 0) {
        if (d->claimed) {
            struct usbdevfs_ioctl cmd;
            unsigned int ifc = (unsigned int)d->interface;
            ioctl(d->fd, USBDEVFS_RELEASEINTERFACE, &ifc);
            /* give the interface back to its kernel driver, if it had one */
            cmd.ifno = d->interface;
            cmd.ioctl_code = USBDEVFS_CONNECT;
            cmd.data = NULL;
            ioctl(d->fd, USBDEVFS_IOCTL, &cmd);
        }
        close(d->fd);      /* the kernel discards any URB still in flight */
    }
    free(d->urb_in);
    free(d->urb_out);
    free(d);
}

/* bus and address of the first VID:PID device (libusb enumeration, no open) */
static int find_device(int vid, int pid, unsigned *bus, unsigned *addr, char *msg, size_t msglen)
{
    libusb_context *ctx = NULL;
    libusb_device **list = NULL;
    ssize_t n, i;
    int rc = libusb_init(&ctx), found = 0;
    if (rc) {
        snprintf(msg, msglen, "usb: libusb_init: %s", libusb_error_name(rc));
        return map_libusb(rc);
    }
    n = libusb_get_device_list(ctx, &list);
    for (i = 0; i < n && !found; i++) {
        struct libusb_device_descriptor dd;
        if (libusb_get_device_descriptor(list[i], &dd) == 0 && dd.idVendor == vid && dd.idProduct == pid) {
            *bus = libusb_get_bus_number(list[i]);
            *addr = libusb_get_device_address(list[i]);
            found = 1;
        }
    }
    if (n >= 0)
        libusb_free_device_list(list, 1);
    libusb_exit(ctx);
    if (!found) {
        snprintf(msg, msglen, "usb: no device %04x:%04x found (or no permission: see rt/60-mwidth-rtd.rules)",
                 vid, pid);
        return MW_ENODEV;
    }
    return MW_OK;
}

static int usb_open(mw_dev **out, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    mw_dev *d = calloc(1, sizeof *d);
    struct usbdevfs_disconnect_claim dc;
    unsigned bus = 0, addr = 0;
    char node[64];
    int rc;
    *out = NULL;
    if (!d) {
        snprintf(msg, msglen, "usb: out of memory");
        return MW_ENOMEM;
    }
    d->fd = -1;
    d->urb_in = calloc(1, sizeof *d->urb_in);
    d->urb_out = calloc(1, sizeof *d->urb_out);
    if (!d->urb_in || !d->urb_out) {
        snprintf(msg, msglen, "usb: out of memory");
        usb_close(d);
        return MW_ENOMEM;
    }
    d->interface = cfg->interface;
    d->timeout_ms = cfg->timeout_ms;
    d->ep_in = (unsigned char)cfg->ep_in;
    d->ep_out = (unsigned char)cfg->ep_out;
    if ((rc = find_device(cfg->vid, cfg->pid, &bus, &addr, msg, msglen)) != MW_OK) {
        usb_close(d);
        return rc;
    }
    snprintf(node, sizeof node, "/dev/bus/usb/%03u/%03u", bus, addr);
    d->fd = open(node, O_RDWR | O_CLOEXEC);
    if (d->fd < 0) {
        int e = errno;
        snprintf(msg, msglen, "usb: device %s: %s%s", node, strerror(e),
                 e == EACCES ? " (see rt/60-mwidth-rtd.rules)" : "");
        usb_close(d);
        return map_libusb(errno_libusb(e));
    }
    /* the instance lock: a second mwidth-rtd on the same device refuses
     * before it claims anything (flock, released at exit, also on a crash) */
    if (flock(d->fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        snprintf(msg, msglen, "usb: device %s: %s", node,
                 e == EWOULDBLOCK ? "in use by another mwidth-rtd (locked)" : strerror(e));
        usb_close(d);
        return MW_EPERM;
    }
    /* claim, detaching a kernel driver first (libusb's auto-detach) */
    memset(&dc, 0, sizeof dc);
    dc.interface = (unsigned int)cfg->interface;
    dc.flags = USBDEVFS_DISCONNECT_CLAIM_EXCEPT_DRIVER;
    snprintf(dc.driver, sizeof dc.driver, "usbfs");
    rc = ioctl(d->fd, USBDEVFS_DISCONNECT_CLAIM, &dc);
    if (rc != 0 && errno == ENOTTY) {      /* kernels before 3.16 */
        unsigned int ifc = (unsigned int)cfg->interface;
        rc = ioctl(d->fd, USBDEVFS_CLAIMINTERFACE, &ifc);
    }
    if (rc != 0) {
        int e = errno_libusb(errno == EBUSY ? EBUSY : errno);
        snprintf(msg, msglen, "usb: claim interface %d: %s", cfg->interface,
                 errno == EBUSY ? "LIBUSB_ERROR_BUSY" : libusb_error_name(e));
        usb_close(d);
        return errno == EBUSY ? MW_EIO : map_libusb(e);
    }
    d->claimed = 1;
    *out = d;
    return MW_OK;
}

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

/* One interrupt transfer: submit the handle's URB and reap it within
 * usb.timeout_ms; on timeout it is discarded. No allocation. */
static int run_urb(mw_dev *d, struct usbdevfs_urb *u, unsigned char ep, unsigned char *buf, int len)
{
    double deadline;
    memset(u, 0, sizeof *u);
    u->type = USBDEVFS_URB_TYPE_INTERRUPT;
    u->endpoint = ep;
    u->buffer = buf;
    u->buffer_length = len;
    u->usercontext = u;
    if (ioctl(d->fd, USBDEVFS_SUBMITURB, u) != 0) {
        d->last_err = errno_libusb(errno);
        return map_libusb(d->last_err);
    }
    deadline = now_ms() + (double)d->timeout_ms;
    for (;;) {
        struct usbdevfs_urb *got = NULL;
        struct pollfd pfd;
        double left;
        if (ioctl(d->fd, USBDEVFS_REAPURBNDELAY, &got) == 0) {
            if (got != u)          /* only one URB is ever in flight */
                continue;
            if (u->status == 0)
                return MW_OK;
            d->last_err = errno_libusb(-u->status);
            return map_libusb(d->last_err);
        }
        if (errno == EINTR)
            continue;
        if (errno != EAGAIN) {
            d->last_err = errno_libusb(errno);
            return map_libusb(d->last_err);
        }
        left = deadline - now_ms();
        if (left <= 0.0)
            break;
        pfd.fd = d->fd;
        pfd.events = POLLOUT;      /* usbfs: a reapable URB */
        pfd.revents = 0;
        if (poll(&pfd, 1, (int)left + 1) < 0 && errno != EINTR) {
            d->last_err = LIBUSB_ERROR_IO;
            return MW_EIO;
        }
    }
    /* timed out: discard it and collect it (bounded), so the next submit is clean */
    if (ioctl(d->fd, USBDEVFS_DISCARDURB, u) == 0) {
        double stop = now_ms() + (double)d->timeout_ms;
        while (now_ms() < stop) {
            struct usbdevfs_urb *got = NULL;
            if (ioctl(d->fd, USBDEVFS_REAPURBNDELAY, &got) == 0 && got == u)
                break;
            if (errno != EAGAIN && errno != EINTR)
                break;
        }
    }
    d->last_err = LIBUSB_ERROR_TIMEOUT;
    return MW_ETIMEDOUT;
}

/* IN frame -> neutral sample: the MW_IN_* status bits map one to one */
static int usb_read(mw_dev *d, mw_sample *s)
{
    mw_frame_in f;
    int rc = run_urb(d, d->urb_in, d->ep_in, d->inbuf, USB_BUF), why;
    if (rc)
        return rc;
    rc = mw_frame_parse_in(d->inbuf, (size_t)d->urb_in->actual_length, &f, &why);
    if (rc) {
        d->last_err = 0;
        strcpy(d->err, mw_frame_reject_str(why));
        return rc;
    }
    d->last_in_seq = f.seq;
    s->seq = f.seq;
    s->counts = f.counts;
    s->t_us = f.t_us;
    s->flags = ((f.status & MW_IN_AMP_ENABLED) ? MW_SAMPLE_AMP_ENABLED : 0u) |
               ((f.status & MW_IN_ESTOP) ? MW_SAMPLE_ESTOP : 0u) |
               ((f.status & MW_IN_FAULT) ? MW_SAMPLE_FAULT : 0u);
    return MW_OK;
}

static int usb_write(mw_dev *d, double F_act_N, int amp_on)
{
    mw_frame_out o;
    o.seq = ++d->out_seq;
    o.force_un = amp_on ? mw_force_to_un(F_act_N) : 0;
    o.flags = amp_on ? MW_OUT_AMP_ENABLE : 0;
    o.echo_seq = d->last_in_seq;
    mw_frame_encode_out(&o, d->outbuf);
    return run_urb(d, d->urb_out, d->ep_out, d->outbuf, MW_FRAME_LEN);
}
static const char *usb_error(mw_dev *d)
{
    if (!d)
        return "no device";
    if (d->last_err == LIBUSB_ERROR_PIPE)
        return "LIBUSB_ERROR_PIPE (endpoint stalled)";
    if (d->last_err)
        return libusb_error_name(d->last_err);
    return d->err[0] ? d->err : "no error";
}

const struct mw_backend mw_backend_usb = {
    "usb", "USB device (libusb enumeration, usbfs URBs) speaking the vendor protocol of rt/frame.h ([usb] keys)",
    MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    usb_open, usb_close, usb_read, usb_write, usb_error
};
