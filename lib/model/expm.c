/* SPDX-License-Identifier: BSD-3-Clause */
/* expm.c: the 3x3 matrix exponential of the ZOH plant (the [[A, B], [0, 0]] T
 * block of loop.c, eq. 9, and the per-sample plant of plant.c). Its own file
 * so that the simulator, which needs only this, does not pull the loop
 * analysis and its LAPACK into a program that links libmwidth.a (the
 * daemon's real-time process). */
#include <string.h>
#include "internal.h"

/* expm(X) (minus_one = 0) or expm(X) - I (minus_one = 1), 3x3, row-major:
 * scaling and squaring with a degree-18 Taylor series (||X/2^s||_1 <= 1/2 so
 * the truncation is below 1e-22). expm(X) - I is formed without I + F: the
 * series from the first power, and each squaring as (I + F)^2 - I = 2F + F^2.
 * For X = A T with small T the entries of F are O(T) and keep their relative
 * precision, where expm(X) - I would lose log10(1/T) digits (the poles near
 * z = 1). */
int mw__expm3_series(const double X[9], double F[9], int minus_one)
{
    double Y[9], P[9], Q[9], nrm = 0.0;
    int i, j, k, s = 0, t;
    for (j = 0; j < 3; j++) {
        double col = 0.0;
        for (i = 0; i < 3; i++)
            col += fabs(X[3 * i + j]);
        if (col > nrm)
            nrm = col;
    }
    if (!MW_FINITE(nrm))
        return MW_ERANGE;
    while (nrm > 0.5) {          /* at most ~1025 halvings for a finite norm */
        nrm *= 0.5;
        s++;
    }
    for (i = 0; i < 9; i++) {
        Y[i] = ldexp(X[i], -s);
        P[i] = minus_one ? Y[i] : ((i % 4 == 0) ? 1.0 : 0.0);
        F[i] = P[i];
    }
    for (t = minus_one ? 2 : 1; t <= 18; t++) {          /* P = Y^t / t! */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                double acc = 0.0;
                for (k = 0; k < 3; k++)
                    acc += P[3 * i + k] * Y[3 * k + j];
                Q[3 * i + j] = acc / (double)t;
            }
        for (i = 0; i < 9; i++) {
            P[i] = Q[i];
            F[i] += P[i];
        }
    }
    while (s-- > 0) {
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                double acc = minus_one ? 2.0 * F[3 * i + j] : 0.0;
                for (k = 0; k < 3; k++)
                    acc += F[3 * i + k] * F[3 * k + j];
                Q[3 * i + j] = acc;
            }
        memcpy(F, Q, sizeof Q);
    }
    for (i = 0; i < 9; i++)
        if (!MW_FINITE(F[i]))
            return MW_ERANGE;
    return MW_OK;
}

/* expm(X) for the per-sample plant (plant.c) */
void mw__expm3(const double X[9], double E[9])
{
    mw__expm3_series(X, E, 0);
}
