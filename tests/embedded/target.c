/* SPDX-License-Identifier: BSD-3-Clause */
/* target.c: minimal Cortex-M startup for qemu's mps2-an386 (M4F) and
 * mps2-an500 (M7) boards: the vector table, a reset handler that enables the
 * FPU and clears .bss, and semihosting (ARM's bkpt 0xab convention, which
 * qemu serves with -semihosting-config enable=on,target=native). qemu's ELF
 * loader (-kernel) places .data in RAM itself, so there is nothing to copy. */
#include "target.h"

extern uint32_t __bss_start[], __bss_end[], __stack_top[];
int main(void);
void reset_handler(void);
static void fault_handler(void);

#define SYS_WRITE0 0x04
#define SYS_EXIT   0x18
#define ADP_Stopped_ApplicationExit  0x20026
#define ADP_Stopped_RunTimeErrorUnknown 0x20023

/* initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault */
__attribute__((section(".vectors"), used))
static const uintptr_t vectors[16] = {
    (uintptr_t)__stack_top, (uintptr_t)reset_handler, (uintptr_t)fault_handler,
    (uintptr_t)fault_handler, (uintptr_t)fault_handler, (uintptr_t)fault_handler,
    (uintptr_t)fault_handler,
};

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void emb_puts(const char *s)
{
    semihost(SYS_WRITE0, s);
}

void emb_put_u(unsigned long long v)
{
    char buf[24];
    int i = (int)sizeof buf - 1;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0 && i > 0);
    emb_puts(&buf[i]);
}

void emb_put_x(unsigned long long v)
{
    char buf[17];
    int i;
    for (i = 15; i >= 0; i--) {
        buf[i] = "0123456789abcdef"[v & 0xfu];
        v >>= 4;
    }
    buf[16] = '\0';
    emb_puts(buf);
}

void emb_exit(int ok)
{
    semihost(SYS_EXIT, (const void *)(uintptr_t)(ok ? ADP_Stopped_ApplicationExit
                                                    : ADP_Stopped_RunTimeErrorUnknown));
    for (;;) {
    }
}

uint32_t emb_sp(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

static void fault_handler(void)
{
    emb_puts("FAULT: exception taken\n");
    emb_exit(0);
}

void reset_handler(void)
{
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    uint32_t *p;
    *cpacr |= 0xFu << 20;            /* CP10, CP11 full access: the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (p = __bss_start; p < __bss_end; p++)
        *p = 0;
    emb_exit(main() == 0);
}
