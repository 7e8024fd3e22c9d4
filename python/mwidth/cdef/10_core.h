/* SPDX-License-Identifier: BSD-3-Clause */
int mw_quantize(double x_m, double delta_m, double *xq_m);
int mw_quantize_counts(double x_m, double delta_m, int32_t *counts);
int mw_quantize_array(const double *x_m, double *xq_m, size_t len, double delta_m, size_t *bad_index);

#define MW_LOWPASS_MAX_ORDER 8
int mw_cutoff_w0(double f0_hz, double w0_rad_s, double T_s, double *w0_out, mw_param_error *err);

typedef struct mw_law_config { double M; int n; double f0; double w0; double T; double F_max; } mw_law_config;
#define MW_LAW_SATURATED 1
#define MW_LAW_FAULT 2
#define MW_LAW_UNPRIMED 4
typedef struct mw_law { ...; } mw_law;
void   mw_law_config_default(mw_law_config *cfg);
int    mw_law_config_check(const mw_law_config *cfg, mw_param_error *err);
int    mw_law_init(mw_law *law, const mw_law_config *cfg, mw_param_error *err);
void   mw_law_reset(mw_law *law, double x0_m);
double mw_law_step(mw_law *law, double xq_m);
int    mw_law_run(mw_law *law, const double *xq_m, double *force_n, size_t len);
int    mw_law_set_M(mw_law *law, double M_kg, mw_param_error *err);
unsigned mw_law_status(const mw_law *law);
unsigned long long mw_law_saturations(const mw_law *law);

int mw_norm_l1(double T_s, double w0_rad_s, int n, double *l1, mw_param_error *err);
int mw_norm_l1_sum(double T_s, double w0_rad_s, int n, double rel_tol, size_t max_terms,
                   double *l1, double *tail_bound, size_t *terms, mw_param_error *err);
int mw_impulse_response(double T_s, double w0_rad_s, int n, double *g, size_t len, mw_param_error *err);
int mw_noise_free_mass(double c_N, double delta_m, double T_s, double w0_rad_s, int n,
                       double *M_max_kg, mw_param_error *err);

typedef struct mw_device { double m; double b; double c; double delta; } mw_device;
typedef struct mw_env { double me; double be; double ke; } mw_env;
int mw_device_preset(const char *name, mw_device *dev);
int mw_env_preset(const char *name, mw_env *env);
const char *mw_device_preset_name(int i);
const char *mw_env_preset_name(int i);
int mw_device_check(const mw_device *dev, mw_param_error *err);
int mw_env_check(const mw_env *env, mw_param_error *err);
