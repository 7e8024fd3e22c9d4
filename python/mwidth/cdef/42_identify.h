/* SPDX-License-Identifier: BSD-3-Clause */
#define MW_ID_L2 2
#define MW_ID_L1 1
#define MW_ID_FORCE_ZOH 0
#define MW_ID_FORCE_INSTANT 1
typedef struct mw_ident_config {
    double T; int objective; int friction; double f_smooth; double v_min; int max_iter; double tol; double c_known;
    int force_sampling;
} mw_ident_config;
typedef struct mw_ident_result {
    double m, b, c; double residual_rms; size_t rows; int iterations;
} mw_ident_result;
void mw_ident_config_default(mw_ident_config *cfg);
int  mw_ident_config_check(const mw_ident_config *cfg, mw_param_error *err);
int  mw_identify(const mw_ident_config *cfg, const double *f, const double *x, size_t n,
                 mw_ident_result *res, mw_param_error *err);
int  mw_csv_parse(const char *buf, size_t len, double *t, double *f, double *x,
                  size_t cap, size_t *rows, size_t *bad_line);
int  mw_sample_period(const double *t, size_t n, double *T_s);
