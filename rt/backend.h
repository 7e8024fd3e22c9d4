/* SPDX-License-Identifier: BSD-3-Clause */
/* backend.h: the device interface of mwidth-rtd, one struct of function
 * pointers per backend: rt/backend_sim.c (the library's plant simulator,
 * default), rt/backend_usb.c (libusb-1.0, protocol in rt/frame.h) and
 * rt/backend_serial.c (a tty, the byte-stream link of rt/link.h). The
 * registry of rt/backend.c lists them; `daemon.backend` / `--backend` take its
 * names and the help text comes from its descriptions. A device handle is
 * opaque and owned by its backend. The loop sees only the neutral mw_sample of
 * rt/sample.h, never a transport's frame. */
#ifndef MW_RT_BACKEND_H
#define MW_RT_BACKEND_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "config.h"
#include "link.h"
#include "mwidth/law.h"
#include "sample.h"

typedef struct mw_dev mw_dev;

struct mw_backend {
    const char *name;                     /* "sim", "usb", "serial": the daemon.backend value */
    const char *description;              /* one line for --help and --print-keys */
    unsigned    caps;                     /* MW_CAP_*: the sample fields the device provides */
    /* Opens the device: MW_OK, or a negative MW_* code with a one-line reason
     * in msg. May allocate (before the loop). */
    int  (*open)(mw_dev **d, const mw_rt_config *cfg, char *msg, size_t msglen);
    /* Releases everything; safe on NULL. */
    void (*close)(mw_dev *d);
    /* One encoder sample. Waits at most usb.timeout_ms (or the backend's own
     * bound). MW_OK, MW_ETIMEDOUT, MW_ENODEV, MW_EIO or MW_EPROTO (malformed
     * frame). No allocation. */
    int  (*read_counts)(mw_dev *d, mw_sample *s);
    /* Actuator force F_act [N] (F_act = -F of eq. 4, plus any exogenous
     * force) and the amplifier enable. amp_on = 0 must zero the output stage.
     * MW_OK or a negative MW_* code. No allocation. */
    int  (*write_force)(mw_dev *d, double F_act_N, int amp_on);
    /* Text of the last backend error (libusb's name), never NULL; "no error"
     * when there is none. */
    const char *(*last_error)(mw_dev *d);
};

extern const struct mw_backend mw_backend_sim;
extern const struct mw_backend mw_backend_usb;
extern const struct mw_backend mw_backend_serial;

/* The serial backend's link counters so far: the decoder's (rt/link.h), the
 * valid messages I/O mode does not expect, and the older IN frames passed
 * over for a newer one in the same read (they also show as lost frames).
 * d must come from mw_backend_serial.open; any output may be NULL. */
void mw_serial_stats(const mw_dev *d, mw_link_counters *c, uint64_t *unexpected, uint64_t *skipped);
/* The IDENT the device sent at open (d from mw_backend_serial.open). */
const mw_link_ident *mw_serial_ident(const mw_dev *d);

/* On-device-law mode (serial.mode = law), the serial backend only; d from
 * mw_backend_serial.open. With serial.mode = law the open refuses a device
 * without the law capability, or whose IDENT's law period differs from a
 * nonzero serial.law_period_us (0: any; the daemon opens once so, to read the
 * device's T for the gate, then again with that T). mw_serial_law_start
 * sends the PARAM set of lc (the law the preflight gate accepted at the
 * device's law period, cfg's serial.law_period_us: call it only after the
 * gate) with serial.x_min/x_max, waits at most
 * serial.ident_timeout_ms for the device's ACK, then sends MODE law with
 * serial.decim and waits for its ACK: MW_OK, or a negative MW_* code with a
 * one-line reason in msg (a NACK names the device's reason and the field it
 * refused). Before the loop; it may block. From then on read_counts gives one
 * TELEMETRY record per call, the oldest not yet given (a repeat when none
 * came within serial.wait_us), and write_force sends the OUT frame that
 * answers it: the amplifier permission and, as F_act_N, only the exogenous
 * force the device adds to its law's output. */
int mw_serial_law_start(mw_dev *d, const mw_law_config *lc, const mw_rt_config *cfg, char *msg, size_t msglen);
/* The TELEMETRY record read_counts gave last (law mode; zero before one). */
const mw_link_telem *mw_serial_telem(const mw_dev *d);
/* The seq of the OUT frame write_force sent last (1..65535; 0 before one). */
uint16_t mw_serial_out_seq(const mw_dev *d);
/* Records received and not yet given by read_counts (law mode): the loop
 * takes them all in the same period. No allocation, no wait. */
size_t mw_serial_pending(const mw_dev *d);
/* The PARAM set the device acknowledged (law mode; set_id 0 before), for the
 * summary: its set_id, set_crc and T_us. */
const mw_link_param *mw_serial_param(const mw_dev *d);
/* Records dropped by a full host queue (law mode; also counted lost by the
 * frame checks as a seq gap). */
uint64_t mw_serial_dropped(const mw_dev *d);

/* The registry (rt/backend.c), in table order; index i is the daemon.backend
 * enum value (MW_BACKEND_* of config.h). mw_backend_at returns NULL for i
 * outside [0, mw_backend_count()). */
size_t mw_backend_count(void);
const struct mw_backend *mw_backend_at(size_t i);
/* The backend of that name, or NULL (an unknown name is an error, never a
 * silent fall-back to the simulator). */
const struct mw_backend *mw_backend_find(const char *name);
/* The backend for cfg->backend (a registry index), or NULL when out of range. */
const struct mw_backend *mw_backend_for(int kind);
/* "sim|usb|serial": the names joined by '|' (the enum choices of daemon.backend);
 * as many whole names as fit in len. Returns buf. */
const char *mw_backend_choices(char *buf, size_t len);
/* One "  NAME  DESCRIPTION" line per backend (--help). */
void mw_backend_print_help(FILE *out);

#endif
