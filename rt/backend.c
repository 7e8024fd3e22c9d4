/* SPDX-License-Identifier: BSD-3-Clause */
/* backend.c: the backend registry of mwidth-rtd (backend.h). One row per
 * backend; its position is the daemon.backend enum value, its name the text
 * the configuration and --backend accept, its description the help line. A new
 * backend (EtherCAT, serial) is one more row here and one more source file. */
#include "backend.h"

#include <stdio.h>
#include <string.h>

static const struct mw_backend *const registry[] = {
    &mw_backend_sim,    /* MW_BACKEND_SIM */
    &mw_backend_usb,    /* MW_BACKEND_USB */
    &mw_backend_serial, /* MW_BACKEND_SERIAL */
};
#define NBACKENDS (sizeof registry / sizeof registry[0])

size_t mw_backend_count(void)
{
    return NBACKENDS;
}

const struct mw_backend *mw_backend_at(size_t i)
{
    return i < NBACKENDS ? registry[i] : NULL;
}

const struct mw_backend *mw_backend_find(const char *name)
{
    size_t i;
    if (!name)
        return NULL;
    for (i = 0; i < NBACKENDS; i++)
        if (strcmp(registry[i]->name, name) == 0)
            return registry[i];
    return NULL;
}

const struct mw_backend *mw_backend_for(int kind)
{
    return kind < 0 ? NULL : mw_backend_at((size_t)kind);
}

const char *mw_backend_choices(char *buf, size_t len)
{
    size_t i, used = 0;
    if (!buf || len == 0)
        return buf;
    buf[0] = '\0';
    for (i = 0; i < NBACKENDS; i++) {
        int n = snprintf(buf + used, len - used, "%s%s", i ? "|" : "", registry[i]->name);
        if (n < 0 || (size_t)n >= len - used) {
            buf[used] = '\0';     /* whole names only */
            break;
        }
        used += (size_t)n;
    }
    return buf;
}

void mw_backend_print_help(FILE *out)
{
    size_t i;
    for (i = 0; i < NBACKENDS; i++)
        fprintf(out, "  %-6s %s\n", registry[i]->name, registry[i]->description);
}
