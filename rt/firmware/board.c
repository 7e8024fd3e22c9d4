/* SPDX-License-Identifier: BSD-3-Clause */
/* board.c: clocks, the device clock, the period timer, pins and watchdogs of
 * the reference firmware (board.h), register level.
 *
 * Clock: HSI 16 MHz -> PLL (M 16, N 336, P 2) = 168 MHz core, APB1 42 MHz
 * (timers 84 MHz), APB2 84 MHz (USART1). If the PLL does not lock the MCU
 * stays on HSI and the timer prescalers follow. qemu's STM32F405 has no RCC
 * model (its registers read 0, which no silicon does: HSIRDY is set while
 * the core runs from HSI) and clocks TIM2..TIM5 at 1 GHz; board_init detects
 * that and sets the prescalers for it, so the same image runs in both.
 *
 * Period: TIM2's update interrupt. qemu's TIM2..TIM5 count (at 1 GHz) but
 * do not wrap at ARR, and their update interrupts do not come every ARR + 1
 * ticks (measured: every 1.26..1.54 ms for a 1 ms ARR, varying from run to
 * run); there the period is the SysTick exception instead (on the 168 MHz
 * core clock; under -icount qemu 7.2 clocks it at half that), which pends PendSV for the period's
 * work, and TIM2 runs free as the cycle counter. Only a board shows TIM2's
 * period.
 *
 * Watchdog: the IWDG (LSI ~32 kHz, /8, reload 200 -> ~50 ms) is kicked by
 * the main loop only while the period interrupt advances (fw.c), so a hang
 * in either resets the MCU. qemu has no IWDG (its page is unimplemented):
 * with FW_SOFT_WDOG, on qemu, the SysTick exception (priority 0, above the
 * period's PendSV and every interrupt) counts the same 50 ms from the same
 * kicks and resets through SYSRESETREQ, marking the reset in .noinit RAM as
 * the IWDG's reset flag would. Only a board shows the IWDG itself. */
#include "regs.h"
#include "board.h"
#include "uart.h"

#define HSI_HZ   16000000u
#define SYS_HZ   168000000u
#define QEMU_TIM_HZ 1000000000u
#define WDOG_MS  50u
#define NOINIT_MAGIC 0x57444F47u   /* "WDOG" */

static uint32_t tim_hz;        /* TIM2..TIM5 input clock [Hz] */
static int      emu;           /* qemu's STM32F405: SysTick is the period */
static uint32_t period;        /* [us] */
static uint32_t reset_cause;
#ifdef FW_SOFT_WDOG
static volatile uint32_t soft_wdog_us;
#endif
__attribute__((section(".noinit"))) static volatile uint32_t reset_marker;

static void gpio_mode(uint32_t base, unsigned pin, unsigned mode, unsigned pupd)
{
    GPIO_MODER(base) = (GPIO_MODER(base) & ~(3u << (2 * pin))) | (mode << (2 * pin));
    GPIO_PUPDR(base) = (GPIO_PUPDR(base) & ~(3u << (2 * pin))) | (pupd << (2 * pin));
}

void board_gpio_af(uint32_t base, unsigned pin, unsigned af)
{
    GPIO_AFR(base, pin / 8) = (GPIO_AFR(base, pin / 8) & ~(0xFu << (4 * (pin % 8))))
                              | (af << (4 * (pin % 8)));
    gpio_mode(base, pin, 2u, 0u);
}

static int clock_init(void)
{
    uint32_t i;
    if (RCC_CR == 0u)                       /* no RCC model: qemu */
        return -1;
    FLASH_ACR = (1u << 8) | (1u << 9) | (1u << 10) | 5u;   /* prefetch, caches, 5 WS */
    RCC_PLLCFGR = 16u | (336u << 6) | (0u << 16) | (7u << 24);  /* HSI src, P = 2, Q = 7 */
    RCC_CFGR = (5u << 10) | (4u << 13);     /* APB1 /4, APB2 /2 */
    RCC_CR |= RCC_CR_PLLON;
    for (i = 0; i < 1000000u && !(RCC_CR & RCC_CR_PLLRDY); i++) {
    }
    if (!(RCC_CR & RCC_CR_PLLRDY))
        return 0;
    RCC_CFGR = (RCC_CFGR & ~3u) | 2u;       /* SYSCLK = PLL */
    for (i = 0; i < 1000000u && ((RCC_CFGR >> 2) & 3u) != 2u; i++) {
    }
    return ((RCC_CFGR >> 2) & 3u) == 2u ? 1 : 0;
}

void board_init(void)
{
    int clk;
    uint32_t csr = RCC_CSR;
    if (reset_marker == NOINIT_MAGIC || (csr & RCC_CSR_IWDGRSTF))
        reset_cause = FW_RESET_IWDG;
    else if (csr & RCC_CSR_SFTRSTF)
        reset_cause = FW_RESET_SOFT;
    else
        reset_cause = FW_RESET_POWER;
    reset_marker = 0;
    RCC_CSR = csr | RCC_CSR_RMVF;
    clk = clock_init();
    RCC_AHB1ENR |= 0x7u;                    /* GPIOA, B, C */
    RCC_APB1ENR |= 0xFu;                    /* TIM2..TIM5 */
    RCC_APB2ENR |= 1u << 4;                 /* USART1 */
    /* the amplifier enable first: output low (off), pull-down as well */
    GPIO_BSRR(GPIOB_BASE) = 1u << (0 + 16);
    gpio_mode(GPIOB_BASE, 0, 1u, 2u);
    gpio_mode(GPIOC_BASE, 13, 0u, 1u);      /* e-stop: input, pull-up */
    emu = clk < 0;
    if (emu)
        tim_hz = QEMU_TIM_HZ;
    else
        tim_hz = clk ? SYS_HZ / 2u : HSI_HZ;
    /* TIM5: the free-running 32-bit device clock at 1 MHz */
    TIM_PSC(TIM5_BASE) = tim_hz / 1000000u - 1u;
    TIM_ARR(TIM5_BASE) = 0xFFFFFFFFu;
    TIM_EGR(TIM5_BASE) = 1u;
    TIM_CR1(TIM5_BASE) = TIM_CR1_CEN;
    board_gpio_af(GPIOA_BASE, 9, 7u);
    board_gpio_af(GPIOA_BASE, 10, 7u);
    uart_init(clk < 0 ? SYS_HZ / 2u : (clk ? SYS_HZ / 2u : HSI_HZ), 921600u);   /* serial.baud's default */
    NVIC_IPR8(IRQ_USART1) = 0x40u;          /* above the period interrupt */
    NVIC_ISER(IRQ_USART1 / 32) = 1u << (IRQ_USART1 % 32);
}

uint32_t board_reset_cause(void)
{
    return reset_cause;
}

uint32_t board_now_us(void)
{
    return TIM_CNT(TIM5_BASE);
}

/* The cycle clock: TIM2's count, unprescaled (84 MHz on a board, where it
 * restarts every period; 1 GHz free-running on qemu, where under -icount
 * shift=0 one tick is one guest instruction). qemu models no DWT. */
uint32_t board_cycles(void)
{
    return TIM_CNT(TIM2_BASE);
}

uint32_t board_cycles_hz(void)
{
    return tim_hz;
}

#define SCB_ICSR  REG(0xE000ED04u)
#define SCB_SHPR3 REG(0xE000ED20u)

void board_period_start(uint32_t period_us)
{
    period = period_us;
    TIM_CR1(TIM2_BASE) = 0u;
    TIM_PSC(TIM2_BASE) = 0u;
    TIM_ARR(TIM2_BASE) = emu ? 0xFFFFFFFFu : period_us * (tim_hz / 1000000u) - 1u;
    TIM_CNT(TIM2_BASE) = 0u;
    TIM_EGR(TIM2_BASE) = 1u;                /* load PSC and ARR */
    TIM_SR(TIM2_BASE) = 0u;
    if (emu) {
        /* SysTick priority 0 (the watchdog's stand-in), PendSV 0x80 */
        SCB_SHPR3 = (SCB_SHPR3 & 0x0000FFFFu) | (0x80u << 16);
        SYST_RVR = period_us * (SYS_HZ / 1000000u) - 1u;
        SYST_CVR = 0u;
        SYST_CSR = 7u;                      /* core clock, exception, enable */
    } else {
        TIM_DIER(TIM2_BASE) = 1u;           /* update interrupt */
        NVIC_IPR8(IRQ_TIM2) = 0x80u;
        NVIC_ISER(IRQ_TIM2 / 32) = 1u << (IRQ_TIM2 % 32);
    }
    TIM_CR1(TIM2_BASE) = TIM_CR1_CEN;
}

void board_period_stop(void)
{
    SYST_CSR = 0u;
    TIM_CR1(TIM2_BASE) = 0u;
    TIM_DIER(TIM2_BASE) = 0u;
    NVIC_ICER(IRQ_TIM2 / 32) = 1u << (IRQ_TIM2 % 32);
}

void fw_tim2_isr(void)
{
    TIM_SR(TIM2_BASE) = 0u;
    fw_period_isr();
}

void fw_pendsv_isr(void)
{
    fw_period_isr();
}

void fw_systick_isr(void)
{
    static uint32_t waited;                 /* SysTicks since the last period ran */
#ifdef FW_SOFT_WDOG
    if (soft_wdog_us > 0u) {
        if (soft_wdog_us <= period) {
            fw_force_safe();
            reset_marker = NOINIT_MAGIC;
            board_reset();
        }
        soft_wdog_us -= period;
    }
#endif
    if (fw_period_ready(++waited)) {
        waited = 0;
        SCB_ICSR = 1u << 28;                /* PENDSVSET: the period's work */
    }
}

void board_amp(int on)
{
    GPIO_BSRR(GPIOB_BASE) = on ? 1u : (1u << 16);
}

int board_estop_pin(void)
{
    return (GPIO_IDR(GPIOC_BASE) >> 13) & 1u;
}

void board_wdog_start(void)
{
    IWDG_KR = 0xCCCCu;                      /* start (LSI on) */
    IWDG_KR = 0x5555u;                      /* unlock PR, RLR */
    IWDG_PR = 1u;                           /* /8: 4 kHz */
    IWDG_RLR = WDOG_MS * 4u;
    IWDG_KR = 0xAAAAu;
#ifdef FW_SOFT_WDOG
    soft_wdog_us = WDOG_MS * 1000u;
#endif
}

void board_wdog_kick(void)
{
    IWDG_KR = 0xAAAAu;
#ifdef FW_SOFT_WDOG
    soft_wdog_us = WDOG_MS * 1000u;
#endif
}

void board_reset(void)
{
    __asm__ volatile("dsb" ::: "memory");
    SCB_AIRCR = AIRCR_SYSRESETREQ;
    __asm__ volatile("dsb" ::: "memory");
    for (;;) {
    }
}

uint32_t board_irq_save(void)
{
    uint32_t m;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(m) :: "memory");
    return m;
}

void board_irq_restore(uint32_t m)
{
    __asm__ volatile("msr primask, %0" :: "r"(m) : "memory");
}

void board_idle(void)
{
    __asm__ volatile("wfi");
}
