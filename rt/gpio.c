/* SPDX-License-Identifier: BSD-3-Clause */
/* gpio.c: amplifier enable, e-stop and strobe lines through the libgpiod v2
 * API (gpio.h). All libgpiod objects and the edge-event buffer are created in
 * open(); the per-cycle calls (gpiod_line_request_wait_edge_events with a zero
 * timeout, _read_edge_events into the preallocated buffer, _get_value,
 * _set_value) neither block nor allocate. */
#include "gpio.h"
#include "mwidth/errors.h"

#include <errno.h>
#include <gpiod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct gpio_ctx {
    struct gpiod_chip *chip;
    struct gpiod_line_request *req;
    struct gpiod_edge_event_buffer *events;
    int amp, estop, strobe;   /* offsets, -1 = none */
} gpio_ctx;

static void g_close(void *p)
{
    gpio_ctx *c = p;
    if (!c)
        return;
    if (c->req) {
        if (c->amp >= 0)
            gpiod_line_request_set_value(c->req, (unsigned)c->amp, GPIOD_LINE_VALUE_INACTIVE);
        gpiod_line_request_release(c->req);
    }
    if (c->events)
        gpiod_edge_event_buffer_free(c->events);
    if (c->chip)
        gpiod_chip_close(c->chip);
    free(c);
}

static int add_line(struct gpiod_line_config *lc, int offset, int output, int active_low, int edges)
{
    struct gpiod_line_settings *s = gpiod_line_settings_new();
    unsigned int off = (unsigned int)offset;
    int rc = -1;
    if (!s)
        return -1;
    if (gpiod_line_settings_set_direction(s, output ? GPIOD_LINE_DIRECTION_OUTPUT
                                                    : GPIOD_LINE_DIRECTION_INPUT))
        goto out;
    gpiod_line_settings_set_active_low(s, active_low != 0);
    if (output && gpiod_line_settings_set_output_value(s, GPIOD_LINE_VALUE_INACTIVE))
        goto out;
    if (edges && gpiod_line_settings_set_edge_detection(s, GPIOD_LINE_EDGE_BOTH))
        goto out;
    rc = gpiod_line_config_add_line_settings(lc, &off, 1, s);
out:
    gpiod_line_settings_free(s);
    return rc;
}

static int g_open(void **out, const mw_rt_config *cfg, char *msg, size_t msglen)
{
    gpio_ctx *c = calloc(1, sizeof *c);
    struct gpiod_line_config *lc = NULL;
    struct gpiod_request_config *rc = NULL;
    int err;
    *out = NULL;
    if (!c) {
        snprintf(msg, msglen, "gpio: out of memory");
        return MW_ENOMEM;
    }
    c->amp = cfg->amp_line;
    c->estop = cfg->estop_line;
    c->strobe = cfg->strobe_line;
    c->chip = gpiod_chip_open(cfg->gpio_chip);
    if (!c->chip) {
        snprintf(msg, msglen, "gpio: cannot open %s: %s", cfg->gpio_chip, strerror(errno));
        err = errno == EACCES ? MW_EPERM : MW_ENODEV;
        goto fail;
    }
    lc = gpiod_line_config_new();
    rc = gpiod_request_config_new();
    c->events = gpiod_edge_event_buffer_new(16);
    if (!lc || !rc || !c->events) {
        snprintf(msg, msglen, "gpio: out of memory");
        err = MW_ENOMEM;
        goto fail;
    }
    gpiod_request_config_set_consumer(rc, "mwidth-rtd");
    if ((c->amp >= 0 && add_line(lc, c->amp, 1, cfg->amp_active_low, 0)) ||
        (c->estop >= 0 && add_line(lc, c->estop, 0, cfg->estop_active_low, 1)) ||
        (c->strobe >= 0 && add_line(lc, c->strobe, 1, 0, 0))) {
        snprintf(msg, msglen, "gpio: line settings rejected: %s", strerror(errno));
        err = MW_EINVAL;
        goto fail;
    }
    c->req = gpiod_chip_request_lines(c->chip, rc, lc);
    if (!c->req) {
        snprintf(msg, msglen, "gpio: request of lines amp=%d estop=%d strobe=%d on %s failed: %s",
                 c->amp, c->estop, c->strobe, cfg->gpio_chip, strerror(errno));
        err = errno == EBUSY ? MW_EIO : MW_EINVAL;
        goto fail;
    }
    gpiod_line_config_free(lc);
    gpiod_request_config_free(rc);
    *out = c;
    return MW_OK;
fail:
    if (lc)
        gpiod_line_config_free(lc);
    if (rc)
        gpiod_request_config_free(rc);
    g_close(c);
    return err;
}

static int g_set_amp(void *p, int on)
{
    gpio_ctx *c = p;
    if (c->amp < 0)
        return MW_OK;
    return gpiod_line_request_set_value(c->req, (unsigned)c->amp,
               on ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE) ? MW_EIO : MW_OK;
}

static int g_estop(void *p)
{
    gpio_ctx *c = p;
    int asserted = 0, n, i;
    enum gpiod_line_value v;
    if (c->estop < 0)
        return 0;
    while ((n = gpiod_line_request_wait_edge_events(c->req, 0)) > 0) {
        n = gpiod_line_request_read_edge_events(c->req, c->events, 16);
        if (n < 0)
            return MW_EIO;
        for (i = 0; i < n; i++)
            if (gpiod_edge_event_get_event_type(gpiod_edge_event_buffer_get_event(c->events, (unsigned long)i))
                == GPIOD_EDGE_EVENT_RISING_EDGE)
                asserted = 1;   /* logical rising edge = e-stop pressed (active level applied) */
    }
    if (n < 0)
        return MW_EIO;
    v = gpiod_line_request_get_value(c->req, (unsigned)c->estop);
    if (v == GPIOD_LINE_VALUE_ERROR)
        return MW_EIO;
    return asserted || v == GPIOD_LINE_VALUE_ACTIVE;
}

static int g_strobe(void *p, int level)
{
    gpio_ctx *c = p;
    if (c->strobe < 0)
        return MW_OK;
    return gpiod_line_request_set_value(c->req, (unsigned)c->strobe,
               level ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE) ? MW_EIO : MW_OK;
}

const mw_gpio_ops mw_gpio_libgpiod = { g_open, g_close, g_set_amp, g_estop, g_strobe };
