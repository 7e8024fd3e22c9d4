/* SPDX-License-Identifier: BSD-3-Clause */
/* link.c: the byte-stream link of mwidth-rtd (layout and framing in link.h):
 * COBS with a 0x00 delimiter, a streaming decoder with caller-owned state,
 * and the fixed-size little-endian messages. Freestanding: memcpy/memset only,
 * no globals, no allocation, so the host's real-time cycle and the device
 * firmware run the very same code. */
#include "link.h"
#include "mwidth/errors.h"

#include <string.h>

static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static void put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
/* two's complement without implementation-defined conversion */
static int32_t to_i32(uint32_t u)
{
    return u <= 0x7FFFFFFFu ? (int32_t)u : (int32_t)(u - 0x80000000u) - 0x7FFFFFFF - 1;
}
/* binary64 through its bit pattern: exact, the same bits on both ends (x86-64
 * and Cortex-M both store double as little-endian IEEE-754 binary64) */
static void putf64(uint8_t *p, double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    put32(p, (uint32_t)u);
    put32(p + 4, (uint32_t)(u >> 32));
}
static double getf64(const uint8_t *p)
{
    uint64_t u = (uint64_t)get32(p) | ((uint64_t)get32(p + 4) << 32);
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

/* ---- COBS ------------------------------------------------------------ */

size_t mw_link_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap)
{
    size_t i, code_at = 0, o = 1;
    uint8_t code = 1;
    if (!out || !in || n == 0 || cap < MW_LINK_WIRE_LEN(n))
        return 0;
    for (i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_at] = code;      /* the block ends at a zero the decoder puts back */
            code_at = o++;
            code = 1;
        } else {
            out[o++] = in[i];
            /* a full block (254 bytes, no zero implied); none opened after
             * the last byte, so the size stays within MW_LINK_WIRE_LEN */
            if (++code == 0xFF && i + 1 < n) {
                out[code_at] = code;
                code_at = o++;
                code = 1;
            }
        }
    }
    out[code_at] = code;
    out[o++] = 0x00;
    return o;
}

/* ---- the streaming decoder ------------------------------------------- */

void mw_link_decoder_init(mw_link_decoder *d)
{
    memset(d, 0, sizeof *d);
}

size_t mw_link_msg_len(uint8_t type)
{
    switch (type) {
    case MW_LINK_T_IN:    return MW_FRAME_LEN;
    case MW_LINK_T_OUT:   return MW_FRAME_LEN;
    case MW_LINK_T_HELLO: return MW_LINK_HELLO_LEN;
    case MW_LINK_T_IDENT: return MW_LINK_IDENT_LEN;
    case MW_LINK_T_PARAM: return MW_LINK_PARAM_LEN;
    case MW_LINK_T_ACK:   return MW_LINK_ACK_LEN;
    case MW_LINK_T_MODE:  return MW_LINK_MODE_LEN;
    case MW_LINK_T_TELEM: return MW_LINK_TELEM_LEN;
    case MW_LINK_T_TEST:  return MW_LINK_TEST_LEN;
    case MW_LINK_T_STATS: return MW_LINK_STATS_LEN;
    default:            return 0;
    }
}

static void restart(mw_link_decoder *d)
{
    d->len = 0;
    d->code = 0;
    d->left = 0;
    d->raw = 0;
    d->discard = 0;
}

/* the packet ended at a delimiter: classify it (first failure wins) */
static int finish(mw_link_decoder *d)
{
    size_t want;
    int ev;
    if (!d->raw) {
        d->c.empty++;
        return MW_LINK_EV_NONE;
    }
    if (d->discard) {                /* already counted when it overflowed */
        restart(d);
        return MW_LINK_EV_NONE;
    }
    if (d->left != 0) {
        d->c.cobs++;
        ev = MW_LINK_EV_COBS;
    } else if (d->len == 0) {
        d->c.length++;
        ev = MW_LINK_EV_LENGTH;
    } else if ((want = mw_link_msg_len(d->msg[0])) == 0) {
        d->c.type++;
        ev = MW_LINK_EV_TYPE;
    } else if (d->len != want) {
        d->c.length++;
        ev = MW_LINK_EV_LENGTH;
    } else if (get16(d->msg + want - 2) != mw_crc16(d->msg, want - 2)) {
        d->c.crc++;
        ev = MW_LINK_EV_CRC;
    } else {
        d->c.msgs++;
        d->msg_len = d->len;
        ev = MW_LINK_EV_MSG;
    }
    restart(d);
    return ev;
}

static int append(mw_link_decoder *d, uint8_t b)
{
    if (d->len >= MW_LINK_MAX_MSG) {
        d->discard = 1;
        d->c.overlong++;
        return MW_LINK_EV_OVERLONG;
    }
    d->msg[d->len++] = b;
    return MW_LINK_EV_NONE;
}

int mw_link_push(mw_link_decoder *d, uint8_t byte)
{
    int ev = MW_LINK_EV_NONE;
    d->c.bytes++;
    d->msg_len = 0;
    if (byte == 0x00)
        return finish(d);
    d->raw = 1;
    if (d->discard)
        return MW_LINK_EV_NONE;
    if (d->left > 0) {               /* a data byte of the current block */
        d->left--;
        return append(d, byte);
    }
    /* a code byte: the block before it (if any, and not a full one) ended in
     * a zero that the encoder removed */
    if (d->code != 0 && d->code != 0xFF)
        ev = append(d, 0x00);
    d->code = byte;
    d->left = (unsigned)byte - 1u;
    return ev;
}

size_t mw_link_feed(mw_link_decoder *d, const uint8_t *buf, size_t len, int *ev)
{
    size_t i;
    *ev = MW_LINK_EV_NONE;
    for (i = 0; i < len; i++) {
        int e = mw_link_push(d, buf[i]);
        if (e != MW_LINK_EV_NONE) {
            *ev = e;
            return i + 1;
        }
    }
    return len;
}

uint64_t mw_link_errors(const mw_link_counters *c)
{
    return c->cobs + c->overlong + c->type + c->length + c->crc;
}

const char *mw_link_event_str(int ev)
{
    switch (ev) {
    case MW_LINK_EV_NONE:     return "no event";
    case MW_LINK_EV_MSG:      return "message";
    case MW_LINK_EV_COBS:     return "bad COBS block";
    case MW_LINK_EV_OVERLONG: return "overlong packet";
    case MW_LINK_EV_TYPE:     return "unknown message type";
    case MW_LINK_EV_LENGTH:   return "wrong message length";
    case MW_LINK_EV_CRC:      return "CRC mismatch";
    default:                  return "unknown link event";
    }
}

/* ---- messages -------------------------------------------------------- */

uint32_t mw_link_crc32(const uint8_t *buf, size_t len)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    int b;
    for (i = 0; i < len; i++) {
        crc ^= buf[i];
        for (b = 0; b < 8; b++)
            crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
    }
    return crc ^ 0xFFFFFFFFu;
}

static void head(uint8_t *buf, uint8_t type)
{
    buf[0] = type;
    buf[1] = MW_LINK_VERSION;
}

static void seal(uint8_t *buf, size_t len)
{
    put16(buf + len - 2, mw_crc16(buf, len - 2));
}

static int reject(int *why, int reason)
{
    if (why)
        *why = reason;
    return MW_EPROTO;
}

/* size, type, version (unless any_version), CRC */
static int check(const uint8_t *buf, size_t len, uint8_t type, size_t want, int any_version, int *why)
{
    if (buf == NULL || len < want)
        return reject(why, MW_FRAME_SHORT);
    if (len > want)
        return reject(why, MW_FRAME_LONG);
    if (buf[0] != type)
        return reject(why, MW_FRAME_MAGIC);
    if (!any_version && buf[1] != MW_LINK_VERSION)
        return reject(why, MW_FRAME_VERSION_BAD);
    if (get16(buf + want - 2) != mw_crc16(buf, want - 2))
        return reject(why, MW_FRAME_CRC);
    return MW_OK;
}

static int ok(int *why)
{
    if (why)
        *why = MW_FRAME_OK;
    return MW_OK;
}

void mw_link_encode_hello(const mw_link_hello *m, uint8_t buf[MW_LINK_HELLO_LEN])
{
    head(buf, MW_LINK_T_HELLO);
    put16(buf + 2, m->nonce);
    put16(buf + 4, 0);
    seal(buf, MW_LINK_HELLO_LEN);
}

int mw_link_parse_hello(const uint8_t *buf, size_t len, mw_link_hello *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_HELLO, MW_LINK_HELLO_LEN, 0, why);
    if (rc)
        return rc;
    if (get16(buf + 4) != 0)
        return reject(why, MW_FRAME_RESERVED);
    m->nonce = get16(buf + 2);
    return ok(why);
}

void mw_link_encode_ident(const mw_link_ident *m, uint8_t buf[MW_LINK_IDENT_LEN])
{
    size_t i;
    buf[0] = MW_LINK_T_IDENT;
    buf[1] = m->version;
    put16(buf + 2, m->nonce);
    put32(buf + 4, m->period_us);
    put32(buf + 8, m->law_period_us);
    putf64(buf + 12, m->delta_m);
    put32(buf + 20, m->force_scale_un);
    put32(buf + 24, m->watchdog_us);
    put32(buf + 28, m->caps);
    put32(buf + 32, m->build_id);
    for (i = 0; i < MW_LINK_FW_LEN; i++)      /* NUL-padded after the text */
        buf[36 + i] = 0;
    for (i = 0; i < MW_LINK_FW_LEN && m->fw_version[i]; i++)
        buf[36 + i] = (uint8_t)m->fw_version[i];
    put16(buf + 60, 0);
    seal(buf, MW_LINK_IDENT_LEN);
}

int mw_link_parse_ident(const uint8_t *buf, size_t len, mw_link_ident *m, int *why)
{
    size_t i;
    int rc = check(buf, len, MW_LINK_T_IDENT, MW_LINK_IDENT_LEN, 1, why);
    if (rc)
        return rc;
    if (get16(buf + 60) != 0)
        return reject(why, MW_FRAME_RESERVED);
    for (i = 0; i < MW_LINK_FW_LEN; i++)      /* text, then only NUL padding */
        if (buf[36 + i] == 0)
            break;
    for (; i < MW_LINK_FW_LEN; i++)
        if (buf[36 + i] != 0)
            return reject(why, MW_FRAME_RESERVED);
    m->version = buf[1];
    m->nonce = get16(buf + 2);
    m->period_us = get32(buf + 4);
    m->law_period_us = get32(buf + 8);
    m->delta_m = getf64(buf + 12);
    m->force_scale_un = get32(buf + 20);
    m->watchdog_us = get32(buf + 24);
    m->caps = get32(buf + 28);
    m->build_id = get32(buf + 32);
    for (i = 0; i < MW_LINK_FW_LEN; i++)
        m->fw_version[i] = (char)buf[36 + i];
    m->fw_version[MW_LINK_FW_LEN] = '\0';
    return ok(why);
}

/* the PARAM body, bytes 0..287 (set_crc, reserved and CRC are not written) */
static void pack_param(const mw_link_param *m, uint8_t *buf)
{
    int i, j;
    head(buf, MW_LINK_T_PARAM);
    put16(buf + 2, m->set_id);
    buf[4] = m->filter_kind;
    buf[5] = m->filter_order;
    buf[6] = m->renderer;
    buf[7] = m->n_sections;
    put32(buf + 8, m->T_us);
    put32(buf + 12, 0);
    putf64(buf + 16, m->M);
    putf64(buf + 24, m->f0);
    putf64(buf + 32, m->K);
    putf64(buf + 40, m->B);
    putf64(buf + 48, m->Mp);
    putf64(buf + 56, m->Kc);
    putf64(buf + 64, m->Bc);
    putf64(buf + 72, m->F_max);
    putf64(buf + 80, m->x_min);
    putf64(buf + 88, m->x_max);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 6; j++)
            putf64(buf + 96 + 8 * (6 * i + j), m->sos[i][j]);
}

void mw_link_encode_param(mw_link_param *m, uint8_t buf[MW_LINK_PARAM_LEN])
{
    pack_param(m, buf);
    m->set_crc = mw_link_crc32(buf + 2, 286);
    put32(buf + 288, m->set_crc);
    put16(buf + 292, 0);
    seal(buf, MW_LINK_PARAM_LEN);
}

int mw_link_parse_param(const uint8_t *buf, size_t len, mw_link_param *m, int *why)
{
    int i, j;
    int rc = check(buf, len, MW_LINK_T_PARAM, MW_LINK_PARAM_LEN, 0, why);
    if (rc)
        return rc;
    if (get32(buf + 12) != 0 || get16(buf + 292) != 0)
        return reject(why, MW_FRAME_RESERVED);
    m->set_id = get16(buf + 2);
    m->filter_kind = buf[4];
    m->filter_order = buf[5];
    m->renderer = buf[6];
    m->n_sections = buf[7];
    m->T_us = get32(buf + 8);
    m->M = getf64(buf + 16);
    m->f0 = getf64(buf + 24);
    m->K = getf64(buf + 32);
    m->B = getf64(buf + 40);
    m->Mp = getf64(buf + 48);
    m->Kc = getf64(buf + 56);
    m->Bc = getf64(buf + 64);
    m->F_max = getf64(buf + 72);
    m->x_min = getf64(buf + 80);
    m->x_max = getf64(buf + 88);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 6; j++)
            m->sos[i][j] = getf64(buf + 96 + 8 * (6 * i + j));
    m->set_crc = get32(buf + 288);
    return ok(why);
}

int mw_link_param_crc_ok(const mw_link_param *m)
{
    uint8_t buf[288];
    pack_param(m, buf);
    return mw_link_crc32(buf + 2, 286) == m->set_crc;
}

void mw_link_encode_ack(const mw_link_ack *m, uint8_t buf[MW_LINK_ACK_LEN])
{
    head(buf, MW_LINK_T_ACK);
    put16(buf + 2, m->id);
    buf[4] = m->what;
    buf[5] = m->result;
    put16(buf + 6, m->detail);
    put32(buf + 8, m->set_crc);
    put16(buf + 12, 0);
    seal(buf, MW_LINK_ACK_LEN);
}

int mw_link_parse_ack(const uint8_t *buf, size_t len, mw_link_ack *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_ACK, MW_LINK_ACK_LEN, 0, why);
    if (rc)
        return rc;
    if (get16(buf + 12) != 0)
        return reject(why, MW_FRAME_RESERVED);
    m->id = get16(buf + 2);
    m->what = buf[4];
    m->result = buf[5];
    m->detail = get16(buf + 6);
    m->set_crc = get32(buf + 8);
    return ok(why);
}

void mw_link_encode_mode(const mw_link_mode *m, uint8_t buf[MW_LINK_MODE_LEN])
{
    head(buf, MW_LINK_T_MODE);
    put16(buf + 2, m->set_id);
    buf[4] = m->mode;
    buf[5] = m->decim;
    put16(buf + 6, 0);
    seal(buf, MW_LINK_MODE_LEN);
}

int mw_link_parse_mode(const uint8_t *buf, size_t len, mw_link_mode *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_MODE, MW_LINK_MODE_LEN, 0, why);
    if (rc)
        return rc;
    if (get16(buf + 6) != 0)
        return reject(why, MW_FRAME_RESERVED);
    m->set_id = get16(buf + 2);
    m->mode = buf[4];
    m->decim = buf[5];
    return ok(why);
}

void mw_link_encode_telem(const mw_link_telem *m, uint8_t buf[MW_LINK_TELEM_LEN])
{
    head(buf, MW_LINK_T_TELEM);
    put16(buf + 2, m->seq);
    put32(buf + 4, m->k);
    put32(buf + 8, m->t_us);
    put32(buf + 12, (uint32_t)m->counts);
    put32(buf + 16, (uint32_t)m->force_un);
    put16(buf + 20, m->status);
    buf[22] = m->decim;
    buf[23] = m->law_status;
    put32(buf + 24, (uint32_t)m->counts_min);
    put32(buf + 28, (uint32_t)m->counts_max);
    put16(buf + 32, m->out_seq);
    seal(buf, MW_LINK_TELEM_LEN);
}

int mw_link_parse_telem(const uint8_t *buf, size_t len, mw_link_telem *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_TELEM, MW_LINK_TELEM_LEN, 0, why);
    if (rc)
        return rc;
    m->seq = get16(buf + 2);
    m->k = get32(buf + 4);
    m->t_us = get32(buf + 8);
    m->counts = to_i32(get32(buf + 12));
    m->force_un = to_i32(get32(buf + 16));
    m->status = get16(buf + 20);
    m->decim = buf[22];
    m->law_status = buf[23];
    m->counts_min = to_i32(get32(buf + 24));
    m->counts_max = to_i32(get32(buf + 28));
    m->out_seq = get16(buf + 32);
    return ok(why);
}

void mw_link_encode_test(const mw_link_test *m, uint8_t buf[MW_LINK_TEST_LEN])
{
    head(buf, MW_LINK_T_TEST);
    put16(buf + 2, m->command);
    put32(buf + 4, m->key);
    seal(buf, MW_LINK_TEST_LEN);
}

int mw_link_parse_test(const uint8_t *buf, size_t len, mw_link_test *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_TEST, MW_LINK_TEST_LEN, 0, why);
    if (rc)
        return rc;
    m->command = get16(buf + 2);
    m->key = get32(buf + 4);
    return ok(why);
}

void mw_link_encode_stats(const mw_link_stats *m, uint8_t buf[MW_LINK_STATS_LEN])
{
    head(buf, MW_LINK_T_STATS);
    put16(buf + 2, m->faults);
    put32(buf + 4, m->periods);
    put32(buf + 8, m->cycle_hz);
    put32(buf + 12, m->cycles_last);
    put32(buf + 16, m->cycles_max);
    put32(buf + 20, m->cycles_mean);
    put32(buf + 24, m->link_errors);
    put32(buf + 28, m->out_frames);
    put32(buf + 32, m->tx_dropped);
    put32(buf + 36, m->wd_trips);
    put32(buf + 40, m->stack_free);
    put16(buf + 44, m->wd_periods);
    seal(buf, MW_LINK_STATS_LEN);
}

int mw_link_parse_stats(const uint8_t *buf, size_t len, mw_link_stats *m, int *why)
{
    int rc = check(buf, len, MW_LINK_T_STATS, MW_LINK_STATS_LEN, 0, why);
    if (rc)
        return rc;
    m->faults = get16(buf + 2);
    m->periods = get32(buf + 4);
    m->cycle_hz = get32(buf + 8);
    m->cycles_last = get32(buf + 12);
    m->cycles_max = get32(buf + 16);
    m->cycles_mean = get32(buf + 20);
    m->link_errors = get32(buf + 24);
    m->out_frames = get32(buf + 28);
    m->tx_dropped = get32(buf + 32);
    m->wd_trips = get32(buf + 36);
    m->stack_free = get32(buf + 40);
    m->wd_periods = get16(buf + 44);
    return ok(why);
}

const char *mw_link_nack_str(int result)
{
    switch (result) {
    case MW_LINK_ACK_OK:           return "accepted";
    case MW_LINK_NACK_CRC:         return "parameter-set CRC mismatch";
    case MW_LINK_NACK_RANGE:       return "parameter out of the device's range";
    case MW_LINK_NACK_PERIOD:      return "parameter set analysed at another period";
    case MW_LINK_NACK_FILTER:      return "filter cannot be designed";
    case MW_LINK_NACK_STATE:       return "not possible in the device's state";
    case MW_LINK_NACK_UNSUPPORTED: return "not supported by this firmware";
    default:                       return "unknown reason";
    }
}
