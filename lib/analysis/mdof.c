/* SPDX-License-Identifier: BSD-3-Clause */
/* mdof.c: the n-DOF M-Width loop linearised at a configuration (mdof.h).
 * The sampled plant: X = (q, T q') scaled so that both halves are lengths,
 * [Phi Gam] from exp([[A T, B0 T], [0, 0]]) (the exact ZOH of eq. 9 for the
 * matrix plant), Psi = Phi - I from the minus-one series (the poles near z = 1
 * keep their digits, as loop.c). D = (1 - z^-1)^2 / T^2 on y = q gives
 *   T^2 D y_k = C Psi^2 X_{k-2} + C Psi Gam tau_{k-2} + C Gam (tau_{k-1} - tau_{k-2}),
 * so X enters only through Z = Psi^2 X, which lives in range(Psi^2): an
 * invariant subspace of Phi without the z = 1 modes (constant position where
 * no spring holds it, constant velocity where nothing damps it) that the
 * double zero of D cancels (the symbolic cancellation of loop.c, done here by
 * an SVD of Psi^2). The plant-and-D block has the state (zeta_{k-2} = U^T Z,
 * tau_{k-1}, tau_{k-2}); the filter and the delay are one SISO chain per
 * joint channel; the law feeds back tau = -mu Pj u. */
#include <stdlib.h>
#include <string.h>
#include <complex.h>
#include <lapacke.h>
#include "mwidth/mdof.h"
#include "mwidth/norm.h"
#include "loop.h"
#include "internal.h"
#include "filter_eval.h"

#define NMAX MW_MDOF_MAX
#define XMAX (2 * NMAX)                         /* plant state */
#define FMAX (MW_MAX_DELAY + 2 * MW_FILTER_MAX_SECTIONS + MW_FILTER_MAX_ORDER)
#define SCAN 4096
#define TH_LO 1e-7

/* ---- the general matrix exponential ---------------------------------- */

static void matmul(const double *A, const double *B, double *C, int r, int k, int c)
{
    int i, j, l;
    for (i = 0; i < r; i++)
        for (j = 0; j < c; j++) {
            double acc = 0.0;
            for (l = 0; l < k; l++)
                acc += A[i * k + l] * B[l * c + j];
            C[i * c + j] = acc;
        }
}

MW_API int mw_mdof_expm(const double *X, int d, int minus_one, double *E)
{
    double Y[324], P[324], Q[324], nrm = 0.0;
    int i, j, s = 0, t, dd = d * d;
    if (d < 1 || d > 3 * NMAX)
        return MW_EINVAL;
    for (j = 0; j < d; j++) {
        double col = 0.0;
        for (i = 0; i < d; i++)
            col += fabs(X[d * i + j]);
        if (col > nrm)
            nrm = col;
    }
    if (!MW_FINITE(nrm))
        return MW_ERANGE;
    while (nrm > 0.5) {
        nrm *= 0.5;
        s++;
    }
    for (i = 0; i < dd; i++) {
        Y[i] = ldexp(X[i], -s);
        P[i] = minus_one ? Y[i] : ((i % (d + 1) == 0) ? 1.0 : 0.0);
        E[i] = P[i];
    }
    for (t = minus_one ? 2 : 1; t <= 18; t++) {     /* P = Y^t / t! */
        matmul(P, Y, Q, d, d, d);
        for (i = 0; i < dd; i++) {
            P[i] = Q[i] / (double)t;
            E[i] += P[i];
        }
    }
    while (s-- > 0) {
        matmul(E, E, Q, d, d, d);
        for (i = 0; i < dd; i++)
            E[i] = minus_one ? 2.0 * E[i] + Q[i] : Q[i];
    }
    for (i = 0; i < dd; i++)
        if (!MW_FINITE(E[i]))
            return MW_ERANGE;
    return MW_OK;
}

/* ---- the model --------------------------------------------------------- */

MW_API int mw_mdof_init(mw_mdof_model *model, int n, int m, mw_param_error *err)
{
    int i, rc = mw__check_range(err, "n", "joints", (double)n, 1, NMAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "axes", (double)m, 1, NMAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    memset(model, 0, sizeof *model);
    model->n = n; model->m = m;
    for (i = 0; i < m; i++)
        model->P[i * m + i] = 1.0;
    return MW_OK;
}

MW_API int mw_mdof_env_isotropic(mw_mdof_model *model, const mw_env *env, mw_param_error *err)
{
    int i, m = model->m, rc = mw_env_check(env, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "axes", (double)m, 1, NMAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    memset(model->Me, 0, sizeof model->Me);
    memset(model->Be, 0, sizeof model->Be);
    memset(model->Ke, 0, sizeof model->Ke);
    for (i = 0; i < m; i++) {
        model->Me[i * m + i] = env->me;
        model->Be[i * m + i] = env->be;
        model->Ke[i * m + i] = env->ke;
    }
    return MW_OK;
}

/* symmetric to 1e-12 relative, and (psd > 0) no eigenvalue below
 * -1e-12 max|lambda| (psd = 1) or none <= 1e-12 max|lambda| (psd = 2) */
static int check_sym(const double *A, int d, int psd, const char *name, mw_param_error *err)
{
    double S[36], w[6], amax = 0.0;
    int i, j;
    for (i = 0; i < d * d; i++) {
        if (!MW_FINITE(A[i]))
            return mw__param_fail(err, name, "must be finite", A[i]);
        if (fabs(A[i]) > amax)
            amax = fabs(A[i]);
    }
    for (i = 0; i < d; i++)
        for (j = 0; j < i; j++)
            if (fabs(A[i * d + j] - A[j * d + i]) > 1e-12 * amax)
                return mw__param_fail(err, name, "must be symmetric", A[i * d + j] - A[j * d + i]);
    if (!psd)
        return MW_OK;
    memcpy(S, A, sizeof(double) * (size_t)(d * d));
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', d, S, d, w) != 0)
        return mw__param_fail(err, name, "eigenvalues did not converge", 0.0);
    amax = fabs(w[d - 1]) > fabs(w[0]) ? fabs(w[d - 1]) : fabs(w[0]);
    if (psd == 2 && !(w[0] > 1e-12 * amax))
        return mw__param_fail(err, name, "must be positive definite (smallest eigenvalue shown)", w[0]);
    if (psd == 1 && w[0] < -1e-12 * amax)
        return mw__param_fail(err, name, "must be positive semidefinite (smallest eigenvalue shown)", w[0]);
    return MW_OK;
}

MW_API int mw_mdof_check(const mw_mdof_model *md, mw_param_error *err)
{
    int i, rc = mw__check_range(err, "n", "joints", (double)md->n, 1, NMAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "axes", (double)md->m, 1, NMAX, 0, 0);
    if (rc == MW_OK)
        rc = check_sym(md->M, md->n, 2, "M", err);
    if (rc == MW_OK)
        rc = check_sym(md->B, md->n, 1, "B", err);
    if (rc == MW_OK)
        rc = check_sym(md->Me, md->m, 1, "Me", err);
    if (rc == MW_OK)
        rc = check_sym(md->Be, md->m, 1, "Be", err);
    if (rc == MW_OK)
        rc = check_sym(md->Ke, md->m, 1, "Ke", err);
    if (rc == MW_OK)
        rc = check_sym(md->P, md->m, 0, "P", err);
    for (i = 0; rc == MW_OK && i < md->m * md->n; i++)
        if (!MW_FINITE(md->J[i]))
            rc = mw__param_fail(err, "J", "must be finite", md->J[i]);
    for (i = 0; rc == MW_OK && i < md->n; i++) {
        rc = mw__check_range(err, "c", "N or N*m", md->c[i], 0.0, 1e4, 0, 0);
        if (rc == MW_OK)
            rc = mw__check_range(err, "delta", "m or rad", md->delta[i], 1e-12, 1.0, 0, 0);
    }
    return rc;
}

/* ---- the built loop ------------------------------------------------------ */

typedef struct mdl {
    int n, r, nf, k;
    double T, mscale;
    double Mt[36], Pj[36];
    double Phr[XMAX * XMAX];      /* U^T Phi U, r x r */
    double Gr[XMAX * NMAX];       /* U^T Psi^2 Gam, r x n */
    double CU[NMAX * XMAX];       /* rows q of U, n x r */
    double CG[36], CPG[36];       /* C Gam, C Psi Gam, n x n (times 1/T^2 below) */
    /* the SISO filter-and-delay chain: s' = Af s + Bf u, y = Cf s + Df u */
    double Af[FMAX * FMAX], Bf[FMAX], Cf[FMAX], Df;
    mw_filter f;
    int marginal;
    int nres;                     /* lightly damped plant poles: angle and 1 - |z| */
    double res_th[XMAX], res_w[XMAX];
} mdl;

/* J^T X J (X m x m, J m x n) */
static void congr(const double *J, const double *X, int m, int n, double *out)
{
    double XJ[36];
    int i, j, l;
    matmul(X, J, XJ, m, m, n);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (l = 0; l < m; l++)
                acc += J[l * n + i] * XJ[l * n + j];
            out[i * n + j] = acc;
        }
}

/* append one SISO section (a, b, c, d of order ds) after the chain */
static void chain_add(mdl *L, const double *a, const double *b, const double *c, double d, int ds)
{
    int nf = L->nf, N = nf + ds, i, j;
    double A[FMAX * FMAX] = {0}, Bv[FMAX] = {0}, Cv[FMAX] = {0};
    /* s1' = A1 s1 + B1 u; y1 = C1 s1 + D1 u; s2' = a s2 + b y1; y = c s2 + d y1 */
    for (i = 0; i < nf; i++) {
        for (j = 0; j < nf; j++)
            A[i * N + j] = L->Af[i * nf + j];
        Bv[i] = L->Bf[i];
        Cv[i] = d * L->Cf[i];
    }
    for (i = 0; i < ds; i++) {
        for (j = 0; j < nf; j++)
            A[(nf + i) * N + j] = b[i] * L->Cf[j];
        for (j = 0; j < ds; j++)
            A[(nf + i) * N + nf + j] = a[i * ds + j];
        Bv[nf + i] = b[i] * L->Df;
        Cv[nf + i] = c[i];
    }
    memcpy(L->Af, A, sizeof(double) * (size_t)(N * N));
    memcpy(L->Bf, Bv, sizeof(double) * (size_t)N);
    memcpy(L->Cf, Cv, sizeof(double) * (size_t)N);
    L->Df *= d;
    L->nf = N;
}

static void build_chain(mdl *L)
{
    const mw_filter *f = &L->f;
    int i;
    L->nf = 0; L->Df = 1.0;
    for (i = 0; i < L->k; i++) {          /* z^-1: s' = u, y = s */
        double a = 0.0, b = 1.0, c = 1.0;
        chain_add(L, &a, &b, &c, 0.0, 1);
    }
    if (f->kind == MW_FILTER_CASCADE) {
        for (i = 0; i < f->order; i++) {  /* y = a y[k-1] + b u: s = y[k-1] */
            double a = f->a, b = f->b, c = f->a;
            chain_add(L, &a, &b, &c, f->b, 1);
        }
        return;
    }
    for (i = 0; i < f->n_sections; i++) { /* transposed direct form II */
        const double *s = f->sos[i];
        double a[4], b[2], c[2];
        a[0] = -s[4]; a[1] = 1.0; a[2] = -s[5]; a[3] = 0.0;
        b[0] = s[1] - s[4] * s[0]; b[1] = s[2] - s[5] * s[0];
        c[0] = 1.0; c[1] = 0.0;
        chain_add(L, a, b, c, s[0], 2);
    }
}

static int build(const mw_mdof_model *md, const mw_loop *loop, mdl *L, mw_param_error *err)
{
    double Kt[36], Bt[36], Mi[36], MiK[36], MiB[36], ch[36];
    double X[18 * 18] = {0}, F[18 * 18];
    double Psi[XMAX * XMAX] = {0}, Gam[XMAX * NMAX] = {0}, Psi2[XMAX * XMAX], PG[XMAX * NMAX];
    double S[XMAX * XMAX], sv[XMAX], Uu[XMAX * XMAX], Vt[XMAX * XMAX], sup[XMAX];
    double PhU[XMAX * XMAX], P2G[XMAX * NMAX], trM = 0.0, trP = 0.0;
    int n = md->n, n2 = 2 * md->n, d = 3 * md->n, i, j, l, rc;
    lapack_int piv[6];
    double T;
    rc = mw_mdof_check(md, err);
    if (rc == MW_OK)
        rc = mw_loop_check(loop, err);
    if (rc == MW_OK)
        rc = mw__loop_filter(loop, &L->f, err);
    if (rc != MW_OK)
        return rc;
    memset(L->Phr, 0, sizeof L->Phr);
    T = loop->T;
    L->n = n; L->T = T; L->k = loop->delay;
    congr(md->J, md->Me, md->m, n, L->Mt);
    congr(md->J, md->Be, md->m, n, Bt);
    congr(md->J, md->Ke, md->m, n, Kt);
    congr(md->J, md->P, md->m, n, L->Pj);
    for (i = 0; i < n * n; i++) {
        L->Mt[i] += md->M[i];
        Bt[i] += md->B[i];
    }
    for (i = 0; i < n; i++) {
        trM += L->Mt[i * n + i];
        trP += L->Pj[i * n + i];
    }
    L->mscale = trP > 0.0 ? trM / trP : trM;
    /* Mt^-1 Kt, Mt^-1 Bt by LU */
    memcpy(ch, L->Mt, sizeof ch);
    for (i = 0; i < n * n; i++)
        Mi[i] = (i % (n + 1) == 0) ? 1.0 : 0.0;
    if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, n, ch, n, piv, Mi, n) != 0)
        return mw__param_fail(err, "M", "M + J^T Me J is singular", 0.0);
    matmul(Mi, Kt, MiK, n, n, n);
    matmul(Mi, Bt, MiB, n, n, n);
    /* X = [[0, T I, 0], [-Mi K T^2... ]] in the scaled state (q, T q'):
     * A~ = [[0, I], [-Mi K T^2, -Mi B T]], B~ = [0; Mi T^2] */
    for (i = 0; i < n; i++) {
        X[i * d + n + i] = 1.0;
        for (j = 0; j < n; j++) {
            X[(n + i) * d + j] = -MiK[i * n + j] * T * T;
            X[(n + i) * d + n + j] = -MiB[i * n + j] * T;
            X[(n + i) * d + n2 + j] = Mi[i * n + j] * T * T;
        }
    }
    if (mw_mdof_expm(X, d, 1, F) != MW_OK)
        return mw__param_fail(err, "Ke", "the plant's ZOH equivalent overflows", 0.0);
    for (i = 0; i < n2; i++) {
        for (j = 0; j < n2; j++)
            Psi[i * n2 + j] = F[i * d + j];
        for (j = 0; j < n; j++)
            Gam[i * n + j] = F[i * d + n2 + j];
    }
    matmul(Psi, Psi, Psi2, n2, n2, n2);
    matmul(Psi, Gam, PG, n2, n2, n);
    matmul(Psi2, Gam, P2G, n2, n2, n);
    /* range(Psi^2) by SVD; rank: sv > 1e-10 sv_max (the cancelled modes give
     * exact zeros or rounding of the others) */
    memcpy(S, Psi2, sizeof(double) * (size_t)(n2 * n2));
    if (LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'N', n2, n2, S, n2, sv, Uu, n2, Vt, n2, sup) != 0)
        return MW_ENOCONV;
    L->r = 0;
    for (i = 0; i < n2; i++)
        if (sv[i] > 1e-10 * sv[0] && sv[i] > 0.0)
            L->r++;
    /* Phr = U^T Phi U = I + U^T Psi U, Gr = U^T Psi^2 Gam, CU = U[0:n, :] */
    for (i = 0; i < n2; i++)
        for (j = 0; j < L->r; j++) {
            double acc = 0.0;
            for (l = 0; l < n2; l++)
                acc += Psi[i * n2 + l] * Uu[l * n2 + j];
            PhU[i * L->r + j] = acc;
        }
    for (i = 0; i < L->r; i++) {
        for (j = 0; j < L->r; j++) {
            double acc = (i == j) ? 1.0 : 0.0;
            for (l = 0; l < n2; l++)
                acc += Uu[l * n2 + i] * PhU[l * L->r + j];
            L->Phr[i * L->r + j] = acc;
        }
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (l = 0; l < n2; l++)
                acc += Uu[l * n2 + i] * P2G[l * n + j];
            L->Gr[i * n + j] = acc;
        }
    }
    for (i = 0; i < n; i++) {
        for (j = 0; j < L->r; j++)
            L->CU[i * L->r + j] = Uu[i * n2 + j];
        for (j = 0; j < n; j++) {
            L->CG[i * n + j] = Gam[i * n + j];
            L->CPG[i * n + j] = PG[i * n + j];
        }
    }
    build_chain(L);
    L->marginal = 0;
    {   /* strictly stable open loop? (Phr's radius) */
        double H[XMAX * XMAX], wr[XMAX], wi[XMAX], rad = 0.0;
        if (L->r > 0) {
            memcpy(H, L->Phr, sizeof(double) * (size_t)(L->r * L->r));
            if (LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', 'N', L->r, H, L->r, wr, wi, NULL, 1, NULL, 1) != 0)
                return MW_ENOCONV;
            for (i = 0; i < L->r; i++)
                if (hypot(wr[i], wi[i]) > rad)
                    rad = hypot(wr[i], wi[i]);
        }
        /* the resonances the log scan could step over: 1 - |z| below 2 % of
         * the angle (zeta < ~0.02), upper half plane */
        L->nres = 0;
        for (i = 0; i < L->r; i++) {
            double th = atan2(wi[i], wr[i]), w = 1.0 - hypot(wr[i], wi[i]);
            if (th > TH_LO && th < MW_PI && w > 0.0 && w < 0.02 * th)
                L->res_th[L->nres] = th, L->res_w[L->nres++] = w;
        }
        if (rad >= 1.0 - 1e-12)
            L->marginal = 1;
    }
    return MW_OK;
}

/* ---- way a: the closed-loop state matrix ---------------------------------- */

static int radius_of(const mdl *L, double mu, double *rad, double *work, int *dim)
{
    int n = L->n, r = L->r, nf = L->nf, nx = r + 2 * n, N = nx + n * nf;
    int i, j, c, l;
    double *A = work, *wr = work + N * N, *wi = wr + N, iT2 = 1.0 / (L->T * L->T);
    double C1[NMAX * (XMAX + 2 * NMAX)];        /* n x nx */
    double BP[NMAX * NMAX] = {0};                /* -mu Pj */
    memset(A, 0, sizeof(double) * (size_t)(N * N));
    /* C1 = (1/T^2) [CU, CG, CPG - CG] */
    for (i = 0; i < n; i++) {
        for (j = 0; j < r; j++)
            C1[i * nx + j] = L->CU[i * r + j] * iT2;
        for (j = 0; j < n; j++) {
            C1[i * nx + r + j] = L->CG[i * n + j] * iT2;
            C1[i * nx + r + n + j] = (L->CPG[i * n + j] - L->CG[i * n + j]) * iT2;
        }
    }
    for (i = 0; i < n * n; i++)
        BP[i] = -mu * L->Pj[i];
    /* plant block: zeta' = Phr zeta + Gr tau2; tau1' = tau; tau2' = tau1 */
    for (i = 0; i < r; i++) {
        for (j = 0; j < r; j++)
            A[i * N + j] = L->Phr[i * r + j];
        for (j = 0; j < n; j++)
            A[i * N + r + n + j] = L->Gr[i * n + j];
    }
    for (i = 0; i < n; i++)
        A[(r + n + i) * N + r + i] = 1.0;
    /* tau = -mu Pj (Cf s_c + Df C1 x)_c over channels c; tau is row block r..r+n */
    for (i = 0; i < n; i++) {
        for (c = 0; c < n; c++) {
            double g = BP[i * n + c];
            if (g == 0.0)
                continue;
            for (j = 0; j < nx; j++)
                A[(r + i) * N + j] += g * L->Df * C1[c * nx + j];
            for (l = 0; l < nf; l++)
                A[(r + i) * N + nx + c * nf + l] += g * L->Cf[l];
        }
    }
    /* filter channel c: s_c' = Af s_c + Bf (C1 x)_c */
    for (c = 0; c < n; c++)
        for (i = 0; i < nf; i++) {
            int row = nx + c * nf + i;
            for (j = 0; j < nf; j++)
                A[row * N + nx + c * nf + j] = L->Af[i * nf + j];
            for (j = 0; j < nx; j++)
                A[row * N + j] = L->Bf[i] * C1[c * nx + j];
        }
    if (LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', 'N', N, A, N, wr, wi, NULL, 1, NULL, 1) != 0)
        return MW_ENOCONV;
    *rad = 0.0;
    for (i = 0; i < N; i++) {
        double a = hypot(wr[i], wi[i]);
        if (!MW_FINITE(a))
            return MW_ERANGE;
        if (a > *rad)
            *rad = a;
    }
    if (dim)
        *dim = N;
    return MW_OK;
}

static size_t work_size(void)
{
    size_t N = 3 * NMAX + NMAX * FMAX;
    return N * N + 2 * N;
}

MW_API int mw_mdof_closed_loop_radius(const mw_mdof_model *md, const mw_loop *loop, double mu,
                                      double *radius, int *dim, mw_param_error *err)
{
    mdl L;
    double *w;
    int rc = build(md, loop, &L, err);
    if (rc != MW_OK)
        return rc;
    if (!MW_FINITE(mu))
        return mw__param_fail(err, "mu", "must be finite", mu);
    w = malloc(sizeof(double) * work_size());
    if (!w)
        return MW_ENOMEM;
    rc = radius_of(&L, mu, radius, w, dim);
    free(w);
    return rc;
}

static int poles_side(const mdl *L, double sign, double *w, double *mu_out)
{
    double lo = 0.0, hi = 1e-4 * L->mscale, rad;
    int rc, it;
    *mu_out = sign * HUGE_VAL;
    for (;;) {
        rc = radius_of(L, sign * hi, &rad, w, NULL);
        if (rc != MW_OK)
            return rc;
        if (rad >= 1.0)
            break;
        if (hi > 1e8 * L->mscale)
            return MW_OK;
        lo = hi;
        hi *= 1.25;
    }
    for (it = 0; it < 200 && hi - lo > 1e-15 * hi; it++) {
        double mid = 0.5 * (lo + hi);
        rc = radius_of(L, sign * mid, &rad, w, NULL);
        if (rc != MW_OK)
            return rc;
        if (rad >= 1.0)
            hi = mid;
        else
            lo = mid;
    }
    *mu_out = sign * 0.5 * (lo + hi);
    return MW_OK;
}

/* ---- way b: the characteristic loci --------------------------------------- */

/* complex LU solve A x = B in place (A r x r, B r x c), partial pivoting */
static void csolve(double complex *A, double complex *B, int r, int c)
{
    double complex piv;
    int i, j, k;
    for (k = 0; k < r; k++) {
        int p = k;
        for (i = k + 1; i < r; i++)
            if (fabs(creal(A[i * r + k])) + fabs(cimag(A[i * r + k]))
                > fabs(creal(A[p * r + k])) + fabs(cimag(A[p * r + k])))
                p = i;
        if (p != k) {
            for (j = 0; j < r; j++) {
                double complex t = A[k * r + j]; A[k * r + j] = A[p * r + j]; A[p * r + j] = t;
            }
            for (j = 0; j < c; j++) {
                double complex t = B[k * c + j]; B[k * c + j] = B[p * c + j]; B[p * c + j] = t;
            }
        }
        piv = 1.0 / A[k * r + k];
        for (i = k + 1; i < r; i++) {
            double complex f = A[i * r + k] * piv;
            for (j = k; j < r; j++)
                A[i * r + j] -= f * A[k * r + j];
            for (j = 0; j < c; j++)
                B[i * c + j] -= f * B[k * c + j];
        }
    }
    for (k = r - 1; k >= 0; k--)
        for (j = 0; j < c; j++) {
            double complex s = B[k * c + j];
            for (i = k + 1; i < r; i++)
                s -= A[k * r + i] * B[i * c + j];
            B[k * c + j] = s / A[k * r + k];
        }
}

/* GD(z) [1/kg-ish, n x n] at z on the unit circle: (1/T^2)[CU (zI - Phr)^-1 Gr z^-2 + CG z^-1 + (CPG - CG) z^-2] */
static void gd_eval(const mdl *L, double complex z, double complex *G)
{
    int n = L->n, r = L->r, i, j, l;
    double complex A[XMAX * XMAX], X[XMAX * NMAX], zi = conj(z), zi2 = zi * zi;   /* |z| = 1 */
    double iT2 = 1.0 / (L->T * L->T);
    for (i = 0; i < r; i++) {
        for (j = 0; j < r; j++)
            A[i * r + j] = (i == j ? z : 0.0) - L->Phr[i * r + j];
        for (j = 0; j < n; j++)
            X[i * n + j] = L->Gr[i * n + j];
    }
    if (r > 0)
        csolve(A, X, r, n);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double complex acc = 0.0;
            for (l = 0; l < r; l++)
                acc += L->CU[i * r + l] * X[l * n + j];
            G[i * n + j] = iT2 * ((acc + L->CPG[i * n + j] - L->CG[i * n + j]) * zi2
                                  + L->CG[i * n + j] * zi);
        }
}

/* the loop matrix Lj = F(z) GD(z) Pj, or with a vector w (rank one) the scalar
 * F w^T GD w */
static double complex filt(const mdl *L, double complex z, double th)
{
    double kt = -(double)L->k * th;
    return mw__filter_h_z(&L->f, z) * (L->k ? cos(kt) + I * sin(kt) : 1.0);
}

/* the eigenvalues of a complex n x n matrix, n <= 3, from its characteristic
 * polynomial (closed form: the quadratic without cancellation, Cardano for the
 * cubic), each root polished by Newton steps on the polynomial: a tenth of
 * zgeev's cost at these sizes, to the same rounding for separated roots */
static int small_eigs(const double complex *A, int n, double complex *lam)
{
    double complex a, b, c, r[3];
    int i, it;
    if (n == 1) {
        lam[0] = A[0];
        return MW_OK;
    }
    if (n == 2) {
        double complex h = 0.5 * (A[0] + A[3]), det = A[0] * A[3] - A[1] * A[2];
        double complex s = csqrt(h * h - det), l1 = creal(conj(h) * s) >= 0.0 ? h + s : h - s;
        lam[0] = l1;
        lam[1] = l1 != 0.0 ? det / l1 : h - (l1 - h);
        return MW_OK;
    }
    /* lambda^3 + a lambda^2 + b lambda + c */
    a = -(A[0] + A[4] + A[8]);
    b = A[0] * A[4] - A[1] * A[3] + A[0] * A[8] - A[2] * A[6] + A[4] * A[8] - A[5] * A[7];
    c = -(A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6])
          + A[2] * (A[3] * A[7] - A[4] * A[6]));
    {
        double complex p = b - a * a / 3.0, q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
        double complex sd = csqrt(0.25 * q * q + p * p * p / 27.0), u, C;
        const double complex w1 = -0.5 + 0.5 * sqrt(3.0) * I;
        u = cabs(-0.5 * q + sd) >= cabs(-0.5 * q - sd) ? -0.5 * q + sd : -0.5 * q - sd;
        C = u != 0.0 ? cpow(u, 1.0 / 3.0) : 0.0;
        for (i = 0; i < 3; i++) {
            double complex Ck = C * (i == 0 ? 1.0 : (i == 1 ? w1 : conj(w1)));
            r[i] = (Ck != 0.0 ? Ck - p / (3.0 * Ck) : 0.0) - a / 3.0;
        }
    }
    for (i = 0; i < 3; i++)
        for (it = 0; it < 3; it++) {
            double complex x = r[i], f = ((x + a) * x + b) * x + c, d = (3.0 * x + 2.0 * a) * x + b;
            double complex nx;
            if (d == 0.0)
                break;
            nx = x - f / d;
            if (!MW_FINITE(creal(nx)) || !MW_FINITE(cimag(nx)))
                break;
            if (cabs(((nx + a) * nx + b) * nx + c) >= cabs(f))
                break;
            r[i] = nx;
        }
    for (i = 0; i < 3; i++) {
        if (!MW_FINITE(creal(r[i])) || !MW_FINITE(cimag(r[i])))
            return MW_ERANGE;
        lam[i] = r[i];
    }
    return MW_OK;
}

static int loop_eigs(const mdl *L, double th, double complex *lam)
{
    int n = L->n, i, j, l;
    double complex z = cos(th) + I * sin(th), G[36], Lm[36] = {0}, fz = filt(L, z, th);
    lapack_complex_double w[6];
    gd_eval(L, z, G);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double complex acc = 0.0;
            for (l = 0; l < n; l++)
                acc += G[i * n + l] * L->Pj[l * n + j];
            Lm[i * n + j] = fz * acc;
        }
    if (n <= 3)
        return small_eigs(Lm, n, lam);
    if (LAPACKE_zgeev(LAPACK_ROW_MAJOR, 'N', 'N', n, (lapack_complex_double *)Lm, n, w, NULL, 1,
                      NULL, 1) != 0)
        return MW_ENOCONV;
    for (i = 0; i < n; i++)
        lam[i] = w[i];
    return MW_OK;
}

typedef struct lsink {
    mw_bounds *b;
    double cap;
} lsink;

static void take(lsink *s, double complex lam, double w)
{
    double re = creal(lam), mu;
    if (!(re != 0.0) || !MW_FINITE(re))
        return;
    mu = -1.0 / re;
    if (fabs(mu) > s->cap)
        return;
    if (mu > 0.0 && mu < s->b->M_max) {
        s->b->M_max = mu; s->b->omega_star_pos = w;
    } else if (mu < 0.0 && mu > s->b->M_min) {
        s->b->M_min = mu; s->b->omega_star_neg = w;
    }
}

static int nearest(const double complex *lam, int n, double complex x)
{
    int i, b = 0;
    for (i = 1; i < n; i++)
        if (cabs(lam[i] - x) < cabs(lam[b] - x))
            b = i;
    return b;
}

/* reorder cur to follow prev (greedy on the smallest distances) */
static void match(const double complex *prev, double complex *cur, int n)
{
    double complex out[6];
    int used_p[6] = {0}, used_c[6] = {0}, t, i, j;
    for (t = 0; t < n; t++) {
        int bi = -1, bj = -1;
        double bd = HUGE_VAL;
        for (i = 0; i < n; i++)
            for (j = 0; !used_p[i] && j < n; j++)
                if (!used_c[j]) {
                    double complex dd = prev[i] - cur[j];
                    double d2 = creal(dd) * creal(dd) + cimag(dd) * cimag(dd);
                    if (d2 < bd) {
                        bd = d2; bi = i; bj = j;
                    }
                }
        if (bi < 0) {            /* NaN distances: keep the order */
            memcpy(out, cur, sizeof(double complex) * (size_t)n);
            break;
        }
        used_p[bi] = used_c[bj] = 1;
        out[bi] = cur[bj];
    }
    memcpy(cur, out, sizeof(double complex) * (size_t)n);
}

static int refine_branch(const mdl *L, double ta, double complex la, double tb, double complex lb,
                         double *th, double complex *lam)
{
    double complex e[6];
    int it, rc;
    for (it = 0; it < 200 && tb - ta > 1e-15 * tb; it++) {
        double tm = 0.5 * (ta + tb);
        double complex lm;
        rc = loop_eigs(L, tm, e);
        if (rc != MW_OK)
            return rc;
        lm = e[nearest(e, L->n, 0.5 * (la + lb))];
        if (cimag(lm) == 0.0) {
            ta = tb = tm; la = lb = lm;
            break;
        }
        if ((cimag(lm) > 0.0) == (cimag(la) > 0.0)) {
            ta = tm; la = lm;
        } else {
            tb = tm; lb = lm;
        }
    }
    *th = 0.5 * (ta + tb);
    *lam = fabs(cimag(la)) < fabs(cimag(lb)) ? la : lb;
    return MW_OK;
}

static void bounds_unset(mw_bounds *b)
{
    b->M_min = -HUGE_VAL; b->M_max = HUGE_VAL;
    b->omega_star_neg = NAN; b->omega_star_pos = NAN;
}

/* the real eigenvalues of the real matrix Lj at z = +-1 */
static int endpoint(const mdl *L, double th, lsink *s)
{
    double complex e[6];
    int i, rc = loop_eigs(L, th, e);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < L->n; i++)
        if (fabs(cimag(e[i])) <= 1e-12 * cabs(e[i]))
            take(s, creal(e[i]), th / L->T);
    return MW_OK;
}

/* a sign change of Im lambda between two scan points, and the mu that the
 * chord's zero of Im lambda estimates */
typedef struct cand {
    double ta, tb, est;
    double complex la, lb;
} cand;

#define RES_HALF 48

static int dbl_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

static int cand_cmp(const void *a, const void *b)
{
    double x = fabs(((const cand *)a)->est), y = fabs(((const cand *)b)->est);
    return x < y ? -1 : (x > y ? 1 : 0);
}

static int add_cand(cand **cs, size_t *nc, size_t *cap, double ta, double complex la, double tb,
                    double complex lb)
{
    double f = cimag(la) / (cimag(la) - cimag(lb));
    double re = creal(la) + f * (creal(lb) - creal(la));
    if (*nc == *cap) {
        cand *g = realloc(*cs, sizeof **cs * *cap * 2);
        if (!g)
            return MW_ENOMEM;
        *cs = g;
        *cap *= 2;
    }
    (*cs)[*nc].ta = ta; (*cs)[*nc].tb = tb; (*cs)[*nc].la = la; (*cs)[*nc].lb = lb;
    (*cs)[*nc].est = re != 0.0 ? -1.0 / re : HUGE_VAL;
    (*nc)++;
    return MW_OK;
}

#define SUB_PTS 32

/* SUB_PTS linear points over (ta, tb), tracked from the eigenvalues la at
 * ta: every sign change of Im a candidate */
static int subscan(const mdl *L, double ta, const double complex *la, double tb, cand **cs,
                   size_t *nc, size_t *cap)
{
    double complex run[6], e[6];
    double tp = ta;
    int k, j, rc = MW_OK;
    memcpy(run, la, sizeof run);
    for (k = 1; rc == MW_OK && k <= SUB_PTS; k++) {
        double t = ta + (tb - ta) * (double)k / (double)SUB_PTS;
        rc = loop_eigs(L, t, e);
        if (rc != MW_OK)
            break;
        match(run, e, L->n);
        for (j = 0; rc == MW_OK && j < L->n; j++)
            if (cimag(run[j]) != 0.0 && cimag(e[j]) != 0.0 && (cimag(e[j]) > 0.0) != (cimag(run[j]) > 0.0))
                rc = add_cand(cs, nc, cap, tp, run[j], t, e[j]);
        memcpy(run, e, sizeof run);
        tp = t;
    }
    return rc;
}

/* The loci scan on npts log-spaced points; every sign change of Im lambda is
 * bisected, in the order of the estimated |mu| (ties: scan order). prune: a
 * change whose estimate is past 1.5x the bound already found on its side is
 * not bisected, and where |Im| has a minimum near the real axis between
 * three points a linear subscan looks for a pair of crossings the spacing
 * hides (the map's fast scan; the estimate is the chord's) */
static int loci_scan(const mdl *L, int npts, int prune, mw_bounds *out)
{
    double complex prev[6], cur[6], pprev[6];
    double tprev = 0.0, tpprev = 0.0, lr = log(MW_PI / TH_LO);
    int have_pp = 0;
    lsink s;
    cand *cs;
    size_t nc = 0, cap = 64, c;
    int i, j, rc;
    s.b = out; s.cap = 1e8 * L->mscale;
    bounds_unset(out);
    int nth = npts + L->nres * (2 * RES_HALF + 1), k;
    double *ths = malloc(sizeof(double) * (size_t)nth);
    cs = malloc(sizeof *cs * cap);
    if (!cs || !ths) {
        free(cs);
        free(ths);
        return MW_ENOMEM;
    }
    /* the log grid, and around each lightly damped plant pole a linear grid
     * of half-widths (1 - |z|)/4 over +-RES_HALF/4 of them (the locus turns
     * there within a few widths) */
    for (i = 0; i < npts; i++)
        ths[i] = TH_LO * exp(lr * (double)i / (double)npts);
    nth = npts;
    for (k = 0; k < L->nres; k++)
        for (j = -RES_HALF; j <= RES_HALF; j++) {
            double th = L->res_th[k] + 0.25 * L->res_w[k] * (double)j;
            if (th > TH_LO && th < MW_PI)
                ths[nth++] = th;
        }
    if (nth > npts)
        qsort(ths, (size_t)nth, sizeof(double), dbl_cmp);
    rc = endpoint(L, 0.0, &s);
    if (rc == MW_OK)
        rc = endpoint(L, MW_PI, &s);
    for (i = 0; rc == MW_OK && i < nth; i++) {
        double th = ths[i];
        if (i > 0 && th == ths[i - 1])
            continue;
        rc = loop_eigs(L, th, cur);
        if (rc != MW_OK)
            break;
        if (i > 0) {
            match(prev, cur, L->n);
            for (j = 0; rc == MW_OK && j < L->n; j++) {
                if (cimag(cur[j]) == 0.0)
                    take(&s, cur[j], th / L->T);
                else if (cimag(prev[j]) != 0.0 && (cimag(cur[j]) > 0.0) != (cimag(prev[j]) > 0.0))
                    rc = add_cand(&cs, &nc, &cap, tprev, prev[j], th, cur[j]);
                else if (prune && have_pp && fabs(cimag(prev[j])) < fabs(cimag(pprev[j]))
                         && fabs(cimag(prev[j])) < fabs(cimag(cur[j]))
                         && fabs(cimag(prev[j])) < 0.3 * cabs(prev[j]))
                    /* |Im| has a minimum near the real axis between scan points:
                     * the locus may touch it twice between two points (the fast
                     * scan's spacing); a linear subscan there finds such a pair */
                    rc = subscan(L, tpprev, pprev, th, &cs, &nc, &cap);
            }
        }
        memcpy(pprev, prev, sizeof prev);
        tpprev = tprev;
        have_pp = i > 0;
        memcpy(prev, cur, sizeof cur);
        tprev = th;
    }
    if (rc == MW_OK && prune)
        qsort(cs, nc, sizeof *cs, cand_cmp);
    for (c = 0; rc == MW_OK && c < nc; c++) {
        double tx, e = cs[c].est;
        double complex lx;
        if (prune && ((e > 0.0 && MW_FINITE(out->M_max) && e > 1.5 * out->M_max)
                      || (e < 0.0 && MW_FINITE(out->M_min) && e < 1.5 * out->M_min)
                      || fabs(e) > 1.5 * s.cap))
            continue;
        rc = refine_branch(L, cs[c].ta, cs[c].la, cs[c].tb, cs[c].lb, &tx, &lx);
        /* a sign change that was two loci swapping places (the matching's
         * greedy choice where they pass close) bisects to a point where Im
         * lambda is not 0: no crossing there */
        if (rc == MW_OK && fabs(cimag(lx)) <= 1e-6 * cabs(lx))
            take(&s, lx, tx / L->T);
    }
    free(cs);
    free(ths);
    return rc;
}

static int loci(const mdl *L, int npts, mw_bounds *out)
{
    return loci_scan(L, npts, 0, out);
}

MW_API int mw_mdof_loop_eigs(const mw_mdof_model *md, const mw_loop *loop, double w, double *re,
                             double *im, mw_param_error *err)
{
    mdl L;
    double complex e[6];
    int i, rc = build(md, loop, &L, err);
    if (rc != MW_OK)
        return rc;
    rc = mw__check_range(err, "w", "rad/s", w, 0.0, MW_PI / loop->T, 0, 0);
    if (rc == MW_OK)
        rc = loop_eigs(&L, w * loop->T, e);
    for (i = 0; rc == MW_OK && i < L.n; i++) {
        re[i] = creal(e[i]);
        im[i] = cimag(e[i]);
    }
    return rc;
}

static int bounds_of(const mdl *L, int method, mw_bounds *out)
{
    double *w;
    int rc;
    if (L->marginal) {
        out->M_min = out->M_max = 0.0;
        out->omega_star_neg = out->omega_star_pos = NAN;
        return MW_OK;
    }
    if (method != MW_BOUNDS_POLES)
        return loci(L, SCAN, out);
    w = malloc(sizeof(double) * work_size());
    if (!w)
        return MW_ENOMEM;
    bounds_unset(out);
    rc = poles_side(L, 1.0, w, &out->M_max);
    if (rc == MW_OK)
        rc = poles_side(L, -1.0, w, &out->M_min);
    free(w);
    return rc;
}

MW_API int mw_mdof_stability_bounds(const mw_mdof_model *md, const mw_loop *loop, int method,
                                    mw_bounds *out, mw_param_error *err)
{
    mdl L;
    int rc = mw__check_range(err, "method", "", (double)method, 0, 2, 0, 0);
    if (rc == MW_OK)
        rc = build(md, loop, &L, err);
    if (rc != MW_OK)
        return rc;
    return bounds_of(&L, method, out);
}

/* ---- the direction of least margin --------------------------------------- */

static void unit_from_angles(int m, double a, double b, double *u)
{
    memset(u, 0, sizeof(double) * (size_t)m);
    if (m == 1) {
        u[0] = 1.0;
    } else if (m == 2) {
        u[0] = cos(a); u[1] = sin(a);
    } else {
        u[0] = sin(a) * cos(b); u[1] = sin(a) * sin(b); u[2] = cos(a);
    }
}

/* the bounds for the rank-one direction u (Pj = w w^T, w = J^T u) */
static int dir_bounds(const mw_mdof_model *md, mdl *L, const double *u, int npts, mw_bounds *out)
{
    int n = md->n, m = md->m, i, j;
    double w[6] = {0}, tr = 0.0;
    for (j = 0; j < n; j++)
        for (i = 0; i < m; i++)
            w[j] += md->J[i * n + j] * u[i];
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            L->Pj[i * n + j] = w[i] * w[j];
    for (i = 0; i < n; i++)
        tr += L->Mt[i * n + i];
    L->mscale = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3] + w[4] * w[4]
                 + w[5] * w[5]) > 0.0
                    ? tr / (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3] + w[4] * w[4]
                            + w[5] * w[5])
                    : tr;
    if (L->marginal) {
        out->M_min = out->M_max = 0.0;
        out->omega_star_neg = out->omega_star_pos = NAN;
        return MW_OK;
    }
    return loci(L, npts, out);
}

/* the coarse pass of the direction search: the Cartesian loop matrix
 * Gc(th) = F(th) J GD(th) J^T (m x m) on a table of angles, so that the
 * rank-one loop of a direction u is the scalar u^T Gc u there */
#define DIR_PTS 512

typedef struct dtab {
    int m, npts;
    double th[DIR_PTS + 2];
    double complex Gc[(DIR_PTS + 2) * 36];
} dtab;

static void dir_table(const mw_mdof_model *md, const mdl *L, dtab *t)
{
    int n = md->n, m = md->m, k, i, j, l;
    double lr = log(MW_PI / TH_LO);
    t->m = m; t->npts = DIR_PTS + 2;
    t->th[0] = 0.0;
    for (k = 0; k < DIR_PTS; k++)
        t->th[k + 1] = TH_LO * exp(lr * (double)k / (double)DIR_PTS);
    t->th[DIR_PTS + 1] = MW_PI;
    for (k = 0; k < t->npts; k++) {
        double th = t->th[k];
        double complex z = cos(th) + I * sin(th), G[36], GJ[36], fz = filt(L, z, th);
        gd_eval(L, z, G);
        for (i = 0; i < n; i++)             /* GD J^T: n x m */
            for (j = 0; j < m; j++) {
                double complex acc = 0.0;
                for (l = 0; l < n; l++)
                    acc += G[i * n + l] * md->J[j * n + l];
                GJ[i * m + j] = acc;
            }
        for (i = 0; i < m; i++)             /* F J GD J^T: m x m */
            for (j = 0; j < m; j++) {
                double complex acc = 0.0;
                for (l = 0; l < n; l++)
                    acc += md->J[i * n + l] * GJ[l * m + j];
                t->Gc[k * 36 + i * m + j] = fz * acc;
            }
    }
}

/* the smallest positive critical mu of direction u from the table: -1/Re l
 * at the endpoints and where Im l changes sign (the chord's zero), l = u^T Gc u */
static double dir_coarse(const dtab *t, const mdl *L, const double *u)
{
    int m = t->m, k, i, j;
    double best = HUGE_VAL, tr = 0.0, cap, pim = 0.0, pre = 0.0;
    for (i = 0; i < L->n; i++)
        tr += L->Mt[i * L->n + i];
    cap = 1e8 * tr;             /* a generous cap: the final bounds apply mw_mdof's own */
    for (k = 0; k < t->npts; k++) {
        double complex v = 0.0;
        double re, im, mu = HUGE_VAL;
        for (i = 0; i < m; i++)
            for (j = 0; j < m; j++)
                v += u[i] * u[j] * t->Gc[k * 36 + i * m + j];
        re = creal(v); im = cimag(v);
        if (k == 0 || k == t->npts - 1) {
            if (fabs(im) <= 1e-12 * cabs(v) && re != 0.0)
                mu = -1.0 / re;
        } else if (im == 0.0 && re != 0.0) {
            mu = -1.0 / re;
        } else if (k > 1 && pim != 0.0 && (im > 0.0) != (pim > 0.0)) {
            double f = pim / (pim - im), r = pre + f * (re - pre);
            if (r != 0.0)
                mu = -1.0 / r;
        }
        if (mu > 0.0 && mu < best && mu < cap)
            best = mu;
        if (k > 0) {
            pim = im; pre = re;
        }
    }
    return best;
}

MW_API int mw_mdof_weakest_direction(const mw_mdof_model *md, const mw_loop *loop, double *u,
                                     mw_bounds *out, mw_param_error *err)
{
    mdl L;
    dtab *t;
    double best = HUGE_VAL, ba = 0.0, bb = 0.0, v[6], step, b;
    int m = md->m, i, j, na, nb, rc = build(md, loop, &L, err);
    if (rc != MW_OK)
        return rc;
    if (m == 1 || L.marginal) {
        memset(u, 0, sizeof(double) * (size_t)m);
        u[0] = 1.0;
        return dir_bounds(md, &L, u, SCAN, out);
    }
    t = malloc(sizeof *t);
    if (!t)
        return MW_ENOMEM;
    dir_table(md, &L, t);
    if (m > 3) {                                   /* axes and pairwise bisectors */
        int bi = 0, bj = 0;
        for (i = 0; i < m; i++)
            for (j = i; j < m; j++) {
                memset(v, 0, sizeof v);
                v[i] = 1.0;
                if (j != i)
                    v[i] = v[j] = sqrt(0.5);
                b = dir_coarse(t, &L, v);
                if (b < best || (i == 0 && j == 0)) {
                    best = b; bi = i; bj = j;
                }
            }
        free(t);
        memset(u, 0, sizeof(double) * (size_t)m);
        u[bi] = 1.0;
        if (bj != bi)
            u[bi] = u[bj] = sqrt(0.5);
        return dir_bounds(md, &L, u, SCAN, out);
    }
    na = m == 2 ? 64 : 24;
    nb = m == 3 ? 48 : 1;
    for (i = 0; i < na; i++)
        for (j = 0; j < nb; j++) {
            double a = m == 2 ? MW_PI * i / na : 0.5 * MW_PI * (i + 0.5) / na;
            double c = 2.0 * MW_PI * j / nb;
            unit_from_angles(m, a, c, v);
            b = dir_coarse(t, &L, v);
            if (b < best || (i == 0 && j == 0)) {
                best = b; ba = a; bb = c;
            }
        }
    /* pattern search on the angles */
    step = m == 2 ? MW_PI / na : 0.5 * MW_PI / na;
    while (step > 1e-6) {
        int moved = 0, k;
        for (k = 0; k < (m == 3 ? 4 : 2); k++) {
            double a = ba + ((k == 0) ? step : (k == 1) ? -step : 0.0);
            double c = bb + ((k == 2) ? step : (k == 3) ? -step : 0.0);
            unit_from_angles(m, a, c, v);
            b = dir_coarse(t, &L, v);
            if (b < best) {
                best = b; ba = a; bb = c; moved = 1;
            }
        }
        if (!moved)
            step *= 0.5;
    }
    free(t);
    unit_from_angles(m, ba, bb, u);
    return dir_bounds(md, &L, u, SCAN, out);
}

/* ---- passivity and noise ------------------------------------------------ */

/* the passive range at one model from the 1-DOF range p1 for b = 1 */
static int passive_of(const mw_mdof_model *md, const mdl *L, const mw_passivity *p1,
                      mw_passivity *out)
{
    double Lc[36], W[36], lam[6];
    int n = md->n, i, j, l;
    out->M_min = -HUGE_VAL; out->M_max = HUGE_VAL;
    out->omega_neg = NAN; out->omega_pos = NAN;
    memcpy(Lc, md->B, sizeof Lc);
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', n, Lc, n) != 0) {
        out->M_min = out->M_max = out->m_width = 0.0;
        out->omega_neg = p1->omega_neg; out->omega_pos = p1->omega_pos;
        return MW_OK;
    }
    /* W = Lc^-1 Pj Lc^-T by two triangular solves */
    memcpy(W, L->Pj, sizeof W);
    for (j = 0; j < n; j++)               /* columns: Lc Y = Pj */
        for (i = 0; i < n; i++) {
            double s = W[i * n + j];
            for (l = 0; l < i; l++)
                s -= Lc[i * n + l] * W[l * n + j];
            W[i * n + j] = s / Lc[i * n + i];
        }
    for (i = 0; i < n; i++)               /* rows: W Lc^T = Y */
        for (j = 0; j < n; j++) {
            double s = W[i * n + j];
            for (l = 0; l < j; l++)
                s -= W[i * n + l] * Lc[j * n + l];
            W[i * n + j] = s / Lc[j * n + j];
        }
    for (i = 0; i < n; i++)
        for (j = 0; j < i; j++)
            W[i * n + j] = W[j * n + i] = 0.5 * (W[i * n + j] + W[j * n + i]);
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', n, W, n, lam) != 0)
        return MW_ENOCONV;
    for (i = 0; i < n; i++) {
        double lp, ln;
        if (lam[i] == 0.0)
            continue;
        lp = lam[i] > 0.0 ? p1->M_max / lam[i] : p1->M_min / lam[i];
        ln = lam[i] > 0.0 ? p1->M_min / lam[i] : p1->M_max / lam[i];
        if (lp < out->M_max) {
            out->M_max = lp;
            out->omega_pos = lam[i] > 0.0 ? p1->omega_pos : p1->omega_neg;
        }
        if (ln > out->M_min) {
            out->M_min = ln;
            out->omega_neg = lam[i] > 0.0 ? p1->omega_neg : p1->omega_pos;
        }
    }
    out->m_width = out->M_max - out->M_min;
    return MW_OK;
}

MW_API int mw_mdof_passivity_bounds(const mw_mdof_model *md, const mw_loop *loop,
                                    mw_passivity *out, mw_param_error *err)
{
    mdl L;
    mw_passivity p1;
    int rc = build(md, loop, &L, err);
    if (rc == MW_OK)
        rc = mw_passivity_bounds(1.0, loop, &p1, err);
    if (rc != MW_OK)
        return rc;
    return passive_of(md, &L, &p1, out);
}

/* the noise-free |mu| at one model from the filter's ||D H||_1 (l1) */
static void noise_of(const mw_mdof_model *md, const mdl *L, double l1, double *mu_max, int *joint)
{
    int n = md->n, i, j;
    *mu_max = HUGE_VAL;
    if (joint)
        *joint = -1;
    for (i = 0; i < n; i++) {
        double s = 0.0, mu;
        for (j = 0; j < n; j++)
            s += fabs(L->Pj[i * n + j]) * md->delta[j];
        if (!(s > 0.0))
            continue;
        mu = 2.0 * md->c[i] / (l1 * s);
        if (mu < *mu_max) {
            *mu_max = mu;
            if (joint)
                *joint = i;
        }
    }
}

MW_API int mw_mdof_noise_free(const mw_mdof_model *md, const mw_loop *loop, double *mu_max,
                              int *joint, mw_param_error *err)
{
    mdl L;
    double l1, tail;
    int rc = build(md, loop, &L, err);
    if (rc == MW_OK)
        rc = mw_filter_norm_l1(&L.f, 1e-12, &l1, &tail, err);
    if (rc != MW_OK)
        return rc;
    noise_of(md, &L, l1 + tail, mu_max, joint);
    return MW_OK;
}

/* ---- the workspace map ----------------------------------------------------- */

/* the Cartesian direction of the mode that goes unstable at M_max: the
 * eigenvector v of Lj(e^{j th}) whose eigenvalue is nearest -1/M_max is the
 * joint motion of that mode, x = J v its Cartesian motion (complex: an
 * ellipse), u the ellipse's major axis (top eigenvector of Re(x x^H)) */
static int mode_direction(const mw_mdof_model *md, const mdl *L, double th, double mu, double *u)
{
    int n = L->n, m = md->m, i, j, l, best = 0;
    double complex z = cos(th) + I * sin(th), G[36], Lm[36], fz = filt(L, z, th), x[6];
    lapack_complex_double w[6], vr[36];
    double R[36], ev[6];
    memset(u, 0, sizeof(double) * MW_MDOF_MAX);
    gd_eval(L, z, G);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double complex acc = 0.0;
            for (l = 0; l < n; l++)
                acc += G[i * n + l] * L->Pj[l * n + j];
            Lm[i * n + j] = fz * acc;
        }
    if (LAPACKE_zgeev(LAPACK_ROW_MAJOR, 'N', 'V', n, (lapack_complex_double *)Lm, n, w, NULL, 1,
                      vr, n) != 0)
        return MW_ENOCONV;
    for (i = 1; i < n; i++)
        if (cabs(w[i] + 1.0 / mu) < cabs(w[best] + 1.0 / mu))
            best = i;
    for (i = 0; i < m; i++) {
        x[i] = 0.0;
        for (j = 0; j < n; j++)
            x[i] += md->J[i * n + j] * vr[j * n + best];
    }
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++)
            R[i * m + j] = creal(x[i] * conj(x[j]));
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', m, R, m, ev) != 0)
        return MW_ENOCONV;
    {   /* the last column (largest eigenvalue), its largest entry positive */
        int big = 0;
        for (i = 0; i < m; i++) {
            u[i] = R[i * m + m - 1];
            if (fabs(u[i]) > fabs(u[big]))
                big = i;
        }
        if (u[big] < 0.0)
            for (i = 0; i < m; i++)
                u[i] = -u[i];
    }
    return MW_OK;
}

typedef struct map_job {
    const mw_mdof_model *models;
    const mw_loop *loop;
    mw_passivity p1;
    double l1;
    int points;
    mw_mdof_map_point *out;
} map_job;

static int map_one(void *ctx, size_t idx)
{
    const map_job *J = ctx;
    const mw_mdof_model *md = &J->models[idx];
    mw_mdof_map_point *o = &J->out[idx];
    mdl L;
    double lo, hi;
    int rc = build(md, J->loop, &L, NULL), i;
    if (rc == MW_OK)
        rc = L.marginal || J->points == SCAN ? bounds_of(&L, MW_BOUNDS_CROSSINGS, &o->stable)
                                                 : loci_scan(&L, J->points, 1, &o->stable);
    if (rc == MW_OK)
        rc = passive_of(md, &L, &J->p1, &o->passive);
    if (rc == MW_OK) {
        noise_of(md, &L, J->l1, &o->noise_free, &o->noise_joint);
        lo = o->stable.M_min > o->passive.M_min ? o->stable.M_min : o->passive.M_min;
        hi = o->stable.M_max < o->passive.M_max ? o->stable.M_max : o->passive.M_max;
        if (-o->noise_free > lo)
            lo = -o->noise_free;
        if (o->noise_free < hi)
            hi = o->noise_free;
        o->M_min = lo; o->M_max = hi;
        memset(o->u, 0, sizeof o->u);
        if (MW_FINITE(o->stable.M_max) && o->stable.M_max > 0.0 && MW_FINITE(o->stable.omega_star_pos))
            rc = mode_direction(md, &L, o->stable.omega_star_pos * L.T, o->stable.M_max, o->u);
    }
    if (rc != MW_OK) {
        o->stable.M_min = o->stable.M_max = NAN;
        o->stable.omega_star_neg = o->stable.omega_star_pos = NAN;
        o->M_min = o->M_max = o->noise_free = NAN;
        o->noise_joint = -1;
        for (i = 0; i < MW_MDOF_MAX; i++)
            o->u[i] = NAN;
    }
    return rc;
}

MW_API int mw_mdof_map(const mw_mdof_model *models, size_t count, const mw_loop *loop, int points,
                       int threads, mw_mdof_map_point *out, size_t *index, int *threads_used,
                       mw_param_error *err)
{
    map_job J;
    mw_filter f;
    double tail;
    size_t i;
    int rc;
    if (index)
        *index = 0;
    if (threads_used)
        *threads_used = 0;
    if (!loop || (count > 0 && (!models || !out)))
        return mw__param_fail(err, !loop ? "loop" : (!models ? "models" : "out"), "must not be NULL", 0.0);
    if (points != 0) {
        rc = mw__check_range(err, "points", "", (double)points, 64.0, 65536.0, 0, 0);
        if (rc != MW_OK)
            return rc;
    }
    rc = mw__check_range(err, "threads", "", (double)threads, 0.0, 256.0, 0, 0);
    if (rc == MW_OK)
        rc = mw_loop_check(loop, err);
    if (rc == MW_OK)
        rc = mw__loop_filter(loop, &f, err);
    if (rc == MW_OK)
        rc = mw_filter_norm_l1(&f, 1e-12, &J.l1, &tail, err);
    if (rc == MW_OK)
        rc = mw_passivity_bounds(1.0, loop, &J.p1, err);
    if (rc != MW_OK)
        return rc;
    J.l1 += tail;
    for (i = 0; i < count; i++) {
        rc = mw_mdof_check(&models[i], err);
        if (rc != MW_OK) {
            if (index)
                *index = i;
            return rc;
        }
    }
    J.models = models; J.loop = loop; J.points = points ? points : SCAN; J.out = out;
    return mw__pool_run(count, threads, 4, map_one, &J, index, threads_used);
}
