/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_filter.c: libFuzzer target for the filter constructors (filter.h):
 * a random design (kind, order, T, cut-off) or a random set of user sections
 * must give MW_EINVAL naming a field, or a filter that passes its own check,
 * is stable, has unit DC gain and whose step, run, impulse and reset agree.
 *
 * Input (fuzz.h decoding): one byte m.
 *   m % 2 == 0, a design: kind = next byte (b < 200: b % 5, 4 being no kind;
 *     else the byte as int8); order from one byte o (o < 128: o % 10, else
 *     the next byte as int8); T = fz_double(1e-7, 2, log) [s]; a cut-off byte
 *     s: s % 3 == 0 f0 = fz_double(1e-7, 1.2, log)/(2T) [Hz], 1: w0 =
 *     fz_double(1e-7, 1.2, log) pi/T [rad/s], 2: f0 then w0 as
 *     fz_double(-1e4, 1e4) each.
 *   m % 2 == 1, user sections: n_sections = byte % 6; T as above; one byte
 *     g (g % 2: scale row 0's numerator to unit DC gain, as a careful user
 *     would); then 6 coefficients per row, fz_double(-3, 3) each.
 * Then samples u = fz_double(-1, 1) until the input ends (at most 256).
 * Checked: the design's validity against the ranges of filter.h written out
 * here; the error names a field of the constructor; a valid filter passes
 * mw_filter_check, has 0 <= radius <= MW_FILTER_RADIUS_MAX (and its rows'
 * roots by the quadratic formula inside it), |H(1) - 1| <= 1e-6, order = the
 * polynomials' degree with den[0] = 1; run is the step loop bit for bit,
 * impulse the step on (1, 0, ...) and finite (no overflow inside the filter);
 * a designed filter reset at u0 stays at u0. */
#include <complex.h>
#include "mwidth.h"
#include "fuzz.h"

#define PI 3.14159265358979323846
#define MAX_U 256

static int field_in(const mw_param_error *e, const char *const *names)
{
    for (; *names; names++)
        if (e->field && strcmp(e->field, *names) == 0)
            return 1;
    return 0;
}

static int design_valid(int kind, int order, double f0, double w0, double T)
{
    double w;
    if (kind < 0 || kind > 2)
        return 0;
    if (order < (kind == MW_FILTER_CASCADE ? 0 : 1) || order > 8)
        return 0;
    if (!(isfinite(T) && T >= 1e-6 && T <= 1.0))
        return 0;
    if (f0 != 0.0 && w0 != 0.0)
        return 0;
    if (w0 != 0.0)
        return isfinite(w0) && w0 >= 1e-4 / T && w0 < PI / T;
    w = 2.0 * PI * f0;
    return isfinite(f0) && f0 >= 1e-4 / (2.0 * PI * T) && f0 < 0.5 / T && w > 0.0;
}

static void check_message(const mw_param_error *e)
{
    char big[256];
    int full = mw_param_error_format(e, big, sizeof big);
    FZ_REQUIRE(full > 0 && (size_t)full < sizeof big && strlen(big) == (size_t)full, "len %d", full);
}

static void check_filter(const mw_filter *f, int designed, fz *in)
{
    mw_filter_state s1, s2;
    mw_param_error e;
    double num[MW_FILTER_MAX_ORDER + 1], den[MW_FILTER_MAX_ORDER + 1], w = 0.0, re, im;
    double u[MAX_U], y[MAX_U], h[32];
    size_t n = 0, k;
    int i, deg;
    memset(&e, 0, sizeof e);
    FZ_REQUIRE(mw_filter_check(f, &e) == MW_OK, "own check refuses: %s", e.field ? e.field : "?");
    FZ_REQUIRE(f->radius >= 0.0 && f->radius <= MW_FILTER_RADIUS_MAX, "radius %g", f->radius);
    for (i = 0; i < f->n_sections; i++) {   /* the rows' roots, independently */
        const double *c = f->sos[i];
        double complex d = csqrt(c[4] * c[4] - 4.0 * c[5] + 0.0 * I);
        double r1 = cabs(0.5 * (-c[4] + d)), r2 = cabs(0.5 * (-c[4] - d));
        FZ_REQUIRE(fmax(r1, r2) <= MW_FILTER_RADIUS_MAX + 1e-9, "row %d roots %g %g", i, r1, r2);
        FZ_REQUIRE(c[3] == 1.0, "row %d a0 = %g", i, c[3]);
    }
    FZ_REQUIRE(mw_filter_response(f, &w, &re, &im, 1, NULL) == MW_OK, "response");
    FZ_REQUIRE(fabs(re - 1.0) <= 1e-6 && fabs(im) <= 1e-6, "DC gain %g%+gj", re, im);
    deg = mw_filter_polynomials(f, num, den);
    FZ_REQUIRE(deg == f->order && den[0] == 1.0, "degree %d, order %d, den0 %g", deg, f->order, den[0]);
    for (i = 0; i <= deg; i++)
        FZ_REQUIRE(isfinite(num[i]) && isfinite(den[i]), "coefficient %d", i);

    while (in->n > 0 && n < MAX_U)
        u[n++] = fz_double(in, -1.0, 1.0, 0);
    mw_filter_reset(f, &s1, 0.0);
    mw_filter_reset(f, &s2, 0.0);
    for (k = 0; k < n; k++)
        y[k] = mw_filter_step(f, &s1, u[k]);
    mw_filter_run(f, &s2, u, u, n);        /* in place */
    FZ_REQUIRE(memcmp(u, y, n * sizeof y[0]) == 0, "run differs from the step loop");
    FZ_REQUIRE(memcmp(&s1, &s2, sizeof s1) == 0, "run leaves another state");

    mw_filter_impulse(f, h, 32);
    mw_filter_reset(f, &s1, 0.0);
    for (k = 0; k < 32; k++) {
        double v = mw_filter_step(f, &s1, k == 0 ? 1.0 : 0.0);
        FZ_REQUIRE(memcmp(&h[k], &v, sizeof v) == 0, "impulse[%zu] = %g, step %g", k, h[k], v);
        FZ_REQUIRE(isfinite(h[k]), "impulse[%zu] = %g: overflow inside the filter", k, h[k]);
    }

    if (designed) {
        double u0 = 0.37, v = 0.0;
        mw_filter_reset(f, &s1, u0);
        for (k = 0; k < 8; k++)
            v = mw_filter_step(f, &s1, u0);
        FZ_REQUIRE(fabs(v - u0) <= 1e-6 * u0, "primed at %g, steps to %g", u0, v);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const design_fields[] = { "kind", "order", "T", "f0", "w0", NULL };
    static const char *const sos_fields[] = { "n_sections", "T", "order", "sos", "sos[0]", "sos[1]",
                                              "sos[2]", "sos[3]", NULL };
    fz in = { data, size };
    mw_filter f;
    mw_param_error e;
    uint8_t m = fz_u8(&in);
    memset(&e, 0, sizeof e);
    if (m % 2 == 0) {
        uint8_t b = fz_u8(&in), o, s;
        int kind = b < 200 ? b % 5 : (int)(int8_t)b, order, rc, want;
        double T, f0 = 0.0, w0 = 0.0;
        o = fz_u8(&in);
        order = o < 128 ? o % 10 : (int)(int8_t)fz_u8(&in);
        T = fz_double(&in, 1e-7, 2.0, 1);
        s = fz_u8(&in);
        if (s % 3 == 0)
            f0 = fz_double(&in, 1e-7, 1.2, 1) * 0.5 / T;
        else if (s % 3 == 1)
            w0 = fz_double(&in, 1e-7, 1.2, 1) * PI / T;
        else {
            f0 = fz_double(&in, -1e4, 1e4, 0);
            w0 = fz_double(&in, -1e4, 1e4, 0);
        }
        rc = mw_filter_init(&f, (mw_filter_kind)kind, order, f0, w0, T, &e);
        want = design_valid(kind, order, f0, w0, T);
        /* a cut-off within 1e-5 of Nyquist (w0 T) may put a designed pole
         * past MW_FILTER_RADIUS_MAX: refused, naming the cut-off */
        if (want && rc == MW_EINVAL && e.field && (!strcmp(e.field, "f0") || !strcmp(e.field, "w0"))
            && (w0 != 0.0 ? w0 : 2.0 * PI * f0) * T > PI - 1e-5)
            want = 0;
        FZ_REQUIRE(rc == (want ? MW_OK : MW_EINVAL), "rc %d for kind %d order %d T %g f0 %g w0 %g",
                   rc, kind, order, T, f0, w0);
        if (rc != MW_OK) {
            FZ_REQUIRE(field_in(&e, design_fields), "field %s", e.field ? e.field : "(null)");
            check_message(&e);
            return 0;
        }
        FZ_REQUIRE(f.order == order && (int)f.kind == kind, "order %d kind %d", f.order, (int)f.kind);
        check_filter(&f, 1, &in);
    } else {
        double sos[6 * 5];
        int ns = fz_u8(&in) % 6, i, j, rc;
        double T = fz_double(&in, 1e-7, 2.0, 1);
        int unit = fz_u8(&in) % 2;
        for (i = 0; i < ns; i++)
            for (j = 0; j < 6; j++)
                sos[6 * i + j] = fz_double(&in, -3.0, 3.0, 0);
        if (unit && ns > 0) {          /* row 0's numerator scaled to unit DC gain */
            double g = 1.0;
            for (i = 0; i < ns; i++) {
                const double *r = sos + 6 * i;
                g *= (r[0] + r[1] + r[2]) / (r[3] + r[4] + r[5]);
            }
            if (isfinite(g) && g != 0.0)
                for (j = 0; j < 3; j++)
                    sos[j] /= g;
        }
        rc = mw_filter_init_sos(&f, sos, ns, T, &e);
        FZ_REQUIRE(rc == MW_OK || rc == MW_EINVAL, "rc %d", rc);
        if (rc != MW_OK) {
            FZ_REQUIRE(field_in(&e, sos_fields), "field %s", e.field ? e.field : "(null)");
            check_message(&e);
            return 0;
        }
        FZ_REQUIRE(ns >= 1 && ns <= 4 && T >= 1e-6 && T <= 1.0, "accepted ns %d T %g", ns, T);
        check_filter(&f, 0, &in);
    }
    return 0;
}
