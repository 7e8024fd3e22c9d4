/* SPDX-License-Identifier: BSD-3-Clause */
/* inject.c: a small correct program on the force law (eq. 4) that carries
 * test-only defects behind compile-time flags, so that tests/test_gates.py can
 * show each gate failing when it should (a gate that cannot fail is no gate):
 *   -DMW_TEST_INJECT_OOB   mw_law_run is given one element more than the heap
 *                          buffers hold: a read and a write out of bounds
 *   -DMW_TEST_INJECT_UB    signed int overflow (undefined behaviour)
 *   -DMW_TEST_INJECT_LEAK  a heap block is lost
 * Without flags: x = t^2 (acceleration 2 m/s^2) on a binary sample period,
 * where D(z) is exact; H(z)^n has unit DC gain, so after the transient
 * F = M * 2 m/s^2 = 1 N for M = 0.5 kg. */
#include <limits.h>
#include <stdlib.h>
#include "mwidth.h"
#include "check.h"

#define LEN 4096

int main(void)
{
    mw_law law;
    mw_law_config cfg;
    double *x = malloc(LEN * sizeof *x), *F = malloc(LEN * sizeof *F);
    size_t k, len = LEN;
    double T = 1.0 / 1024.0;
    if (x == NULL || F == NULL)
        return 2;
    mw_law_config_default(&cfg);
    cfg.M = 0.5; cfg.n = 2; cfg.f0 = 25.0; cfg.T = T; cfg.F_max = 10.0;
    CHECK_EQ_INT(mw_law_init(&law, &cfg, NULL), MW_OK);
    for (k = 0; k < LEN; k++) {
        double t = (double)k * T;
        x[k] = t * t;
    }
#ifdef MW_TEST_INJECT_OOB
    len = LEN + 1;
#endif
    CHECK_EQ_INT(mw_law_run(&law, x, F, len), MW_OK);
    CHECK_CLOSE(F[LEN - 1], 0.5 * 2.0, 1e-9);
    CHECK(mw_law_status(&law) == 0u);
#ifdef MW_TEST_INJECT_UB
    {
        volatile int big = INT_MAX;
        int sum = big + (int)(F[0] == 0.0);   /* F[0] = 0 N (primed): INT_MAX + 1 */
        CHECK(sum != 0);
    }
#endif
#ifdef MW_TEST_INJECT_LEAK
    {
        void *volatile lost = malloc(64);
        lost = NULL;
        (void)lost;
    }
#endif
    free(x);
    free(F);
    return check_report("inject");
}
