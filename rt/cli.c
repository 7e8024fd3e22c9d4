/* cli.c: mwidth-rtd command line (cli.h). */
#include "cli.h"

#include <stdio.h>
#include <string.h>

const char mw_cli_usage[] =
    "usage: mwidth-rtd [-c FILE] [--set SECTION.KEY=VALUE]... [--backend sim|usb]\n"
    "                  [--period-us N] [--duration S] [-M KG] [--priority N] [--cpu N]\n"
    "                  [--log FILE] [--experiment none|impulse|chirp|sweep] [--histogram]\n"
    "                  [--require-rt] [--force-unsafe] [--dry-run] [--json FILE] [--print-keys]\n"
    "                  [--version]\n"
    "Renders virtual mass M (eq. 4 of the M-Width paper) on a device at period T.\n"
    "Exit: 0 stopped (signal, duration, experiment end), 1 fault (force zeroed, amplifier\n"
    "off), 2 refused before start (configuration, preflight gate, --require-rt, device).\n";

typedef struct shortcut {
    const char *opt, *section, *key;
} shortcut;

static const shortcut shortcuts[] = {
    {"--backend", "daemon", "backend"},
    {"--period-us", "daemon", "period_us"},
    {"--duration", "daemon", "duration_s"},
    {"--priority", "daemon", "priority"},
    {"--cpu", "daemon", "cpu"},
    {"--log", "daemon", "log"},
    {"-M", "law", "M"},
    {"--mass", "law", "M"},
    {"--experiment", "experiment", "mode"},
};
#define NSHORT (sizeof shortcuts / sizeof shortcuts[0])

/* "--opt=value" or "--opt value"; returns the value or NULL */
static const char *opt_value(int argc, char **argv, int *i, const char *opt)
{
    size_t n = strlen(opt);
    if (strncmp(argv[*i], opt, n) != 0)
        return NULL;
    if (argv[*i][n] == '=')
        return argv[*i] + n + 1;
    if (argv[*i][n] != '\0')
        return NULL;
    if (*i + 1 >= argc)
        return NULL;
    return argv[++*i];
}

static int is_opt(const char *arg, const char *opt)
{
    size_t n = strlen(opt);
    return strncmp(arg, opt, n) == 0 && (arg[n] == '\0' || arg[n] == '=');
}

int mw_cli_parse(int argc, char **argv, mw_rt_config *cfg, mw_cli *cli, char *msg, size_t msglen)
{
    int i, pass;
    size_t s;
    memset(cli, 0, sizeof *cli);
    mw_rt_config_default(cfg);
    /* pass 0: --config and flags; pass 1: overrides in order */
    for (pass = 0; pass < 2; pass++) {
        for (i = 1; i < argc; i++) {
            const char *a = argv[i], *v;
            int matched = 0;
            if (is_opt(a, "-c") || is_opt(a, "--config")) {
                v = opt_value(argc, argv, &i, a[1] == 'c' ? "-c" : "--config");
                if (!v) {
                    snprintf(msg, msglen, "%s needs a FILE", a);
                    return -1;
                }
                if (pass == 0 && mw_rt_config_load(cfg, v, msg, msglen))
                    return -1;
                continue;
            }
            if (is_opt(a, "--json")) {
                v = opt_value(argc, argv, &i, "--json");
                if (!v) {
                    snprintf(msg, msglen, "--json needs a FILE (- for stdout)");
                    return -1;
                }
                cli->json = v;
                continue;
            }
            if (is_opt(a, "--set")) {
                v = opt_value(argc, argv, &i, "--set");
                if (!v) {
                    snprintf(msg, msglen, "--set needs SECTION.KEY=VALUE");
                    return -1;
                }
                if (pass == 1 && mw_rt_config_set_arg(cfg, v, msg, msglen))
                    return -1;
                continue;
            }
            for (s = 0; s < NSHORT; s++) {
                if (is_opt(a, shortcuts[s].opt)) {
                    v = opt_value(argc, argv, &i, shortcuts[s].opt);
                    if (!v) {
                        snprintf(msg, msglen, "%s needs a value (%s.%s)", shortcuts[s].opt,
                                 shortcuts[s].section, shortcuts[s].key);
                        return -1;
                    }
                    if (pass == 1 && mw_rt_config_set(cfg, shortcuts[s].section, shortcuts[s].key, v, msg, msglen))
                        return -1;
                    matched = 1;
                    break;
                }
            }
            if (matched)
                continue;
            if (!strcmp(a, "--require-rt")) {
                if (pass == 1) cfg->require_rt = 1;
            } else if (!strcmp(a, "--force-unsafe")) {
                if (pass == 1) cfg->force_unsafe = 1;
            } else if (!strcmp(a, "--histogram")) {
                cli->histogram_rows = 1;
            } else if (!strcmp(a, "--dry-run")) {
                cli->dry_run = 1;
            } else if (!strcmp(a, "--print-keys")) {
                cli->action = MW_CLI_KEYS;
            } else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
                cli->action = MW_CLI_HELP;
            } else if (!strcmp(a, "--version")) {
                cli->action = MW_CLI_VERSION;
            } else {
                snprintf(msg, msglen, "unknown option \"%s\" (--help lists them)", a);
                return -1;
            }
        }
    }
    return mw_rt_config_finish(cfg, msg, msglen);
}
