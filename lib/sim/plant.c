/* SPDX-License-Identifier: BSD-3-Clause */
/* plant.c: the continuous plant of the nonlinear hybrid model, Fig. 1(b) and
 * eqs. (1), (8) of the M-Width paper: (m+me) x'' + (b+be) x' + ke x + c sgn(x')
 * = F_act + F_ext, integrated exactly over each ZOH sample with Karnopp
 * stick-slip friction and friction events located inside the sample.
 * x [m], v [m/s], forces [N], t [s]. See plant.h for the model and sign. */
#include "mwidth/plant.h"
#include "internal.h"

#define X_MAX_DEFAULT 1.0     /* m */
#define V_MAX_DEFAULT 100.0   /* m/s */
#define NSUB_MAX      4096    /* sub-steps per sample (T*omega_d bound) */

MW_API void mw_plant_config_default(mw_plant_config *cfg)
{
    mw_device_preset("phantom-l2", &cfg->dev);
    mw_env_preset("none", &cfg->env);
    cfg->T = 1e-3;
    cfg->F_act_max = 10.0;
    cfg->x_max = 0.0;
    cfg->v_max = 0.0;
}

MW_API int mw_plant_config_check(const mw_plant_config *cfg, mw_param_error *err)
{
    int rc = mw_device_check(&cfg->dev, err);
    if (rc == MW_OK)
        rc = mw_env_check(&cfg->env, err);
    if (rc == MW_OK)
        rc = mw__check_range(err, "T", "s", cfg->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "F_act_max", "N", cfg->F_act_max, 0.0, HUGE_VAL, 1, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "x_max", "m", cfg->x_max, 0.0, HUGE_VAL, 0, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "v_max", "m/s", cfg->v_max, 0.0, HUGE_VAL, 0, 1);
    return rc;
}

/* exp of the augmented 3x3 matrix [[A t, B t], [0, 0]] with B = (0, 1/mt):
 * Phi = exp(A t) (row-major 2x2) and g = int_0^t exp(A s) B ds (for u = 1 N).
 * The state is balanced first, (x, v/sigma) with sigma = sqrt(|A10|) (the
 * spring frequency), so the norm is ~ omega t however stiff the spring; the
 * exponential itself is mw__expm3 (expm.c, degree-18 Taylor, < 1e-22). */
static void expm_aug(double a10, double a11, double inv_mt, double t, double Phi[4], double g[2])
{
    double sg = fabs(a10) > 1.0 ? sqrt(fabs(a10)) : 1.0;
    double X[9] = { 0.0, sg * t, 0.0,  a10 / sg * t, a11 * t, inv_mt / sg * t,  0.0, 0.0, 0.0 };
    double E[9];
    mw__expm3(X, E);
    Phi[0] = E[0]; Phi[1] = E[1] / sg; Phi[2] = E[3] * sg; Phi[3] = E[4];
    g[0] = E[2];   g[1] = E[5] * sg;
}

MW_API int mw_plant_init(mw_plant *p, const mw_plant_config *cfg, mw_param_error *err)
{
    double q, wd;
    int rc = mw_plant_config_check(cfg, err);
    if (rc != MW_OK)
        return rc;
    p->mt = cfg->dev.m + cfg->env.me;
    p->bt = cfg->dev.b + cfg->env.be;
    p->ke = cfg->env.ke;
    p->c = cfg->dev.c;
    p->delta = cfg->dev.delta;
    p->T = cfg->T;
    p->F_act_max = cfg->F_act_max;
    p->x_max = cfg->x_max > 0.0 ? cfg->x_max : X_MAX_DEFAULT;
    p->v_max = cfg->v_max > 0.0 ? cfg->v_max : V_MAX_DEFAULT;
    p->A10 = -p->ke / p->mt;
    p->A11 = -p->bt / p->mt;
    /* discriminant of s^2 - A11 s - A10: q < 0 is oscillatory at omega_d = sqrt(-q);
     * v(t) then has zeros exactly pi/omega_d apart, so a sub-step shorter than that
     * holds at most one (and a sum of two real exponentials has at most one). */
    q = 0.25 * p->A11 * p->A11 + p->A10;
    p->nsub = 1;
    if (q < 0.0) {
        wd = sqrt(-q);
        if (!(p->T * wd / (0.9 * MW_PI) < (double)NSUB_MAX))
            return mw__param_fail(err, "ke", "T*sqrt(ke/(m+me)) too large for the plant sub-steps", cfg->env.ke);
        p->nsub = (int)ceil(p->T * wd / (0.9 * MW_PI));
        if (p->nsub < 1)
            p->nsub = 1;
    }
    p->h = p->T / (double)p->nsub;
    expm_aug(p->A10, p->A11, 1.0 / p->mt, p->h, p->Phi, p->g);
    mw_plant_reset(p, 0.0, 0.0);
    return MW_OK;
}

MW_API void mw_plant_reset(mw_plant *p, double x0_m, double v0_m_s)
{
    p->x = MW_FINITE(x0_m) ? x0_m : 0.0;
    p->v = MW_FINITE(v0_m_s) ? v0_m_s : 0.0;
    p->stuck = (p->v == 0.0 && fabs(p->ke * p->x) <= p->c) ? 1 : 0;
    p->clipped = 0;
    p->events = 0;
}

/* C(t) = sum q^k t^2k/(2k)!, S(t) = t sum q^k t^2k/(2k+1)!: exp(A t) =
 * e^{tr t/2} [C I + S (A - tr/2 I)], q = tr^2/4 - det. */
static void cs(double q, double t, double *C, double *S)
{
    double r = q * t * t;
    if (fabs(r) < 1e-2) {
        *C = 1.0 + r / 2.0 * (1.0 + r / 12.0 * (1.0 + r / 30.0 * (1.0 + r / 56.0 * (1.0 + r / 90.0))));
        *S = t * (1.0 + r / 6.0 * (1.0 + r / 20.0 * (1.0 + r / 42.0 * (1.0 + r / 72.0 * (1.0 + r / 110.0)))));
    } else if (q > 0.0) {
        double mu = sqrt(q);
        *C = cosh(mu * t);
        *S = sinh(mu * t) / mu;
    } else {
        double w = sqrt(-q);
        *C = cos(w * t);
        *S = sin(w * t) / w;
    }
}

/* First t in (0, R] where v(t) = 0, given v0 != 0 and v(R) of the other sign
 * (or 0). v(t) = e^{tr t/2} [C(t) v0 + S(t) w], w = A10 x0 + u/mt + tr v0/2;
 * the bracket holds one root; safeguarded Newton on g = C v0 + S w
 * (C' = q S, S' = C). */
static double zero_time(const mw_plant *p, double x0, double v0, double u, double R)
{
    double tr = p->A11, q = 0.25 * tr * tr + p->A10;
    double w = p->A10 * x0 + u / p->mt + 0.5 * tr * v0;
    double lo = 0.0, hi = R, t, C, S, gv, dg;
    int it;
    t = (w != 0.0) ? -v0 / w : 0.5 * R;     /* the q = 0 root as first guess */
    if (!(t > lo && t < hi))
        t = 0.5 * (lo + hi);
    for (it = 0; it < 100; it++) {
        cs(q, t, &C, &S);
        gv = C * v0 + S * w;
        if (gv == 0.0)
            return t;
        if ((gv > 0.0) == (v0 > 0.0))
            lo = t;
        else
            hi = t;
        dg = q * S * v0 + C * w;
        t = (dg != 0.0) ? t - gv / dg : 0.5 * (lo + hi);
        if (!(t > lo && t < hi))
            t = 0.5 * (lo + hi);
        if (hi - lo <= 4e-16 * R)
            break;
    }
    return t;
}

/* Advances (x, v) over the linear flow of duration t with input u. */
static void flow(const mw_plant *p, double t, double u, double *x, double *v)
{
    double Phi[4], g[2], x0 = *x, v0 = *v;
    expm_aug(p->A10, p->A11, 1.0 / p->mt, t, Phi, g);
    *x = Phi[0] * x0 + Phi[1] * v0 + g[0] * u;
    *v = Phi[2] * x0 + Phi[3] * v0 + g[1] * u;
}

MW_API void mw_plant_flow(const mw_plant *p, double t_s, double u_N, double *x_m, double *v_m_s)
{
    flow(p, t_s, u_N, x_m, v_m_s);
}

/* One sub-step h with total applied force F = F_act + F_ext. */
static void substep(mw_plant *p, double F)
{
    double R = p->h, x1, v1, u, Fn, s, tz;
    int full = 1, guard;
    if (p->c == 0.0) {               /* linear: no friction switching */
        x1 = p->Phi[0] * p->x + p->Phi[1] * p->v + p->g[0] * F;
        v1 = p->Phi[2] * p->x + p->Phi[3] * p->v + p->g[1] * F;
        if (fabs(x1) < MW_PLANT_FLUSH_X)   /* decaying at rest: no subnormals (plant.h) */
            x1 = 0.0;
        if (fabs(v1) < MW_PLANT_FLUSH_V)
            v1 = 0.0;
        p->x = x1;
        p->v = v1;
        p->stuck = 0;
        return;
    }
    for (guard = 0; guard < 8 && R > 0.0; guard++) {
        int from_rest = (p->v == 0.0);
        if (from_rest) {
            Fn = F - p->ke * p->x;
            if (fabs(Fn) <= p->c) {  /* static friction holds for the rest of the step */
                if (!p->stuck)
                    p->events++;
                p->stuck = 1;
                return;
            }
            if (p->stuck)
                p->events++;         /* breakaway */
            p->stuck = 0;
            s = Fn > 0.0 ? 1.0 : -1.0;
        } else {
            s = p->v > 0.0 ? 1.0 : -1.0;
        }
        u = F - s * p->c;
        x1 = p->x;
        v1 = p->v;
        if (full) {
            x1 = p->Phi[0] * p->x + p->Phi[1] * p->v + p->g[0] * u;
            v1 = p->Phi[2] * p->x + p->Phi[3] * p->v + p->g[1] * u;
        } else {
            flow(p, R, u, &x1, &v1);
        }
        if (v1 * s > 0.0) {          /* no velocity zero inside: the phase covers the step */
            p->x = x1;
            p->v = v1;
            return;
        }
        if (from_rest) {             /* a phase from rest cannot reverse within h < pi/omega_d */
            p->x = x1;
            p->v = 0.0;
            return;
        }
        tz = zero_time(p, p->x, p->v, u, R);
        x1 = p->x;
        v1 = p->v;
        flow(p, tz, u, &x1, &v1);
        p->x = x1;
        p->v = 0.0;                  /* the body stops here: stick or reverse */
        p->events++;
        R -= tz;
        full = 0;
    }
}

MW_API int mw_plant_advance(mw_plant *p, double F_act_N, double F_ext_N)
{
    int i;
    if (!MW_FINITE(F_act_N) || !MW_FINITE(F_ext_N))
        return MW_EINVAL;
    p->clipped = 0;
    if (F_act_N > p->F_act_max) {
        F_act_N = p->F_act_max;
        p->clipped = 1;
    } else if (F_act_N < -p->F_act_max) {
        F_act_N = -p->F_act_max;
        p->clipped = 1;
    }
    for (i = 0; i < p->nsub; i++)
        substep(p, F_act_N + F_ext_N);
    if (!(fabs(p->x) <= p->x_max) || !(fabs(p->v) <= p->v_max))
        return MW_EDIVERGED;
    return MW_OK;
}

MW_API double mw_plant_position(const mw_plant *p)
{
    return p->x;
}

MW_API double mw_plant_velocity(const mw_plant *p)
{
    return p->v;
}

MW_API int32_t mw_plant_counts(const mw_plant *p)
{
    double k = floor(p->x / p->delta);
    if (!(k >= -2147483648.0))
        return INT32_MIN;
    if (k > 2147483647.0)
        return INT32_MAX;
    return (int32_t)k;
}

MW_API int mw_plant_stuck(const mw_plant *p)
{
    return p->stuck;
}

MW_API int mw_plant_clipped(const mw_plant *p)
{
    return p->clipped;
}

MW_API unsigned long long mw_plant_events(const mw_plant *p)
{
    return p->events;
}
