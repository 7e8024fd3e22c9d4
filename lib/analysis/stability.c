/* SPDX-License-Identifier: BSD-3-Clause */
/* stability.c: the stable range (M_min, M_max) of virtual mass [kg], eq. (21)
 * of the M-Width paper (GM[L] > 1 for L and -L), by two independent ways:
 *   b) crossings: Lbar(w) real at the phase crossovers w_i (eq. 20), each
 *      giving the critical gain M_i = -1/Lbar(w_i) (a closed-loop pole on the
 *      stability boundary exactly when M = M_i);
 *   a) poles: the roots of Den + M Num (eqs. 14, 22) by LAPACKE, the bound is
 *      where the pole radius (|z| = 1) or largest real part (Re s = 0) is
 *      reached, by bracketing and regula falsi in M.
 * The discrete model works in v = (z - 1)/(z + 1) (loop.h, mw__vform): the
 * poles near z = 1 keep their precision there, |z| = 1 is Re v = 0, and
 * way b is one eigenvalue problem instead of a frequency scan.
 * Units: M [kg], w [rad/s], T [s]. See stability.h. */
#include <float.h>
#include <string.h>
#include "loop.h"
#include "internal.h"

#define SCAN_POINTS 2048       /* log-spaced frequency points of the crossing scan */

static void bounds_unset(mw_bounds *b)
{
    b->M_min = -HUGE_VAL; b->M_max = HUGE_VAL;
    b->omega_star_neg = NAN; b->omega_star_pos = NAN;
}

static void bounds_marginal(mw_bounds *b)
{
    b->M_min = 0.0; b->M_max = 0.0;
    b->omega_star_neg = NAN; b->omega_star_pos = NAN;
}

/* ---- way b: real-axis crossings --------------------------------------- */

/* where crossings go: the bounds, and optionally a list of every crossing */
typedef struct xsink {
    mw_bounds *b;
    double *w, *M;
    int *dir, max, count, rec;   /* rec: list crossings (first max of them), count all */
} xsink;

/* sign of d Im Lbar / dw at w (central difference, 1e-6 relative) */
static int im_slope(const mw__loopfn *L, double w)
{
    double h = 1e-6 * w;
    double d = cimag(mw__loop_eval(L, w + h)) - cimag(mw__loop_eval(L, w - h));
    return d > 0.0 ? 1 : (d < 0.0 ? -1 : 0);
}

static void consider(xsink *k, const mw__loopfn *L, double w)
{
    mw_bounds *b = k->b;
    double complex v = mw__loop_eval(L, w);
    double re = creal(v), M;
    if (!(re != 0.0) || !MW_FINITE(re))
        return;
    M = -1.0 / re;
    if (k->rec && w > 0.0 && (L->model != MW_MODEL_DISCRETE || w < MW_PI / L->T)) {
        if (k->count < k->max) {
            k->w[k->count] = w;
            k->M[k->count] = M;
            k->dir[k->count] = im_slope(L, w);
        }
        k->count++;
    }
    if (M > 0.0 && M < b->M_max) {
        b->M_max = M; b->omega_star_pos = w;
    } else if (M < 0.0 && M > b->M_min) {
        b->M_min = M; b->omega_star_neg = w;
    }
}

/* the sign change of Im Lbar in [wa, wb] bisected to 1e-15 relative */
static double refine(const mw__loopfn *L, double wa, double fa, double wb)
{
    int it;
    for (it = 0; it < 200 && wb - wa > 1e-15 * wb; it++) {
        double wm = 0.5 * (wa + wb), fm = cimag(mw__loop_eval(L, wm));
        if (fm == 0.0)
            return wm;
        if ((fm > 0.0) == (fa > 0.0)) {
            wa = wm; fa = fm;
        } else {
            wb = wm;
        }
    }
    return 0.5 * (wa + wb);
}

static void scan_step(xsink *b, const mw__loopfn *L, double *wp, double *fp, double w)
{
    double f = cimag(mw__loop_eval(L, w));
    if (f == 0.0)
        consider(b, L, w);
    else if (*fp != 0.0 && (f > 0.0) != (*fp > 0.0))
        consider(b, L, refine(L, *wp, *fp, w));
    *wp = w; *fp = f;
}

static double lowest_frequency(const mw__loopfn *L)
{
    double w = 1e-6 / L->T;
    if (L->K > 0.0 && 0.01 * sqrt(L->K / L->Mt) < w)
        w = 0.01 * sqrt(L->K / L->Mt);
    if (L->Bt > 0.0 && 0.01 * L->Bt / L->Mt < w)
        w = 0.01 * L->Bt / L->Mt;
    if (L->w_floor > 0.0 && L->w_floor < w)
        w = L->w_floor;
    if (w < 1e-12 / L->T)
        w = 1e-12 / L->T;
    return w;
}

/* ---- way b, discrete: every phase crossover at once ---------------------
 * On the unit circle v = j t, t = tan(wT/2) in (0, inf). With C(v) =
 * num(v) den(-v), Im Lbar(jt) has the sign of Im C(jt) = t R(t^2),
 * R(s) = sum_i (-1)^i c_{2i+1} s^i: the crossovers are the positive real roots
 * s of R (one companion eigenvalue problem, degree <= 20). Each eigenvalue
 * with Re s > 0 and |Im s| <= |s|/4 (a close pair may come back as a complex
 * pair) seeds three points t (1 - h), t, t (1 + h); the sign changes of
 * Im Lbar(jt), evaluated on the factored form (mw__vform_eval, relative
 * accuracy a few eps at every t), bracket the crossovers, each solved by
 * Illinois regula falsi to 1e-15 relative in t. */

#define VX_MAXPTS (3 * MW_POLY_MAX_DEGREE + 4)

static double vim(const mw__vform *V, double t)
{
    double complex y = mw__vform_eval(V, I * t);
    double a = cabs(y);
    return a > 0.0 ? cimag(y) / a : 0.0;
}

static double vrefine(const mw__vform *V, double ta, double fa, double tb, double fb)
{
    int it, side = 0;
    for (it = 0; it < 200 && tb - ta > 1e-15 * tb; it++) {
        double tm = ta + (tb - ta) * fa / (fa - fb), fm;
        if (!(tm > ta && tm < tb) || it % 4 == 3)
            tm = 0.5 * (ta + tb);
        fm = vim(V, tm);
        if (fm == 0.0)
            return tm;
        if ((fm > 0.0) == (fa > 0.0)) {
            ta = tm; fa = fm;
            if (side == -1)
                fb *= 0.5;
            side = -1;
        } else {
            tb = tm; fb = fm;
            if (side == 1)
                fa *= 0.5;
            side = 1;
        }
    }
    return 0.5 * (ta + tb);
}

static void vconsider(xsink *k, const mw__loopfn *L, double complex y, double w, int dir, int listed)
{
    mw_bounds *b = k->b;
    double re = creal(y), M;
    if (!(re != 0.0) || !MW_FINITE(re))
        return;
    M = -1.0 / re;
    if (k->rec && listed) {
        if (k->count < k->max) {
            k->w[k->count] = w;
            k->M[k->count] = M;
            k->dir[k->count] = dir;
        }
        k->count++;
    }
    if (M > 0.0 && M < b->M_max) {
        b->M_max = M; b->omega_star_pos = w;
    } else if (M < 0.0 && M > b->M_min) {
        b->M_min = M; b->omega_star_neg = w;
    }
    (void)L;
}

static void vcrossings(const mw__loopfn *L, xsink *k)
{
    const mw__vform *V = &L->v;
    mw__poly dm, R, none;
    double re[MW_POLY_MAX_DEGREE], im[MW_POLY_MAX_DEGREE];
    double t[VX_MAXPTS], f[VX_MAXPTS];
    double tlo = tan(0.5 * lowest_frequency(L) * L->T), thi = 1e10;
    int i, j, nr, np = 0;
    bounds_unset(k->b);
    /* z = 1 (v = 0) and z = -1 (v = inf): Lbar real there, not listed */
    if (V->num.c[0] != 0.0)
        vconsider(k, L, V->num.c[0] / V->den.c[0], 0.0, 0, 0);
    if (V->num.deg == V->den.deg)
        vconsider(k, L, V->num.c[V->num.deg] / V->den.c[V->den.deg], MW_PI / L->T, 0, 0);
    dm = V->den;
    for (j = 1; j <= dm.deg; j += 2)
        dm.c[j] = -dm.c[j];
    {
        /* C = num(v) den(-v) has up to twice a loop degree: its own buffer;
         * R takes its odd coefficients, degree <= MW_POLY_MAX_DEGREE */
        double C[2 * MW_POLY_MAX_DEGREE + 1];
        int dc = V->num.deg + dm.deg;
        memset(C, 0, sizeof C);
        for (i = 0; i <= V->num.deg; i++)
            for (j = 0; j <= dm.deg; j++)
                C[i + j] += V->num.c[i] * dm.c[j];
        for (i = 0; 2 * i + 1 <= dc; i++)
            R.c[i] = (i % 2 ? -1.0 : 1.0) * C[2 * i + 1];
        R.deg = i - 1;
    }
    while (R.deg >= 0 && R.c[R.deg] == 0.0)
        R.deg--;
    none.deg = -1;
    t[np++] = tlo;
    t[np++] = thi;
    nr = R.deg > 0 ? mw__char_roots(&R, &none, 0.0, re, im) : 0;
    for (i = 0; i < nr; i++) {
        double as = hypot(re[i], im[i]), tc, h;
        if (!(re[i] > 0.0) || fabs(im[i]) > 0.25 * as)
            continue;
        tc = sqrt(re[i]);
        if (!(tc > tlo && tc < thi))
            continue;
        h = fabs(im[i]) / as;
        if (h < 1e-7)
            h = 1e-7;
        t[np++] = tc * (1.0 - h);
        t[np++] = tc;
        t[np++] = tc * (1.0 + h);
    }
    for (i = 1; i < np; i++) {                    /* insertion sort, np <= 64 */
        double x = t[i];
        for (j = i; j > 0 && t[j - 1] > x; j--)
            t[j] = t[j - 1];
        t[j] = x;
    }
    for (i = 0; i < np; i++)
        f[i] = vim(V, t[i]);
    for (i = 0; i + 1 < np; i++) {
        double tx;
        int dir;
        if (f[i] == 0.0 && i > 0 && t[i] > t[i - 1]) {
            dir = f[i + 1] > f[i - 1] ? 1 : -1;
            tx = t[i];
        } else if ((f[i] < 0.0 && f[i + 1] > 0.0) || (f[i] > 0.0 && f[i + 1] < 0.0)) {
            dir = f[i + 1] > 0.0 ? 1 : -1;
            tx = vrefine(V, t[i], f[i], t[i + 1], f[i + 1]);
        } else {
            continue;
        }
        vconsider(k, L, mw__vform_eval(V, I * tx), 2.0 * atan(tx) / L->T, dir, 1);
    }
}

static void crossings(const mw__loopfn *L, xsink *b)
{
    double wlo, wp, fp, ratio;
    int i;
    if (L->model == MW_MODEL_DISCRETE) {
        vcrossings(L, b);
        return;
    }
    wlo = lowest_frequency(L); wp = wlo;
    bounds_unset(b->b);
    consider(b, L, 0.0);                      /* Lbar(z = 1), Lbar(s = 0): real */
    fp = cimag(mw__loop_eval(L, wlo));
    {
        /* log-spaced up to u = wT = 1, then linear steps resolving the delay's
         * phase (pi/8 per step) until |Lbar(ju)| <= 4 |H|/(Mt u^2 - K T^2) proves
         * every further crossing has |M| above both bounds found */
        double T = L->T, h = MW_PI / (8.0 * L->kappa), u;
        int half = SCAN_POINTS / 2;
        if (wlo * T < 1.0) {
            ratio = pow(1.0 / (wlo * T), 1.0 / (half - 1));
            for (i = 1; i < half; i++)
                scan_step(b, L, &wp, &fp, wlo * pow(ratio, (double)i));
        }
        if (h > 0.25)
            h = 0.25;
        for (u = wp * T + h; u < 1e4; u += h) {
            double env = (L->Mt * u * u - L->K * T * T) / (4.0 * L->h_peak);
            scan_step(b, L, &wp, &fp, u / T);
            if (env > 0.0 && MW_FINITE(b->b->M_max) && MW_FINITE(b->b->M_min)
                && env > b->b->M_max && env > -b->b->M_min)
                break;
        }
    }
}

MW_API int mw_stability_bounds_crossings(const mw_device *dev, const mw_env *env,
                                         const mw_loop *loop, mw_model model, mw_bounds *out,
                                         mw_param_error *err)
{
    mw__loopfn L;
    int rc = mw__loop_build_ex(dev, env, loop, model, 0, &L, err);
    if (rc != MW_OK)
        return rc;
    if (L.marginal) {
        bounds_marginal(out);
    } else {
        xsink k = { 0, 0, 0, 0, 0, 0, 0 };
        k.b = out;
        crossings(&L, &k);
    }
    return MW_OK;
}

MW_API int mw_phase_crossovers(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                               mw_model model, double *w, double *M, int *dir, int max, int *count,
                               mw_param_error *err)
{
    mw__loopfn L;
    mw_bounds b;
    xsink k = { 0, 0, 0, 0, 0, 0, 0 };
    int rc = mw__loop_build_ex(dev, env, loop, model, 0, &L, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "max", "", (double)max, 0.0, 1e9, 0, 0);
    if (rc == MW_OK && max > 0 && (!w || !M || !dir))
        rc = mw__param_fail(err, "w", "output arrays must not be NULL when max > 0", 0.0);
    if (rc != MW_OK)
        return rc;
    *count = 0;
    if (L.marginal)
        return MW_OK;
    k.b = &b;
    k.w = w; k.M = M; k.dir = dir; k.max = max; k.rec = 1;
    crossings(&L, &k);
    *count = k.count;
    return MW_OK;
}

/* ---- way a: closed-loop poles ------------------------------------------ */

/* The stability margin of one M: discrete, the pole radius minus 1 from the
 * roots v of den + M num in the v form, |z|^2 - 1 = 4 Re v / |1 - v|^2 so
 * |z| - 1 = 4 Re v / (|1 - v| (|1 + v| + |1 - v|)) with no cancellation near
 * z = 1; continuous, the largest Re u of the Pade model. < 0 is stable. *w
 * [rad/s] is the angle (|Im u| / T) of the critical root. */
static int margin_count(const mw__loopfn *P, double M, double *g, double *w, int *count)
{
    double re[MW_POLY_MAX_DEGREE], im[MW_POLY_MAX_DEGREE];
    int disc = P->model == MW_MODEL_DISCRETE, i, nr, nu = 0;
    double best = -HUGE_VAL, wb = NAN;
    nr = disc ? mw__char_roots(&P->v.den, &P->v.num, M, re, im)
              : mw__char_roots(&P->den, &P->num, M, re, im);
    if (nr < 0)
        return nr;
    for (i = 0; i < nr; i++) {
        double v, wi;
        if (disc) {
            double am = hypot(1.0 - re[i], im[i]), ap = hypot(1.0 + re[i], im[i]);
            double complex z = ((1.0 + re[i]) + I * im[i]) * ((1.0 - re[i]) + I * im[i]);
            v = 4.0 * re[i] / (am * (ap + am));
            wi = fabs(carg(z)) / P->T;
        } else {
            v = re[i];
            wi = fabs(im[i]) / P->T;
        }
        if (v > best) {
            best = v;
            wb = wi;
        }
        nu += !(v < 0.0);
    }
    if (nr == 0)
        best = disc ? -1.0 : -HUGE_VAL;
    *g = best;
    if (w)
        *w = wb;
    if (count)
        *count = nu;
    return MW_OK;
}

static int margin(const mw__loopfn *P, double M, double *g, double *w)
{
    return margin_count(P, M, g, w, NULL);
}

static int is_stable(const mw__loopfn *P, double M, int *stable)
{
    double g;
    int rc = margin(P, M, &g, NULL);
    *stable = g < 0.0;
    return rc;
}

/* The root of the margin g(M) in the bracket lo (stable, g(lo) = glo < 0) ..
 * hi (unstable, ghi >= 0): Illinois regula falsi (superlinear on the smooth
 * branch of the critical root), a bisection step whenever the bracket has not
 * halved in two steps; to 1e-14 relative. *Mb the midpoint of the last bracket. */
static int margin_root(const mw__loopfn *P, double lo, double glo, double hi, double ghi,
                       double *Mb, double *wb)
{
    double g, width = fabs(hi - lo);
    int it, side = 0, rc;
    for (it = 0; it < 200 && fabs(hi - lo) > 1e-14 * fabs(hi); it++) {
        double mid = 0.5 * (lo + hi);
        int bisect = 0;
        if (it % 3 == 2) {                    /* every third step: has it halved? */
            bisect = fabs(hi - lo) > 0.5 * width;
            width = fabs(hi - lo);
        }
        if (!bisect && MW_FINITE(glo) && MW_FINITE(ghi) && ghi > glo) {
            double x = lo + (hi - lo) * (-glo) / (ghi - glo);
            if ((x - lo) * (x - hi) < 0.0)
                mid = x;
        }
        rc = margin(P, mid, &g, NULL);
        if (rc != MW_OK)
            return rc;
        if (g < 0.0) {
            lo = mid; glo = g;
            if (side == -1)
                ghi *= 0.5;
            side = -1;
        } else {
            hi = mid; ghi = g;
            if (side == 1)
                glo *= 0.5;
            side = 1;
        }
    }
    *Mb = 0.5 * (lo + hi);
    return margin(P, hi, &g, wb);
}

/* way a: steps of 1.25x from 1e-4 pscale until unstable, then margin_root */
static int pole_side(const mw__loopfn *P, double sign, double *Mb, double *wb)
{
    double lo = 0.0, hi = 0.0, step = 1e-4 * P->pscale, g = -1.0, glo;
    int rc;
    rc = margin(P, 0.0, &glo, NULL);
    if (rc != MW_OK)
        return rc;
    while (step <= 1e8 * P->pscale) {
        hi = sign * step;
        rc = margin(P, hi, &g, NULL);
        if (rc != MW_OK)
            return rc;
        if (!(g < 0.0))
            break;
        lo = hi; glo = g;
        step *= 1.25;
    }
    if (g < 0.0) {
        *Mb = sign * HUGE_VAL; *wb = NAN;
        return MW_OK;
    }
    return margin_root(P, lo, glo, hi, g, Mb, wb);
}

static void pole_model(const mw__loopfn *L, mw__loopfn *P)
{
    if (L->model == MW_MODEL_CONTINUOUS)
        mw__loop_pade(L, MW_PADE_ORDER, P);
    else
        *P = *L;
}

MW_API int mw_stability_bounds_poles(const mw_device *dev, const mw_env *env,
                                     const mw_loop *loop, mw_model model, mw_bounds *out,
                                     mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build_ex(dev, env, loop, model, 0, &L, err), st;
    if (rc != MW_OK)
        return rc;
    if (L.marginal) {
        bounds_marginal(out);
        return MW_OK;
    }
    pole_model(&L, &P);
    rc = is_stable(&P, 0.0, &st);
    if (rc == MW_OK && !st) {
        bounds_marginal(out);
        return MW_OK;
    }
    if (rc == MW_OK)
        rc = pole_side(&P, 1.0, &out->M_max, &out->omega_star_pos);
    if (rc == MW_OK)
        rc = pole_side(&P, -1.0, &out->M_min, &out->omega_star_neg);
    return rc;
}

MW_API int mw_closed_loop_radius(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                 mw_model model, double M, double *radius, mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build_ex(dev, env, loop, model, 0, &L, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "M", "kg", M, -HUGE_VAL, HUGE_VAL, 1, 1);
    if (rc != MW_OK)
        return rc;
    pole_model(&L, &P);
    rc = margin(&P, M, radius, NULL);
    if (rc == MW_OK && model == MW_MODEL_CONTINUOUS)
        *radius /= L.T;
    else if (rc == MW_OK)
        *radius += 1.0;
    return rc;
}

/* ---- the contract: crossings confirmed by the poles -------------------- */

/* Discrete, one side (sign = +1: M_max, -1: M_min) from every crossing gain
 * M[i] (way b, exact: the closed loop can only change stability at an M[i]),
 * confirmed by the poles: just past a gain (at 1.001 M_i, or halfway to the
 * next gain if that is closer) the number of unstable poles must be what the
 * crossing predicts, 2 for a pair at e^{+-j w T}, 1 at z = 1 or z = -1 (a
 * missed crossing below shows as more). A gain past which none is unstable
 * (a pole touching the circle, or leaving and coming back before the next
 * gain) is skipped. Returns 1 if the poles disagree with the crossings: then
 * the caller brackets with the poles. */
static int side_from_crossings(const mw__loopfn *L, double sign, const double *Mi, const double *wi,
                               int nc, double *Mb, double *wb, int *rc)
{
    double cand[MW_POLY_MAX_DEGREE + 2], cw[MW_POLY_MAX_DEGREE + 2], g;
    int nk = 0, i, j, nu, st;
    for (i = 0; i < nc && nk < MW_POLY_MAX_DEGREE + 2; i++) {
        if (!(sign * Mi[i] > 0.0))
            continue;
        for (j = nk; j > 0 && fabs(cand[j - 1]) > fabs(Mi[i]); j--) {
            cand[j] = cand[j - 1]; cw[j] = cw[j - 1];
        }
        cand[j] = Mi[i]; cw[j] = wi[i];
        nk++;
    }
    *rc = MW_OK;
    for (i = 0; i < nk && i < 8; i++) {
        double u = 1.001 * cand[i];
        int expect = (cw[i] > 0.0 && cw[i] * L->T < MW_PI * (1.0 - 1e-12)) ? 2 : 1;
        if (i + 1 < nk && fabs(0.5 * (cand[i] + cand[i + 1])) < fabs(u))
            u = 0.5 * (cand[i] + cand[i + 1]);
        *rc = margin_count(L, u, &g, NULL, &nu);
        if (*rc != MW_OK)
            return 1;
        if (nu == expect) {
            *Mb = cand[i]; *wb = cw[i];
            return 0;
        }
        if (nu != 0)
            return 1;
    }
    if (i < nk)
        return 1;
    /* unbounded: stable far out too */
    *rc = is_stable(L, sign * 1e8 * L->pscale, &st);
    *Mb = sign * HUGE_VAL; *wb = NAN;
    return *rc != MW_OK || !st;
}

/* The fallback of one side: the first unstable point of a 2x geometric grid
 * from 1e-4 pscale to 1e8 pscale merged with 0.999 and 1.001 of every crossing gain of
 * that sign (the candidates bracket the bound), then margin_root (secant on
 * the pole radius - 1) in the bracket. */
static int side_bracketed(const mw__loopfn *L, double sign, const double *Mi, int nc,
                          double *Mb, double *wb)
{
    double pts[64 + 2 * (MW_POLY_MAX_DEGREE + 2)], lo = 0.0, glo, g = -1.0, x;
    int np = 0, i, j, rc;
    for (x = 1e-4 * L->pscale; x <= 1e8 * L->pscale; x *= 2.0)
        pts[np++] = x;
    for (i = 0; i < nc && np + 2 <= (int)(sizeof pts / sizeof pts[0]); i++)
        if (sign * Mi[i] > 0.0) {
            pts[np++] = 0.999 * fabs(Mi[i]);
            pts[np++] = 1.001 * fabs(Mi[i]);
        }
    for (i = 1; i < np; i++) {
        double y = pts[i];
        for (j = i; j > 0 && pts[j - 1] > y; j--)
            pts[j] = pts[j - 1];
        pts[j] = y;
    }
    rc = margin(L, 0.0, &glo, NULL);
    for (i = 0; rc == MW_OK && i < np; i++) {
        rc = margin(L, sign * pts[i], &g, NULL);
        if (rc == MW_OK && !(g < 0.0))
            return margin_root(L, lo, glo, sign * pts[i], g, Mb, wb);
        lo = sign * pts[i]; glo = g;
    }
    *Mb = sign * HUGE_VAL; *wb = NAN;
    return rc;
}

static int bounds_discrete(const mw__loopfn *L, mw_bounds *out)
{
    double w[MW_POLY_MAX_DEGREE + 2], Mi[MW_POLY_MAX_DEGREE + 2];
    int dir[MW_POLY_MAX_DEGREE + 2], nc, rc = MW_OK, side;
    mw_bounds b;
    xsink k = { 0, 0, 0, 0, 0, 0, 0 };
    k.b = &b; k.w = w; k.M = Mi; k.dir = dir; k.max = MW_POLY_MAX_DEGREE; k.rec = 1;
    vcrossings(L, &k);
    nc = k.count < k.max ? k.count : k.max;
    /* the endpoint gains, z = 1 (only without a zero there) and z = -1 */
    if (L->v.num.c[0] != 0.0) {
        Mi[nc] = -1.0 / (L->v.num.c[0] / L->v.den.c[0]); w[nc] = 0.0;
        nc += MW_FINITE(Mi[nc]) && Mi[nc] != 0.0;
    }
    if (L->v.num.deg == L->v.den.deg && L->v.num.c[L->v.num.deg] != 0.0) {
        Mi[nc] = -1.0 / (L->v.num.c[L->v.num.deg] / L->v.den.c[L->v.den.deg]); w[nc] = MW_PI / L->T;
        nc += MW_FINITE(Mi[nc]) && Mi[nc] != 0.0;
    }
    for (side = 0; side < 2 && rc == MW_OK; side++) {
        double sign = side ? -1.0 : 1.0, *Mb = side ? &out->M_min : &out->M_max;
        double *wb = side ? &out->omega_star_neg : &out->omega_star_pos;
        if (side_from_crossings(L, sign, Mi, w, nc, Mb, wb, &rc))
            rc = side_bracketed(L, sign, Mi, nc, Mb, wb);
    }
    return rc;
}

int mw__loop_bounds(const mw__loopfn *L, int method, mw_bounds *out)
{
    int st0, rc = is_stable(L, 0.0, &st0);
    if (rc != MW_OK)
        return rc;
    if (!st0) {                       /* no range around an unstable gain */
        bounds_marginal(out);
        return MW_OK;
    }
    if (method == MW_BOUNDS_CROSSINGS) {
        xsink k = { 0, 0, 0, 0, 0, 0, 0 };
        k.b = out;
        crossings(L, &k);
        return MW_OK;
    }
    if (method == MW_BOUNDS_POLES) {
        rc = pole_side(L, 1.0, &out->M_max, &out->omega_star_pos);
        if (rc == MW_OK)
            rc = pole_side(L, -1.0, &out->M_min, &out->omega_star_neg);
        return rc;
    }
    return bounds_discrete(L, out);
}

MW_API int mw_stability_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                               mw_model model, mw_bounds *out, mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build_ex(dev, env, loop, model, 0, &L, err), st1 = 1, st2 = 1, st3 = 0;
    if (rc != MW_OK)
        return rc;
    if (L.marginal) {
        bounds_marginal(out);
        return MW_OK;
    }
    if (model == MW_MODEL_DISCRETE)
        return bounds_discrete(&L, out);
    {
        xsink k = { 0, 0, 0, 0, 0, 0, 0 };
        k.b = out;
        crossings(&L, &k);
    }
    pole_model(&L, &P);
    /* inside: stable at 0.999 of each finite bound (no missed crossing below
     * it); outside: unstable at 1.001 (the crossing found is a real boundary) */
    if (MW_FINITE(out->M_max))
        rc = is_stable(&P, 0.999 * out->M_max, &st1);
    if (rc == MW_OK && MW_FINITE(out->M_min))
        rc = is_stable(&P, 0.999 * out->M_min, &st2);
    if (rc == MW_OK && st1 && st2 && MW_FINITE(out->M_max)) {
        rc = is_stable(&P, 1.001 * out->M_max, &st3);
        st1 = !st3;
    }
    if (rc == MW_OK && st1 && st2 && MW_FINITE(out->M_min)) {
        rc = is_stable(&P, 1.001 * out->M_min, &st3);
        st2 = !st3;
    }
    if (rc != MW_OK || !st1 || !st2)
        return mw_stability_bounds_poles(dev, env, loop, model, out, err);
    return MW_OK;
}

MW_API int mw_loop_polynomials(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                               mw_model model, double *num, int *num_deg, double *den, int *den_deg,
                               double *delay_s, mw_param_error *err)
{
    mw__loopfn L;
    double scale = 1.0;            /* continuous polynomials are in u = s T: c_j u^j = c_j T^j s^j */
    int j, rc = mw__loop_build(dev, env, loop, model, &L, err);
    if (rc != MW_OK)
        return rc;
    for (j = 0; j <= MW_POLY_MAX_DEGREE; j++) {
        num[j] = j <= L.num.deg ? L.num.c[j] * scale : 0.0;
        den[j] = j <= L.den.deg ? L.den.c[j] * scale : 0.0;
        if (model == MW_MODEL_CONTINUOUS)
            scale *= L.T;
    }
    *num_deg = L.num.deg;
    *den_deg = L.den.deg;
    *delay_s = model == MW_MODEL_CONTINUOUS ? L.kappa * L.T : 0.0;
    return MW_OK;
}
