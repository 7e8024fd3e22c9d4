/* SPDX-License-Identifier: BSD-3-Clause */
/* lowpass.c: n cascaded first-order low-pass filters H(z) = (1-a)z/(z-a),
 * a = exp(-w0 T), eq. (3) of the M-Width paper. w0 [rad/s], T [s]. */
#include "blocks.h"
#include "internal.h"

MW_API double mw_lowpass_pole(double w0_rad_s, double T_s)
{
    return exp(-w0_rad_s * T_s);
}

MW_API int mw_cutoff_w0(double f0_hz, double w0_rad_s, double T_s, double *w0_out,
                        mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", T_s, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc != MW_OK)
        return rc;
    if (f0_hz != 0.0 && w0_rad_s != 0.0)
        return mw__param_fail(err, "f0", "give the cut-off as f0 or as w0, not both", f0_hz);
    if (w0_rad_s != 0.0) {
        rc = mw__check_range(err, "w0", "rad/s", w0_rad_s, MW_W0T_MIN / T_s, MW_PI / T_s, 0, 1);
        if (rc == MW_OK)
            *w0_out = w0_rad_s;
        return rc;
    }
    /* f0 below Nyquist 1/(2T) */
    rc = mw__check_range(err, "f0", "Hz", f0_hz, MW_W0T_MIN / (2.0 * MW_PI * T_s), 0.5 / T_s, 0, 1);
    if (rc == MW_OK)
        *w0_out = 2.0 * MW_PI * f0_hz;
    return rc;
}

MW_API int mw_lowpass_init(mw_lowpass *h, int n, double w0_rad_s, double T_s,
                           mw_param_error *err)
{
    int rc = mw__check_range(err, "n", "", (double)n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", T_s, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "w0", "rad/s", w0_rad_s, MW_W0T_MIN / T_s, MW_PI / T_s, 0, 1);
    if (rc != MW_OK)
        return rc;
    h->n = n;
    h->a = mw_lowpass_pole(w0_rad_s, T_s);
    h->b = -expm1(-w0_rad_s * T_s);   /* 1 - a, accurate when w0 T << 1 */
    mw_lowpass_reset(h, 0.0);
    return MW_OK;
}

MW_API void mw_lowpass_reset(mw_lowpass *h, double u0)
{
    int i;
    for (i = 0; i < MW_LOWPASS_MAX_ORDER; i++)
        h->y[i] = (i < h->n) ? u0 : 0.0;
}

MW_API double mw_lowpass_step(mw_lowpass *h, double u)
{
    return mw__lowpass_step(h, u);
}
