/* SPDX-License-Identifier: BSD-3-Clause */
/* stability_grid.c: the stability boundary (eq. 21) of many loops in one
 * call, on a fixed pool of POSIX threads that lives only for the call (no
 * globals, no thread left behind): one thread per online CPU (or fewer, as
 * asked), the caller's thread being one of them. Work is handed out in
 * chunks of consecutive elements from a counter under a mutex, so a slow
 * element (a pole-bracketed fallback) does not stall the others. This is the
 * only place in libmwidth that uses threads. See stability.h. */
#include <pthread.h>
#include <string.h>
#include <unistd.h>
#include "mwidth/stability.h"
#include "internal.h"

#define GRID_CHUNK 32          /* elements per hand-out: the mutex is taken ~1/32 per bound */
#define GRID_MAX_THREADS 256

typedef struct grid_job {
    const mw_bounds_grid *g;
    mw_model model;
    int method;
    mw_bounds *out;
} grid_job;

/* element i as the single call's arguments, checked */
static int grid_element(const mw_bounds_grid *g, size_t i, mw_device *d, mw_env *e, mw_loop *l,
                        mw_param_error *err)
{
    int rc;
    memset(l, 0, sizeof *l);
    d->m = g->m[i]; d->b = g->b[i]; d->c = 0.0; d->delta = 1.0;
    e->me = g->me[i]; e->be = g->be[i]; e->ke = g->ke[i];
    l->T = g->T[i]; l->delay = g->delay[i];
    if (g->kind == NULL || g->kind[i] == MW_FILTER_CASCADE) {
        l->n = g->n[i]; l->w0 = g->w0[i];
    } else if (g->kind[i] == MW_FILTER_SOS) {
        return mw__param_fail(err, "kind", "user sections have no grid form: one call per filter",
                              (double)g->kind[i]);
    } else {
        rc = mw_filter_init(&l->filter, (mw_filter_kind)g->kind[i], g->n[i], 0.0, g->w0[i], g->T[i], err);
        if (rc != MW_OK)
            return rc;
    }
    rc = mw_device_check(d, err);
    if (rc == MW_OK)
        rc = mw_env_check(e, err);
    if (rc == MW_OK)
        rc = mw_loop_check(l, err);
    return rc;
}

static int one(void *ctx, size_t i)
{
    const grid_job *J = ctx;
    mw_bounds *out = &J->out[i];
    mw_device d;
    mw_env e;
    mw_loop l;
    int rc = grid_element(J->g, i, &d, &e, &l, NULL);
    if (rc == MW_OK)
        switch (J->method) {
        case MW_BOUNDS_CROSSINGS:
            rc = mw_stability_bounds_crossings(&d, &e, &l, J->model, out, NULL);
            break;
        case MW_BOUNDS_POLES:
            rc = mw_stability_bounds_poles(&d, &e, &l, J->model, out, NULL);
            break;
        default:
            rc = mw_stability_bounds(&d, &e, &l, J->model, out, NULL);
        }
    if (rc != MW_OK) {
        out->M_min = out->M_max = NAN;
        out->omega_star_neg = out->omega_star_pos = NAN;
    }
    return rc;
}

/* ---- the pool (internal.h: mw__pool_run) ---------------------------------- */

typedef struct pool_job {
    mw__pool_fn fn;
    void *ctx;
    size_t count;
    pthread_mutex_t lock;
    size_t next;               /* next element to hand out (under lock) */
    size_t bad;                /* lowest failing element (under lock), count if none */
    int bad_rc;
} pool_job;

static void *worker(void *arg)
{
    pool_job *J = arg;
    size_t count = J->count;
    for (;;) {
        size_t i, lo, hi;
        pthread_mutex_lock(&J->lock);
        lo = J->next;
        hi = lo + GRID_CHUNK < count ? lo + GRID_CHUNK : count;
        J->next = hi;
        pthread_mutex_unlock(&J->lock);
        if (lo >= count)
            break;
        for (i = lo; i < hi; i++) {
            int rc = J->fn(J->ctx, i);
            if (rc != MW_OK) {
                pthread_mutex_lock(&J->lock);
                if (i < J->bad) {
                    J->bad = i;
                    J->bad_rc = rc;
                }
                pthread_mutex_unlock(&J->lock);
            }
        }
    }
    return NULL;
}

int mw__pool_run(size_t count, int threads, size_t chunk_min, mw__pool_fn fn, void *ctx,
                 size_t *index, int *threads_used)
{
    pool_job J;
    pthread_t tid[GRID_MAX_THREADS];
    long online = sysconf(_SC_NPROCESSORS_ONLN);
    int nt, k, started = 0;
    if (chunk_min < 1)
        chunk_min = 1;
    if (online < 1)
        online = 1;
    nt = threads > 0 && threads < online ? threads : (int)(online < GRID_MAX_THREADS ? online : GRID_MAX_THREADS);
    if ((size_t)nt > (count + chunk_min - 1) / chunk_min)
        nt = (int)((count + chunk_min - 1) / chunk_min);
    if (nt < 1)
        nt = 1;
    J.fn = fn; J.ctx = ctx; J.count = count;
    J.next = 0; J.bad = count; J.bad_rc = MW_OK;
    if (pthread_mutex_init(&J.lock, NULL) != 0)
        return MW_ENOMEM;
    for (k = 1; k < nt; k++) {
        if (pthread_create(&tid[k], NULL, worker, &J) != 0)
            break;                         /* fewer threads: the rest still gets done */
        started++;
    }
    worker(&J);
    for (k = 1; k <= started; k++)
        pthread_join(tid[k], NULL);
    pthread_mutex_destroy(&J.lock);
    if (threads_used)
        *threads_used = started + 1;
    if (J.bad < count) {
        if (index)
            *index = J.bad;
        return J.bad_rc;
    }
    return MW_OK;
}

MW_API int mw_stability_bounds_grid(const mw_bounds_grid *g, mw_model model, int method, int threads,
                                    mw_bounds *out, size_t *index, int *threads_used,
                                    mw_param_error *err)
{
    grid_job J;
    size_t i;
    int rc;
    if (index)
        *index = 0;
    if (threads_used)
        *threads_used = 0;
    if (!g || !out)
        return mw__param_fail(err, g ? "out" : "grid", "must not be NULL", 0.0);
    if (g->count > 0 && (!g->m || !g->b || !g->me || !g->be || !g->ke || !g->T || !g->n
                         || !g->w0 || !g->delay))
        return mw__param_fail(err, "grid", "every parameter array must be given (count > 0)", 0.0);
    if (model != MW_MODEL_DISCRETE && model != MW_MODEL_CONTINUOUS)
        return mw__param_fail(err, "model", "must be MW_MODEL_DISCRETE (0) or MW_MODEL_CONTINUOUS (1)",
                              (double)model);
    if (method != MW_BOUNDS_DEFAULT && method != MW_BOUNDS_CROSSINGS && method != MW_BOUNDS_POLES)
        return mw__param_fail(err, "method", "must be MW_BOUNDS_DEFAULT (0), MW_BOUNDS_CROSSINGS (1) or MW_BOUNDS_POLES (2)",
                              (double)method);
    rc = mw__check_range(err, "threads", "", (double)threads, 0.0, GRID_MAX_THREADS, 0, 0);
    if (rc != MW_OK)
        return rc;
    /* every input checked before any work, so that a bad element fails fast */
    for (i = 0; i < g->count; i++) {
        mw_device d;
        mw_env e;
        mw_loop l;
        rc = grid_element(g, i, &d, &e, &l, err);
        if (rc != MW_OK) {
            if (index)
                *index = i;
            return rc;
        }
    }
    J.g = g; J.model = model; J.method = method; J.out = out;
    return mw__pool_run(g->count, threads, GRID_CHUNK, one, &J, index, threads_used);
}
