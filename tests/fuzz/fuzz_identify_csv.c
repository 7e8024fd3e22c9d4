/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_identify_csv.c: libFuzzer target for the CSV reader behind
 * `mwidth identify FILE.csv` (mw_csv_parse, identify.h) and, on what parses,
 * the identification itself (mw_sample_period, mw_identify). The input is a
 * memory buffer that is not NUL-terminated. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "mwidth.h"

#define MAX_ROWS 2048

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static double t[MAX_ROWS], f[MAX_ROWS], x[MAX_ROWS];
    size_t rows = 0, bad = 0, n, i;
    mw_ident_config cfg;
    mw_ident_result res;
    double T;
    int rc;
    /* count only */
    rc = mw_csv_parse((const char *)data, size, NULL, NULL, NULL, 0, &rows, &bad);
    if (rc != MW_OK && rc != MW_ENOMEM && rc != MW_EPROTO)
        abort();
    /* parse into a buffer that may be too small */
    rc = mw_csv_parse((const char *)data, size, t, f, x, MAX_ROWS, &rows, &bad);
    if (rc != MW_OK && rc != MW_ENOMEM)
        return 0;
    n = rows < MAX_ROWS ? rows : MAX_ROWS;
    for (i = 0; i < n; i++)          /* the reader promises finite numbers */
        if (!(t[i] == t[i]) || t[i] - t[i] != 0.0 || f[i] - f[i] != 0.0 || x[i] - x[i] != 0.0)
            abort();
    if (mw_sample_period(t, n, &T) != MW_OK)
        return 0;
    mw_ident_config_default(&cfg);
    cfg.T = T;
    cfg.objective = (size & 1) ? MW_ID_L1 : MW_ID_L2;
    cfg.max_iter = 20;
    if (T >= 1e-6 && T <= 1.0 && (size & 2))
        cfg.f_smooth = 0.1 / T;
    rc = mw_identify(&cfg, f, x, n, &res, NULL);
    if (rc == MW_OK && !(res.m == res.m && res.b == res.b && res.c == res.c))
        abort();
    return 0;
}
