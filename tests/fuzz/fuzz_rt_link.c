/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_rt_link.c: libFuzzer target for the byte-stream link of rt/link.h.
 * The input is a byte stream as a serial port delivers it; it goes through
 * the streaming decoder twice, byte by byte (mw_link_push) and in chunks
 * (mw_link_feed, chunk sizes from the input's own bytes), and every message
 * delivered goes to the parser of its type.
 * Invariants: no crash or UB; both ways give the same events in the same
 * order; the counters add up (each non-NONE event counted once in its class,
 * bytes = input size); a delivered message has a known type, that type's
 * size and a CRC-16 that matches; an accepted message re-encodes to the same
 * bytes (PARAM: and its set_crc is the CRC-32 of the set when that check
 * passes), a rejected one gives a reason; COBS-encoding a delivered message
 * and decoding it again in a fresh decoder gives it back. Seeds
 * (tests/fuzz/corpus/rt_link/): a clean I/O stream, one of each message, and
 * streams with a dropped, an inserted and a flipped byte. */
#include "frame.h"
#include "link.h"
#include "mwidth/errors.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MAXEV 65536
/* parse m as type T; on success re-encode it into re */
#define ROUND_TRIP(T, parse, encode) do { T x_; rc = parse(m, len, &x_, &why); if (!rc) encode(&x_, re); } while (0)

static void check_msg(const uint8_t *m, size_t len)
{
    uint8_t re[MW_LINK_MAX_MSG], w[MW_LINK_MAX_WIRE];
    mw_link_decoder d2;
    size_t n, i;
    int why = -1, rc = MW_OK, ev = MW_LINK_EV_NONE;
    if (mw_link_msg_len(m[0]) != len || len < 3)
        abort();
    if ((uint16_t)(m[len - 2] | m[len - 1] << 8) != mw_crc16(m, len - 2))
        abort();
    switch (m[0]) {
    case MW_LINK_T_IN:    ROUND_TRIP(mw_frame_in, mw_frame_parse_in, mw_frame_encode_in); break;
    case MW_LINK_T_OUT:   ROUND_TRIP(mw_frame_out, mw_frame_parse_out, mw_frame_encode_out); break;
    case MW_LINK_T_HELLO: ROUND_TRIP(mw_link_hello, mw_link_parse_hello, mw_link_encode_hello); break;
    case MW_LINK_T_IDENT: ROUND_TRIP(mw_link_ident, mw_link_parse_ident, mw_link_encode_ident); break;
    case MW_LINK_T_PARAM: {
        mw_link_param x;
        rc = mw_link_parse_param(m, len, &x, &why);
        if (!rc) {
            uint32_t got = x.set_crc;
            int crc_ok = mw_link_param_crc_ok(&x);
            if (crc_ok != (mw_link_crc32(m + 2, 286) == got))
                abort();
            mw_link_encode_param(&x, re);        /* recomputes set_crc */
            if (!crc_ok) {                       /* the re-encoding carries the right one */
                if (!mw_link_param_crc_ok(&x))
                    abort();
                memcpy(re + 288, m + 288, 4);    /* compare the rest */
                re[294] = m[294];
                re[295] = m[295];
            }
        }
        break;
    }
    case MW_LINK_T_ACK:   ROUND_TRIP(mw_link_ack, mw_link_parse_ack, mw_link_encode_ack); break;
    case MW_LINK_T_MODE:  ROUND_TRIP(mw_link_mode, mw_link_parse_mode, mw_link_encode_mode); break;
    case MW_LINK_T_TELEM: ROUND_TRIP(mw_link_telem, mw_link_parse_telem, mw_link_encode_telem); break;
    case MW_LINK_T_TEST:  ROUND_TRIP(mw_link_test, mw_link_parse_test, mw_link_encode_test); break;
    case MW_LINK_T_STATS: ROUND_TRIP(mw_link_stats, mw_link_parse_stats, mw_link_encode_stats); break;
    default: abort();
    }
    if (rc == MW_OK) {
        if (why != MW_FRAME_OK || memcmp(re, m, len) != 0)
            abort();
    } else if (rc != MW_EPROTO || why == MW_FRAME_OK || mw_frame_reject_str(why)[0] == '\0') {
        abort();
    }
    /* COBS round trip through a fresh decoder */
    n = mw_link_cobs_encode(m, len, w, sizeof w);
    if (n < len + 2 || n > MW_LINK_WIRE_LEN(len))
        abort();
    for (i = 0; i + 1 < n; i++)
        if (w[i] == 0)
            abort();
    mw_link_decoder_init(&d2);
    for (i = 0; i < n; i++)
        ev = mw_link_push(&d2, w[i]);
    if (ev != MW_LINK_EV_MSG || d2.msg_len != len || memcmp(d2.msg, m, len) != 0)
        abort();
}

static void count(mw_link_counters *c, int ev)
{
    switch (ev) {
    case MW_LINK_EV_MSG: c->msgs++; break;
    case MW_LINK_EV_COBS: c->cobs++; break;
    case MW_LINK_EV_OVERLONG: c->overlong++; break;
    case MW_LINK_EV_TYPE: c->type++; break;
    case MW_LINK_EV_LENGTH: c->length++; break;
    case MW_LINK_EV_CRC: c->crc++; break;
    default: abort();
    }
    if (mw_link_event_str(ev)[0] == '\0')
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static mw_link_decoder a, b;      /* large: off the stack */
    static signed char evs[MAXEV];
    mw_link_counters mine;
    size_t i, nev = 0, off = 0, k = 0, chunk;
    mw_link_decoder_init(&a);
    mw_link_decoder_init(&b);
    memset(&mine, 0, sizeof mine);
    for (i = 0; i < size; i++) {
        int ev = mw_link_push(&a, data[i]);
        if (ev == MW_LINK_EV_NONE)
            continue;
        count(&mine, ev);
        if (ev == MW_LINK_EV_MSG)
            check_msg(a.msg, a.msg_len);
        if (nev < MAXEV)
            evs[nev] = (signed char)ev;
        nev++;
    }
    if (a.c.bytes != size || a.c.msgs != mine.msgs || a.c.cobs != mine.cobs || a.c.overlong != mine.overlong ||
        a.c.type != mine.type || a.c.length != mine.length || a.c.crc != mine.crc)
        abort();
    if (mw_link_errors(&a.c) != mine.cobs + mine.overlong + mine.type + mine.length + mine.crc)
        abort();
    /* the same stream in chunks: the same events in the same order */
    while (off < size) {
        int ev;
        size_t used;
        chunk = 1 + (size_t)data[off] % 61;
        if (chunk > size - off)
            chunk = size - off;
        used = mw_link_feed(&b, data + off, chunk, &ev);
        if (used == 0 || used > chunk)
            abort();
        if (ev != MW_LINK_EV_NONE) {
            if (k < MAXEV && k < nev && evs[k] != ev)
                abort();
            if (ev == MW_LINK_EV_MSG)
                check_msg(b.msg, b.msg_len);
            k++;
        } else if (used != chunk) {
            abort();
        }
        off += used;
    }
    if (k != nev || memcmp(&a.c, &b.c, sizeof a.c) != 0)
        abort();
    return 0;
}
