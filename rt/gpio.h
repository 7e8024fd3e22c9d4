/* SPDX-License-Identifier: BSD-3-Clause */
/* gpio.h: the safety lines of mwidth-rtd on a GPIO character device, through
 * libgpiod v2: amplifier enable (output, configurable active level, requested
 * inactive so the amplifier starts off), emergency stop (input with edge
 * events on both edges; a press between two cycles is latched even if it is
 * released again), and an optional loop strobe output for scope timing.
 *
 * The daemon calls the lines through mw_gpio_ops, a thin seam: mw_gpio_libgpiod
 * is the real implementation (tests/rt/test_rt_gpio.c runs it against a
 * umockdev-emulated chip); tests/rt/test_rt_loop.c substitutes its own table to
 * drive the e-stop and observe the amplifier enable cycle by cycle. */
#ifndef MW_RT_GPIO_H
#define MW_RT_GPIO_H

#include <stddef.h>
#include "config.h"

typedef struct mw_gpio_ops {
    /* Requests the configured lines; *ctx owns them. MW_OK or MW_* with msg. */
    int  (*open)(void **ctx, const mw_rt_config *cfg, char *msg, size_t msglen);
    void (*close)(void *ctx);
    /* Logical level: 1 = amplifier enabled. MW_OK or MW_EIO. No allocation. */
    int  (*set_amp)(void *ctx, int on);
    /* 1 asserted (now, or an edge to asserted since the last call), 0 clear,
     * negative MW_* on error. Never blocks. No allocation. */
    int  (*estop)(void *ctx);
    /* Drives the strobe line (no-op when none is configured). */
    int  (*strobe)(void *ctx, int level);
} mw_gpio_ops;

extern const mw_gpio_ops mw_gpio_libgpiod;

#endif
