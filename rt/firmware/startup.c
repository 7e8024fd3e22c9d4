/* SPDX-License-Identifier: BSD-3-Clause */
/* startup.c: the vector table and the reset handler of the reference
 * firmware: FPU on, .data copied from flash, .bss zeroed, the stack painted
 * (for the high-water mark of fw_stack_free), then main(). A fault exception
 * commands zero force and disables the amplifier first, then waits for the
 * watchdog to reset the MCU (the enable pin is reset-inactive). */
#include <stdint.h>
#include "regs.h"
#include "board.h"

extern uint32_t _data_load[], _data_start[], _data_end[], _bss_start[], _bss_end[];
extern uint32_t _stack_bottom[], _stack_top[];
int main(void);
void fw_reset(void);
void fw_fault(void);
void fw_usart1_isr(void);
void fw_tim2_isr(void);
void fw_systick_isr(void);
void fw_pendsv_isr(void);
void fw_force_safe(void);   /* fw.c: zero force, amplifier off */

#define STACK_PAINT 0x5AA55AA5u

void fw_fault(void)
{
    fw_force_safe();
    for (;;) {
    }
}

static void unused_isr(void)
{
    fw_fault();
}

/* 16 core entries, then the F405's 82 interrupts (RM0090 table 61) */
__attribute__((section(".vectors"), used))
static const uintptr_t vectors[16 + IRQ_COUNT] = {
    [0] = (uintptr_t)_stack_top,
    [1] = (uintptr_t)fw_reset,
    [2] = (uintptr_t)fw_fault, [3] = (uintptr_t)fw_fault, [4] = (uintptr_t)fw_fault,
    [5] = (uintptr_t)fw_fault, [6] = (uintptr_t)fw_fault,
    [11] = (uintptr_t)unused_isr, [12] = (uintptr_t)unused_isr, [14] = (uintptr_t)fw_pendsv_isr,
    [15] = (uintptr_t)fw_systick_isr,
    [16 + IRQ_TIM2] = (uintptr_t)fw_tim2_isr,
    [16 + IRQ_USART1] = (uintptr_t)fw_usart1_isr,
};

/* the unused stack bytes since boot [bytes] */
uint32_t fw_stack_free(void)
{
    const uint32_t *p = _stack_bottom;
    while (p < _stack_top && *p == STACK_PAINT)
        p++;
    return (uint32_t)((uintptr_t)p - (uintptr_t)_stack_bottom);
}

void fw_reset(void)
{
    uint32_t *s, *d;
    uint32_t sp;
    SCB_CPACR |= 0xFu << 20;               /* CP10, CP11: the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (s = _data_load, d = _data_start; d < _data_end; s++, d++)
        *d = *s;
    for (d = _bss_start; d < _bss_end; d++)
        *d = 0;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (d = _stack_bottom; (uintptr_t)d < sp - 64u; d++)
        *d = STACK_PAINT;
    (void)main();
    fw_fault();
}
