/* SPDX-License-Identifier: BSD-3-Clause */
/* errors.h: libmwidth error codes. Every function that can fail returns 0
 * (MW_OK) or one of these negative codes; positive values are free for counts.
 * mw_strerror() and mw_error_name() never return NULL. */
#ifndef MWIDTH_ERRORS_H
#define MWIDTH_ERRORS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum mw_error {
    MW_OK        =   0,  /* success */
    MW_EINVAL    =  -1,  /* invalid parameter (see the *_check() functions for which) */
    MW_ERANGE    =  -2,  /* result or argument outside the representable range */
    MW_EIO       =  -3,  /* input/output error (device, file) */
    MW_ETIMEDOUT =  -4,  /* operation timed out */
    MW_ENODEV    =  -5,  /* no such device, or it was unplugged */
    MW_EPERM     =  -6,  /* insufficient privileges */
    MW_EOVERRUN  =  -7,  /* real-time deadline overrun */
    MW_ENOMEM    =  -8,  /* workspace too small or allocation failed (never on the 1 kHz path) */
    MW_ENOCONV   =  -9,  /* an iterative computation did not converge */
    MW_EDIVERGED = -10,  /* a simulation diverged: |x| or |F| exceeded its bound */
    MW_EPROTO    = -11,  /* malformed frame or message */
    MW_EFAULT    = -12,  /* a fault is latched: output held at zero force */
    MW_ESTALE    = -13,  /* stale data: a sequence number did not advance */
    MW_ESTOP     = -14,  /* emergency stop asserted */
    MW_EJUMP     = -15,  /* encoder jump larger than v_max * T */
    MW_ESTATE    = -16,  /* call not valid in the object's current state */
    MW_EUNSTABLE = -17   /* the loop went unstable: sustained saturation, growth or oscillation */
};

/* number of defined codes: they are 0, -1, ..., -(MW_ERROR_COUNT - 1) */
#define MW_ERROR_COUNT 18

/* Which parameter was rejected and its valid range, filled by the *_check()
 * functions so that the range lives once, here in C, and callers (Python, the
 * daemon) can say "f0 must be in (0, 500) Hz, got 700". Strings are static. */
typedef struct mw_param_error {
    const char *field;   /* parameter name as in the config struct, e.g. "f0" */
    const char *unit;    /* SI unit, e.g. "Hz", "kg", "" for counts */
    double lo, hi;       /* valid range; +-HUGE_VAL where unbounded */
    int lo_open, hi_open;/* 1: the bound itself is excluded */
    double got;          /* the rejected value */
    const char *why;     /* extra condition, e.g. "give f0 or w0, not both"; or NULL */
} mw_param_error;

/** Formats a rejected parameter as one line, "f0 must be in (0, 500) Hz, got 700".
 * @param e    the error a *_check() function filled (caller memory, read
 *             only; NULL gives "invalid parameter")
 * @param buf  where the line goes (caller memory of len chars; always
 *             NUL-terminated when len > 0; may be NULL when len = 0)
 * @param len  size of buf [chars], the NUL included
 * @return the length the line wanted [chars, without the NUL], as snprintf
 *         (>= len: it was truncated) */
int mw_param_error_format(const mw_param_error *e, char *buf, size_t len);

/** Human-readable message for a code.
 * @param code  MW_OK or an MW_E* code (any int accepted)
 * @return a static string, never NULL; "unknown error" for anything else */
const char *mw_strerror(int code);
/** Symbolic name of a code ("MW_EINVAL").
 * @param code  MW_OK or an MW_E* code (any int accepted)
 * @return a static string, never NULL; "MW_UNKNOWN" for anything else */
const char *mw_error_name(int code);

#ifdef __cplusplus
}
#endif
#endif
