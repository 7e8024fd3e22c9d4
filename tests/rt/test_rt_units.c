/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_units.c: the parts of mwidth-rtd that need no device: CRC-16 and
 * the frame parsers (every reject reason), the configuration (number syntax,
 * ranges against the library's own checks, cross-field checks, the libinih
 * reader, file checks, printers, the [law] filter) and the getopt_long
 * command line with its --help, the 1 us latency histogram against a
 * sorted-sample percentile, the SPSC ring (order, drops) and the safety
 * checks against limits computed here. */
#include "check.h"
#include "backend.h"
#include "cli.h"
#include "config.h"
#include "frame.h"
#include "hist.h"
#include "report.h"
#include "ring.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void test_crc_and_frames(void)
{
    const uint8_t check[] = "123456789";
    uint8_t buf[MW_FRAME_LEN + 4];
    mw_frame_in in = {0xBEEF, -123456, 0xDEADBEEFu, MW_IN_AMP_ENABLED}, got;
    mw_frame_out o = {7, -2500000, MW_OUT_AMP_ENABLE, 0xBEEF}, og;
    int why = -1;
    /* published check value of CRC-16/CCITT-FALSE */
    CHECK_EQ_INT(mw_crc16(check, 9), 0x29B1);
    mw_frame_encode_in(&in, buf);
    /* little-endian layout, computed by hand: seq 0xBEEF -> EF BE; counts -123456 = 0xFFFE1DC0 */
    CHECK_EQ_INT(buf[0], 0x4D); CHECK_EQ_INT(buf[1], 1);
    CHECK_EQ_INT(buf[2], 0xEF); CHECK_EQ_INT(buf[3], 0xBE);
    CHECK_EQ_INT(buf[4], 0xC0); CHECK_EQ_INT(buf[5], 0x1D); CHECK_EQ_INT(buf[6], 0xFE); CHECK_EQ_INT(buf[7], 0xFF);
    CHECK_EQ_INT(buf[8], 0xEF); CHECK_EQ_INT(buf[11], 0xDE);
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_OK);
    CHECK_EQ_INT(why, MW_FRAME_OK);
    CHECK_EQ_INT(got.seq, 0xBEEF); CHECK_EQ_INT(got.counts, -123456);
    CHECK(got.t_us == 0xDEADBEEFu); CHECK_EQ_INT(got.status, MW_IN_AMP_ENABLED);
    /* every reject reason */
    CHECK_EQ_INT(mw_frame_parse_in(buf, 15, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_SHORT);
    CHECK_EQ_INT(mw_frame_parse_in(NULL, 0, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_SHORT);
    CHECK_EQ_INT(mw_frame_parse_in(buf, 17, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_LONG);
    buf[5] ^= 0x01;
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_CRC);
    buf[5] ^= 0x01;
    buf[0] = 0x46;
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_MAGIC);
    buf[0] = 0x4D; buf[1] = 2;
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_VERSION_BAD);
    in.status = 0x0100;
    mw_frame_encode_in(&in, buf);
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_RESERVED);
    /* OUT round trip; force in micronewtons */
    mw_frame_encode_out(&o, buf);
    CHECK_EQ_INT(mw_frame_parse_out(buf, MW_FRAME_LEN, &og, &why), MW_OK);
    CHECK_EQ_INT(og.force_un, -2500000); CHECK_EQ_INT(og.flags, MW_OUT_AMP_ENABLE); CHECK_EQ_INT(og.echo_seq, 0xBEEF);
    CHECK_EQ_INT(mw_frame_parse_in(buf, MW_FRAME_LEN, &got, &why), MW_EPROTO); /* an OUT frame is not an IN frame */
    CHECK_EQ_INT(mw_force_to_un(1.2345675), 1234568);
    CHECK_EQ_INT(mw_force_to_un(-0.0000015), -2);
    CHECK_EQ_INT(mw_force_to_un(NAN), 0);
    CHECK_EQ_INT(mw_force_to_un(1e9), 2147483647);
}

/* one key from text: 0 or -1, the message in msg */
static int set1(mw_rt_config *c, const char *sec, const char *key, const char *v, char *msg, size_t len)
{
    msg[0] = '\0';
    return mw_rt_config_set(c, sec, key, v, msg, len);
}

static int parse_text(mw_rt_config *c, const char *text, size_t len, char *msg, size_t msglen)
{
    mw_rt_config_default(c);
    msg[0] = '\0';
    return mw_rt_config_parse(c, text, len, msg, msglen);
}

#define CHECK_MSG(msg, want) do { \
    if (strcmp((msg), (want)) != 0) fprintf(stderr, "  got:  %s\n  want: %s\n", (msg), (want)); \
    CHECK(strcmp((msg), (want)) == 0); } while (0)

/* numbers are decimal, hex only where declared; the message names the key */
static void test_config_numbers(void)
{
    mw_rt_config c;
    char msg[400];
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "01000", msg, sizeof msg), -1);
    CHECK_MSG(msg, "daemon.period_us must be a decimal integer in [50, 100000] us without leading zeros "
                   "(numbers are not octal), got \"01000\"");
    CHECK_EQ_INT(c.period_us, 1000);                  /* unchanged, not octal 512 */
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "0x3e8", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "1000.0", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", " 1000", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "99999999999999999999", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "2000", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.period_us, 2000);
    CHECK_EQ_INT(set1(&c, "daemon", "cpu", "0", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "daemon", "cpu", "-1", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.cpu, -1);
    CHECK_EQ_INT(set1(&c, "daemon", "cpu", "-01", msg, sizeof msg), -1);
    /* the USB ids and endpoints: decimal or 0x... */
    CHECK_EQ_INT(set1(&c, "usb", "vid", "0x1209", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.vid, 4617);
    CHECK_EQ_INT(set1(&c, "usb", "pid", "19799", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.pid, 0x4D57);
    CHECK_EQ_INT(set1(&c, "usb", "ep_in", "0X82", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.ep_in, 0x82);
    CHECK_EQ_INT(set1(&c, "usb", "ep_in", "0x01", msg, sizeof msg), -1);   /* not an IN address */
    CHECK_EQ_INT(set1(&c, "usb", "vid", "0x", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "usb", "vid", "0x10000", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "usb", "vid", "011", msg, sizeof msg), -1);
    /* decimal numbers */
    CHECK_EQ_INT(set1(&c, "sim", "x0", "0.5", msg, sizeof msg), 0);
    CHECK_CLOSE(c.sim_x0, 0.5, 0);
    CHECK_EQ_INT(set1(&c, "sim", "x0", "-.25", msg, sizeof msg), 0);
    CHECK_CLOSE(c.sim_x0, -0.25, 0);
    CHECK_EQ_INT(set1(&c, "sim", "x0", "5e-1", msg, sizeof msg), 0);
    CHECK_CLOSE(c.sim_x0, 0.5, 0);
    CHECK_EQ_INT(set1(&c, "sim", "x0", "1.", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "sim", "x0", "0", msg, sizeof msg), 0);
    {
        static const char *const bad[] = {"00.5", "0x1p-1", "inf", "nan", "-nan", "1e", ".", "", "1e400",
                                          "0.5 ", "1,5", "+-1", "2", "1e-400"};   /* 2 m is out of [-1, 1] */
        size_t i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
            CHECK_EQ_INT(set1(&c, "sim", "x0", bad[i], msg, sizeof msg), -1);
    }
    CHECK_CLOSE(c.sim_x0, 0.0, 0);
    CHECK_EQ_INT(set1(&c, "law", "M", "00.5", msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.M must be a decimal number without leading zeros (numbers are not octal), got \"00.5\"");
}

/* the range of a law or device key is the library's: finish accepts a value
 * exactly when mw_law_init / mw_device_check does */
static void test_config_library_ranges(void)
{
    static const struct { const char *sec, *key, *v; } probe[] = {
        {"law", "f0", "1e-5"}, {"law", "f0", "0.0159"}, {"law", "f0", "0.016"}, {"law", "f0", "499.99"},
        {"law", "f0", "500"}, {"law", "f0", "1e6"}, {"law", "M", "-1000.001"}, {"law", "M", "-1000"},
        {"law", "M", "1000"}, {"law", "M", "1000.001"}, {"law", "n", "-1"}, {"law", "n", "0"},
        {"law", "n", "8"}, {"law", "n", "9"}, {"law", "F_max", "0"}, {"law", "F_max", "1e-6"},
        {"law", "F_max", "1e300"}, {"law", "F_max", "-1"}, {"law", "M", "1e-310"},
        {"device", "m", "1e-5"}, {"device", "m", "1e-4"}, {"device", "m", "1e4"}, {"device", "m", "1.0001e4"},
        {"device", "b", "0"}, {"device", "b", "1e5"}, {"device", "b", "1.1e5"}, {"device", "b", "-1e-9"},
        {"device", "c", "1e4"}, {"device", "c", "2e4"}, {"device", "delta", "1e-13"},
        {"device", "delta", "1e-12"}, {"device", "delta", "1"}, {"device", "delta", "1.5"},
    };
    mw_rt_config c;
    mw_law_config lc;
    mw_device d;
    mw_law law;
    char msg[400];
    size_t i;
    int agree = 0;
    for (i = 0; i < sizeof probe / sizeof probe[0]; i++) {
        int ours, lib;
        mw_rt_config_default(&c);
        c.force_limit = 1e-6;   /* not above any F_max probed: only the library's range decides */
        ours = set1(&c, probe[i].sec, probe[i].key, probe[i].v, msg, sizeof msg) == 0 &&
               mw_rt_config_finish(&c, msg, sizeof msg) == 0;
        /* the library on the same numbers, built here from the text */
        mw_law_config_default(&lc);
        lc.M = 0; lc.n = 2; lc.f0 = 30; lc.w0 = 0; lc.T = 1e-3; lc.F_max = 10;
        mw_device_preset("phantom-l2", &d);
        if (!strcmp(probe[i].key, "f0")) lc.f0 = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "M")) lc.M = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "n")) lc.n = atoi(probe[i].v);
        if (!strcmp(probe[i].key, "F_max")) lc.F_max = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "m")) d.m = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "b")) d.b = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "c")) d.c = strtod(probe[i].v, NULL);
        if (!strcmp(probe[i].key, "delta")) d.delta = strtod(probe[i].v, NULL);
        lib = mw_law_init(&law, &lc, NULL) == MW_OK && mw_device_check(&d, NULL) == MW_OK;
        if (ours != lib)
            fprintf(stderr, "  %s.%s = %s: daemon %d, library %d (%s)\n", probe[i].sec, probe[i].key,
                    probe[i].v, ours, lib, msg);
        CHECK_EQ_INT(ours, lib);
        agree += ours == lib;
        if (!ours) {   /* the message names the key */
            char name[64];
            snprintf(name, sizeof name, "%s.%s ", probe[i].sec, probe[i].key);
            CHECK(strncmp(msg, name, strlen(name)) == 0);
        }
    }
    CHECK_EQ_INT(agree, (int)(sizeof probe / sizeof probe[0]));
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "law", "f0", "600", msg, sizeof msg), 0);        /* syntax only */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.f0 must be in [0.0159155, 500) Hz at daemon.period_us = 1000, got 600");
    CHECK_EQ_INT(set1(&c, "daemon", "period_us", "500", msg, sizeof msg), 0);   /* Nyquist 1000 Hz */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "experiment", "sweep_M_stop", "1001", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "experiment.sweep_M_stop must be in [-1000, 1000] kg, got 1001");
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "device", "preset", "custom", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strstr(msg, "device.m must be set") == msg);
    CHECK_EQ_INT(set1(&c, "device", "preset", "nosuch", msg, sizeof msg), -1);
    CHECK_MSG(msg, "device.preset must be small, medium, large, phantom-l2, phantom-l1 or custom, got \"nosuch\"");
}

/* cross-field checks and the preset names, at configuration time */
static void test_config_finish(void)
{
    mw_rt_config c;
    char msg[400];
    mw_rt_config_default(&c);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);   /* the defaults pass */
    CHECK(c.force_limit <= c.F_max);
    CHECK_EQ_INT(c.n_envs, 4);
    CHECK(isnan(c.m) && isnan(c.delta));                        /* device values: the preset's */
    c.force_limit = 12;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "safety.force_limit (12 N) must be <= law.F_max (10 N): the law saturates at F_max, "
                   "so a larger limit never trips");
    c.F_max = 12;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    /* chirp frequencies below Nyquist 1/(2T) = 500 Hz at T = 1 ms, in chirp mode */
    mw_rt_config_default(&c);
    c.chirp_f1 = 500;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);  /* no chirp: not used */
    c.experiment = MW_EXP_CHIRP;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "experiment.chirp_f1 must be below the Nyquist frequency 1/(2T) = 500 Hz at "
                   "daemon.period_us = 1000, got 500");
    c.chirp_f1 = 499.9;
    c.chirp_f2 = 600;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "experiment.chirp_f2 must be below", 33) == 0);
    c.period_us = 500;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    /* preset names are the library's, checked when set */
    CHECK_EQ_INT(set1(&c, "sim", "env", "nosuch", msg, sizeof msg), -1);
    CHECK_MSG(msg, "sim.env must be none, soft, medium or rigid, got \"nosuch\"");
    CHECK_EQ_INT(set1(&c, "sim", "env", "rigid", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "preflight", "envs", "soft, rigid", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    CHECK_EQ_INT(c.n_envs, 2);
    CHECK(strcmp(c.env_names[1], "rigid") == 0);
    CHECK_EQ_INT(set1(&c, "preflight", "envs", "soft,nosuch", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "preflight", "envs", "soft,,rigid", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "backend", "can", msg, sizeof msg), -1);
    CHECK_MSG(msg, "daemon.backend must be sim, usb or serial, got \"can\"");
    CHECK_EQ_INT(set1(&c, "daemon", "backend", "usb", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.backend, MW_BACKEND_USB);
    CHECK(strcmp(mw_rt_backend_name(MW_BACKEND_SIM), "sim") == 0 && mw_rt_backend_name(3) == NULL);
    {   /* the parser's names (dependency-free, also fuzzed) are the registry's, row for row */
        size_t i;
        for (i = 0; i < mw_backend_count(); i++)
            CHECK(mw_rt_backend_name((int)i) && strcmp(mw_rt_backend_name((int)i), mw_backend_at(i)->name) == 0);
        CHECK(mw_rt_backend_name((int)mw_backend_count()) == NULL);
    }
    c.ring_records = 1000;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "daemon.ring_records must be a power of two, got 1000");
    /* strings the INI file could not hold back */
    CHECK_EQ_INT(set1(&c, "daemon", "log", "a\"b", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "log", "a;b", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "log", "a\nb", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "log", " a", msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "daemon", "log", "/tmp/a b#c.csv", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "device", "m", "", msg, sizeof msg), 0);
    CHECK(isnan(c.m));
    CHECK_EQ_INT(set1(&c, "law", "bogus", "1", msg, sizeof msg), -1);
    CHECK_MSG(msg, "unknown key law.bogus (mwidth-rtd --print-keys lists them)");
    CHECK_EQ_INT(set1(&c, "nope", "x", "1", msg, sizeof msg), -1);
    CHECK_MSG(msg, "unknown section [nope] (mwidth-rtd --print-keys lists the keys)");
}

/* experiment.amplitude against safety.force_limit (equal passes), the
 * workspace key (empty: the preset's, which custom does not have) */
static void test_config_experiment(void)
{
    mw_rt_config c;
    char msg[400];
    double ws = 0.0, want = 0.0;
    mw_rt_config_default(&c);
    CHECK(isnan(c.exp_amplitude) && isnan(c.chirp_f1) && isnan(c.workspace_m));
    c.experiment = MW_EXP_IMPULSE;
    c.force_limit = 4.0;
    c.exp_amplitude = 4.0;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    c.exp_amplitude = nextafter(4.0, 5.0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    c.exp_amplitude = 4.5;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "experiment.amplitude (4.5 N) must be <= safety.force_limit (4 N): a larger excitation "
                   "would trip the force limit");
    c.experiment = MW_EXP_NONE;   /* no experiment: the amplitude is not used */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    /* shake frequency below Nyquist in shake mode */
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "experiment", "mode", "shake", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.experiment, MW_EXP_SHAKE);
    c.shake_f_hz = 500;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "experiment.shake_f_hz must be below the Nyquist frequency", 57) == 0);
    CHECK_EQ_INT(set1(&c, "experiment", "mode", "hold", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.experiment, MW_EXP_HOLD);
    /* the workspace: the preset's, an explicit value, empty again */
    mw_rt_config_default(&c);
    CHECK_EQ_INT(mw_device_preset_workspace(c.device, &want), MW_OK);
    CHECK_EQ_INT(mw_rt_workspace(&c, &ws, msg, sizeof msg), MW_OK);
    CHECK(ws == want && want > 0.0);
    CHECK_EQ_INT(set1(&c, "device", "workspace_m", "0.05", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_workspace(&c, &ws, msg, sizeof msg), MW_OK);
    CHECK(ws == 0.05);
    CHECK_EQ_INT(set1(&c, "device", "workspace_m", "0", msg, sizeof msg), -1);
    CHECK_MSG(msg, "device.workspace_m must be a decimal number in [0.0001, 100] m (or empty), got \"0\"");
    CHECK_EQ_INT(set1(&c, "device", "workspace_m", "", msg, sizeof msg), 0);
    CHECK(isnan(c.workspace_m));
    CHECK_EQ_INT(set1(&c, "device", "preset", "custom", msg, sizeof msg), 0);
    c.m = 0.1; c.b = 0.1; c.c = 0.0; c.delta = 1e-5;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "device.workspace_m must be set with device.preset = custom (a number in [0.0001, 100] m)");
    c.workspace_m = 0.3;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    ws = -1.0;
    CHECK_EQ_INT(mw_device_preset_workspace("nosuch", &ws), MW_EINVAL);
    CHECK(ws == -1.0);                              /* untouched by an unknown name */
}

/* the INI reader (libinih): line numbers, duplicates, blanks, limits */
static void test_config_ini(void)
{
    mw_rt_config c;
    char msg[400], big[MW_CFG_LINE_MAX + 2], sec[300];
    mw_law_config lc;
    int i;
    const char *good = "; comment\n# other\n[daemon]\nperiod_us = 500 ; inline comment\n[law]\nM = -0.05\n"
                       "  n = 3\n\tf0: 12.5\n[preflight]\nenvs = soft, rigid\n[daemon]\nlog = \"/tmp/a b.csv\"\r\n";
    CHECK_EQ_INT(parse_text(&c, good, strlen(good), msg, sizeof msg), 0);
    CHECK_EQ_INT(c.period_us, 500);
    CHECK_CLOSE(c.M, -0.05, 0);
    CHECK_EQ_INT(c.n, 3);                      /* indented: a key, not a continuation of M */
    CHECK_CLOSE(c.f0, 12.5, 0);
    CHECK(strcmp(c.envs, "soft, rigid") == 0);
    CHECK(strcmp(c.log, "/tmp/a b.csv") == 0); /* quotes removed, \r trimmed */
    CHECK_EQ_INT(parse_text(&c, "[law]\nM = 0.01\nn = 2\n  M = 0.02\n", 31, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 4: duplicate key law.M (first set on line 2)");
    CHECK_EQ_INT(parse_text(&c, "[law]\nM = 1\n[daemon]\n[law]\nM = 1\n", 31, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 5: duplicate key law.M (first set on line 2)");
    CHECK_EQ_INT(parse_text(&c, "[daemon]\nperiod_us = 01000\n", 27, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 2: daemon.period_us must be a decimal integer", 50) == 0);
    CHECK_EQ_INT(parse_text(&c, "[law]\nn = x\n", 12, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 2: law.n must be a decimal integer", 39) == 0);
    CHECK_EQ_INT(parse_text(&c, "[law\nM = 1\n", 11, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 1: syntax error (expected [section], key = value or a ; comment)");
    CHECK_EQ_INT(parse_text(&c, "[law]\nnovalue\n", 14, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 2: syntax error (expected [section], key = value or a ; comment)");
    CHECK_EQ_INT(parse_text(&c, "M = 1\n", 6, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 1: key M outside a [section]");
    CHECK_EQ_INT(parse_text(&c, "[law]\nM = 1\0x\n", 14, msg, sizeof msg), -1);
    CHECK_MSG(msg, "line 2: NUL byte");
    /* the first error wins: a syntax error on line 2 before a bad key on line 3 */
    CHECK_EQ_INT(parse_text(&c, "[law]\noops\nn = x\n", 17, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 2: syntax", 14) == 0);
    CHECK_EQ_INT(parse_text(&c, "[law]\nn = x\noops\n", 17, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 2: law.n", 13) == 0);
    memset(big, 'x', sizeof big);
    big[0] = ';';
    big[sizeof big - 1] = '\n';
    CHECK_EQ_INT(parse_text(&c, big, sizeof big, msg, sizeof msg), -1);   /* 1024 characters */
    CHECK_MSG(msg, "line 1: longer than 1023 characters");
    CHECK_EQ_INT(parse_text(&c, big, MW_CFG_LINE_MAX, msg, sizeof msg), 0);   /* 1023 fit */
    CHECK_EQ_INT(parse_text(&c, big, 198, msg, sizeof msg), 0);   /* past libinih's 197 */
    CHECK_EQ_INT(parse_text(&c, big, 197, msg, sizeof msg), 0);
    /* a [section] line longer than libinih's buffer: refused */
    memset(sec, 'x', sizeof sec);
    sec[0] = '[';
    sec[sizeof sec - 2] = ']';
    sec[sizeof sec - 1] = '\n';
    CHECK_EQ_INT(parse_text(&c, sec, sizeof sec, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 1: longer than 197 characters", 34) == 0);
    /* a long key line: its value whole, an inline comment and blanks cut,
     * the line number of a bad long value right */
    {
        char text[MW_CFG_LINE_MAX + 64];
        size_t len;
        memset(text, 0, sizeof text);
        strcpy(text, "[daemon]\nlog = ");
        len = strlen(text);
        memset(text + len, 'a', 400);
        strcpy(text + len + 400, "   ; a comment\n[law]\nM = 0.25\n");
        CHECK_EQ_INT(parse_text(&c, text, strlen(text), msg, sizeof msg), -1);   /* log: at most 127 */
        CHECK(strncmp(msg, "line 2: daemon.log must be at most 127 characters", 49) == 0);
        strcpy(text, "[law]\nM = 0.25\nfilter = sos\nsos = ");
        len = strlen(text);
        while (strlen(text) < len + 700)
            strcat(text, "0.25 0 0 1 -0.75 0  ");
        strcat(text, " ; four rows and more\n");
        CHECK_EQ_INT(parse_text(&c, text, strlen(text), msg, sizeof msg), -1);   /* 35 rows */
        CHECK(strncmp(msg, "line 4: law.sos must be 6, 12, 18 or 24 decimal numbers", 55) == 0);
        text[len] = '\0';
        for (i = 0; i < 4; i++)
            strcat(text, "0.2500000000000000000 0.0000000000000000 0 1.000000000000000 -0.750000000000000 0.0, ");
        strcat(text, "\t; rows of 1/4 over 1 - 3/4 z^-1\nn = 3\n");
        CHECK(strlen(text) > 350);
        CHECK_EQ_INT(parse_text(&c, text, strlen(text), msg, sizeof msg), -1);   /* a trailing comma */
        text[strlen(text) - strlen(", \t; rows of 1/4 over 1 - 3/4 z^-1\nn = 3\n")] = '\0';
        strcat(text, "\t; rows of 1/4 over 1 - 3/4 z^-1\nn = 3\n");
        CHECK_EQ_INT(parse_text(&c, text, strlen(text), msg, sizeof msg), 0);
        CHECK(c.M == 0.25 && c.n == 3);
        CHECK(strncmp(c.sos, "0.2500000000000000000 0.0000000000000000 0 ", 43) == 0);
        CHECK(c.sos[strlen(c.sos) - 1] == '0');   /* the comment and blanks cut */
        CHECK_EQ_INT(mw_rt_law_config(&c, &lc, msg, sizeof msg), MW_OK);
        CHECK_EQ_INT(lc.filter.order, 4);
    }
    CHECK_EQ_INT(parse_text(&c, "", 0, msg, sizeof msg), 0);
}

/* print -> parse gives the same configuration (both printers) */
static void test_config_print_roundtrip(void)
{
    mw_rt_config c, d;
    char msg[400], *a = NULL, *b = NULL, *e = NULL;
    size_t na = 0, nb = 0, ne = 0;
    FILE *f;
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "law", "M", "0.1", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "experiment", "width_s", "0.003", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "device", "c", "0.3", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "daemon", "log", "/tmp/x y.csv", msg, sizeof msg), 0);
    f = open_memstream(&a, &na);
    mw_rt_config_print(&c, f);
    fclose(f);
    f = open_memstream(&e, &ne);
    mw_rt_config_print_doc(&c, f);
    fclose(f);
    CHECK(strstr(a, "\nM = 0.1\n") != NULL);            /* shortest round trip, not 0.10000000000000001 */
    CHECK(strstr(a, "\nwidth_s = 0.003\n") != NULL);
    CHECK(strstr(a, "\nm =\n") != NULL);                /* empty: the preset's */
    CHECK(strstr(a, "\nvid = 0x1209\n") != NULL);
    CHECK_EQ_INT(parse_text(&d, e, ne, msg, sizeof msg), 0);
    f = open_memstream(&b, &nb);
    mw_rt_config_print(&d, f);
    fclose(f);
    CHECK(strcmp(a, b) == 0);
    CHECK_CLOSE(d.M, 0.1, 0);
    CHECK(isnan(d.m) && d.c == 0.3);
    free(a);
    free(b);
    free(e);
}

/* [law] filter: the key's syntax, the one place the filter is built
 * (mw_rt_law_config, mw_rt_loop) against the library's own design and
 * scipy's numbers, the refusals naming the key, the JSON summary */
static void test_config_filter(void)
{
    /* scipy.signal.butter(2, 25, fs=1000, output='sos'), printed by Python */
    static const double butter2[6] = {0.005542717210280682, 0.011085434420561363, 0.005542717210280682,
                                      1.0, -1.7786317778245846, 0.8008026466657073};
    static const char *const bad_sos[] = {"1,,0,0,1,-0.5,0", "0.5,0,0,1,-0.5,0,", "0.5 0 0 1 -0.5",
                                          "0.5 0 0 1 -0.5 0 1", ",0.5 0 0 1 -0.5 0", "0.5 0 0 1 -0.5 0x0",
                                          "0.5 0 0 1 -0.5 1e400", "0.5 0 0 01 -0.5 0", "0.5;0 0 1 -0.5 0",
                                          "0.5\t0 0 1 -0.5 0"};
    mw_rt_config c;
    mw_law_config lc;
    mw_loop loop;
    mw_filter want;
    char msg[400], *text = NULL;
    size_t i, nt = 0;
    int j;
    FILE *f;

    /* the default: the paper's cascade in the law's own fields, the filter all zero */
    mw_rt_config_default(&c);
    CHECK_EQ_INT(c.filter, MW_FILTER_CASCADE);
    CHECK_EQ_INT(mw_rt_law_config(&c, &lc, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(lc.n, 2);
    CHECK(lc.f0 == 30.0 && lc.w0 == 0.0 && lc.T == 1e-3);
    CHECK(lc.filter.T == 0.0 && lc.filter.order == 0 && lc.filter.kind == MW_FILTER_CASCADE);
    CHECK_EQ_INT(mw_rt_loop(&c, &loop, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(loop.n, 2);
    CHECK_EQ_INT(loop.delay, c.delay);
    CHECK_CLOSE(loop.w0, 2 * 3.14159265358979323846 * 30.0, 1e-12);   /* w0 = 2 pi f0 */
    CHECK(loop.filter.T == 0.0);

    /* butter: designed once, as mw_filter_init does and scipy prints it */
    CHECK_EQ_INT(set1(&c, "law", "filter", "butter", msg, sizeof msg), 0);
    CHECK_EQ_INT(c.filter, MW_FILTER_BUTTER);
    CHECK_EQ_INT(set1(&c, "law", "f0", "25", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_law_config(&c, &lc, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(mw_filter_init(&want, MW_FILTER_BUTTER, 2, 25.0, 0.0, 1e-3, NULL), MW_OK);
    CHECK(memcmp(&lc.filter, &want, sizeof want) == 0);
    CHECK(lc.n == 0 && lc.f0 == 0.0 && lc.w0 == 0.0);   /* the filter counts (mw_filter_resolve) */
    CHECK_EQ_INT(mw_filter_resolve(&want, &lc.filter, lc.n, lc.f0, lc.w0, lc.T, NULL), MW_OK);
    CHECK_EQ_INT(lc.filter.n_sections, 1);
    for (j = 0; j < 6; j++)
        CHECK_CLOSE(lc.filter.sos[0][j], butter2[j], 1e-12);
    CHECK_EQ_INT(mw_rt_loop(&c, &loop, msg, sizeof msg), MW_OK);
    CHECK(loop.n == 0 && loop.w0 == 0.0 && loop.T == 1e-3);
    CHECK(memcmp(&loop.filter, &lc.filter, sizeof lc.filter) == 0);
    /* the order and cut-off ranges printed for butter are mw_filter_init's */
    f = open_memstream(&text, &nt);
    mw_rt_config_print_doc(&c, f);
    fclose(f);
    CHECK(strstr(text, "integer in [1, 8] (libmwidth's mw_filter_init); default 2\nn = 2\n") != NULL);
    free(text);
    text = NULL;

    /* the refusals: one line naming the key */
    c.n = 0;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.n must be in [1, 8], got 0");
    CHECK_EQ_INT(set1(&c, "law", "filter", "bessel", msg, sizeof msg), 0);
    c.n = 9;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.n must be in [1, 8], got 9");
    c.n = 4;
    c.f0 = 500;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.f0 must be in [0.0159155, 500) Hz at daemon.period_us = 1000, got 500");
    CHECK_EQ_INT(set1(&c, "law", "filter", "chebyshev", msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.filter must be cascade, butter, bessel or sos, got \"chebyshev\"");
    mw_rt_config_default(&c);
    CHECK_EQ_INT(set1(&c, "law", "sos", "0.5 0 0 1 -0.5 0", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.sos is given, but law.filter = cascade: set law.filter = sos to use the sections, "
                   "or remove law.sos");
    CHECK_EQ_INT(set1(&c, "law", "sos", "", msg, sizeof msg), 0);
    CHECK_EQ_INT(set1(&c, "law", "filter", "sos", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.sos must give the sections (6 numbers per row) with law.filter = sos");
    /* the syntax: 6 k numbers, k = 1..4, separated by commas and/or blanks */
    for (i = 0; i < sizeof bad_sos / sizeof bad_sos[0]; i++)
        CHECK_EQ_INT(set1(&c, "law", "sos", bad_sos[i], msg, sizeof msg), -1);
    CHECK_EQ_INT(set1(&c, "law", "sos", "1,2", msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.sos must be 6, 12, 18 or 24 decimal numbers (rows b0 b1 b2 a0 a1 a2) separated by commas "
                   "and/or blanks, or empty, got \"1,2\"");
    {
        char many[200] = "";
        for (j = 0; j < 5; j++)   /* 30 numbers: five rows */
            strcat(many, j ? ", 0.5 0 0 1 -0.5 0" : "0.5 0 0 1 -0.5 0");
        CHECK_EQ_INT(set1(&c, "law", "sos", many, msg, sizeof msg), -1);
    }
    /* stability and DC gain: the library's checks, the row named (from 1) */
    CHECK_EQ_INT(set1(&c, "law", "sos", "0.25 0 0 1 -0.5 0, 1 0 0 1 -1.5 0", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "law.sos row 2: ", 15) == 0 && strstr(msg, "unstable") != NULL);
    CHECK_EQ_INT(set1(&c, "law", "sos", "1 -1 0 1 -0.5 0", msg, sizeof msg), 0);   /* a zero at z = 1 */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "law.sos row 1: ", 15) == 0 && strstr(msg, "DC gain 0") != NULL);
    CHECK_EQ_INT(set1(&c, "law", "sos", "0.5 0 0 1 -0.25 0", msg, sizeof msg), 0);   /* DC gain 2/3 */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "law.sos", 7) == 0);
    /* accepted sections: each row divided by its a0; 0.25/(1-0.5) * 1/(1-0.5) = 1 at DC */
    CHECK_EQ_INT(set1(&c, "law", "sos", "0.5 0 0 2 -1 0 ,1,0 , 0 1 -0.5 0", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_law_config(&c, &lc, msg, sizeof msg), MW_OK);
    CHECK_EQ_INT(lc.filter.kind, MW_FILTER_SOS);
    CHECK_EQ_INT(lc.filter.n_sections, 2);
    CHECK_EQ_INT(lc.filter.order, 2);
    CHECK(lc.filter.sos[0][0] == 0.25 && lc.filter.sos[0][3] == 1.0 && lc.filter.sos[0][4] == -0.5);
    CHECK(lc.n == 0 && lc.f0 == 0.0);
    CHECK(strcmp(mw_rt_filter_text(&c, msg, sizeof msg), "sos, order 2, 2 sections") == 0);
    {   /* the longest law.sos (767 characters: one line of the file) prints back whole */
        static const char rows4[] = "3.123897691708262e-05, 6.247795383416523e-05, 3.123897691708262e-05, 1.0, "
                                    "-1.7259333950369407, 0.7474473719077911, 1.0 2.0 1.0 1.0 -1.863800492075235 "
                                    "0.8870329996526946";
        char full[MW_CFG_SOS_TEXT + 1], want[MW_CFG_SOS_TEXT + 16];
        mw_rt_config d;
        char *a = NULL;
        size_t na = 0;
        snprintf(full, sizeof full, "%s", rows4);
        *strrchr(full, ' ') = '\0';
        while (strlen(full) < MW_CFG_SOS_TEXT - 1 - strlen(" 0.8870329996526946"))
            strcat(full, " ");                         /* blanks before the last number: the same rows */
        strcat(full, " 0.8870329996526946");
        CHECK_EQ_INT((int)strlen(full), MW_CFG_SOS_TEXT - 1);
        CHECK_EQ_INT(set1(&c, "law", "sos", full, msg, sizeof msg), 0);
        strcat(full, "0");
        CHECK_EQ_INT(set1(&c, "law", "sos", full, msg, sizeof msg), -1);   /* 768: too long */
        full[MW_CFG_SOS_TEXT - 1] = '\0';
        f = open_memstream(&a, &na);
        mw_rt_config_print(&c, f);
        fclose(f);
        snprintf(want, sizeof want, "\nsos = %s\n", full);
        CHECK(strstr(a, want) != NULL);
        CHECK_EQ_INT(parse_text(&d, a, na, msg, sizeof msg), 0);
        CHECK(strcmp(d.sos, full) == 0);
        CHECK_EQ_INT(mw_rt_law_config(&d, &lc, msg, sizeof msg), MW_OK);
        CHECK_EQ_INT(lc.filter.order, 4);
        free(a);
        CHECK_EQ_INT(set1(&c, "law", "sos", "0.5 0 0 2 -1 0 ,1,0 , 0 1 -0.5 0", msg, sizeof msg), 0);
    }
    {   /* the text as written prints back and parses to the same configuration */
        mw_rt_config d;
        char *a = NULL, *b = NULL;
        size_t na = 0, nb = 0;
        f = open_memstream(&a, &na);
        mw_rt_config_print_doc(&c, f);
        fclose(f);
        CHECK(strstr(a, "\nfilter = sos\n") != NULL && strstr(a, "\nsos = 0.5 0 0 2 -1 0 ,1,0 , 0 1 -0.5 0\n"));
        CHECK_EQ_INT(parse_text(&d, a, na, msg, sizeof msg), 0);
        f = open_memstream(&b, &nb);
        mw_rt_config_print_doc(&d, f);
        fclose(f);
        CHECK(strcmp(a, b) == 0);
        free(a);
        free(b);
    }
    {   /* the JSON summary names the filter */
        mw_rtd_result res;
        mw_hist h;
        mw_rt_status rts;
        mw_report rep;
        memset(&res, 0, sizeof res);
        memset(&h, 0, sizeof h);
        memset(&rts, 0, sizeof rts);
        memset(&rep, 0, sizeof rep);
        rep.cfg = &c;
        rep.res = &res;
        rep.hist = &h;
        rep.rts = &rts;
        rep.backend = "sim";
        f = open_memstream(&text, &nt);
        CHECK_EQ_INT(mw_report_json(&rep, f), 0);
        fclose(f);
        CHECK(strstr(text, "\n  \"filter\": {\"kind\": \"sos\", \"order\": 2, \"sections\": "
                           "[[0.25, 0, 0, 1, -0.5, 0], [1, 0, 0, 1, -0.5, 0]]},\n") != NULL);
        free(text);
        text = NULL;
        /* the rows as Python prints them (shortest round trip): law.sos's example */
        CHECK_EQ_INT(set1(&c, "law", "sos", "0.005542717210280682, 0.011085434420561363, 0.005542717210280682, 1, "
                          "-1.7786317778245846, 0.8008026466657073", msg, sizeof msg), 0);
        f = open_memstream(&text, &nt);
        CHECK_EQ_INT(mw_report_json(&rep, f), 0);
        fclose(f);
        CHECK(strstr(text, "\"sections\": [[0.005542717210280682, 0.011085434420561363, 0.005542717210280682, 1, "
                           "-1.7786317778245846, 0.8008026466657073]]},\n") != NULL);
        free(text);
        text = NULL;
        mw_rt_config_default(&c);
        CHECK_EQ_INT(set1(&c, "law", "filter", "butter", msg, sizeof msg), 0);
        CHECK_EQ_INT(set1(&c, "law", "f0", "25.5", msg, sizeof msg), 0);
        f = open_memstream(&text, &nt);
        CHECK_EQ_INT(mw_report_json(&rep, f), 0);
        fclose(f);
        CHECK(strstr(text, "\n  \"filter\": {\"kind\": \"butter\", \"order\": 2, \"f0\": 25.5},\n") != NULL);
        free(text);
    }
}

/* non-regular files are refused without blocking; the 1 MiB cap */
static void test_config_load(void)
{
    mw_rt_config c;
    char msg[512], path[64], fifo[64];
    FILE *f;
    long i;
    mw_rt_config_default(&c);
    alarm(10);   /* a blocking open of the FIFO would hang: fail by SIGALRM instead */
    CHECK_EQ_INT(mw_rt_config_load(&c, "/dev/zero", msg, sizeof msg), -1);
    CHECK_MSG(msg, "/dev/zero: not a regular file (a configuration must be a file, not a device, FIFO or directory)");
    snprintf(fifo, sizeof fifo, "/tmp/mw-rt-cfg-fifo-%ld", (long)getpid());
    unlink(fifo);
    if (mkfifo(fifo, 0600) == 0) {
        CHECK_EQ_INT(mw_rt_config_load(&c, fifo, msg, sizeof msg), -1);
        CHECK(strstr(msg, ": not a regular file") != NULL);
        unlink(fifo);
    }
    CHECK_EQ_INT(mw_rt_config_load(&c, "/tmp", msg, sizeof msg), -1);
    CHECK(strstr(msg, "/tmp: not a regular file") == msg);
    CHECK_EQ_INT(mw_rt_config_load(&c, "/nonexistent/x.ini", msg, sizeof msg), -1);
    CHECK_MSG(msg, "/nonexistent/x.ini: No such file or directory");
    alarm(0);
    snprintf(path, sizeof path, "/tmp/mw-rt-cfg-%ld.ini", (long)getpid());
    f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f)
        return;
    fputs("[law]\nM = 0.02\n", f);
    fclose(f);
    CHECK_EQ_INT(mw_rt_config_load(&c, path, msg, sizeof msg), 0);
    CHECK_CLOSE(c.M, 0.02, 0);
    f = fopen(path, "w");
    for (i = 0; i < (1L << 20) / 16; i++)
        fputs("; 16 bytes ....\n", f);   /* 2^16 lines of 16 bytes: exactly 1 MiB */
    fclose(f);
    CHECK_EQ_INT(mw_rt_config_load(&c, path, msg, sizeof msg), 0);
    f = fopen(path, "a");
    fputs("[law]\nM = 0.03\n", f);      /* over the cap */
    fclose(f);
    CHECK_EQ_INT(mw_rt_config_load(&c, path, msg, sizeof msg), -1);
    CHECK(strstr(msg, ": larger than 1 MiB") != NULL);
    CHECK_CLOSE(c.M, 0.02, 0);
    unlink(path);
}

static void test_cli(void)
{
    mw_rt_config c;
    mw_cli cli;
    char msg[400], path[64], *help = NULL;
    size_t nh = 0;
    FILE *f;
    int i;
    char *argv_ok[] = {"mwidth-rtd", "--period-us=2000", "--set", "law.f0=12.5", "-M", "0.1", "--dry-run", NULL};
    char *argv_short[] = {"mwidth-rtd", "-M0.02", "--dur", "1.5", "--require-rt", "--force-unsafe", "--histogram",
                          "--json", "-", "--experiment=impulse", "--backend", "sim", NULL};
    char *argv_bad[] = {"mwidth-rtd", "--set", "law.n=12", NULL};
    char *argv_unknown[] = {"mwidth-rtd", "--bogus", NULL};
    char *argv_missing[] = {"mwidth-rtd", "--set", NULL};
    char *argv_extra[] = {"mwidth-rtd", "stray", NULL};
    char *argv_help[] = {"mwidth-rtd", "--set", "law.n=99", "--help", NULL};
    char *argv_order[] = {"mwidth-rtd", "-M", "0.04", "-c", path, "--print-config", NULL};
    CHECK_EQ_INT(mw_cli_parse(7, argv_ok, &c, &cli, msg, sizeof msg), 0);
    CHECK_EQ_INT(c.period_us, 2000);
    CHECK_CLOSE(c.f0, 12.5, 0);
    CHECK_CLOSE(c.M, 0.1, 0);
    CHECK_EQ_INT(cli.dry_run, 1);
    CHECK_EQ_INT(cli.action, MW_CLI_RUN);
    CHECK_EQ_INT(mw_cli_parse(12, argv_short, &c, &cli, msg, sizeof msg), 0);
    CHECK_CLOSE(c.M, 0.02, 0);
    CHECK_CLOSE(c.duration_s, 1.5, 0);
    CHECK_EQ_INT(c.require_rt, 1);
    CHECK_EQ_INT(c.force_unsafe, 1);
    CHECK_EQ_INT(cli.histogram_rows, 1);
    CHECK(cli.json && strcmp(cli.json, "-") == 0);
    CHECK_EQ_INT(c.experiment, MW_EXP_IMPULSE);
    CHECK_EQ_INT(mw_cli_parse(3, argv_bad, &c, &cli, msg, sizeof msg), -1);
    CHECK_MSG(msg, "law.n must be in [0, 8], got 12");
    CHECK_EQ_INT(mw_cli_parse(2, argv_unknown, &c, &cli, msg, sizeof msg), -1);
    CHECK(strstr(msg, "\"--bogus\"") != NULL && strchr(msg, '\n') == NULL);
    CHECK_EQ_INT(mw_cli_parse(2, argv_missing, &c, &cli, msg, sizeof msg), -1);
    CHECK_MSG(msg, "--set needs SECTION.KEY=VALUE");
    CHECK_EQ_INT(mw_cli_parse(2, argv_extra, &c, &cli, msg, sizeof msg), -1);
    CHECK_EQ_INT(mw_cli_parse(4, argv_help, &c, &cli, msg, sizeof msg), 0);   /* --help needs no valid config */
    CHECK_EQ_INT(cli.action, MW_CLI_HELP);
    /* the file first, then the overrides whatever their position */
    snprintf(path, sizeof path, "/tmp/mw-rt-cli-%ld.ini", (long)getpid());
    f = fopen(path, "w");
    CHECK(f != NULL);
    if (f) {
        fputs("[law]\nM = 0.03\nn = 3\n", f);
        fclose(f);
        CHECK_EQ_INT(mw_cli_parse(6, argv_order, &c, &cli, msg, sizeof msg), 0);
        CHECK_CLOSE(c.M, 0.04, 0);
        CHECK_EQ_INT(c.n, 3);
        CHECK_EQ_INT(cli.action, MW_CLI_CONFIG);
        unlink(path);
    }
    /* --help describes every option of the parser's table */
    f = open_memstream(&help, &nh);
    mw_cli_help(f);
    fclose(f);
    for (i = 0; mw_cli_option_name(i); i++) {
        char want[64];
        snprintf(want, sizeof want, "--%s", mw_cli_option_name(i));
        if (!strstr(help, want))
            fprintf(stderr, "  --help does not describe %s\n", want);
        CHECK(strstr(help, want) != NULL);
    }
    CHECK(i >= 19);
    CHECK(strstr(help, "[daemon.period_us] loop period T") != NULL);
    free(help);
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static void test_hist(void)
{
    enum { N = 10000, NB = 200 };
    static uint64_t bins[NB];
    static int64_t s[N];
    mw_hist h;
    unsigned long long seed = 12345;
    double sum = 0;
    int i, ovf = 0;
    mw_hist_init(&h, bins, NB);
    for (i = 0; i < N; i++) {
        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
        s[i] = (int64_t)((seed >> 33) % 210000);   /* 0 .. 210 us, some past the 200 us range */
        if (s[i] >= NB * 1000)
            ovf++;
        sum += (double)s[i];
        mw_hist_add(&h, s[i], (uint64_t)i);
    }
    qsort(s, N, sizeof s[0], cmp_i64);
    CHECK_EQ_INT(h.count, N);
    CHECK_EQ_INT(h.overflow, ovf);
    CHECK_EQ_INT(h.min_ns, s[0]);
    CHECK_EQ_INT(h.max_ns, s[N - 1]);
    CHECK_CLOSE(mw_hist_avg_us(&h), sum / N / 1000.0, 1e-9);
    /* the q-percentile is the ceil(qN)-th smallest sample; its 1 us bin */
    CHECK_EQ_INT(mw_hist_percentile_us(&h, 0.5), s[N / 2 - 1] / 1000);
    CHECK_EQ_INT(mw_hist_percentile_us(&h, 0.9), s[9000 - 1] / 1000);
    CHECK_EQ_INT(mw_hist_percentile_us(&h, 0.999), -1);   /* more than 0.1 % overflow */
}

static void test_ring(void)
{
    static mw_log_record st[8], out[16];
    mw_ring r;
    mw_log_record rec;
    int i;
    size_t n;
    CHECK_EQ_INT(mw_ring_init(&r, st, 6), MW_EINVAL);
    CHECK_EQ_INT(mw_ring_init(&r, st, 8), MW_OK);
    memset(&rec, 0, sizeof rec);
    for (i = 0; i < 11; i++) {
        rec.cycle = (uint64_t)i;
        mw_ring_push(&r, &rec);
    }
    CHECK_EQ_INT(mw_ring_dropped(&r), 3);   /* 11 pushed into 8 slots */
    CHECK_EQ_INT(mw_ring_used(&r), 8);
    n = mw_ring_pop(&r, out, 5);
    CHECK_EQ_INT(n, 5);
    CHECK_EQ_INT(out[0].cycle, 0);
    CHECK_EQ_INT(out[4].cycle, 4);
    rec.cycle = 99;
    CHECK_EQ_INT(mw_ring_push(&r, &rec), 1);
    n = mw_ring_pop(&r, out, 16);
    CHECK_EQ_INT(n, 4);
    CHECK_EQ_INT(out[2].cycle, 7);
    CHECK_EQ_INT(out[3].cycle, 99);
}

/* a sample with the given sequence number, counts and status; no device time */
static int frame(mw_safety *s, uint16_t seq, int32_t counts, uint32_t flags)
{
    mw_sample x;
    x.seq = seq;
    x.counts = counts;
    x.t_us = 0;
    x.flags = flags;
    return mw_safety_frame(s, &x, 0);
}

static void init_frames(mw_safety *s)
{
    mw_frame_limits fl = {0.5, 1e-3, 1e-6, 3, 2, 100, MW_CAP_SEQ};
    char msg[160];
    CHECK_EQ_INT(mw_safety_frame_init(s, &fl, msg, sizeof msg), MW_OK);
}

static void test_safety(void)
{
    mw_safety s;
    int late;
    /* v_max 0.5 m/s, T 1 ms, delta 1 um: 500 counts per period allowed */
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    init_frames(&s);
    CHECK_EQ_INT(s.frame.jump_counts, 500);
    CHECK_EQ_INT(frame(&s, 1, 1000, 0), MW_OK);
    CHECK_EQ_INT(frame(&s, 2, 1500, 0), MW_OK);
    CHECK_EQ_INT(frame(&s, 3, 2001, 0), MW_EJUMP);
    init_frames(&s);
    CHECK_EQ_INT(frame(&s, 9, 0, 0), MW_OK);
    CHECK_EQ_INT(s.repeated, 0);
    CHECK_EQ_INT(frame(&s, 9, 0, 0), MW_OK);
    CHECK_EQ_INT(s.repeated, 1);
    CHECK_EQ_INT(frame(&s, 9, 0, 0), MW_OK);
    CHECK_EQ_INT(frame(&s, 9, 0, 0), MW_ESTALE);   /* 3rd repeat */
    CHECK_EQ_INT(frame(&s, 10, 0, MW_SAMPLE_ESTOP), MW_ESTOP);
    CHECK_EQ_INT(frame(&s, 10, 0, MW_SAMPLE_FAULT), MW_EIO);
    CHECK_EQ_INT(mw_safety_force(&s, 4.999), MW_OK);
    CHECK_EQ_INT(mw_safety_force(&s, -5.001), MW_ERANGE);
    CHECK_EQ_INT(mw_safety_force(&s, NAN), MW_ERANGE);
    CHECK_EQ_INT(mw_safety_latency(&s, 150000, &late), MW_OK); CHECK_EQ_INT(late, 0);
    CHECK_EQ_INT(mw_safety_latency(&s, 250000, &late), MW_OK); CHECK_EQ_INT(late, 1);
    CHECK_EQ_INT(mw_safety_latency(&s, 100000, &late), MW_OK);   /* run broken */
    CHECK_EQ_INT(mw_safety_latency(&s, 250000, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 250000, &late), MW_OK);
    CHECK_EQ_INT(mw_safety_latency(&s, 250000, &late), MW_EOVERRUN); /* 3 in a row */
    CHECK_EQ_INT(s.overruns, 4);
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_latency(&s, 2000001, &late), MW_EOVERRUN);  /* one beyond the bound */
}

/* |x - x_start| > workspace faults, equal passes, on both sides; x_start is
 * the first position checked; NaN faults; the reason names the numbers */
static void test_safety_workspace(void)
{
    mw_safety s;
    char why[200];
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_workspace(&s, 1e6), MW_OK);          /* no limit before the init */
    /* 0.25 m around a start at 0.5 m: the boundaries 0.25 and 0.75 are exact in binary */
    mw_safety_workspace_init(&s, 0.25);
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.5), MW_OK);          /* the start, whatever its distance from 0 */
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.75), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.25), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.6), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, nextafter(0.75, 1.0)), MW_ERANGE);
    CHECK(s.left_workspace == 1 && s.x_left_m == nextafter(0.75, 1.0));
    mw_safety_reason(&s, MW_ERANGE, why, sizeof why);
    CHECK_MSG(why, "left the workspace: x = 0.75 m is 0.25 m from the start 0.5 m, outside +-0.25 m "
                   "(device.workspace_m)");
    /* the negative side from a start at 0, where x itself is the distance */
    mw_safety_workspace_init(&s, 0.25);
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.0), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, -0.25), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, nextafter(-0.25, -1.0)), MW_ERANGE);
    mw_safety_workspace_init(&s, 0.25);
    CHECK_EQ_INT(s.left_workspace, 0);
    CHECK_EQ_INT(mw_safety_workspace(&s, -0.5), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, -0.75), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, -0.8), MW_ERANGE);
    mw_safety_workspace_init(&s, 0.25);
    CHECK_EQ_INT(mw_safety_workspace(&s, 0.0), MW_OK);
    CHECK_EQ_INT(mw_safety_workspace(&s, NAN), MW_ERANGE);
    mw_safety_workspace_init(&s, 0.25);
    CHECK_EQ_INT(mw_safety_workspace(&s, NAN), MW_ERANGE);       /* no start from a NaN either */
    /* a force fault keeps its own reason */
    mw_safety_init(&s, 5.0, 200000, 2000000, 3);
    CHECK_EQ_INT(mw_safety_force(&s, 6.0), MW_ERANGE);
    mw_safety_reason(&s, MW_ERANGE, why, sizeof why);
    CHECK_MSG(why, "actuator force above safety.force_limit or not finite");
}

int main(void)
{
    test_crc_and_frames();
    test_config_numbers();
    test_config_library_ranges();
    test_config_finish();
    test_config_experiment();
    test_config_ini();
    test_config_print_roundtrip();
    test_config_filter();
    test_config_load();
    test_cli();
    test_hist();
    test_ring();
    test_safety();
    test_safety_workspace();
    return check_report("test_rt_units");
}
