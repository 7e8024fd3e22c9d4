/* SPDX-License-Identifier: BSD-3-Clause */
/* journal.c: journal priorities and sd_notify (journal.h). */
#include "journal.h"

#include <stdarg.h>
#include <stdlib.h>
#include <unistd.h>
#ifdef MW_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

void mw_say(FILE *f, enum mw_priority prio, const char *fmt, ...)
{
    va_list ap;
    if (fileno(f) == STDERR_FILENO && getenv("JOURNAL_STREAM"))
        fprintf(f, "<%d>", (int)prio);
    va_start(ap, fmt);
    vfprintf(f, fmt, ap);
    va_end(ap);
}

int mw_notify(const char *state)
{
#ifdef MW_HAVE_SYSTEMD
    return sd_notify(0, state);
#else
    (void)state;
    return 0;
#endif
}
