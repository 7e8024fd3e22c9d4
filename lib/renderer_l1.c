/* SPDX-License-Identifier: BSD-3-Clause */
/* renderer_l1.c: mw_renderer_norm_l1 (renderer.h), apart from renderer.c so
 * that the daemon, which bounds its detector's quantization noise with it,
 * links no LAPACK (rt/rt.mk): this file needs only the filter and norm.c.
 * Units: K, Kc [N/m], B, Bc [N*s/m], M, Mp [kg], T [s]. */
#include "mwidth/renderer.h"
#include "mwidth/norm.h"
#include "loop.h"
#include "filter_eval.h"
#include "internal.h"

/* ---- the l1 norm and the noise condition ---------------------------------- */

MW_API int mw_renderer_norm_l1(const mw_loop *loop, const mw_renderer *r, double rel_tol, double *l1,
                               double *tail_bound, mw_param_error *err)
{
    mw_filter f;
    double T = loop->T;
    int rc = mw_renderer_check(r, err);
    if (rc == MW_OK)
        rc = mw_loop_check(loop, err);
    if (rc == MW_OK)
        rc = mw__loop_filter(loop, &f, err);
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
        if (!(rad < 1.0) && !(Bc * T / Mp > 0.0))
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
