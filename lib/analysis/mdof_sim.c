/* SPDX-License-Identifier: BSD-3-Clause */
/* mdof_sim.c: the nonlinear n-DOF device in closed loop with the n-axis law
 * (mdof_sim.h): lumped point-mass devices by Taylor jets, RK4 with substeps,
 * ZOH, delay, quantized encoders, regularised Coulomb friction. */
#include <string.h>
#include "mwidth/mdof_sim.h"
#include "internal.h"

#define NMAX MW_MDOF_SIM_MAX
#define KMAX 12                  /* lumped points per device */

/* ---- second-order Taylor jets: v + d s + h s^2 ---------------------------
 * With q = q0 + s u, a point p(q) gives p = p(q0), d = J u, h = u^T H u / 2,
 * so J e_j is d for u = e_j and J' q' = 2 h for u = q': exact to rounding,
 * no step size to choose. */
typedef struct jet { double v, d, h; } jet;

static jet jc(double c) { jet r; r.v = c; r.d = 0.0; r.h = 0.0; return r; }
static jet jadd(jet a, jet b) { jet r; r.v = a.v + b.v; r.d = a.d + b.d; r.h = a.h + b.h; return r; }
static jet jsub(jet a, jet b) { jet r; r.v = a.v - b.v; r.d = a.d - b.d; r.h = a.h - b.h; return r; }
static jet jscale(jet a, double c) { jet r; r.v = c * a.v; r.d = c * a.d; r.h = c * a.h; return r; }
static jet jmul(jet a, jet b)
{
    jet r;
    r.v = a.v * b.v;
    r.d = a.v * b.d + a.d * b.v;
    r.h = a.v * b.h + a.d * b.d + a.h * b.v;
    return r;
}
static jet jdiv(jet a, jet b)
{
    jet r;
    r.v = a.v / b.v;
    r.d = (a.d - r.v * b.d) / b.v;
    r.h = (a.h - r.v * b.h - r.d * b.d) / b.v;
    return r;
}
static jet jsqrt(jet a)
{
    jet r;
    r.v = sqrt(a.v);
    r.d = a.d / (2.0 * r.v);
    r.h = (a.h - r.d * r.d) / (2.0 * r.v);
    return r;
}
static jet jsin(jet a)
{
    double s = sin(a.v), c = cos(a.v);
    jet r;
    r.v = s;
    r.d = c * a.d;
    r.h = c * a.h - 0.5 * s * a.d * a.d;
    return r;
}
static jet jcos(jet a)
{
    double s = sin(a.v), c = cos(a.v);
    jet r;
    r.v = c;
    r.d = -s * a.d;
    r.h = -s * a.h - 0.5 * c * a.d * a.d;
    return r;
}
/* a + t (b - a) */
static jet jlerp(jet a, jet b, double t) { return jadd(a, jscale(jsub(b, a), t)); }

/* ---- lumped point-mass devices ------------------------------------------ */
#define GAUSS 0.21132486540518711775   /* (1 - 1/sqrt 3) / 2 */

typedef int (*points_fn)(const void *ctx, const jet *q, jet *p);

typedef struct lumped {
    int n, dim, K;               /* joints, point dimension, points (the handle last) */
    double mass[KMAX], rotor[NMAX];
    points_fn points;
} lumped;

/* positions (pos, K*dim) and the point Jacobians (Jp, K*dim x n) at q */
static int lumped_jac(const lumped *L, const void *ctx, const double *q, double *pos, double *Jp)
{
    jet qj[NMAX], p[KMAX * 3];
    int i, j, rows = L->K * L->dim;
    for (j = 0; j < L->n; j++) {
        int r;
        for (i = 0; i < L->n; i++) {
            qj[i] = jc(q[i]);
            qj[i].d = i == j ? 1.0 : 0.0;
        }
        r = L->points(ctx, qj, p);
        if (r != MW_OK)
            return r;
        for (i = 0; i < rows; i++) {
            Jp[i * L->n + j] = p[i].d;
            if (j == 0 && pos)
                pos[i] = p[i].v;
        }
    }
    return MW_OK;
}

static int lumped_mass(const lumped *L, const void *ctx, const double *q, double *M)
{
    double Jp[KMAX * 3 * NMAX];
    int a, b, k, e, n = L->n, rc = lumped_jac(L, ctx, q, NULL, Jp);
    if (rc != MW_OK)
        return rc;
    for (a = 0; a < n; a++)
        for (b = 0; b < n; b++) {
            double s = a == b ? L->rotor[a] : 0.0;
            for (k = 0; k < L->K; k++)
                for (e = 0; e < L->dim; e++)
                    s += L->mass[k] * Jp[(k * L->dim + e) * n + a] * Jp[(k * L->dim + e) * n + b];
            M[a * n + b] = s;
        }
    return MW_OK;
}

/* h = sum m_k J_k^T (J_k' q'), the point masses' Coriolis and centrifugal torque */
static int lumped_bias(const lumped *L, const void *ctx, const double *q, const double *qd, double *h)
{
    double Jp[KMAX * 3 * NMAX];
    jet qj[NMAX], p[KMAX * 3];
    int a, i, k, e, n = L->n, rc = lumped_jac(L, ctx, q, NULL, Jp);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        qj[i] = jc(q[i]);
        qj[i].d = qd[i];
    }
    rc = L->points(ctx, qj, p);
    if (rc != MW_OK)
        return rc;
    for (a = 0; a < n; a++) {
        double s = 0.0;
        for (k = 0; k < L->K; k++)
            for (e = 0; e < L->dim; e++)
                s += L->mass[k] * Jp[(k * L->dim + e) * n + a] * (2.0 * p[k * L->dim + e].h);
        h[a] = s;
    }
    return MW_OK;
}

static int lumped_handle_jac(const lumped *L, const void *ctx, const double *q, double *J)
{
    double Jp[KMAX * 3 * NMAX];
    int rc = lumped_jac(L, ctx, q, NULL, Jp);
    if (rc == MW_OK)
        memcpy(J, &Jp[(L->K - 1) * L->dim * L->n], sizeof(double) * (size_t)(L->dim * L->n));
    return rc;
}

static int lumped_fk(const lumped *L, const void *ctx, const double *q, double *x)
{
    jet qj[NMAX], p[KMAX * 3];
    int i, rc;
    for (i = 0; i < L->n; i++)
        qj[i] = jc(q[i]);
    rc = L->points(ctx, qj, p);
    for (i = 0; rc == MW_OK && i < L->dim; i++)
        x[i] = p[(L->K - 1) * L->dim + i].v;
    return rc;
}

/* the four table entries of a lumped device, from its describe function */
#define LUMPED_TABLE(NAME) \
    static int NAME##_mass(const void *ctx, const double *q, double *M) \
    { lumped L; NAME##_describe(ctx, &L); return lumped_mass(&L, ctx, q, M); } \
    static int NAME##_bias(const void *ctx, const double *q, const double *qd, double *h) \
    { lumped L; NAME##_describe(ctx, &L); return lumped_bias(&L, ctx, q, qd, h); } \
    static int NAME##_jac(const void *ctx, const double *q, double *J) \
    { lumped L; NAME##_describe(ctx, &L); return lumped_handle_jac(&L, ctx, q, J); } \
    static int NAME##_fk(const void *ctx, const double *q, double *x) \
    { lumped L; NAME##_describe(ctx, &L); return lumped_fk(&L, ctx, q, x); }

static void link_masses(lumped *L, int k, double m)
{
    L->mass[k] = L->mass[k + 1] = 0.5 * m;
}

/* the link from (ax, ay) to (bx, by): its two Gauss points, where
 * link_masses puts half its mass each, into p[0..3] (x, y, x, y) */
static void link_points(jet *p, jet ax, jet ay, jet bx, jet by)
{
    p[0] = jlerp(ax, bx, GAUSS);       p[1] = jlerp(ay, by, GAUSS);
    p[2] = jlerp(ax, bx, 1.0 - GAUSS); p[3] = jlerp(ay, by, 1.0 - GAUSS);
}

/* planar 2-link */
static int planar2_points(const void *ctx, const jet *q, jet *p)
{
    const mw_mdof_planar2 *d = (const mw_mdof_planar2 *)ctx;
    jet o = jc(0.0), x1 = jscale(jcos(q[0]), d->l1), y1 = jscale(jsin(q[0]), d->l1);
    jet q12 = jadd(q[0], q[1]);
    jet x2 = jadd(x1, jscale(jcos(q12), d->l2)), y2 = jadd(y1, jscale(jsin(q12), d->l2));
    link_points(p, o, o, x1, y1);
    link_points(p + 4, x1, y1, x2, y2);
    p[8] = x2;                        p[9] = y2;
    return MW_OK;
}

static void planar2_describe(const void *ctx, lumped *L)
{
    const mw_mdof_planar2 *d = (const mw_mdof_planar2 *)ctx;
    L->n = 2; L->dim = 2; L->K = 5; L->points = planar2_points;
    link_masses(L, 0, d->m1);
    link_masses(L, 2, d->m2);
    L->mass[4] = d->m_handle;
    L->rotor[0] = d->rotor[0];
    L->rotor[1] = d->rotor[1];
}
LUMPED_TABLE(planar2)

/* five-bar pantograph: the handle where the circles a2 about p2 and a3 about
 * p4 meet, p2 + (A d + h (dy, -dx))/L, d = p4 - p2: with p4 left of p2 the
 * handle is above the elbows (the working branch, as mdof_devices.py) */
static int pantograph_points(const void *ctx, const jet *q, jet *p)
{
    const mw_mdof_pantograph *d = (const mw_mdof_pantograph *)ctx;
    jet p2x = jscale(jcos(q[0]), d->a1), p2y = jscale(jsin(q[0]), d->a1);
    jet p4x = jsub(jscale(jcos(q[1]), d->a4), jc(d->a5)), p4y = jscale(jsin(q[1]), d->a4);
    jet dx = jsub(p4x, p2x), dy = jsub(p4y, p2y);
    jet L2 = jadd(jmul(dx, dx), jmul(dy, dy)), L, A, hh, h, p3x, p3y;
    jet o1x = jc(0.0), o5x = jc(-d->a5), oy = jc(0.0);
    if (!(L2.v > 0.0))
        return MW_ERANGE;
    L = jsqrt(L2);
    A = jdiv(jadd(jc(d->a2 * d->a2 - d->a3 * d->a3), L2), jscale(L, 2.0));
    hh = jsub(jc(d->a2 * d->a2), jmul(A, A));
    if (!(hh.v > 0.0))                 /* out of reach, or exactly singular */
        return MW_ERANGE;
    h = jsqrt(hh);
    p3x = jadd(p2x, jdiv(jadd(jmul(A, dx), jmul(h, dy)), L));     /* normal (dy, -dx)/L */
    p3y = jadd(p2y, jdiv(jsub(jmul(A, dy), jmul(h, dx)), L));
    link_points(p, o1x, oy, p2x, p2y);
    link_points(p + 4, o5x, oy, p4x, p4y);
    link_points(p + 8, p2x, p2y, p3x, p3y);
    link_points(p + 12, p4x, p4y, p3x, p3y);
    p[16] = p3x;                         p[17] = p3y;
    return MW_OK;
}

static void pantograph_describe(const void *ctx, lumped *L)
{
    const mw_mdof_pantograph *d = (const mw_mdof_pantograph *)ctx;
    L->n = 2; L->dim = 2; L->K = 9; L->points = pantograph_points;
    link_masses(L, 0, d->m_prox);
    link_masses(L, 2, d->m_prox);
    link_masses(L, 4, d->m_dist);
    link_masses(L, 6, d->m_dist);
    L->mass[8] = d->m_handle;
    L->rotor[0] = L->rotor[1] = d->rotor;
}
LUMPED_TABLE(pantograph)

/* Phantom: the point s1 along l1 and then s2 along l2 */
static void phantom_at(double l1, double l2, const jet *q, double s1, double s2, jet *p)
{
    jet r = jadd(jscale(jcos(q[1]), s1 * l1), jscale(jsin(q[2]), s2 * l2));
    jet h = jsub(jscale(jsin(q[1]), s1 * l1), jscale(jcos(q[2]), s2 * l2));
    p[0] = jmul(jsin(q[0]), r);
    p[1] = jadd(h, jc(l2));
    p[2] = jsub(jmul(jcos(q[0]), r), jc(l1));
}

static int phantoml_points(const void *ctx, const jet *q, jet *p)
{
    const mw_mdof_phantom_lumped *d = (const mw_mdof_phantom_lumped *)ctx;
    phantom_at(d->l1, d->l2, q, GAUSS, 0.0, &p[0]);
    phantom_at(d->l1, d->l2, q, 1.0 - GAUSS, 0.0, &p[3]);
    phantom_at(d->l1, d->l2, q, 1.0, GAUSS, &p[6]);
    phantom_at(d->l1, d->l2, q, 1.0, 1.0 - GAUSS, &p[9]);
    phantom_at(d->l1, d->l2, q, 1.0, 1.0, &p[12]);
    return MW_OK;
}

static void phantoml_describe(const void *ctx, lumped *L)
{
    const mw_mdof_phantom_lumped *d = (const mw_mdof_phantom_lumped *)ctx;
    L->n = 3; L->dim = 3; L->K = 5; L->points = phantoml_points;
    link_masses(L, 0, d->m1);
    link_masses(L, 2, d->m2);
    L->mass[4] = d->m_handle;
    L->rotor[0] = d->rotor[0];
    L->rotor[1] = d->rotor[1];
    L->rotor[2] = d->rotor[2];
}
LUMPED_TABLE(phantoml)

/* The Phantom of Cavusoglu et al. (2002): M depends on q2, q3 only,
 *   m11 = k0 + k2 cos 2q2 + k3 cos 2q3 + kx cos q2 sin q3,
 *   m23 = -kx/2 sin(q2 - q3), m22, m33 constant, m12 = m13 = 0
 * (k0 ... m33 from the paper's parameters, mdof_devices.py). */
typedef struct phantom_k { double k0, k2, k3, kx, m22, m33; } phantom_k;

static phantom_k phantom_coeffs(const mw_mdof_phantom *p)
{
    phantom_k k;
    double l1 = p->l1, l2 = p->l2, l3 = p->l3, ma = p->ma, mc = p->mc;
    k.k0 = (4 * p->Iayy + 4 * p->Iazz + 8 * p->Ibaseyy + 4 * p->Ibeyy + 4 * p->Ibezz + 4 * p->Icyy
            + 4 * p->Iczz + 4 * p->Idfyy + 4 * p->Idfzz + 4 * l1 * l1 * ma + l2 * l2 * ma
            + l1 * l1 * mc + 4 * l3 * l3 * mc) / 8;
    k.k2 = (4 * p->Ibeyy - 4 * p->Ibezz + 4 * p->Icyy - 4 * p->Iczz + l1 * l1 * (4 * ma + mc)) / 8;
    k.k3 = (4 * p->Iayy - 4 * p->Iazz + 4 * p->Idfyy - 4 * p->Idfzz - l2 * l2 * ma - 4 * l3 * l3 * mc) / 8;
    k.kx = l1 * (l2 * ma + l3 * mc);
    k.m22 = (4 * (p->Ibexx + p->Icxx + l1 * l1 * ma) + l1 * l1 * mc) / 4;
    k.m33 = (4 * p->Iaxx + 4 * p->Idfxx + l2 * l2 * ma + 4 * l3 * l3 * mc) / 4;
    return k;
}

static int phantom_mass(const void *ctx, const double *q, double *M)
{
    const mw_mdof_phantom *p = (const mw_mdof_phantom *)ctx;
    phantom_k k = phantom_coeffs(p);
    double m23 = -0.5 * k.kx * sin(q[1] - q[2]);
    M[0] = k.k0 + k.k2 * cos(2 * q[1]) + k.k3 * cos(2 * q[2]) + k.kx * cos(q[1]) * sin(q[2]) + p->rotor[0];
    M[1] = M[2] = M[3] = M[6] = 0.0;
    M[4] = k.m22 + p->rotor[1];
    M[5] = M[7] = m23;
    M[8] = k.m33 + p->rotor[2];
    return MW_OK;
}

/* h_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) q'_j q'_k, dM/dq analytic */
static int phantom_bias(const void *ctx, const double *q, const double *qd, double *h)
{
    phantom_k k = phantom_coeffs((const mw_mdof_phantom *)ctx);
    double dM[3][9] = { { 0 } };     /* dM[k] = dM/dq_k, row-major 3x3 */
    double c23 = 0.5 * k.kx * cos(q[1] - q[2]);
    int i, j, l;
    dM[1][0] = -2 * k.k2 * sin(2 * q[1]) - k.kx * sin(q[1]) * sin(q[2]);
    dM[2][0] = -2 * k.k3 * sin(2 * q[2]) + k.kx * cos(q[1]) * cos(q[2]);
    dM[1][5] = dM[1][7] = -c23;
    dM[2][5] = dM[2][7] = c23;
    for (i = 0; i < 3; i++) {
        double s = 0.0;
        for (j = 0; j < 3; j++)
            for (l = 0; l < 3; l++)
                s += (dM[l][i * 3 + j] - 0.5 * dM[i][j * 3 + l]) * qd[j] * qd[l];
        h[i] = s;
    }
    return MW_OK;
}

static int phantom_jac(const void *ctx, const double *q, double *J)
{
    const mw_mdof_phantom *p = (const mw_mdof_phantom *)ctx;
    double s1 = sin(q[0]), c1 = cos(q[0]), s2 = sin(q[1]), c2 = cos(q[1]), s3 = sin(q[2]), c3 = cos(q[2]);
    double r = p->l1 * c2 + p->l2 * s3;
    J[0] = c1 * r;  J[1] = -p->l1 * s1 * s2; J[2] = p->l2 * s1 * c3;
    J[3] = 0.0;     J[4] = p->l1 * c2;       J[5] = p->l2 * s3;
    J[6] = -s1 * r; J[7] = -p->l1 * c1 * s2; J[8] = p->l2 * c1 * c3;
    return MW_OK;
}

static int phantom_fk(const void *ctx, const double *q, double *x)
{
    const mw_mdof_phantom *p = (const mw_mdof_phantom *)ctx;
    double r = p->l1 * cos(q[1]) + p->l2 * sin(q[2]);
    x[0] = sin(q[0]) * r;
    x[1] = p->l2 - p->l2 * cos(q[2]) + p->l1 * sin(q[1]);
    x[2] = -p->l1 + cos(q[0]) * r;
    return MW_OK;
}

MW_API void mw_mdof_planar2_default(mw_mdof_planar2 *p)
{
    p->l1 = p->l2 = 0.1;
    p->m1 = p->m2 = 0.05;
    p->m_handle = 0.01;
    p->rotor[0] = p->rotor[1] = 1e-5;
}

MW_API void mw_mdof_pantograph_default(mw_mdof_pantograph *p)
{
    p->a1 = p->a4 = 0.06;
    p->a2 = p->a3 = 0.08;
    p->a5 = 0.04;
    p->m_prox = 0.015;
    p->m_dist = 0.010;
    p->m_handle = 0.005;
    p->rotor = 2e-6;
}

MW_API void mw_mdof_phantom_default(mw_mdof_phantom *p)
{
    p->l1 = 0.215;
    p->l2 = 0.170;
    p->l3 = 0.0325;
    p->ma = 0.0202;
    p->mc = 0.0249;
    p->Iaxx = 0.4864e-4; p->Iayy = 0.001843e-4; p->Iazz = 0.4864e-4;
    p->Icxx = 0.959e-4;  p->Icyy = 0.959e-4;    p->Iczz = 0.0051e-4;
    p->Ibexx = 11.09e-4; p->Ibeyy = 10.06e-4;   p->Ibezz = 0.591e-4;
    p->Idfxx = 7.11e-4;  p->Idfyy = 0.629e-4;   p->Idfzz = 6.246e-4;
    p->Ibaseyy = 11.87e-4;
    p->rotor[0] = p->rotor[1] = p->rotor[2] = 0.0;
}

MW_API void mw_mdof_phantom_lumped_default(mw_mdof_phantom_lumped *p)
{
    p->l1 = p->l2 = 0.215;
    p->m1 = 0.040;
    p->m2 = 0.035;
    p->m_handle = 0.010;
    p->rotor[0] = 5e-4;
    p->rotor[1] = p->rotor[2] = 3.5e-4;
}

static int positive(mw_param_error *err, const char *f, double v, const char *unit)
{
    return mw__check_range(err, f, unit, v, 0.0, HUGE_VAL, 1, 1);
}

static int nonneg(mw_param_error *err, const char *f, double v, const char *unit)
{
    return mw__check_range(err, f, unit, v, 0.0, HUGE_VAL, 0, 1);
}

static void table(mw_mdof_dev *dev, int n, int m, const void *ctx)
{
    dev->n = n;
    dev->m = m;
    dev->ctx = ctx;
}

MW_API int mw_mdof_dev_planar2(mw_mdof_dev *dev, const mw_mdof_planar2 *p, mw_param_error *err)
{
    int rc = positive(err, "l1", p->l1, "m");
    if (rc == MW_OK) rc = positive(err, "l2", p->l2, "m");
    if (rc == MW_OK) rc = nonneg(err, "m1", p->m1, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m2", p->m2, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m_handle", p->m_handle, "kg");
    if (rc == MW_OK) rc = nonneg(err, "rotor[0]", p->rotor[0], "kg*m^2");
    if (rc == MW_OK) rc = nonneg(err, "rotor[1]", p->rotor[1], "kg*m^2");
    if (rc != MW_OK)
        return rc;
    table(dev, 2, 2, p);
    dev->mass = planar2_mass; dev->bias = planar2_bias; dev->jacobian = planar2_jac; dev->fk = planar2_fk;
    return MW_OK;
}

MW_API int mw_mdof_dev_pantograph(mw_mdof_dev *dev, const mw_mdof_pantograph *p, mw_param_error *err)
{
    int rc = positive(err, "a1", p->a1, "m");
    if (rc == MW_OK) rc = positive(err, "a2", p->a2, "m");
    if (rc == MW_OK) rc = positive(err, "a3", p->a3, "m");
    if (rc == MW_OK) rc = positive(err, "a4", p->a4, "m");
    if (rc == MW_OK) rc = positive(err, "a5", p->a5, "m");
    if (rc == MW_OK) rc = nonneg(err, "m_prox", p->m_prox, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m_dist", p->m_dist, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m_handle", p->m_handle, "kg");
    if (rc == MW_OK) rc = nonneg(err, "rotor", p->rotor, "kg*m^2");
    if (rc != MW_OK)
        return rc;
    table(dev, 2, 2, p);
    dev->mass = pantograph_mass; dev->bias = pantograph_bias; dev->jacobian = pantograph_jac;
    dev->fk = pantograph_fk;
    return MW_OK;
}

MW_API int mw_mdof_dev_phantom(mw_mdof_dev *dev, const mw_mdof_phantom *p, mw_param_error *err)
{
    static const char *const names[16] = { "ma", "mc", "Iaxx", "Iayy", "Iazz", "Icxx", "Icyy", "Iczz",
                                           "Ibexx", "Ibeyy", "Ibezz", "Idfxx", "Idfyy", "Idfzz",
                                           "Ibaseyy", "rotor" };
    const double v[18] = { p->ma, p->mc, p->Iaxx, p->Iayy, p->Iazz, p->Icxx, p->Icyy, p->Iczz,
                           p->Ibexx, p->Ibeyy, p->Ibezz, p->Idfxx, p->Idfyy, p->Idfzz, p->Ibaseyy,
                           p->rotor[0], p->rotor[1], p->rotor[2] };
    int i, rc = positive(err, "l1", p->l1, "m");
    if (rc == MW_OK) rc = positive(err, "l2", p->l2, "m");
    if (rc == MW_OK) rc = positive(err, "l3", p->l3, "m");
    for (i = 0; rc == MW_OK && i < 18; i++)
        rc = nonneg(err, names[i < 15 ? i : 15], v[i], i < 2 ? "kg" : "kg*m^2");
    if (rc != MW_OK)
        return rc;
    table(dev, 3, 3, p);
    dev->mass = phantom_mass; dev->bias = phantom_bias; dev->jacobian = phantom_jac; dev->fk = phantom_fk;
    return MW_OK;
}

MW_API int mw_mdof_dev_phantom_lumped(mw_mdof_dev *dev, const mw_mdof_phantom_lumped *p, mw_param_error *err)
{
    int rc = positive(err, "l1", p->l1, "m"), i;
    static const char *const rn[3] = { "rotor[0]", "rotor[1]", "rotor[2]" };
    if (rc == MW_OK) rc = positive(err, "l2", p->l2, "m");
    if (rc == MW_OK) rc = nonneg(err, "m1", p->m1, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m2", p->m2, "kg");
    if (rc == MW_OK) rc = nonneg(err, "m_handle", p->m_handle, "kg");
    for (i = 0; rc == MW_OK && i < 3; i++)
        rc = nonneg(err, rn[i], p->rotor[i], "kg*m^2");
    if (rc != MW_OK)
        return rc;
    table(dev, 3, 3, p);
    dev->mass = phantoml_mass; dev->bias = phantoml_bias; dev->jacobian = phantoml_jac; dev->fk = phantoml_fk;
    return MW_OK;
}

/* ---- the simulator ------------------------------------------------------ */
MW_API void mw_mdof_sim_config_default(mw_mdof_sim_config *cfg)
{
    int i;
    memset(cfg, 0, sizeof *cfg);
    cfg->T = 1e-3;
    cfg->substeps = 10;
    cfg->quantize = 1;
    cfg->control = 1;
    cfg->v_c = 1e-3;
    for (i = 0; i < NMAX; i++)
        cfg->delta[i] = 1e-6;
    cfg->qd_max = 1e3;
    mw_law_config_default(&cfg->law);
}

/* symmetric, finite, with a diagonal >= 0 (a cheap necessary condition of
 * positive semidefinite; the integrator stays correct either way) */
static int sym_psd_diag(mw_param_error *err, const char *f, const double *A, int d)
{
    int i, j;
    for (i = 0; i < d; i++)
        for (j = 0; j < d; j++) {
            if (!MW_FINITE(A[i * d + j]))
                return mw__param_fail(err, f, "must be finite", A[i * d + j]);
            if (A[i * d + j] != A[j * d + i])
                return mw__param_fail(err, f, "must be symmetric", A[i * d + j]);
        }
    for (i = 0; i < d; i++)
        if (A[i * d + i] < 0.0)
            return mw__param_fail(err, f, "must be positive semidefinite (a diagonal entry < 0)", A[i * d + i]);
    return MW_OK;
}

MW_API int mw_mdof_sim_config_check(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg,
                                    mw_param_error *err)
{
    int i, n, m, rc = mw__check_range(err, "n", "", (double)dev->n, 1, NMAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "", (double)dev->m, 1, NMAX, 0, 0);
    if (rc == MW_OK && (!dev->mass || !dev->bias || !dev->jacobian || !dev->fk))
        rc = mw__param_fail(err, "dev", "every device function must be given", 0.0);
    if (rc != MW_OK)
        return rc;
    n = dev->n;
    m = dev->m;
    rc = mw__check_range(err, "T", "s", cfg->T, 1e-6, 1.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "substeps", "", (double)cfg->substeps, 1, 10000, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delay", "samples", (double)cfg->delay, 0, MW_MDOF_SIM_MAX_DELAY, 0, 0);
    if (rc == MW_OK && cfg->quantize != 0 && cfg->quantize != 1)
        rc = mw__param_fail(err, "quantize", "must be 0 or 1", (double)cfg->quantize);
    if (rc == MW_OK && cfg->control != 0 && cfg->control != 1)
        rc = mw__param_fail(err, "control", "must be 0 or 1", (double)cfg->control);
    if (rc == MW_OK)
        rc = positive(err, "v_c", cfg->v_c, "rad/s");
    if (rc == MW_OK)
        rc = positive(err, "qd_max", cfg->qd_max, "rad/s");
    for (i = 0; rc == MW_OK && i < n; i++) {
        rc = nonneg(err, "c", cfg->c[i], "N*m");
        if (rc == MW_OK)
            rc = positive(err, "delta", cfg->delta[i], "rad");
        if (rc == MW_OK)
            rc = mw__check_range(err, "q0", "rad", cfg->q0[i], -HUGE_VAL, HUGE_VAL, 1, 1);
        if (rc == MW_OK)
            rc = mw__check_range(err, "qd0", "rad/s", cfg->qd0[i], -HUGE_VAL, HUGE_VAL, 1, 1);
    }
    for (i = 0; rc == MW_OK && i < m; i++)
        rc = mw__check_range(err, "x_rest", "m", cfg->x_rest[i], -HUGE_VAL, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = sym_psd_diag(err, "B", cfg->B, n);
    if (rc == MW_OK)
        rc = sym_psd_diag(err, "Ke", cfg->Ke, m);
    if (rc == MW_OK)
        rc = sym_psd_diag(err, "Be", cfg->Be, m);
    if (rc == MW_OK)
        rc = mw_law_config_check(&cfg->law, err);
    if (rc == MW_OK && cfg->law.T != cfg->T)
        rc = mw__param_fail(err, "T", "the law and the simulation must share the sample period", cfg->law.T);
    return rc;
}

/* solves M x = b in place (b -> x) by Cholesky; MW_ERANGE if M is not
 * positive definite */
static int chol_solve(double *M, double *b, int n)
{
    int i, j, k;
    for (j = 0; j < n; j++) {
        double s = M[j * n + j];
        for (k = 0; k < j; k++)
            s -= M[j * n + k] * M[j * n + k];
        if (!(s > 0.0))
            return MW_ERANGE;
        M[j * n + j] = sqrt(s);
        for (i = j + 1; i < n; i++) {
            double t = M[i * n + j];
            for (k = 0; k < j; k++)
                t -= M[i * n + k] * M[j * n + k];
            M[i * n + j] = t / M[j * n + j];
        }
    }
    for (i = 0; i < n; i++) {            /* L y = b */
        double t = b[i];
        for (k = 0; k < i; k++)
            t -= M[i * n + k] * b[k];
        b[i] = t / M[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {       /* L^T x = y */
        double t = b[i];
        for (k = i + 1; k < n; k++)
            t -= M[k * n + i] * b[k];
        b[i] = t / M[i * n + i];
    }
    return MW_OK;
}

static int has_env(const mw_mdof_sim_config *cfg, int m)
{
    int i;
    for (i = 0; i < m * m; i++)
        if (cfg->Ke[i] != 0.0 || cfg->Be[i] != 0.0)
            return 1;
    return 0;
}

MW_API int mw_mdof_sim_accel(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, const double *q,
                             const double *qd, const double *tau, double *qdd)
{
    double M[NMAX * NMAX], h[NMAX];
    int i, j, n = dev->n, m = dev->m;
    int rc = dev->mass(dev->ctx, q, M);
    if (rc == MW_OK)
        rc = dev->bias(dev->ctx, q, qd, h);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        double t = tau[i] - h[i];
        for (j = 0; j < n; j++)
            t -= cfg->B[i * n + j] * qd[j];
        if (cfg->c[i] != 0.0)
            t -= cfg->c[i] * tanh(qd[i] / cfg->v_c);
        qdd[i] = t;
    }
    if (has_env(cfg, m)) {
        double J[NMAX * NMAX], x[NMAX], xd[NMAX], f[NMAX];
        rc = dev->jacobian(dev->ctx, q, J);
        if (rc == MW_OK)
            rc = dev->fk(dev->ctx, q, x);
        if (rc != MW_OK)
            return rc;
        for (i = 0; i < m; i++) {
            xd[i] = 0.0;
            for (j = 0; j < n; j++)
                xd[i] += J[i * n + j] * qd[j];
        }
        for (i = 0; i < m; i++) {
            f[i] = 0.0;
            for (j = 0; j < m; j++)
                f[i] += cfg->Ke[i * m + j] * (x[j] - cfg->x_rest[j]) + cfg->Be[i * m + j] * xd[j];
        }
        for (j = 0; j < n; j++)
            for (i = 0; i < m; i++)
                qdd[j] -= J[i * n + j] * f[i];
    }
    return chol_solve(M, qdd, n);
}

/* one classical RK4 step of dt on (q, qd) with the torque held */
static int rk4(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, double *q, double *qd,
               const double *tau, double dt)
{
    double k1[NMAX], k2[NMAX], k3[NMAX], k4[NMAX], qt[NMAX], vt[NMAX];
    double v1[NMAX], v2[NMAX], v3[NMAX];
    int i, n = dev->n, rc = mw_mdof_sim_accel(dev, cfg, q, qd, tau, k1);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        v1[i] = qd[i];
        qt[i] = q[i] + 0.5 * dt * v1[i];
        vt[i] = qd[i] + 0.5 * dt * k1[i];
    }
    rc = mw_mdof_sim_accel(dev, cfg, qt, vt, tau, k2);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        v2[i] = vt[i];
        qt[i] = q[i] + 0.5 * dt * v2[i];
        vt[i] = qd[i] + 0.5 * dt * k2[i];
    }
    rc = mw_mdof_sim_accel(dev, cfg, qt, vt, tau, k3);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        v3[i] = vt[i];
        qt[i] = q[i] + dt * v3[i];
        vt[i] = qd[i] + dt * k3[i];
    }
    rc = mw_mdof_sim_accel(dev, cfg, qt, vt, tau, k4);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++) {
        q[i] += dt / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + vt[i]);
        qd[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    return MW_OK;
}

static int energy(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, const double *q,
                  const double *qd, const double *x, double *E)
{
    double M[NMAX * NMAX], e = 0.0;
    int i, j, n = dev->n, m = dev->m, rc = dev->mass(dev->ctx, q, M);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            e += 0.5 * qd[i] * M[i * n + j] * qd[j];
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++)
            e += 0.5 * (x[i] - cfg->x_rest[i]) * cfg->Ke[i * m + j] * (x[j] - cfg->x_rest[j]);
    *E = e;
    return MW_OK;
}

MW_API int mw_mdof_simulate(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, size_t N,
                            const mw_mdof_sim_out *out, size_t *n_done, mw_param_error *err)
{
    mw_law ch[NMAX];
    mw_law_n law;
    double line[(MW_MDOF_SIM_MAX_DELAY + 1) * NMAX];   /* tau[k - j], j = 0..delay */
    double q[NMAX], qd[NMAX], qq[NMAX], J[NMAX * NMAX], xq[NMAX], tau[NMAX], act[NMAX], x[NMAX];
    int i, rc, n, m, d, head = 0;
    size_t k, s;
    double dt;
    if (n_done)
        *n_done = 0;
    rc = mw_mdof_sim_config_check(dev, cfg, err);
    if (rc != MW_OK)
        return rc;
    n = dev->n;
    m = dev->m;
    d = cfg->delay;
    rc = mw_law_n_init(&law, ch, n, m, &cfg->law, err);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < (d + 1) * n; i++)
        line[i] = 0.0;
    for (i = 0; i < n; i++) {
        q[i] = cfg->q0[i];
        qd[i] = cfg->qd0[i];
    }
    dt = cfg->T / (double)cfg->substeps;
    for (k = 0; k < N; k++) {
        double *slot = &line[head * n];
        for (i = 0; i < n; i++)
            qq[i] = cfg->quantize ? cfg->delta[i] * floor(q[i] / cfg->delta[i]) : q[i];
        if (cfg->control) {
            /* what a controller has: fk and J at the encoders' reading */
            rc = dev->fk(dev->ctx, qq, xq);
            if (rc == MW_OK)
                rc = dev->jacobian(dev->ctx, qq, J);
            if (rc != MW_OK)
                return rc;
            (void)mw_law_n_step(&law, J, qq, xq, tau);
        } else {
            for (i = 0; i < n; i++)
                tau[i] = 0.0;
        }
        for (i = 0; i < n; i++)
            slot[i] = tau[i];
        head = (head + 1) % (d + 1);
        for (i = 0; i < n; i++)     /* -tau[k - d] (0 before the start) */
            act[i] = 0.0 - line[head * n + i];
        rc = dev->fk(dev->ctx, q, x);
        if (rc != MW_OK)
            return rc;
        for (i = 0; i < n; i++) {
            if (out->q)   out->q[k * (size_t)n + (size_t)i] = q[i];
            if (out->qd)  out->qd[k * (size_t)n + (size_t)i] = qd[i];
            if (out->qq)  out->qq[k * (size_t)n + (size_t)i] = qq[i];
            if (out->tau) out->tau[k * (size_t)n + (size_t)i] = act[i];
        }
        for (i = 0; out->x && i < m; i++)
            out->x[k * (size_t)m + (size_t)i] = x[i];
        if (out->energy) {
            rc = energy(dev, cfg, q, qd, x, &out->energy[k]);
            if (rc != MW_OK)
                return rc;
        }
        if (n_done)
            *n_done = k + 1;
        for (s = 0; s < (size_t)cfg->substeps; s++) {
            rc = rk4(dev, cfg, q, qd, act, dt);
            if (rc != MW_OK)
                return rc;
        }
        for (i = 0; i < n; i++)
            if (!MW_FINITE(q[i]) || !(fabs(qd[i]) <= cfg->qd_max))
                return MW_EDIVERGED;
    }
    return MW_OK;
}
