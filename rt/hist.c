/* SPDX-License-Identifier: BSD-3-Clause */
/* hist.c: 1 us latency histogram (hist.h). mw_hist_add is O(1), no allocation. */
#include "hist.h"

#include <string.h>

void mw_hist_init(mw_hist *h, uint64_t *bins, int nbins)
{
    memset(h, 0, sizeof *h);
    h->bins = bins;
    h->nbins = nbins;
    memset(bins, 0, sizeof *bins * (size_t)nbins);
    h->min_ns = INT64_MAX;
    h->max_ns = INT64_MIN;
}

void mw_hist_add(mw_hist *h, int64_t latency_ns, uint64_t cycle)
{
    int64_t us = latency_ns < 0 ? 0 : latency_ns / 1000;
    if (latency_ns < h->min_ns)
        h->min_ns = latency_ns;
    if (latency_ns > h->max_ns)
        h->max_ns = latency_ns;
    h->sum_ns += (double)latency_ns;
    h->count++;
    if (us >= h->nbins) {
        if (h->overflow < MW_HIST_OVERFLOW_LOG)
            h->overflow_cycles[h->overflow] = cycle;
        h->overflow++;
    } else {
        h->bins[us]++;
    }
}

int mw_hist_percentile_us(const mw_hist *h, double q)
{
    uint64_t need, acc = 0;
    int i;
    if (h->count == 0)
        return 0;
    need = (uint64_t)(q * (double)h->count + 0.999999);
    if (need == 0)
        need = 1;
    for (i = 0; i < h->nbins; i++) {
        acc += h->bins[i];
        if (acc >= need)
            return i;
    }
    return -1;
}

double mw_hist_avg_us(const mw_hist *h)
{
    return h->count ? h->sum_ns / (double)h->count / 1000.0 : 0.0;
}

void mw_hist_print(const mw_hist *h, FILE *out, int rows)
{
    int i;
    uint64_t k;
    if (rows) {
        fprintf(out, "# Histogram\n");
        for (i = 0; i < h->nbins; i++)
            if (h->bins[i])
                fprintf(out, "%06d %06llu\n", i, (unsigned long long)h->bins[i]);
    }
    fprintf(out, "# Total: %09llu\n", (unsigned long long)h->count);
    if (h->count) {
        fprintf(out, "# Min Latencies: %05lld\n", (long long)(h->min_ns / 1000));
        fprintf(out, "# Avg Latencies: %05.0f\n", mw_hist_avg_us(h));
        fprintf(out, "# Max Latencies: %05lld\n", (long long)(h->max_ns / 1000));
    }
    fprintf(out, "# Percentiles (us): p50 %d p99 %d p99.9 %d (-1: in overflow)\n",
            mw_hist_percentile_us(h, 0.5), mw_hist_percentile_us(h, 0.99),
            mw_hist_percentile_us(h, 0.999));
    fprintf(out, "# Histogram Overflows: %05llu\n", (unsigned long long)h->overflow);
    fprintf(out, "# Histogram Overflow at cycle number:");
    for (k = 0; k < h->overflow && k < MW_HIST_OVERFLOW_LOG; k++)
        fprintf(out, " %llu", (unsigned long long)h->overflow_cycles[k]);
    if (h->overflow > MW_HIST_OVERFLOW_LOG)
        fprintf(out, " # %05llu others", (unsigned long long)(h->overflow - MW_HIST_OVERFLOW_LOG));
    fputc('\n', out);
}
