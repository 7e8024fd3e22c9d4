/* SPDX-License-Identifier: BSD-3-Clause */
/* accuracy.c: closed-loop impedance Z(jw), eq. (40) of the M-Width paper, and
 * the effective mass and damping it corresponds to (Sec. VI; see accuracy.h).
 * w [rad/s], Z [N*s/m], E_M [kg], E_D [N*s/m]. */
#include "mwidth/accuracy.h"
#include "loop.h"
#include "filter_eval.h"
#include "internal.h"

static double complex control_path(const mw_loop *loop, const mw_filter *f, mw_model model,
                                   double w)
{
    double T = loop->T;
    double complex v;
    if (model == MW_MODEL_CONTINUOUS) {
        double complex s = I * w;
        v = 4.0 * s * s / ((s * T + 2.0) * (s * T + 2.0));
        v = mw__filter_mul_s(f, v, s);
        return v * cexp(-s * (0.5 * T + (double)loop->delay * T));
    } else {
        double th = w * T;
        double complex zi = cexp(-I * th);          /* z^-1 */
        v = (1.0 - zi) * (1.0 - zi) / (T * T);      /* D(z) */
        v = mw__filter_mul_zinv(f, v, zi);
        return v * cexp(-I * th * (double)loop->delay) * (1.0 - zi) / (I * th);
    }
}

MW_API int mw_closed_loop_impedance(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                    mw_model model, double M, const double *w, double *re, double *im,
                                    int len, mw_param_error *err)
{
    mw__loopfn L;
    int i, rc = mw__loop_build(dev, env, loop, model, &L, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < len; i++) {
        double complex s, Z;
        rc = mw__check_range(err, "w", "rad/s", w[i], 0.0, HUGE_VAL, 1, 1);
        if (rc != MW_OK)
            return rc;
        s = I * w[i];
        Z = L.Mt * s + L.Bt + L.K / s + M * control_path(loop, &L.f, model, w[i]) / s;
        re[i] = creal(Z);
        im[i] = cimag(Z);
    }
    return MW_OK;
}

MW_API int mw_effective_mass_damping(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                     mw_model model, double M, double w, double *E_M, double *E_D,
                                     mw_param_error *err)
{
    double re, im;
    int rc = mw_closed_loop_impedance(dev, env, loop, model, M, &w, &re, &im, 1, err);
    if (rc != MW_OK)
        return rc;
    *E_M = im / w;
    *E_D = re;
    return MW_OK;
}
