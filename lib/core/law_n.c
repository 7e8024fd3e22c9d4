/* SPDX-License-Identifier: BSD-3-Clause */
/* law_n.c: law.h's law over m Cartesian channels, tau = J^T F (law_n.h). In
 * the embeddable core: no libm, no heap. */
#include "mwidth/law_n.h"
#include "internal.h"

MW_API int mw_law_n_init(mw_law_n *law, mw_law *channels, int n, int m, const mw_law_config *cfg,
                         mw_param_error *err)
{
    int k, rc = mw__check_range(err, "n", "", (double)n, 1, MW_LAW_N_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "m", "", (double)m, 1, MW_LAW_N_MAX, 0, 0);
    if (rc == MW_OK && channels == NULL)
        rc = mw__param_fail(err, "channels", "must point to m mw_law", 0.0);
    for (k = 0; rc == MW_OK && k < m; k++)
        rc = mw_law_init(&channels[k], cfg, err);
    if (rc != MW_OK)
        return rc;
    law->ch = channels;
    law->n = n;
    law->m = m;
    law->status = MW_LAW_UNPRIMED;
    return MW_OK;
}

MW_API void mw_law_n_reset(mw_law_n *law, const double *x0)
{
    int k;
    for (k = 0; k < law->m; k++)
        mw_law_reset(&law->ch[k], x0[k]);
    law->status = 0u;
    for (k = 0; k < law->m; k++)
        law->status |= mw_law_status(&law->ch[k]);
}

/* channel k's position: x_k given, or (J qq)_k from the first product, not
 * from 0.0: 0.0 + -0.0 would turn a -0 into +0, and n = 1 must be
 * bit-identical to mw_law_step */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline double chan_x(const double *J, const double *qq, const double *x, int n, int k)
{
    double xk;
    int i;
    if (x)
        return x[k];
    xk = J[k * n] * qq[0];
    for (i = 1; i < n; i++)
        xk += J[k * n + i] * qq[i];
    return xk;
}

/* The step with n and m as arguments, always inlined: with constants (the
 * cases of mw_law_n_step) the loops unroll, as law.c's sections do. The
 * status is read from the channel (mw_law_status's bits) without a call;
 * channel 0 before the loop, so that F[0] is set on every path (no
 * initialiser: that would be a memset per step). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline unsigned step_nm(mw_law_n *law, const double *J, const double *qq, const double *x,
                               double *tau, int n, int m)
{
    double F[MW_LAW_N_MAX];
    int i, k;
    unsigned st;
    F[0] = mw_law_step(&law->ch[0], chan_x(J, qq, x, n, 0));
    st = law->ch[0].status;
    for (k = 1; k < m; k++) {
        F[k] = mw_law_step(&law->ch[k], chan_x(J, qq, x, n, k));
        st |= law->ch[k].status;
    }
    for (i = 0; i < n; i++) {
        double t = J[i] * F[0];          /* J^T F, again from the first product */
        for (k = 1; k < m; k++)
            t += J[k * n + i] * F[k];
        tau[i] = t;
    }
    st &= MW_LAW_SATURATED | MW_LAW_FAULT | MW_LAW_UNPRIMED;   /* mw_law_status's bits */
    law->status = st;
    return st;
}

MW_API unsigned mw_law_n_step(mw_law_n *law, const double *J, const double *qq, const double *x,
                              double *tau)
{
    int n = law->n, m = law->m;
    if (n == m) {
        switch (n) {
        case 1: return step_nm(law, J, qq, x, tau, 1, 1);
        case 2: return step_nm(law, J, qq, x, tau, 2, 2);
        case 3: return step_nm(law, J, qq, x, tau, 3, 3);
        default: break;
        }
    }
    return step_nm(law, J, qq, x, tau, n, m);
}

MW_API int mw_law_n_set_M(mw_law_n *law, double M_kg, mw_param_error *err)
{
    int k, rc = mw__check_range(err, "M", "kg", M_kg, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    for (k = 0; rc == MW_OK && k < law->m; k++)
        rc = mw_law_set_M(&law->ch[k], M_kg, err);
    return rc;
}

MW_API unsigned mw_law_n_status(const mw_law_n *law)
{
    return law->status;
}
