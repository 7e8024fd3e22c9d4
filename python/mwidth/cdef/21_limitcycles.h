/* SPDX-License-Identifier: BSD-3-Clause */
int mw_phase_crossovers(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                        int model, double *w, double *M, int *dir, int max, int *count,
                        mw_param_error *err);
#define MW_LC_MAX_CROSSINGS 128
typedef struct mw_lc_branch {
    double A; double amplitude_m; double omega; double frequency_hz; double M_i; int stable;
} mw_lc_branch;
int mw_limit_cycles(const mw_device *dev, const mw_env *env, const mw_loop *loop,
                    int model, double M, double delta, double A_max,
                    mw_lc_branch *out, int max, int *count, mw_param_error *err);
