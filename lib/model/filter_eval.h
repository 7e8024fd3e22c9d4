/* SPDX-License-Identifier: BSD-3-Clause */
/* filter_eval.h: private. The filter's H as complex arithmetic for the
 * analyses (filter.c), in the two forms the cascade's hand copies use today,
 * so that moving them onto mw_filter keeps their results to the bit:
 *   mw__filter_mul_zinv: v * H, H as b / (1 - a z^-1) per section (accuracy.c's
 *                        discrete control path);
 *   mw__filter_h_z:      H as b z / (z - a) per section (passivity.c's rhs).
 * Sections of the other kinds: (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2). */
#ifndef MW_FILTER_EVAL_H
#define MW_FILTER_EVAL_H

#include <complex.h>
#include "mwidth/filter.h"

double complex mw__filter_mul_zinv(const mw_filter *f, double complex v, double complex zinv);
double complex mw__filter_h_z(const mw_filter *f, double complex z);
/* v * H(s) of the continuous model, s [rad/s]: the cascade's (w0/(s + w0))^n
 * (eq. 8, accuracy.c's form to the bit), any other filter its rows at
 * v = s T/2 (the inverse of the design's bilinear transform, loop.c) */
/* One section row p0 + p1 z^-1 + p2 z^-2 (numerator or denominator) as a
 * polynomial cv[0] + cv[1] v + cv[2] v^2 in v = (z - 1)/(z + 1): with
 * z = (1 + v)/(1 - v), z^2 times the row is (p0 (1 + v)^2 + p1 (1 + v)(1 - v)
 * + p2 (1 - v)^2)/(1 - v)^2, and the (1 - v)^2 of a numerator row and its
 * denominator row cancel. A bilinear design (butter, bessel) comes back as
 * its analog prototype: its zeros at z = -1 are v = infinity, so a numerator
 * row is (4 b0, 0, 0) exactly. Returns the degree. */
int mw__filter_row_v(const double *p, double cv[3]);
double complex mw__filter_mul_s(const mw_filter *f, double complex v, double complex s);

#endif
