/* SPDX-License-Identifier: BSD-3-Clause */
/* preflight_child.c: the daemon's mw_preflight_run (preflight.h): the gate
 * runs in the helper mwidth-rtd-gate, a child process, and only its verdict
 * comes back through a pipe. The analysis needs LAPACK; Debian's OpenBLAS
 * starts a thread and maps about 190 MB of buffers when it is loaded, which
 * mlockall would lock into the real-time process and whose thread would share
 * its CPUs. The daemon binary does not link LAPACK at all (rt/rt.mk), so its
 * locked memory is its own. Runs in prepare(), before any thread exists.
 *
 * The helper is looked up next to the daemon's own executable
 * (/proc/self/exe), then in MW_RTD_LIBEXECDIR (the install location). */
#include "preflight.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef MW_RTD_LIBEXECDIR
#define MW_RTD_LIBEXECDIR "/usr/local/libexec"
#endif
#define GATE_NAME "mwidth-rtd-gate"

/* the helper's path: beside /proc/self/exe, else the install location */
static int gate_path(char *buf, size_t len)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        char *slash;
        exe[n] = '\0';
        slash = strrchr(exe, '/');
        if (slash) {
            *slash = '\0';
            if ((size_t)snprintf(buf, len, "%s/%s", exe, GATE_NAME) < len && access(buf, X_OK) == 0)
                return 0;
        }
    }
    if ((size_t)snprintf(buf, len, "%s/%s", MW_RTD_LIBEXECDIR, GATE_NAME) < len && access(buf, X_OK) == 0)
        return 0;
    return -1;
}

static int write_all(int fd, const void *p, size_t n)
{
    const char *c = p;
    while (n > 0) {
        ssize_t w = write(fd, c, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        c += w;
        n -= (size_t)w;
    }
    return 0;
}

int mw_preflight_run(const mw_rt_config *cfg, double M, mw_preflight *pf, char *msg, size_t msglen)
{
    char path[PATH_MAX + 32], reply_msg[400];
    mw_gate_wire req, rep, want;
    int to_child[2], from_child[2], status = 0, ok;
    pid_t pid;

    if (gate_path(path, sizeof path) != 0) {
        snprintf(msg, msglen, "preflight: the gate helper %s is neither next to this executable nor in %s",
                 GATE_NAME, MW_RTD_LIBEXECDIR);
        return MW_EIO;
    }
    if (pipe(to_child) != 0)
        goto sys_fail;
    if (pipe(from_child) != 0) {
        close(to_child[0]);
        close(to_child[1]);
        goto sys_fail;
    }
    pid = fork();
    if (pid < 0) {
        close(to_child[0]);
        close(to_child[1]);
        close(from_child[0]);
        close(from_child[1]);
        goto sys_fail;
    }
    if (pid == 0) {            /* the child: stdin and stdout are the pipes */
        char *argv[2];
        argv[0] = (char *)GATE_NAME;
        argv[1] = NULL;
        if (dup2(to_child[0], STDIN_FILENO) < 0 || dup2(from_child[1], STDOUT_FILENO) < 0)
            _exit(127);
        close(to_child[0]);
        close(to_child[1]);
        close(from_child[0]);
        close(from_child[1]);
        execv(path, argv);
        _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    mw_gate_wire_init(&req);
    req.M = M;
    ok = write_all(to_child[1], &req, sizeof req) == 0 && write_all(to_child[1], cfg, sizeof *cfg) == 0;
    close(to_child[1]);
    ok = ok && mw_gate_read_all(from_child[0], &rep, sizeof rep) == 0;
    mw_gate_wire_init(&want);
    ok = ok && rep.magic == want.magic && rep.cfg_size == want.cfg_size && rep.pf_size == want.pf_size &&
         strncmp(rep.build, want.build, sizeof want.build) == 0;
    ok = ok && mw_gate_read_all(from_child[0], reply_msg, sizeof reply_msg) == 0 &&
         mw_gate_read_all(from_child[0], pf, sizeof *pf) == 0;
    close(from_child[0]);
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
        ;
    if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(msg, msglen, "preflight: the gate helper %s failed (%s%d); it must come from the same build "
                 "as this daemon (%s)", path, WIFSIGNALED(status) ? "signal " : "exit status ",
                 WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status), want.build);
        return MW_EIO;
    }
    if (rep.rc != MW_OK) {
        reply_msg[sizeof reply_msg - 1] = '\0';
        snprintf(msg, msglen, "%s", reply_msg);
        return (int)rep.rc;
    }
    pf->param = mw_preflight_param_name(&pf->renderer);   /* a pointer does not cross processes */
    return MW_OK;

sys_fail:
    snprintf(msg, msglen, "preflight: cannot start the gate helper %s: %s", path, strerror(errno));
    return MW_EIO;
}
