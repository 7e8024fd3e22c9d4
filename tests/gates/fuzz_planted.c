/* SPDX-License-Identifier: BSD-3-Clause */
/* fuzz_planted.c: a fuzz target with a planted bug, for tests/test_gates.py:
 * an input starting with the bytes "MWfz" makes it read one byte past the end
 * of the input buffer. `make fuzz` must find that from an unrelated seed and
 * report a crash. It also calls into the library, like a real target. */
#include <stdint.h>
#include <string.h>
#include "mwidth.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double xq = 0.0;
    if (size >= 4 && memcmp(data, "MWfz", 4) == 0)
        return data[size];                      /* planted: out of bounds by one */
    if (size >= 1)
        (void)mw_quantize((double)data[0] * 1e-3, 52.5e-6, &xq);
    return 0;
}
