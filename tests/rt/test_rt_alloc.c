/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_alloc.c: no allocation in the loop after start. Built with
 * -Wl,--wrap=malloc,calloc,realloc,free (rt/rt.mk): every allocation made by
 * the daemon's code and libmwidth is counted per thread. A delegating backend
 * over the sim backend arms the counter in cycle 5 and reads it at the last
 * cycle; the loop thread must have made none, with the CSV writer running. */
#include "check.h"
#include "rtd.h"
#include "mwidth/errors.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t s);
void *__real_realloc(void *p, size_t n);
void  __real_free(void *p);

static pthread_t loop_thread;
static volatile int armed;
static volatile long loop_allocs, loop_frees, other_allocs;

static void count(int is_free)
{
    if (!armed)
        return;
    if (pthread_equal(pthread_self(), loop_thread)) {
        if (is_free)
            loop_frees++;
        else
            loop_allocs++;
    } else if (!is_free) {
        other_allocs++;
    }
}

void *__wrap_malloc(size_t n) { count(0); return __real_malloc(n); }
void *__wrap_calloc(size_t n, size_t s) { count(0); return __real_calloc(n, s); }
void *__wrap_realloc(void *p, size_t n) { count(0); return __real_realloc(p, n); }
void  __wrap_free(void *p) { if (p) count(1); __real_free(p); }

static int cycle;
static long allocs_at_end = -1;
enum { ARM_AT = 5, END_AT = 400 };

static int d_open(mw_dev **d, const mw_rt_config *cfg, char *msg, size_t len)
{
    return mw_backend_sim.open(d, cfg, msg, len);
}
static void d_close(mw_dev *d) { mw_backend_sim.close(d); }
static int d_read(mw_dev *d, mw_sample *f)
{
    if (cycle == ARM_AT)
        armed = 1;
    if (cycle == END_AT) {
        allocs_at_end = loop_allocs + loop_frees;
        armed = 0;
    }
    cycle++;
    return mw_backend_sim.read_counts(d, f);
}
static int d_write(mw_dev *d, double F, int amp) { return mw_backend_sim.write_force(d, F, amp); }
static const char *d_err(mw_dev *d) { return mw_backend_sim.last_error(d); }
static const struct mw_backend counting_sim = {
    "sim", "plant simulator, allocations counted", MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS,
    d_open, d_close, d_read, d_write, d_err
};

int main(void)
{
    mw_rt_config c;
    mw_rtd_hooks h;
    mw_rtd_result r;
    char msg[200], path[] = "/tmp/mwidth-rtd-alloc-XXXXXX";
    FILE *devnull = fopen("/dev/null", "w");
    void *p;
    int fd = mkstemp(path);

    loop_thread = pthread_self();
    /* the counter itself works: one malloc and one free on this thread */
    armed = 1;
    p = malloc(16);
    free(p);
    armed = 0;
    CHECK_EQ_INT(loop_allocs, 1);
    CHECK_EQ_INT(loop_frees, 1);
    loop_allocs = loop_frees = 0;

    mw_rt_config_default(&c);
    c.duration_s = 0.45;
    c.M = 0.03;
    c.dma_latency = 0;
    c.overrun_fault_us = 1000000;
    c.overrun_max_consecutive = 100000;
    c.experiment = MW_EXP_IMPULSE;     /* motion, so the law and the plant really work */
    c.exp_start_s = 0.05;
    c.exp_amplitude = 0.5;
    strcpy(c.log, path);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    memset(&h, 0, sizeof h);
    h.backend = &counting_sim;
    h.out = devnull;
    h.err = devnull;
    h.overwrite = 1;                     /* mkstemp made the file: replace it */
    CHECK_EQ_INT(mw_rtd_run(&c, &h, &r), 0);
    CHECK_EQ_INT(r.cycles, 450);
    CHECK_EQ_INT(allocs_at_end, 0);      /* cycles 5..400: no malloc/calloc/realloc/free */
    CHECK_EQ_INT(r.log_written, 450);
    CHECK_EQ_INT(r.log_dropped, 0);
    printf("loop allocations in cycles %d..%d: %ld (writer thread: %ld)\n", ARM_AT, END_AT,
           allocs_at_end, other_allocs);
    fclose(devnull);
    if (fd >= 0)
        close(fd);
    remove(path);
    return check_report("test_rt_alloc");
}
