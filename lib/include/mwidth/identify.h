/* SPDX-License-Identifier: BSD-3-Clause */
/* identify.h: time-domain identification of mass, damping and Coulomb
 * friction, Sec. VII-C of the M-Width paper:
 *     f(t) = m x''(t) + b x'(t) + c sgn(x'(t))                  (eq. 41 plus friction)
 * by the l2 objective (eq. 42: least squares, LAPACKE dgels QR) or the l1
 * objective (eq. 43: iteratively reweighted least squares), from an external
 * force f [N] held over each sample (ZOH, as simulate.h writes it) and the
 * position x [m] sampled every T [s]. As in the paper, x' and x'' come from
 * numerical differentiation of a zero-phase (forward-backward) low-pass
 * smoothed position; the force and the friction regressor go through the same
 * zero-phase filter so the linear relation is kept. Central differences at t_k
 * average x'' over [t_{k-1}, t_{k+1}] with triangle weights, so the ZOH force
 * is aligned as (f[k-1] + f[k]) / 2 (MW_ID_FORCE_ZOH, the default: a force
 * commanded and held, as the simulator's F_e). A force sensor read at the
 * sample instants (f[k] = f(t_k), MW_ID_FORCE_INSTANT) needs no such shift:
 * there f[k] is used as it is. Fitting such data as ZOH shifts the force half
 * a sample late: on chirps 0.1 -> 5..20 Hz of 0.3-1 N (Phantom) c comes out
 * 1-20 % high and b up to 10 % low (tests/test_identify_sampling.py).
 * Rows with |x'| < v_min are dropped:
 * there the body may stick and the friction force is not c sgn(x').
 *
 * Also: the CSV reader behind `mwidth identify FILE.csv`, which parses a
 * memory buffer (no NUL needed) and is fuzzed.
 * Analysis code: it allocates its scratch memory (never on the 1 kHz path). */
#ifndef MWIDTH_IDENTIFY_H
#define MWIDTH_IDENTIFY_H

#include <stddef.h>
#include "mwidth/errors.h"

#ifdef __cplusplus
extern "C" {
#endif

/* the objective of the fit */
typedef enum mw_id_objective {
    MW_ID_L1 = 1,              /* eq. (43): sum of absolute values */
    MW_ID_L2 = 2               /* eq. (42): sum of squares */
} mw_id_objective;

/* how the force record was sampled */
typedef enum mw_id_force_sampling {
    MW_ID_FORCE_ZOH = 0,       /* f[k] held over [t_k, t_k+1) (commanded force) */
    MW_ID_FORCE_INSTANT = 1    /* f[k] = f(t_k) (a force sensor sampled at t_k) */
} mw_id_force_sampling;

typedef struct mw_ident_config {
    double T;          /* sample period [s], 1e-6..1 */
    mw_id_objective objective; /* MW_ID_L2 or MW_ID_L1 */
    int    friction;   /* 1: fit c too; 0: eq. (41) as in the paper (m, b only) */
    double f_smooth;   /* zero-phase 2nd-order Butterworth (filter.h) cut-off [Hz] in
                        * [1e-4/(2 pi T), 1/(2T)), or 0: none */
    double v_min;      /* drop rows with |x'| < v_min [m/s] >= 0 */
    int    max_iter;   /* l1 IRLS iterations, 1..10000 */
    double tol;        /* l1 IRLS stop: relative parameter change, > 0 */
    double c_known;    /* friction = 0 only: a known Coulomb friction [N] >= 0 whose
                        * c_known sgn(x') is subtracted from f first (e.g. the open-loop
                        * estimate, when fitting eq. 41 to a closed loop); default 0 */
    mw_id_force_sampling force_sampling; /* MW_ID_FORCE_ZOH (default) or MW_ID_FORCE_INSTANT, see above */
} mw_ident_config;

typedef struct mw_ident_result {
    double m, b, c;        /* [kg], [N*s/m], [N] (c = 0 when not fitted) */
    double residual_rms;   /* rms of f - m x'' - b x' - c sgn x' over the rows used [N] */
    size_t rows;           /* rows used in the fit */
    int    iterations;     /* IRLS iterations (1 for l2) */
} mw_ident_result;

/** Fills the default configuration: T = 1 ms, l2, friction = 1, f_smooth = 0
 * (none), v_min = 0, 200 iterations, tol 1e-10, c_known = 0,
 * force_sampling = MW_ID_FORCE_ZOH.
 * @param cfg  the configuration to fill (caller memory) */
void mw_ident_config_default(mw_ident_config *cfg);
/** Checks a configuration against the ranges of mw_ident_config's fields.
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int  mw_ident_config_check(const mw_ident_config *cfg, mw_param_error *err);
/** Fits m, b (and c) to a record by the objective of eq. (42) or (43).
 * @param cfg  the configuration (caller memory, read only)
 * @param f    external force f[k] [N] (caller memory, n doubles, read only)
 * @param x    position x[k] [m] (caller memory, n doubles, read only)
 * @param n    number of samples
 * @param res  receives m [kg], b [N*s/m], c [N], the residual [N] and the
 *             counts (caller memory)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL (config, non-finite data, or fewer usable rows
 *         than 3x the unknowns: err->field "x"); MW_ENOMEM (scratch memory);
 *         MW_ENOCONV (l1 did not reach tol in max_iter: the last iterate is
 *         still in *res); MW_ERANGE (rank-deficient regressors, e.g. no motion) */
int  mw_identify(const mw_ident_config *cfg, const double *f, const double *x, size_t n,
                 mw_ident_result *res, mw_param_error *err);

/** Parses a CSV record (t, force, x) from a memory buffer.
 * Lines separated by \n (or \r\n); '#' starts a comment line; blank lines
 * are skipped; fields separated by ',' (spaces around a number allowed). The
 * first data line may be a header naming columns: "t", "x" and the force as
 * "F_e" (or "f", "F", "F_ext"); other columns are ignored. Without a header
 * the columns are t, F_e, x. At most 64 columns; a field is at most 63 chars.
 * @param buf       the text (caller memory, len chars, no NUL needed, read only)
 * @param len       length of buf [chars]
 * @param t         receives time t [s] (caller memory, cap doubles; NULL with cap = 0)
 * @param f         receives force F_e [N] (caller memory, cap doubles; NULL with cap = 0)
 * @param x         receives position x [m] (caller memory, cap doubles; NULL with cap = 0)
 * @param cap       capacity of t, f, x [rows]; 0 just counts
 * @param rows      receives the number of data rows in the buffer (caller memory)
 * @param bad_line  receives the 1-based number of a malformed line (caller memory; may be NULL)
 * @return MW_OK; MW_ENOMEM if rows > cap (the first cap are written);
 *         MW_EPROTO for a malformed line (*bad_line): non-numeric or
 *         non-finite field, missing column, header without t/x/force */
int  mw_csv_parse(const char *buf, size_t len, double *t, double *f, double *x,
                  size_t cap, size_t *rows, size_t *bad_line);
/** The sample period (t[n-1] - t[0]) / (n - 1) of a time column, checked
 * uniform within 1e-6 relative to T + 1e-9 s.
 * @param t    times t[k] [s] (caller memory, n doubles, read only)
 * @param n    number of samples, >= 2
 * @param T_s  receives T [s] (caller memory, 1 double)
 * @return MW_OK, or MW_EINVAL (n < 2, non-finite ends, T not > 0, or not
 *         uniform; *T_s untouched) */
int  mw_sample_period(const double *t, size_t n, double *T_s);

#ifdef __cplusplus
}
#endif
#endif
