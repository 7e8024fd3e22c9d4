/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_law.c: libFuzzer target for the force-law configuration check and the
 * per-sample law F = M H(z)^n D(z) x_q (eq. 4): a random mw_law_config must
 * give MW_EINVAL naming a field, or a law whose every output, for any input
 * sequence, is finite and bounded by F_max [N].
 *
 * Input (fuzz.h decoding): M = fz_double(-1200, 1200) [kg]; n from one byte b
 * (b < 128: b % 10, else the next byte as a signed int8); T = fz_double(1e-7, 2,
 * log) [s]; a cut-off byte s: s % 3 == 0 f0 = fz_double(1e-7, 1.2, log)/(2T) [Hz],
 * 1: w0 = fz_double(1e-7, 1.2, log) pi/T [rad/s], 2: f0 then w0 as
 * fz_double(-1e4, 1e4) each; F_max = fz_double(1e-6, 1e6, log) [N]; one byte
 * r: r % 96 the length of the buffer mw_param_error_format writes into, r / 96
 * the renderer (law.h): 0 the mass law alone, 1 a wall K, B =
 * fz_double(-2e9, 2e9) each [N/m, N*s/m], 2 the indirect renderer (or, if the
 * next byte is odd, the invalid kind 2) with Mp = fz_double(-1, 1200) [kg],
 * Kc, Bc = fz_double(-1, 2e9) each [N/m, N*s/m]. A cut-off byte
 * s >= 240 configures a filter instead (filter.h), read after F_max: a kind
 * byte k (k % 4: 0 cascade, 1 butter, 2 bessel by mw_filter_init at order byte
 * % 10, w0 = fz_double(1e-5, 3.5, log)/T; 3 the same Butterworth with one field
 * overwritten: byte % 30 picks sos[i][j], a, b, radius, w0, T, order,
 * n_sections or kind, then fz_double(-4, 4) or a byte for an int), and a
 * flags byte (bit 0: n = 1, bit 1: f0 = 10 Hz, bit 2: filter.T = 2T, each
 * to be refused); an input whose design fails ends there. Then operations
 * until the input ends, one byte o each:
 *   o % 8 in 0..2  step x_q = fz_double(-1, 1) [m]
 *   o % 8 in 3..4  step x_q = int16 counts * 1e-5 m (a plausible encoder)
 *   o % 8 == 5     reset(x0 = fz_double(-1, 1)); then step x0 must give 0 N
 *   o % 8 == 6     set_M(fz_double(-1200, 1200))
 *   o % 8 == 7     step the previous x_q again
 * Checked: config_check agrees with init and with the ranges of law.h (a
 * filter: valid iff the flags are clear and, edited, mw_filter_validate passes;
 * errors name n, f0, w0, filter.T or a field of the filter);
 * |F| <= F_max and finite; the status bits and saturation count; a primed law
 * at rest gives exactly 0 N; a non-finite input latches a fault (0 N until
 * reset); mw_law_run on the same samples is bit-identical to the step loop.
 *
 * Test-only: -DMW_TEST_INJECT_BOUND checks |F| <= F_max/2 instead, as if the
 * law clipped at twice its limit; any saturating input must then crash. */
#include "mwidth.h"
#include "fuzz.h"

#define MAX_BATCH 512

#ifdef MW_TEST_INJECT_BOUND
#define BOUND(F_max) (0.5 * (F_max))
#else
#define BOUND(F_max) (F_max)
#endif

typedef struct twin {
    mw_law law;          /* driven by mw_law_run on the batched samples */
    double x[MAX_BATCH], F[MAX_BATCH];
    size_t len;
} twin;

static void twin_flush(twin *t)
{
    double out[MAX_BATCH];
    int rc;
    if (t->len == 0)
        return;
    rc = mw_law_run(&t->law, t->x, out, t->len);
    FZ_REQUIRE(memcmp(out, t->F, t->len * sizeof out[0]) == 0,
               "mw_law_run differs from the step loop over %zu samples", t->len);
    FZ_REQUIRE(rc == ((mw_law_status(&t->law) & MW_LAW_FAULT) ? MW_EFAULT : MW_OK), "rc %d", rc);
    t->len = 0;
}

static int field_is(const mw_param_error *e, const char *a, const char *b)
{
    return e->field != NULL && (strcmp(e->field, a) == 0 || (b && strcmp(e->field, b) == 0));
}

/* The ranges of law.h, written out again: is cfg valid? */
static int expect_valid(const mw_law_config *c)
{
    double w0;
    if (!(isfinite(c->M) && fabs(c->M) <= 1000.0))
        return 0;
    if (c->n < 0 || c->n > 8)
        return 0;
    if (!(isfinite(c->T) && c->T >= 1e-6 && c->T <= 1.0))
        return 0;
    if (c->f0 != 0.0 && c->w0 != 0.0)
        return 0;
    w0 = (c->w0 != 0.0) ? c->w0 : 2.0 * 3.14159265358979323846 * c->f0;
    /* the cut-off floor w0 T >= 1e-4 of lowpass.h */
    if (c->w0 != 0.0 && !(c->w0 >= 1e-4 / c->T && c->w0 < 3.14159265358979323846 / c->T))
        return 0;
    if (c->w0 == 0.0 && !(c->f0 >= 1e-4 / (2.0 * 3.14159265358979323846 * c->T) && c->f0 < 0.5 / c->T))
        return 0;
    if (!(w0 > 0.0))
        return 0;
    return isfinite(c->F_max) && c->F_max > 0.0;
}

/* the renderer's ranges of law.h, written out again */
static int renderer_valid(const mw_law_config *c)
{
    if (c->renderer == MW_RENDERER_DIRECT)
        return isfinite(c->K) && fabs(c->K) <= 1e9 && isfinite(c->B) && fabs(c->B) <= 1e9;
    if (c->renderer != MW_RENDERER_INDIRECT)
        return 0;
    return c->Mp > 0.0 && c->Mp <= 1000.0 && c->Kc > 0.0 && c->Kc <= 1e9 && c->Bc >= 0.0 && c->Bc <= 1e9;
}

/* kind k % 4 of the header: fills cfg->filter (n = f0 = w0 = 0 unless
 * the flags say otherwise); returns -1 if the design refused its inputs,
 * else whether the filter is valid as configured (edited: by
 * mw_filter_validate) before the flags */
static int fuzz_filter(fz *in, mw_law_config *cfg, unsigned *flags)
{
    static const mw_filter_kind kinds[4] = { MW_FILTER_CASCADE, MW_FILTER_BUTTER,
                                             MW_FILTER_BESSEL, MW_FILTER_BUTTER };
    mw_filter *f = &cfg->filter;
    uint8_t k = fz_u8(in), order = fz_u8(in) % 10;
    double w0 = fz_double(in, 1e-5, 3.5, 1) / cfg->T;
    if (mw_filter_init(f, kinds[k % 4], order, 0.0, w0, cfg->T, NULL) != MW_OK)
        return -1;
    if (k % 4 == 3) {
        uint8_t which = fz_u8(in) % 30;
        double v = fz_double(in, -4.0, 4.0, 0);
        if (which < 24)
            f->sos[which / 6][which % 6] = v;
        else if (which == 24) f->a = v;
        else if (which == 25) f->b = v;
        else if (which == 26) f->radius = v;
        else if (which == 27) f->w0 = v / cfg->T;
        else if (which == 28) f->order = (int)(int8_t)fz_u8(in);
        else if (fz_u8(in) & 1) f->n_sections = (int)(int8_t)fz_u8(in);
        else f->kind = (mw_filter_kind)(int8_t)fz_u8(in);
    }
    *flags = fz_u8(in) & 7u;
    cfg->n = (*flags & 1u) ? 1 : 0;
    cfg->f0 = (*flags & 2u) ? 10.0 : 0.0;
    cfg->w0 = 0.0;
    if (*flags & 4u)
        f->T = 2.0 * cfg->T;
    return k % 4 == 3 ? mw_filter_validate(f, NULL) == MW_OK : 1;
}

static double one_step(mw_law *law, twin *t, double x, double F_max)
{
    unsigned before = mw_law_status(law), after;
    unsigned long long sat0 = mw_law_saturations(law);
    double F = mw_law_step(law, x);
    after = mw_law_status(law);
    FZ_REQUIRE(isfinite(F) && fabs(F) <= BOUND(F_max), "F = %g N, F_max = %g N, x = %g m", F, F_max, x);
    if (before & MW_LAW_FAULT)
        FZ_REQUIRE(F == 0.0 && (after & MW_LAW_FAULT), "latched fault let F = %g through", F);
    if (!isfinite(x))
        FZ_REQUIRE(F == 0.0 && (after & MW_LAW_FAULT), "non-finite x gave F = %g, status %#x", F, after);
    if ((before & MW_LAW_UNPRIMED) && isfinite(x))
        FZ_REQUIRE(F == 0.0, "first sample of an unprimed law gave F = %g N", F);
    FZ_REQUIRE(!(after & MW_LAW_UNPRIMED) || !isfinite(x), "still unprimed after x = %g", x);
    if (after & MW_LAW_SATURATED)
        FZ_REQUIRE(fabs(F) == F_max && mw_law_saturations(law) == sat0 + 1, "saturated, F = %g", F);
    else
        FZ_REQUIRE(mw_law_saturations(law) == sat0, "saturation count moved without saturating");
    t->x[t->len] = x;
    t->F[t->len] = F;
    if (++t->len == MAX_BATCH)
        twin_flush(t);
    return F;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz in = { data, size };
    mw_law_config cfg;
    mw_param_error e1, e2;
    mw_law law;
    static twin t;       /* large: keep it off the stack */
    char *msg;
    uint8_t b, s, r;
    int rc1, rc2, want;
    size_t msg_len;
    double x = 0.0;

    memset(&e1, 0, sizeof e1);
    memset(&e2, 0, sizeof e2);
    mw_law_config_default(&cfg);
    cfg.M = fz_double(&in, -1200.0, 1200.0, 0);
    b = fz_u8(&in);
    cfg.n = (b < 128) ? b % 10 : (int)(int8_t)fz_u8(&in);
    cfg.T = fz_double(&in, 1e-7, 2.0, 1);
    s = fz_u8(&in);
    cfg.f0 = cfg.w0 = 0.0;
    if (s % 3 == 0)
        cfg.f0 = fz_double(&in, 1e-7, 1.2, 1) * 0.5 / cfg.T;
    else if (s % 3 == 1)
        cfg.w0 = fz_double(&in, 1e-7, 1.2, 1) * 3.14159265358979323846 / cfg.T;
    else {
        cfg.f0 = fz_double(&in, -1e4, 1e4, 0);
        cfg.w0 = fz_double(&in, -1e4, 1e4, 0);
    }
    cfg.F_max = fz_double(&in, 1e-6, 1e6, 1);
    r = fz_u8(&in);
    msg_len = r % 96;
    if (r / 96 == 1) {
        cfg.K = fz_double(&in, -2e9, 2e9, 0);
        cfg.B = fz_double(&in, -2e9, 2e9, 0);
    } else if (r / 96 == 2) {
        cfg.renderer = (fz_u8(&in) & 1u) ? (mw_renderer_kind)2 : MW_RENDERER_INDIRECT;
        cfg.Mp = fz_double(&in, -1.0, 1200.0, 0);
        cfg.Kc = fz_double(&in, -1.0, 2e9, 0);
        cfg.Bc = fz_double(&in, -1.0, 2e9, 0);
    }
    if (s >= 240) {
        unsigned flags = 0;
        int ok = fuzz_filter(&in, &cfg, &flags);
        if (ok < 0)
            return 0;
        want = ok && flags == 0 && isfinite(cfg.M) && fabs(cfg.M) <= 1000.0
            && isfinite(cfg.F_max) && cfg.F_max > 0.0;
    }

    rc1 = mw_law_config_check(&cfg, &e1);
    rc2 = mw_law_init(&law, &cfg, &e2);
    if (s < 240)
        want = expect_valid(&cfg);
    want = want && renderer_valid(&cfg);
    FZ_REQUIRE(rc1 == rc2, "config_check %d but init %d", rc1, rc2);
    FZ_REQUIRE(rc1 == (want ? MW_OK : MW_EINVAL), "rc %d for M=%g n=%d T=%g f0=%g w0=%g F_max=%g",
               rc1, cfg.M, cfg.n, cfg.T, cfg.f0, cfg.w0, cfg.F_max);
    if (rc1 != MW_OK) {
        int full;
        char big[256];
        FZ_REQUIRE(field_is(&e1, "M", "n") || field_is(&e1, "T", "F_max") || field_is(&e1, "f0", "w0")
                   || field_is(&e1, "K", "B") || field_is(&e1, "Mp", "Kc") || field_is(&e1, "Bc", "renderer")
                   || (s >= 240 && (field_is(&e1, "filter.T", "kind") || field_is(&e1, "order", "n_sections")
                                    || field_is(&e1, "a", "b") || field_is(&e1, "radius", "sos")
                                    || (e1.field && strncmp(e1.field, "sos[", 4) == 0))),
                   "error names field %s", e1.field ? e1.field : "(null)");
        FZ_REQUIRE(e1.field == e2.field, "check and init name different fields");
        /* the message fits exactly the buffer given, NUL-terminated */
        msg = malloc(msg_len ? msg_len : 1);
        full = mw_param_error_format(&e1, big, sizeof big);
        FZ_REQUIRE(full > 0 && (size_t)full < sizeof big && strlen(big) == (size_t)full, "len %d", full);
        FZ_REQUIRE(mw_param_error_format(&e1, msg, msg_len) == full, "length differs");
        if (msg_len)
            FZ_REQUIRE(strlen(msg) == ((size_t)full < msg_len ? (size_t)full : msg_len - 1)
                       && strncmp(msg, big, strlen(msg)) == 0, "truncated message wrong");
        free(msg);
        return 0;
    }

    t.law = law;
    t.len = 0;
    while (in.n > 0) {
        uint8_t o = fz_u8(&in);
        switch (o % 8) {
        case 0: case 1: case 2:
            x = fz_double(&in, -1.0, 1.0, 0);
            one_step(&law, &t, x, cfg.F_max);
            break;
        case 3: case 4:
            x = (double)(int16_t)fz_u16(&in) * 1e-5;
            one_step(&law, &t, x, cfg.F_max);
            break;
        case 5: {
            double x0 = fz_double(&in, -1.0, 1.0, 0), F;
            twin_flush(&t);
            mw_law_reset(&law, x0);
            mw_law_reset(&t.law, x0);
            FZ_REQUIRE(!(mw_law_status(&law) & MW_LAW_FAULT), "reset left the fault latched");
            F = one_step(&law, &t, x0, cfg.F_max);
            FZ_REQUIRE(F == 0.0 || !isfinite(x0), "at rest at x0 = %g m after reset: F = %g N", x0, F);
            x = x0;
            break;
        }
        case 6: {
            double M = fz_double(&in, -1200.0, 1200.0, 0);
            mw_param_error e;
            int rc;
            memset(&e, 0, sizeof e);
            twin_flush(&t);
            rc = mw_law_set_M(&law, M, &e);
            FZ_REQUIRE(rc == mw_law_set_M(&t.law, M, NULL), "set_M differs");
            FZ_REQUIRE(rc == ((isfinite(M) && fabs(M) <= 1000.0) ? MW_OK : MW_EINVAL), "set_M(%g) = %d", M, rc);
            FZ_REQUIRE(rc == MW_OK || field_is(&e, "M", NULL), "set_M error field");
            break;
        }
        default:
            one_step(&law, &t, x, cfg.F_max);
            break;
        }
    }
    twin_flush(&t);
    return 0;
}
