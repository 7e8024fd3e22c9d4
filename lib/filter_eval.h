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

#endif
