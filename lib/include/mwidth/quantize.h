/* SPDX-License-Identifier: BSD-3-Clause */
/* quantize.h: encoder quantization x_q = delta * floor(x / delta).
 *
 * Units: x, x_q and delta in metres (delta = encoder resolution [m/count]).
 *
 * Why floor: an incremental encoder reports the integer count of lines passed,
 * i.e. it truncates towards -infinity; floor() is what the hardware does.
 * Floor is the odd (mid-rise) quantizer  delta*(floor(x/delta) + 1/2)  minus a
 * constant delta/2. That constant is annihilated by D(z), whose double zero at
 * z = 1 removes any offset, so for the force law floor behaves exactly like the
 * odd quantizer whose describing function is eq. (26),
 *     N(A) = 2/(pi A) + 4/(pi A^2) sum_{l=1}^{floor A} sqrt(A^2 - l^2),
 * A in quantization intervals, switching points at the integers. Likewise the
 * floor error x_q - x lies in (-delta, 0], but after removing the offset it is
 * within +-delta/2, which is the bound eqs. (34)-(37) use. */
#ifndef MWIDTH_QUANTIZE_H
#define MWIDTH_QUANTIZE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The quantized position x_q = delta*floor(x/delta).
 * @param x_m      position x [m], finite
 * @param delta_m  encoder resolution delta [m/count], finite and > 0
 * @param xq_m     receives x_q [m] (caller memory, 1 double)
 * @return MW_OK, or MW_EINVAL (delta not finite and > 0, x not finite), or
 *         MW_ERANGE (|x/delta| does not fit in int32 counts, or counts*delta
 *         overflows) */
int mw_quantize(double x_m, double delta_m, double *xq_m);

/** The encoder count floor(x/delta).
 * @param x_m      position x [m], finite
 * @param delta_m  encoder resolution delta [m/count], finite and > 0
 * @param counts   receives the count (caller memory, 1 int32_t)
 * @return MW_OK, or the errors of mw_quantize() */
int mw_quantize_counts(double x_m, double delta_m, int32_t *counts);

/** Batch form: xq[i] = delta*floor(x[i]/delta), i < len.
 * @param x_m        positions [m] (caller memory, len doubles, read only)
 * @param xq_m       receives the quantized positions [m] (caller memory, len
 *                   doubles); on error nothing past the first bad element is written
 * @param len        number of elements
 * @param delta_m    encoder resolution delta [m/count], finite and > 0
 * @param bad_index  receives the index of the first bad element on error
 *                   (caller memory; may be NULL)
 * @return MW_OK, or the errors of mw_quantize() for the first bad element */
int mw_quantize_array(const double *x_m, double *xq_m, size_t len,
                      double delta_m, size_t *bad_index);

#ifdef __cplusplus
}
#endif
#endif
