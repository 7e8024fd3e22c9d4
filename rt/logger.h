/* logger.h: the CSV writer thread of mwidth-rtd. It drains the SPSC ring
 * (ring.h) that the loop fills, in batches, sleeping 10 ms when the ring is
 * empty; records the loop could not push (ring full: the disk was slow) are
 * counted by the ring and reported at exit, never silently lost.
 * CSV columns: cycle,t_s,seq,counts,x_m,F_N,F_act_N,M_kg,latency_us,flags */
#ifndef MW_RT_LOGGER_H
#define MW_RT_LOGGER_H

#include <pthread.h>
#include <stdio.h>
#include "ring.h"

#define MW_LOG_BATCH 256

typedef struct mw_logger {
    mw_ring  *ring;
    FILE     *out;          /* NULL: records are drained and discarded */
    pthread_t thread;
    int       running;
    int       stop;         /* set by mw_logger_stop (atomic) */
    uint64_t  written;
    size_t    max_used;     /* most records waiting at once */
    int       io_error;
    mw_log_record batch[MW_LOG_BATCH];
} mw_logger;

/* Opens path ("" = no file) and starts the thread. 0 or -1 (errno set). */
int  mw_logger_start(mw_logger *lg, mw_ring *ring, const char *path);
/* Drains what is left, closes the file, joins. */
void mw_logger_stop(mw_logger *lg);

#endif
