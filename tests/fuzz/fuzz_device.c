/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_device.c: libFuzzer target for the device and environment checks and
 * presets (eqs. 1 and 8; Tables III and IV), the error strings and
 * mw_param_error_format. Every check must agree with the ranges of device.h
 * (m in [1e-4, 1e4] kg, b in [0, 1e5] N*s/m, c in [0, 1e4] N, delta in
 * [1e-12, 1] m; me in [0, 1e4] kg, be in [0, 1e5] N*s/m, ke in [0, 1e9] N/m)
 * and name a field that is out of range; a preset is found exactly when its name is one of the
 * listed ones, and then passes the check; the formatter never writes past the
 * buffer it is given and always NUL-terminates.
 *
 * Input (fuzz.h decoding), log ranges that straddle the valid ones: m =
 * fz_double(1e-6, 1e6), b = fz_double(1e-3, 1e7), c = fz_double(1e-3, 1e6),
 * delta = fz_double(1e-14, 10), me = fz_double(1e-3, 1e6), be =
 * fz_double(1e-3, 1e7), ke = fz_double(1e-2, 1e11) (fz_double's special values
 * add 0, -0, negatives, NaN and infinities); a preset index (int8) and a name
 * (length byte, then that many bytes); an error code (int8); a buffer length
 * (byte). */
#include "mwidth.h"
#include "fuzz.h"

static int one_of(const char *f, const char *const *names, int count)
{
    int i;
    for (i = 0; f != NULL && i < count; i++)
        if (strcmp(f, names[i]) == 0)
            return 1;
    return 0;
}

static void check_format(const mw_param_error *e, size_t len)
{
    char big[512], *buf = malloc(len ? len : 1);
    int full = mw_param_error_format(e, big, sizeof big), got;
    FZ_REQUIRE(full > 0 && (size_t)full < sizeof big && strlen(big) == (size_t)full, "full length %d", full);
    got = mw_param_error_format(e, buf, len);      /* ASan: nothing past buf[len-1] */
    FZ_REQUIRE(got == full, "length %d with a %zu-byte buffer, %d with a large one", got, len, full);
    if (len > 0) {
        size_t want = (size_t)full < len ? (size_t)full : len - 1;
        FZ_REQUIRE(strlen(buf) == want && memcmp(buf, big, want) == 0, "truncated to %zu", strlen(buf));
    }
    free(buf);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const dev_fields[] = { "m", "b", "c", "delta" };
    static const char *const env_fields[] = { "me", "be", "ke" };
    fz in = { data, size };
    mw_device d, p;
    mw_env v, q;
    mw_param_error e;
    int rc, valid, idx, i, code, ndev = 0, nenv = 0, found_dev = 0, found_env = 0;
    size_t name_len, buf_len;
    char *name;

    d.m = fz_double(&in, 1e-6, 1e6, 1);
    d.b = fz_double(&in, 1e-3, 1e7, 1);
    d.c = fz_double(&in, 1e-3, 1e6, 1);
    d.delta = fz_double(&in, 1e-14, 10.0, 1);
    v.me = fz_double(&in, 1e-3, 1e6, 1);
    v.be = fz_double(&in, 1e-3, 1e7, 1);
    v.ke = fz_double(&in, 1e-2, 1e11, 1);
    idx = (int)(int8_t)fz_u8(&in);
    name_len = fz_u8(&in) % 24;
    name = malloc(name_len + 1);
    for (i = 0; i < (int)name_len; i++)
        name[i] = (char)fz_u8(&in);
    name[name_len] = '\0';
    code = (int)(int8_t)fz_u8(&in);
    buf_len = fz_u8(&in);

    memset(&e, 0, sizeof e);
    rc = mw_device_check(&d, &e);
    valid = d.m >= 1e-4 && d.m <= 1e4 && d.b >= 0.0 && d.b <= 1e5 && d.c >= 0.0 && d.c <= 1e4
            && d.delta >= 1e-12 && d.delta <= 1.0;
    FZ_REQUIRE(rc == (valid ? MW_OK : MW_EINVAL), "mw_device_check(m=%g b=%g c=%g delta=%g) = %d",
               d.m, d.b, d.c, d.delta, rc);
    if (rc != MW_OK) {
        double got = strcmp(e.field, "m") == 0 ? d.m : strcmp(e.field, "b") == 0 ? d.b
                   : strcmp(e.field, "c") == 0 ? d.c : d.delta;
        FZ_REQUIRE(one_of(e.field, dev_fields, 4), "field %s", e.field ? e.field : "(null)");
        FZ_REQUIRE(memcmp(&got, &e.got, sizeof got) == 0, "reported value %g, field holds %g", e.got, got);
        check_format(&e, buf_len);
    }

    memset(&e, 0, sizeof e);
    rc = mw_env_check(&v, &e);
    valid = v.me >= 0.0 && v.me <= 1e4 && v.be >= 0.0 && v.be <= 1e5 && v.ke >= 0.0 && v.ke <= 1e9;
    FZ_REQUIRE(rc == (valid ? MW_OK : MW_EINVAL), "mw_env_check(me=%g be=%g ke=%g) = %d", v.me, v.be, v.ke, rc);
    if (rc != MW_OK) {
        FZ_REQUIRE(one_of(e.field, env_fields, 3), "field %s", e.field ? e.field : "(null)");
        check_format(&e, buf_len);
    }

    /* presets: the listed names, a random index, a random name */
    while (ndev < 64 && mw_device_preset_name(ndev) != NULL) {
        FZ_REQUIRE(mw_device_preset(mw_device_preset_name(ndev), &p) == MW_OK
                   && mw_device_check(&p, NULL) == MW_OK, "device preset %d", ndev);
        found_dev |= strcmp(mw_device_preset_name(ndev), name) == 0;
        ndev++;
    }
    while (nenv < 64 && mw_env_preset_name(nenv) != NULL) {
        FZ_REQUIRE(mw_env_preset(mw_env_preset_name(nenv), &q) == MW_OK
                   && mw_env_check(&q, NULL) == MW_OK, "env preset %d", nenv);
        found_env |= strcmp(mw_env_preset_name(nenv), name) == 0;
        nenv++;
    }
    FZ_REQUIRE(ndev > 0 && ndev < 64 && nenv > 0 && nenv < 64, "%d device, %d env presets", ndev, nenv);
    FZ_REQUIRE((mw_device_preset_name(idx) != NULL) == (idx >= 0 && idx < ndev), "device name %d", idx);
    FZ_REQUIRE((mw_env_preset_name(idx) != NULL) == (idx >= 0 && idx < nenv), "env name %d", idx);
    FZ_REQUIRE(mw_device_preset(name, &p) == (found_dev ? MW_OK : MW_EINVAL), "device preset '%s'", name);
    FZ_REQUIRE(mw_env_preset(name, &q) == (found_env ? MW_OK : MW_EINVAL), "env preset '%s'", name);
    FZ_REQUIRE(mw_device_preset(NULL, &p) == MW_EINVAL && mw_env_preset(NULL, &q) == MW_EINVAL, "NULL name");
    free(name);

    /* error strings: never NULL; "unknown" exactly outside 0 .. -(MW_ERROR_COUNT-1) */
    {
        int known = code <= 0 && code > -MW_ERROR_COUNT;
        const char *m = mw_strerror(code), *nm = mw_error_name(code);
        FZ_REQUIRE(m != NULL && nm != NULL, "NULL string for %d", code);
        FZ_REQUIRE((strcmp(m, "unknown error") != 0) == known && (strcmp(nm, "MW_UNKNOWN") != 0) == known,
                   "code %d: '%s' '%s'", code, m, nm);
    }

    /* the formatter on a hand-made error with random numbers */
    memset(&e, 0, sizeof e);
    e.field = "f0";
    e.unit = (buf_len & 1) ? "Hz" : "";
    e.lo = d.m; e.hi = d.b; e.got = d.c;
    e.lo_open = (int)(buf_len >> 1 & 1); e.hi_open = (int)(buf_len >> 2 & 1);
    e.why = (buf_len & 8) ? "give the cut-off as f0 or as w0, not both" : NULL;
    check_format(&e, buf_len);
    check_format(NULL, buf_len);
    return 0;
}
