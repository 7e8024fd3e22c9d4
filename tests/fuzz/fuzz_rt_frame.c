/* fuzz_rt_frame.c: libFuzzer target for the USB frame parsers of the
 * mwidth-rtd vendor protocol (rt/frame.h) and the safety checks fed by them.
 * Invariants: no crash or UB for any input; an accepted frame re-encodes to
 * the same 16 bytes; a rejected one reports a reason; one flipped bit of an
 * accepted frame is always rejected (the CRC catches every 1-bit error). */
#include "frame.h"
#include "safety.h"
#include "mwidth/errors.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mw_frame_in in;
    mw_frame_out out;
    uint8_t re[MW_FRAME_LEN], flip[MW_FRAME_LEN];
    int why = -1, rc;
    static mw_safety s;
    static int init;

    if (!init) {
        mw_safety_init(&s, 10.0, 1.0, 1e-3, 52.5e-6, 3, 500000, 5000000, 3);
        init = 1;
    }
    rc = mw_frame_parse_in(data, size, &in, &why);
    if (rc == MW_OK) {
        mw_frame_encode_in(&in, re);
        if (size != MW_FRAME_LEN || memcmp(re, data, MW_FRAME_LEN) != 0)
            abort();
        memcpy(flip, data, MW_FRAME_LEN);
        flip[in.counts & 15] ^= (uint8_t)(1u << (in.seq & 7));
        if (mw_frame_parse_in(flip, MW_FRAME_LEN, &in, NULL) == MW_OK)
            abort();
        (void)mw_safety_frame(&s, in.seq, in.counts, in.status);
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
    return 0;
}
