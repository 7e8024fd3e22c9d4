/* SPDX-License-Identifier: BSD-3-Clause */
/* backend_usb.c: libusb-1.0 backend for a USB encoder+actuator speaking the
 * vendor protocol of rt/frame.h (interrupt IN encoder frames, interrupt OUT
 * force commands). VID/PID, interface and endpoints come from [usb].
 *
 * The two libusb_transfer objects and their buffers are allocated once in
 * open(); each cycle resubmits them and waits with
 * libusb_handle_events_timeout_completed() for at most usb.timeout_ms, so a
 * missing frame is a bounded MW_ETIMEDOUT, never a hang. (libusb's Linux
 * backend still allocates its usbfs URB inside libusb_submit_transfer(); the
 * daemon's own code allocates nothing per cycle.) Hot-unplug shows up as
 * LIBUSB_ERROR_NO_DEVICE / LIBUSB_TRANSFER_NO_DEVICE -> MW_ENODEV. */
#include "backend.h"
#include "frame.h"
#include "mwidth/errors.h"

#include <errno.h>
#include <fcntl.h>
#include <libusb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/time.h>
#include <unistd.h>

#define USB_BUF 64   /* IN buffer larger than a frame: overlong frames are seen and rejected */

struct mw_dev {
    libusb_context       *ctx;
    int                   lock_fd;   /* the usbfs node, flock'ed: one daemon per device */
    libusb_device_handle *h;
    struct libusb_transfer *tin, *tout;
    unsigned char inbuf[USB_BUF], outbuf[MW_FRAME_LEN];
    int  done_in, done_out;
    int  interface, claimed;
    int  timeout_ms;
    uint16_t out_seq, last_in_seq;
    int  last_err;
    char err[96];
};

static void LIBUSB_CALL cb_in(struct libusb_transfer *t)
{
    ((struct mw_dev *)t->user_data)->done_in = 1;
}

static void LIBUSB_CALL cb_out(struct libusb_transfer *t)
{
    ((struct mw_dev *)t->user_data)->done_out = 1;
}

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

static void usb_close(mw_dev *d)
{
    if (!d)
        return;
    if (d->tin)
        libusb_free_transfer(d->tin);
    if (d->tout)
        libusb_free_transfer(d->tout);
    if (d->h) {
        if (d->claimed)
            libusb_release_interface(d->h, d->interface);
        libusb_close(d->h);
    }
    if (d->ctx)
        libusb_exit(d->ctx);
    if (d->lock_fd >= 0)
        close(d->lock_fd);
    free(d);
}

static int usb_open(mw_dev **out, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    mw_dev *d = calloc(1, sizeof *d);
    int rc;
    *out = NULL;
    if (!d) {
        snprintf(msg, msglen, "usb: out of memory");
        return MW_ENOMEM;
    }
    d->interface = cfg->interface;
    d->timeout_ms = cfg->timeout_ms;
    d->lock_fd = -1;
    rc = libusb_init(&d->ctx);
    if (rc) {
        snprintf(msg, msglen, "usb: libusb_init: %s", libusb_error_name(rc));
        usb_close(d);
        return map_libusb(rc);
    }
    d->h = libusb_open_device_with_vid_pid(d->ctx, (uint16_t)cfg->vid, (uint16_t)cfg->pid);
    if (!d->h) {
        snprintf(msg, msglen, "usb: no device %04x:%04x found (or no permission: see rt/60-mwidth-rtd.rules)",
                 cfg->vid, cfg->pid);
        usb_close(d);
        return MW_ENODEV;
    }
    {   /* an instance lock on the device node: a second mwidth-rtd on the same
         * device refuses before it claims anything (flock, released at exit,
         * also when the process dies) */
        libusb_device *dv = libusb_get_device(d->h);
        char node[64];
        snprintf(node, sizeof node, "/dev/bus/usb/%03u/%03u", (unsigned)libusb_get_bus_number(dv),
                 (unsigned)libusb_get_device_address(dv));
        d->lock_fd = open(node, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
        if (d->lock_fd >= 0 && flock(d->lock_fd, LOCK_EX | LOCK_NB) != 0) {
            int e = errno;
            snprintf(msg, msglen, "usb: device %s: %s", node,
                     e == EWOULDBLOCK ? "in use by another mwidth-rtd (locked)" : strerror(e));
            usb_close(d);
            return MW_EPERM;
        }
    }
    libusb_set_auto_detach_kernel_driver(d->h, 1);
    rc = libusb_claim_interface(d->h, cfg->interface);
    if (rc) {
        snprintf(msg, msglen, "usb: claim interface %d: %s", cfg->interface, libusb_error_name(rc));
        usb_close(d);
        return map_libusb(rc);
    }
    d->claimed = 1;
    d->tin = libusb_alloc_transfer(0);
    d->tout = libusb_alloc_transfer(0);
    if (!d->tin || !d->tout) {
        snprintf(msg, msglen, "usb: out of memory");
        usb_close(d);
        return MW_ENOMEM;
    }
    libusb_fill_interrupt_transfer(d->tin, d->h, (unsigned char)cfg->ep_in, d->inbuf, USB_BUF,
                                   cb_in, d, (unsigned)cfg->timeout_ms);
    libusb_fill_interrupt_transfer(d->tout, d->h, (unsigned char)cfg->ep_out, d->outbuf, MW_FRAME_LEN,
                                   cb_out, d, (unsigned)cfg->timeout_ms);
    *out = d;
    return MW_OK;
}

/* Submits t and waits for its completion (libusb applies the timeout). */
static int run_transfer(mw_dev *d, struct libusb_transfer *t, int *done)
{
    struct timeval tv;
    int rc, guard = 0;
    *done = 0;
    rc = libusb_submit_transfer(t);
    if (rc) {
        d->last_err = rc;
        return map_libusb(rc);
    }
    /* libusb applies the timeout; this bound (one ms more) only guards the
     * wait. A normalised timeval: usb.timeout_ms goes up to 10 s. */
    tv.tv_sec = (d->timeout_ms + 1) / 1000;
    tv.tv_usec = 1000L * ((d->timeout_ms + 1) % 1000);
    while (!*done) {
        rc = libusb_handle_events_timeout_completed(d->ctx, &tv, done);
        if (rc && rc != LIBUSB_ERROR_INTERRUPTED) {
            libusb_cancel_transfer(t);
            d->last_err = rc;
            return map_libusb(rc);
        }
        if (++guard > 1000000)
            return MW_EIO;
    }
    switch (t->status) {
    case LIBUSB_TRANSFER_COMPLETED: return MW_OK;
    case LIBUSB_TRANSFER_TIMED_OUT: d->last_err = LIBUSB_ERROR_TIMEOUT; return MW_ETIMEDOUT;
    case LIBUSB_TRANSFER_NO_DEVICE: d->last_err = LIBUSB_ERROR_NO_DEVICE; return MW_ENODEV;
    case LIBUSB_TRANSFER_STALL:     d->last_err = LIBUSB_ERROR_PIPE; return MW_EIO;
    default:                        d->last_err = LIBUSB_ERROR_IO; return MW_EIO;
    }
}

/* IN frame -> neutral sample: the MW_IN_* status bits map one to one */
static int usb_read(mw_dev *d, mw_sample *s)
{
    mw_frame_in f;
    int rc = run_transfer(d, d->tin, &d->done_in), why;
    if (rc)
        return rc;
    rc = mw_frame_parse_in(d->inbuf, (size_t)d->tin->actual_length, &f, &why);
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
    return run_transfer(d, d->tout, &d->done_out);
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
    "usb", "libusb device speaking the vendor protocol of rt/frame.h ([usb] keys)",
    MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    usb_open, usb_close, usb_read, usb_write, usb_error
};
