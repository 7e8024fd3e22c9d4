/* SPDX-License-Identifier: BSD-3-Clause */
/* internal.h: private to lib/. MW_API marks the only symbols libmwidth exports;
 * everything else is hidden by -fvisibility=hidden (see the Makefile). */
#ifndef MW_INTERNAL_H
#define MW_INTERNAL_H

#if defined(__GNUC__)
#define MW_API __attribute__((visibility("default")))
#else
#define MW_API
#endif

/* finite check that needs no <math.h> macro support beyond C99 */
#include <math.h>
#define MW_FINITE(x) (isfinite(x))

/* The embeddable core (lib/core.mk) is compiled -ffreestanding, which turns
 * off GCC's built-in libm functions: keep fabs, the one the per-sample path
 * uses, an instruction instead of a library call. No effect on hosted builds. */
#if defined(__GNUC__) && !__STDC_HOSTED__
#undef fabs
#define fabs(x) __builtin_fabs(x)
#endif

#endif

#include "mwidth/errors.h"

/* errors.c: fill *err (may be NULL) and return MW_EINVAL unless
 * v is finite and within lo..hi (open or closed at each end). */
int mw__check_range(mw_param_error *err, const char *field, const char *unit,
                    double v, double lo, double hi, int lo_open, int hi_open);
/* errors.c: fill *err with a free-text condition and return MW_EINVAL. */
int mw__param_fail(mw_param_error *err, const char *field, const char *why, double got);

/* expm.c: E = expm(X) for a 3x3 row-major X (scaling and squaring, Taylor);
 * shared by the loop model and the per-sample plant (plant.c). */
void mw__expm3(const double X[9], double E[9]);
/* expm(X) (minus_one = 0) or expm(X) - I (minus_one = 1), 3x3 row-major (expm.c):
 * MW_OK, or MW_ERANGE for a non-finite X or result */
int  mw__expm3_series(const double X[9], double F[9], int minus_one);

/* stability_grid.c: run fn(ctx, i) for i < count on a pool of POSIX threads
 * created and joined within the call (threads = 0: one per online CPU, k > 0:
 * at most k; never more than one per chunk_min elements), the caller's thread
 * one of them; elements handed out in chunks under a mutex. Returns MW_OK, or
 * the code of the lowest failing element (its index in *index; may be NULL),
 * or MW_ENOMEM. fn must be thread-safe (writes only its own element). */
#include <stddef.h>
typedef int (*mw__pool_fn)(void *ctx, size_t i);
int mw__pool_run(size_t count, int threads, size_t chunk_min, mw__pool_fn fn, void *ctx,
                 size_t *index, int *threads_used);

/* Parameter ranges shared by every block (SI units). */
#define MW_T_MIN      1e-6   /* s: 1 MHz sampling is the fastest we accept */
#define MW_T_MAX      1.0    /* s */
#define MW_M_ABS_MAX  1e3    /* kg: larger virtual masses are not physical on a back-drivable robot */
#define MW_GAIN_MAX   1e9    /* |K|, |B| [N/m, N*s/m]: beyond any haptic device */
#define MW_PI         3.14159265358979323846
#define MW_W0T_MIN    1e-4   /* w0 T: a cut-off this far below the sample rate
                              * (a = 1 - 1e-4) is hardly a filter, the l1 norm's
                              * impulse response would last ~n/(w0 T) samples
                              * (eq. 34) and any second difference of it loses
                              * (w0 T)^2 of its relative precision:
                              * w0 in [1e-4/T, pi/T) */
