/* SPDX-License-Identifier: BSD-3-Clause */
/* test_rt_link.c: the byte-stream link of rt/link.h. COBS against the
 * published examples and the wire sizes; CRC-32 against its published check
 * values; every message's layout at hand-computed offsets, its round trip and
 * every reject reason; the streaming decoder on each kind of bad packet; and
 * resynchronisation after every single-byte drop, every inserted byte value at
 * every position and every single-bit flip of a frame in a stream, each
 * compared with a reference written here independently of rt/link.c: the
 * stream is cut at its zero bytes and each packet COBS-decoded whole, then
 * classified, so the decoder must count exactly the errors (and deliver
 * exactly the frames) that the reference finds. */
#include "check.h"
#include "frame.h"
#include "link.h"
#include "mwidth/errors.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- reference: whole-packet COBS decode and classification ------------ */

enum { R_EMPTY, R_MSG, R_COBS, R_OVERLONG, R_TYPE, R_LENGTH, R_CRC };

static size_t ref_len(uint8_t t)
{
    switch (t) {
    case 'M': case 'F': return 16;
    case 'H': return 8;
    case 'I': return 64;
    case 'P': return 296;
    case 'A': return 16;
    case 'C': case 'X': return 10;
    case 'T': return 36;
    case 'S': return 48;
    default: return 0;
    }
}

/* CRC-16/CCITT-FALSE written bytewise from its definition (poly 0x1021) */
static unsigned ref_crc16(const uint8_t *p, size_t n)
{
    unsigned crc = 0xFFFF, i, b;
    for (i = 0; i < n; i++)
        for (b = 0; b < 8; b++) {
            unsigned bit = ((p[i] >> (7 - b)) & 1u) ^ ((crc >> 15) & 1u);
            crc = ((crc << 1) & 0xFFFFu) ^ (bit ? 0x1021u : 0u);
        }
    return crc;
}

/* one packet (its bytes without the delimiter): what it is; *out gets the
 * decoded bytes of a message */
static int ref_packet(const uint8_t *p, size_t n, uint8_t *out, size_t *outlen)
{
    uint8_t dec[4096];
    size_t i = 0, o = 0, want;
    if (n == 0)
        return R_EMPTY;
    while (i < n) {
        unsigned code = p[i++], j;
        if (i + code - 1 > n)
            return o + (n - i) > MW_LINK_MAX_MSG ? R_OVERLONG : R_COBS;
        for (j = 1; j < code; j++)
            dec[o++] = p[i++];
        if (code != 0xFF && i < n)
            dec[o++] = 0;
    }
    if (o > MW_LINK_MAX_MSG)
        return R_OVERLONG;
    if (o == 0)
        return R_LENGTH;
    want = ref_len(dec[0]);
    if (want == 0)
        return R_TYPE;
    if (o != want)
        return R_LENGTH;
    if ((unsigned)(dec[o - 2] | dec[o - 1] << 8) != ref_crc16(dec, o - 2))
        return R_CRC;
    memcpy(out, dec, o);
    *outlen = o;
    return R_MSG;
}

typedef struct tally {
    long n[7];                /* per class */
    long seqs[64];            /* seq of the IN frames delivered */
    int nseq;
} tally;

/* the reference over a whole stream (a trailing partial packet is not counted) */
static void ref_stream(const uint8_t *s, size_t n, tally *t)
{
    size_t i, start = 0;
    memset(t, 0, sizeof *t);
    for (i = 0; i < n; i++) {
        if (s[i] != 0)
            continue;
        {
            uint8_t msg[4096];
            size_t len = 0;
            int k = ref_packet(s + start, i - start, msg, &len);
            t->n[k]++;
            if (k == R_MSG && msg[0] == 'M' && t->nseq < 64)
                t->seqs[t->nseq++] = msg[2] | msg[3] << 8;
        }
        start = i + 1;
    }
}

/* the decoder over the same stream, byte by byte, events tallied as above */
static void dec_stream(const uint8_t *s, size_t n, tally *t, mw_link_decoder *d)
{
    size_t i;
    memset(t, 0, sizeof *t);
    mw_link_decoder_init(d);
    for (i = 0; i < n; i++) {
        int ev = mw_link_push(d, s[i]);
        switch (ev) {
        case MW_LINK_EV_NONE: break;
        case MW_LINK_EV_MSG:
            t->n[R_MSG]++;
            if (d->msg[0] == 'M' && t->nseq < 64)
                t->seqs[t->nseq++] = d->msg[2] | d->msg[3] << 8;
            break;
        case MW_LINK_EV_COBS: t->n[R_COBS]++; break;
        case MW_LINK_EV_OVERLONG: t->n[R_OVERLONG]++; break;
        case MW_LINK_EV_TYPE: t->n[R_TYPE]++; break;
        case MW_LINK_EV_LENGTH: t->n[R_LENGTH]++; break;
        case MW_LINK_EV_CRC: t->n[R_CRC]++; break;
        default: CHECK(0);
        }
    }
    t->n[R_EMPTY] = (long)d->c.empty;
}

/* ---- COBS ------------------------------------------------------------ */

static void check_cobs(const uint8_t *in, size_t n, const uint8_t *want, size_t wn, const char *name)
{
    uint8_t out[600];
    mw_link_decoder d;
    size_t got = mw_link_cobs_encode(in, n, out, sizeof out), i;
    int ev = MW_LINK_EV_NONE, same = got == wn && memcmp(out, want, wn) == 0;
    CHECK(same);
    if (!same)
        fprintf(stderr, "cobs %s: %zu bytes, want %zu\n", name, got, wn);
    CHECK(got <= MW_LINK_WIRE_LEN(n));
    /* the decoder gives the bytes back (as a packet: its class does not matter here) */
    mw_link_decoder_init(&d);
    for (i = 0; i + 1 < got; i++)
        CHECK_EQ_INT(mw_link_push(&d, out[i]), MW_LINK_EV_NONE);
    ev = mw_link_push(&d, 0);
    CHECK(ev != MW_LINK_EV_COBS && ev != MW_LINK_EV_OVERLONG);
    CHECK_EQ_INT(d.len, 0);        /* restarted */
    CHECK(memcmp(d.msg, in, n) == 0);   /* decoded in place */
}

static void test_cobs(void)
{
    /* the examples of Cheshire & Baker's COBS as commonly tabulated */
    static const uint8_t a[] = {0x00}, aw[] = {0x01, 0x01, 0x00};
    static const uint8_t b[] = {0x00, 0x00}, bw[] = {0x01, 0x01, 0x01, 0x00};
    static const uint8_t c[] = {0x00, 0x11, 0x00}, cw[] = {0x01, 0x02, 0x11, 0x01, 0x00};
    static const uint8_t e[] = {0x11, 0x22, 0x00, 0x33}, ew[] = {0x03, 0x11, 0x22, 0x02, 0x33, 0x00};
    static const uint8_t f[] = {0x11, 0x22, 0x33, 0x44}, fw[] = {0x05, 0x11, 0x22, 0x33, 0x44, 0x00};
    static const uint8_t g[] = {0x11, 0x00, 0x00, 0x00}, gw[] = {0x02, 0x11, 0x01, 0x01, 0x01, 0x00};
    uint8_t in[300], want[300], out[8];
    int i;
    check_cobs(a, 1, aw, 3, "00");
    check_cobs(b, 2, bw, 4, "00 00");
    check_cobs(c, 3, cw, 5, "00 11 00");
    check_cobs(e, 4, ew, 6, "11 22 00 33");
    check_cobs(f, 4, fw, 6, "11 22 33 44");
    check_cobs(g, 4, gw, 6, "11 00 00 00");
    /* 01..FE (254 bytes): FF 01..FE 00 */
    for (i = 0; i < 254; i++) in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF; memcpy(want + 1, in, 254); want[255] = 0;
    check_cobs(in, 254, want, 256, "01..FE");
    /* 00 01..FE (255 bytes): 01 FF 01..FE 00 */
    in[0] = 0; for (i = 1; i < 255; i++) in[i] = (uint8_t)i;
    want[0] = 0x01; want[1] = 0xFF; memcpy(want + 2, in + 1, 254); want[256] = 0;
    check_cobs(in, 255, want, 257, "00 01..FE");
    /* 01..FF (255 bytes): FF 01..FE 02 FF 00 */
    for (i = 0; i < 255; i++) in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF; memcpy(want + 1, in, 254); want[255] = 0x02; want[256] = 0xFF; want[257] = 0;
    check_cobs(in, 255, want, 258, "01..FF");
    /* 02..FF 00 (255 bytes): FF 02..FF 01 01 00 */
    for (i = 0; i < 254; i++) in[i] = (uint8_t)(i + 2);
    in[254] = 0;
    want[0] = 0xFF; memcpy(want + 1, in, 254); want[255] = 0x01; want[256] = 0x01; want[257] = 0;
    check_cobs(in, 255, want, 258, "02..FF 00");
    /* 03..FF 00 01 (255 bytes): FE 03..FF 02 01 00 */
    for (i = 0; i < 253; i++) in[i] = (uint8_t)(i + 3);
    in[253] = 0; in[254] = 1;
    want[0] = 0xFE; memcpy(want + 1, in, 253); want[254] = 0x02; want[255] = 0x01; want[256] = 0;
    check_cobs(in, 255, want, 257, "03..FF 00 01");
    /* the sizes: a 16-byte frame is 18 bytes on the wire, the largest message fits MW_LINK_MAX_WIRE */
    CHECK_EQ_INT(MW_LINK_WIRE_LEN(16), 18);
    CHECK_EQ_INT(MW_LINK_WIRE_LEN(254), 256);
    CHECK_EQ_INT(MW_LINK_WIRE_LEN(255), 258);
    CHECK_EQ_INT(MW_LINK_MAX_WIRE, 299);
    /* refusals: empty input, no room */
    CHECK_EQ_INT(mw_link_cobs_encode(in, 0, out, sizeof out), 0);
    CHECK_EQ_INT(mw_link_cobs_encode(f, 4, out, 5), 0);
    CHECK_EQ_INT(mw_link_cobs_encode(f, 4, out, 6), 6);
}

/* ---- CRCs and messages ------------------------------------------------ */

static uint64_t le(const uint8_t *p, int n)
{
    uint64_t v = 0;
    while (n--)
        v = v << 8 | p[n];
    return v;
}

/* the message's CRC-16 at its end, by the reference */
static int sealed(const uint8_t *buf, size_t len)
{
    return le(buf + len - 2, 2) == ref_crc16(buf, len - 2);
}

static void test_crcs(void)
{
    const uint8_t check[] = "123456789";
    const char fox[] = "The quick brown fox jumps over the lazy dog";
    CHECK(mw_link_crc32(check, 9) == 0xCBF43926u);          /* the published check value */
    CHECK(mw_link_crc32((const uint8_t *)fox, strlen(fox)) == 0x414FA339u);
    CHECK(mw_link_crc32(check, 0) == 0);
    CHECK_EQ_INT(ref_crc16(check, 9), 0x29B1);              /* the reference agrees with frame.h */
    CHECK_EQ_INT(mw_crc16(check, 9), 0x29B1);
}

/* the generic reject reasons of a message of length len and type t: short,
 * long, another type, another version, a flipped CRC bit */
typedef int (*parse_fn)(const uint8_t *, size_t, void *, int *);

static void check_rejects(uint8_t *buf, size_t len, parse_fn parse, void *m, int frozen_version)
{
    uint8_t copy[MW_LINK_MAX_MSG + 1];
    int why = -1;
    CHECK_EQ_INT(parse(buf, len, m, &why), MW_OK);
    CHECK_EQ_INT(why, MW_FRAME_OK);
    CHECK_EQ_INT(parse(buf, len - 1, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_SHORT);
    CHECK_EQ_INT(parse(NULL, 0, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_SHORT);
    memcpy(copy, buf, len);
    copy[len] = 0;
    CHECK_EQ_INT(parse(copy, len + 1, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_LONG);
    copy[0] = 'Z';
    CHECK_EQ_INT(parse(copy, len, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_MAGIC);
    memcpy(copy, buf, len);
    copy[1] = 2;
    {
        unsigned crc = ref_crc16(copy, len - 2);
        copy[len - 2] = (uint8_t)crc;
        copy[len - 1] = (uint8_t)(crc >> 8);
    }
    if (frozen_version) {
        CHECK_EQ_INT(parse(copy, len, m, &why), MW_OK);     /* IDENT: any version parses */
    } else {
        CHECK_EQ_INT(parse(copy, len, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_VERSION_BAD);
    }
    memcpy(copy, buf, len);
    copy[len / 2] ^= 0x08;
    CHECK_EQ_INT(parse(copy, len, m, &why), MW_EPROTO); CHECK_EQ_INT(why, MW_FRAME_CRC);
}

/* set a reserved byte, re-seal, expect RESERVED */
static void check_reserved(const uint8_t *buf, size_t len, size_t at, parse_fn parse, void *m)
{
    uint8_t copy[MW_LINK_MAX_MSG];
    unsigned crc;
    int why = -1;
    memcpy(copy, buf, len);
    copy[at] = 1;
    crc = ref_crc16(copy, len - 2);
    copy[len - 2] = (uint8_t)crc;
    copy[len - 1] = (uint8_t)(crc >> 8);
    CHECK_EQ_INT(parse(copy, len, m, &why), MW_EPROTO);
    CHECK_EQ_INT(why, MW_FRAME_RESERVED);
}

static int p_hello(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_hello(b, n, m, w); }
static int p_ident(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_ident(b, n, m, w); }
static int p_param(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_param(b, n, m, w); }
static int p_ack(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_ack(b, n, m, w); }
static int p_mode(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_mode(b, n, m, w); }
static int p_telem(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_telem(b, n, m, w); }
static int p_test(const uint8_t *b, size_t n, void *m, int *w) { return mw_link_parse_test(b, n, m, w); }

static void test_hello_ident(void)
{
    uint8_t buf[MW_LINK_IDENT_LEN];
    mw_link_hello h = {0xA55A}, hg;
    mw_link_ident id, ig;
    mw_link_encode_hello(&h, buf);
    /* 'H', version 1, nonce 5A A5, reserved 00 00, CRC */
    CHECK_EQ_INT(buf[0], 0x48); CHECK_EQ_INT(buf[1], 1);
    CHECK_EQ_INT(buf[2], 0x5A); CHECK_EQ_INT(buf[3], 0xA5);
    CHECK_EQ_INT(buf[4], 0); CHECK_EQ_INT(buf[5], 0);
    CHECK(sealed(buf, MW_LINK_HELLO_LEN));
    check_rejects(buf, MW_LINK_HELLO_LEN, p_hello, &hg, 0);
    CHECK_EQ_INT(mw_link_parse_hello(buf, MW_LINK_HELLO_LEN, &hg, NULL), MW_OK);
    CHECK_EQ_INT(hg.nonce, 0xA55A);
    check_reserved(buf, MW_LINK_HELLO_LEN, 4, p_hello, &hg);

    memset(&id, 0, sizeof id);
    id.version = MW_LINK_VERSION;
    id.nonce = 0x1234;
    id.period_us = 1000;
    id.law_period_us = 100;
    id.delta_m = 1.0;                 /* binary64 1.0 = 3FF0000000000000 */
    id.force_scale_un = 1;
    id.watchdog_us = 20000;           /* 0x4E20 */
    id.caps = MW_LINK_CAP_LAW | MW_LINK_CAP_VIRTUAL;
    id.build_id = 0xDEADBEEFu;
    strcpy(id.fw_version, "mwfw 0.1.0");
    mw_link_encode_ident(&id, buf);
    CHECK_EQ_INT(buf[0], 0x49); CHECK_EQ_INT(buf[1], 1);
    CHECK_EQ_INT(le(buf + 2, 2), 0x1234);
    CHECK_EQ_INT(le(buf + 4, 4), 1000);
    CHECK_EQ_INT(le(buf + 8, 4), 100);
    CHECK(le(buf + 12, 8) == 0x3FF0000000000000ull);
    CHECK_EQ_INT(le(buf + 20, 4), 1);
    CHECK_EQ_INT(buf[24], 0x20); CHECK_EQ_INT(buf[25], 0x4E);
    CHECK_EQ_INT(le(buf + 28, 4), 3);
    CHECK(le(buf + 32, 4) == 0xDEADBEEFu);
    CHECK(memcmp(buf + 36, "mwfw 0.1.0\0\0\0\0\0\0\0\0\0\0\0\0\0\0", 24) == 0);
    CHECK(sealed(buf, MW_LINK_IDENT_LEN));
    check_rejects(buf, MW_LINK_IDENT_LEN, p_ident, &ig, 1);
    memset(&ig, 0x55, sizeof ig);
    CHECK_EQ_INT(mw_link_parse_ident(buf, MW_LINK_IDENT_LEN, &ig, NULL), MW_OK);
    CHECK_EQ_INT(ig.version, 1); CHECK_EQ_INT(ig.nonce, 0x1234);
    CHECK_EQ_INT(ig.period_us, 1000); CHECK_EQ_INT(ig.law_period_us, 100);
    CHECK(ig.delta_m == 1.0); CHECK_EQ_INT(ig.force_scale_un, 1); CHECK_EQ_INT(ig.watchdog_us, 20000);
    CHECK_EQ_INT(ig.caps, 3); CHECK(ig.build_id == 0xDEADBEEFu);
    CHECK(strcmp(ig.fw_version, "mwfw 0.1.0") == 0);
    check_reserved(buf, MW_LINK_IDENT_LEN, 60, p_ident, &ig);
    check_reserved(buf, MW_LINK_IDENT_LEN, 50, p_ident, &ig);    /* a byte after the text's NUL */
    /* a version-2 device still identifies itself: the host can say which version it speaks */
    buf[1] = 2;
    {
        unsigned crc = ref_crc16(buf, 62);
        buf[62] = (uint8_t)crc; buf[63] = (uint8_t)(crc >> 8);
    }
    CHECK_EQ_INT(mw_link_parse_ident(buf, MW_LINK_IDENT_LEN, &ig, NULL), MW_OK);
    CHECK_EQ_INT(ig.version, 2);
    /* 24 characters, no NUL: kept whole, terminated in the struct */
    memcpy(id.fw_version, "abcdefghijklmnopqrstuvwx", 25);
    mw_link_encode_ident(&id, buf);
    CHECK_EQ_INT(mw_link_parse_ident(buf, MW_LINK_IDENT_LEN, &ig, NULL), MW_OK);
    CHECK(strcmp(ig.fw_version, "abcdefghijklmnopqrstuvwx") == 0);
    /* a negative binary64: -52.5e-6 keeps every bit */
    id.delta_m = -52.5e-6;
    mw_link_encode_ident(&id, buf);
    CHECK_EQ_INT(mw_link_parse_ident(buf, MW_LINK_IDENT_LEN, &ig, NULL), MW_OK);
    CHECK(memcmp(&ig.delta_m, &id.delta_m, sizeof(double)) == 0);
    CHECK_EQ_INT(buf[19], 0xBF);      /* sign and exponent high byte of a negative number < 1 */
}

static void test_param(void)
{
    uint8_t buf[MW_LINK_PARAM_LEN];
    mw_link_param p, g;
    int i, j;
    memset(&p, 0, sizeof p);
    p.set_id = 7;
    p.filter_kind = 3;
    p.filter_order = 4;
    p.renderer = 1;
    p.n_sections = 2;
    p.T_us = 100;
    p.M = 1.0;                        /* 00 00 00 00 00 00 F0 3F */
    p.f0 = 0.0;
    p.K = 2.0;                        /* 40 00 .. */
    p.B = -0.5;                       /* BF E0 00 .. */
    p.Mp = 0.25;
    p.Kc = 1000.0;
    p.Bc = 3.0;
    p.F_max = 10.0;
    p.x_min = -0.05;
    p.x_max = 0.05;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 6; j++)
            p.sos[i][j] = i < 2 ? (double)(6 * i + j + 1) / 64.0 : 0.0;
    mw_link_encode_param(&p, buf);
    CHECK_EQ_INT(buf[0], 0x50); CHECK_EQ_INT(buf[1], 1);
    CHECK_EQ_INT(le(buf + 2, 2), 7);
    CHECK_EQ_INT(buf[4], 3); CHECK_EQ_INT(buf[5], 4); CHECK_EQ_INT(buf[6], 1); CHECK_EQ_INT(buf[7], 2);
    CHECK_EQ_INT(le(buf + 8, 4), 100);
    CHECK_EQ_INT(le(buf + 12, 4), 0);
    CHECK(le(buf + 16, 8) == 0x3FF0000000000000ull);    /* M */
    CHECK(le(buf + 24, 8) == 0);                        /* f0 */
    CHECK(le(buf + 32, 8) == 0x4000000000000000ull);    /* K = 2 */
    CHECK(le(buf + 40, 8) == 0xBFE0000000000000ull);    /* B = -0.5 */
    CHECK(le(buf + 48, 8) == 0x3FD0000000000000ull);    /* Mp = 0.25 */
    CHECK(le(buf + 56, 8) == 0x408F400000000000ull);    /* Kc = 1000 */
    CHECK(le(buf + 64, 8) == 0x4008000000000000ull);    /* Bc = 3 */
    CHECK(le(buf + 72, 8) == 0x4024000000000000ull);    /* F_max = 10 */
    CHECK(le(buf + 96, 8) == 0x3F90000000000000ull);    /* sos[0][0] = 1/64 */
    CHECK(le(buf + 96 + 8 * 11, 8) == 0x3FC8000000000000ull);   /* sos[1][5] = 12/64 = 0.1875 */
    CHECK(le(buf + 96 + 8 * 12, 8) == 0);               /* sos[2][0] */
    /* the set's own CRC-32 covers bytes 2..287, the message CRC-16 everything before it */
    CHECK(le(buf + 288, 4) == mw_link_crc32(buf + 2, 286));
    CHECK(p.set_crc == le(buf + 288, 4));
    CHECK_EQ_INT(le(buf + 292, 2), 0);
    CHECK(sealed(buf, MW_LINK_PARAM_LEN));
    check_rejects(buf, MW_LINK_PARAM_LEN, p_param, &g, 0);
    memset(&g, 0x55, sizeof g);
    CHECK_EQ_INT(mw_link_parse_param(buf, MW_LINK_PARAM_LEN, &g, NULL), MW_OK);
    CHECK(memcmp(&g.M, &p.M, offsetof(mw_link_param, sos) + sizeof p.sos - offsetof(mw_link_param, M)) == 0);
    CHECK(g.set_crc == p.set_crc);
    CHECK_EQ_INT(g.set_id, 7); CHECK_EQ_INT(g.filter_kind, 3); CHECK_EQ_INT(g.filter_order, 4);
    CHECK_EQ_INT(g.renderer, 1); CHECK_EQ_INT(g.n_sections, 2); CHECK_EQ_INT(g.T_us, 100);
    CHECK(mw_link_param_crc_ok(&g));
    check_reserved(buf, MW_LINK_PARAM_LEN, 12, p_param, &g);
    check_reserved(buf, MW_LINK_PARAM_LEN, 292, p_param, &g);
    /* the device's own check: a set whose content does not match its set_crc
     * (bytes changed and the message CRC recomputed, as a buggy host would) */
    buf[20] ^= 0x01;
    {
        unsigned crc = ref_crc16(buf, 294);
        buf[294] = (uint8_t)crc; buf[295] = (uint8_t)(crc >> 8);
    }
    CHECK_EQ_INT(mw_link_parse_param(buf, MW_LINK_PARAM_LEN, &g, NULL), MW_OK);
    CHECK(!mw_link_param_crc_ok(&g));
    g.set_crc ^= 1u;
    CHECK(!mw_link_param_crc_ok(&g));
}

static void test_small_messages(void)
{
    uint8_t buf[64];
    mw_link_ack a = {0x0102, 'P', MW_LINK_NACK_RANGE, 16, 0xCAFEF00Du}, ag;
    mw_link_mode m = {9, MW_LINK_MODE_LAW, 10}, mg;
    mw_link_telem t = {0xFFFF, 0x01020304u, 0xFFFFFFFFu, -1, -2000000, MW_IN_AMP_ENABLED | MW_IN_ESTOP, 10,
                       1, -40, 300, 0xABCD}, tg;
    mw_link_test x = {MW_LINK_TEST_HANG, MW_LINK_TEST_KEY}, xg;

    mw_link_encode_ack(&a, buf);
    CHECK_EQ_INT(buf[0], 0x41); CHECK_EQ_INT(le(buf + 2, 2), 0x0102); CHECK_EQ_INT(buf[4], 'P');
    CHECK_EQ_INT(buf[5], 2); CHECK_EQ_INT(le(buf + 6, 2), 16); CHECK(le(buf + 8, 4) == 0xCAFEF00Du);
    CHECK(sealed(buf, MW_LINK_ACK_LEN));
    check_rejects(buf, MW_LINK_ACK_LEN, p_ack, &ag, 0);
    CHECK_EQ_INT(mw_link_parse_ack(buf, MW_LINK_ACK_LEN, &ag, NULL), MW_OK);
    CHECK(ag.id == a.id && ag.what == a.what && ag.result == a.result && ag.detail == a.detail &&
          ag.set_crc == a.set_crc);
    check_reserved(buf, MW_LINK_ACK_LEN, 12, p_ack, &ag);

    mw_link_encode_mode(&m, buf);
    CHECK_EQ_INT(buf[0], 0x43); CHECK_EQ_INT(le(buf + 2, 2), 9); CHECK_EQ_INT(buf[4], 1); CHECK_EQ_INT(buf[5], 10);
    CHECK(sealed(buf, MW_LINK_MODE_LEN));
    check_rejects(buf, MW_LINK_MODE_LEN, p_mode, &mg, 0);
    CHECK_EQ_INT(mw_link_parse_mode(buf, MW_LINK_MODE_LEN, &mg, NULL), MW_OK);
    CHECK(mg.set_id == 9 && mg.mode == 1 && mg.decim == 10);
    check_reserved(buf, MW_LINK_MODE_LEN, 7, p_mode, &mg);

    mw_link_encode_telem(&t, buf);
    CHECK_EQ_INT(buf[0], 0x54);
    CHECK_EQ_INT(le(buf + 2, 2), 0xFFFF);
    CHECK(le(buf + 4, 4) == 0x01020304u);
    CHECK(le(buf + 8, 4) == 0xFFFFFFFFu);
    CHECK(le(buf + 12, 4) == 0xFFFFFFFFu);          /* -1 */
    CHECK(le(buf + 16, 4) == 0xFFE17B80u);          /* -2000000 = -0x1E8480 */
    CHECK_EQ_INT(le(buf + 20, 2), 3);
    CHECK_EQ_INT(buf[22], 10); CHECK_EQ_INT(buf[23], 1);
    CHECK(le(buf + 24, 4) == 0xFFFFFFD8u);          /* -40 */
    CHECK_EQ_INT(le(buf + 28, 4), 300);
    CHECK_EQ_INT(le(buf + 32, 2), 0xABCD);
    CHECK(sealed(buf, MW_LINK_TELEM_LEN));
    check_rejects(buf, MW_LINK_TELEM_LEN, p_telem, &tg, 0);
    CHECK_EQ_INT(mw_link_parse_telem(buf, MW_LINK_TELEM_LEN, &tg, NULL), MW_OK);
    CHECK(tg.seq == t.seq && tg.k == t.k && tg.t_us == t.t_us && tg.counts == -1 && tg.force_un == -2000000 &&
          tg.status == t.status && tg.decim == 10 && tg.law_status == 1 && tg.counts_min == -40 &&
          tg.counts_max == 300 && tg.out_seq == 0xABCD);
    {
        /* STATS: every counter, the watchdog trip's latency in the last u16 */
        mw_link_stats st = {0x12, 7, 1000000000u, 3, 4, 5, 6, 8, 9, 1, 6000, 250}, sg;
        mw_link_encode_stats(&st, buf);
        CHECK_EQ_INT(buf[0], 0x53);
        CHECK_EQ_INT(le(buf + 36, 4), 1);
        CHECK_EQ_INT(le(buf + 44, 2), 250);
        CHECK(sealed(buf, MW_LINK_STATS_LEN));
        CHECK_EQ_INT(mw_link_parse_stats(buf, MW_LINK_STATS_LEN, &sg, NULL), MW_OK);
        CHECK(sg.faults == 0x12 && sg.periods == 7 && sg.cycle_hz == 1000000000u && sg.wd_trips == 1 &&
              sg.stack_free == 6000 && sg.wd_periods == 250);
    }

    mw_link_encode_test(&x, buf);
    CHECK_EQ_INT(buf[0], 0x58); CHECK_EQ_INT(le(buf + 2, 2), 1);
    CHECK(memcmp(buf + 4, "HANG", 4) == 0);
    CHECK(sealed(buf, MW_LINK_TEST_LEN));
    check_rejects(buf, MW_LINK_TEST_LEN, p_test, &xg, 0);
    CHECK_EQ_INT(mw_link_parse_test(buf, MW_LINK_TEST_LEN, &xg, NULL), MW_OK);
    CHECK(xg.command == 1 && xg.key == MW_LINK_TEST_KEY);

    /* sizes of every type; texts never NULL */
    CHECK_EQ_INT(mw_link_msg_len('M'), 16); CHECK_EQ_INT(mw_link_msg_len('F'), 16);
    CHECK_EQ_INT(mw_link_msg_len('Z'), 0); CHECK_EQ_INT(mw_link_msg_len(0), 0);
    CHECK(strcmp(mw_link_nack_str(MW_LINK_NACK_PERIOD), "parameter set analysed at another period") == 0);
    CHECK(strcmp(mw_link_nack_str(99), "unknown reason") == 0);
    CHECK(strcmp(mw_link_event_str(MW_LINK_EV_CRC), "CRC mismatch") == 0);
    CHECK(strcmp(mw_link_event_str(42), "unknown link event") == 0);
}

/* ---- the decoder: each kind of bad packet ------------------------------ */

/* pushes a wire image; returns the last non-NONE event (or NONE) and counts them */
static int push_all(mw_link_decoder *d, const uint8_t *w, size_t n, int *events)
{
    size_t i;
    int last = MW_LINK_EV_NONE;
    *events = 0;
    for (i = 0; i < n; i++) {
        int ev = mw_link_push(d, w[i]);
        if (ev != MW_LINK_EV_NONE) {
            last = ev;
            ++*events;
        }
    }
    return last;
}

static size_t wire_in(uint16_t seq, uint8_t *w)
{
    mw_frame_in f;
    uint8_t m[MW_FRAME_LEN];
    f.seq = seq;
    f.counts = 1000 + seq;
    f.t_us = 1000u * seq;
    f.status = 0;
    mw_frame_encode_in(&f, m);
    return mw_link_cobs_encode(m, MW_FRAME_LEN, w, 32);
}

static void test_decoder_kinds(void)
{
    mw_link_decoder d;
    uint8_t w[1200], m[MW_LINK_MAX_MSG + 1];
    size_t n, i, used;
    int ev, events;

    mw_link_decoder_init(&d);
    /* a good frame: one message, the 16 bytes back */
    n = wire_in(5, w);
    CHECK_EQ_INT(n, 18);
    CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_MSG);
    CHECK_EQ_INT(events, 1);
    CHECK_EQ_INT(d.msg_len, 16);
    CHECK_EQ_INT(d.msg[0], 'M'); CHECK_EQ_INT(le(d.msg + 2, 2), 5);
    CHECK_EQ_INT(d.c.msgs, 1);
    /* empty packets: no error */
    CHECK_EQ_INT(push_all(&d, (const uint8_t *)"\0\0\0", 3, &events), MW_LINK_EV_NONE);
    CHECK_EQ_INT(d.c.empty, 3);
    /* bad COBS: code 05 promises 4 bytes, the delimiter comes after 2 */
    CHECK_EQ_INT(push_all(&d, (const uint8_t *)"\x05\x11\x22\0", 4, &events), MW_LINK_EV_COBS);
    CHECK_EQ_INT(d.c.cobs, 1);
    /* a lone code byte 01: a packet that decodes to nothing */
    CHECK_EQ_INT(push_all(&d, (const uint8_t *)"\x01\0", 2, &events), MW_LINK_EV_LENGTH);
    CHECK_EQ_INT(d.c.length, 1);
    /* unknown type 'Z' */
    memset(m, 0x33, 16);
    m[0] = 'Z';
    n = mw_link_cobs_encode(m, 16, w, sizeof w);
    CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_TYPE);
    CHECK_EQ_INT(d.c.type, 1);
    /* an IN frame one byte short (CRC over its 13 bytes made right: still the length) */
    n = wire_in(6, w);
    {
        uint8_t f[16];
        mw_frame_in fi = {6, 1, 2, 0};
        unsigned crc;
        mw_frame_encode_in(&fi, f);
        crc = ref_crc16(f, 13);
        f[13] = (uint8_t)crc; f[14] = (uint8_t)(crc >> 8);
        n = mw_link_cobs_encode(f, 15, w, sizeof w);
    }
    CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_LENGTH);
    CHECK_EQ_INT(d.c.length, 2);
    /* CRC: one flipped bit in counts, structure intact */
    {
        uint8_t f[16];
        mw_frame_in fi = {7, 0x01010101, 0x02020202u, 0};
        mw_frame_encode_in(&fi, f);
        f[5] ^= 0x10;
        n = mw_link_cobs_encode(f, 16, w, sizeof w);
    }
    CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_CRC);
    CHECK_EQ_INT(d.c.crc, 1);
    /* overlong: 1000 non-zero bytes, reported once, then a good frame */
    memset(w, 0x07, 1000);
    CHECK_EQ_INT(push_all(&d, w, 1000, &events), MW_LINK_EV_OVERLONG);
    CHECK_EQ_INT(events, 1);
    CHECK_EQ_INT(push_all(&d, (const uint8_t *)"\0", 1, &events), MW_LINK_EV_NONE);
    CHECK_EQ_INT(d.c.overlong, 1);
    n = wire_in(8, w);
    CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_MSG);
    CHECK_EQ_INT(le(d.msg + 2, 2), 8);
    /* the largest message passes whole; one byte more is overlong */
    {
        mw_link_param p;
        memset(&p, 0, sizeof p);
        p.set_id = 1;
        p.M = 0.5;
        mw_link_encode_param(&p, m);
        n = mw_link_cobs_encode(m, MW_LINK_PARAM_LEN, w, sizeof w);
        CHECK(n <= MW_LINK_MAX_WIRE);
        CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_MSG);
        CHECK_EQ_INT(d.msg_len, MW_LINK_PARAM_LEN);
        CHECK(memcmp(d.msg, m, MW_LINK_PARAM_LEN) == 0);
        m[MW_LINK_PARAM_LEN] = 0x44;
        n = mw_link_cobs_encode(m, MW_LINK_PARAM_LEN + 1, w, sizeof w);
        CHECK_EQ_INT(push_all(&d, w, n, &events), MW_LINK_EV_OVERLONG);
        CHECK_EQ_INT(events, 1);
        CHECK_EQ_INT(d.c.overlong, 2);
    }
    /* every message and every error counted once */
    CHECK_EQ_INT(d.c.msgs, 3);
    CHECK_EQ_INT(mw_link_errors(&d.c), 1 + 2 + 1 + 1 + 2);
    /* mw_link_feed stops at each event and resumes */
    mw_link_decoder_init(&d);
    n = wire_in(1, w);
    n += wire_in(2, w + n);
    memcpy(w + n, "\x05\x11\0", 3);
    n += 3;
    n += wire_in(3, w + n);
    used = mw_link_feed(&d, w, n, &ev);
    CHECK_EQ_INT(used, 18); CHECK_EQ_INT(ev, MW_LINK_EV_MSG); CHECK_EQ_INT(le(d.msg + 2, 2), 1);
    i = used;
    used = mw_link_feed(&d, w + i, n - i, &ev);
    CHECK_EQ_INT(used, 18); CHECK_EQ_INT(ev, MW_LINK_EV_MSG); CHECK_EQ_INT(le(d.msg + 2, 2), 2);
    i += used;
    used = mw_link_feed(&d, w + i, n - i, &ev);
    CHECK_EQ_INT(used, 3); CHECK_EQ_INT(ev, MW_LINK_EV_COBS);
    i += used;
    used = mw_link_feed(&d, w + i, n - i, &ev);
    CHECK_EQ_INT(used, 18); CHECK_EQ_INT(ev, MW_LINK_EV_MSG); CHECK_EQ_INT(le(d.msg + 2, 2), 3);
    i += used;
    used = mw_link_feed(&d, w + i, n - i, &ev);
    CHECK_EQ_INT(used, 0); CHECK_EQ_INT(ev, MW_LINK_EV_NONE);
    CHECK_EQ_INT(d.c.bytes, n);
}

/* ---- resynchronisation: every single-byte error in a stream ------------ */

#define NFR 6      /* frames 1..6; the error hits frame 3 */

static size_t stream(uint8_t *s)
{
    size_t n = 0;
    int k;
    s[n++] = 0;                      /* the leading delimiter a sender may send */
    for (k = 1; k <= NFR; k++)
        n += wire_in((uint16_t)(0x0100 * k + 0x20 + k), s + n);   /* seqs with zero-free and zero bytes */
    return n;
}

static int same_tally(const tally *a, const tally *b)
{
    return memcmp(a->n, b->n, sizeof a->n) == 0 && a->nseq == b->nseq &&
           memcmp(a->seqs, b->seqs, sizeof a->seqs[0] * (size_t)a->nseq) == 0;
}

/* frames 1, 2 and 4.. 6 always survive an error in frame 3 (the delimiter of
 * frame 3 lost can take frame 4 with it) */
static int survivors_ok(const tally *t, int may_lose_4)
{
    int i, have[NFR + 1] = {0};
    for (i = 0; i < t->nseq; i++) {
        int k = (int)((t->seqs[i] >> 8) & 0xFF);
        if (k >= 1 && k <= NFR)
            have[k]++;
    }
    return have[1] == 1 && have[2] == 1 && have[5] == 1 && have[6] == 1 && (have[4] == 1 || may_lose_4) &&
           have[3] <= 1;
}

static void test_resync(void)
{
    uint8_t s[256], e[260];
    size_t n = stream(s), f3 = 1 + 2 * 18, pos, j;  /* frame 3's wire bytes: [f3, f3 + 18) */
    tally ref, got;
    mw_link_decoder d;
    long drops = 0, inserts = 0, flips = 0, bad = 0, worst_err = 0, errs_total = 0;
    int v, bit;

    /* the clean stream: 6 frames, the leading empty packet */
    ref_stream(s, n, &ref);
    dec_stream(s, n, &got, &d);
    CHECK(same_tally(&ref, &got));
    CHECK_EQ_INT(got.n[R_MSG], NFR);
    CHECK_EQ_INT(got.n[R_EMPTY], 1);
    CHECK_EQ_INT(mw_link_errors(&d.c), 0);

    /* drop each byte of frame 3 (its delimiter included) */
    for (pos = f3; pos < f3 + 18; pos++) {
        long errs;
        memcpy(e, s, pos);
        memcpy(e + pos, s + pos + 1, n - pos - 1);
        ref_stream(e, n - 1, &ref);
        dec_stream(e, n - 1, &got, &d);
        errs = (long)mw_link_errors(&d.c);
        if (!same_tally(&ref, &got) || !survivors_ok(&got, pos == f3 + 17) || errs != 1 ||
            got.n[R_MSG] != NFR - (pos == f3 + 17 ? 2 : 1)) {
            bad++;
            fprintf(stderr, "drop at %zu: %ld errors, %ld messages\n", pos - f3, errs, got.n[R_MSG]);
        }
        errs_total += errs;
        drops++;
    }
    /* insert every byte value before each byte of frame 3 and after its delimiter */
    for (pos = f3; pos <= f3 + 18; pos++)
        for (v = 0; v < 256; v++) {
            long errs;
            memcpy(e, s, pos);
            e[pos] = (uint8_t)v;
            memcpy(e + pos + 1, s + pos, n - pos);
            ref_stream(e, n + 1, &ref);
            dec_stream(e, n + 1, &got, &d);
            errs = (long)mw_link_errors(&d.c);
            /* at most two bad packets, at most frame 3 lost (or, a byte glued
             * to frame 4's start, frame 4) */
            if (!same_tally(&ref, &got) || errs > 2 || got.n[R_MSG] < NFR - 1 ||
                !survivors_ok(&got, pos == f3 + 18)) {
                bad++;
                fprintf(stderr, "insert %02x at %zu: %ld errors, %ld messages\n", v, pos - f3, errs,
                        got.n[R_MSG]);
            }
            if (errs > worst_err)
                worst_err = errs;
            inserts++;
        }
    /* flip every bit of frame 3 */
    for (pos = f3; pos < f3 + 18; pos++)
        for (bit = 0; bit < 8; bit++) {
            long errs;
            memcpy(e, s, n);
            e[pos] ^= (uint8_t)(1u << bit);
            ref_stream(e, n, &ref);
            dec_stream(e, n, &got, &d);
            errs = (long)mw_link_errors(&d.c);
            if (!same_tally(&ref, &got) || errs < 1 || errs > 2 || !survivors_ok(&got, pos == f3 + 17)) {
                bad++;
                fprintf(stderr, "flip bit %d at %zu: %ld errors, %ld messages\n", bit, pos - f3, errs,
                        got.n[R_MSG]);
            }
            /* never a corrupted frame delivered as good: frame 3 is either lost or untouched */
            for (j = 0; j < (size_t)got.nseq; j++)
                if (((got.seqs[j] >> 8) & 0xFF) == 3 && got.seqs[j] != 0x0323)
                    bad++;
            flips++;
        }
    CHECK_EQ_INT(bad, 0);
    CHECK_EQ_INT(drops, 18);
    CHECK_EQ_INT(inserts, 19 * 256);
    CHECK_EQ_INT(flips, 144);
    CHECK_EQ_INT(errs_total, 18);     /* one error per dropped byte, exactly */
    CHECK(worst_err == 2);            /* an inserted 0x00 inside a frame cuts it into two bad packets */
    printf("link resync: %ld drops, %ld inserts, %ld bit flips in frame 3 of 6: every case as the reference\n",
           drops, inserts, flips);
}

/* one inserted 0x00 inside a frame: two bad packets, counted as two; an
 * inserted 0x00 between two frames: an empty packet, no error */
static void test_inserted_zero(void)
{
    uint8_t s[256], e[260];
    size_t n = stream(s), f3 = 1 + 2 * 18;
    mw_link_decoder d;
    tally got;
    memcpy(e, s, f3 + 5);
    e[f3 + 5] = 0;
    memcpy(e + f3 + 6, s + f3 + 5, n - f3 - 5);
    dec_stream(e, n + 1, &got, &d);
    CHECK_EQ_INT(mw_link_errors(&d.c), 2);
    CHECK_EQ_INT(got.n[R_MSG], NFR - 1);
    memcpy(e, s, f3);
    e[f3] = 0;
    memcpy(e + f3 + 1, s + f3, n - f3);
    dec_stream(e, n + 1, &got, &d);
    CHECK_EQ_INT(mw_link_errors(&d.c), 0);
    CHECK_EQ_INT(got.n[R_MSG], NFR);
    CHECK_EQ_INT(d.c.empty, 2);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    test_cobs();
    test_crcs();
    test_hello_ident();
    test_param();
    test_small_messages();
    test_decoder_kinds();
    test_resync();
    test_inserted_zero();
    return check_report("test_rt_link");
}
