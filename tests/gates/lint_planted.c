/* SPDX-License-Identifier: BSD-3-Clause */
/* lint_planted.c: defects planted for tests/test_gates.py; `make lint
 * LINT_SRC=tests/gates/lint_planted.c` must fail on each:
 *   planted_index    writes a[4] of double a[4]        (cppcheck arrayIndexOutOfBounds)
 *   planted_uaf      uses a block after free() via another function, a path gcc
 *                    -fanalyzer follows across calls     (-Wanalyzer-use-after-free) */
#include <stdlib.h>

double planted_index(double x);
double planted_uaf(int n);

double planted_index(double x)
{
    double a[4];
    int i;
    for (i = 0; i <= 4; i++)
        a[i] = x * i;
    return a[0];
}

static void release(double *p)
{
    free(p);
}

double planted_uaf(int n)
{
    double *p = malloc(sizeof *p * 4), v;
    if (p == NULL)
        return 0.0;
    p[0] = n;
    release(p);
    v = p[0];
    return v;
}
