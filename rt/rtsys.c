/* SPDX-License-Identifier: BSD-3-Clause */
/* rtsys.c: RT set-up (rtsys.h). _GNU_SOURCE only here, for sched_setaffinity. */
#define _GNU_SOURCE
#include "rtsys.h"

#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#define PREFAULT_STACK (256 * 1024)

static void warn(mw_rt_status *st, const char *what)
{
    size_t n = strlen(st->warnings);
    snprintf(st->warnings + n, sizeof st->warnings - n, "%s%s", n ? "; " : "", what);
}

int mw_rt_kernel_is_rt(char *desc, size_t len)
{
    struct utsname u;
    int rt = 0;
    FILE *f = fopen("/sys/kernel/realtime", "r");
    if (f) {
        int c = fgetc(f);
        rt = (c == '1');
        fclose(f);
    }
    if (uname(&u) == 0) {
        if (strstr(u.version, "PREEMPT_RT"))
            rt = 1;
        if (desc && len)
            snprintf(desc, len, "%s %s", u.release, u.version);
    } else if (desc && len) {
        snprintf(desc, len, "unknown");
    }
    return rt;
}

static void prefault_stack(void)
{
    volatile unsigned char buf[PREFAULT_STACK];
    size_t i;
    for (i = 0; i < sizeof buf; i += 4096)
        buf[i] = 0;
}

void mw_rt_lock(mw_rt_status *st, int dma_latency)
{
    char line[160];
    memset(st, 0, sizeof *st);
    st->dma_fd = -1;
    st->preempt_rt = mw_rt_kernel_is_rt(st->kernel, sizeof st->kernel);
    if (!st->preempt_rt)
        warn(st, "kernel is not PREEMPT_RT (no /sys/kernel/realtime, no PREEMPT_RT in uname -v)");
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        st->mlocked = 1;
    } else {
        snprintf(line, sizeof line, "mlockall failed: %s", strerror(errno));
        warn(st, line);
    }
    prefault_stack();
    if (dma_latency) {
        int fd = open("/dev/cpu_dma_latency", O_RDWR);
        int32_t zero = 0;
        if (fd >= 0 && write(fd, &zero, sizeof zero) == (ssize_t)sizeof zero) {
            st->dma_fd = fd;
        } else {
            snprintf(line, sizeof line, "/dev/cpu_dma_latency not held: %s", strerror(errno));
            warn(st, line);
            if (fd >= 0)
                close(fd);
        }
    }
}

void mw_rt_sched(mw_rt_status *st, int priority, int cpu)
{
    struct sched_param sp;
    char line[160];
    st->affinity = 1;
    if (cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set)) {
            st->affinity = 0;
            snprintf(line, sizeof line, "affinity to CPU %d failed: %s", cpu, strerror(errno));
            warn(st, line);
        }
    }
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) && errno == EPERM) {
        struct rlimit rl;
        if (getrlimit(RLIMIT_RTPRIO, &rl) == 0 && rl.rlim_max >= (rlim_t)priority) {
            rl.rlim_cur = (rlim_t)priority;
            setrlimit(RLIMIT_RTPRIO, &rl);
        }
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
            st->fifo = 1;
    } else {
        st->fifo = sched_getscheduler(0) == SCHED_FIFO;
    }
    if (!st->fifo) {
        snprintf(line, sizeof line, "SCHED_FIFO priority %d not granted: %s", priority, strerror(errno));
        warn(st, line);
    }
}

void mw_rt_teardown(mw_rt_status *st)
{
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    if (st->fifo)
        sched_setscheduler(0, SCHED_OTHER, &sp);
    st->fifo = 0;
    if (st->dma_fd >= 0) {
        close(st->dma_fd);
        st->dma_fd = -1;
    }
}

int64_t mw_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}
