/* noise.c: describing function of the quantizer, eq. (26) of the M-Width
 * paper, and the limit-cycle prediction of eqs. (27)-(28) (see noise.h).
 * A [quantization intervals], delta [m], M [kg], omega [rad/s]. */
#include "mwidth/noise.h"
#include "internal.h"

MW_API int mw_describing_function(double A, double *N, mw_param_error *err)
{
    double s = 0.0;
    long l, top;
    int rc = mw__check_range(err, "A", "", A, 0.0, 1e6, 1, 0);
    if (rc != MW_OK)
        return rc;
    top = (long)floor(A);
    for (l = 1; l <= top; l++)
        s += sqrt((A - (double)l) * (A + (double)l));
    *N = 2.0 / (MW_PI * A) + 4.0 / (MW_PI * A * A) * s;
    return MW_OK;
}

MW_API int mw_limit_cycle_predict(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                  int model, double M, double delta, mw_limit_cycle *out,
                                  mw_param_error *err)
{
    mw_bounds b;
    double Mi, wi;
    int rc = mw__check_range(err, "M", "kg", M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", delta, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw_stability_bounds(dev, env, loop, model, &b, err);
    if (rc != MW_OK)
        return rc;
    out->exists = 0;
    out->A = out->amplitude_m = out->omega = out->frequency_hz = NAN;
    out->loop_stable = (M > b.M_min && M < b.M_max);
    if (M == 0.0 || !out->loop_stable)
        return MW_OK;
    Mi = M > 0.0 ? b.M_max : b.M_min;
    wi = M > 0.0 ? b.omega_star_pos : b.omega_star_neg;
    if (!MW_FINITE(Mi) || !(wi > 0.0))
        return MW_OK;                 /* no crossover of that sign, or only at w = 0 */
    out->exists = 1;
    out->A = 2.0 * M / (MW_PI * Mi);  /* N(A) = 2/(pi A) = Mi / M, A < 1 */
    out->amplitude_m = out->A * delta;
    out->omega = wi;
    out->frequency_hz = wi / (2.0 * MW_PI);
    return MW_OK;
}
