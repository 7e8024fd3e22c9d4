/* SPDX-License-Identifier: BSD-3-Clause */
/* vectors.h: the layout of the core test vectors that gen_vectors.c writes on
 * the host (as C arrays, every double as its IEEE-754 bit pattern so no
 * decimal conversion can differ) and that the target program replays. */
#ifndef MW_EMB_VECTORS_H
#define MW_EMB_VECTORS_H

#include <stdint.h>

/* one law configuration and its stretch of samples [first, first + len) */
typedef struct emb_case {
    uint64_t M, f0, w0, T, F_max, delta;   /* law config and encoder step [m] */
    uint64_t a, b;                         /* the host's filter pole and gain */
    int n;
    int kind, order, n_sections;           /* a given filter (filter.h); kind -1: none (the cascade of n) */
    uint64_t fw0, radius, sos[4][6];       /* its w0 [rad/s], pole radius, rows, as the host designed them */
    int first, len;
    unsigned long long saturations;        /* host count at the end of the case */
    int renderer;                          /* mw_renderer_kind (law.h) */
    uint64_t K, B, Mp, Kc, Bc;             /* its fields [N/m, N*s/m, kg, N/m, N*s/m] */
} emb_case;

/* the n-axis law (law_n.h), n = m = 3: one law configuration on every
 * channel, a Jacobian per sample (row-major 3 x 3) and the quantized joints;
 * the host's torques and status (emb_n3_* arrays, EMB_N3_SAMPLES long) */
typedef struct emb_n3_case {
    uint64_t M, f0, T, F_max;              /* law config [kg, Hz, s, N] */
    int n;                                 /* cascade sections */
    int nan_at, nan_joint;                 /* a NaN joint reading at that sample (-1: none) */
} emb_n3_case;

/* per-sample operations before the step */
#define EMB_OP_RESET 0x1u   /* mw_law_reset(law, emb_r0[i]) */
#define EMB_OP_NAN   0x2u   /* feed NaN instead of the quantized position */

#endif
