/* SPDX-License-Identifier: BSD-3-Clause */
/* gate_main.c: mwidth-rtd-gate, the helper that runs the daemon's preflight
 * gate (preflight.c, LAPACK) outside the real-time process. It reads one
 * request from stdin (mw_gate_wire, then the daemon's mw_rt_config) and
 * writes one reply to stdout (mw_gate_wire with rc, a 400-byte message, then
 * mw_preflight), as preflight_child.c expects. Not meant to be run by hand:
 * exit 2 on a request from another build. */
#include "preflight.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

int main(void)
{
    mw_gate_wire req, rep;
    mw_rt_config cfg;
    mw_preflight pf;
    char msg[400];

    mw_gate_wire_init(&rep);
    if (mw_gate_read_all(STDIN_FILENO, &req, sizeof req) != 0 || req.magic != rep.magic || req.cfg_size != rep.cfg_size ||
        req.pf_size != rep.pf_size || strncmp(req.build, rep.build, sizeof rep.build) != 0 ||
        mw_gate_read_all(STDIN_FILENO, &cfg, sizeof cfg) != 0) {
        fprintf(stderr, "mwidth-rtd-gate: not a request of mwidth-rtd from this build (%s)\n", rep.build);
        return 2;
    }
    memset(&pf, 0, sizeof pf);
    memset(msg, 0, sizeof msg);
    rep.rc = mw_preflight_run(&cfg, req.M, &pf, msg, sizeof msg);
    pf.param = NULL;             /* a pointer means nothing in the daemon's process */
    if (fwrite(&rep, sizeof rep, 1, stdout) != 1 || fwrite(msg, sizeof msg, 1, stdout) != 1 ||
        fwrite(&pf, sizeof pf, 1, stdout) != 1 || fflush(stdout) != 0)
        return 1;
    return 0;
}
