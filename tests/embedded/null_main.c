/* SPDX-License-Identifier: BSD-3-Clause */
/* null_main.c: the same start-up as min_main.c without the law, the
 * baseline of its size. */
#include "target.h"

static volatile double force_n;

int main(void)
{
    force_n = 0.0;
    return 0;
}
