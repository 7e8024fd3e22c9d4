/* SPDX-License-Identifier: BSD-3-Clause */
/* check.h: minimal C test helpers. CHECK_CLOSE prints got, want and tol. */
#ifndef MW_TEST_CHECK_H
#define MW_TEST_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_failed, check_passed;

#define CHECK(cond) do { \
    if (cond) { check_passed++; } else { check_failed++; \
        fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); } \
} while (0)

#define CHECK_CLOSE(got, want, tol) do { \
    double g_ = (got), w_ = (want), t_ = (tol); \
    if (fabs(g_ - w_) <= t_) { check_passed++; } else { check_failed++; \
        fprintf(stderr, "%s:%d: %s = %.17g, want %.17g +- %.3g\n", \
                __FILE__, __LINE__, #got, g_, w_, t_); } \
} while (0)

#define CHECK_EQ_INT(got, want) do { \
    long g_ = (long)(got), w_ = (long)(want); \
    if (g_ == w_) { check_passed++; } else { check_failed++; \
        fprintf(stderr, "%s:%d: %s = %ld, want %ld\n", __FILE__, __LINE__, #got, g_, w_); } \
} while (0)

/* prints the plain "N passed, N failed" line and gives the exit code */
static int check_report(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed ? 1 : 0;
}

#endif
