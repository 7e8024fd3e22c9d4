/* SPDX-License-Identifier: BSD-3-Clause */
/* gen_vectors.c: writes the core test vectors (stdout, a C source that the
 * target program embeds) from the host build of the same law: encoder
 * positions, the host's quantized positions, forces and status bits of
 * mw_law_step, and the host's filter poles. Cases: n = 0..4 with several
 * cut-offs and M of both signs (force limit out of reach, so that every
 * rounding shows), saturation of both signs, resets (at rest and
 * with a kick), a NaN fault latched then cleared, the w0 form of the cut-off,
 * a cut-off near Nyquist and positions either side of zero (the floor of
 * negative counts); and the law with Butterworth and Bessel filters (the
 * design, not in the core, from build/libmwidth.a); and the n-axis law at
 * n = m = 3 with a Jacobian that changes every sample, saturation and a NaN
 * on one joint. Built by lib/core.mk. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mwidth/law.h"
#include "mwidth/law_n.h"
#include "mwidth/quantize.h"
#include "vectors.h"

#define MAX_SAMPLES 20000
#define MAX_CASES   64

static uint64_t bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

typedef struct spec {
    int n;
    int kind, order;   /* kind >= 0: the law with that mw_filter at f0 (n = 0) */
    double M, f0, w0, T, F_max, delta;
    int len;
    double offset, amp, fast;   /* x(t) = offset + amp sin(2 pi 1.3 t) + fast sin(2 pi 37 t + 0.4) [m] */
    int reset_at, kick_at, nan_at;   /* sample indices (-1: none) */
    int renderer;                    /* law.h's renderer; 0 with K = B = 0: the mass law */
    double K, B, Mp, Kc, Bc;
} spec;

static emb_case cases[MAX_CASES];
static uint64_t x_b[MAX_SAMPLES], xq_b[MAX_SAMPLES], f_b[MAX_SAMPLES], r0_b[MAX_SAMPLES];
static unsigned char op[MAX_SAMPLES], status[MAX_SAMPLES];
static int ncases, nsamples;

#define N3_SAMPLES 600
static uint64_t n3_J[N3_SAMPLES * 9], n3_q[N3_SAMPLES * 3], n3_tau[N3_SAMPLES * 3];
static unsigned char n3_status[N3_SAMPLES];

/* the n-axis law on three joints: q_j a quantized sum of two sinusoids, J
 * near a Phantom-like 0.2 m/rad diagonal, changing every sample */
static int add_n3(emb_n3_case *c)
{
    mw_law_config cfg;
    mw_law ch[3];
    mw_law_n law;
    double M = 0.4, f0 = 30.0, T = 1e-3, F_max = 20.0, delta = 1.4e-4;
    int i, j, k;
    mw_law_config_default(&cfg);
    cfg.M = M; cfg.n = 2; cfg.f0 = f0; cfg.T = T; cfg.F_max = F_max;
    if (mw_law_n_init(&law, ch, 3, 3, &cfg, NULL) != MW_OK)
        return -1;
    c->M = bits(M); c->f0 = bits(f0); c->T = bits(T); c->F_max = bits(F_max); c->n = 2;
    c->nan_at = 400; c->nan_joint = 1;
    for (i = 0; i < N3_SAMPLES; i++) {
        double J[9], q[3], tau[3], t = i * T;
        for (k = 0; k < 9; k++)
            J[k] = (k % 4 == 0 ? 0.2 : 0.0) + 0.05 * sin(0.9 * k + 3.0 * t);
        for (j = 0; j < 3; j++) {
            double v = (j - 1) * 0.3 + 0.2 * sin(2.0 * 3.14159265358979 * (1.1 + j) * t)
                     + 0.01 * sin(2.0 * 3.14159265358979 * 31.0 * t + j);
            if (i > 150 && i < 170)
                v += 0.05 * (i - 150);           /* a fast move: saturates */
            if (mw_quantize(v, delta, &q[j]) != MW_OK)
                return -1;
        }
        if (i == c->nan_at)
            q[c->nan_joint] = NAN;
        for (k = 0; k < 9; k++)
            n3_J[i * 9 + k] = bits(J[k]);
        for (j = 0; j < 3; j++)
            n3_q[i * 3 + j] = bits(q[j]);
        n3_status[i] = (unsigned char)mw_law_n_step(&law, J, q, NULL, tau);
        for (j = 0; j < 3; j++)
            n3_tau[i * 3 + j] = bits(tau[j]);
    }
    return 0;
}

static void array_n(const char *type, const char *name, const uint64_t *v, const unsigned char *u, int len)
{
    int i;
    printf("static const %s %s[%d] = {", type, name, len);
    for (i = 0; i < len; i++) {
        if (i % 4 == 0)
            printf("\n   ");
        if (v)
            printf(" 0x%016llxu,", (unsigned long long)v[i]);
        else
            printf(" %u,", u[i]);
    }
    printf("\n};\n");
}

static int add(const spec *s)
{
    mw_law_config cfg;
    mw_law law;
    mw_param_error err;
    int i, rc;
    emb_case *c = &cases[ncases];

    if (ncases == MAX_CASES || nsamples + s->len > MAX_SAMPLES)
        return -1;
    mw_law_config_default(&cfg);
    cfg.M = s->M; cfg.n = s->n; cfg.f0 = s->f0; cfg.w0 = s->w0; cfg.T = s->T;
    cfg.F_max = s->F_max;
    cfg.renderer = (mw_renderer_kind)s->renderer;
    cfg.K = s->K; cfg.B = s->B; cfg.Mp = s->Mp; cfg.Kc = s->Kc; cfg.Bc = s->Bc;
    c->renderer = s->renderer;
    c->K = bits(s->K); c->B = bits(s->B); c->Mp = bits(s->Mp); c->Kc = bits(s->Kc); c->Bc = bits(s->Bc);
    c->kind = -1;
    if (s->kind >= 0) {
        int r, j;
        if (mw_filter_init(&cfg.filter, (mw_filter_kind)s->kind, s->order, s->f0, 0.0, s->T, &err) != MW_OK)
            return -1;
        cfg.n = 0; cfg.f0 = 0.0;
        c->kind = s->kind; c->order = cfg.filter.order; c->n_sections = cfg.filter.n_sections;
        c->fw0 = bits(cfg.filter.w0); c->radius = bits(cfg.filter.radius);
        for (r = 0; r < 4; r++)
            for (j = 0; j < 6; j++)
                c->sos[r][j] = bits(cfg.filter.sos[r][j]);
    }
    rc = mw_law_init(&law, &cfg, &err);
    if (rc != MW_OK) {
        fprintf(stderr, "gen_vectors: case %d: bad %s\n", ncases, err.field ? err.field : "?");
        return -1;
    }
    c->M = bits(s->M); c->f0 = bits(s->f0); c->w0 = bits(s->w0); c->T = bits(s->T);
    c->F_max = bits(s->F_max); c->delta = bits(s->delta);
    c->a = bits(law.f.a); c->b = bits(law.f.b);
    c->n = s->n; c->first = nsamples; c->len = s->len;
    for (i = 0; i < s->len; i++) {
        int k = nsamples + i;
        double t = i * s->T, xq;
        double x = s->offset + s->amp * sin(2.0 * 3.14159265358979 * 1.3 * t)
                 + s->fast * sin(2.0 * 3.14159265358979 * 37.0 * t + 0.4);
        if (mw_quantize(x, s->delta, &xq) != MW_OK)
            return -1;
        op[k] = 0; r0_b[k] = 0;
        if (i == s->reset_at || i == s->kick_at) {
            double r0 = (i == s->kick_at) ? xq + 10.0 * s->delta : xq;
            op[k] |= EMB_OP_RESET;
            r0_b[k] = bits(r0);
            mw_law_reset(&law, r0);
        }
        if (i == s->nan_at) {
            op[k] |= EMB_OP_NAN;
            xq = NAN;
        }
        x_b[k] = bits(x);
        xq_b[k] = bits(xq);
        f_b[k] = bits(mw_law_step(&law, xq));
        status[k] = (unsigned char)mw_law_status(&law);
    }
    c->saturations = mw_law_saturations(&law);
    nsamples += s->len;
    ncases++;
    return 0;
}

static void array(const char *type, const char *name, const uint64_t *v, const unsigned char *u)
{
    int i;
    printf("static const %s %s[%d] = {", type, name, nsamples);
    for (i = 0; i < nsamples; i++) {
        if (i % 4 == 0)
            printf("\n   ");
        if (v)
            printf(" 0x%016llxu,", (unsigned long long)v[i]);
        else
            printf(" %u,", u[i]);
    }
    printf("\n};\n");
}

int main(void)
{
    static const double f0M[][2] = { {25.0, 0.2}, {100.0, -0.05}, {7.5, 2.0}, {60.0, -0.8} };
    spec s;
    emb_n3_case n3;
    int n, j, i;

    for (n = 0; n <= 4; n++)
        for (j = 0; j < 4; j++) {
            spec t = { 0, -1, 0, 0, 0, 0, 1e-3, 1e4, 52.5e-6, 400, 0.1, 0.02, 0.003, -1, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
            t.n = n; t.f0 = f0M[j][0]; t.M = f0M[j][1];
            if (j == 3)
                t.offset = 0.0;       /* crosses zero: negative counts */
            if (add(&t))
                return 1;
        }
    /* saturation of both signs at the peaks of a fast motion (~2.7 kN unclipped) */
    s = (spec){ 2, -1, 0, 5.0, 30.0, 0, 1e-3, 800.0, 52.5e-6, 500, 0.0, 0.03, 0.01, -1, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    s.M = -5.0; s.n = 1;
    if (add(&s))
        return 1;
    /* reset at rest, then a reset 10 counts away (a kick) */
    s = (spec){ 3, -1, 0, -0.3, 50.0, 0, 1e-3, 1e4, 52.5e-6, 400, 0.05, 0.02, 0.002, 100, 250, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    /* NaN latches a fault (0 N) until the reset */
    s = (spec){ 2, -1, 0, 1.0, 25.0, 0, 1e-3, 1e4, 52.5e-6, 400, 0.05, 0.02, 0.002, 200, -1, 150, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    /* cut-off as w0, 5 kHz sampling, fine encoder */
    s = (spec){ 4, -1, 0, 0.7, 0.0, 1000.0, 2e-4, 1e4, 1e-6, 600, -0.01, 0.005, 0.0005, 0, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    /* cut-off near Nyquist, negative mass, the largest M */
    s = (spec){ 1, -1, 0, -1.5, 400.0, 0, 1e-3, 1e4, 52.5e-6, 300, 0.0, 0.02, 0.001, -1, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    s = (spec){ 4, -1, 0, 1000.0, 20.0, 0, 1e-3, 1e6, 52.5e-6, 300, 0.3, 0.02, 0.001, -1, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;

    /* any filter (law.h): Butterworth and Bessel designed here, the rows run
     * on the target (which validates them in mw_law_init: core-safe) */
    {
        static const int kinds[][2] = { {MW_FILTER_BUTTER, 2}, {MW_FILTER_BUTTER, 5},
                                        {MW_FILTER_BESSEL, 4}, {MW_FILTER_BESSEL, 8} };
        for (j = 0; j < 4; j++) {
            s = (spec){ 0, kinds[j][0], kinds[j][1], 0.4 - 0.3 * j, 20.0 + 15.0 * j, 0, 1e-3, 1e4,
                        52.5e-6, 400, 0.02, 0.02, 0.003, j == 1 ? 200 : -1, j == 2 ? 250 : -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
            if (add(&s))
                return 1;
        }
        /* saturation of both signs with sections */
        s = (spec){ 0, MW_FILTER_BUTTER, 3, 5.0, 30.0, 0, 1e-3, 800.0, 52.5e-6, 500, 0.0, 0.03, 0.01,
                    -1, -1, -1, 0, 0.0, 0.0, 0.0, 0.0, 0.0 };
        if (add(&s))
            return 1;
    }

    /* the renderers (law.h): a wall K + B with the mass term (reset, kick,
     * saturation), and the indirect virtual coupling (reset, a NaN fault) */
    s = (spec){ 2, -1, 0, 0.1, 25.0, 0, 1e-3, 5.0, 52.5e-6, 500, 0.01, 0.02, 0.003, 100, 300, -1,
                0, 400.0, 1.5, 0.0, 0.0, 0.0 };
    if (add(&s))
        return 1;
    s = (spec){ 2, -1, 0, 0.0, 25.0, 0, 1e-3, 3.0, 52.5e-6, 500, -0.01, 0.02, 0.003, 100, 300, 400,
                1, 0.0, 0.0, 0.02, 800.0, 0.3 };
    if (add(&s))
        return 1;

    printf("/* generated by tests/embedded/gen_vectors.c on the host: do not edit */\n");
    printf("#include \"vectors.h\"\n#define EMB_NCASES %d\n#define EMB_NSAMPLES %d\n", ncases, nsamples);
    printf("static const emb_case emb_cases[EMB_NCASES] = {\n");
    for (i = 0; i < ncases; i++) {
        const emb_case *c = &cases[i];
        int r, j2;
        printf("    { 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu,\n"
               "      0x%016llxu, 0x%016llxu, %d, %d, %d, %d, 0x%016llxu, 0x%016llxu, {",
               (unsigned long long)c->M, (unsigned long long)c->f0, (unsigned long long)c->w0,
               (unsigned long long)c->T, (unsigned long long)c->F_max, (unsigned long long)c->delta,
               (unsigned long long)c->a, (unsigned long long)c->b, c->n, c->kind, c->order,
               c->n_sections, (unsigned long long)c->fw0, (unsigned long long)c->radius);
        for (r = 0; r < 4; r++) {
            printf("%s{", r ? ", " : "");
            for (j2 = 0; j2 < 6; j2++)
                printf("%s0x%016llxu", j2 ? ", " : "", (unsigned long long)c->sos[r][j2]);
            printf("}");
        }
        printf("},\n      %d, %d, %lluu, %d, 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu },\n",
               c->first, c->len, c->saturations, c->renderer, (unsigned long long)c->K,
               (unsigned long long)c->B, (unsigned long long)c->Mp, (unsigned long long)c->Kc,
               (unsigned long long)c->Bc);
    }
    printf("};\n");
    array("uint64_t", "emb_x", x_b, NULL);
    array("uint64_t", "emb_xq", xq_b, NULL);
    array("uint64_t", "emb_f", f_b, NULL);
    array("uint64_t", "emb_r0", r0_b, NULL);
    array("unsigned char", "emb_op", NULL, op);
    array("unsigned char", "emb_status", NULL, status);

    if (add_n3(&n3))
        return 1;
    printf("#define EMB_N3_SAMPLES %d\n", N3_SAMPLES);
    printf("static const emb_n3_case emb_n3 = { 0x%016llxu, 0x%016llxu, 0x%016llxu, 0x%016llxu, %d, %d, %d };\n",
           (unsigned long long)n3.M, (unsigned long long)n3.f0, (unsigned long long)n3.T,
           (unsigned long long)n3.F_max, n3.n, n3.nan_at, n3.nan_joint);
    array_n("uint64_t", "emb_n3_J", n3_J, NULL, N3_SAMPLES * 9);
    array_n("uint64_t", "emb_n3_q", n3_q, NULL, N3_SAMPLES * 3);
    array_n("uint64_t", "emb_n3_tau", n3_tau, NULL, N3_SAMPLES * 3);
    array_n("unsigned char", "emb_n3_status", NULL, n3_status, N3_SAMPLES);
    return 0;
}
