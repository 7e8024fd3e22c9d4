/* SPDX-License-Identifier: BSD-3-Clause */
/* poly.c: real polynomial arithmetic and the roots of a characteristic
 * polynomial Den(x) + M Num(x) (eqs. 14, 22 of the M-Width paper) as the
 * eigenvalues of its balanced companion matrix (diagonal scaling as in
 * LAPACK dgebal, which keeps the Hessenberg form, then LAPACKE dhseqr).
 * Fixed-size stack storage, degree <= MW_POLY_MAX_DEGREE; no allocation. */
#include <string.h>
#include <lapacke.h>
#include "loop.h"
#include "internal.h"

void mw__poly_set(mw__poly *p, int deg, const double *c)
{
    int j;
    p->deg = deg;
    for (j = 0; j <= deg; j++)
        p->c[j] = c[j];
}

void mw__poly_mul(mw__poly *p, const mw__poly *q)
{
    double r[MW_POLY_MAX_DEGREE + 1];
    int i, j, d = p->deg + q->deg;
    /* every caller stays within MW_POLY_MAX_DEGREE (loop.h); a product
     * beyond it becomes the zero polynomial, never an overflow */
    if (p->deg < 0 || q->deg < 0 || d > MW_POLY_MAX_DEGREE) {
        p->deg = -1;
        return;
    }
    for (i = 0; i <= d; i++)
        r[i] = 0.0;
    for (i = 0; i <= p->deg; i++)
        for (j = 0; j <= q->deg; j++)
            r[i + j] += p->c[i] * q->c[j];
    mw__poly_set(p, d, r);
}

void mw__poly_mul_lin(mw__poly *p, double a1, double a0)
{
    mw__poly q;
    double c[2];
    c[0] = a0; c[1] = a1;
    mw__poly_set(&q, a1 != 0.0 ? 1 : 0, c);
    mw__poly_mul(p, &q);
}

void mw__poly_scale(mw__poly *p, double s)
{
    int j;
    for (j = 0; j <= p->deg; j++)
        p->c[j] *= s;
}

double complex mw__poly_eval(const mw__poly *p, double complex x)
{
    double complex y = 0.0;
    int j;
    for (j = p->deg; j >= 0; j--)
        y = y * x + p->c[j];
    return y;
}

/* Diagonal scaling of the d x d column-major H by powers of 2 until row and
 * column norms balance (the scaling-only part of LAPACK dgebal, Parlett and
 * Reinsch): the eigenvalues are unchanged and their accuracy is that of the
 * balanced matrix. Inline because the BLAS-level dgebal costs as much as the
 * eigenvalues themselves at these sizes. */
static void balance(double *H, int d)
{
    int i, j, again = 1, sweeps = 0;
    while (again && sweeps++ < 64) {
        again = 0;
        for (i = 0; i < d; i++) {
            double c = 0.0, r = 0.0, f = 1.0, g, s;
            for (j = 0; j < d; j++)
                if (j != i) {
                    c += fabs(H[i * d + j]);       /* column i */
                    r += fabs(H[j * d + i]);       /* row i */
                }
            if (c == 0.0 || r == 0.0)
                continue;
            s = c + r;
            g = r / 2.0;
            while (c < g && f < 1e300) {
                f *= 2.0; c *= 2.0; r /= 2.0; g /= 2.0;
            }
            g = c / 2.0;
            while (g >= r && f > 1e-300) {
                f /= 2.0; c /= 2.0; g /= 2.0; r *= 2.0;
            }
            if (c + r < 0.95 * s) {
                again = 1;
                for (j = 0; j < d; j++) {
                    H[j * d + i] /= f;             /* row i */
                    H[i * d + j] *= f;             /* column i */
                }
            }
        }
    }
}

int mw__char_roots(const mw__poly *den, const mw__poly *num, double M,
                   double *re, double *im)
{
    double c[MW_POLY_MAX_DEGREE + 1];
    double H[MW_POLY_MAX_DEGREE * MW_POLY_MAX_DEGREE], work[MW_POLY_MAX_DEGREE];
    int d = den->deg > num->deg ? den->deg : num->deg;
    int j, lo = 0, ilo, ihi, info;
    for (j = 0; j <= d; j++)
        c[j] = (j <= den->deg ? den->c[j] : 0.0) + M * (j <= num->deg ? num->c[j] : 0.0);
    while (d >= 0 && c[d] == 0.0)
        d--;
    if (d < 0)
        return MW_ERANGE;                 /* identically zero: every x is a root */
    while (lo < d && c[lo] == 0.0) {      /* exact roots at x = 0 */
        re[lo] = 0.0; im[lo] = 0.0;
        lo++;
    }
    d -= lo;
    if (d == 0)
        return lo;
    /* monic companion matrix (column-major), first row -c[d-1]/c[d] ... */
    memset(H, 0, sizeof(double) * (size_t)(d * d));
    for (j = 0; j < d; j++)
        H[j * d] = -c[lo + d - 1 - j] / c[lo + d];
    for (j = 1; j < d; j++)
        H[(j - 1) * d + j] = 1.0;
    balance(H, d);
    ilo = 1; ihi = d;
    info = LAPACKE_dhseqr_work(LAPACK_COL_MAJOR, 'E', 'N', d, ilo, ihi, H, d,
                               re + lo, im + lo, NULL, 1, work, MW_POLY_MAX_DEGREE);
    if (info != 0)
        return MW_ENOCONV;
    return lo + d;
}
