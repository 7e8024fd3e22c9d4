/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_analysis.c: the analysis entry points on arbitrary device, environment
 * and loop parameters (stability.h, passivity.h, noise.h, accuracy.h). Each
 * call must return MW_OK or a negative code, never crash, and an MW_OK bound
 * pair must satisfy M_min <= 0 <= M_max. Input: 8 doubles and 4 bytes; the
 * last selects the filter: the cascade from n / w0, a Butterworth or Bessel
 * designed from them (mw_loop.filter), or the remaining input bytes as a raw
 * mw_filter (a corrupted value that every entry point must refuse).
 * The renderers of renderer.h on the same values: kind = byte 2 % 3 (2 is
 * invalid), K = v[6], B = v[3], M = v[7], Mp = v[2], Kc = v[4], Bc = v[3],
 * vary = byte 1 % 4 (3 is invalid), method = byte 0 % 4 (3 is invalid):
 * mw_renderer_check, _bounds, _passivity, _norm_l1 and the gate return MW_OK
 * or a negative code; an MW_OK range with given_ok holds the given value. */
#include <stdint.h>
#include <string.h>
#include <stdlib.h>
#include "mwidth.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double v[8];
    mw_device d;
    mw_env e;
    mw_loop l = {0};
    mw_bounds b;
    mw_passivity p;
    mw_limit_cycle lc;
    mw_param_error pe;
    double re, im;
    int model, rc;
    if (size < sizeof v + 4)
        return 0;
    memcpy(v, data, sizeof v);
    d.m = v[0]; d.b = v[1]; d.c = 0.0; d.delta = 1e-5;
    e.me = v[2]; e.be = v[3]; e.ke = v[4];
    l.T = v[5]; l.w0 = v[6];
    l.n = data[sizeof v] % 10;            /* 0..9: 9 is out of range */
    l.delay = data[sizeof v + 1] % 18;    /* 0..17: 17 is out of range */
    model = data[sizeof v + 2] % 3;       /* 2 is invalid */
    switch (data[sizeof v + 3] % 4) {
    case 1:
    case 2:
        if (mw_filter_init(&l.filter, (mw_filter_kind)(data[sizeof v + 3] % 4), l.n, 0.0, l.w0, l.T,
                           &pe) == MW_OK) {
            double l1, tail, Mn;
            l.n = 0; l.w0 = 0.0;
            if (mw_filter_norm_l1(&l.filter, 1e-9, &l1, &tail, &pe) == MW_OK && !(l1 > 0.0 && tail >= 0.0))
                abort();
            (void)mw_noise_free_mass_filter(0.1, 1e-5, &l.filter, &Mn, &pe);
        }
        break;
    case 3: {
        size_t off = sizeof v + 4, k = size - off < sizeof l.filter ? size - off : sizeof l.filter;
        memcpy(&l.filter, data + off, k);
        break;
    }
    default:
        break;
    }
    rc = mw_stability_bounds(&d, &e, &l, model, &b, &pe);
    if (rc == MW_OK && !(b.M_min <= 0.0 && b.M_max >= 0.0))
        abort();
    (void)mw_passivity_bounds(v[1], &l, &p, &pe);
    (void)mw_limit_cycle_predict(&d, &e, &l, model, v[7], 1e-5, &lc, &pe);
    {
        mw_lc_branch br[4];
        int cnt = 0;
        if (mw_limit_cycles(&d, &e, &l, model, v[7], 1e-5, 20.0, br, 4, &cnt, &pe) == MW_OK && cnt < 0)
            abort();
    }
    (void)mw_closed_loop_impedance(&d, &e, &l, model, v[7], &v[6], &re, &im, 1, &pe);
    {
        mw_renderer r;
        mw_range rg;
        mw_gate g;
        double l1, tail, p0;
        int vary = data[sizeof v + 1] % 4, method = data[sizeof v] % 4;
        r.kind = (mw_renderer_kind)(data[sizeof v + 2] % 3);
        r.K = v[6]; r.B = v[3]; r.M = v[7];
        r.Mp = v[2]; r.Kc = v[4]; r.Bc = v[3];
        p0 = vary == MW_VARY_M ? (r.kind == MW_RENDERER_INDIRECT ? r.Mp : r.M)
           : vary == MW_VARY_K ? (r.kind == MW_RENDERER_INDIRECT ? r.Kc : r.K)
           : (r.kind == MW_RENDERER_INDIRECT ? r.Bc : r.B);
        rc = mw_renderer_check(&r, &pe);
        if (rc > 0 || (r.kind == 2 && rc != MW_EINVAL))
            abort();
        rc = mw_renderer_bounds(&d, &e, &l, &r, (mw_vary)vary, method, &rg, &pe);
        if (rc > 0 || (rc == MW_OK && rg.given_ok && !(rg.min <= p0 && p0 <= rg.max)))
            abort();
        rc = mw_renderer_passivity(v[1], &l, &r, (mw_vary)vary, &rg, &pe);
        if (rc > 0 || (rc == MW_OK && rg.given_ok && !(rg.min <= p0 && p0 <= rg.max)))
            abort();
        rc = mw_renderer_norm_l1(&l, &r, 1e-9, &l1, &tail, &pe);
        if (rc > 0 || (rc == MW_OK && !(l1 >= 0.0 && tail >= 0.0)))
            abort();
        d.c = 0.1;
        rc = mw_gate_run_renderer(&d, &e, 1, &l, &r, 0.1, &g, &pe);
        if (rc > 0 || (rc == MW_OK && g.stable_ok && !(g.M_lo <= g.M && g.M <= g.M_hi)))
            abort();
    }
    return 0;
}
