/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_serial_alloc.c: no allocation in the serial backend's cycle. Built,
 * as test_rt_alloc, with -Wl,--wrap=malloc,calloc,realloc,free (rt/rt.mk: the
 * name holds "alloc"): every allocation the daemon's code and libmwidth make
 * is counted on the loop thread. The fake device of test_rt_serial.c answers
 * on a pty; the counter is armed in cycle 5 and read in the last cycle, across
 * a frame destroyed on the line (the decoder's error path) and the impulse. */
#define MW_SERIAL_NO_MAIN
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include "test_rt_serial.c"

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t s);
void *__real_realloc(void *p, size_t n);
void  __real_free(void *p);

static pthread_t loop_thread;
static volatile int armed;
static volatile long loop_calls, other_calls;

static void count(void)
{
    if (!armed)
        return;
    if (pthread_equal(pthread_self(), loop_thread))
        loop_calls++;
    else
        other_calls++;
}

void *__wrap_malloc(size_t n) { count(); return __real_malloc(n); }
void *__wrap_calloc(size_t n, size_t s) { count(); return __real_calloc(n, s); }
void *__wrap_realloc(void *p, size_t n) { count(); return __real_realloc(p, n); }
void  __wrap_free(void *p) { if (p) count(); __real_free(p); }

enum { ARM_AT = 5, END_AT = 99 };
static int cycle;
static long calls_at_end = -1;

static int counting_read(mw_dev *d, mw_sample *s)
{
    if (cycle == ARM_AT)
        armed = 1;
    if (cycle == END_AT) {
        calls_at_end = loop_calls;
        armed = 0;
    }
    cycle++;
    return mw_backend_serial.read_counts(d, s);
}

int main(void)
{
    mw_rt_config c;
    mw_rtd_result r;
    void *p;
    setvbuf(stdout, NULL, _IOLBF, 0);
    pthread_mutex_init(&F.lock, NULL);
    F.master = -1;
    loop_thread = pthread_self();
    armed = 1;                               /* the counter works: one malloc, one free */
    p = malloc(16);
    free(p);
    armed = 0;
    CHECK_EQ_INT(loop_calls, 2);
    loop_calls = 0;
    serial_read_wrap = counting_read;
    base_cfg(&c, 0.2);                       /* 100 cycles */
    c.M = 0.03;
    c.experiment = MW_EXP_IMPULSE;
    c.exp_amplitude = 0.5;
    c.exp_start_s = 0.02;
    c.exp_width_s = 0.004;
    fake_start(K_FLIP, 50, &c);              /* frame 50 damaged: one bad packet, one frame lost */
    CHECK_EQ_INT(run(&c, &r), 0);
    fake_stop();
    CHECK_EQ_INT(r.cycles, 100);
    CHECK_EQ_INT(r.frames_lost, 1);
    CHECK_EQ_INT(mw_link_errors(&last_c), 1);
    CHECK_EQ_INT(calls_at_end, 0);           /* cycles 5..99: no malloc/calloc/realloc/free */
    printf("serial loop allocations in cycles %d..%d: %ld (other threads: %ld)\n", ARM_AT, END_AT,
           calls_at_end, other_calls);
    pthread_mutex_destroy(&F.lock);
    return check_report("test_rt_serial_alloc");
}
