/* SPDX-License-Identifier: BSD-3-Clause */
typedef struct mw_plant_config {
    mw_device dev; mw_env env; double T; double F_act_max; double x_max; double v_max;
} mw_plant_config;
typedef struct mw_plant { ...; } mw_plant;
void    mw_plant_config_default(mw_plant_config *cfg);
int     mw_plant_config_check(const mw_plant_config *cfg, mw_param_error *err);
int     mw_plant_init(mw_plant *p, const mw_plant_config *cfg, mw_param_error *err);
void    mw_plant_reset(mw_plant *p, double x0_m, double v0_m_s);
int     mw_plant_advance(mw_plant *p, double F_act_N, double F_ext_N);
double  mw_plant_position(const mw_plant *p);
double  mw_plant_velocity(const mw_plant *p);
int32_t mw_plant_counts(const mw_plant *p);
int     mw_plant_stuck(const mw_plant *p);
int     mw_plant_clipped(const mw_plant *p);
unsigned long long mw_plant_events(const mw_plant *p);
void    mw_plant_flow(const mw_plant *p, double t_s, double u_N, double *x_m, double *v_m_s);
