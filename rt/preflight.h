/* SPDX-License-Identifier: BSD-3-Clause */
/* preflight.h: the safety gate run before the amplifier is enabled: the
 * library's mw_gate_run() (lib/include/mwidth/gate.h: the stable range over
 * preflight.envs less preflight.margin, and the eq. 37 noise-free bound) on
 * the configured device and loop (T, the configured low-pass of [law] as
 * mw_rt_loop builds it, delay; mw_gate_run_renderer for law.renderer and
 * its K, B or Mp, Kc, Bc) -- the same computation `mwidth analyze
 * --config` reports. Verdict: refuse when M is outside the allowed range, warn when it is outside
 * the noise-free region; --force-unsafe turns a refusal into a loud warning. */
#ifndef MW_RT_PREFLIGHT_H
#define MW_RT_PREFLIGHT_H

#include <stdio.h>
#include "config.h"
#include "mwidth.h"
#include "mwidth/stability.h"

typedef struct mw_preflight {
    char   filter[96];               /* the loop's low-pass analysed (mw_rt_filter_text) */
    int    T_us, delay;              /* period [us] and loop delay [samples] analysed */
    mw_renderer renderer;            /* the renderer checked (law.renderer and its keys) */
    const char *param;               /* its main parameter: "M" (direct) or "Mp" (indirect) */
    double M;                        /* that parameter's value [kg] (M, or the proxy mass Mp) */
    double M_min, M_max;             /* stable for every environment [kg] */
    double M_lo, M_hi;               /* allowed with the margin [kg] */
    char   env_min[32], env_max[32]; /* environments setting each bound */
    double M_noise_free;             /* eq. (37) [kg]; NAN unless the pure mass renderer */
    double C_l1, noise_force;        /* ||C||_1 [N/m], (delta/2) ||C||_1 [N] against c [N] */
    double c;                        /* the device's Coulomb friction [N] */
    int    stable_ok, noise_ok;
} mw_preflight;

/* (the device and law configurations come from mw_rt_device and
 * mw_rt_law_config of config.h) */
/* Runs the gate for the configured renderer with virtual mass M (the direct
 * renderer's M; the indirect one checks law.Mp). MW_OK (verdict in *pf) or
 * MW_* with msg. */
int  mw_preflight_run(const mw_rt_config *cfg, double M, mw_preflight *pf, char *msg, size_t msglen);
void mw_preflight_print(const mw_preflight *pf, FILE *out);
/* The renderer in words, for every message that names what is rendered:
 * "M = 0.5 kg" (the pure mass), "K = 2000 N/m, B = 1 N*s/m, M = 0 kg" (a
 * wall), "Mp = 1 kg, Kc = 1000 N/m, Bc = 5 N*s/m" (the indirect coupling).
 * Returns buf. */
const char *mw_rt_renderer_text(const mw_renderer *r, char *buf, size_t len);
/* A stable or allowed range [lo, hi] kg in words: "[lo, hi] kg", or "empty"
 * when it is (NAN bounds: no value is stable). Returns buf. */
const char *mw_rt_range_text(double lo, double hi, char *buf, size_t len);

#endif
