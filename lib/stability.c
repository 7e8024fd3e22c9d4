/* stability.c: the stable range (M_min, M_max) of virtual mass [kg], eq. (21)
 * of the M-Width paper (GM[L] > 1 for L and -L), by two independent ways:
 *   b) crossings: Lbar(w) real at the phase crossovers w_i (eq. 20), each
 *      giving the critical gain M_i = -1/Lbar(w_i) (a closed-loop pole on the
 *      stability boundary exactly when M = M_i);
 *   a) poles: the roots of Den + M Num (eqs. 14, 22) by LAPACKE, the bound is
 *      where the pole radius (|z| = 1) or largest real part (Re s = 0) is
 *      reached, by bracketing and bisection in M.
 * Units: M [kg], w [rad/s], T [s]. See stability.h. */
#include <float.h>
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
    if (w < 1e-12 / L->T)
        w = 1e-12 / L->T;
    return w;
}

static void crossings(const mw__loopfn *L, xsink *b)
{
    double wlo = lowest_frequency(L), wp = wlo, fp, ratio;
    int i;
    bounds_unset(b->b);
    consider(b, L, 0.0);                      /* Lbar(z = 1), Lbar(s = 0): real */
    fp = cimag(mw__loop_eval(L, wlo));
    if (L->model == MW_MODEL_DISCRETE) {
        double wn = MW_PI / L->T;
        ratio = pow(wn / wlo, 1.0 / (SCAN_POINTS - 1));
        for (i = 1; i < SCAN_POINTS - 1; i++)
            scan_step(b, L, &wp, &fp, wlo * pow(ratio, (double)i));
        consider(b, L, wn);                   /* z = -1: real */
        if (fp != 0.0) {
            double f = cimag(mw__loop_eval(L, wn * (1.0 - 1e-12)));
            if ((f > 0.0) != (fp > 0.0))
                consider(b, L, refine(L, wp, fp, wn * (1.0 - 1e-12)));
        }
        return;
    } else {
        /* log-spaced up to u = wT = 1, then linear steps resolving the delay's
         * phase (pi/8 per step) until |Lbar(ju)| <= 4/(Mt u^2 - K T^2) proves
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
            double env = (L->Mt * u * u - L->K * T * T) / 4.0;
            scan_step(b, L, &wp, &fp, u / T);
            if (env > 0.0 && MW_FINITE(b->b->M_max) && MW_FINITE(b->b->M_min)
                && env > b->b->M_max && env > -b->b->M_min)
                break;
        }
    }
}

MW_API int mw_stability_bounds_crossings(const mw_device *dev, const mw_env *env,
                                         const mw_loop *loop, int model, mw_bounds *out,
                                         mw_param_error *err)
{
    mw__loopfn L;
    int rc = mw__loop_build(dev, env, loop, model, &L, err);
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
                               int model, double *w, double *M, int *dir, int max, int *count,
                               mw_param_error *err)
{
    mw__loopfn L;
    mw_bounds b;
    xsink k = { 0, 0, 0, 0, 0, 0, 0 };
    int rc = mw__loop_build(dev, env, loop, model, &L, err);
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

/* pole radius (discrete) or largest Re u (continuous) of Den + M Num, and the
 * frequency [rad/s] of the critical root */
static int critical(const mw__loopfn *P, double M, double *rad, double *w)
{
    double re[MW_POLY_MAX_DEGREE], im[MW_POLY_MAX_DEGREE];
    int i, nr = mw__char_roots(&P->den, &P->num, M, re, im);
    double best = -HUGE_VAL, wb = NAN;
    if (nr < 0)
        return nr;
    for (i = 0; i < nr; i++) {
        double v = P->model == MW_MODEL_DISCRETE ? hypot(re[i], im[i]) : re[i];
        if (v > best) {
            best = v;
            wb = P->model == MW_MODEL_DISCRETE ? fabs(atan2(im[i], re[i])) / P->T
                                               : fabs(im[i]) / P->T;
        }
    }
    if (nr == 0)
        best = P->model == MW_MODEL_DISCRETE ? 0.0 : -HUGE_VAL;
    *rad = best;
    if (w)
        *w = wb;
    return MW_OK;
}

static int is_stable(const mw__loopfn *P, double M, int *stable)
{
    double r;
    int rc = critical(P, M, &r, NULL);
    *stable = P->model == MW_MODEL_DISCRETE ? (r < 1.0) : (r < 0.0);
    return rc;
}

static int pole_side(const mw__loopfn *P, double sign, double *Mb, double *wb)
{
    double lo = 0.0, hi = 0.0, step = 1e-4 * P->Mt, r;
    int st = 1, rc, it;
    while (step <= 1e8 * P->Mt) {
        hi = sign * step;
        rc = is_stable(P, hi, &st);
        if (rc != MW_OK)
            return rc;
        if (!st)
            break;
        lo = hi;
        step *= 1.25;
    }
    if (st) {
        *Mb = sign * HUGE_VAL; *wb = NAN;
        return MW_OK;
    }
    for (it = 0; it < 200 && fabs(hi - lo) > 1e-14 * fabs(hi); it++) {
        double mid = 0.5 * (lo + hi);
        rc = is_stable(P, mid, &st);
        if (rc != MW_OK)
            return rc;
        if (st)
            lo = mid;
        else
            hi = mid;
    }
    *Mb = 0.5 * (lo + hi);
    return critical(P, hi, &r, wb);
}

static void pole_model(const mw__loopfn *L, mw__loopfn *P)
{
    if (L->model == MW_MODEL_CONTINUOUS)
        mw__loop_pade(L, MW_PADE_ORDER, P);
    else
        *P = *L;
}

MW_API int mw_stability_bounds_poles(const mw_device *dev, const mw_env *env,
                                     const mw_loop *loop, int model, mw_bounds *out,
                                     mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build(dev, env, loop, model, &L, err), st;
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
                                 int model, double M, double *radius, mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build(dev, env, loop, model, &L, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "M", "kg", M, -HUGE_VAL, HUGE_VAL, 1, 1);
    if (rc != MW_OK)
        return rc;
    pole_model(&L, &P);
    rc = critical(&P, M, radius, NULL);
    if (rc == MW_OK && model == MW_MODEL_CONTINUOUS)
        *radius /= L.T;
    return rc;
}

/* ---- the contract: crossings confirmed by the poles -------------------- */

MW_API int mw_stability_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                               int model, mw_bounds *out, mw_param_error *err)
{
    mw__loopfn L, P;
    int rc = mw__loop_build(dev, env, loop, model, &L, err), st1 = 1, st2 = 1, st3 = 0;
    if (rc != MW_OK)
        return rc;
    if (L.marginal) {
        bounds_marginal(out);
        return MW_OK;
    }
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
                               int model, double *num, int *num_deg, double *den, int *den_deg,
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
