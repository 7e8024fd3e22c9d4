/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_analysis.c: the analysis entry points on arbitrary device, environment
 * and loop parameters (stability.h, passivity.h, noise.h, accuracy.h). Each
 * call must return MW_OK or a negative code, never crash, and an MW_OK bound
 * pair must satisfy M_min <= 0 <= M_max. Input: 8 doubles and 3 bytes. */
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
    if (size < sizeof v + 3)
        return 0;
    memcpy(v, data, sizeof v);
    d.m = v[0]; d.b = v[1]; d.c = 0.0; d.delta = 1e-5;
    e.me = v[2]; e.be = v[3]; e.ke = v[4];
    l.T = v[5]; l.w0 = v[6];
    l.n = data[sizeof v] % 10;            /* 0..9: 9 is out of range */
    l.delay = data[sizeof v + 1] % 18;    /* 0..17: 17 is out of range */
    model = data[sizeof v + 2] % 3;       /* 2 is invalid */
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
    return 0;
}
