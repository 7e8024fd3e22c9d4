/* SPDX-License-Identifier: BSD-3-Clause */
/* timescale.h: how much slower than nominal this machine runs the tests now,
 * for the wall-clock deadlines of the tests that have them (an emulated
 * firmware watchdog, a USB transfer timeout, "within N ms" bounds). The
 * factor is the larger of
 *   - MW_TEST_TIME_SCALE from the environment: the gates set it for their
 *     instrumented builds (tests/gates.mk: ASan, valgrind), default 1;
 *   - the measured one: 1 + the worst lateness of 20 sleeps of 1 ms, in units
 *     of 2 ms. An idle machine wakes a thread within ~0.1 ms (factor ~1); a
 *     machine whose cores are all busy (stress-ng --cpu N, other builds) wakes
 *     it tens of milliseconds late, and every deadline of the test stretches
 *     by as much.
 * Measured again by each caller that wants the load of the moment (~20 ms).
 * Deadlines scale; counts, cycles and device time never do. */
#ifndef MW_TEST_TIMESCALE_H
#define MW_TEST_TIMESCALE_H

#include <stdlib.h>
#include <time.h>

static double mw_test_env_scale(void)
{
    const char *e = getenv("MW_TEST_TIME_SCALE");
    double v = e ? atof(e) : 1.0;
    return v >= 1.0 && v <= 1000.0 ? v : 1.0;
}

static double mw_test_time_scale(void)
{
    struct timespec a, b, ms = {0, 1000000};
    double worst = 0.0, m;
    int i;
    for (i = 0; i < 20; i++) {
        double late;
        clock_gettime(CLOCK_MONOTONIC, &a);
        nanosleep(&ms, NULL);
        clock_gettime(CLOCK_MONOTONIC, &b);
        late = (double)(b.tv_sec - a.tv_sec) * 1e3 + (double)(b.tv_nsec - a.tv_nsec) * 1e-6 - 1.0;
        if (late > worst)
            worst = late;
    }
    m = 1.0 + worst / 2.0;
    return m > mw_test_env_scale() ? m : mw_test_env_scale();
}

#endif
