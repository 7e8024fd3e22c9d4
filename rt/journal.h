/* SPDX-License-Identifier: BSD-3-Clause */
/* journal.h: mwidth-rtd under systemd. Lines to stderr carry sd-daemon(3)
 * syslog priority prefixes ("<3>" error, "<4>" warning, "<6>" info) when
 * JOURNAL_STREAM is set (systemd connected stderr to the journal), so a
 * fault shows as an error in `journalctl -p err`. mw_notify() sends
 * sd_notify(3) states (READY=1 after the preflight gate and the device open,
 * STOPPING=1 at shutdown) when NOTIFY_SOCKET is set; it is a no-op in a build
 * without libsystemd. Never called from the 1 kHz loop. */
#ifndef MW_RT_JOURNAL_H
#define MW_RT_JOURNAL_H

#include <stdio.h>

enum mw_priority { MW_PRI_ERR = 3, MW_PRI_WARNING = 4, MW_PRI_INFO = 6 };

/* fprintf(f, fmt, ...) with the "<prio>" prefix when f is stderr and
 * JOURNAL_STREAM is set. fmt should end in a newline. */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
void mw_say(FILE *f, enum mw_priority prio, const char *fmt, ...);
/* sd_notify(0, state); returns 1 sent, 0 no manager listening (or no
 * libsystemd), negative errno on failure. */
int  mw_notify(const char *state);

#endif
