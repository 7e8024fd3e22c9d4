/* SPDX-License-Identifier: BSD-3-Clause */
/* hw_board.c: the board's encoder and force output (hw.h), register level.
 * Encoder: TIM3 in encoder mode 3 (SMCR SMS = 011: counts on both edges of
 * both channels, x4), inputs filtered (ICxF = 3: 8 equal samples at
 * f_CK_INT = 84 MHz, so a glitch under ~95 ns is ignored); the 16-bit count is extended to 32 bits
 * by its signed difference every period, exact while the shaft moves less
 * than 32767 counts per period. Output: TIM4 CH1 PWM at 20 kHz (PB6) with
 * the sign on PB7, duty = |F_act| / FW_FORCE_FULL_N; the amplifier enable on
 * PB0 (board.c). qemu models neither encoder mode nor PWM output: this file
 * is compiled and size-checked there, only a board exercises it. */
#include "regs.h"
#include "board.h"
#include "hw.h"
#include "mwidth/errors.h"

#define PWM_HZ 20000u

const uint8_t hw_variant = FW_VARIANT_BOARD;
const double  hw_delta_m = 52.5e-6;   /* set for the encoder fitted: m per count (x4) */

static uint16_t last_cnt;
static int32_t  counts;
static uint32_t pwm_arr;

int hw_init(double period_s)
{
    (void)period_s;
    board_gpio_af(GPIOA_BASE, 6, 2u);         /* TIM3 CH1: encoder A */
    board_gpio_af(GPIOA_BASE, 7, 2u);         /* TIM3 CH2: encoder B */
    TIM_CR1(TIM3_BASE) = 0u;
    TIM_CCMR1(TIM3_BASE) = (1u << 0) | (3u << 4) | (1u << 8) | (3u << 12);  /* CC1S=CC2S=01 (TI1, TI2), IC1F=IC2F=3 */
    TIM_CCER(TIM3_BASE) = 0u;                 /* both non-inverted */
    TIM_SMCR(TIM3_BASE) = 3u;                 /* SMS = 011: encoder mode 3 */
    TIM_ARR(TIM3_BASE) = 0xFFFFu;
    TIM_CNT(TIM3_BASE) = 0u;
    TIM_CR1(TIM3_BASE) = TIM_CR1_CEN;
    last_cnt = 0u;
    counts = 0;
    /* TIM4 CH1 PWM mode 1, preloaded; PB7 the sign, output low */
    board_gpio_af(GPIOB_BASE, 6, 2u);
    GPIO_BSRR(GPIOB_BASE) = 1u << (7 + 16);
    GPIO_MODER(GPIOB_BASE) = (GPIO_MODER(GPIOB_BASE) & ~(3u << 14)) | (1u << 14);
    pwm_arr = board_cycles_hz() / PWM_HZ - 1u;
    TIM_CR1(TIM4_BASE) = 0u;
    TIM_PSC(TIM4_BASE) = 0u;
    TIM_ARR(TIM4_BASE) = pwm_arr;
    TIM_CCR1(TIM4_BASE) = 0u;
    TIM_CCMR1(TIM4_BASE) = (6u << 4) | (1u << 3);   /* OC1M = 110, OC1PE */
    TIM_CCER(TIM4_BASE) = 1u;                 /* CC1E */
    TIM_EGR(TIM4_BASE) = 1u;
    TIM_CR1(TIM4_BASE) = TIM_CR1_ARPE | TIM_CR1_CEN;
    return MW_OK;
}

void hw_begin(void)
{
}

int32_t hw_counts(void)
{
    uint16_t c = (uint16_t)TIM_CNT(TIM3_BASE);
    counts += (int16_t)(uint16_t)(c - last_cnt);
    last_cnt = c;
    return counts;
}

void hw_output(int32_t force_un, int enable)
{
    uint32_t duty = 0u;
    if (enable) {
        double f = (double)(force_un < 0 ? -(int64_t)force_un : (int64_t)force_un) * 1e-6;
        duty = f >= FW_FORCE_FULL_N ? pwm_arr + 1u
                                    : (uint32_t)(f / FW_FORCE_FULL_N * (double)(pwm_arr + 1u));
        GPIO_BSRR(GPIOB_BASE) = force_un >= 0 ? (1u << 7) : (1u << (7 + 16));
    }
    TIM_CCR1(TIM4_BASE) = duty;   /* zero duty before the enable goes low */
    board_amp(enable);
}

void hw_test_force_ext(double f_n)
{
    (void)f_n;
}

int hw_fault(void)
{
    return 0;
}
