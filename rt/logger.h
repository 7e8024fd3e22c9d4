/* SPDX-License-Identifier: BSD-3-Clause */
/* logger.h: the CSV writer thread of mwidth-rtd. It drains the SPSC ring
 * (ring.h) that the loop fills, in batches, sleeping 10 ms when the ring is
 * empty, and writes with write(2) to a descriptor the daemon opened (a
 * regular file it holds locked, or stdout). Nothing is lost silently:
 *   - records the loop could not push (ring full: the disk was slow) are
 *     counted by the ring (dropped);
 *   - after the first failed write (ENOSPC, EFBIG, EPIPE, EIO, ...) the
 *     writer keeps draining but counts every record it does not write (lost),
 *     and the loop sees mw_logger_error() and stops the run safely. A record
 *     counts as written only when its whole line is out, so a record cut by
 *     a partial write is lost, not written; in a log file the daemon created,
 *     the cut line is removed and a "# log truncated: ..." line ends the file
 *     when it still fits (on stdout the cut line keeps no newline);
 *   - a writer that has not finished within the shutdown deadline (wall-clock
 *     time) is cancelled, and what it had not written is counted as lost.
 * Columns (mwidth identify reads t, x and F_e):
 *   cycle, t [s] = cycle * T (nominal), x [m] = x_q, F_e [N] = force applied
 *   to the device (F_act = -F + F_exo), F_N [N] = law output F of eq. 4,
 *   M_kg, seq, counts, t_wake_s [s] (measured wake-up since start),
 *   latency_us, flags (MW_REC_*).
 * A cycle that faulted before a frame was read (no position) is written as a
 * '#' comment line, which CSV readers (mwidth identify) skip; a cycle that
 * faulted later is a data row with the zero force it applied and MW_REC_FAULT. */
#ifndef MW_RT_LOGGER_H
#define MW_RT_LOGGER_H

#include <pthread.h>
#include <stdint.h>
#include "ring.h"

#define MW_LOG_BATCH 256
#define MW_LOG_HEADER "cycle,t,x,F_e,F_N,M_kg,seq,counts,t_wake_s,latency_us,flags\n"

typedef struct mw_logger {
    mw_ring  *ring;
    int       fd;           /* -1: records are drained and discarded */
    double    T;            /* loop period [s], for the nominal time column */
    pthread_t thread;
    int       running;
    int       stop;         /* set by mw_logger_stop (atomic) */
    int       done;         /* set by the writer when it has drained (atomic) */
    int       io_errno;     /* errno of the first failed write, 0 if none (atomic) */
    uint64_t  written;      /* records wholly written (or discarded with fd -1) */
    uint64_t  lost;         /* records popped but not written after a write error */
    size_t    max_used;     /* most records waiting at once */
    uint64_t  bytes;        /* bytes of whole lines written, the header included */
    uint64_t  base_bytes;   /* bytes before the batch being written */
    uint64_t  last_cycle;   /* cycle of the last record written */
    int       repair;       /* fd is a log file the daemon created: a cut line may be removed */
    size_t    ends[MW_LOG_BATCH];   /* end of each record's line in text */
    mw_log_record batch[MW_LOG_BATCH];
    char      text[MW_LOG_BATCH * 192];
} mw_logger;

/* Writes the header to fd (-1: no file) and starts the thread. 0, or -1 with
 * errno set (the header write failed, or no thread). */
int  mw_logger_start(mw_logger *lg, mw_ring *ring, int fd, double T_s);
/* errno of the first failed write, 0 if none. Any thread, never blocks. */
int  mw_logger_error(const mw_logger *lg);
/* Drains what is left and joins, waiting at most timeout_ms; a writer still
 * blocked then is cancelled. 0, or ETIMEDOUT when it had to be cancelled.
 * Does not close fd. Records pushed but not written are in lost afterwards. */
int  mw_logger_stop(mw_logger *lg, int timeout_ms);

#endif
