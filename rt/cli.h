/* SPDX-License-Identifier: BSD-3-Clause */
/* cli.h: command-line parsing of mwidth-rtd with getopt_long. The options
 * live once in the table of cli.c, which also generates `--help` (each
 * option's text; a shortcut for a [section] key takes its text, range and
 * default from the key table of config.c). Overrides (--set and the
 * shortcuts) apply in order after every --config file, whatever their
 * position. Depends on libc, libinih and libmwidth only (also fuzzed). */
#ifndef MW_RT_CLI_H
#define MW_RT_CLI_H

#include <stddef.h>
#include <stdio.h>
#include "config.h"

enum { MW_CLI_RUN = 0, MW_CLI_HELP, MW_CLI_VERSION, MW_CLI_KEYS, MW_CLI_CONFIG };

typedef struct mw_cli {
    int action;            /* MW_CLI_* */
    int histogram_rows, dry_run;
    int overwrite;         /* --overwrite: --log and --json may replace an existing file */
    const char *json;      /* --json FILE, or NULL */
} mw_cli;

/* Builds cfg from the defaults, the --config files and the overrides, then
 * mw_rt_config_finish(). --help, --version and --print-keys return at once
 * (cfg holds the defaults). 0, or -1 with a one-line reason in msg. */
int mw_cli_parse(int argc, char **argv, mw_rt_config *cfg, mw_cli *cli, char *msg, size_t msglen);
/* --help: usage and every option of the table. */
void mw_cli_help(FILE *out);
/* The i-th long option name without "--" (i = 0, 1, ...), NULL past the last. */
const char *mw_cli_option_name(int i);
/* Runs an action other than MW_CLI_RUN (help, version, keys, config) on out;
 * returns the exit code (0). */
int mw_cli_action(const mw_cli *cli, const mw_rt_config *cfg, FILE *out);

#endif
