/* SPDX-License-Identifier: BSD-3-Clause */
/* filter.h: the low-pass filter of the control path as one value, mw_filter.
 * The paper (eq. 4) uses n identical first-order sections H(z)^n (eq. 3) "to
 * simplify the analysis"; eqs. 21 and 37 hold for any stable low-pass, so the
 * filter is a kind, an order and a cut-off, designed once into normalised
 * second-order sections (SOS, a0 = 1):
 *
 *   MW_FILTER_CASCADE  n identical H(z) = (1 - a) z/(z - a), a = exp(-w0 T)
 *                      (eq. 3), n = 0..8 (n = 0: unity, as the law allows);
 *   MW_FILTER_BUTTER   the digital Butterworth low-pass of scipy.signal.butter
 *                      (N, f0, fs=1/T, output='sos'): analog poles
 *                      -exp(j pi m/(2N)), bilinear transform pre-warped at f0;
 *   MW_FILTER_BESSEL   as scipy.signal.bessel(N, f0, norm='phase', fs=1/T,
 *                      output='sos'): the roots of the reverse Bessel
 *                      polynomial scaled by a0^(-1/N) (a0 its constant term),
 *                      bilinear transform pre-warped at f0;
 *   MW_FILTER_SOS      user-given sections (mw_filter_init_sos).
 * butter and bessel: order 1..8, unit DC gain, N zeros at z = -1, sections
 * paired and ordered as scipy's zpk2sos(pairing='nearest') does (the poles
 * closest to the unit circle last, the overall gain in the first section; an
 * odd order's real pole is a first-order row b2 = a2 = 0).
 *
 * Units: f0 [Hz], w0 [rad/s], T [s]; the cut-off as in mw_law_config: exactly
 * one of f0 / w0 non-zero, 1e-4/T <= w0 < pi/T. The per-sample step never
 * allocates and never calls libm; the state is caller memory (mw_filter_state)
 * and a filter is a plain value: copy it, keep it in static storage. */
#ifndef MWIDTH_FILTER_H
#define MWIDTH_FILTER_H

#include <stddef.h>
#include "mwidth/errors.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum mw_filter_kind {
    MW_FILTER_CASCADE = 0,   /* the paper's n first-order sections, eq. (3) */
    MW_FILTER_BUTTER  = 1,   /* Butterworth, bilinear pre-warped at f0 */
    MW_FILTER_BESSEL  = 2,   /* Bessel, phase-normalised, bilinear pre-warped at f0 */
    MW_FILTER_SOS     = 3    /* user-given second-order sections */
} mw_filter_kind;

#define MW_FILTER_KIND_COUNT   4
#define MW_FILTER_MAX_ORDER    8
#define MW_FILTER_MAX_SECTIONS 4     /* order 8 = 4 biquads */
/* A section's poles must satisfy |p| <= MW_FILTER_RADIUS_MAX: a pole closer to
 * the unit circle than 1e-6 has a time constant above 1e6 samples, beyond any
 * cut-off the law accepts (the slowest designed pole, Butterworth order 8 at
 * w0 T = 1e-4, has |p| = 1 - 2e-5). */
#define MW_FILTER_RADIUS_MAX   (1.0 - 1e-6)
/* A user SOS must have DC gain 1 within MW_FILTER_DC_TOL, widened by the
 * gain change that rounding the given coefficients to double can cause,
 * u = 2^-52 sum over rows of sum|c|/|sum c| of numerator and denominator
 * (1e-8 for a biquad at w0 T = 1e-4, where 1 + a1 + a2 = O((w0 T)^2); 3.6e-7
 * for Butterworth and Bessel order 8 there); u > 1e-6 is refused as an
 * ill-conditioned DC gain (rows that cancel at z = 1). */
#define MW_FILTER_DC_TOL       1e-9
/* Coefficients given to d < 17 significant digits (d: the most digits any
 * given coefficient's shortest decimal form has, as Python's repr prints it;
 * numpy prints 8 or 9) are each read as rounded by up to rho = 0.5 10^(1-d) of
 * their value. mw_filter_init_sos then accepts a DC gain g off 1 by up to the
 * change that rounding can cause, prod(1 + x_i) / prod(1 - y_i) - 1 with x_i,
 * y_i = rho sum|c| / |sum c| of row i's numerator, denominator, and divides
 * row 0's numerator by g (unit DC gain); a bound above MW_FILTER_DC_ROUND_MAX
 * (too few digits to know the gain to 0.1 %) allows nothing beyond
 * MW_FILTER_DC_TOL. */
#define MW_FILTER_DC_ROUND_MAX 1e-3

typedef struct mw_filter {
    /* read-only after mw_filter_init*(): */
    mw_filter_kind kind;
    int    order;        /* degree of numerator and denominator in z^-1 */
    double w0;           /* cut-off [rad/s]; 0 for MW_FILTER_SOS */
    double T;            /* sample period [s] */
    int    n_sections;   /* rows of sos in use: ceil(order/2) (cascade: pairs of sections) */
    double sos[MW_FILTER_MAX_SECTIONS][6];  /* b0 b1 b2 1 a1 a2 per row, product DC gain 1 */
    double a, b;         /* cascade: pole a = exp(-w0 T), gain b = 1 - a = -expm1(-w0 T); else 0 */
    double radius;       /* max |pole| over all sections (0 for order 0) */
} mw_filter;

/* Per-sample state, caller memory. Cascade: s[i] = y_i[k-1] of section i;
 * sections: s[2i], s[2i+1] = the direct-form-II-transposed z1, z2 of row i. */
typedef struct mw_filter_state {
    double s[2 * MW_FILTER_MAX_SECTIONS];
} mw_filter_state;

/** Designs a cascade (order 0..8, eq. 3), Butterworth or Bessel (order 1..8) low-pass.
 * @param f        the filter to fill (caller memory; plain data, read-only afterwards)
 * @param kind     MW_FILTER_CASCADE, MW_FILTER_BUTTER or MW_FILTER_BESSEL
 * @param order    filter order: 0..8 for the cascade, 1..8 otherwise [1]
 * @param f0_hz    cut-off f0 [Hz], or 0 to give w0 (exactly one of the two non-zero)
 * @param w0_rad_s cut-off w0 [rad/s], 1e-4/T <= w0 < pi/T, or 0 to give f0
 * @param T_s      sample period T [s], 1e-6..1
 * @param err      receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming "kind", "order", "T", "f0" or "w0" (also for a
 *         cut-off so close to Nyquist, w0 T > pi - ~1e-6, that a pole of the design
 *         leaves |p| <= MW_FILTER_RADIUS_MAX); MW_ENOCONV
 *         if the Bessel roots did not converge (not seen for orders 1..8) */
int mw_filter_init(mw_filter *f, mw_filter_kind kind, int order, double f0_hz,
                   double w0_rad_s, double T_s, mw_param_error *err);
/** A filter from user-given second-order sections (scipy's output='sos' as it is).
 * Rows sos[6 i + 0..5] = b0 b1 b2 a0 a1 a2, each divided by its a0. The order is the
 * degree in z^-1 of the product, max(sum of the rows' numerator degrees, sum
 * of their denominator degrees), in 1..8: zpk2sos's odd orders put a pole and
 * a zero at the origin in different rows. Refused with MW_EINVAL and
 *   "sos[i]", naming the section: a non-finite coefficient (named b0 .. a2),
 *     a0 = 0 or a coefficient that overflows divided by a0; a pole
 *     outside |p| <= MW_FILTER_RADIUS_MAX (unstable); a zero at z = 1 (DC
 *     gain 0); the product of |b0| + |b1| + |b2| over rows 0..i above 1e100
 *     (the signal would overflow inside the filter);
 *   "sos": the product's DC gain not 1, or ill-conditioned (MW_FILTER_DC_TOL):
 *     not a low-pass of unit gain. A gain off 1 by no more than rounding the
 *     coefficients to the digits given explains is normalised instead: row 0's
 *     b0 b1 b2 divided by it (MW_FILTER_DC_ROUND_MAX); the caller that reports
 *     it compares the filter's row 0 with the given one;
 *   "n_sections", "T", "order" for those ranges.
 * @param f           the filter to fill (caller memory; plain data, read-only afterwards)
 * @param sos         n_sections rows of 6 coefficients [1] (caller memory, read only)
 * @param n_sections  the number of rows, 1..4
 * @param T_s         sample period T [s], 1e-6..1
 * @param err         receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field as above */
int mw_filter_init_sos(mw_filter *f, const double *sos, int n_sections, double T_s,
                       mw_param_error *err);
/** Checks a filter embedded in a configuration: it must be exactly what
 * mw_filter_init*() builds from its own kind, order, w0, T (and rows, for MW_FILTER_SOS).
 * @param f    the filter (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_filter_check(const mw_filter *f, mw_param_error *err);
/** Checks that a filter is runnable, without redesigning it (no libm but
 * exp/expm1: the embeddable core's check, which mw_filter_check implies):
 * kind, T, order and n_sections consistent; the cascade's a, b exactly
 * exp(-w0 T), -expm1(-w0 T) and its rows and radius its own; any other kind
 * a = b = 0, every row finite with a0 = 1 and both poles in |p| <= R =
 * MW_FILTER_RADIUS_MAX (|a2| <= R^2, R |a1| <= R^2 + a2: the stability
 * triangle scaled by R), no zero at z = 1, the product's DC gain 1 within
 * MW_FILTER_DC_TOL and its degree the order, radius in [0, R]. A
 * Butterworth or Bessel filter whose rows were edited passes if they still
 * are a stable unit-gain low-pass: its rows are what is run.
 * @param f    the filter (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming "kind", "T", "order", "w0", "n_sections",
 *         "a", "b", "radius", "sos" or "sos[i]" */
int mw_filter_validate(const mw_filter *f, mw_param_error *err);
/** The filter a configuration means (mw_law_config, mw_loop): the given one
 * if it is set (given->T != 0: then it must pass mw_filter_validate, its T
 * must equal T_s and n, f0, w0 must all be 0, so that nothing is silently
 * ignored; a refused field is named as mw_filter_validate names it); otherwise the
 * paper's cascade of n sections at f0 / w0 (eq. 3), n = 0..8, bit-identical
 * to mw_lowpass_init's pole and gain (a given filter with T = 0 must be all
 * zero). Core-safe: part of the embeddable core (no design, libm exp/expm1
 * only); a caller that needs the filter to be its own design adds
 * mw_filter_check.
 * @param out       receives the filter (caller memory)
 * @param given     the configured filter, all zero for none (caller memory, read only; may be NULL)
 * @param n         number of cascade sections 0..8 [1], or 0 with a given filter
 * @param f0_hz     cascade cut-off [Hz], or 0 (see mw_cutoff_w0)
 * @param w0_rad_s  cascade cut-off [rad/s], or 0 (see mw_cutoff_w0)
 * @param T_s       sample period of the configuration [s]
 * @param err       receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming "n", "f0", "w0", "T", "filter.T" or the
 *         filter's field (mw_filter_validate: "sos[i]", "sos", "order", ...) */
int mw_filter_resolve(mw_filter *out, const mw_filter *given, int n, double f0_hz,
                      double w0_rad_s, double T_s, mw_param_error *err);
/** The name of a filter kind.
 * @param kind  an mw_filter_kind value
 * @return "cascade", "butter", "bessel" or "sos" (static storage); NULL for anything else */
const char *mw_filter_kind_name(int kind);

/** The state of the steady output for a constant input (u0 = 0: all zero).
 * @param f   the filter (caller memory, read only)
 * @param s   the state to set (caller memory)
 * @param u0  the constant input [unit of the signal] */
void   mw_filter_reset(const mw_filter *f, mw_filter_state *s, double u0);
/** One sample. Cascade: y_i = a y_i[k-1] + (1 - a) y_{i-1}, bit-identical to
 * mw_lowpass_step and the law; sections: direct form II transposed in the
 * arithmetic order of scipy.signal.sosfilt. No allocation.
 * @param f  the filter (caller memory, read only)
 * @param s  its state (caller memory, updated)
 * @param u  the input sample [unit of the signal]
 * @return the output sample [unit of the signal] */
double mw_filter_step(const mw_filter *f, mw_filter_state *s, double u);
/** The step loop over a block (in place allowed).
 * @param f    the filter (caller memory, read only)
 * @param s    its state (caller memory, updated)
 * @param u    len input samples [unit of the signal] (caller memory, read only)
 * @param y    len output samples [unit of the signal] (caller memory; may be u)
 * @param len  the number of samples */
void   mw_filter_run(const mw_filter *f, mw_filter_state *s, const double *u, double *y,
                     size_t len);
/** The frequency response H(e^{j w T}).
 * @param f    the filter (caller memory, read only)
 * @param w    len angular frequencies [rad/s], finite (caller memory, read only)
 * @param re   len real parts [1] (caller memory)
 * @param im   len imaginary parts [1] (caller memory)
 * @param len  the number of frequencies
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming "w" for a non-finite frequency */
int    mw_filter_response(const mw_filter *f, const double *w, double *re, double *im,
                          size_t len, mw_param_error *err);
/** H at any complex z (H(z) = num(z^-1)/den(z^-1)), e.g. a pole of the loop.
 * @param f     the filter (caller memory, read only)
 * @param z_re  real part of z [1]
 * @param z_im  imaginary part of z [1]
 * @param h_re  receives the real part of H(z) [1] (caller memory)
 * @param h_im  receives the imaginary part of H(z) [1] (caller memory) */
void   mw_filter_eval_z(const mw_filter *f, double z_re, double z_im, double *h_re,
                        double *h_im);
/** The rational polynomials: H = sum num_k z^-k / sum den_k z^-k, den[0] = 1.
 * @param f    the filter (caller memory, read only)
 * @param num  receives num[0..order] (caller memory of MW_FILTER_MAX_ORDER + 1 doubles)
 * @param den  receives den[0..order] (caller memory of MW_FILTER_MAX_ORDER + 1 doubles)
 * @return the order */
int    mw_filter_polynomials(const mw_filter *f, double *num, double *den);
/** The response to a unit impulse from rest.
 * @param f    the filter (caller memory, read only)
 * @param h    receives h[k], k < len [1] (caller memory of len doubles)
 * @param len  the number of samples */
void   mw_filter_impulse(const mw_filter *f, double *h, size_t len);
/** The largest pole magnitude: |h[k]| decays as O(k^(order-1) radius^k).
 * @param f  the filter (caller memory, read only)
 * @return max |pole| [1], below 1 (0 for order 0) */
double mw_filter_pole_radius(const mw_filter *f);

#ifdef __cplusplus
}
#endif
#endif
