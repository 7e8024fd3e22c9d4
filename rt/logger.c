/* SPDX-License-Identifier: BSD-3-Clause */
/* logger.c: CSV writer thread (logger.h). */
#include "logger.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* writes the batch text, counting in lg->written each record as soon as its
 * last byte is out (a writer cancelled in a blocked write, or a write that
 * fails after a partial one, leaves written exact). Returns 0 or the errno;
 * *done says how many bytes went out. */
static int write_records(mw_logger *lg, size_t n, size_t len, size_t *done)
{
    size_t k = 0;
    *done = 0;
    while (*done < len) {
        ssize_t w = write(lg->fd, lg->text + *done, len - *done);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return errno ? errno : EIO;
        }
        *done += (size_t)w;
        while (k < n && lg->ends[k] <= *done) {
            k++;
            lg->written++;
            lg->bytes = lg->base_bytes + lg->ends[k - 1];
        }
    }
    return 0;
}

/* after the first failed write: a record cut in the middle is removed from
 * a log file the daemon created (truncated back to the last whole record, so
 * that no shortened number is ever read as data), then one '#' line marks
 * where the log ends, if it still fits. On stdout the cut line stays as it is:
 * its missing newline shows it. Best effort: the counts are exact either way. */
static void mark_truncated(mw_logger *lg, size_t done_in_batch, int e)
{
    char line[160];
    int k, i;
    off_t end = (off_t)lg->bytes;
    if (!lg->repair)
        return;
    if ((off_t)(lg->base_bytes + done_in_batch) != end && ftruncate(lg->fd, end) != 0)
        return;
    /* the long marker, else the short one; a marker cut in turn is removed */
    for (i = 0; i < 2; i++) {
        if (lseek(lg->fd, end, SEEK_SET) != end)
            return;
        k = i == 0 ? snprintf(line, sizeof line, "# log truncated: write failed: %s; records after cycle %lld lost\n",
                              strerror(e), lg->written ? (long long)lg->last_cycle : -1LL)
                   : snprintf(line, sizeof line, "# truncated\n");
        if (k > 0 && (size_t)k < sizeof line && write(lg->fd, line, (size_t)k) == k) {
            lg->bytes += (uint64_t)k;
            return;
        }
        if (ftruncate(lg->fd, end) != 0)
            return;
    }
}

static void write_batch(mw_logger *lg, size_t n)
{
    size_t i, len = 0, cap = sizeof lg->text, done = 0;
    uint64_t before;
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
        lg->ends[i] = len;
    }
    before = lg->written;
    lg->base_bytes = lg->bytes;
    e = write_records(lg, n, len, &done);
    if (lg->written > before)
        lg->last_cycle = lg->batch[lg->written - before - 1].cycle;
    if (e) {
        lg->lost += n - (size_t)(lg->written - before);
        mark_truncated(lg, done, e);
        __atomic_store_n(&lg->io_errno, e, __ATOMIC_RELEASE);
    }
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
    if (fd >= 0) {
        struct stat st;
        size_t done;
        /* only a file the daemon opened itself is repaired after a cut (never stdout) */
        lg->repair = fd != STDOUT_FILENO && fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
                     !(fcntl(fd, F_GETFL) & O_APPEND) && lseek(fd, 0, SEEK_CUR) == 0;
        memcpy(lg->text, MW_LOG_HEADER, sizeof MW_LOG_HEADER - 1);
        lg->ends[0] = sizeof MW_LOG_HEADER - 1;
        if ((e = write_records(lg, 1, sizeof MW_LOG_HEADER - 1, &done)) != 0) {
            errno = e;
            return -1;
        }
        lg->written = 0;      /* the header is no record */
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

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

int mw_logger_stop(mw_logger *lg, int timeout_ms)
{
    struct timespec tick = {0, 1000000};
    int rc = 0;
    /* the deadline is wall-clock time: counting 1 ms naps let a loaded machine
     * stretch 2000 ms to 2.9 s */
    int64_t deadline;
    if (!lg->running)
        return 0;
    deadline = mono_ns() + (int64_t)timeout_ms * 1000000;
    __atomic_store_n(&lg->stop, 1, __ATOMIC_RELEASE);
    while (!__atomic_load_n(&lg->done, __ATOMIC_ACQUIRE)) {
        int64_t left = deadline - mono_ns();
        if (left <= 0)
            break;
        if (left < tick.tv_nsec)
            tick.tv_nsec = (long)left;
        nanosleep(&tick, NULL);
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
