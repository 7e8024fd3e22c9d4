/* SPDX-License-Identifier: BSD-3-Clause */
/* main.c: mwidth-rtd entry point. First the signal handlers, before anything
 * else runs: SIGINT, SIGTERM, SIGHUP and SIGQUIT only set a flag (the loop
 * zeroes the force, disables the amplifier, flushes the log and prints the
 * summary: exit 0; a signal before the loop starts ends the run the same way,
 * with no cycle run), and SIGPIPE and SIGXFSZ are ignored (a closed stdout
 * pipe or a file-size limit is a write error the daemon reports, not a
 * silent death). The handlers go in from the executable's .preinit_array,
 * which the dynamic loader runs before the initializers of the shared
 * libraries (OpenBLAS's takes ~10 ms, during which a SIGTERM used to kill),
 * and again first thing in main() (a loader without preinit support). Then
 * the command line, then mw_rtd_run(). */
#include "backend.h"
#include "cli.h"
#include "journal.h"
#include "rtd.h"
#include "mwidth.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>

static volatile sig_atomic_t stop_requested;   /* the one piece of process state */

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void install_handlers(void)
{
    static const int stop_signals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
    struct sigaction sa;
    size_t i;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;   /* a read of the configuration is not cut short by EINTR */
    for (i = 0; i < sizeof stop_signals / sizeof stop_signals[0]; i++)
        sigaction(stop_signals[i], &sa, NULL);
    sa.sa_handler = SIG_IGN;
    sa.sa_flags = 0;
    sigaction(SIGPIPE, &sa, NULL);
    sigaction(SIGXFSZ, &sa, NULL);   /* a file-size limit, too, is a log write error */
}

#if defined(__ELF__) && defined(__GNUC__)
/* the loader's earliest user code: before any shared library's constructor */
static void preinit(int argc, char **argv, char **envp)
{
    (void)argc; (void)argv; (void)envp;
    install_handlers();
}
__attribute__((section(".preinit_array"), used))
static void (*const preinit_entry)(int, char **, char **) = preinit;
#endif

int main(int argc, char **argv)
{
    mw_rt_config cfg;
    mw_cli cli;
    mw_rtd_hooks hooks;
    mw_rtd_result res;
    char msg[512];

    install_handlers();
    if (mw_cli_parse(argc, argv, &cfg, &cli, msg, sizeof msg)) {
        mw_say(stderr, MW_PRI_ERR, "mwidth-rtd: refused: %s\n", msg);
        return 2;
    }
    if (cli.action == MW_CLI_HELP) {       /* the option table, then the backend registry */
        int rc = mw_cli_action(&cli, &cfg, stdout);
        printf("\nBackends (--backend, daemon.backend), from the registry:\n");
        mw_backend_print_help(stdout);
        return rc;
    }
    if (cli.action != MW_CLI_RUN)          /* --version, --print-keys, --print-config */
        return mw_cli_action(&cli, &cfg, stdout);
    memset(&hooks, 0, sizeof hooks);
    hooks.stop = &stop_requested;
    hooks.histogram_rows = cli.histogram_rows;
    hooks.dry_run = cli.dry_run;
    hooks.json = cli.json;
    hooks.overwrite = cli.overwrite;
    hooks.out = stdout;
    hooks.err = stderr;
    return mw_rtd_run(&cfg, &hooks, &res);
}
