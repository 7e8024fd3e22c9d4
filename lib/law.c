/* SPDX-License-Identifier: BSD-3-Clause */
/* law.c: direct virtual-mass force law F = M H(z)^n D(z) x_q, eq. (4) of the
 * M-Width paper, with ZOH left to the caller (the value is held for one T).
 * x_q [m], M [kg], F [N]. Saturation at +-F_max; non-finite -> 0 N latched. */
#include <stdint.h>
#include <string.h>
#include "mwidth/law.h"
#include "blocks.h"
#include "internal.h"

MW_API void mw_law_config_default(mw_law_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);     /* filter all zero: the cascade of n sections */
    cfg->M = 0.0;
    cfg->n = 2;
    cfg->f0 = 25.0;
    cfg->w0 = 0.0;
    cfg->T = 1e-3;
    cfg->F_max = 10.0;
}

static int check(const mw_law_config *cfg, double *w0, mw_param_error *err)
{
    int rc = mw__check_range(err, "M", "kg", cfg->M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "n", "", (double)cfg->n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
    if (rc == MW_OK)
        rc = mw_cutoff_w0(cfg->f0, cfg->w0, cfg->T, w0, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_max", "N", cfg->F_max, 0.0, HUGE_VAL, 1, 1);
    return rc;
}

MW_API int mw_law_config_check(const mw_law_config *cfg, mw_param_error *err)
{
    double w0;
    return check(cfg, &w0, err);
}

MW_API int mw_law_init(mw_law *law, const mw_law_config *cfg, mw_param_error *err)
{
    double w0;
    int rc = check(cfg, &w0, err);
    if (rc == MW_OK)
        rc = mw_diff2_init(&law->d, cfg->T, err);
    if (rc == MW_OK)
        rc = mw_lowpass_init(&law->h, cfg->n, w0, cfg->T, err);
    if (rc != MW_OK)
        return rc;
    law->M = cfg->M;
    law->F_max = cfg->F_max;
    law->saturations = 0;
    law->status = MW_LAW_UNPRIMED;
    return MW_OK;
}

MW_API void mw_law_reset(mw_law *law, double x0_m)
{
    mw_diff2_reset(&law->d, x0_m);
    mw_lowpass_reset(&law->h, 0.0);   /* at rest: zero acceleration everywhere */
    law->status = MW_FINITE(x0_m) ? 0u : MW_LAW_UNPRIMED;
}

/* At rest the filter state decays geometrically (factor a per sample) into
 * subnormal numbers and sticks at +-4.9e-324 (a > 0.5 rounds back up), where
 * every multiply takes the processor's slow path. Once every section is below
 * MW_LAW_FLUSH_ACC the whole state is set to exact 0 (law.h says why that
 * threshold). Reached only through 0 < |output| < MW_LAW_FLUSH_ACC: a branch
 * that is false while moving and false again once flushed (a zero state
 * with zero input stays exactly 0), and off the recurrence's dependency
 * chain; nothing else changes, so the forces are bit-identical whenever
 * nothing is flushed. Returns the output to use: 0 if flushed. */
static inline double law_flush(mw_lowpass *h, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!(fabs(h->y[i]) < MW_LAW_FLUSH_ACC))
            return h->y[n - 1];
    for (i = 0; i < n; i++)
        h->y[i] = 0.0;
    return 0.0;
}

/* 0 < |u| < MW_LAW_FLUSH_ACC in one unsigned compare of the bits without the
 * sign (exact 0 wraps round to the largest value): cheaper than two float
 * compares on the per-sample path. */
static inline int law_tiny(double u)
{
    /* a union, not memcpy: a freestanding build (-ffreestanding implies
     * -fno-builtin) would call memcpy in the per-sample path */
    union { double d; uint64_t b; } x, t;
    x.d = u;
    t.d = MW_LAW_FLUSH_ACC;
    return (x.b << 1) - 1u < (t.b << 1) - 1u;
}

/* The one per-sample implementation, used by mw_law_step and mw_law_run alike
 * (so the two are bit-identical): eq. (4) on a primed, unfaulted law. */
static inline double law_fast(mw_law *law, int n, double x)
{
    double u = mw__diff2_step(&law->d, x), f;
    if (n > 0) {
        u = mw__lowpass_step_n(&law->h, u, n);
        if (law_tiny(u))
            u = law_flush(&law->h, n);
    }
    f = law->M * u;
    if (fabs(f) <= law->F_max) {    /* the common case; false for NaN too */
        law->status = 0u;
        return f;
    }
    if (!MW_FINITE(f)) {            /* NaN/inf input, or overflow inside */
        law->status = MW_LAW_FAULT;
        return 0.0;
    }
    law->status = MW_LAW_SATURATED;
    law->saturations++;
    return f > 0.0 ? law->F_max : -law->F_max;
}

/* Latched fault (0 N) or first sample (prime at it); kept out of line so the
 * fast path needs no stack frame. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static double law_slow(mw_law *law, double x)
{
    if (law->status & MW_LAW_FAULT)
        return 0.0;
    if (!MW_FINITE(x)) {
        law->status = MW_LAW_FAULT;
        return 0.0;
    }
    mw_law_reset(law, x);
    return law_fast(law, law->h.n, x);
}

MW_API double mw_law_step(mw_law *law, double xq_m)
{
    if (law->status > MW_LAW_SATURATED)
        return law_slow(law, xq_m);
    return law_fast(law, law->h.n, xq_m);
}

/* A batch runs on a local copy of the state with n fixed per case, so the
 * sections unroll and the state stays in registers (the output cannot alias
 * a local); the arithmetic is law_fast's, hence bit-identical to the steps. */
#define RUN_CASE(N) \
    case N: \
        for (; i < len; ) { \
            force_n[i] = law_fast(&s, N, xq_m[i]); \
            i++; \
            if (s.status > MW_LAW_SATURATED) \
                break; \
        } \
        break;

MW_API int mw_law_run(mw_law *law, const double *xq_m, double *force_n, size_t len)
{
    size_t i = 0;
    while (i < len) {
        mw_law s;
        if (law->status > MW_LAW_SATURATED) {
            force_n[i] = law_slow(law, xq_m[i]);
            i++;
            continue;
        }
        s = *law;
        switch (s.h.n) {
            RUN_CASE(0) RUN_CASE(1) RUN_CASE(2) RUN_CASE(3) RUN_CASE(4)
            RUN_CASE(5) RUN_CASE(6) RUN_CASE(7) RUN_CASE(8)
            default:                /* not an initialised law: fail safe */
                s.status = MW_LAW_FAULT;
                break;
        }
        *law = s;
    }
    return (law->status & MW_LAW_FAULT) ? MW_EFAULT : MW_OK;
}

MW_API int mw_law_set_M(mw_law *law, double M_kg, mw_param_error *err)
{
    int rc = mw__check_range(err, "M", "kg", M_kg, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        law->M = M_kg;
    return rc;
}

MW_API unsigned mw_law_status(const mw_law *law)
{
    return law->status;
}

MW_API unsigned long long mw_law_saturations(const mw_law *law)
{
    return law->saturations;
}
