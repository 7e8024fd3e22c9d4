/* SPDX-License-Identifier: BSD-3-Clause */
#define MW_RESP_QUIET 0
#define MW_RESP_LIMIT_CYCLE 1
#define MW_RESP_UNSTABLE 2
typedef struct mw_detector { double window_s; double growth; int min_reversals; double quantum; } mw_detector;
typedef struct mw_response {
    int cls; int diverged; double ptp_first; double ptp_last; int saturated_last; int reversals;
    double freq_hz; double amp_m; double env_first; double env_last;
} mw_response;
typedef struct mw_sweep_config {
    mw_sim_config sim; double M_step; double M_limit; double duration; mw_detector det; int stop_at_unstable;
} mw_sweep_config;
typedef struct mw_sweep_result { size_t steps; double M_unstable; double M_noise; } mw_sweep_result;
void mw_detector_default(mw_detector *det);
int  mw_classify(const mw_detector *det, double T_s, const double *xq, const double *F_a,
                 const unsigned char *flags, size_t n, size_t i_end, int diverged,
                 mw_response *res, mw_param_error *err);
void mw_sweep_config_default(mw_sweep_config *cfg);
size_t mw_sweep_samples(const mw_sweep_config *cfg);
int  mw_sweep(const mw_sweep_config *cfg, double *xq_work, double *Fa_work, unsigned char *flags_work,
              double *M_out, mw_response *resp_out, size_t max_steps,
              mw_sweep_result *res, mw_param_error *err);
