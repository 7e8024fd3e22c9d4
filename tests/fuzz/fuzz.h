/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz.h: input decoding shared by the libFuzzer targets tests/fuzz/fuzz_*.c.
 * An input is read front to back; past its end every read gives zero bytes.
 *
 * fz_double(f, lo, hi, logscale) reads one mode byte m and then:
 *   m % 8 == 0: 8 bytes, big-endian IEEE-754 bits, taken as they are (any
 *               double: NaN payloads, infinities, subnormals);
 *   m % 8 == 1: 1 byte indexing fz_special[] (0, -0, NaN, +-inf, +-DBL_MAX,
 *               DBL_MIN, the smallest subnormal, +-1, lo, hi and their
 *               neighbours);
 *   otherwise:  8 bytes u, value lo + (hi - lo) u/2^64 (logscale: lo (hi/lo)^(u/2^64)).
 * So a crash input can be written by hand: byte 0x00 then the double's bits. */
#ifndef MW_FUZZ_H
#define MW_FUZZ_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct fz {
    const uint8_t *p;
    size_t n;
} fz;

static inline uint8_t fz_u8(fz *f)
{
    uint8_t b = 0;
    if (f->n) {
        b = *f->p++;
        f->n--;
    }
    return b;
}

static inline uint16_t fz_u16(fz *f)
{
    uint16_t hi = fz_u8(f);
    return (uint16_t)(hi << 8 | fz_u8(f));
}

static inline uint64_t fz_u64(fz *f)
{
    uint64_t v = 0;
    int i;
    for (i = 0; i < 8; i++)
        v = v << 8 | fz_u8(f);
    return v;
}

static inline double fz_bits(uint64_t v)
{
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

static inline double fz_double(fz *f, double lo, double hi, int logscale)
{
    uint8_t m = fz_u8(f);
    if (m % 8 == 0)
        return fz_bits(fz_u64(f));
    if (m % 8 == 1) {
        const double s[] = {
            0.0, -0.0, NAN, INFINITY, -INFINITY, DBL_MAX, -DBL_MAX, DBL_MIN,
            4.9406564584124654e-324, 1.0, -1.0, lo, hi,
            nextafter(lo, -INFINITY), nextafter(lo, INFINITY),
            nextafter(hi, -INFINITY), nextafter(hi, INFINITY),
        };
        return s[fz_u8(f) % (sizeof s / sizeof s[0])];
    } else {
        double u = (double)(fz_u64(f) >> 11) * 0x1.0p-53;   /* [0, 1) */
        return logscale ? lo * pow(hi / lo, u) : lo + (hi - lo) * u;
    }
}

/* A broken invariant is a crash: libFuzzer saves the input that did it. */
#define FZ_REQUIRE(cond, ...) do { \
    if (!(cond)) { \
        fprintf(stderr, "%s:%d: invariant violated: %s: ", __FILE__, __LINE__, #cond); \
        fprintf(stderr, __VA_ARGS__); \
        fputc('\n', stderr); \
        abort(); \
    } \
} while (0)

#endif
