/* SPDX-License-Identifier: BSD-3-Clause */
/* renderer.c: Z-Width, the analyses of renderer.h for the direct renderer
 * K + B (1 - z^-1)/T + M H D and the indirect (virtual coupling) one, on the
 * exact sampled-data loop of loop.c in v = (z - 1)/(z + 1) (eq. 22 with C(z)).
 * Units: K, Kc [N/m], B, Bc [N*s/m], M, Mp [kg], T [s], w [rad/s]. */
#include <string.h>
#include "mwidth/renderer.h"
#include "mwidth/norm.h"
#include "loop.h"
#include "filter_eval.h"
#include "internal.h"

#define MW__VARY_GAIN 3          /* internal: the whole C(z) times a gain (limit cycles) */
#define PASS_SCAN 4096
/* the first step of a passivity walk out from 0 (only Bc can be 0):
 * 1 N*s/m for Bc, 1/T^2 N/m for Kc, 1 kg for Mp */
#define WALK_STEP(T, vary) ((vary) == MW_VARY_K ? 1.0 / ((T) * (T)) : 1.0)

/* mw_renderer_default and mw_renderer_check: law.c (the law checks the same value) */

MW_API const char *mw_vary_name(int kind, int vary)
{
    static const char *const names[2][3] = { { "M", "K", "B" }, { "Mp", "Kc", "Bc" } };
    if (kind < 0 || kind > 1 || vary < 0 || vary > 2)
        return NULL;
    return names[kind][vary];
}

static double param_value(const mw_renderer *r, int vary)
{
    if (r->kind == MW_RENDERER_DIRECT)
        return vary == MW_VARY_M ? r->M : (vary == MW_VARY_K ? r->K : r->B);
    return vary == MW_VARY_M ? r->Mp : (vary == MW_VARY_K ? r->Kc : r->Bc);
}

static double *param(mw_renderer *r, int vary)
{
    if (r->kind == MW_RENDERER_DIRECT)
        return vary == MW_VARY_M ? &r->M : (vary == MW_VARY_K ? &r->K : &r->B);
    return vary == MW_VARY_M ? &r->Mp : (vary == MW_VARY_K ? &r->Kc : &r->Bc);
}

static int args(const mw_loop *loop, const mw_renderer *r, int vary, mw_filter *f, mw_param_error *err)
{
    int rc = mw_renderer_check(r, err);
    if (rc == MW_OK && (vary < 0 || vary > MW__VARY_GAIN))
        rc = mw__param_fail(err, "vary", "must be MW_VARY_M (0), MW_VARY_K (1) or MW_VARY_B (2)",
                            (double)vary);
    if (rc == MW_OK)
        rc = mw_loop_check(loop, err);
    if (rc == MW_OK)
        rc = mw__loop_filter(loop, f, err);
    return rc;
}

/* ---- C(z) on the unit circle ---------------------------------------------- */

/* C(e^{j th}) [N/m], th = w T */
static double complex c_of(const mw_renderer *r, const mw_filter *f, double T, double th)
{
    double complex zi = cexp(-I * th), d1 = 1.0 - zi;
    if (r->kind == MW_RENDERER_DIRECT)
        return r->K + r->B * d1 / T + r->M * mw__filter_mul_zinv(f, d1 * d1 / (T * T), zi);
    {
        /* renderer.h's C(z) divided through by z^3, q = z^-1 */
        double complex num = r->Mp * d1 * d1 * (r->Kc * T + r->Bc * d1);
        double complex den = T * (r->Mp * d1 * d1 + r->Bc * T * (zi - zi * zi) + r->Kc * T * T * zi);
        return num / den;
    }
}

MW_API int mw_renderer_response(const mw_loop *loop, const mw_renderer *r, const double *w, double *re,
                                double *im, size_t len, mw_param_error *err)
{
    mw_filter f;
    size_t i;
    int rc = args(loop, r, MW_VARY_M, &f, err);
    for (i = 0; rc == MW_OK && i < len; i++) {
        double complex c;
        rc = mw__check_range(err, "w", "rad/s", w[i], 0.0, MW_PI / loop->T * (1.0 + 1e-12), 1, 0);
        if (rc != MW_OK)
            break;
        c = c_of(r, &f, loop->T, w[i] * loop->T);
        re[i] = creal(c);
        im[i] = cimag(c);
    }
    return rc;
}

/* ---- the closed loop, affine in the varied parameter ---------------------- */

static void pconst(mw__poly *p, double c)
{
    p->deg = 0;
    p->c[0] = c;
}

static void pmul_pow(mw__poly *p, double a0, double a1, int pw)   /* p *= (a0 + a1 v)^pw */
{
    int j;
    for (j = 0; j < pw; j++)
        mw__poly_mul_lin(p, a1, a0);
}

static void padd(mw__poly *acc, const mw__poly *x, double s)     /* acc += s x */
{
    int j;
    if (x->deg < 0 || s == 0.0)
        return;
    for (j = acc->deg + 1; j <= x->deg; j++)
        acc->c[j] = 0.0;
    if (x->deg > acc->deg)
        acc->deg = x->deg;
    for (j = 0; j <= x->deg; j++)
        acc->c[j] += s * x->c[j];
}

/* H = hn / hd in v: the cascade's sections c (1 + v)/(c + (1 + a) v) (loop.c),
 * any other filter its rows (mw__filter_row_v) */
static void filter_v(const mw_filter *f, mw__poly *hn, mw__poly *hd)
{
    int i;
    pconst(hn, 1.0);
    pconst(hd, 1.0);
    if (f->kind == MW_FILTER_CASCADE) {
        for (i = 0; i < f->order; i++) {
            mw__poly_mul_lin(hn, f->b, f->b);
            mw__poly_mul_lin(hd, 1.0 + f->a, f->b);
        }
        return;
    }
    for (i = 0; i < f->n_sections; i++) {
        double cv[3];
        mw__poly p;
        p.deg = mw__filter_row_v(f->sos[i], cv);
        memcpy(p.c, cv, sizeof cv);
        mw__poly_mul(hn, &p);
        p.deg = mw__filter_row_v(f->sos[i] + 3, cv);
        memcpy(p.c, cv, sizeof cv);
        mw__poly_mul(hd, &p);
    }
}

/* C(v) = (n0 + p n1) / (d0 + p d1) for the varied parameter p */
typedef struct { mw__poly n0, n1, d0, d1; } cform;

static void term(cform *C, int numerator, int is_p, double coef, const mw__poly *t)
{
    mw__poly *dst = numerator ? (is_p ? &C->n1 : &C->n0) : (is_p ? &C->d1 : &C->d0);
    padd(dst, t, is_p ? 1.0 : coef);
}

static void renderer_v(const mw_renderer *r, const mw_filter *f, double T, int vary, cform *C)
{
    mw__poly a, b, c;
    C->n0.deg = C->n1.deg = C->d0.deg = C->d1.deg = -1;
    if (r->kind == MW_RENDERER_DIRECT) {
        /* K + B 2v/(T (1 + v)) + M 4 v^2 hn/(T^2 (1 + v)^2 hd), over T^2 (1 + v)^2 hd */
        mw__poly hn, hd;
        const mw__poly *t[3];
        double coef[3];
        int i;
        filter_v(f, &hn, &hd);
        a = hd; pmul_pow(&a, 1.0, 1.0, 2); mw__poly_scale(&a, T * T);
        b = hd; pmul_pow(&b, 0.0, 1.0, 1); pmul_pow(&b, 1.0, 1.0, 1); mw__poly_scale(&b, 2.0 * T);
        c = hn; pmul_pow(&c, 0.0, 1.0, 2); mw__poly_scale(&c, 4.0);
        C->d0 = a;
        t[MW_VARY_M] = &c; t[MW_VARY_K] = &a; t[MW_VARY_B] = &b;
        coef[MW_VARY_M] = r->M; coef[MW_VARY_K] = r->K; coef[MW_VARY_B] = r->B;
        for (i = 0; i < 3; i++) {
            if (vary == MW__VARY_GAIN)
                padd(&C->n1, t[i], coef[i]);
            else
                term(C, 1, vary == i, coef[i], t[i]);
        }
        return;
    }
    /* indirect: Cn = Mp Kc [4 T v^2 (1 + v)] + Mp Bc [8 v^3],
     * Cd = Mp [4 T v^2 (1 + v)] + Kc [T^3 (1 + v)(1 - v^2)] + Bc [2 T^2 v (1 + v)(1 - v)] */
    {
        mw__poly A, Bp, E, F;
        pconst(&A, 4.0 * T); pmul_pow(&A, 0.0, 1.0, 2); pmul_pow(&A, 1.0, 1.0, 1);
        pconst(&Bp, 8.0); pmul_pow(&Bp, 0.0, 1.0, 3);
        pconst(&E, T * T * T); pmul_pow(&E, 1.0, 1.0, 2); pmul_pow(&E, 1.0, -1.0, 1);
        pconst(&F, 2.0 * T * T); pmul_pow(&F, 0.0, 1.0, 1); pmul_pow(&F, 1.0, 1.0, 1);
        pmul_pow(&F, 1.0, -1.0, 1);
        switch (vary) {
        case MW_VARY_M:               /* p = Mp */
            padd(&C->n1, &A, r->Kc); padd(&C->n1, &Bp, r->Bc);
            C->d1 = A;
            C->d0.deg = -1; padd(&C->d0, &E, r->Kc); padd(&C->d0, &F, r->Bc);
            break;
        case MW_VARY_K:               /* p = Kc */
            padd(&C->n0, &Bp, r->Mp * r->Bc);
            padd(&C->n1, &A, r->Mp);
            padd(&C->d0, &A, r->Mp); padd(&C->d0, &F, r->Bc);
            C->d1 = E;
            break;
        case MW_VARY_B:               /* p = Bc */
            padd(&C->n0, &A, r->Mp * r->Kc);
            padd(&C->n1, &Bp, r->Mp);
            padd(&C->d0, &A, r->Mp); padd(&C->d0, &E, r->Kc);
            C->d1 = F;
            break;
        default:                      /* the whole C times a gain */
            padd(&C->n1, &A, r->Mp * r->Kc); padd(&C->n1, &Bp, r->Mp * r->Bc);
            padd(&C->d0, &A, r->Mp); padd(&C->d0, &E, r->Kc); padd(&C->d0, &F, r->Bc);
            break;
        }
    }
}

static int lowest(const mw__poly *p)
{
    int j;
    for (j = 0; j <= p->deg; j++)
        if (p->c[j] != 0.0)
            return j;
    return MW_POLY_MAX_DEGREE + 1;
}

static void strip(mw__poly *p, int m)
{
    int j;
    if (p->deg < 0)
        return;
    for (j = 0; j + m <= p->deg; j++)
        p->c[j] = p->c[j + m];
    p->deg -= m;
}

/* The loop 1 + G z^-k C = 0 as den + q num, q = p - p0 (so the search is
 * around q = 0), with the factors v common to all terms removed. */
static int renderer_loop(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                         const mw_renderer *r, int vary, double p0, mw__loopfn *L,
                         mw_param_error *err)
{
    double g[2], q[3];
    cform C;
    mw__poly P2, Gn, t, Q0, Q1;
    int rc = mw__loop_build_ex(dev, env, loop, MW_MODEL_DISCRETE, 0, L, err), r2, qdeg, m, k;
    if (rc != MW_OK)
        return rc;
    r2 = L->K > 0.0 ? 2 : (L->Bt > 0.0 ? 1 : 0);
    qdeg = mw__plant_v(L, r2, g, q);
    if (qdeg < 0)
        return mw__param_fail(err, "ke", "the plant's ZOH equivalent overflows", L->K);
    k = loop->delay;
    renderer_v(r, &L->f, L->T, vary, &C);
    /* P2 = v^(2-r) q: G = T^2 Gn (1 - v) / P2 */
    P2.deg = qdeg; memcpy(P2.c, q, sizeof q);
    pmul_pow(&P2, 0.0, 1.0, 2 - r2);
    pconst(&Gn, 1.0); mw__poly_mul_lin(&Gn, g[1], g[0]);
    mw__poly_scale(&Gn, L->T * L->T);
    pmul_pow(&Gn, 1.0, -1.0, 1 + k);                      /* T^2 Gn (1 - v)^(1+k) */
    pmul_pow(&P2, 1.0, 1.0, k);                           /* P2 (1 + v)^k */
    Q0.deg = Q1.deg = -1;
    if (C.d0.deg >= 0) { t = P2; mw__poly_mul(&t, &C.d0); padd(&Q0, &t, 1.0); }
    if (C.n0.deg >= 0) { t = Gn; mw__poly_mul(&t, &C.n0); padd(&Q0, &t, 1.0); }
    if (C.d1.deg >= 0) { t = P2; mw__poly_mul(&t, &C.d1); padd(&Q1, &t, 1.0); }
    if (C.n1.deg >= 0) { t = Gn; mw__poly_mul(&t, &C.n1); padd(&Q1, &t, 1.0); }
    if (Q1.deg < 0)
        return mw__param_fail(err, "vary", "the varied parameter does not enter the loop", (double)vary);
    m = lowest(&Q0) < lowest(&Q1) ? lowest(&Q0) : lowest(&Q1);
    if (Q0.deg < 0)
        m = lowest(&Q1);
    strip(&Q0, m);
    strip(&Q1, m);
    padd(&Q0, &Q1, p0);
    while (Q0.deg >= 0 && Q0.c[Q0.deg] == 0.0)
        Q0.deg--;
    memset(&L->v, 0, sizeof L->v);
    L->v.expanded = 1;
    L->v.num = Q1;
    L->v.den = Q0;
    L->marginal = 0;
    /* where the pole method searches, and the slowest mode the crossings must see */
    /* a mass [kg] scales with Mt, a stiffness with Mt/T^2, a damping with Mt/T */
    L->pscale = vary == MW_VARY_K ? L->Mt / (L->T * L->T) : (vary == MW_VARY_B ? L->Mt / L->T : L->Mt);
    if (vary == MW__VARY_GAIN)
        L->pscale = 1.0;
    L->w_floor = 0.0;
    if (r->kind == MW_RENDERER_INDIRECT)
        L->w_floor = 0.01 * sqrt(r->Kc / (r->Mp + L->Mt));
    else if (r->K > 0.0)
        L->w_floor = 0.01 * sqrt(r->K / L->Mt);
    return MW_OK;
}

static void range_unset(mw_range *out)
{
    out->min = out->max = NAN;
    out->omega_min = out->omega_max = NAN;
    out->given_ok = 0;
}

/* mw__loop_bounds around p0, as a range of p; 0 if p0 itself is unstable */
static int bounds_at(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                     const mw_renderer *r, int vary, int method, double p0, mw_range *out,
                     int *stable, mw_param_error *err)
{
    mw__loopfn L;
    mw_bounds b;
    int rc = renderer_loop(dev, env, loop, r, vary, p0, &L, err);
    if (rc == MW_OK)
        rc = mw__loop_bounds(&L, method, &b);
    if (rc != MW_OK)
        return rc;
    *stable = !(b.M_min == 0.0 && b.M_max == 0.0);
    out->min = p0 + b.M_min;
    out->max = p0 + b.M_max;
    out->omega_min = b.omega_star_neg;
    out->omega_max = b.omega_star_pos;
    return MW_OK;
}

MW_API int mw_renderer_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              const mw_renderer *r, mw_vary vary, int method, mw_range *out,
                              mw_param_error *err)
{
    mw_renderer rr = *r;
    mw_filter f;
    double p0, d;
    int rc = args(loop, r, (int)vary, &f, err), st = 0, side;
    if (rc == MW_OK && (int)vary == MW__VARY_GAIN)
        rc = mw__param_fail(err, "vary", "must be MW_VARY_M (0), MW_VARY_K (1) or MW_VARY_B (2)", (double)vary);
    if (rc == MW_OK && method != MW_BOUNDS_DEFAULT && method != MW_BOUNDS_CROSSINGS && method != MW_BOUNDS_POLES)
        rc = mw__param_fail(err, "method", "must be MW_BOUNDS_DEFAULT (0), MW_BOUNDS_CROSSINGS (1) or MW_BOUNDS_POLES (2)",
                            (double)method);
    if (rc != MW_OK)
        return rc;
    range_unset(out);
    p0 = *param(&rr, (int)vary);
    if (r->kind == MW_RENDERER_DIRECT && r->K == 0.0 && r->B == 0.0 && vary == MW_VARY_M) {
        /* the M renderer itself: stability.h's range around M = 0, to the bit */
        mw_bounds b;
        rc = method == MW_BOUNDS_POLES ? mw_stability_bounds_poles(dev, env, loop, MW_MODEL_DISCRETE, &b, err)
           : method == MW_BOUNDS_CROSSINGS ? mw_stability_bounds_crossings(dev, env, loop, MW_MODEL_DISCRETE, &b, err)
           : mw_stability_bounds(dev, env, loop, MW_MODEL_DISCRETE, &b, err);
        if (rc != MW_OK)
            return rc;
        out->min = b.M_min; out->max = b.M_max;
        out->omega_min = b.omega_star_neg; out->omega_max = b.omega_star_pos;
        out->given_ok = p0 > b.M_min && p0 < b.M_max;
        return MW_OK;
    }
    rc = bounds_at(dev, env, loop, r, (int)vary, method, p0, out, &st, err);
    if (rc != MW_OK || st) {
        out->given_ok = st;
        /* the indirect renderer's parameters live on [0, inf): a range that
         * reaches 0 (within 1e-9 of the given value: the root there is the
         * coupling vanishing, z -> 1) ends at 0 */
        if (rc == MW_OK && r->kind == MW_RENDERER_INDIRECT && out->min < 1e-9 * p0) {
            out->min = 0.0;
            out->omega_min = NAN;
        }
        return rc;
    }
    /* the given value on a boundary (e.g. K = 0 leaves the free translation
     * undamped): the range on the stable side next to it */
    {
        mw__loopfn L;
        rc = renderer_loop(dev, env, loop, r, (int)vary, p0, &L, err);
        d = 1e-9 * (fabs(p0) > L.pscale ? fabs(p0) : L.pscale);
    }
    for (side = 0; rc == MW_OK && side < 2; side++) {
        double p1 = side ? p0 - d : p0 + d;
        if (r->kind == MW_RENDERER_INDIRECT && !(p1 > 0.0) && (int)vary != MW_VARY_B)
            continue;
        rc = bounds_at(dev, env, loop, r, (int)vary, method, p1, out, &st, err);
        if (rc == MW_OK && st) {
            /* the boundary at p0 is exact: the other side is unstable there */
            if (side)
                out->max = p0, out->omega_max = 0.0;
            else
                out->min = p0, out->omega_min = 0.0;
            out->given_ok = 0;
            return MW_OK;
        }
    }
    range_unset(out);
    return rc;
}

MW_API int mw_renderer_radius(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              const mw_renderer *r, double *radius, mw_param_error *err)
{
    mw__loopfn L;
    mw_filter f;
    mw__poly none;
    double re[MW_POLY_MAX_DEGREE], im[MW_POLY_MAX_DEGREE], best = 0.0;
    int i, nr, rc = args(loop, r, MW_VARY_M, &f, err);
    if (rc == MW_OK)
        rc = renderer_loop(dev, env, loop, r, MW__VARY_GAIN, 1.0, &L, err);
    if (rc != MW_OK)
        return rc;
    none.deg = -1;
    nr = mw__char_roots(&L.v.den, &none, 0.0, re, im);
    if (nr < 0)
        return nr;
    for (i = 0; i < nr; i++) {                 /* |z| = |1 + v| / |1 - v| */
        double zr = hypot(1.0 + re[i], im[i]) / hypot(1.0 - re[i], im[i]);
        if (zr > best)
            best = zr;
    }
    *radius = best;
    return MW_OK;
}

/* ---- passivity, eq. 11 with C(z) ------------------------------------------ */

/* R(th) for the renderer: (T/2)/(1 - cos th) Re{(1 - e^{-j th}) C e^{-j k th}};
 * with 1 - e^{-j th} = 2j s e^{-j th/2}, s = sin(th/2), per term of the direct
 * renderer: K: T sin(th/2 + k th)/(2 s); B: -cos((1 + k) th); M: passivity.c. */
typedef struct { const mw_renderer *r; const mw_filter *f; double T; int k; } pctx;

static void r_terms(const pctx *c, double th, double R[3])   /* per unit M, K, B */
{
    double s = sin(0.5 * th);
    R[MW_VARY_M] = mw__passivity_rm(c->f, c->T, c->k, th);
    R[MW_VARY_K] = c->T * sin(0.5 * th + (double)c->k * th) / (2.0 * s);
    R[MW_VARY_B] = -cos((1.0 + (double)c->k) * th);
}

static double r_total(const pctx *c, double th)
{
    if (c->r->kind == MW_RENDERER_DIRECT) {
        double R[3];
        r_terms(c, th, R);
        return c->r->M * R[MW_VARY_M] + c->r->K * R[MW_VARY_K] + c->r->B * R[MW_VARY_B];
    }
    {
        double s = sin(0.5 * th);
        double complex v = I * cexp(-I * (0.5 + (double)c->k) * th) * c_of(c->r, c->f, c->T, th);
        return c->T * creal(v) / (2.0 * s);
    }
}

/* the frequencies where a side's worst case is sought: PASS_SCAN linear
 * points on (0, pi] and a log scan down to 1e-6 of the first */
static double scan_point(int i)
{
    if (i < PASS_SCAN)
        return MW_PI * (double)(i + 1) / PASS_SCAN;
    return MW_PI / PASS_SCAN * pow(1e-6, (double)(i - PASS_SCAN + 1) / 256.0);
}

/* direct renderer: b >= R0 + p R1 for all th; the extreme of (b - R0)/R1 over
 * R1 > 0 (sign = +1, p_max) or R1 < 0 (sign = -1, p_min), golden-refined */
static double ratio(const pctx *c, int vary, double b, double th, double sign, int *ok)
{
    double R[3], r0, r1;
    r_terms(c, th, R);
    r1 = R[vary];
    r0 = c->r->M * R[MW_VARY_M] + c->r->K * R[MW_VARY_K] + c->r->B * R[MW_VARY_B]
       - param_value(c->r, vary) * r1;
    *ok = sign * r1 > 0.0;
    if (sign * r1 < 0.0)
        return HUGE_VAL;                                 /* a bound of the other side */
    if (r1 == 0.0)
        return b - r0 >= 0.0 ? HUGE_VAL : -HUGE_VAL;    /* no bound, or never passive */
    return sign * (b - r0) / r1;                         /* minimised: sign * p */
}

static double side_extreme(const pctx *c, int vary, double b, double sign, double *th_best)
{
    double best = HUGE_VAL, tb = NAN, g = 0.5 * (sqrt(5.0) - 1.0);
    int i, ib = -1, ok;
    for (i = 0; i < PASS_SCAN + 256; i++) {
        double v = ratio(c, vary, b, scan_point(i), sign, &ok);
        if (v < best) {
            best = v; ib = i;
        }
    }
    if (ib < 0)
        return HUGE_VAL;
    tb = scan_point(ib);
    if (ib < PASS_SCAN && MW_FINITE(best)) {
        double lo = ib > 0 ? scan_point(ib - 1) : 1e-9, hi = ib + 1 < PASS_SCAN ? scan_point(ib + 1) : MW_PI;
        while (hi - lo > 1e-12) {
            double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
            if (ratio(c, vary, b, x1, sign, &ok) < ratio(c, vary, b, x2, sign, &ok))
                hi = x2;
            else
                lo = x1;
        }
        if (ratio(c, vary, b, 0.5 * (lo + hi), sign, &ok) < best) {
            tb = 0.5 * (lo + hi);
            best = ratio(c, vary, b, tb, sign, &ok);
        }
    }
    *th_best = tb;
    return best;
}

/* the proxy recursion of the indirect renderer, den(z) = Mp z^2 + (Kc T^2 +
 * Bc T - 2 Mp) z + (Mp - Bc T) (renderer.h's C(z)), has both roots strictly
 * inside the unit circle (Jury). Eq. 11 reads C on the unit circle only: an
 * unstable proxy (Kc T^2 + 2 Bc T >= 4 Mp, or Bc T >= 2 Mp) is not passive
 * whatever the frequency test says, nor an undamped one (Bc = 0: roots on it). */
static int proxy_stable(const mw_renderer *r, double T)
{
    double a1 = (r->Kc * T * T + r->Bc * T - 2.0 * r->Mp) / r->Mp, a0 = (r->Mp - r->Bc * T) / r->Mp;
    return a0 < 1.0 && a0 > -1.0 && fabs(a1) < 1.0 + a0;
}

/* worst-case margin max_th R(th) - b of the renderer as it is (indirect) */
static double pass_margin(const pctx *c, double b)
{
    double best = -HUGE_VAL;
    int i;
    if (!proxy_stable(c->r, c->T))
        return HUGE_VAL;
    for (i = 0; i < PASS_SCAN + 256; i++) {
        double v = r_total(c, scan_point(i)) - b;
        if (v > best)
            best = v;
    }
    return best;
}

MW_API int mw_renderer_passivity(double b, const mw_loop *loop, const mw_renderer *r, mw_vary vary,
                                 mw_range *out, mw_param_error *err)
{
    mw_filter f;
    pctx c;
    double p0, th;
    int rc = mw__check_range(err, "b", "N*s/m", b, 0.0, HUGE_VAL, 0, 1);
    if (rc == MW_OK)
        rc = args(loop, r, (int)vary, &f, err);
    if (rc == MW_OK && (int)vary == MW__VARY_GAIN)
        rc = mw__param_fail(err, "vary", "must be MW_VARY_M (0), MW_VARY_K (1) or MW_VARY_B (2)", (double)vary);
    if (rc != MW_OK)
        return rc;
    c.r = r; c.f = &f; c.T = loop->T; c.k = loop->delay;
    p0 = *param((mw_renderer *)r, (int)vary);
    range_unset(out);
    if (r->kind == MW_RENDERER_DIRECT) {
        double hi = side_extreme(&c, (int)vary, b, 1.0, &th), lo;
        out->max = hi; out->omega_max = MW_FINITE(hi) ? th / c.T : NAN;
        lo = side_extreme(&c, (int)vary, b, -1.0, &th);
        out->min = -lo; out->omega_min = MW_FINITE(lo) ? th / c.T : NAN;
        /* the spring's impedance F/V = K T/(1 - z^-1) has a pole at z = 1
         * (s = 0) with residue K; a pole on the unit circle is passive only
         * with a non-negative residue, which eq. 11's test on 0 < w <= pi/T
         * cannot see: K >= 0. B and M have no pole there. */
        if (vary == MW_VARY_K && out->min < 0.0) {
            out->min = 0.0; out->omega_min = 0.0;
        } else if (vary != MW_VARY_K && r->K < 0.0) {
            range_unset(out);
            return MW_OK;
        }
        if (!(out->min <= out->max)) {
            range_unset(out);
            return MW_OK;
        }
        out->given_ok = p0 >= out->min && p0 <= out->max;
        return MW_OK;
    }
    /* indirect: C is not affine in p; each end by bisection on the
     * worst-case margin between the last passive and the first
     * non-passive value of a geometric walk out from p0. Mp and Kc live on
     * (0, inf), Bc on [0, inf): a walk down that stays passive ends there. */
    {
        mw_renderer rr = *r;
        double *pp = param(&rr, (int)vary), ends[2];
        int side;
        c.r = &rr;
        if (pass_margin(&c, b) > 0.0)
            return MW_OK;                     /* the given value is not passive */
        for (side = 0; side < 2; side++) {
            double in = p0, x = p0;
            int found = 0, it;
            for (it = 0; it < 80 && !found; it++) {
                if (side == 0)
                    x = in > 0.0 ? 2.0 * in : WALK_STEP(c.T, vary);
                else if (in == 0.0)
                    break;                    /* Bc = 0: the end of the domain */
                else
                    x = (vary == MW_VARY_B && in < 1e-12 * WALK_STEP(c.T, vary)) ? 0.0 : 0.5 * in;
                if (side == 1 && vary != MW_VARY_B && x < 1e-12 * p0)
                    break;                    /* passive down to 0 */
                *pp = x;
                if (pass_margin(&c, b) > 0.0)
                    found = 1;
                else
                    in = x;
            }
            if (!found) {
                ends[side] = side ? (vary == MW_VARY_B ? in : 0.0) : HUGE_VAL;
                continue;
            }
            for (it = 0; it < 200 && fabs(x - in) > 1e-12 * fmax(fabs(in), fabs(x)); it++) {
                double mid = 0.5 * (in + x);
                *pp = mid;
                if (pass_margin(&c, b) > 0.0)
                    x = mid;
                else
                    in = mid;
            }
            ends[side] = in;
        }
        out->max = ends[0];
        out->min = ends[1];
        out->given_ok = 1;
    }
    return MW_OK;
}

/* ---- the l1 norm and the noise condition ---------------------------------- */

MW_API int mw_renderer_norm_l1(const mw_loop *loop, const mw_renderer *r, double rel_tol, double *l1,
                               double *tail_bound, mw_param_error *err)
{
    mw_filter f;
    double T = loop->T;
    int rc = args(loop, r, MW_VARY_M, &f, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "rel_tol", "", rel_tol, 1e-15, 1.0, 0, 1);
    if (rc != MW_OK)
        return rc;
    if (r->kind == MW_RENDERER_DIRECT) {
        /* c[0] = K + B/T + M g0, c[1] = -B/T + M g1, c[k] = M g[k] beyond,
         * g the impulse response of D H (g0 = h0/T^2, g1 = (h1 - 2 h0)/T^2) */
        double h[2], g0, g1, gl1 = 0.0, gt = 0.0;
        mw_filter_impulse(&f, h, 2);
        g0 = h[0] / (T * T);
        g1 = (h[1] - 2.0 * h[0]) / (T * T);
        if (r->M != 0.0) {
            rc = mw_filter_norm_l1_sum(&f, rel_tol, &gl1, &gt, NULL, err);
            if (rc != MW_OK)
                return rc;
        }
        *l1 = fabs(r->K + r->B / T + r->M * g0) + fabs(-r->B / T + r->M * g1)
            + fabs(r->M) * (gl1 - fabs(g0) - fabs(g1));
        if (*l1 < 0.0)
            *l1 = 0.0;
        *tail_bound = fabs(r->M) * gt;
        return MW_OK;
    }
    {
        /* renderer.h's C in q = z^-1, divided by T Mp (a0 = 1) */
        double Mp = r->Mp, Kc = r->Kc, Bc = r->Bc, s = 1.0 / (T * Mp);
        double b[4], a[4], disc, rad;
        /* numerator Mp (1 - q)^2 (Kc T + Bc - Bc q) */
        b[0] = Mp * (Kc * T + Bc) * s;
        b[1] = Mp * (-2.0 * (Kc * T + Bc) - Bc) * s;
        b[2] = Mp * ((Kc * T + Bc) + 2.0 * Bc) * s;
        b[3] = -Mp * Bc * s;
        /* denominator T (Mp (1 - q)^2 + Bc T (q - q^2) + Kc T^2 q) */
        a[0] = 1.0;
        a[1] = T * (-2.0 * Mp + Bc * T + Kc * T * T) * s;
        a[2] = T * (Mp - Bc * T) * s;
        a[3] = 0.0;
        /* the proxy against a fixed device, z^2 + a1 z + a2 */
        disc = a[1] * a[1] - 4.0 * a[2];
        rad = disc >= 0.0 ? fmax(fabs(-a[1] + sqrt(disc)), fabs(-a[1] - sqrt(disc))) / 2.0 : sqrt(a[2]);
        /* z^2 + a1 z + a2, a2 = 1 - Bc T/Mp, a1 = -2 + Bc T/Mp + Kc T^2/Mp: inside
         * the unit circle iff 0 < Bc T/Mp < 2 and 0 < Kc T^2/Mp < 4 - 2 Bc T/Mp
         * (Jury); the refusal names the key that breaks it */
        if (!(rad < 1.0) && !(Bc * T / Mp > 0.0) && Kc * T * T / Mp < 4.0)
            return mw__param_fail(err, "Bc", "must be > 0: with no coupling damping the proxy oscillates "
                                  "on its coupling undamped (poles on the unit circle)", Bc);
        if (!(rad < 1.0) && !(Bc * T / Mp < 2.0) && Kc * T * T / Mp < 4.0)
            return mw__param_fail(err, "Bc", "the proxy on its coupling is unstable: Bc T/Mp must be < 2; "
                                  "Bc T/Mp", Bc * T / Mp);
        if (!(rad < 1.0))
            return mw__param_fail(err, "Kc", "the proxy on its coupling is unstable (pole radius >= 1): "
                                  "Kc T^2/Mp + 2 Bc T/Mp must be < 4; Kc T^2/Mp", Kc * T * T / Mp);
        rc = mw__rational_l1(b, a, 3, rel_tol, l1, tail_bound);
        if (rc == MW_ENOCONV)
            return mw__param_fail(err, "Mp", "the proxy's response decays too slowly to bound; pole radius", rad);
        return rc;
    }
}

/* ---- effective impedance, eq. 40 with C(z) -------------------------------- */

MW_API int mw_renderer_impedance(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                 const mw_renderer *r, const double *w, double *re, double *im,
                                 size_t len, mw_param_error *err)
{
    mw_filter f;
    size_t i;
    int rc = args(loop, r, MW_VARY_M, &f, err);
    if (rc == MW_OK)
        rc = mw_device_check(dev, err);
    if (rc == MW_OK)
        rc = mw_env_check(env, err);
    for (i = 0; rc == MW_OK && i < len; i++) {
        double th, T = loop->T;
        double complex s, Z, ctrl;
        rc = mw__check_range(err, "w", "rad/s", w[i], 0.0, HUGE_VAL, 1, 1);
        if (rc != MW_OK)
            break;
        s = I * w[i];
        th = w[i] * T;
        ctrl = c_of(r, &f, T, th) * cexp(-I * th * (double)loop->delay) * (1.0 - cexp(-I * th)) / (I * th);
        Z = (dev->m + env->me) * s + (dev->b + env->be) + env->ke / s + ctrl / s;
        re[i] = creal(Z);
        im[i] = cimag(Z);
    }
    return rc;
}

/* ---- describing-function limit cycle ------------------------------------ */

MW_API int mw_renderer_limit_cycle(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                   const mw_renderer *r, double delta, mw_limit_cycle *out,
                                   mw_param_error *err)
{
    mw__loopfn L;
    mw_filter f;
    mw_bounds b;
    double gmax;
    int rc = args(loop, r, MW_VARY_M, &f, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = renderer_loop(dev, env, loop, r, MW__VARY_GAIN, 1.0, &L, err);
    if (rc == MW_OK)
        rc = mw__loop_bounds(&L, MW_BOUNDS_DEFAULT, &b);
    if (rc != MW_OK)
        return rc;
    out->exists = 0;
    out->A = out->amplitude_m = out->omega = out->frequency_hz = NAN;
    out->loop_stable = !(b.M_min == 0.0 && b.M_max == 0.0);
    gmax = 1.0 + b.M_max;              /* the critical gain above the loop's own 1 */
    if (!out->loop_stable || !MW_FINITE(gmax) || !(b.omega_star_pos > 0.0))
        return MW_OK;
    out->exists = 1;
    out->A = 2.0 / (MW_PI * gmax);     /* N(A) = 2/(pi A) = g_max */
    out->amplitude_m = out->A * delta;
    out->omega = b.omega_star_pos;
    out->frequency_hz = out->omega / (2.0 * MW_PI);
    return MW_OK;
}
