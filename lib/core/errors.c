/* SPDX-License-Identifier: BSD-3-Clause */
/* errors.c: one message and one name per mw_error code (as libusb's strerror.c)
 * and the range checks behind every *_check(). Part of the freestanding core
 * (lib/core.mk): no stdio here; the formatter is in error_format.c. */
#include "mwidth/errors.h"
#include "internal.h"

static const char *const messages[MW_ERROR_COUNT] = {
    "success",
    "invalid parameter",
    "value out of range",
    "input/output error",
    "operation timed out",
    "no such device (unplugged?)",
    "insufficient privileges",
    "real-time deadline overrun",
    "workspace too small or out of memory",
    "iteration did not converge",
    "simulation diverged",
    "malformed frame or message",
    "fault latched: output held at zero force",
    "stale data: sequence number did not advance",
    "emergency stop asserted",
    "encoder jump larger than v_max*T",
    "call not valid in the current state",
    "loop unstable: sustained saturation or oscillation",
};

static const char *const names[MW_ERROR_COUNT] = {
    "MW_OK", "MW_EINVAL", "MW_ERANGE", "MW_EIO", "MW_ETIMEDOUT", "MW_ENODEV",
    "MW_EPERM", "MW_EOVERRUN", "MW_ENOMEM", "MW_ENOCONV", "MW_EDIVERGED",
    "MW_EPROTO", "MW_EFAULT", "MW_ESTALE", "MW_ESTOP", "MW_EJUMP", "MW_ESTATE",
    "MW_EUNSTABLE",
};

MW_API const char *mw_strerror(int code)
{
    if (code > 0 || code <= -MW_ERROR_COUNT)
        return "unknown error";
    return messages[-code];
}

MW_API const char *mw_error_name(int code)
{
    if (code > 0 || code <= -MW_ERROR_COUNT)
        return "MW_UNKNOWN";
    return names[-code];
}

/* Shared range check for every *_check(): MW_OK or MW_EINVAL with *err filled. */
int mw__check_range(mw_param_error *err, const char *field, const char *unit,
                    double v, double lo, double hi, int lo_open, int hi_open)
{
    int ok = MW_FINITE(v)
          && (lo_open ? v > lo : v >= lo)
          && (hi_open ? v < hi : v <= hi);
    if (ok)
        return MW_OK;
    if (err) {
        err->field = field; err->unit = unit; err->lo = lo; err->hi = hi;
        err->lo_open = lo_open; err->hi_open = hi_open; err->got = v; err->why = NULL;
    }
    return MW_EINVAL;
}

int mw__param_fail(mw_param_error *err, const char *field, const char *why, double got)
{
    if (err) {
        err->field = field; err->unit = ""; err->lo = -HUGE_VAL; err->hi = HUGE_VAL;
        err->lo_open = err->hi_open = 0; err->got = got; err->why = why;
    }
    return MW_EINVAL;
}
