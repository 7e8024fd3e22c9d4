/* SPDX-License-Identifier: BSD-3-Clause */
/* target.h: the bare-metal runtime of the test programs on qemu's mps2 boards
 * (startup in target.c): semihosting output and exit, nothing else. */
#ifndef MW_EMB_TARGET_H
#define MW_EMB_TARGET_H

#include <stdint.h>

void emb_puts(const char *s);             /* semihosting SYS_WRITE0 */
void emb_put_u(unsigned long long v);     /* decimal */
void emb_put_x(unsigned long long v);     /* 16 hex digits */
void emb_exit(int ok);                    /* semihosting SYS_EXIT: qemu exits 0 or 1 */
uint32_t emb_sp(void);                    /* current stack pointer */

#endif
