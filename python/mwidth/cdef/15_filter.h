/* SPDX-License-Identifier: BSD-3-Clause */
typedef enum mw_filter_kind { MW_FILTER_CASCADE = 0, MW_FILTER_BUTTER = 1, MW_FILTER_BESSEL = 2,
    MW_FILTER_SOS = 3 } mw_filter_kind;
#define MW_FILTER_KIND_COUNT 4
#define MW_FILTER_MAX_ORDER 8
#define MW_FILTER_MAX_SECTIONS 4
static const double MW_FILTER_RADIUS_MAX;
static const double MW_FILTER_DC_TOL;
typedef struct mw_filter { mw_filter_kind kind; int order; double w0; double T; int n_sections;
    double sos[4][6]; double a, b; double radius; } mw_filter;
typedef struct mw_filter_state { double s[8]; } mw_filter_state;
int mw_filter_init(mw_filter *f, mw_filter_kind kind, int order, double f0_hz, double w0_rad_s,
                   double T_s, mw_param_error *err);
int mw_filter_init_sos(mw_filter *f, const double *sos, int n_sections, double T_s, mw_param_error *err);
int mw_filter_check(const mw_filter *f, mw_param_error *err);
const char *mw_filter_kind_name(int kind);
void   mw_filter_reset(const mw_filter *f, mw_filter_state *s, double u0);
double mw_filter_step(const mw_filter *f, mw_filter_state *s, double u);
void   mw_filter_run(const mw_filter *f, mw_filter_state *s, const double *u, double *y, size_t len);
int    mw_filter_response(const mw_filter *f, const double *w, double *re, double *im, size_t len,
                          mw_param_error *err);
void   mw_filter_eval_z(const mw_filter *f, double z_re, double z_im, double *h_re, double *h_im);
int    mw_filter_polynomials(const mw_filter *f, double *num, double *den);
void   mw_filter_impulse(const mw_filter *f, double *h, size_t len);
double mw_filter_pole_radius(const mw_filter *f);
