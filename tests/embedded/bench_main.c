/* SPDX-License-Identifier: BSD-3-Clause */
/* bench_main.c: instructions and stack per mw_law_step on the target.
 * Instructions: for n = 0..4 it runs mw_law_init, then EMB_BENCH_STEPS steps
 * on the first positions of the test vectors (a 1.3 Hz + 37 Hz motion), each
 * phase between two calls of emb_mark(); bench.py runs qemu with one
 * instruction per translation block and an execution trace, and counts the
 * instructions executed outside this file's functions, i.e. in the core and
 * the compiler's run-time helpers (soft-float on the M4F). Stack: the same
 * calls run again over a painted stack, the first step unprimed (its deepest
 * path), and the lowest overwritten word gives the high-water mark below the
 * caller's stack pointer. Then the n-axis law (law_n.h) at n = m = 3, init
 * and EMB_BENCH_STEPS steps on the n = 3 vectors (a new Jacobian each
 * step), two more phases, against which three mw_law_step (n = 2) compare. */
#include "mwidth/law.h"
#include "mwidth/law_n.h"
#include "target.h"
#include "vectors.c"

#define EMB_BENCH_STEPS 100
#define PAINT 0x5a5aa5a5u
#define PAINT_WORDS 1024

typedef union { double d; uint64_t u; } pun;

static double xq[EMB_BENCH_STEPS];
static mw_law law;
static uint32_t sp_call;
static mw_law n3_ch[3];
static mw_law_n n3;
static double n3_J[EMB_BENCH_STEPS][9], n3_q[EMB_BENCH_STEPS][3];

__attribute__((noinline)) void emb_mark(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline)) static int init_drive(int n)
{
    mw_law_config cfg;
    sp_call = emb_sp();
    mw_law_config_default(&cfg);
    cfg.M = 0.2; cfg.n = n; cfg.f0 = 25.0; cfg.T = 1e-3; cfg.F_max = 1000.0;  /* never clips, not even the start-up transient */
    return mw_law_init(&law, &cfg, NULL);
}

__attribute__((noinline)) static double drive(void)
{
    double acc = 0.0;
    int i;
    sp_call = emb_sp();
    for (i = 0; i < EMB_BENCH_STEPS; i++)
        acc += mw_law_step(&law, xq[i]);
    return acc;
}

__attribute__((noinline)) static int init_n3(void)
{
    mw_law_config cfg;
    double x0[3];
    int k;
    mw_law_config_default(&cfg);
    cfg.M = 0.2; cfg.n = 2; cfg.f0 = 25.0; cfg.T = 1e-3; cfg.F_max = 1000.0;
    if (mw_law_n_init(&n3, n3_ch, 3, 3, &cfg, NULL) != MW_OK)
        return 1;
    for (k = 0; k < 3; k++)     /* primed at the first sample, as the n = 0..4 runs */
        x0[k] = (n3_J[0][3 * k] * n3_q[0][0] + n3_J[0][3 * k + 1] * n3_q[0][1]) + n3_J[0][3 * k + 2] * n3_q[0][2];
    mw_law_n_reset(&n3, x0);
    return MW_OK;
}

__attribute__((noinline)) static double drive_n3(void)
{
    double acc = 0.0, tau[3];
    int i;
    for (i = 0; i < EMB_BENCH_STEPS; i++) {
        mw_law_n_step(&n3, n3_J[i], n3_q[i], 0, tau);
        acc += tau[0];
    }
    return acc;
}

/* paints the PAINT_WORDS words below its own frame (the callee frames of the
 * next call start above them); returns the lowest one */
__attribute__((noinline)) static volatile uint32_t *paint(void)
{
    volatile uint32_t *p = (volatile uint32_t *)emb_sp() - PAINT_WORDS;
    int i;
    for (i = 0; i < PAINT_WORDS; i++)
        p[i] = PAINT;
    return p;
}

static unsigned used(volatile uint32_t *bottom)
{
    int i = 0;
    uint32_t low;
    while (i < PAINT_WORDS && bottom[i] == PAINT)
        i++;
    low = (uint32_t)(uintptr_t)&bottom[i];
    return low >= sp_call ? 0u : (unsigned)(sp_call - low);
}

int main(void)
{
    volatile double sink = 0.0;
    int n, i;
    for (i = 0; i < EMB_BENCH_STEPS; i++) {
        pun p;
        p.u = emb_xq[emb_cases[0].first + i];
        xq[i] = p.d;
    }
    for (i = 0; i < EMB_BENCH_STEPS; i++) {
        int j;
        for (j = 0; j < 9; j++) {
            pun p;
            p.u = emb_n3_J[i * 9 + j];
            n3_J[i][j] = p.d;
        }
        for (j = 0; j < 3; j++) {
            pun p;
            p.u = emb_n3_q[i * 3 + j];
            n3_q[i][j] = p.d;
        }
    }
    for (n = 0; n <= 4; n++) {
        emb_mark();
        if (init_drive(n) != MW_OK)
            return 1;
        mw_law_reset(&law, xq[0]);
        emb_mark();
        sink += drive();
    }
    emb_mark();
    if (init_n3() != MW_OK)
        return 1;
    emb_mark();
    sink += drive_n3();
    emb_mark();
    for (n = 0; n <= 4; n++) {
        volatile uint32_t *bottom = paint();
        unsigned s_init, s_step;
        if (init_drive(n) != MW_OK)
            return 1;
        s_init = used(bottom);
        bottom = paint();       /* unprimed: the first step primes in law_slow, the deepest path */
        sink += drive();
        s_step = used(bottom);
        emb_puts("STACK n=");
        emb_put_u((unsigned long long)n);
        emb_puts(" init=");
        emb_put_u(s_init);
        emb_puts(" step=");
        emb_put_u(s_step);
        emb_puts("\n");
    }
    emb_puts("STEPS ");
    emb_put_u(EMB_BENCH_STEPS);
    emb_puts("\n");
    (void)sink;
    return 0;
}
