/* test_rt_units.c: the dependency-free parts of mwidth-rtd: CRC-16 and the
 * frame parsers (every reject reason), the INI parser and config setters, the
 * 1 us latency histogram against a sorted-sample percentile, the SPSC ring
 * (order, drops) and the safety checks against limits computed here. */
#include "check.h"
#include "cli.h"
#include "config.h"
#include "frame.h"
#include "hist.h"
#include "ini.h"
#include "ring.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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

typedef struct ini_log { int n; char s[8][64]; } ini_log;

static int ini_cb(void *u, const char *sec, const char *key, const char *val, int line)
{
    ini_log *l = u;
    (void)line;
    if (l->n < 8)
        snprintf(l->s[l->n++], 64, "%s|%s|%s", sec, key, val);
    return 0;
}

static void test_ini(void)
{
    const char *good = "; comment\n# other\n[a]\nx = 1\n  y:two words ; trailing\n[b c]\nq = \"quoted ; not comment\"\ne =\n";
    ini_log l = {0, {{0}}};
    CHECK_EQ_INT(mw_ini_parse(good, strlen(good), ini_cb, &l), 0);
    CHECK_EQ_INT(l.n, 4);
    CHECK(strcmp(l.s[0], "a|x|1") == 0);
    CHECK(strcmp(l.s[1], "a|y|two words") == 0);
    CHECK(strcmp(l.s[2], "b c|q|quoted ; not comment") == 0);
    CHECK(strcmp(l.s[3], "b c|e|") == 0);
    CHECK_EQ_INT(mw_ini_parse("[a]\nnovalue\n", 12, ini_cb, &l), 2);
    CHECK_EQ_INT(mw_ini_parse("[a\n", 3, ini_cb, &l), 1);
    CHECK_EQ_INT(mw_ini_parse("[a]\n= v\n", 8, ini_cb, &l), 2);
    CHECK_EQ_INT(mw_ini_parse("[a]\nk = \"open\n", 14, ini_cb, &l), 2);
    CHECK_EQ_INT(mw_ini_parse("x=1\0y", 5, ini_cb, &l), 1);
}

static void test_config(void)
{
    mw_rt_config c;
    mw_cli cli;
    char msg[256];
    const char *ini = "[daemon]\nperiod_us = 500\n[law]\nM = -0.05\nn = 3\n[preflight]\nenvs = soft, rigid\n";
    char *argv_ok[] = {"mwidth-rtd", "--period-us=2000", "--set", "law.f0=12.5", "-M", "0.1", "--dry-run"};
    char *argv_bad[] = {"mwidth-rtd", "--set", "law.n=12"};
    mw_rt_config_default(&c);
    CHECK_EQ_INT(mw_rt_config_parse(&c, ini, strlen(ini), msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    CHECK_EQ_INT(c.period_us, 500);
    CHECK_CLOSE(c.M, -0.05, 0);
    CHECK_EQ_INT(c.n, 3);
    CHECK_EQ_INT(c.n_envs, 2);
    CHECK(strcmp(c.env_names[1], "rigid") == 0);
    CHECK_EQ_INT(mw_rt_config_set(&c, "law", "n", "9", msg, sizeof msg), -1);
    CHECK(strcmp(msg, "law.n must be an integer in [0, 8], got \"9\"") == 0);
    CHECK_EQ_INT(mw_rt_config_set(&c, "law", "bogus", "1", msg, sizeof msg), -1);
    CHECK(strstr(msg, "unknown key law.bogus") != NULL);
    CHECK_EQ_INT(mw_rt_config_set(&c, "daemon", "backend", "can", msg, sizeof msg), -1);
    CHECK(strstr(msg, "one of sim|usb") != NULL);
    CHECK_EQ_INT(mw_rt_config_set(&c, "law", "M", "nan", msg, sizeof msg), -1);
    CHECK_EQ_INT(mw_rt_config_set(&c, "daemon", "log", "a\"b", msg, sizeof msg), -1);
    CHECK_EQ_INT(mw_rt_config_set(&c, "daemon", "log", "a\nb", msg, sizeof msg), -1);
    CHECK_EQ_INT(mw_rt_config_set(&c, "daemon", "log", "/tmp/a ; b.csv", msg, sizeof msg), 0);
    CHECK_EQ_INT(mw_rt_config_set(&c, "device", "m", "", msg, sizeof msg), 0);
    CHECK(isnan(c.m));
    CHECK_EQ_INT(mw_rt_config_parse(&c, "[law]\nn = x\n", 12, msg, sizeof msg), -1);
    CHECK(strncmp(msg, "line 2: law.n", 13) == 0);
    c.ring_records = 1000;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    c.ring_records = 1024;
    c.f0 = 600;   /* Nyquist at 1 kHz... at period 500 us it is 1000 Hz, so 600 is fine */
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), 0);
    c.f0 = 1000;
    CHECK_EQ_INT(mw_rt_config_finish(&c, msg, sizeof msg), -1);
    CHECK_EQ_INT(mw_cli_parse(7, argv_ok, &c, &cli, msg, sizeof msg), 0);
    CHECK_EQ_INT(c.period_us, 2000);
    CHECK_CLOSE(c.f0, 12.5, 0);
    CHECK_CLOSE(c.M, 0.1, 0);
    CHECK_EQ_INT(cli.dry_run, 1);
    CHECK_EQ_INT(mw_cli_parse(3, argv_bad, &c, &cli, msg, sizeof msg), -1);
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

int main(void)
{
    test_crc_and_frames();
    test_ini();
    test_config();
    test_hist();
    test_ring();
    test_safety();
    return check_report("test_rt_units");
}
