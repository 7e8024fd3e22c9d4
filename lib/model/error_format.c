/* SPDX-License-Identifier: BSD-3-Clause */
/* error_format.c: mw_param_error as one line of text. Kept apart from errors.c
 * because it needs stdio, which the freestanding core (lib/core.mk) does not. */
#include "mwidth/errors.h"
#include "internal.h"

#include <stdio.h>

MW_API int mw_param_error_format(const mw_param_error *e, char *buf, size_t len)
{
    if (e == NULL || e->field == NULL)
        return snprintf(buf, len, "invalid parameter");
    if (e->why != NULL)
        return snprintf(buf, len, "%s: %s, got %.17g", e->field, e->why, e->got);
    if (e->lo == -HUGE_VAL && e->hi == HUGE_VAL)
        return snprintf(buf, len, "%s must be finite, got %.17g", e->field, e->got);
    return snprintf(buf, len, "%s must be in %c%.6g, %.6g%c%s%s, got %.17g",
                    e->field, e->lo_open ? '(' : '[', e->lo, e->hi,
                    e->hi_open ? ')' : ']', e->unit[0] ? " " : "", e->unit, e->got);
}
