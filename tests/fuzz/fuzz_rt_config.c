/* fuzz_rt_config.c: libFuzzer target for the mwidth-rtd configuration path:
 * the INI parser and key table (mw_rt_config_parse), the cross-field checks
 * (mw_rt_config_finish), the printer, and the command line (mw_cli_parse on
 * the input split at NUL bytes into argv). Invariants: no crash, no UB, and
 * an accepted configuration printed as INI parses back to the same text. */
#include "cli.h"
#include "config.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void print_to(const mw_rt_config *c, char *buf, size_t len)
{
    FILE *f = fmemopen(buf, len, "w");
    if (!f)
        abort();
    mw_rt_config_print(c, f);
    fclose(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char a[16384], b[16384];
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
        print_to(&c, a, sizeof a);
        mw_rt_config_default(&d);
        if (mw_rt_config_parse(&d, a, strlen(a), msg, sizeof msg) != 0)
            abort();                       /* the printer wrote something the parser rejects */
        print_to(&d, b, sizeof b);
        if (strcmp(a, b) != 0)
            abort();                       /* print -> parse -> print is not a fixed point */
    }
    /* argv from NUL-separated fields (no file access: skip -c / --config) */
    copy = malloc(size + 1);
    if (!copy)
        return 0;
    memcpy(copy, data, size);
    copy[size] = '\0';
    argv[0] = "mwidth-rtd";
    for (i = 0; i <= size && argc < 32; i++) {
        if (i == size || copy[i] == '\0') {
            char *arg = copy + start;
            if (strncmp(arg, "-c", 2) != 0 && strncmp(arg, "--config", 8) != 0)
                argv[argc++] = arg;
            start = i + 1;
        }
    }
    argv[argc] = NULL;
    mw_cli_parse(argc, argv, &c, &cli, msg, sizeof msg);
    free(copy);
    return 0;
}
