/* SPDX-License-Identifier: BSD-3-Clause */
#define MW_SIM_MAX_DELAY 64
enum mw_excitation_kind { MW_EXC_NONE = 0, MW_EXC_IMPULSE = 1, MW_EXC_CHIRP = 2, MW_EXC_ARRAY = 3 };
typedef struct mw_excitation {
    int kind; double t_start; double area; double width; double f_start, f_end;
    double duration; double amplitude; const double *samples; size_t n_samples;
} mw_excitation;
typedef struct mw_sim_config {
    mw_plant_config plant; mw_law_config law; int delay; int quantize; double x0, v0; mw_excitation exc;
} mw_sim_config;
#define MW_SIM_SATURATED 1
#define MW_SIM_STUCK 2
typedef struct mw_sim_out {
    double *t; double *x; double *xq; double *v; double *F_a; double *F_e; unsigned char *flags;
} mw_sim_out;
void mw_sim_config_default(mw_sim_config *cfg);
int  mw_sim_config_check(const mw_sim_config *cfg, mw_param_error *err);
double mw_excitation_value(const mw_excitation *e, double T_s, size_t k);
int  mw_simulate(const mw_sim_config *cfg, size_t n, const mw_sim_out *out, size_t *n_done, mw_param_error *err);
