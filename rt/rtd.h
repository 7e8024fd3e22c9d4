/* rtd.h: the mwidth-rtd daemon core: preflight gate, RT set-up, the 1 kHz loop
 * (read encoder -> mw_law_step -> write actuator -> push log record) with its
 * safety checks, and the orderly or faulting shutdown. main.c parses the
 * command line; tests call mw_rtd_run() in-process with their own backend or
 * GPIO table.
 *
 * Exit codes: 0 stopped by signal, duration or end of experiment;
 * 1 fault during the run (force zeroed, amplifier off, or the message says
 * which of the two failed); 2 refused before start (configuration, preflight
 * gate, --require-rt, device open, e-stop asserted before the amplifier was
 * ever enabled). */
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
    FILE *out;                          /* summary (stdout) */
    FILE *err;                          /* warnings and the fault line (stderr) */
} mw_rtd_hooks;

typedef struct mw_rtd_result {
    int      exit_code;
    int      fault;                     /* MW_* code of the fault, 0 if none */
    uint64_t fault_cycle;
    int64_t  fault_to_zero_ns;          /* fault detected -> zero force written */
    char     message[512];              /* the one-line exit message */
    uint64_t cycles, overruns, log_written, log_dropped;
    uint64_t frames_lost;               /* frames missing from sequence gaps */
    int      stop_complete;             /* the last safe stop zeroed the force and the amplifier line */
    size_t   log_max_used;
    int      amp_on_at_exit;
    double   last_F_act;
    int      p50_us, p99_us, p999_us;
    int64_t  max_ns;
    int      sweep_unstable;
    double   sweep_M;
} mw_rtd_result;

int mw_rtd_run(const mw_rt_config *cfg, const mw_rtd_hooks *hooks, mw_rtd_result *res);

#endif
