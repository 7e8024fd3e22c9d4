/* SPDX-License-Identifier: BSD-3-Clause */
static const int MW_DEFAULT_PERIOD_US;
static const int MW_DEFAULT_N;
static const double MW_DEFAULT_F0_HZ;
static const double MW_DEFAULT_F_MAX_N;
static const int MW_DEFAULT_DELAY;
static const double MW_DEFAULT_MARGIN;
static const char *const MW_DEFAULT_DEVICE;
static const char *const MW_DEFAULT_ENVS;
#define MW_GATE_ENVS_MAX 16
typedef struct mw_gate {
    double M; double M_min, M_max; double M_lo, M_hi; int env_min, env_max;
    double M_noise_free; int stable_ok; int noise_ok;
} mw_gate;
int mw_gate_run(const mw_device *dev, const mw_env *envs, size_t n_envs, const mw_loop *loop,
                double margin, double M, mw_gate *out, mw_param_error *err);
