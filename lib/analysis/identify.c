/* SPDX-License-Identifier: BSD-3-Clause */
/* identify.c: time-domain identification f = m x'' + b x' + c sgn(x'), Sec.
 * VII-C, eqs. (41)-(43) of the M-Width paper: l2 by LAPACKE dgels (QR), l1 by
 * iteratively reweighted least squares; and the CSV reader for it.
 * f [N], x [m], T [s], m [kg], b [N*s/m], c [N]. */
#include <stdlib.h>
#include <string.h>
#include <lapacke.h>
#include "mwidth/identify.h"
#include "internal.h"
#include "mwidth/filter.h"

MW_API void mw_ident_config_default(mw_ident_config *cfg)
{
    cfg->T = 1e-3;
    cfg->objective = MW_ID_L2;
    cfg->friction = 1;
    cfg->f_smooth = 0.0;
    cfg->v_min = 0.0;
    cfg->max_iter = 200;
    cfg->tol = 1e-10;
    cfg->c_known = 0.0;
    cfg->force_sampling = MW_ID_FORCE_ZOH;
}

MW_API int mw_ident_config_check(const mw_ident_config *cfg, mw_param_error *err)
{
    int rc = mw__check_range(err, "T", "s", cfg->T, MW_T_MIN, MW_T_MAX, 0, 0);
    if (rc == MW_OK && cfg->objective != MW_ID_L2 && cfg->objective != MW_ID_L1)
        rc = mw__param_fail(err, "objective", "must be l2 (2) or l1 (1)", (double)cfg->objective);
    if (rc == MW_OK && cfg->friction != 0 && cfg->friction != 1)
        rc = mw__param_fail(err, "friction", "must be 0 or 1", (double)cfg->friction);
    if (rc == MW_OK && cfg->f_smooth != 0.0) {
        mw_filter g;      /* the range of a filter cut-off (mw_cutoff_w0), named f_smooth */
        rc = mw__check_range(err, "f_smooth", "Hz", cfg->f_smooth, MW_W0T_MIN / (2.0 * MW_PI * cfg->T),
                             0.5 / cfg->T, 0, 1);
        if (rc == MW_OK)
            rc = mw_filter_init(&g, MW_FILTER_BUTTER, 2, cfg->f_smooth, 0.0, cfg->T, err);
    }
    if (rc == MW_OK)
        rc = mw__check_range(err, "v_min", "m/s", cfg->v_min, 0.0, HUGE_VAL, 0, 1);
    if (rc == MW_OK)
        rc = mw__check_range(err, "max_iter", "", (double)cfg->max_iter, 1.0, 10000.0, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "tol", "", cfg->tol, 0.0, 1.0, 1, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "c_known", "N", cfg->c_known, 0.0, HUGE_VAL, 0, 1);
    if (rc == MW_OK && cfg->force_sampling != MW_ID_FORCE_ZOH && cfg->force_sampling != MW_ID_FORCE_INSTANT)
        rc = mw__param_fail(err, "force_sampling", "must be zoh (0) or instant (1)", (double)cfg->force_sampling);
    return rc;
}

/* The library's 2nd-order Butterworth (filter.h) run forward then backward
 * (zero phase), each pass started at the steady state of its first input so
 * a constant passes unchanged. */
static void filtfilt(double *y, size_t n, const mw_filter *f)
{
    int pass;
    for (pass = 0; pass < 2; pass++) {
        mw_filter_state s;
        size_t i;
        mw_filter_reset(f, &s, pass == 0 ? y[0] : y[n - 1]);
        for (i = 0; i < n; i++) {
            size_t j = pass == 0 ? i : n - 1 - i;
            y[j] = mw_filter_step(f, &s, y[j]);
        }
    }
}

/* Weighted least squares min sum w_i (rhs_i - A_i p)^2 via dgels on
 * column-scaled copies; A row-major rows x nc. MW_OK or MW_ERANGE. */
static int wls(const double *A, const double *rhs, const double *w, size_t rows, int nc,
               double *Aw, double *bw, double *p)
{
    double scale[3];
    size_t i;
    int j;
    lapack_int info;
    for (j = 0; j < nc; j++) {
        double s = 0.0;
        for (i = 0; i < rows; i++)
            s += A[i * nc + j] * A[i * nc + j];
        scale[j] = s > 0.0 ? 1.0 / sqrt(s / (double)rows) : 1.0;
    }
    for (i = 0; i < rows; i++) {
        double sw = w ? sqrt(w[i]) : 1.0;
        for (j = 0; j < nc; j++)
            Aw[i * nc + j] = A[i * nc + j] * scale[j] * sw;
        bw[i] = rhs[i] * sw;
    }
    info = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)rows, nc, 1, Aw, nc, bw, 1);
    if (info != 0)
        return MW_ERANGE;
    for (j = 0; j < nc; j++) {
        p[j] = bw[j] * scale[j];
        if (!MW_FINITE(p[j]))
            return MW_ERANGE;
    }
    return MW_OK;
}

MW_API int mw_identify(const mw_ident_config *cfg, const double *f, const double *x, size_t n,
                       mw_ident_result *res, mw_param_error *err)
{
    double *xs, *fs, *sg, *v, *acc, *A, *rhs, *Aw, *bw, *w, p[3] = { 0, 0, 0 }, T;
    size_t i, e = 0, rows = 0, moving = 0, lo, hi;
    int nc, rc, it = 1;
    mw_filter smooth;
    rc = mw_ident_config_check(cfg, err);
    if (rc == MW_OK && cfg->f_smooth > 0.0)
        rc = mw_filter_init(&smooth, MW_FILTER_BUTTER, 2, cfg->f_smooth, 0.0, cfg->T, err);
    if (rc != MW_OK)
        return rc;
    for (i = 0; i < n; i++)
        if (!MW_FINITE(f[i]) || !MW_FINITE(x[i]))
            return mw__param_fail(err, MW_FINITE(x[i]) ? "f" : "x", "every sample must be finite", (double)i);
    T = cfg->T;
    nc = cfg->friction ? 3 : 2;
    if (cfg->f_smooth > 0.0)
        e = (size_t)ceil(1.5 / (cfg->f_smooth * T));
    if (n < 2 * e + 3 + 3 * (size_t)nc)
        return mw__param_fail(err, "x", "too few samples for the smoothing edges and the unknowns", (double)n);
    xs = malloc(sizeof(double) * n * (size_t)(5 + 2 * nc + 2 + 1));
    if (xs == NULL)
        return MW_ENOMEM;
    fs = xs + n; sg = fs + n; v = sg + n; acc = v + n;
    A = acc + n; Aw = A + n * (size_t)nc; rhs = Aw + n * (size_t)nc; bw = rhs + n; w = bw + n;
    memcpy(xs, x, sizeof(double) * n);
    fs[0] = f[0];
    for (i = 1; i < n; i++)                 /* ZOH force aligned with central differences */
        fs[i] = cfg->force_sampling == MW_ID_FORCE_ZOH ? 0.5 * (f[i - 1] + f[i]) : f[i];
    if (cfg->f_smooth > 0.0) {
        filtfilt(xs, n, &smooth);
        filtfilt(fs, n, &smooth);
    }
    v[0] = acc[0] = sg[0] = 0.0;
    v[n - 1] = acc[n - 1] = sg[n - 1] = 0.0;
    for (i = 1; i + 1 < n; i++) {
        v[i] = (xs[i + 1] - xs[i - 1]) / (2.0 * T);
        acc[i] = ((xs[i + 1] - xs[i]) - (xs[i] - xs[i - 1])) / (T * T);
        sg[i] = v[i] > 0.0 ? 1.0 : (v[i] < 0.0 ? -1.0 : 0.0);
    }
    if (cfg->f_smooth > 0.0 && (cfg->friction || cfg->c_known > 0.0))
        filtfilt(sg + 1, n - 2, &smooth);
    lo = 1 + e;
    hi = n - 1 - e;
    for (i = lo; i < hi; i++) {
        if (fabs(v[i]) < cfg->v_min)
            continue;
        moving += v[i] != 0.0;
        A[rows * nc + 0] = acc[i];
        A[rows * nc + 1] = v[i];
        if (nc == 3)
            A[rows * nc + 2] = sg[i];
        rhs[rows] = fs[i] - (cfg->friction ? 0.0 : cfg->c_known * sg[i]);
        rows++;
    }
    /* a record that never moves (a chirp below the friction) has no m or b in it:
     * its rows are all zero, and least squares would answer 0, 0, 0 */
    if (rows < 3 * (size_t)nc || moving < 3 * (size_t)nc) {
        free(xs);
        return mw__param_fail(err, "x", "too few moving samples (|v| >= v_min, v != 0) to identify",
                              (double)moving);
    }
    rc = wls(A, rhs, NULL, rows, nc, Aw, bw, p);
    if (rc == MW_OK && cfg->objective == MW_ID_L1) {
        double fr = 0.0, eps;
        for (i = 0; i < rows; i++)
            fr += rhs[i] * rhs[i];
        eps = 1e-9 * sqrt(fr / (double)rows) + 1e-300;
        rc = MW_ENOCONV;
        for (it = 1; it <= cfg->max_iter; it++) {
            double q[3], dmax = 0.0, pmax = 0.0;
            int j, r2;
            for (i = 0; i < rows; i++) {
                double r = rhs[i];
                for (j = 0; j < nc; j++)
                    r -= A[i * nc + j] * p[j];
                r = fabs(r);
                w[i] = 1.0 / (r > eps ? r : eps);
            }
            r2 = wls(A, rhs, w, rows, nc, Aw, bw, q);
            if (r2 != MW_OK) {
                rc = r2;
                break;
            }
            for (j = 0; j < nc; j++) {
                dmax = fabs(q[j] - p[j]) > dmax ? fabs(q[j] - p[j]) : dmax;
                pmax = fabs(q[j]) > pmax ? fabs(q[j]) : pmax;
                p[j] = q[j];
            }
            if (dmax <= cfg->tol * pmax) {
                rc = MW_OK;
                break;
            }
        }
        if (it > cfg->max_iter)
            it = cfg->max_iter;
    }
    if (rc == MW_OK || rc == MW_ENOCONV) {
        double ss = 0.0;
        int j;
        for (i = 0; i < rows; i++) {
            double r = rhs[i];
            for (j = 0; j < nc; j++)
                r -= A[i * nc + j] * p[j];
            ss += r * r;
        }
        res->m = p[0];
        res->b = p[1];
        res->c = nc == 3 ? p[2] : 0.0;
        res->residual_rms = sqrt(ss / (double)rows);
        res->rows = rows;
        res->iterations = it;
    }
    free(xs);
    return rc;
}

MW_API int mw_sample_period(const double *t, size_t n, double *T_s)
{
    double T;
    size_t i;
    if (n < 2 || !MW_FINITE(t[0]) || !MW_FINITE(t[n - 1]))
        return MW_EINVAL;
    T = (t[n - 1] - t[0]) / (double)(n - 1);
    if (!(T > 0.0) || !MW_FINITE(T))
        return MW_EINVAL;
    for (i = 0; i < n; i++)
        if (!(fabs(t[i] - t[0] - (double)i * T) <= 1e-6 * T + 1e-9))
            return MW_EINVAL;
    *T_s = T;
    return MW_OK;
}

/* ---- CSV ---- */

#define CSV_MAX_COLS  64
#define CSV_MAX_FIELD 63

static int is_space(char ch)
{
    return ch == ' ' || ch == '\t';
}

/* [*b, *e) trimmed */
static void trim(const char **b, const char **e)
{
    while (*b < *e && is_space(**b))
        (*b)++;
    while (*e > *b && is_space((*e)[-1]))
        (*e)--;
}

/* parses [b, e) as one finite number; 0 on success */
static int parse_num(const char *b, const char *e, double *out)
{
    char tmp[CSV_MAX_FIELD + 1];
    char *end;
    size_t len;
    trim(&b, &e);
    len = (size_t)(e - b);
    if (len == 0 || len > CSV_MAX_FIELD)
        return -1;
    memcpy(tmp, b, len);
    tmp[len] = '\0';
    *out = strtod(tmp, &end);
    if (end != tmp + len || !MW_FINITE(*out))
        return -1;
    return 0;
}

static int name_is(const char *b, const char *e, const char *name)
{
    size_t len;
    trim(&b, &e);
    if (e - b >= 2 && *b == '"' && e[-1] == '"') {
        b++;
        e--;
    }
    len = strlen(name);
    return (size_t)(e - b) == len && memcmp(b, name, len) == 0;
}

MW_API int mw_csv_parse(const char *buf, size_t len, double *t, double *f, double *x,
                        size_t cap, size_t *rows, size_t *bad_line)
{
    size_t pos = 0, line = 0, nrows = 0;
    int col_t = 0, col_f = 1, col_x = 2, need, seen_data = 0, overflow = 0;
    if (rows)
        *rows = 0;
    if (bad_line)
        *bad_line = 0;
    if (buf == NULL && len > 0)
        return MW_EINVAL;
    while (pos < len) {
        const char *ls = buf + pos, *le;
        const char *fb[CSV_MAX_COLS + 1], *fe[CSV_MAX_COLS + 1];
        const char *p, *q;
        int nf = 0, is_header = 0, k;
        size_t eol = pos;
        while (eol < len && buf[eol] != '\n')
            eol++;
        le = buf + eol;
        pos = eol < len ? eol + 1 : len;
        line++;
        if (le > ls && le[-1] == '\r')
            le--;
        p = ls;
        q = le;
        trim(&p, &q);
        if (p == q || *p == '#')
            continue;
        /* split into at most CSV_MAX_COLS + 1 fields (the last takes the rest) */
        fb[0] = ls;
        for (p = ls; p < le && nf < CSV_MAX_COLS; p++)
            if (*p == ',') {
                fe[nf] = p;
                nf++;
                fb[nf] = p + 1;
            }
        fe[nf] = le;
        nf++;
        if (!seen_data) {
            double dummy;
            for (k = 0; k < nf && k < 3; k++)
                if (parse_num(fb[k], fe[k], &dummy) != 0)
                    is_header = 1;
            if (nf < 3)
                is_header = 1;
        }
        seen_data = 1;
        if (is_header) {
            col_t = col_f = col_x = -1;
            for (k = 0; k < nf; k++) {
                if (col_t < 0 && name_is(fb[k], fe[k], "t"))
                    col_t = k;
                else if (col_x < 0 && name_is(fb[k], fe[k], "x"))
                    col_x = k;
                else if (col_f < 0 && (name_is(fb[k], fe[k], "F_e") || name_is(fb[k], fe[k], "f")
                                       || name_is(fb[k], fe[k], "F") || name_is(fb[k], fe[k], "F_ext")))
                    col_f = k;
            }
            if (col_t < 0 || col_f < 0 || col_x < 0 || nrows > 0) {
                if (bad_line)
                    *bad_line = line;
                return MW_EPROTO;
            }
            continue;
        }
        need = col_t > col_f ? col_t : col_f;
        need = col_x > need ? col_x : need;
        {
            double vt, vf, vx;
            if (need >= nf
                || parse_num(fb[col_t], fe[col_t], &vt) != 0
                || parse_num(fb[col_f], fe[col_f], &vf) != 0
                || parse_num(fb[col_x], fe[col_x], &vx) != 0) {
                if (bad_line)
                    *bad_line = line;
                if (rows)
                    *rows = nrows;
                return MW_EPROTO;
            }
            if (nrows < cap) {
                t[nrows] = vt;
                f[nrows] = vf;
                x[nrows] = vx;
            } else {
                overflow = 1;
            }
            nrows++;
        }
    }
    if (rows)
        *rows = nrows;
    return overflow ? MW_ENOMEM : MW_OK;
}
