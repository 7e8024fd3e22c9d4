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

#include <stdint.h>
#include <stdio.h>
#include "config.h"
#include "mwidth.h"
#include "mwidth/stability.h"
#include "mwidth/monitor.h"

typedef struct mw_preflight {
    char   filter[96];               /* the loop's low-pass analysed (mw_rt_filter_text) */
    int    T_us, delay;              /* period [us] and loop delay [samples] analysed */
    mw_renderer renderer;            /* the renderer checked (law.renderer and its keys) */
    const char *param;               /* its main parameter: "M" (direct) or "Mp" (indirect); a
                                      * static string (mw_preflight_param_name) */
    double M;                        /* that parameter's value [kg] (M, or the proxy mass Mp) */
    double M_min, M_max;             /* stable for every environment [kg] */
    double M_lo, M_hi;               /* allowed with the margin [kg] */
    char   env_min[32], env_max[32]; /* environments setting each bound */
    double M_noise_free;             /* eq. (37) [kg]; NAN unless the pure mass renderer */
    double C_l1, noise_force;        /* ||C||_1 [N/m], (delta/2) ||C||_1 [N] against c [N] */
    double c;                        /* the device's Coulomb friction [N] */
    int    stable_ok, noise_ok;
    /* the instability detector's thresholds from the law and the device
     * (mw_watch_config_for: F_noise = delta ||C||_1 needs the l1 norm, which
     * needs LAPACK, so it is computed here, in the gate's process), and for
     * an M-sweep the norms its F_noise follows: ||C||_1 of the mass term per
     * kg and of the rest [N/m] */
    mw_watch_config watch;
    double l1_M, l1_wall;
} mw_preflight;

/* (the device and law configurations come from mw_rt_device and
 * mw_rt_law_config of config.h) */
/* Runs the gate for the configured renderer with virtual mass M (the direct
 * renderer's M; the indirect one checks law.Mp). MW_OK (verdict in *pf) or
 * MW_* with msg. Two implementations, chosen at link time: preflight.c runs
 * it in this process (the tests, the gate helper); preflight_child.c runs
 * preflight.c's in the helper mwidth-rtd-gate and reads the verdict back
 * (the daemon: the analysis needs LAPACK, whose OpenBLAS would put a thread
 * and some 190 MB of buffers into the locked real-time process). */
int  mw_preflight_run(const mw_rt_config *cfg, double M, mw_preflight *pf, char *msg, size_t msglen);
void mw_preflight_print(const mw_preflight *pf, FILE *out);
/* "Mp" for the indirect renderer, "M" otherwise (preflight_print.c). */
const char *mw_preflight_param_name(const mw_renderer *r);

/* The gate helper's wire format (preflight_child.c <-> gate_main.c), over a
 * pipe between two binaries of the same build: the request is the header,
 * then the configuration as its bytes; the reply is the header, then rc, msg
 * and *pf as bytes. The header's size fields and build string make a helper
 * from another version refuse instead of misreading the struct. */
#define MW_GATE_MAGIC 0x4d574754u       /* "MWGT" */
typedef struct mw_gate_wire {
    uint32_t magic;
    uint32_t cfg_size, pf_size;         /* sizeof(mw_rt_config), sizeof(mw_preflight) */
    char     build[32];                 /* "libmwidth " mw_version() */
    double   M;                         /* the request's virtual mass [kg] (request only) */
    int32_t  rc;                        /* MW_OK or the gate's MW_* code (reply only) */
} mw_gate_wire;
void mw_gate_wire_init(mw_gate_wire *w);
/* n bytes from fd, across short reads and EINTR: 0, or -1 on an error or
 * EOF before n (the gate pipe's reader, both sides; preflight_print.c). */
int  mw_gate_read_all(int fd, void *p, size_t n);
/* The renderer in words, for every message that names what is rendered:
 * "M = 0.5 kg" (the pure mass), "K = 2000 N/m, B = 1 N*s/m, M = 0 kg" (a
 * wall), "Mp = 1 kg, Kc = 1000 N/m, Bc = 5 N*s/m" (the indirect coupling).
 * Returns buf. */
const char *mw_rt_renderer_text(const mw_renderer *r, char *buf, size_t len);
/* A stable or allowed range [lo, hi] kg in words: "[lo, hi] kg", or "empty"
 * when it is (NAN bounds: no value is stable). Returns buf. */
const char *mw_rt_range_text(double lo, double hi, char *buf, size_t len);

#endif
