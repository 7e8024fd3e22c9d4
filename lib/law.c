/* law.c: direct virtual-mass force law F = M H(z)^n D(z) x_q, eq. (4) of the
 * M-Width paper, with ZOH left to the caller (the value is held for one T).
 * x_q [m], M [kg], F [N]. Saturation at +-F_max; non-finite -> 0 N latched. */
#include "mwidth/law.h"
#include "blocks.h"
#include "internal.h"

MW_API void mw_law_config_default(mw_law_config *cfg)
{
    cfg->M = 0.0;
    cfg->n = 2;
    cfg->f0 = 25.0;
    cfg->w0 = 0.0;
    cfg->T = 1e-3;
    cfg->F_max = 10.0;
}

static int check(const mw_law_config *cfg, double *w0, mw_param_error *err)
{
    int rc = mw__check_range(err, "M", "kg", cfg->M, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "n", "", (double)cfg->n, 0, MW_LOWPASS_MAX_ORDER, 0, 0);
    if (rc == MW_OK)
        rc = mw_cutoff_w0(cfg->f0, cfg->w0, cfg->T, w0, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_max", "N", cfg->F_max, 0.0, HUGE_VAL, 1, 1);
    return rc;
}

MW_API int mw_law_config_check(const mw_law_config *cfg, mw_param_error *err)
{
    double w0;
    return check(cfg, &w0, err);
}

MW_API int mw_law_init(mw_law *law, const mw_law_config *cfg, mw_param_error *err)
{
    double w0;
    int rc = check(cfg, &w0, err);
    if (rc == MW_OK)
        rc = mw_diff2_init(&law->d, cfg->T, err);
    if (rc == MW_OK)
        rc = mw_lowpass_init(&law->h, cfg->n, w0, cfg->T, err);
    if (rc != MW_OK)
        return rc;
    law->M = cfg->M;
    law->F_max = cfg->F_max;
    law->saturations = 0;
    law->status = MW_LAW_UNPRIMED;
    return MW_OK;
}

MW_API void mw_law_reset(mw_law *law, double x0_m)
{
    mw_diff2_reset(&law->d, x0_m);
    mw_lowpass_reset(&law->h, 0.0);   /* at rest: zero acceleration everywhere */
    law->status = MW_FINITE(x0_m) ? 0u : MW_LAW_UNPRIMED;
}

/* The one per-sample implementation; mw_law_step and mw_law_run both inline it. */
static inline double law_step(mw_law *law, double x)
{
    double f;
    if (law->status & (MW_LAW_FAULT | MW_LAW_UNPRIMED)) {
        if (law->status & MW_LAW_FAULT)
            return 0.0;
        if (!MW_FINITE(x)) {
            law->status = MW_LAW_FAULT;
            return 0.0;
        }
        mw_law_reset(law, x);
    }
    f = law->M * mw__lowpass_step(&law->h, mw__diff2_step(&law->d, x));
    if (!MW_FINITE(f)) {            /* NaN/inf input, or overflow inside */
        law->status = MW_LAW_FAULT;
        return 0.0;
    }
    if (f > law->F_max || f < -law->F_max) {
        f = f > 0.0 ? law->F_max : -law->F_max;
        law->status = MW_LAW_SATURATED;
        law->saturations++;
    } else {
        law->status = 0u;
    }
    return f;
}

MW_API double mw_law_step(mw_law *law, double xq_m)
{
    return law_step(law, xq_m);
}

MW_API int mw_law_run(mw_law *law, const double *xq_m, double *force_n, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++)
        force_n[i] = law_step(law, xq_m[i]);
    return (law->status & MW_LAW_FAULT) ? MW_EFAULT : MW_OK;
}

MW_API int mw_law_set_M(mw_law *law, double M_kg, mw_param_error *err)
{
    int rc = mw__check_range(err, "M", "kg", M_kg, -MW_M_ABS_MAX, MW_M_ABS_MAX, 0, 0);
    if (rc == MW_OK)
        law->M = M_kg;
    return rc;
}

MW_API unsigned mw_law_status(const mw_law *law)
{
    return law->status;
}

MW_API unsigned long long mw_law_saturations(const mw_law *law)
{
    return law->saturations;
}
