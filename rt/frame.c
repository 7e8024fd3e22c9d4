/* SPDX-License-Identifier: BSD-3-Clause */
/* frame.c: encoder/command frames of the mwidth-rtd USB vendor protocol v1
 * (layout in frame.h): CRC-16/CCITT-FALSE, little-endian packing, and the one
 * parser per direction that rejects malformed input. No allocation, no libc
 * state: safe on the 1 kHz path and under the fuzzer. */
#include "frame.h"
#include "mwidth/errors.h"

#include <math.h>

uint16_t mw_crc16(const uint8_t *buf, size_t len)
{
    uint16_t crc = 0xFFFFu;
    size_t i;
    int b;
    for (i = 0; i < len; i++) {
        crc ^= (uint16_t)((uint16_t)buf[i] << 8);
        for (b = 0; b < 8; b++)
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    }
    return crc;
}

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

static int reject(int *why, int reason)
{
    if (why)
        *why = reason;
    return MW_EPROTO;
}

static int check_common(const uint8_t *buf, size_t len, uint8_t magic, int *why)
{
    if (buf == NULL || len < MW_FRAME_LEN)
        return reject(why, MW_FRAME_SHORT);
    if (len > MW_FRAME_LEN)
        return reject(why, MW_FRAME_LONG);
    if (buf[0] != magic)
        return reject(why, MW_FRAME_MAGIC);
    if (buf[1] != MW_FRAME_VERSION)
        return reject(why, MW_FRAME_VERSION_BAD);
    if (get16(buf + 14) != mw_crc16(buf, 14))
        return reject(why, MW_FRAME_CRC);
    return MW_OK;
}

int mw_frame_parse_in(const uint8_t *buf, size_t len, mw_frame_in *out, int *why)
{
    int rc = check_common(buf, len, MW_FRAME_MAGIC_IN, why);
    uint16_t status;
    if (rc)
        return rc;
    status = get16(buf + 12);
    if (status & ~MW_IN_KNOWN)
        return reject(why, MW_FRAME_RESERVED);
    out->seq = get16(buf + 2);
    out->counts = to_i32(get32(buf + 4));
    out->t_us = get32(buf + 8);
    out->status = status;
    if (why)
        *why = MW_FRAME_OK;
    return MW_OK;
}

int mw_frame_parse_out(const uint8_t *buf, size_t len, mw_frame_out *out, int *why)
{
    int rc = check_common(buf, len, MW_FRAME_MAGIC_OUT, why);
    uint16_t flags;
    if (rc)
        return rc;
    flags = get16(buf + 8);
    if ((flags & ~MW_OUT_AMP_ENABLE) || get16(buf + 12) != 0)
        return reject(why, MW_FRAME_RESERVED);
    out->seq = get16(buf + 2);
    out->force_un = to_i32(get32(buf + 4));
    out->flags = flags;
    out->echo_seq = get16(buf + 10);
    if (why)
        *why = MW_FRAME_OK;
    return MW_OK;
}

void mw_frame_encode_in(const mw_frame_in *f, uint8_t buf[MW_FRAME_LEN])
{
    buf[0] = MW_FRAME_MAGIC_IN;
    buf[1] = MW_FRAME_VERSION;
    put16(buf + 2, f->seq);
    put32(buf + 4, (uint32_t)f->counts);
    put32(buf + 8, f->t_us);
    put16(buf + 12, f->status);
    put16(buf + 14, mw_crc16(buf, 14));
}

void mw_frame_encode_out(const mw_frame_out *f, uint8_t buf[MW_FRAME_LEN])
{
    buf[0] = MW_FRAME_MAGIC_OUT;
    buf[1] = MW_FRAME_VERSION;
    put16(buf + 2, f->seq);
    put32(buf + 4, (uint32_t)f->force_un);
    put16(buf + 8, f->flags);
    put16(buf + 10, f->echo_seq);
    put16(buf + 12, 0);
    put16(buf + 14, mw_crc16(buf, 14));
}

int32_t mw_force_to_un(double force_n)
{
    double u;
    if (!isfinite(force_n))
        return 0;
    u = force_n * MW_FORCE_UN_PER_N;
    if (u >= 2147483647.0)
        return 2147483647;
    if (u <= -2147483647.0)
        return -2147483647;
    return (int32_t)(u < 0 ? u - 0.5 : u + 0.5);
}

const char *mw_frame_reject_str(int why)
{
    switch (why) {
    case MW_FRAME_OK:          return "ok";
    case MW_FRAME_SHORT:       return "short frame";
    case MW_FRAME_LONG:        return "overlong frame";
    case MW_FRAME_MAGIC:       return "bad magic";
    case MW_FRAME_VERSION_BAD: return "unsupported protocol version";
    case MW_FRAME_CRC:         return "CRC mismatch";
    case MW_FRAME_RESERVED:    return "reserved bits set";
    default:                   return "unknown reject reason";
    }
}
