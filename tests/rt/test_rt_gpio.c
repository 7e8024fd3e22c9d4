/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_gpio.c: the real libgpiod v2 path of mwidth-rtd (rt/gpio.c, no
 * seam) against an emulated GPIO chip. umockdev presents /dev/gpiochip0; its
 * handler answers the chip ioctls and, for GPIO_V2_GET_LINE_IOCTL, returns
 * the fd of a second emulated node whose handler plays the line request
 * (GPIO_V2_LINE_SET_VALUES / GET_VALUES; logical values, the active-low flag
 * is applied here as the kernel would). The daemon runs in-process on the sim
 * backend: the amplifier line must be requested inactive, enabled only after
 * the first valid frames and disabled at the end; pressing the (active-low)
 * e-stop in cycle 40 must fault in that cycle with the amplifier line dropped
 * in the same cycle. Edge events are not emulated (poll on the emulated fd
 * never reports POLLIN), so the e-stop is seen through the line level here.
 * Rows of the fault-injection table on this real path: the e-stop pressed
 * before start (refused, exit 2, the amplifier line never driven active) and
 * a GPIO write error (the chip fails GPIO_V2_LINE_SET_VALUES: at the enable,
 * a fault; in the safe stop, a message that says the line did not go off).
 * Must run under umockdev-wrapper (exit 77 = skipped). */
#include <sys/ioctl.h>
#include <linux/gpio.h>
#include <errno.h>
#include <fcntl.h>
#include <glib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <umockdev.h>

#include "check.h"
#include "rtd.h"
#include "mwidth/errors.h"

#define MAXEV 4096

typedef struct gpio_emu {
    GMutex lock;
    unsigned nlines, offsets[8];
    uint64_t flags[8];           /* GPIO_V2_LINE_FLAG_* per requested line */
    int out_init[8];             /* requested output value (logical) */
    int phys[8];                 /* physical level per requested line */
    int gets;                    /* GET_VALUES calls: one per loop cycle */
    int press_at;                /* GET_VALUES call at which the e-stop is pressed */
    int nset;
    int set_amp[MAXEV], set_at_get[MAXEV];
    int requests;
    int fail_set_on, fail_set_off; /* SET_VALUES of the amp line to active / inactive fails (EIO) */
} gpio_emu;

static gpio_emu G;
enum { AMP = 0, ESTOP = 1, STROBE = 2 };   /* chip offsets used by the test */

static int index_of(unsigned offset)
{
    unsigned i;
    for (i = 0; i < G.nlines; i++)
        if (G.offsets[i] == offset)
            return (int)i;
    return -1;
}

static gboolean on_line(UMockdevIoctlBase *h, UMockdevIoctlClient *c, gpointer u)
{
    gulong req = umockdev_ioctl_client_get_request(c);
    UMockdevIoctlData *arg = umockdev_ioctl_client_get_arg(c);
    UMockdevIoctlData *d;
    struct gpio_v2_line_values *v;
    unsigned i;
    (void)h; (void)u;
    if (req != GPIO_V2_LINE_SET_VALUES_IOCTL && req != GPIO_V2_LINE_GET_VALUES_IOCTL)
        return FALSE;
    g_mutex_lock(&G.lock);
    d = umockdev_ioctl_data_resolve(arg, 0, sizeof *v, NULL);
    v = (struct gpio_v2_line_values *)d->data;
    if (req == GPIO_V2_LINE_SET_VALUES_IOCTL) {
        int a = index_of(AMP);
        if (a >= 0 && (v->mask & (1ULL << a))) {
            int want = (int)((v->bits >> a) & 1);
            if ((want && G.fail_set_on) || (!want && G.fail_set_off && G.phys[a] !=
                                            ((G.flags[a] & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0))) {
                umockdev_ioctl_data_unref(d);
                umockdev_ioctl_client_complete(c, -1, EIO);
                g_mutex_unlock(&G.lock);
                return TRUE;
            }
        }
        for (i = 0; i < G.nlines; i++)
            if (v->mask & (1ULL << i)) {
                int logical = (v->bits >> i) & 1;
                G.phys[i] = logical ^ ((G.flags[i] & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0);
                if (G.offsets[i] == AMP && G.nset < MAXEV) {
                    G.set_amp[G.nset] = G.phys[i];
                    G.set_at_get[G.nset] = G.gets;
                    G.nset++;
                }
            }
    } else {
        int e = index_of(ESTOP);
        if (e >= 0 && G.gets == G.press_at)
            G.phys[e] = 0;                       /* normally-closed switch opened: low */
        G.gets++;
        v->bits = 0;
        for (i = 0; i < G.nlines; i++)
            if ((v->mask & (1ULL << i)) &&
                (G.phys[i] ^ ((G.flags[i] & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0)))
                v->bits |= 1ULL << i;
    }
    umockdev_ioctl_data_unref(d);
    umockdev_ioctl_client_complete(c, 0, 0);
    g_mutex_unlock(&G.lock);
    return TRUE;
}

static gboolean on_chip(UMockdevIoctlBase *h, UMockdevIoctlClient *c, gpointer u)
{
    gulong req = umockdev_ioctl_client_get_request(c);
    UMockdevIoctlData *arg = umockdev_ioctl_client_get_arg(c);
    UMockdevIoctlData *d;
    (void)h; (void)u;
    if (req == GPIO_GET_CHIPINFO_IOCTL) {
        struct gpiochip_info *ci;
        d = umockdev_ioctl_data_resolve(arg, 0, sizeof *ci, NULL);
        ci = (struct gpiochip_info *)d->data;
        strcpy(ci->name, "gpiochip0");
        strcpy(ci->label, "mwidth-emu");
        ci->lines = 8;
        umockdev_ioctl_data_unref(d);
        umockdev_ioctl_client_complete(c, 0, 0);
        return TRUE;
    }
    if (req == GPIO_V2_GET_LINE_IOCTL) {
        struct gpio_v2_line_request *r;
        unsigned i, a;
        g_mutex_lock(&G.lock);
        d = umockdev_ioctl_data_resolve(arg, 0, sizeof *r, NULL);
        r = (struct gpio_v2_line_request *)d->data;
        G.nlines = r->num_lines < 8 ? r->num_lines : 8;
        for (i = 0; i < G.nlines; i++) {
            G.offsets[i] = r->offsets[i];
            G.flags[i] = r->config.flags;
            G.out_init[i] = 0;
        }
        for (a = 0; a < r->config.num_attrs && a < GPIO_V2_LINE_NUM_ATTRS_MAX; a++) {
            struct gpio_v2_line_config_attribute *ca = &r->config.attrs[a];
            for (i = 0; i < G.nlines; i++) {
                if (!(ca->mask & (1ULL << i)))
                    continue;
                if (ca->attr.id == GPIO_V2_LINE_ATTR_ID_FLAGS)
                    G.flags[i] = ca->attr.flags;
                else if (ca->attr.id == GPIO_V2_LINE_ATTR_ID_OUTPUT_VALUES)
                    G.out_init[i] = (ca->attr.values >> i) & 1;
            }
        }
        for (i = 0; i < G.nlines; i++) {
            int al = (G.flags[i] & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0;
            if (G.flags[i] & GPIO_V2_LINE_FLAG_OUTPUT)
                G.phys[i] = G.out_init[i] ^ al;
            else if (G.offsets[i] == ESTOP)
                G.phys[i] = 1;                   /* released: the NC switch pulls high */
        }
        G.requests++;
        r->fd = open("/dev/gpioline0", O_RDWR);
        umockdev_ioctl_data_unref(d);
        umockdev_ioctl_client_complete(c, r->fd < 0 ? -1 : 0, r->fd < 0 ? EIO : 0);
        g_mutex_unlock(&G.lock);
        return TRUE;
    }
    return FALSE;
}

static void cfg_gpio(mw_rt_config *c, int amp_active_low)
{
    char msg[200];
    mw_rt_config_default(c);
    c->duration_s = 0.12;
    c->dma_latency = 0;
    c->priority = 1;
    c->overrun_fault_us = 1000000;
    c->overrun_max_consecutive = 100000;
    strcpy(c->gpio_chip, "/dev/gpiochip0");
    c->amp_line = AMP;
    c->amp_active_low = amp_active_low;
    c->estop_line = ESTOP;
    c->estop_active_low = 1;
    c->strobe_line = STROBE;
    mw_rt_config_finish(c, msg, sizeof msg);
}

static int run(const mw_rt_config *c, mw_rtd_result *r, int press_at)
{
    mw_rtd_hooks h;
    FILE *devnull = fopen("/dev/null", "w");
    int rc;
    g_mutex_lock(&G.lock);
    G.nset = 0;
    G.gets = 0;
    G.press_at = press_at;
    G.requests = 0;
    g_mutex_unlock(&G.lock);
    memset(&h, 0, sizeof h);      /* hooks.gpio NULL: the real libgpiod table */
    h.out = devnull;
    h.err = devnull;
    rc = mw_rtd_run(c, &h, r);
    fclose(devnull);
    return rc;
}

static int first_enable(void)
{
    int i, want;
    for (i = 0; i < G.nset; i++) {
        want = !(G.flags[index_of(AMP)] & GPIO_V2_LINE_FLAG_ACTIVE_LOW);
        if (G.set_amp[i] == want)
            return i;
    }
    return -1;
}

static void test_lines(int amp_active_low)
{
    mw_rt_config c;
    mw_rtd_result r;
    int a, e, s, en, off_level = amp_active_low ? 1 : 0;
    cfg_gpio(&c, amp_active_low);
    CHECK_EQ_INT(run(&c, &r, -1), 0);
    CHECK_EQ_INT(G.requests, 1);
    CHECK_EQ_INT(G.nlines, 3);
    a = index_of(AMP); e = index_of(ESTOP); s = index_of(STROBE);
    CHECK(a >= 0 && e >= 0 && s >= 0);
    if (a < 0 || e < 0 || s < 0)
        return;
    CHECK(G.flags[a] & GPIO_V2_LINE_FLAG_OUTPUT);
    CHECK_EQ_INT((G.flags[a] & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0, amp_active_low);
    CHECK(G.flags[e] & GPIO_V2_LINE_FLAG_INPUT);
    CHECK(G.flags[e] & GPIO_V2_LINE_FLAG_ACTIVE_LOW);
    CHECK((G.flags[e] & (GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING)) ==
          (GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING));
    CHECK(G.flags[s] & GPIO_V2_LINE_FLAG_OUTPUT);
    CHECK_EQ_INT(G.out_init[a], 0);            /* requested inactive: amplifier off */
    CHECK_EQ_INT(G.gets, 120);                 /* the e-stop level read once per cycle */
    en = first_enable();
    CHECK(en >= 0);
    if (en >= 0)                               /* enabled in cycle 2, after 3 valid frames */
        CHECK_EQ_INT(G.set_at_get[en], 3);
    CHECK_EQ_INT(G.phys[a], off_level);        /* off at exit (physical level) */
    CHECK(G.nset >= 3);
}

static void test_estop(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    cfg_gpio(&c, 0);
    CHECK_EQ_INT(run(&c, &r, 40), 1);
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.fault_cycle, 40);
    CHECK(strstr(r.message, "emergency stop asserted") != NULL);
    CHECK_EQ_INT(G.gets, 41);                  /* no cycle after the one that saw it */
    CHECK(G.nset >= 2);
    if (G.nset >= 2) {
        CHECK_EQ_INT(G.set_amp[G.nset - 1], 0); /* amplifier line dropped ... */
        CHECK_EQ_INT(G.set_at_get[G.nset - 1], 41);  /* ... in the same cycle */
    }
    CHECK_EQ_INT(G.phys[index_of(AMP)], 0);
    /* within one period by construction (same cycle, first action); the time is
     * printed, not asserted: it measures the emulated ioctl round trips */
    printf("gpio e-stop: %s; zero force + amplifier off %.1f us after detection\n",
           r.message, r.fault_to_zero_ns / 1e3);
}

static int amp_ever_active(void)
{
    int i;
    for (i = 0; i < G.nset; i++)
        if (G.set_amp[i] == 1)      /* active-high here: physical 1 = enabled */
            return 1;
    return 0;
}

static void test_estop_at_start(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    cfg_gpio(&c, 0);
    CHECK_EQ_INT(run(&c, &r, 0), 2);           /* pressed before the first cycle */
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.fault_cycle, 0);
    CHECK(strstr(r.message, "refused: emergency stop asserted at start") != NULL);
    CHECK_EQ_INT(amp_ever_active(), 0);
    CHECK_EQ_INT(G.phys[index_of(AMP)], 0);
    printf("gpio e-stop at start: exit %d: %s\n", r.exit_code, r.message);
}

static void test_write_error(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    cfg_gpio(&c, 0);
    G.fail_set_on = 1;                         /* the enable write of cycle 2 fails */
    CHECK_EQ_INT(run(&c, &r, -1), 1);
    G.fail_set_on = 0;
    CHECK_EQ_INT(r.fault, MW_EIO);
    CHECK_EQ_INT(r.fault_cycle, 2);
    CHECK(strstr(r.message, "GPIO amplifier enable line: write failed (MW_EIO) at cycle 2; "
                            "force zeroed, amplifier off") != NULL);
    CHECK_EQ_INT(G.gets, 3);                   /* no cycle after it */
    CHECK_EQ_INT(amp_ever_active(), 0);
    CHECK_EQ_INT(G.phys[index_of(AMP)], 0);
    printf("gpio write error (enable): exit %d: %s\n", r.exit_code, r.message);

    cfg_gpio(&c, 0);
    G.fail_set_off = 1;                        /* the line cannot be switched off at the e-stop */
    CHECK_EQ_INT(run(&c, &r, 40), 1);
    G.fail_set_off = 0;
    CHECK_EQ_INT(r.fault, MW_ESTOP);
    CHECK_EQ_INT(r.stop_complete, 0);
    CHECK(strstr(r.message, "force zeroed and amplifier disabled on the device, but the GPIO amplifier "
                            "line did NOT switch off (MW_EIO)") != NULL);
    CHECK(strstr(r.message, "force zeroed, amplifier off") == NULL);
    CHECK_EQ_INT(r.last_F_act, 0.0);
    printf("gpio write error (stop): exit %d: %s\n", r.exit_code, r.message);
}

int main(void)
{
    UMockdevTestbed *tb;
    UMockdevIoctlBase *hc, *hl;
    GError *e = NULL;
    const char *pre = getenv("LD_PRELOAD");
    if (!pre || !strstr(pre, "libumockdev-preload")) {
        fprintf(stderr, "test_rt_gpio: SKIP: not running under umockdev-wrapper\n");
        return 77;
    }
    g_mutex_init(&G.lock);
    tb = umockdev_testbed_new();
    hc = umockdev_ioctl_base_new();
    hl = umockdev_ioctl_base_new();
    g_signal_connect(hc, "handle-ioctl", G_CALLBACK(on_chip), NULL);
    g_signal_connect(hl, "handle-ioctl", G_CALLBACK(on_line), NULL);
    if (!umockdev_testbed_attach_ioctl(tb, "/dev/gpiochip0", hc, &e) ||
        !umockdev_testbed_attach_ioctl(tb, "/dev/gpioline0", hl, &e)) {
        fprintf(stderr, "test_rt_gpio: attach_ioctl: %s\n", e ? e->message : "?");
        return 1;
    }
    umockdev_testbed_add_from_string(tb, "P: /devices/platform/mwidth-gpio/gpiochip0\nN: gpiochip0\n"
        "E: SUBSYSTEM=gpio\nE: DEVNAME=/dev/gpiochip0\nA: dev=254:0\\n\n", &e);
    if (!e)
        umockdev_testbed_add_from_string(tb, "P: /devices/platform/mwidth-gpio/gpioline0\nN: gpioline0\n"
            "E: SUBSYSTEM=misc\nE: DEVNAME=/dev/gpioline0\nA: dev=10:200\\n\n", &e);
    if (e) {
        fprintf(stderr, "test_rt_gpio: add device: %s\n", e->message);
        return 1;
    }
    test_lines(0);
    test_lines(1);
    test_estop();
    test_estop_at_start();
    test_write_error();
    g_object_unref(hc);
    g_object_unref(hl);
    g_object_unref(tb);
    return check_report("test_rt_gpio");
}
