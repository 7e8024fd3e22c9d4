/* SPDX-License-Identifier: BSD-3-Clause */
/* passivity.c: the passive virtual-mass range and M-Width, eq. (11) of the
 * M-Width paper in Colgate & Schenkel's sign convention (see passivity.h for
 * the derivation and the paper's misprint). b [N*s/m], M [kg], T [s]. */
#include "mwidth/passivity.h"
#include "loop.h"
#include "filter_eval.h"
#include "internal.h"

#define PASS_SCAN 4096

typedef struct { double T; int k; mw_filter f; } qlaw;

/* R(theta) for M = 1 kg, theta = w T in (0, pi]:
 * (T/2)/(1 - cos th) Re{(1 - e^{-j th}) D H^n e^{-j k th}}, with
 * 1 - cos th = 2 sin^2(th/2) and (1 - e^{-j th}) = 2j sin(th/2) e^{-j th/2}:
 * D(e^{j th}) = (1 - e^{-j th})^2 / T^2, so the ratio is
 * Re{ (2j s)^3 e^{-3j th/2} H^n e^{-j k th} } / (4 s^2 T), s = sin(th/2). */
double mw__passivity_rm(const mw_filter *f, double T, int k, double th)
{
    double s = sin(0.5 * th);
    double complex z = cexp(I * th), h = mw__filter_h_z(f, z), v;
    v = -8.0 * I * s * s * s * cexp(-1.5 * I * th) * h * cexp(-(double)k * I * th);
    return creal(v) / (4.0 * s * s * T);
}

static double rhs(const qlaw *q, double th)
{
    return mw__passivity_rm(&q->f, q->T, q->k, th);
}

static int setup(const mw_loop *loop, qlaw *q, mw_param_error *err)
{
    int rc = mw_loop_check(loop, err);
    if (rc == MW_OK)
        rc = mw__loop_filter(loop, &q->f, err);
    q->T = loop->T; q->k = loop->delay;
    return rc;
}

MW_API int mw_passivity_rhs(const mw_loop *loop, const double *w, double *R, int len,
                            mw_param_error *err)
{
    qlaw q;
    int i, rc = setup(loop, &q, err);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < len; i++) {
        rc = mw__check_range(err, "w", "rad/s", w[i], 0.0, MW_PI / loop->T * (1.0 + 1e-12), 0, 0);
        if (rc != MW_OK)
            return rc;
        R[i] = w[i] == 0.0 ? 0.0 : rhs(&q, w[i] * loop->T);
    }
    return MW_OK;
}

/* the max over (0, pi] of sign * R(theta), refined by golden section */
static double worst(const qlaw *q, double sign, double *th_best)
{
    double best = -HUGE_VAL, tb = MW_PI, lo, hi, g = 0.5 * (sqrt(5.0) - 1.0);
    int i, ib = PASS_SCAN;
    for (i = 1; i <= PASS_SCAN; i++) {
        double th = MW_PI * (double)i / PASS_SCAN, v = sign * rhs(q, th);
        if (v > best) {
            best = v; ib = i;
        }
    }
    /* the first grid point may hide a sharper peak at low frequency: log scan */
    for (i = 0; i < 256; i++) {
        double th = MW_PI / PASS_SCAN * pow(1e-6, (double)i / 256.0), v = sign * rhs(q, th);
        if (v > best) {
            best = v; ib = -1; tb = th;
        }
    }
    if (ib > 0) {
        lo = MW_PI * (double)(ib - 1) / PASS_SCAN;
        hi = ib < PASS_SCAN ? MW_PI * (double)(ib + 1) / PASS_SCAN : MW_PI;
        if (lo <= 0.0)
            lo = 1e-9;
        while (hi - lo > 1e-12) {
            double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
            if (sign * rhs(q, x1) > sign * rhs(q, x2))
                hi = x2;
            else
                lo = x1;
        }
        tb = 0.5 * (lo + hi);
        if (sign * rhs(q, tb) < best)      /* the grid point itself (e.g. th = pi) */
            tb = MW_PI * (double)ib / PASS_SCAN;
        best = sign * rhs(q, tb);
    }
    *th_best = tb;
    return best;
}

MW_API int mw_passivity_bounds(double b, const mw_loop *loop, mw_passivity *out,
                               mw_param_error *err)
{
    qlaw q;
    double th, rp, rn;
    int rc = mw__check_range(err, "b", "N*s/m", b, 0.0, HUGE_VAL, 0, 1);
    if (rc == MW_OK)
        rc = setup(loop, &q, err);
    if (rc != MW_OK)
        return rc;
    rp = worst(&q, 1.0, &th);
    if (rp > 0.0) {
        out->M_max = b / rp; out->omega_pos = th / q.T;
    } else {
        out->M_max = HUGE_VAL; out->omega_pos = NAN;
    }
    rn = worst(&q, -1.0, &th);
    if (rn > 0.0) {
        out->M_min = -b / rn; out->omega_neg = th / q.T;
    } else {
        out->M_min = -HUGE_VAL; out->omega_neg = NAN;
    }
    out->m_width = out->M_max - out->M_min;
    return MW_OK;
}
