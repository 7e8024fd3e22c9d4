/* logger.c: CSV writer thread (logger.h). */
#include "logger.h"

#include <errno.h>
#include <string.h>
#include <time.h>

static void write_batch(mw_logger *lg, size_t n)
{
    size_t i;
    if (!lg->out) {
        lg->written += n;
        return;
    }
    for (i = 0; i < n; i++) {
        const mw_log_record *r = &lg->batch[i];
        if (fprintf(lg->out, "%llu,%.6f,%u,%ld,%.9g,%.9g,%.9g,%.9g,%.3f,%u\n",
                    (unsigned long long)r->cycle, (double)r->t_ns * 1e-9, (unsigned)r->seq,
                    (long)r->counts, r->x_m, r->F_N, r->F_act_N, r->M,
                    r->latency_ns * 1e-3, (unsigned)r->flags) < 0)
            lg->io_error = 1;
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
    return NULL;
}

int mw_logger_start(mw_logger *lg, mw_ring *ring, const char *path)
{
    memset(lg, 0, sizeof *lg);
    lg->ring = ring;
    if (path && *path) {
        lg->out = fopen(path, "w");
        if (!lg->out)
            return -1;
        setvbuf(lg->out, NULL, _IOFBF, 1 << 16);
        fprintf(lg->out, "cycle,t_s,seq,counts,x_m,F_N,F_act_N,M_kg,latency_us,flags\n");
    }
    if (pthread_create(&lg->thread, NULL, writer, lg)) {
        if (lg->out)
            fclose(lg->out);
        lg->out = NULL;
        errno = EAGAIN;
        return -1;
    }
    lg->running = 1;
    return 0;
}

void mw_logger_stop(mw_logger *lg)
{
    if (!lg->running)
        return;
    __atomic_store_n(&lg->stop, 1, __ATOMIC_RELEASE);
    pthread_join(lg->thread, NULL);
    lg->running = 0;
    if (lg->out) {
        if (fclose(lg->out))
            lg->io_error = 1;
        lg->out = NULL;
    }
}
