/* SPDX-License-Identifier: BSD-3-Clause */
/* rtd.h: the mwidth-rtd daemon core: preflight gate, RT set-up, the 1 kHz loop
 * (read encoder -> mw_law_step -> write actuator -> push log record) with its
 * safety checks, and the orderly or faulting shutdown. main.c parses the
 * command line; tests call mw_rtd_run() in-process with their own backend or
 * GPIO table.
 *
 * Structure: prepare (every check, the dry run stops after it), setup (one
 * goto-cleanup ladder that acquires, in order: log and JSON files, memory
 * lock, buffers, device, GPIO lines, writer thread, SCHED_FIFO), the cycle
 * (read -> check -> law -> write -> log), teardown (the same ladder
 * backwards), report (report.c).
 *
 * Exit codes: 0 stopped by signal, duration or end of experiment;
 * 1 fault during the run (force zeroed, amplifier off), an unstable M found
 * by the sweep included, or a --json summary that could not be written;
 * 2 refused before start (configuration, preflight gate, --require-rt, a log
 * or JSON file that is not a regular file, is a symbolic link, exists without
 * overwrite, is the other output, or is locked by another instance, device
 * open, e-stop asserted before the amplifier was ever enabled). A fault message says what the stop achieved ("force zeroed,
 * amplifier off", or which of the two failed). */
#ifndef MW_RT_RTD_H
#define MW_RT_RTD_H

#include <signal.h>
#include <stdint.h>
#include "backend.h"
#include "config.h"
#include "gpio.h"

typedef struct mw_rtd_hooks {
    const struct mw_backend *backend;   /* NULL: the one cfg->backend names */
    const mw_gpio_ops *gpio;            /* NULL: libgpiod when gpio.chip is set */
    volatile sig_atomic_t *stop;        /* set asynchronously to stop (signals) */
    int histogram_rows;                 /* print "# Histogram" rows in the summary */
    int dry_run;                        /* print config + verdict, do not run */
    const char *json;                   /* write the summary as JSON here ("-" = stdout), or NULL */
    int overwrite;                      /* --overwrite: replace an existing log or JSON file (by rename) */
    FILE *out;                          /* summary (stdout) */
    FILE *err;                          /* warnings and the fault line (stderr) */
} mw_rtd_hooks;

/* why the loop ended */
typedef enum mw_rtd_stop {
    MW_STOP_NONE = 0,      /* refused before the loop, or a dry run */
    MW_STOP_SIGNAL,        /* SIGINT, SIGTERM, SIGHUP or SIGQUIT */
    MW_STOP_DURATION,      /* daemon.duration_s elapsed */
    MW_STOP_EXPERIMENT,    /* the experiment ended (chirp over, sweep done) */
    MW_STOP_FAULT          /* a safety check failed: exit 1 */
} mw_rtd_stop;

/* what safe_stop achieved (bits) */
#define MW_SAFE_FORCE_ZERO 0x1u  /* the backend accepted zero force with the amplifier off */
#define MW_SAFE_AMP_LINE   0x2u  /* the GPIO amplifier line is off (or there is none) */

typedef struct mw_rtd_result {
    int      exit_code;
    mw_rtd_stop stop;
    int      fault;                     /* MW_* code of the fault, 0 if none */
    uint64_t fault_cycle;
    int64_t  fault_to_zero_ns;          /* fault detected -> zero force written */
    unsigned safe;                      /* MW_SAFE_* of the last safe stop */
    char     message[512];              /* the one-line exit message */
    uint64_t cycles, overruns, log_written, log_dropped, log_lost;
    int      log_errno;                 /* errno of the failed log write, 0 if none */
    size_t   log_max_used;
    int      amp_on_at_exit;
    double   last_F_act;
    int      p50_us, p99_us, p999_us;
    int64_t  max_ns;
    int      unstable_why;              /* mw_unstable_why of an MW_EUNSTABLE fault */
    uint64_t frames_lost;               /* frames missing from sequence gaps */
    uint64_t frames_repeated;           /* repeated frames (held at the last force) */
    int      stop_complete;             /* the last safe stop zeroed the force and the amplifier line */
    int      sweep_unstable;
    double   sweep_M;                   /* unstable M, or the last stable one [kg] */
    /* on-device-law mode (serial.mode = law); all 0 in I/O mode */
    int      law_mode;
    uint32_t device_T_us;               /* the device's law period, its IDENT's [us] */
    unsigned set_id;                    /* the PARAM set the device acknowledged (0: none) */
    uint32_t set_crc;                   /* its CRC-32, as the device echoed it */
    uint64_t telem_records;             /* TELEMETRY records supervised (logged) */
    uint64_t telem_lost;                /* records missing from seq gaps (the link or the host queue) */
    uint64_t telem_queue_dropped;       /* of those, dropped by a full host queue */
} mw_rtd_result;

int mw_rtd_run(const mw_rt_config *cfg, const mw_rtd_hooks *hooks, mw_rtd_result *res);

#endif
