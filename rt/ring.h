/* SPDX-License-Identifier: BSD-3-Clause */
/* ring.h: lock-free single-producer single-consumer ring of log records.
 * The loop thread pushes (never blocks: a full ring drops the record and
 * counts it); the writer thread pops. Capacity is a power of two; storage is
 * caller memory. Acquire/release ordering through the GCC/Clang __atomic
 * builtins (C99 has no <stdatomic.h>). */
#ifndef MW_RT_RING_H
#define MW_RT_RING_H

#include <stddef.h>
#include <stdint.h>

/* one loop cycle, as written to the CSV log */
typedef struct mw_log_record {
    uint64_t cycle;
    int64_t  t_ns;        /* wake-up time since start [ns] */
    int32_t  counts;      /* encoder counts */
    uint16_t seq;         /* frame sequence number */
    uint16_t flags;       /* MW_REC_* */
    int32_t  latency_ns;  /* wake-up latency */
    double   x_m;         /* quantized position [m] */
    double   F_N;         /* law output F of eq. 4 [N] */
    double   F_act_N;     /* actuator command -F + exogenous [N] */
    double   M;           /* virtual mass in effect [kg] */
} mw_log_record;

#define MW_REC_AMP       0x01u  /* amplifier enabled this cycle */
#define MW_REC_SATURATED 0x02u  /* law output clipped to F_max */
#define MW_REC_OVERRUN   0x04u  /* this wake-up was an overrun */
#define MW_REC_FAULT     0x08u  /* fault detected this cycle (force zeroed) */
#define MW_REC_EXCITE    0x10u  /* exogenous force applied */
#define MW_REC_DEVICE    0x20u  /* the force was computed on the device (serial.mode = law) */

typedef struct mw_ring {
    mw_log_record *buf;
    uint64_t mask;
    uint64_t head;        /* written by the producer */
    uint64_t tail;        /* written by the consumer */
    uint64_t dropped;     /* producer only */
} mw_ring;

/* capacity: power of two >= 2 */
int  mw_ring_init(mw_ring *r, mw_log_record *storage, size_t capacity);
/* 1 pushed, 0 dropped (ring full). Producer side only. */
int  mw_ring_push(mw_ring *r, const mw_log_record *rec);
/* Pops up to max records into out; returns how many. Consumer side only. */
size_t mw_ring_pop(mw_ring *r, mw_log_record *out, size_t max);
uint64_t mw_ring_dropped(const mw_ring *r);
/* Most records ever waiting at once is tracked by the caller. */
size_t mw_ring_used(const mw_ring *r);

#endif
