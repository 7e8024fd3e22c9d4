/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_rt_frame.c: libFuzzer target for the USB frame parsers of the
 * mwidth-rtd vendor protocol (rt/frame.h) and the frame checks of
 * rt/safety.h fed by them, over a stream of frames. The input is cut into
 * 16-byte IN frames (a shorter tail is one more, short, frame); each is parsed
 * and, when accepted, mapped onto the neutral sample as the USB backend does
 * and checked against the frames before it (T = 1 ms, tolerance 100 us,
 * max_lost_frames 2, stale_frames 3, v_max 1 m/s, delta 1 um: 1000 counts per
 * period; the host "commands" the amplifier on from the fourth accepted frame,
 * as the daemon does after valid_frames). After a fault the checker starts
 * afresh, as a restarted daemon would.
 * Invariants: no crash or UB for any input; an accepted frame re-encodes to
 * the same 16 bytes; a rejected one reports a reason; one flipped bit of an
 * accepted frame is always rejected (the CRC catches every 1-bit error); a
 * sample the checker passes as new satisfies, recomputed here from the last
 * passed sample, seq advance 1..3, device-time spacing inside
 * [d T - tol, max(d, cycles) T + tol], |delta counts| <= 1000 max(d, cycles),
 * and a sample passed as a repeat equals the last one; every fault has a
 * non-empty reason. Seeds (tests/fuzz/corpus/rt_frame/, valid CRCs): a clean
 * stream, a gap of 2 and of 3, reversal, replay, reuse, both wraps,
 * device-time jump, too fast, too slow, repeats then a catch-up, an amplifier
 * that stays off, a device e-stop. */
#include "frame.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static void fresh(mw_safety *s, int *accepted)
{
    mw_frame_limits fl = {1.0, 1e-3, 1e-6, 3, 2, 100, MW_CAP_SEQ | MW_CAP_TIME | MW_CAP_AMP_STATUS};
    char msg[160];
    mw_safety_init(s, 10.0, 500000, 5000000, 3);
    if (mw_safety_frame_init(s, &fl, msg, sizeof msg) != MW_OK)
        abort();
    *accepted = 0;
}

/* the checker's verdict on a passed new sample, recomputed from the last one */
static void oracle(const mw_sample *last, const mw_sample *x, int cycles)
{
    int64_t d = (uint16_t)(x->seq - last->seq), periods, dt, dc;
    uint32_t u = x->t_us - last->t_us;
    if (d < 1 || d > 3)
        abort();
    periods = d > cycles ? d : cycles;
    dt = u <= 0x7FFFFFFFu ? (int64_t)u : (int64_t)u - 4294967296LL;
    if (dt < d * 1000 - 100 || dt > periods * 1000 + 100)
        abort();
    dc = (int64_t)x->counts - last->counts;
    if (dc > 1000 * periods || -dc > 1000 * periods)
        abort();
}

static void one_frame(const uint8_t *data, size_t size, mw_safety *s, int *accepted)
{
    mw_frame_in in;
    mw_frame_out out;
    mw_sample x, last;
    uint8_t re[MW_FRAME_LEN], flip[MW_FRAME_LEN];
    int why = -1, rc, cycles;
    char reason[256];

    rc = mw_frame_parse_in(data, size, &in, &why);
    if (rc == MW_OK) {
        mw_frame_in tmp;
        mw_frame_encode_in(&in, re);
        if (size != MW_FRAME_LEN || memcmp(re, data, MW_FRAME_LEN) != 0)
            abort();
        memcpy(flip, data, MW_FRAME_LEN);
        flip[in.counts & 15] ^= (uint8_t)(1u << (in.seq & 7));
        if (mw_frame_parse_in(flip, MW_FRAME_LEN, &tmp, NULL) == MW_OK)
            abort();
        x.seq = in.seq;
        x.counts = in.counts;
        x.t_us = in.t_us;
        x.flags = ((in.status & MW_IN_AMP_ENABLED) ? MW_SAMPLE_AMP_ENABLED : 0u) |
                  ((in.status & MW_IN_ESTOP) ? MW_SAMPLE_ESTOP : 0u) |
                  ((in.status & MW_IN_FAULT) ? MW_SAMPLE_FAULT : 0u);
        last = s->frame.last;
        cycles = s->frame.cycles + 1;
        rc = mw_safety_frame(s, &x, *accepted >= 4);
        if (rc != MW_OK) {
            if (mw_safety_reason(s, rc, reason, sizeof reason)[0] == '\0')
                abort();
            fresh(s, accepted);
        } else if (s->repeated) {
            if (x.seq != last.seq || x.counts != last.counts || x.t_us != last.t_us || x.flags != last.flags)
                abort();
        } else {
            if (*accepted > 0)
                oracle(&last, &x, cycles);
            ++*accepted;
        }
    } else if (rc != MW_EPROTO || why == MW_FRAME_OK || mw_frame_reject_str(why)[0] == '\0') {
        abort();
    }
    rc = mw_frame_parse_out(data, size, &out, &why);
    if (rc == MW_OK) {
        mw_frame_encode_out(&out, re);
        if (memcmp(re, data, MW_FRAME_LEN) != 0)
            abort();
    } else if (rc != MW_EPROTO) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mw_safety s;
    int accepted;
    size_t off = 0;
    fresh(&s, &accepted);
    if (size == 0)
        one_frame(data, 0, &s, &accepted);
    while (off < size) {
        size_t n = size - off < MW_FRAME_LEN ? size - off : MW_FRAME_LEN;
        one_frame(data + off, n, &s, &accepted);
        off += n;
    }
    return 0;
}
