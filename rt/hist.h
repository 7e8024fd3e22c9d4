/* SPDX-License-Identifier: BSD-3-Clause */
/* hist.h: wake-up latency histogram with 1 us bins, as cyclictest reports it:
 * count, min/avg/max [us], percentiles, overflow count (samples at or beyond
 * the last bin) and the cycle numbers of the first overflows. The bins live in
 * caller memory (allocated and touched before the loop starts). */
#ifndef MW_RT_HIST_H
#define MW_RT_HIST_H

#include <stdint.h>
#include <stdio.h>

#define MW_HIST_OVERFLOW_LOG 16

typedef struct mw_hist {
    uint64_t *bins;       /* bins[i]: latencies in [i, i+1) us, i < nbins */
    int       nbins;
    uint64_t  count, overflow;
    int64_t   min_ns, max_ns;
    double    sum_ns;
    uint64_t  overflow_cycles[MW_HIST_OVERFLOW_LOG];  /* first overflow cycle numbers */
} mw_hist;

/* bins must hold nbins entries; zeroes them. */
void   mw_hist_init(mw_hist *h, uint64_t *bins, int nbins);
/* One sample [ns] at cycle number `cycle`. Negative latencies count in bin 0. */
void   mw_hist_add(mw_hist *h, int64_t latency_ns, uint64_t cycle);
/* Smallest L [us] with at least q*count samples below L+1 us (q in [0, 1]);
 * -1 when the percentile falls in the overflow. Bin resolution: the true
 * percentile lies in [L, L+1) us. */
int    mw_hist_percentile_us(const mw_hist *h, double q);
double mw_hist_avg_us(const mw_hist *h);
/* "# Histogram" rows of non-empty bins then the summary, cyclictest style. */
void   mw_hist_print(const mw_hist *h, FILE *out, int rows);

#endif
