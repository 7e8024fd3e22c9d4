/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_rt_config.c: libFuzzer target for the mwidth-rtd configuration path:
 * the INI reader on libinih and the key table (mw_rt_config_parse), the
 * cross-field and library checks (mw_rt_config_finish), both printers, and
 * the command line (mw_cli_parse, getopt_long, on the input split at NUL
 * bytes into argv). Invariants: no crash, no UB, and an accepted
 * configuration printed as INI (plain, and commented as --print-config)
 * parses back to the same text. */
#include "cli.h"
#include "config.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void print_to(const mw_rt_config *c, char *buf, size_t len, int doc)
{
    FILE *f = fmemopen(buf, len, "w");
    if (!f)
        abort();
    if (doc)
        mw_rt_config_print_doc(c, f);
    else
        mw_rt_config_print(c, f);
    fclose(f);
}

/* an argument that could name a file for -c/--config (or a cluster ending in c) */
static int may_open_file(const char *arg)
{
    if (arg[0] != '-')
        return 0;
    if (arg[1] == '-')
        return arg[2] == 'c';             /* --c, --co, ..., --config (and --cpu) */
    return strchr(arg, 'c') != NULL;      /* -c, -hc, -Mc ... */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char a[16384], b[16384], e[65536];
    mw_rt_config c, d;
    mw_cli cli;
    char msg[512];
    char *argv[33], *copy;
    int argc = 1;
    size_t i, start = 0;

    mw_rt_config_default(&c);
    if (mw_rt_config_parse(&c, (const char *)data, size, msg, sizeof msg) == 0 &&
        mw_rt_config_finish(&c, msg, sizeof msg) == 0) {
        memset(a, 0, sizeof a);
        memset(b, 0, sizeof b);
        memset(e, 0, sizeof e);
        print_to(&c, a, sizeof a, 0);
        mw_rt_config_default(&d);
        if (mw_rt_config_parse(&d, a, strlen(a), msg, sizeof msg) != 0)
            abort();                       /* the printer wrote something the parser rejects */
        print_to(&d, b, sizeof b, 0);
        if (strcmp(a, b) != 0)
            abort();                       /* print -> parse -> print is not a fixed point */
        print_to(&c, e, sizeof e, 1);
        mw_rt_config_default(&d);
        if (mw_rt_config_parse(&d, e, strlen(e), msg, sizeof msg) != 0 ||
            mw_rt_config_finish(&d, msg, sizeof msg) != 0)
            abort();                       /* --print-config wrote something the parser rejects */
        memset(b, 0, sizeof b);
        print_to(&d, b, sizeof b, 0);
        if (strcmp(a, b) != 0)
            abort();
    }
    /* argv from NUL-separated fields (no file access: skip what could be -c / --config) */
    copy = malloc(size + 1);
    if (!copy)
        return 0;
    memcpy(copy, data, size);
    copy[size] = '\0';
    argv[0] = "mwidth-rtd";
    for (i = 0; i <= size && argc < 32; i++) {
        if (i == size || copy[i] == '\0') {
            char *arg = copy + start;
            if (!may_open_file(arg))
                argv[argc++] = arg;
            start = i + 1;
        }
    }
    argv[argc] = NULL;
    mw_cli_parse(argc, argv, &c, &cli, msg, sizeof msg);
    free(copy);
    return 0;
}
