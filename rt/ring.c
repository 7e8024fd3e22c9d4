/* SPDX-License-Identifier: BSD-3-Clause */
/* ring.c: SPSC ring (ring.h). The producer publishes head with release after
 * writing the slot; the consumer publishes tail with release after reading. */
#include "ring.h"
#include "mwidth/errors.h"

int mw_ring_init(mw_ring *r, mw_log_record *storage, size_t capacity)
{
    if (!storage || capacity < 2 || (capacity & (capacity - 1)))
        return MW_EINVAL;
    r->buf = storage;
    r->mask = capacity - 1;
    r->head = r->tail = r->dropped = 0;
    return MW_OK;
}

int mw_ring_push(mw_ring *r, const mw_log_record *rec)
{
    uint64_t head = r->head;   /* only this thread writes head */
    uint64_t tail = __atomic_load_n(&r->tail, __ATOMIC_ACQUIRE);
    if (head - tail > r->mask) {
        r->dropped++;
        return 0;
    }
    r->buf[head & r->mask] = *rec;
    __atomic_store_n(&r->head, head + 1, __ATOMIC_RELEASE);
    return 1;
}

size_t mw_ring_pop(mw_ring *r, mw_log_record *out, size_t max)
{
    uint64_t tail = r->tail;   /* only this thread writes tail */
    uint64_t head = __atomic_load_n(&r->head, __ATOMIC_ACQUIRE);
    size_t n = 0;
    while (tail != head && n < max) {
        out[n++] = r->buf[tail & r->mask];
        tail++;
    }
    __atomic_store_n(&r->tail, tail, __ATOMIC_RELEASE);
    return n;
}

uint64_t mw_ring_dropped(const mw_ring *r)
{
    return r->dropped;
}

size_t mw_ring_used(const mw_ring *r)
{
    return (size_t)(__atomic_load_n(&r->head, __ATOMIC_ACQUIRE) - __atomic_load_n(&r->tail, __ATOMIC_ACQUIRE));
}
