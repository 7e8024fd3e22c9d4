/* test_rt_usb.c: the libusb backend of mwidth-rtd against an emulated USB
 * encoder+actuator. umockdev presents a device (VID:PID 1209:4d57, one vendor
 * interface, interrupt endpoints 0x81 IN and 0x01 OUT, 16-byte packets) to the
 * real, unmodified libusb and answers its usbfs ioctls from a handler: IN URBs
 * get encoder frames of rt/frame.h with the counts of the library's plant
 * simulator, OUT URBs are parsed and their force advances the plant by one
 * period (lock-step, T = 10 ms because an emulated round trip takes ~1 ms).
 * Faults injected at cycle 8: unplug, stall, timeout, short frame, corrupt
 * frame, stale sequence, device e-stop; each must end with the right fault and
 * message and, where the device is still reachable, a last OUT frame with zero
 * force and the amplifier-enable flag clear.
 * Must run under umockdev-wrapper (exit 77 = skipped, as libfprint does). */
#include <sys/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <errno.h>
#include <math.h>
#include <glib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <umockdev.h>

#include "check.h"
#include "frame.h"
#include "rtd.h"
#include "mwidth.h"
#include "mwidth/plant.h"

enum { F_NONE, F_UNPLUG, F_STALL, F_TIMEOUT, F_SHORT, F_CORRUPT, F_STALE, F_ESTOP };
#define MAXQ 8
#define MAXOUT 4096

typedef struct emu {
    GMutex lock;
    int fault, fault_at;
    int cycle;                       /* IN frames produced */
    uint16_t seq;
    mw_plant plant;
    double T;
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
    if (!(faulty && E.fault == F_STALE))
        E.seq++;
    f.seq = E.seq;
    f.counts = mw_plant_counts(&E.plant);
    if (E.nin < MAXOUT)
        E.in_counts[E.nin++] = f.counts;
    f.t_us = (uint32_t)(k * E.T * 1e6);
    f.status = (faulty && E.fault == F_ESTOP) ? MW_IN_ESTOP : 0;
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
        struct usbdevfs_urb *urb = (struct usbdevfs_urb *)ud->data;
        UMockdevIoctlData *bd = umockdev_ioctl_data_resolve(ud, G_STRUCT_OFFSET(struct usbdevfs_urb, buffer),
                                                            (gsize)urb->buffer_length, NULL);
        int faulty = E.fault != F_NONE && E.cycle >= E.fault_at;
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
            if (mw_frame_parse_out((const uint8_t *)bd->data, (size_t)urb->buffer_length, &o, NULL) == MW_OK) {
                double F = (o.flags & MW_OUT_AMP_ENABLE) ? o.force_un / MW_FORCE_UN_PER_N : 0.0;
                if (E.nout < MAXOUT)
                    E.out[E.nout++] = o;
                mw_plant_advance(&E.plant, F, 0.0);
            } else {
                E.out_bad++;
            }
            push_ready(ud, 0, urb->buffer_length);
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
        umockdev_ioctl_data_set_ptr(p, 0, ud);
        umockdev_ioctl_data_unref(p);
        umockdev_ioctl_data_unref(ud);
        umockdev_ioctl_client_complete(client, 0, 0);
        break;
    }
    case USBDEVFS_DISCARDURB:
        if (E.pending && E.pending->client_addr == (gulong)(*(void **)arg->data)) {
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

static void emu_reset(int fault)
{
    mw_plant_config pc;
    g_mutex_lock(&E.lock);
    E.fault = fault;
    E.fault_at = 8;
    E.cycle = 0;
    E.seq = 100;
    E.nout = 0;
    E.nin = 0;
    E.out_bad = 0;
    E.nready = E.ndiscarded = 0;
    E.pending = NULL;
    E.T = 0.01;
    mw_plant_config_default(&pc);
    mw_device_preset("phantom-l2", &pc.dev);
    mw_env_preset("none", &pc.env);
    pc.T = E.T;
    pc.F_act_max = 12.0;
    mw_plant_init(&E.plant, &pc, NULL);
    mw_plant_reset(&E.plant, 0.01, 0.0);     /* start off zero: 10 mm */
    g_mutex_unlock(&E.lock);
}

static void base_cfg(mw_rt_config *c, double duration_s)
{
    char msg[200];
    mw_rt_config_default(c);
    c->backend = MW_BACKEND_USB;
    c->period_us = 10000;
    c->timeout_ms = 30;
    c->duration_s = duration_s;
    c->dma_latency = 0;
    c->priority = 1;
    c->overrun_us = 9000;
    c->overrun_fault_us = 1000000;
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

static void test_fault(int fault, int want_code, const char *want_msg, int device_reachable)
{
    mw_rt_config c;
    mw_rtd_result r;
    base_cfg(&c, 0.4);
    emu_reset(fault);
    CHECK_EQ_INT(run(&c, &r), 1);
    CHECK_EQ_INT(r.fault, want_code);
    CHECK(strstr(r.message, want_msg) != NULL);
    if (!strstr(r.message, want_msg))
        fprintf(stderr, "fault %d: message \"%s\", wanted \"%s\"\n", fault, r.message, want_msg);
    CHECK_EQ_INT(r.amp_on_at_exit, 0);
    printf("usb fault %d: %s\n", fault, r.message);
    if (device_reachable)
        check_device_safe();
    else   /* unplugged: nothing reached the device after the fault cycle */
        CHECK(E.nout <= 8);
}

int main(void)
{
    UMockdevTestbed *tb;
    UMockdevIoctlBase *handler;
    GError *gerr = NULL;
    const char *pre = getenv("LD_PRELOAD");
    if (!pre || !strstr(pre, "libumockdev-preload")) {
        fprintf(stderr, "test_rt_usb: SKIP: not running under umockdev-wrapper\n");
        return 77;
    }
    g_mutex_init(&E.lock);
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
    test_fault(F_UNPLUG, MW_ENODEV, "device unplugged", 0);
    g_object_unref(handler);
    g_object_unref(tb);
    return check_report("test_rt_usb");
}
