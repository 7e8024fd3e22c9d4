/* SPDX-License-Identifier: BSD-3-Clause */
/* law.c: direct virtual-mass force law F = M H(z)^n D(z) x_q, eq. (4) of the
 * M-Width paper, H(z)^n the cascade of eq. (3) or any filter of filter.h (the
 * inline kernels of filter_step.h), with ZOH left to the caller (the value is
 * held for one T); with a wall K + B (1 - z^-1)/T added, or the indirect
 * renderer (virtual coupling to a proxy mass) in its place (law.h).
 * x_q [m], M [kg], F [N]. Saturation at +-F_max; non-finite -> 0 N latched. */
#include <stdint.h>
#include <string.h>
#include "mwidth/law.h"
#include "blocks.h"
#include "filter_step.h"
#include "internal.h"

/* The renderer in the status word, above the MW_LAW_* bits (mw_law_status
 * masks it): a law that is not the mass law alone fails the one compare
 * `status > MW_LAW_SATURATED` of the mass law's fast path, so that path is
 * unchanged, and the renderer's own cases test it against their own bits. */
#define LAW_WALL   0x100u   /* direct with K or B */
#define LAW_PROXY  0x200u   /* indirect */
#define LAW_REST   0x400u   /* indirect: |F_c| was tiny, law_slow checks the proxy's rest */
#define LAW_BITS   (MW_LAW_SATURATED | MW_LAW_FAULT | MW_LAW_UNPRIMED)

MW_API void mw_renderer_default(mw_renderer *r)
{
    memset(r, 0, sizeof *r);
    r->kind = MW_RENDERER_DIRECT;
    r->Mp = 1.0;
    r->Kc = 1000.0;
}

/* the ranges of a renderer's fields (renderer.h), as scalars: the law's
 * check needs no mw_renderer copy on a small controller's stack */
static int renderer_fields(int kind, double K, double B, double M, double Mp, double Kc, double Bc,
                           mw_param_error *err)
{
    int rc;
    if (kind == MW_RENDERER_DIRECT) {
        rc = mw__check_range(err, "K", "N/m", K, -MW_GAIN_MAX, MW_GAIN_MAX, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "B", "N*s/m", B, -MW_GAIN_MAX, MW_GAIN_MAX, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
        return rc;
    }
    if (kind != MW_RENDERER_INDIRECT)
        return mw__param_fail(err, "kind", "must be MW_RENDERER_DIRECT (0) or MW_RENDERER_INDIRECT (1)",
                              (double)kind);
    rc = mw__check_range(err, "Mp", "kg", Mp, 0.0, MW_M_ABS_MAX, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "Kc", "N/m", Kc, 0.0, MW_GAIN_MAX, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "Bc", "N*s/m", Bc, 0.0, MW_GAIN_MAX, 0, 0);
    return rc;
}

MW_API int mw_renderer_check(const mw_renderer *r, mw_param_error *err)
{
    return renderer_fields((int)r->kind, r->K, r->B, r->M, r->Mp, r->Kc, r->Bc, err);
}

MW_API void mw_law_renderer(const mw_law_config *cfg, mw_renderer *r)
{
    memset(r, 0, sizeof *r);
    r->kind = cfg->renderer;
    r->K = cfg->K;
    r->B = cfg->B;
    r->M = cfg->M;
    r->Mp = cfg->Mp;
    r->Kc = cfg->Kc;
    r->Bc = cfg->Bc;
}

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

/* The ranges of law.h; the cascade's n and cut-off in today's order and
 * words, a given filter through mw_filter_resolve. */
static int check(const mw_law_config *cfg, mw_filter *f, mw_param_error *err)
{
    double w0;
    int rc = mw__check_range(err, "M", "kg", cfg->M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK && cfg->filter.T == 0.0) {
        rc = mw__check_range(err, "n", "", (double)cfg->n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
        if (rc == MW_OK)   /* the law wants a cut-off even for n = 0 */
            rc = mw_cutoff_w0(cfg->f0, cfg->w0, cfg->T, &w0, err);
    }
    if (rc == MW_OK)
        rc = mw_filter_resolve(f, &cfg->filter, cfg->n, cfg->f0, cfg->w0, cfg->T, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_max", "N", cfg->F_max, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK && cfg->renderer != MW_RENDERER_DIRECT && cfg->renderer != MW_RENDERER_INDIRECT)
        rc = mw__param_fail(err, "renderer", "must be MW_RENDERER_DIRECT (0) or MW_RENDERER_INDIRECT (1)",
                            (double)cfg->renderer);
    if (rc == MW_OK)     /* the renderer's own fields, named as the config names them */
        rc = renderer_fields((int)cfg->renderer, cfg->K, cfg->B, cfg->M, cfg->Mp, cfg->Kc, cfg->Bc, err);
    return rc;
}

MW_API int mw_law_config_check(const mw_law_config *cfg, mw_param_error *err)
{
    mw_filter f;
    return check(cfg, &f, err);
}

/* An upper bound of ||g||_1, g the impulse response of the stable row
 * 1/(1 + a1 z^-1 + a2 z^-2), from its coefficients alone (no sqrt): real
 * poles of one sign, g = g1 * g2 is of one sign and ||g||_1 = 1/A(+-1) =
 * 1/(1 - |a1| + a2); complex ones r e^{+-j th}, |g[k]| <= (k+1) r^k, so
 * ||g||_1 <= 1/(1-r)^2 <= 4/(1 - a2)^2 (a2 = r^2); real ones of opposite signs,
 * ||g||_1 <= ||g1||_1 ||g2||_1 = 1/((1 - |r1|)(1 - |r2|)) = 1/(1 - a2 - sqrt(d)),
 * d = a1^2 - 4 a2 = (|r1| + |r2|)^2 <= (1 - a2)^2, and 1 - a2 - sqrt(d) >=
 * ((1 - a2)^2 - d)/(2 (1 - a2)) = A(1) A(-1)/(2 (1 - a2)). Doubled against the
 * rounding of the small denominators (>= 1e-12 for |p| <= 1 - 1e-6); 0 if a
 * denominator is not positive (no flush then). */
static double row_l1_bound(double a1, double a2)
{
    double d = a1 * a1 - 4.0 * a2, den;
    if (d < 0.0)
        den = 0.25 * (1.0 - a2) * (1.0 - a2);
    else if (a2 >= 0.0)
        den = mw__filter_sum3(1.0, -fabs(a1), a2);
    else
        den = mw__filter_sum3(1.0, a1, a2) * mw__filter_sum3(1.0, -a1, a2) / (2.0 * (1.0 - a2));
    return den > 0.0 ? 2.0 / den : 0.0;
}

/* The flush threshold of each state entry (law.h): the cascade's n outputs
 * MW_LAW_FLUSH_ACC each, as always; row i's z1 z2 eps / (2 ns G_i H_i), G_i
 * >= ||g_i||_1 and H_i >= ||h_{i+1} ... h_last||_1, so that a flush drops at
 * most eps = MW_LAW_FLUSH_ACC of filter output for ever. */
static void flush_thresholds(mw_law *law)
{
    int i, j, m = law->cascade ? law->count : 2 * law->count;
    for (i = 0; i < 2 * MW_FILTER_MAX_SECTIONS; i++)
        law->flush[i] = i < m && law->cascade ? MW_LAW_FLUSH_ACC : 0.0;
    if (law->cascade)
        return;
    for (i = 0; i < law->count; i++) {
        double G = row_l1_bound(law->f.sos[i][4], law->f.sos[i][5]), H = 1.0, t;
        for (j = i + 1; j < law->count; j++) {
            const double *c = law->f.sos[j];
            H *= (fabs(c[0]) + fabs(c[1]) + fabs(c[2])) * row_l1_bound(c[4], c[5]);
        }
        t = MW_LAW_FLUSH_ACC / (2.0 * law->count * G * H);
        law->flush[2 * i] = law->flush[2 * i + 1] = (G > 0.0 && H > 0.0 && MW_FINITE(t)) ? t : 0.0;
    }
}

MW_API int mw_law_init(mw_law *law, const mw_law_config *cfg, mw_param_error *err)
{
    /* the filter straight into the law (no 248-byte copy on a small stack) */
    int rc = check(cfg, &law->f, err);
    if (rc == MW_OK)
        rc = mw_diff2_init(&law->d, cfg->T, err);
    if (rc != MW_OK)
        return rc;
    law->cascade = law->f.kind == MW_FILTER_CASCADE;
    law->count = law->cascade ? law->f.order : law->f.n_sections;
    mw_filter_reset(&law->f, &law->s, 0.0);
    flush_thresholds(law);
    law->M = cfg->M;
    law->F_max = cfg->F_max;
    law->K = cfg->K;
    law->B_T = cfg->B / cfg->T;
    law->Kc = cfg->Kc;
    law->Bc = cfg->Bc;
    law->T = cfg->T;
    law->inv_T = 1.0 / cfg->T;
    law->T_Mp = cfg->renderer == MW_RENDERER_INDIRECT ? cfg->T / cfg->Mp : 0.0;
    law->x0 = law->xp = law->vp = 0.0;
    law->mode = cfg->renderer == MW_RENDERER_INDIRECT ? LAW_PROXY
              : (cfg->K != 0.0 || cfg->B != 0.0 ? LAW_WALL : 0u);
    law->saturations = 0;
    law->status = law->mode | MW_LAW_UNPRIMED;
    return MW_OK;
}

MW_API void mw_law_reset(mw_law *law, double x0_m)
{
    mw_diff2_reset(&law->d, x0_m);
    mw_filter_reset(&law->f, &law->s, 0.0);   /* at rest: zero acceleration everywhere */
    law->x0 = law->xp = x0_m;                 /* the wall's rest position; the proxy at rest there */
    law->vp = 0.0;
    law->status = law->mode | (MW_FINITE(x0_m) ? 0u : MW_LAW_UNPRIMED);
}

/* At rest the filter state decays geometrically (factor a per sample) into
 * subnormal numbers and sticks at +-4.9e-324 (a > 0.5 rounds back up), where
 * every multiply takes the processor's slow path. Once every state entry (m
 * of them: the cascade's n outputs, or z1 z2 of each row) is below its
 * threshold (MW_LAW_FLUSH_ACC for the cascade) the whole state is set to
 * exact 0 (law.h says why those thresholds and what it drops). Reached only
 * through 0 < |output| <
 * MW_LAW_FLUSH_ACC: a branch that is false while moving and false again once
 * flushed (a zero state with zero input stays exactly 0), and off the
 * recurrence's dependency chain; nothing else changes, so the forces are
 * bit-identical whenever nothing is flushed. Returns the output to use, u
 * or 0 if flushed. */
static inline double law_flush(mw_filter_state *s, const double *below, int m, double u)
{
    int i;
    for (i = 0; i < m; i++)
        if (!(fabs(s->s[i]) < below[i]))
            return u;
    for (i = 0; i < m; i++)
        s->s[i] = 0.0;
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
 * (so the two are bit-identical): the renderer (mode: 0 the mass law of eq.
 * 4, LAW_WALL with K + B, LAW_PROXY the indirect one) on a primed, unfaulted
 * law. */
/* always inlined: with a constant (mode, cascade, n) per case of mw_law_run
 * the sections unroll; a call would keep them rolled and cost a frame */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline double law_fast(mw_law *law, unsigned mode, int cascade, int n, double x)
{
    double f;
    if (mode == LAW_PROXY) {
        /* renderer.h's discretisation: the coupling force, then the proxy
         * by semi-implicit Euler on it (unsaturated: law.h) */
        f = law->Kc * (x - law->xp) + law->Bc * ((x - law->d.x1) * law->inv_T - law->vp);
        law->d.x1 = x;
        law->vp += law->T_Mp * f;
        law->xp += law->T * law->vp;
        if (fabs(f) <= law->F_max) {
            /* 0 < |F_c| < MW_LAW_FLUSH_ACC: the proxy may be sinking into
             * subnormal numbers at rest; law_slow looks before the next
             * sample (a flag, not a flush here: a conditional write of the
             * state would keep it out of registers) */
            law->status = law_tiny(f) ? LAW_PROXY | LAW_REST : LAW_PROXY;
            return f;
        }
    } else {
        double x1 = law->d.x1, u = mw__diff2_step(&law->d, x);
        if (n > 0) {
            u = mw__filter_step_n(&law->f, &law->s, u, cascade, n);
            if (law_tiny(u))
                u = law_flush(&law->s, law->flush, cascade ? n : 2 * n, u);
        }
        f = law->M * u;
        if (mode == LAW_WALL)    /* K x_q + B (1 - z^-1)/T x_q + M H D x_q */
            f = (law->K * (x - law->x0) + law->B_T * (x - x1)) + f;
    }
    if (fabs(f) <= law->F_max) {    /* the common case; false for NaN too */
        law->status = mode;
        return f;
    }
    if (!MW_FINITE(f)) {            /* NaN/inf input, or overflow inside */
        law->status = mode | MW_LAW_FAULT;
        return 0.0;
    }
    law->status = mode | MW_LAW_SATURATED;
    law->saturations++;
    return f > 0.0 ? law->F_max : -law->F_max;
}

/* Latched fault (0 N), first sample (prime at it), or a renderer other than
 * the mass law; kept out of line so the mass law's fast path needs no stack
 * frame. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static double law_slow(mw_law *law, double x)
{
    if (law->status & MW_LAW_FAULT)
        return 0.0;
    if (!MW_FINITE(x)) {
        law->status = law->mode | MW_LAW_FAULT;
        return 0.0;
    }
    if (law->status & MW_LAW_UNPRIMED)
        mw_law_reset(law, x);
    /* the indirect renderer's rest (law.h): the proxy within MW_LAW_FLUSH_ACC
     * [m, m/s] of rest at the last x_q is put exactly at rest there */
    if ((law->status & LAW_REST) && fabs(law->d.x1 - law->xp) < MW_LAW_FLUSH_ACC
        && fabs(law->vp) < MW_LAW_FLUSH_ACC) {
        law->xp = law->d.x1;
        law->vp = 0.0;
    }
    if (law->mode == LAW_PROXY)
        return law_fast(law, LAW_PROXY, 0, 0, x);
    if (law->mode == LAW_WALL)
        return law_fast(law, LAW_WALL, law->cascade, law->count, x);
    return law_fast(law, 0u, law->cascade, law->count, x);
}

MW_API double mw_law_step(mw_law *law, double xq_m)
{
    if (law->status > MW_LAW_SATURATED)
        return law_slow(law, xq_m);
    return law_fast(law, 0u, law->cascade, law->count, xq_m);
}

/* A batch runs on a local copy of the state with the renderer, the filter's
 * class and section count fixed per case (C: the cascade of n first-order
 * sections, S: n rows of direct form II transposed; W: the same with the
 * wall K + B; P: the indirect renderer), so the sections unroll and the
 * state stays in registers (the output cannot alias a local); the arithmetic
 * is law_fast's, hence bit-identical to the steps. A case leaves on a fault
 * (status above its own bits | MW_LAW_SATURATED). */
#define RUN_CASE(KEY, MODE, CASCADE, N) \
    case KEY: \
        for (; i < len; ) { \
            force_n[i] = law_fast(&s, MODE, CASCADE, N, xq_m[i]); \
            i++; \
            if (s.status > ((MODE) | MW_LAW_SATURATED)) \
                break; \
        } \
        break;
#define C(N) RUN_CASE(N, 0u, 1, N)
#define S(N) RUN_CASE(16 + N, 0u, 0, N)
#define WC(N) RUN_CASE(32 + N, LAW_WALL, 1, N)
#define WS(N) RUN_CASE(48 + N, LAW_WALL, 0, N)

MW_API int mw_law_run(mw_law *law, const double *xq_m, double *force_n, size_t len)
{
    size_t i = 0;
    while (i < len) {
        mw_law s;
        if (law->status & (MW_LAW_FAULT | MW_LAW_UNPRIMED | LAW_REST)) {
            force_n[i] = law_slow(law, xq_m[i]);
            i++;
            continue;
        }
        s = *law;
        switch (s.mode == LAW_PROXY ? 64 : (s.mode == LAW_WALL ? 32 : 0) + (s.cascade ? 0 : 16) + s.count) {
            C(0) C(1) C(2) C(3) C(4) C(5) C(6) C(7) C(8)
            S(1) S(2) S(3) S(4)
            WC(0) WC(1) WC(2) WC(3) WC(4) WC(5) WC(6) WC(7) WC(8)
            WS(1) WS(2) WS(3) WS(4)
            RUN_CASE(64, LAW_PROXY, 0, 0)
            default:                /* not an initialised law: fail safe */
                s.status = s.mode | MW_LAW_FAULT;
                break;
        }
        *law = s;
    }
    return (law->status & MW_LAW_FAULT) ? MW_EFAULT : MW_OK;
}
#undef C
#undef S
#undef WC
#undef WS
#undef RUN_CASE

MW_API int mw_law_set_M(mw_law *law, double M_kg, mw_param_error *err)
{
    int rc = mw__check_range(err, "M", "kg", M_kg, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        law->M = M_kg;
    return rc;
}

/* what an energy observer must not count as generated (monitor.h): the
 * indirect renderer's coupling spring and proxy mass hold energy wherever
 * the device is; the wall's spring holds 1/2 K (x - x0)^2 (K < 0: negative) */
MW_API double mw_law_stored_energy(const mw_law *law)
{
    double e;
    if (law->status & (MW_LAW_UNPRIMED | MW_LAW_FAULT))
        return 0.0;
    if (law->mode == LAW_PROXY) {
        e = law->d.x1 - law->xp;
        return 0.5 * law->Kc * e * e + 0.5 * (law->T / law->T_Mp) * law->vp * law->vp;
    }
    e = law->d.x1 - law->x0;
    return 0.5 * law->K * e * e;
}

MW_API unsigned mw_law_status(const mw_law *law)
{
    return law->status & LAW_BITS;
}

MW_API unsigned long long mw_law_saturations(const mw_law *law)
{
    return law->saturations;
}
