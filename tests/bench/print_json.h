/* SPDX-License-Identifier: BSD-3-Clause */
/* print_json.h: the one JSON helper of the C bench programs (law_timing.c,
 * filter_timing.c): a named list of numbers, as scripts/bench.py reads them. */
#ifndef MW_BENCH_PRINT_JSON_H
#define MW_BENCH_PRINT_JSON_H

#include <stdio.h>

/* "key": [v0, v1, ...] followed by ", " unless last */
static void print_list(const char *key, const double *v, int n, int last)
{
    int i;
    printf("\"%s\": [", key);
    for (i = 0; i < n; i++)
        printf("%s%.4f", i ? ", " : "", v[i]);
    printf("]%s", last ? "" : ", ");
}

#endif
