/* SPDX-License-Identifier: BSD-3-Clause */
/* rtsys.h: real-time set-up of the loop thread, in cyclictest's order
 * (rt-tests src/cyclictest/cyclictest.c): mlockall(MCL_CURRENT|MCL_FUTURE) and a stack prefault,
 * /dev/cpu_dma_latency held at 0, CPU affinity, SCHED_FIFO at the configured
 * priority (raising the RLIMIT_RTPRIO soft limit on EPERM); PREEMPT_RT
 * detection through /sys/kernel/realtime and uname -v. The only file of rt/
 * built with _GNU_SOURCE (for sched_setaffinity). */
#ifndef MW_RT_RTSYS_H
#define MW_RT_RTSYS_H

#include <stddef.h>
#include <stdint.h>

typedef struct mw_rt_status {
    int preempt_rt;     /* kernel is PREEMPT_RT */
    int mlocked;        /* mlockall succeeded */
    int fifo;           /* SCHED_FIFO granted */
    int affinity;       /* pinned (or no pinning asked) */
    int dma_fd;         /* /dev/cpu_dma_latency held open, or -1 */
    char kernel[128];   /* uname -r and -v */
    char warnings[256]; /* "; "-separated reasons for degraded mode */
} mw_rt_status;

/* Step 1 (before allocating buffers and starting threads): PREEMPT_RT
 * detection, mlockall, stack prefault, /dev/cpu_dma_latency. Never fails hard;
 * degradations are listed in warnings. */
void mw_rt_lock(mw_rt_status *st, int dma_latency);
/* Step 2 (in the loop thread, after the writer thread exists so that it does
 * not inherit them): CPU affinity and SCHED_FIFO. */
void mw_rt_sched(mw_rt_status *st, int priority, int cpu);
/* Back to SCHED_OTHER, release /dev/cpu_dma_latency. Idempotent. */
void mw_rt_teardown(mw_rt_status *st);
/* 1 if the kernel is PREEMPT_RT. */
int  mw_rt_kernel_is_rt(char *desc, size_t len);
/* CLOCK_MONOTONIC [ns]. */
int64_t mw_now_ns(void);

#endif
