/* cli.h: command-line parsing of mwidth-rtd (dependency-free, also fuzzed).
 * Options (each shortcut is a [section] key; --set reaches every key):
 *   -c, --config FILE      INI file (rt/mwidth-rtd.ini.example documents every key)
 *   --set SECTION.KEY=VAL  override any key (repeatable, applied in order)
 *   --backend sim|usb      daemon.backend        --period-us N   daemon.period_us
 *   --duration S           daemon.duration_s     --priority N    daemon.priority
 *   --cpu N                daemon.cpu            --log FILE      daemon.log
 *   -M, --mass KG          law.M                 --experiment MODE experiment.mode
 *   --require-rt           daemon.require_rt = true
 *   --force-unsafe         preflight.force_unsafe = true
 *   --histogram            print the "# Histogram" rows in the summary
 *   --dry-run              print the effective config and the preflight verdict
 *   --json FILE            also write the summary as JSON (FILE "-" = stdout)
 *   --print-keys           list every key;  -h, --help;  --version
 * Overrides apply after the config file whatever their position. */
#ifndef MW_RT_CLI_H
#define MW_RT_CLI_H

#include <stddef.h>
#include "config.h"

enum { MW_CLI_RUN = 0, MW_CLI_HELP, MW_CLI_VERSION, MW_CLI_KEYS };

typedef struct mw_cli {
    int action;            /* MW_CLI_* */
    int histogram_rows, dry_run;
    const char *json;      /* --json FILE, or NULL */
} mw_cli;

/* Builds cfg from defaults, --config and the overrides. 0, or -1 with a
 * one-line reason in msg. */
int mw_cli_parse(int argc, char **argv, mw_rt_config *cfg, mw_cli *cli, char *msg, size_t msglen);
extern const char mw_cli_usage[];

#endif
