/* SPDX-License-Identifier: BSD-3-Clause */
/* logger.c: CSV writer thread (logger.h). */
#include "logger.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static int write_all(int fd, const char *p, size_t n)
{
    while (n) {
        ssize_t w = write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return errno ? errno : EIO;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

static void write_batch(mw_logger *lg, size_t n)
{
    size_t i, len = 0, cap = sizeof lg->text;
    int e;
    if (lg->fd < 0 || __atomic_load_n(&lg->io_errno, __ATOMIC_ACQUIRE)) {
        if (lg->fd < 0)
            lg->written += n;
        else
            lg->lost += n;
        return;
    }
    for (i = 0; i < n; i++) {
        const mw_log_record *r = &lg->batch[i];
        int k;
        if ((r->flags & MW_REC_FAULT) && !isfinite(r->x_m))   /* no frame was read: no data */
            k = snprintf(lg->text + len, cap - len, "# fault in cycle %llu, t %.6f s: no frame; force zeroed, amplifier off\n",
                         (unsigned long long)r->cycle, (double)r->cycle * lg->T);
        else
            k = snprintf(lg->text + len, cap - len, "%llu,%.6f,%.9g,%.9g,%.9g,%.9g,%u,%ld,%.6f,%.3f,%u\n",
                         (unsigned long long)r->cycle, (double)r->cycle * lg->T, r->x_m, r->F_act_N,
                         r->F_N, r->M, (unsigned)r->seq, (long)r->counts, (double)r->t_ns * 1e-9,
                         r->latency_ns * 1e-3, (unsigned)r->flags);
        if (k < 0 || (size_t)k >= cap - len) {   /* cannot happen with 192 bytes a row */
            k = 0;
            lg->text[len] = '\0';
        }
        len += (size_t)k;
    }
    if ((e = write_all(lg->fd, lg->text, len)) != 0) {
        __atomic_store_n(&lg->io_errno, e, __ATOMIC_RELEASE);
        lg->lost += n;
        return;
    }
    lg->written += n;
}

static void *writer(void *p)
{
    mw_logger *lg = p;
    struct timespec nap = {0, 10000000};   /* 10 ms: 10 records at 1 kHz, few wake-ups next to the loop */
    for (;;) {
        size_t used = mw_ring_used(lg->ring), n;
        if (used > lg->max_used)
            lg->max_used = used;
        n = mw_ring_pop(lg->ring, lg->batch, MW_LOG_BATCH);
        if (n) {
            write_batch(lg, n);
            continue;
        }
        if (__atomic_load_n(&lg->stop, __ATOMIC_ACQUIRE))
            break;
        nanosleep(&nap, NULL);
    }
    for (;;) {
        size_t n = mw_ring_pop(lg->ring, lg->batch, MW_LOG_BATCH);
        if (!n)
            break;
        write_batch(lg, n);
    }
    __atomic_store_n(&lg->done, 1, __ATOMIC_RELEASE);
    return NULL;
}

/* The writer's stack: its buffers live in *lg, so snprintf is all it needs.
 * A default thread stack (8 MiB) would be locked whole by mlockall. */
#define WRITER_STACK_BYTES (256u * 1024u)

int mw_logger_start(mw_logger *lg, mw_ring *ring, int fd, double T_s)
{
    pthread_attr_t attr;
    int e;
    memset(lg, 0, sizeof *lg);
    lg->ring = ring;
    lg->fd = fd;
    lg->T = T_s;
    if (fd >= 0 && (e = write_all(fd, MW_LOG_HEADER, sizeof MW_LOG_HEADER - 1)) != 0) {
        errno = e;
        return -1;
    }
    if (pthread_attr_init(&attr) != 0)
        return -1;
    e = pthread_attr_setstacksize(&attr, WRITER_STACK_BYTES);
    if (e == 0)
        e = pthread_create(&lg->thread, &attr, writer, lg);
    pthread_attr_destroy(&attr);
    if (e) {
        errno = EAGAIN;
        return -1;
    }
    lg->running = 1;
    return 0;
}

int mw_logger_error(const mw_logger *lg)
{
    return __atomic_load_n(&lg->io_errno, __ATOMIC_ACQUIRE);
}

int mw_logger_stop(mw_logger *lg, int timeout_ms)
{
    struct timespec tick = {0, 1000000};
    int waited = 0, rc = 0;
    if (!lg->running)
        return 0;
    __atomic_store_n(&lg->stop, 1, __ATOMIC_RELEASE);
    while (!__atomic_load_n(&lg->done, __ATOMIC_ACQUIRE) && waited < timeout_ms) {
        nanosleep(&tick, NULL);
        waited++;
    }
    if (!__atomic_load_n(&lg->done, __ATOMIC_ACQUIRE)) {
        /* blocked in write(2) (a stalled stdout pipe): write is a cancellation point */
        pthread_cancel(lg->thread);
        rc = ETIMEDOUT;
    }
    pthread_join(lg->thread, NULL);
    lg->running = 0;
    return rc;
}
