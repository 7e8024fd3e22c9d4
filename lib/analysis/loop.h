/* SPDX-License-Identifier: BSD-3-Clause */
/* loop.h: private. The loop transfer function Lbar = L / M of eqs. (15) and (22)
 * as a ratio of real polynomials (loop.c), evaluated on the stability boundary
 * and rooted as a characteristic polynomial (stability.c, passivity.c,
 * noise.c, accuracy.c). Fixed-size: degree <= MW_POLY_MAX_DEGREE. */
#ifndef MW_LOOP_H
#define MW_LOOP_H

#include <complex.h>
#include "mwidth/stability.h"

typedef struct mw__poly {
    int    deg;                              /* degree, -1 for the zero polynomial */
    double c[MW_POLY_MAX_DEGREE + 1];        /* c[j] multiplies x^j */
} mw__poly;

/* The discrete loop in the Cayley (bilinear) variable v = (z - 1)/(z + 1):
 * z = 1 is v = 0, the unit circle |z| = 1 is the imaginary axis v = j tan(wT/2)
 * and |z| < 1 is Re v < 0, so the poles near z = 1 (the plant's e^{-Bt T/Mt},
 * the filter's a = e^{-w0 T}) are small numbers computed without cancellation
 * (1 - a = -expm1(-w0 T), Phi - I from an expm1 of the plant matrix), and the
 * pole test and the phase crossovers (Im Lbar(j t) = 0, a real polynomial
 * in t^2) are exact statements in real arithmetic. Lbar(v) = gain * prod
 * fac[i](v)^pw[i]; num/den are the expanded product (gain in num). */
#define MW__VFAC_MAX 14   /* 6 for the cascade; 5 + 2 per row of sections */
typedef struct mw__vform {
    int      expanded;              /* 1: no factors, evaluate num/den as they are (renderer.c) */
    int      nf;
    double   fc[MW__VFAC_MAX][3];   /* factor fc[0] + fc[1] v + fc[2] v^2 */
    int      fdeg[MW__VFAC_MAX], pw[MW__VFAC_MAX];
    double   gain;
    mw__poly num, den;
} mw__vform;

typedef struct mw__loopfn {
    mw_model model;     /* MW_MODEL_DISCRETE: x = z; MW_MODEL_CONTINUOUS: x = u = s T */
    mw__poly num, den;  /* rational part of Lbar [1/kg]; den(x) != 0 on the boundary */
    double   kappa;     /* continuous: delay factor exp(-kappa u), kappa = 1/2 + k */
    double   T;         /* sample period [s] */
    double   Mt, Bt, K; /* m + me [kg], b + be [N*s/m], ke [N/m] */
    int      marginal;  /* open loop not strictly stable: b + be = 0 < ke */
    mw__vform v;        /* discrete: the same Lbar in v = (z - 1)/(z + 1) */
    mw_filter f;        /* the loop's filter (mw__loop_filter) */
    double   h_peak;    /* an upper bound of |H| on the boundary: 1 for cascade, butter
                         * and bessel (no peaking), ||h||_1 for user sections */
    double   pscale;    /* the scale of the varied parameter where the pole method
                         * searches (1e-4 .. 1e8 pscale): Mt [kg] for M */
    double   w_floor;   /* a lower bound of the crossing search [rad/s], or 0 */
} mw__loopfn;

/* The stable range around 0 of the gain p in den + p num of a built discrete
 * loop, by method MW_BOUNDS_DEFAULT / _CROSSINGS / _POLES (stability.c): what
 * mw_stability_bounds* compute for M, for any loop in this form. */
int mw__loop_bounds(const mw__loopfn *L, int method, mw_bounds *out);

/* the loop's filter: loop->filter or the cascade of n sections (mw_filter_resolve) */
int mw__loop_filter(const mw_loop *loop, mw_filter *f, mw_param_error *err);
/* an upper bound of ||h||_1 of a filter, to the relative accuracy rel_tol (norm.c) */
int mw__filter_l1(const mw_filter *f, double rel_tol, double *l1, mw_param_error *err);
/* eq. 11's right side per unit M at theta = w T in (0, pi] [1/s] (passivity.c) */
double mw__passivity_rm(const mw_filter *f, double T, int k, double th);
/* the certified l1 norm of a rational sum b_j z^-j / sum a_j z^-j (a_0 = 1,
 * degree N <= 8) on a unit impulse, as norm.h's sum (norm.c) */
int mw__rational_l1(const double *b, const double *a, int N, double rel_tol, double *l1,
                    double *tail);
/* validates dev, env, loop and model; builds Lbar with the exact cancellation */
int mw__loop_build(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                   mw_model model, mw__loopfn *L, mw_param_error *err);
/* the same; zform = 0 (discrete): only the v form (L->num, L->den unset),
 * all that the stability boundary needs */
int mw__loop_build_ex(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                      mw_model model, int zform, mw__loopfn *L, mw_param_error *err);
/* Lbar at the frequency w [rad/s] (z = e^{jwT} or s = jw) */
double complex mw__loop_eval(const mw__loopfn *L, double w);
/* the rational part at a complex point x (no delay factor) */
double complex mw__poly_eval(const mw__poly *p, double complex x);
/* the roots of den + M num (continuous: delay as a Pade approximant folded in
 * by mw__loop_build_pade) into re/im; returns the count or a negative code */
int mw__char_roots(const mw__poly *den, const mw__poly *num, double M,
                   double *re, double *im);
/* the continuous loop with the delay replaced by its [N/N] Pade approximant */
void mw__loop_pade(const mw__loopfn *L, int N, mw__loopfn *out);

/* The plant of a built loop in v: G(v) = T^2 (g0 + g1 v)(1 - v) / (v^(2-r) q(v)),
 * r = 2 (ke > 0), 1 (ke = 0 < b + be), 0 (both 0): the poles at z = 1 apart.
 * Returns the degree of q, or MW_ERANGE if the ZOH overflows. */
int mw__plant_v(const mw__loopfn *L, int r, double g[2], double q[3]);

/* Lbar in the v form at a complex point v (factored: no cancellation) */
double complex mw__vform_eval(const mw__vform *V, double complex v);

void mw__poly_set(mw__poly *p, int deg, const double *c);
void mw__poly_mul(mw__poly *p, const mw__poly *q);        /* p *= q */
void mw__poly_mul_lin(mw__poly *p, double a1, double a0); /* p *= (a1 x + a0) */
void mw__poly_scale(mw__poly *p, double s);

#endif
