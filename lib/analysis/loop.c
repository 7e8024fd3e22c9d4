/* SPDX-License-Identifier: BSD-3-Clause */
/* loop.c: the loop of Fig. 1(c)/(d) of the M-Width paper with M factored out
 * (eq. 24), Lbar = L / M [1/kg]:
 *   discrete   Lbar(z) = G(z) D(z) H(z)^n z^-k          (eqs. 2, 3, 9, 10, 22)
 *   continuous Lbar(s) = G(s) D(s) H(s)^n e^{-s(T/2+kT)} (eqs. 5-8, 15, 19)
 * G(z) is the exact ZOH equivalent of G(s) = 1/(Mt s^2 + Bt s + K), Mt = m + me,
 * Bt = b + be, K = ke, from the 3x3 matrix exponential of [[A, B], [0, 0]] T.
 * With K = 0 the plant pole at z = 1 (s = 0) is cancelled against one zero of
 * D symbolically: G's denominator is built as (z - 1)(z - p) and only (z - p)
 * is kept, with one factor (z - 1) of D; with K = Bt = 0 both. The continuous
 * polynomials are in u = s T (dimensionless) for conditioning. */
#include <stdlib.h>
#include <string.h>
#include "loop.h"
#include "mwidth/lowpass.h"
#include "internal.h"
#include "filter_eval.h"

/* The loop's filter (mw_filter_resolve): loop->filter, or the cascade of n
 * sections at w0 (w0 unused, and not checked, for n = 0). */
int mw__loop_filter(const mw_loop *loop, mw_filter *f, mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", loop->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK && loop->filter.T == 0.0) {
        rc = mw__check_range(err, "n", "", (double)loop->n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
        if (rc == MW_OK && loop->n > 0)
            rc = mw__check_range(err, "w0", "rad/s", loop->w0, MW_W0T_MIN / loop->T, MW_PI / loop->T, 0, 1);
    }
    if (rc == MW_OK)
        rc = mw_filter_resolve(f, &loop->filter, loop->n, 0.0, loop->n > 0 ? loop->w0 : 0.0,
                               loop->T, err);
    return rc;
}

MW_API int mw_loop_check(const mw_loop *loop, mw_param_error *err)
{
    mw_filter f;
    int rc = mw__loop_filter(loop, &f, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delay", "samples", (double)loop->delay, 0, MW_MAX_DELAY, 0, 0);
    return rc;
}

/* the 3x3 exponential of expm.c: expm(X) and expm(X) - I */
static int expm3(const double X[9], double E[9])
{
    return mw__expm3_series(X, E, 0);
}

static int expm3m1(const double X[9], double F[9])
{
    return mw__expm3_series(X, F, 1);
}

static int check_all(const mw_device *dev, const mw_env *env, double T, mw_param_error *err)
{
    int rc = mw_device_check(dev, err);
    if (rc == MW_OK)
        rc = mw_env_check(env, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", T, MW_T_MIN, MW_T_MAX, 0, 0);
    return rc;
}

/* Phi = e^{A T}, Gamma = int_0^T e^{A t} dt [0, 1]^T / Mt for the plant state
 * (x, v): A = [[0, 1], [-K/Mt, -Bt/Mt]]. With K = 0 the series and squarings
 * keep Phi[0][0] = 1 and Phi[1][0] = 0 exactly. */
static int zoh(double Mt, double Bt, double K, double T, double Phi[4], double Gam[2])
{
    double X[9] = {0}, E[9];
    int rc;
    X[1] = T;
    X[3] = -K / Mt * T; X[4] = -Bt / Mt * T; X[5] = T;
    rc = expm3(X, E);
    if (rc != MW_OK)
        return rc;
    Phi[0] = E[0]; Phi[1] = E[1]; Phi[2] = E[3]; Phi[3] = E[4];
    Gam[0] = E[2] / Mt; Gam[1] = E[5] / Mt;
    return (MW_FINITE(Gam[0]) && MW_FINITE(Gam[1])) ? MW_OK : MW_ERANGE;
}

MW_API int mw_plant_zoh(const mw_device *dev, const mw_env *env, double T, double num[2],
                        double den[2], mw_param_error *err)
{
    double Phi[4], Gam[2];
    int rc = check_all(dev, env, T, err);
    if (rc != MW_OK)
        return rc;
    rc = zoh(dev->m + env->me, dev->b + env->be, env->ke, T, Phi, Gam);
    if (rc != MW_OK)
        return mw__param_fail(err, "ke", "the plant's ZOH equivalent overflows: ke/(m+me), (b+be)/(m+me) too large for T", env->ke);
    /* G(z) = [1 0] adj(zI - Phi) Gamma / det(zI - Phi) */
    num[1] = Gam[0];
    num[0] = Phi[1] * Gam[1] - Phi[3] * Gam[0];
    den[1] = -(Phi[0] + Phi[3]);
    den[0] = Phi[0] * Phi[3] - Phi[1] * Phi[2];
    return MW_OK;
}

static void vfac(mw__vform *V, int deg, double c0, double c1, double c2, int pw)
{
    int i = V->nf++;
    V->fdeg[i] = deg; V->pw[i] = pw;
    V->fc[i][0] = c0; V->fc[i][1] = c1; V->fc[i][2] = c2;
}

/* Lbar of eq. (22) in v = (z - 1)/(z + 1), from w = z - 1 = 2v/(1 - v) and
 * z = (1 + v)/(1 - v). With Psi = Phi - I (expm3m1), the plant (eq. 9) is
 * numerator num1 z + num0 ->
 * (g0 + g1 v)/(1 - v), g0 = num1 + num0 = Phi01 Gam1 - Psi11 Gam0,
 * g1 = num1 - num0 = Gam0 (1 + Phi11) - Phi01 Gam1; denominator det(wI - Psi)
 * -> [detPsi + (-2 trPsi - 2 detPsi) v + (4 + 2 trPsi + detPsi) v^2]/(1 - v)^2,
 * with K = 0 the factor v (z = 1) exact, kept apart and cancelled (r zeros of
 * D left). D = 4 v^2 / (T^2 (1 + v)^2), H = c (1 + v)/(c + (1 + a) v) with
 * c = 1 - a, z^-k = ((1 - v)/(1 + v))^k. In all:
 *   Lbar = (4 c^n / T^2) (g0 + g1 v) v^r (1 - v)^(1+k) (1 + v)^(n-2-k)
 *          / (q(v) (c + (1 + a) v)^n),  q the plant denominator after the cancellation.
 * Any other filter enters as its rows in v (mw__filter_row_v), n = 0 above. */
int mw__plant_v(const mw__loopfn *L, int r, double g[2], double q[3])
{
    double X[9] = {0}, F[9], Psi[4], Gam[2], T = L->T;
    X[1] = T;
    X[3] = -L->K / L->Mt * T; X[4] = -L->Bt / L->Mt * T; X[5] = T;
    if (expm3m1(X, F) != MW_OK)
        return MW_ERANGE;
    Psi[0] = F[0]; Psi[1] = F[1]; Psi[2] = F[3]; Psi[3] = F[4];
    Gam[0] = F[2] / L->Mt; Gam[1] = F[5] / L->Mt;
    /* Phi01 = Psi01 (off the diagonal), Phi11 = 1 + Psi11 */
    g[0] = (Psi[1] * Gam[1] - Psi[3] * Gam[0]) / (T * T);
    g[1] = (Gam[0] * (2.0 + Psi[3]) - Psi[1] * Gam[1]) / (T * T);
    if (r == 2) {
        double tr = Psi[0] + Psi[3], det = Psi[0] * Psi[3] - Psi[1] * Psi[2];
        q[0] = det; q[1] = -2.0 * (tr + det); q[2] = 4.0 + 2.0 * tr + det;
        return 2;
    }
    q[2] = 0.0;
    if (r == 1) {
        q[0] = -2.0 * Psi[3]; q[1] = 2.0 * (2.0 + Psi[3]);
        return 1;
    }
    q[0] = 4.0; q[1] = 0.0;
    return 0;
}

static int build_vform(mw__loopfn *L, int k, int r)
{
    mw__vform *V = &L->v;
    const mw_filter *fl = &L->f;
    double c, a, g[2], q[3];
    int i, j, cas = fl->kind == MW_FILTER_CASCADE, n = cas ? fl->order : 0;
    int qdeg = mw__plant_v(L, r, g, q);
    if (qdeg < 0)
        return MW_ERANGE;
    c = n > 0 ? fl->b : 1.0;      /* -expm1(-w0 T) and exp(-w0 T), filter.c */
    a = n > 0 ? fl->a : 0.0;
    memset(V, 0, sizeof *V);
    V->gain = 4.0;
    for (j = 0; j < n; j++)
        V->gain *= c;
    vfac(V, 1, g[0], g[1], 0.0, 1);
    if (r > 0)
        vfac(V, 1, 0.0, 1.0, 0.0, r);
    vfac(V, 1, 1.0, -1.0, 0.0, 1 + k);
    if (n - 2 - k != 0)
        vfac(V, 1, 1.0, 1.0, 0.0, n - 2 - k);
    vfac(V, qdeg, q[0], q[1], q[2], -1);
    if (n > 0)
        vfac(V, 1, c, 1.0 + a, 0.0, -n);
    for (i = 0; !cas && i < fl->n_sections; i++) {
        double cv[3];
        int d = mw__filter_row_v(fl->sos[i], cv);
        vfac(V, d, cv[0], cv[1], cv[2], 1);
        d = mw__filter_row_v(fl->sos[i] + 3, cv);
        vfac(V, d, cv[0], cv[1], cv[2], -1);
    }
    V->num.deg = 0; V->num.c[0] = V->gain;
    V->den.deg = 0; V->den.c[0] = 1.0;
    for (i = 0; i < V->nf; i++) {
        mw__poly f;
        mw__poly_set(&f, V->fdeg[i], V->fc[i]);
        for (j = 0; j < abs(V->pw[i]); j++)
            mw__poly_mul(V->pw[i] > 0 ? &V->num : &V->den, &f);
    }
    return MW_OK;
}

double complex mw__vform_eval(const mw__vform *V, double complex v)
{
    if (V->expanded)
        return mw__poly_eval(&V->num, v) / mw__poly_eval(&V->den, v);
    /* products of numerator and denominator factors apart, one division; the
     * complex products in real arithmetic (no __muldc3 NaN recovery needed:
     * every factor is finite) */
    double vr = creal(v), vi = cimag(v), v2r = vr * vr - vi * vi, v2i = 2.0 * vr * vi;
    double nr = V->gain, ni = 0.0, dr = 1.0, di = 0.0, q;
    int i, j;
    for (i = 0; i < V->nf; i++) {
        const double *f = V->fc[i];
        double xr = f[0] + f[1] * vr + f[2] * v2r, xi = f[1] * vi + f[2] * v2i;
        int p = V->pw[i] > 0 ? V->pw[i] : -V->pw[i];
        for (j = 0; j < p; j++) {
            double t;
            if (V->pw[i] > 0) {
                t = nr * xr - ni * xi; ni = nr * xi + ni * xr; nr = t;
            } else {
                t = dr * xr - di * xi; di = dr * xi + di * xr; dr = t;
            }
        }
    }
    if (fabs(dr) >= fabs(di)) {           /* Smith's division: no overflow of |den|^2 */
        double r = di / dr, e = dr + di * r;
        return ((nr + ni * r) / e) + I * ((ni - nr * r) / e);
    }
    q = dr / di;
    {
        double e = di + dr * q;
        return ((nr * q + ni) / e) + I * ((ni * q - nr) / e);
    }
}

/* num *= the filter's numerator, den *= its denominator, as polynomials in
 * z: H = sum num_j z^-j / sum den_j z^-j = (sum num_j z^(N-j)) / (sum den_j
 * z^(N-j)), N the order, with the powers of z at the low end stripped (a row
 * of degree 1 in zpk2sos's pairing puts a zero or a pole at the origin).
 * Returns the net power of z to move onto the denominator. */
static int filter_z_polys(const mw_filter *f, mw__poly *num, mw__poly *den)
{
    double nz[MW_FILTER_MAX_ORDER + 1], dz[MW_FILTER_MAX_ORDER + 1];
    mw__poly p;
    int N = mw_filter_polynomials(f, nz, dz), j, zn = 0, zd = 0;
    while (zn < N && nz[N - zn] == 0.0)
        zn++;
    while (zd < N && dz[N - zd] == 0.0)
        zd++;
    p.deg = N - zn;
    for (j = 0; j <= p.deg; j++)
        p.c[j] = nz[N - zn - j];
    mw__poly_mul(num, &p);
    p.deg = N - zd;
    for (j = 0; j <= p.deg; j++)
        p.c[j] = dz[N - zd - j];
    mw__poly_mul(den, &p);
    return zd - zn;
}

/* The continuous model's H(s), u = s T: the rows mapped back through the
 * design's own bilinear transform, v = (z - 1)/(z + 1) = s T/2, i.e. for butter
 * and bessel exactly the analog prototype at the pre-warped cut-off
 * (2/T) tan(w0 T/2) that the design started from; for user sections the same
 * Tustin map. (The cascade keeps the paper's w0/(s + w0), eq. 8.) */
static void filter_u_polys(const mw_filter *f, mw__poly *num, mw__poly *den)
{
    int i, h;
    for (i = 0; i < f->n_sections; i++)
        for (h = 0; h < 2; h++) {
            double cv[3];
            mw__poly p;
            p.deg = mw__filter_row_v(f->sos[i] + 3 * h, cv);
            p.c[0] = cv[0]; p.c[1] = 0.5 * cv[1]; p.c[2] = 0.25 * cv[2];
            mw__poly_mul(h ? den : num, &p);
        }
}

int mw__loop_build(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                   mw_model model, mw__loopfn *L, mw_param_error *err)
{
    return mw__loop_build_ex(dev, env, loop, model, 1, L, err);
}

int mw__loop_build_ex(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                      mw_model model, int zform, mw__loopfn *L, mw_param_error *err)
{
    double Mt, Bt, K, T;
    int rc = check_all(dev, env, loop->T, err), n, j, r, cas;
    if (rc == MW_OK)
        rc = mw_loop_check(loop, err);
    if (rc == MW_OK && model != MW_MODEL_DISCRETE && model != MW_MODEL_CONTINUOUS)
        rc = mw__param_fail(err, "model", "must be MW_MODEL_DISCRETE (0) or MW_MODEL_CONTINUOUS (1)",
                            (double)model);
    if (rc != MW_OK)
        return rc;
    memset(L, 0, sizeof *L);
    rc = mw__loop_filter(loop, &L->f, err);
    if (rc != MW_OK)
        return rc;
    Mt = dev->m + env->me; Bt = dev->b + env->be; K = env->ke; T = loop->T;
    cas = L->f.kind == MW_FILTER_CASCADE;
    n = cas ? L->f.order : 0;
    if (!MW_FINITE(Mt) || !MW_FINITE(Bt))
        return mw__param_fail(err, "m", "m + me and b + be must be finite", Mt);
    L->model = model; L->T = T; L->Mt = Mt; L->Bt = Bt; L->K = K; L->pscale = Mt;
    L->marginal = (Bt == 0.0 && K > 0.0);
    L->kappa = 0.5 + (double)loop->delay;
    r = K > 0.0 ? 2 : (Bt > 0.0 ? 1 : 0);   /* zeros of D at z = 1 (s = 0) left after cancellation */
    L->num.deg = 0; L->num.c[0] = 1.0;
    L->den.deg = 0; L->den.c[0] = 1.0;
    if (model == MW_MODEL_DISCRETE && !zform) {
        if (build_vform(L, loop->delay, r) != MW_OK)
            return mw__param_fail(err, "ke", "the plant's ZOH equivalent overflows: ke/(m+me), (b+be)/(m+me) too large for T", K);
    } else if (model == MW_MODEL_DISCRETE) {
        double Phi[4], Gam[2], a = n > 0 ? L->f.a : 0.0;
        double b1 = n > 0 ? L->f.b : 1.0;
        int zpow;
        if (zoh(Mt, Bt, K, T, Phi, Gam) != MW_OK)
            return mw__param_fail(err, "ke", "the plant's ZOH equivalent overflows: ke/(m+me), (b+be)/(m+me) too large for T", K);
        /* numerator of G over T^2 (the 1/T^2 of D) */
        mw__poly_mul_lin(&L->num, Gam[0] / (T * T), (Phi[1] * Gam[1] - Phi[3] * Gam[0]) / (T * T));
        for (j = 0; j < r; j++)
            mw__poly_mul_lin(&L->num, 1.0, -1.0);
        for (j = 0; j < n; j++)
            mw__poly_scale(&L->num, b1);
        if (r == 2) {
            L->den.deg = 2;                            /* det(zI - Phi) */
            L->den.c[0] = Phi[0] * Phi[3] - Phi[1] * Phi[2];
            L->den.c[1] = -(Phi[0] + Phi[3]);
            L->den.c[2] = 1.0;
        } else if (r == 1) {
            mw__poly_mul_lin(&L->den, 1.0, -Phi[3]);   /* (z - 1)(z - p): keep (z - p) */
        }
        for (j = 0; j < n; j++)
            mw__poly_mul_lin(&L->den, 1.0, -a);
        /* z^n of H^n over z^(2+k) of D and the delay: cancel the common power */
        zpow = 2 + loop->delay - n;
        if (!cas)
            zpow += filter_z_polys(&L->f, &L->num, &L->den);
        for (j = 0; j < zpow; j++)
            mw__poly_mul_lin(&L->den, 1.0, 0.0);
        for (j = 0; j < -zpow; j++)
            mw__poly_mul_lin(&L->num, 1.0, 0.0);
        if (build_vform(L, loop->delay, r) != MW_OK)
            return mw__param_fail(err, "ke", "the plant's ZOH equivalent overflows: ke/(m+me), (b+be)/(m+me) too large for T", K);
    } else {
        double c = n > 0 ? L->f.w0 * T : 0.0;
        L->num.c[0] = 4.0;
        for (j = 0; j < r; j++)
            mw__poly_mul_lin(&L->num, 1.0, 0.0);
        for (j = 0; j < n; j++)
            mw__poly_scale(&L->num, c);
        mw__poly_mul_lin(&L->den, 1.0, 2.0);
        mw__poly_mul_lin(&L->den, 1.0, 2.0);
        if (r == 2) {
            mw__poly dg;
            double cg[3];
            cg[0] = K * T * T; cg[1] = Bt * T; cg[2] = Mt;
            mw__poly_set(&dg, 2, cg);
            mw__poly_mul(&L->den, &dg);
        } else if (r == 1) {
            mw__poly_mul_lin(&L->den, Mt, Bt * T);
        } else {
            mw__poly_scale(&L->den, Mt);
        }
        for (j = 0; j < n; j++)
            mw__poly_mul_lin(&L->den, 1.0, c);
        if (!cas)
            filter_u_polys(&L->f, &L->num, &L->den);
    }
    /* |H| <= 1 on the boundary for the cascade (positive sections of unit DC
     * gain); any other filter is bounded by its l1 norm (no assumption about
     * a family's peaking). Only the continuous scan needs it. */
    L->h_peak = 1.0;
    if (!cas && model == MW_MODEL_CONTINUOUS)
        rc = mw__filter_l1(&L->f, 1e-6, &L->h_peak, err);
    return rc;
}

double complex mw__loop_eval(const mw__loopfn *L, double w)
{
    double complex x;
    if (L->model == MW_MODEL_DISCRETE) {
        x = cexp(I * (w * L->T));
        return mw__poly_eval(&L->num, x) / mw__poly_eval(&L->den, x);
    }
    x = I * (w * L->T);
    return mw__poly_eval(&L->num, x) / mw__poly_eval(&L->den, x) * cexp(-L->kappa * x);
}

void mw__loop_pade(const mw__loopfn *L, int N, mw__loopfn *out)
{
    /* exp(-kappa u) ~ P(-kappa u) / P(kappa u), P(x) = sum_j q_j x^j,
     * q_j = (2N-j)! N! / ((2N)! j! (N-j)!)  (q_0 = 1, q_j = q_{j-1} (N-j+1)/(j (2N-j+1))) */
    mw__poly pn, pd;
    double q = 1.0, kj = 1.0;
    int j;
    *out = *L;
    pn.deg = N; pd.deg = N;
    for (j = 0; j <= N; j++) {
        if (j > 0) {
            q *= (double)(N - j + 1) / ((double)j * (double)(2 * N - j + 1));
            kj *= L->kappa;
        }
        pd.c[j] = q * kj;
        pn.c[j] = (j % 2 ? -1.0 : 1.0) * q * kj;
    }
    mw__poly_mul(&out->num, &pn);
    mw__poly_mul(&out->den, &pd);
    out->kappa = 0.0;
}

MW_API int mw_loop_response(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                            mw_model model, const double *w, double *re, double *im, int len,
                            mw_param_error *err)
{
    mw__loopfn L;
    int i, rc = mw__loop_build(dev, env, loop, model, &L, err);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < len; i++) {
        double complex v;
        rc = mw__check_range(err, "w", "rad/s", w[i], 0.0, HUGE_VAL, 0, 1);
        if (rc != MW_OK)
            return rc;
        v = mw__loop_eval(&L, w[i]);
        re[i] = creal(v);
        im[i] = cimag(v);
    }
    return MW_OK;
}
