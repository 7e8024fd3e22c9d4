/* SPDX-License-Identifier: BSD-3-Clause */
/* cli.c: mwidth-rtd command line (cli.h): one option table, parsed by
 * getopt_long and printed by --help. */
#include "cli.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    O_KEY,      /* sets section.key to the argument */
    O_TRUE,     /* sets the boolean section.key to true */
    O_CONFIG, O_SET, O_JSON, O_HIST, O_DRY, O_OVERWRITE,
    O_ACTION    /* help, version, keys, config */
};

typedef struct cli_opt {
    const char *name;      /* long name */
    int short_name;        /* or 0 */
    const char *arg;       /* the argument's name, NULL: none */
    int kind;              /* O_* */
    const char *section, *key;   /* O_KEY, O_TRUE */
    int action;            /* O_ACTION: MW_CLI_* */
    const char *doc;       /* O_KEY, O_TRUE: the key's text is appended */
} cli_opt;

static const cli_opt opts[] = {
    {"config", 'c', "FILE", O_CONFIG, NULL, NULL, 0,
     "read the INI file FILE (a regular file of at most 1 MiB; rt/mwidth-rtd.ini.example "
     "documents every key); repeatable, later files override earlier ones"},
    {"set", 0, "SECTION.KEY=VALUE", O_SET, NULL, NULL, 0,
     "set any key of the configuration (--print-keys lists them); repeatable, applied in order"},
    {"backend", 0, "NAME", O_KEY, "daemon", "backend", 0, ""},
    {"period-us", 0, "N", O_KEY, "daemon", "period_us", 0, ""},
    {"duration", 0, "S", O_KEY, "daemon", "duration_s", 0, ""},
    {"priority", 0, "N", O_KEY, "daemon", "priority", 0, ""},
    {"cpu", 0, "N", O_KEY, "daemon", "cpu", 0, ""},
    {"log", 0, "FILE", O_KEY, "daemon", "log", 0, ""},
    {"mass", 'M', "KG", O_KEY, "law", "M", 0, ""},
    {"experiment", 0, "MODE", O_KEY, "experiment", "mode", 0, ""},
    {"require-rt", 0, NULL, O_TRUE, "daemon", "require_rt", 0, ""},
    {"force-unsafe", 0, NULL, O_TRUE, "preflight", "force_unsafe", 0, ""},
    {"histogram", 0, NULL, O_HIST, NULL, NULL, 0,
     "print the \"# Histogram\" rows (1 us bins) in the summary"},
    {"dry-run", 0, NULL, O_DRY, NULL, NULL, 0,
     "run every configuration and preflight check, print the effective configuration and the "
     "verdict, and stop before any device is opened (with --json FILE, the verdict and the preflight's "
     "ranges as JSON)"},
    {"json", 0, "FILE", O_JSON, NULL, NULL, 0, "also write the summary as JSON to FILE (- = stdout)"},
    {"overwrite", 0, NULL, O_OVERWRITE, NULL, NULL, 0,
     "let --log and --json replace an existing regular file: the new one is written beside it and "
     "renamed over it (the log as the run starts, the JSON once complete); without it an existing "
     "file is refused. A symbolic link is refused either way"},
    {"print-config", 0, NULL, O_ACTION, NULL, NULL, MW_CLI_CONFIG,
     "print the effective configuration as a commented INI file and exit"},
    {"print-keys", 0, NULL, O_ACTION, NULL, NULL, MW_CLI_KEYS,
     "list every key with its type, range, documentation and default, and exit"},
    {"help", 'h', NULL, O_ACTION, NULL, NULL, MW_CLI_HELP, "print this help and exit"},
    {"version", 0, NULL, O_ACTION, NULL, NULL, MW_CLI_VERSION, "print the version and exit"},
};
#define NOPTS ((int)(sizeof opts / sizeof opts[0]))
#define LONG_ONLY 256   /* getopt_long value of opts[i] without a short name: LONG_ONLY + i */

const char *mw_cli_option_name(int i)
{
    return i >= 0 && i < NOPTS ? opts[i].name : NULL;
}

static int opt_index(int val)
{
    int i;
    if (val >= LONG_ONLY)
        return val - LONG_ONLY < NOPTS ? val - LONG_ONLY : -1;
    for (i = 0; i < NOPTS; i++)
        if (opts[i].short_name == val)
            return i;
    return -1;
}

/* the option as the user may spell it: "-M, --mass" */
static void spelling(const cli_opt *o, char *buf, size_t len)
{
    if (o->short_name)
        snprintf(buf, len, "-%c/--%s", o->short_name, o->name);
    else
        snprintf(buf, len, "--%s", o->name);
}

typedef struct applied { int opt; const char *arg; } applied;

int mw_cli_parse(int argc, char **argv, mw_rt_config *cfg, mw_cli *cli, char *msg, size_t msglen)
{
    struct option lo[NOPTS + 1];
    char shorts[3 * NOPTS + 2], sp[64];
    applied *seq;
    size_t ns = 0;
    int i, c, n = 0, rc = 0;

    memset(cli, 0, sizeof *cli);
    mw_rt_config_default(cfg);
    shorts[ns++] = ':';               /* ':' for a missing argument, '?' for an unknown option */
    for (i = 0; i < NOPTS; i++) {
        lo[i].name = opts[i].name;
        lo[i].has_arg = opts[i].arg ? required_argument : no_argument;
        lo[i].flag = NULL;
        lo[i].val = opts[i].short_name ? opts[i].short_name : LONG_ONLY + i;
        if (opts[i].short_name) {
            shorts[ns++] = (char)opts[i].short_name;
            if (opts[i].arg)
                shorts[ns++] = ':';
        }
    }
    lo[NOPTS].name = NULL;   /* the terminating entry */
    lo[NOPTS].has_arg = 0;
    lo[NOPTS].flag = NULL;
    lo[NOPTS].val = 0;
    shorts[ns] = '\0';
    seq = malloc(sizeof *seq * (size_t)(argc > 0 ? argc : 1));
    if (!seq) {
        snprintf(msg, msglen, "out of memory");
        return -1;
    }
    /* pass 1: collect the options in order (getopt_long: --opt=VALUE, --opt VALUE,
     * unique abbreviations, -M0.1); optind = 0 makes glibc start afresh */
    opterr = 0;
    optind = 0;
    while ((c = getopt_long(argc, argv, shorts, lo, NULL)) != -1) {
        const char *bad = optind > 0 && optind <= argc ? argv[optind - 1] : "?";
        if (c == '?' || c == ':') {
            int k = opt_index(optopt);
            if (c == ':' && k >= 0) {
                spelling(&opts[k], sp, sizeof sp);
                snprintf(msg, msglen, "%s needs %s", sp, opts[k].arg);
            } else if (optopt && optopt < LONG_ONLY && k < 0) {
                snprintf(msg, msglen, "unknown option \"-%c\" (--help lists them)", optopt);
            } else {
                snprintf(msg, msglen, "unknown or ambiguous option \"%s\" (--help lists them)", bad);
            }
            free(seq);
            return -1;
        }
        i = opt_index(c);
        if (i < 0) {
            snprintf(msg, msglen, "unknown option \"%s\" (--help lists them)", bad);
            free(seq);
            return -1;
        }
        if (opts[i].kind == O_ACTION && opts[i].action != MW_CLI_CONFIG) {
            cli->action = opts[i].action;   /* help, version, keys: nothing else matters */
            free(seq);
            return 0;
        }
        seq[n].opt = i;
        seq[n].arg = optarg;
        n++;
    }
    if (optind < argc) {
        snprintf(msg, msglen, "unexpected argument \"%s\" (options only; --help lists them)", argv[optind]);
        free(seq);
        return -1;
    }
    /* pass 2: the configuration files, then the overrides in order */
    for (i = 0; i < n && !rc; i++)
        if (opts[seq[i].opt].kind == O_CONFIG)
            rc = mw_rt_config_load(cfg, seq[i].arg, msg, msglen);
    for (i = 0; i < n && !rc; i++) {
        const cli_opt *o = &opts[seq[i].opt];
        switch (o->kind) {
        case O_KEY:
            rc = mw_rt_config_set(cfg, o->section, o->key, seq[i].arg, msg, msglen);
            break;
        case O_TRUE:
            rc = mw_rt_config_set(cfg, o->section, o->key, "true", msg, msglen);
            break;
        case O_SET:
            rc = mw_rt_config_set_arg(cfg, seq[i].arg, msg, msglen);
            break;
        case O_JSON:
            cli->json = seq[i].arg;
            break;
        case O_HIST:
            cli->histogram_rows = 1;
            break;
        case O_DRY:
            cli->dry_run = 1;
            break;
        case O_OVERWRITE:
            cli->overwrite = 1;
            break;
        case O_ACTION:
            cli->action = o->action;
            break;
        }
    }
    free(seq);
    return rc ? -1 : mw_rt_config_finish(cfg, msg, msglen);
}

/* text in the column from 30 to 79, the cursor at column col of the current line */
static void wrapped(FILE *out, const char *text, int col)
{
    const char *p = text;
    enum { INDENT = 30, WIDTH = 79 - 30 };
    if (col >= INDENT) {
        fputc('\n', out);
        col = 0;
    }
    while (*p) {
        int n = (int)strlen(p), cut = n;
        if (n > WIDTH) {
            cut = WIDTH;
            while (cut > 0 && p[cut] != ' ')
                cut--;
            if (cut == 0)
                cut = WIDTH;
        }
        fprintf(out, "%*s%.*s\n", INDENT - col, "", cut, p);
        col = 0;
        p += cut;
        while (*p == ' ')
            p++;
    }
}

void mw_cli_help(FILE *out)
{
    char head[80], doc[900], key[600];
    int i;
    fputs("usage: mwidth-rtd [OPTION]...\n"
          "Renders virtual mass M (eq. 4 of the M-Width paper) on a device at period T:\n"
          "reads the encoder, computes F = M H(z)^n D(z) x_q, commands F_act = -F.\n\n"
          "Options (a value option sets the configuration key in brackets, whose range\n"
          "and default follow; options override the --config files, in order):\n", out);
    for (i = 0; i < NOPTS; i++) {
        const cli_opt *o = &opts[i];
        int col;
        if (o->short_name)
            col = snprintf(head, sizeof head, "  -%c, --%s%s%s", o->short_name, o->name, o->arg ? " " : "",
                           o->arg ? o->arg : "");
        else
            col = snprintf(head, sizeof head, "      --%s%s%s", o->name, o->arg ? "=" : "", o->arg ? o->arg : "");
        fputs(head, out);
        if (o->kind == O_KEY || o->kind == O_TRUE) {
            if (mw_rt_config_describe(o->section, o->key, key, sizeof key))
                snprintf(key, sizeof key, "?");
            snprintf(doc, sizeof doc, "[%s.%s%s] %s", o->section, o->key, o->kind == O_TRUE ? " = true" : "", key);
        } else {
            snprintf(doc, sizeof doc, "%s", o->doc);
        }
        wrapped(out, doc, col);
    }
    fputs("\nExit status: 0 stopped (signal, duration, end of experiment), 1 fault during\n"
          "the run (force zeroed, amplifier off) or the --json summary not written, 2\n"
          "refused before start (configuration, preflight gate, --require-rt, device, an\n"
          "output file that is a link, exists without --overwrite, or is the other one).\n", out);
}

int mw_cli_action(const mw_cli *cli, const mw_rt_config *cfg, FILE *out)
{
    switch (cli->action) {
    case MW_CLI_HELP:
        mw_cli_help(out);
        break;
    case MW_CLI_VERSION:
        fprintf(out, "mwidth-rtd %s (libmwidth)\n", mw_version());
        break;
    case MW_CLI_KEYS:
        mw_rt_config_print_keys(out);
        break;
    case MW_CLI_CONFIG:
        mw_rt_config_print_doc(cfg, out);
        break;
    }
    return 0;
}
