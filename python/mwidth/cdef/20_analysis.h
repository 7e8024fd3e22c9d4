/* SPDX-License-Identifier: BSD-3-Clause */
#define MW_MAX_DELAY 16
#define MW_PADE_ORDER 12
#define MW_POLY_MAX_DEGREE 40
#define MW_MODEL_DISCRETE 0
#define MW_MODEL_CONTINUOUS 1
typedef struct mw_loop { double T; int n; double w0; int delay; } mw_loop;
typedef struct mw_bounds { double M_min, M_max; double omega_star_neg, omega_star_pos; } mw_bounds;
int mw_loop_check(const mw_loop *loop, mw_param_error *err);
int mw_stability_bounds(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        int model, mw_bounds *out, mw_param_error *err);
int mw_stability_bounds_crossings(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                                  int model, mw_bounds *out, mw_param_error *err);
int mw_stability_bounds_poles(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              int model, mw_bounds *out, mw_param_error *err);
int mw_closed_loop_radius(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                          int model, double M, double *radius, mw_param_error *err);
typedef struct mw_bounds_grid { size_t count; const double *m, *b, *me, *be, *ke, *T, *w0; const int *n, *delay; } mw_bounds_grid;
#define MW_BOUNDS_DEFAULT 0
#define MW_BOUNDS_CROSSINGS 1
#define MW_BOUNDS_POLES 2
int mw_stability_bounds_grid(const mw_bounds_grid *grid, int model, int method, int threads,
                             mw_bounds *out, size_t *index, int *threads_used,
                             mw_param_error *err);
int mw_loop_response(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                     int model, const double *w, double *re, double *im, int len,
                     mw_param_error *err);
int mw_plant_zoh(const mw_device *dev, const mw_env *env, double T, double num[2],
                 double den[2], mw_param_error *err);
typedef struct mw_passivity { double M_min, M_max; double m_width; double omega_neg, omega_pos; } mw_passivity;
int mw_passivity_rhs(const mw_loop *loop, const double *w, double *R, int len, mw_param_error *err);
int mw_passivity_bounds(double b, const mw_loop *loop, mw_passivity *out, mw_param_error *err);
typedef struct mw_limit_cycle { int exists; int loop_stable; double A; double amplitude_m; double omega; double frequency_hz; } mw_limit_cycle;
int mw_describing_function(double A, double *N, mw_param_error *err);
int mw_limit_cycle_predict(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                           int model, double M, double delta, mw_limit_cycle *out, mw_param_error *err);
int mw_closed_loop_impedance(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                             int model, double M, const double *w, double *re, double *im,
                             int len, mw_param_error *err);
int mw_effective_mass_damping(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                              int model, double M, double w, double *E_M, double *E_D,
                              mw_param_error *err);
int mw_loop_polynomials(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        int model, double *num, int *num_deg, double *den, int *den_deg,
                        double *delay_s, mw_param_error *err);
