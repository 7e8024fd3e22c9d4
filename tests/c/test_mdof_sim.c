/* SPDX-License-Identifier: BSD-3-Clause */
/* test_mdof_sim.c: the n-axis law and the multibody simulator at n = 1
 * against their 1-DOF counterparts: mw_law_n_step is mw_law_step bit for
 * bit, and mw_mdof_simulate of a one-joint device given as a user function
 * table (M = m, no Coriolis, J = 1, fk = q) follows mw_simulate (exact ZOH,
 * plant.h) to the RK4 error, with the law, a spring, damping and a delay. */
#include <string.h>
#include "mwidth.h"
#include "check.h"

static int mass1(const void *ctx, const double *q, double *M)
{
    (void)q;
    M[0] = *(const double *)ctx;
    return MW_OK;
}

static int bias1(const void *ctx, const double *q, const double *qd, double *h)
{
    (void)ctx; (void)q; (void)qd;
    h[0] = 0.0;
    return MW_OK;
}

static int jac1(const void *ctx, const double *q, double *J)
{
    (void)ctx; (void)q;
    J[0] = 1.0;
    return MW_OK;
}

static int fk1(const void *ctx, const double *q, double *x)
{
    (void)ctx;
    x[0] = q[0];
    return MW_OK;
}

static void law_n1_bit_identical(void)
{
    mw_law_config cfg;
    mw_law one, ch[1];
    mw_law_n ln;
    double J = 1.0, tau, x;
    int i, same = 0;
    mw_law_config_default(&cfg);
    cfg.M = -0.07;
    cfg.n = 3;
    CHECK(mw_law_init(&one, &cfg, NULL) == MW_OK);
    CHECK(mw_law_n_init(&ln, ch, 1, 1, &cfg, NULL) == MW_OK);
    for (i = 0; i < 5000; i++) {
        double f;
        x = 52.5e-6 * floor(0.01 * sin(0.013 * i) / 52.5e-6 + 0.5 * sin(0.9 * i));
        if (i == 2500)
            x = -0.0;
        mw_law_n_step(&ln, &J, &x, NULL, &tau);
        f = mw_law_step(&one, x);
        same += memcmp(&f, &tau, sizeof f) == 0 && mw_law_n_status(&ln) == mw_law_status(&one);
    }
    CHECK_EQ_INT(same, 5000);
}

static void sim_n1_is_the_1dof_sim(int delay)
{
    double m = 0.2, e_max = 0.0, x_ref[3000], x_n[3000];
    mw_sim_config c1;
    mw_sim_out o1;
    mw_mdof_dev dev;
    mw_mdof_sim_config cn;
    mw_mdof_sim_out on;
    size_t k, N = 3000;
    mw_sim_config_default(&c1);
    c1.plant.dev.m = m;
    c1.plant.dev.b = 0.5;
    c1.plant.dev.c = 0.0;
    c1.plant.env.ke = 300.0;
    c1.plant.F_act_max = 1e6;
    c1.law.M = 0.1;
    c1.law.F_max = 1e6;
    c1.delay = delay;
    c1.quantize = 0;
    c1.v0 = 0.05;
    memset(&o1, 0, sizeof o1);
    o1.x = x_ref;
    CHECK(mw_simulate(&c1, N, &o1, NULL, NULL) == MW_OK);

    dev.n = dev.m = 1;
    dev.ctx = &m;
    dev.mass = mass1; dev.bias = bias1; dev.jacobian = jac1; dev.fk = fk1;
    mw_mdof_sim_config_default(&cn);
    cn.B[0] = 0.5;
    cn.Ke[0] = 300.0;
    cn.law = c1.law;
    cn.delay = delay;
    cn.quantize = 0;
    cn.qd0[0] = 0.05;
    memset(&on, 0, sizeof on);
    on.q = x_n;
    CHECK(mw_mdof_simulate(&dev, &cn, N, &on, NULL, NULL) == MW_OK);
    for (k = 0; k < N; k++)
        if (fabs(x_n[k] - x_ref[k]) > e_max)
            e_max = fabs(x_n[k] - x_ref[k]);
    /* amplitude ~ v0 / w = 1.3 mm; RK4 at 1e-4 s on w = 39 rad/s: ~1e-12 m */
    CHECK_CLOSE(e_max, 0.0, 1e-10);
    printf("delay %d: max |x_mdof - x_1dof| = %.3g m over %zu samples\n", delay, e_max, N);
}

static void config_checks(void)
{
    mw_mdof_dev dev;
    mw_mdof_sim_config cn;
    mw_mdof_planar2 p;
    mw_param_error err;
    mw_mdof_planar2_default(&p);
    CHECK(mw_mdof_dev_planar2(&dev, &p, NULL) == MW_OK);
    mw_mdof_sim_config_default(&cn);
    CHECK(mw_mdof_sim_config_check(&dev, &cn, NULL) == MW_OK);
    cn.B[1] = 1.0;                    /* not symmetric */
    CHECK(mw_mdof_sim_config_check(&dev, &cn, &err) == MW_EINVAL && strcmp(err.field, "B") == 0);
    cn.B[1] = 0.0;
    cn.law.T = 2e-3;                  /* the law's period differs */
    CHECK(mw_mdof_sim_config_check(&dev, &cn, &err) == MW_EINVAL && strcmp(err.field, "T") == 0);
    p.l1 = 0.0;
    CHECK(mw_mdof_dev_planar2(&dev, &p, &err) == MW_EINVAL && strcmp(err.field, "l1") == 0);
}

int main(void)
{
    law_n1_bit_identical();
    sim_n1_is_the_1dof_sim(0);
    sim_n1_is_the_1dof_sim(2);
    config_checks();
    return check_report("test_mdof_sim");
}
