/* SPDX-License-Identifier: BSD-3-Clause */
/* board.h: clocks, timers, pins and watchdogs of the reference firmware on an
 * STM32F405/F407/F446 (register level, no vendor HAL). Times in us unless
 * named otherwise.
 *
 * Pins (the README's wiring table):
 *   PA9/PA10  USART1 TX/RX (AF7): the host link
 *   PA6/PA7   TIM3 CH1/CH2 (AF2): quadrature encoder A/B (encoder mode)
 *   PB6       TIM4 CH1 (AF2): force PWM, duty = |F| / force full scale
 *   PB7       force direction (high: F_act > 0)
 *   PB0       amplifier enable, active high; input with pull-down at reset
 *             (an external pull-down holds it off while the MCU is in reset)
 *   PC13      e-stop, normally-closed contact to ground, internal pull-up:
 *             an open contact or a broken wire reads high = asserted */
#ifndef MW_FW_BOARD_H
#define MW_FW_BOARD_H

#include <stdint.h>

/* reset causes reported in IDENT */
#define FW_RESET_POWER 0u
#define FW_RESET_IWDG  1u   /* the independent watchdog (or its stand-in, below) */
#define FW_RESET_SOFT  2u   /* SYSRESETREQ by the firmware */

void     board_init(void);              /* clocks, the us clock, pins (amp off) */
uint32_t board_reset_cause(void);       /* FW_RESET_*, read once at boot */
uint32_t board_now_us(void);            /* free-running device clock [us] (TIM5, 32 bit) */
uint32_t board_cycles(void);            /* timer ticks since this period began */
uint32_t board_cycles_hz(void);         /* its rate [Hz] */
void     board_period_start(uint32_t period_us);  /* TIM2 update interrupt every period */
void     board_period_stop(void);
void     board_amp(int on);             /* PB0: the amplifier enable */
int      board_estop_pin(void);         /* 1 while PC13 reads the asserted level */
void     board_wdog_start(void);        /* IWDG, about 50 ms */
void     board_wdog_kick(void);
void     board_reset(void);             /* SYSRESETREQ, never returns */
uint32_t board_irq_save(void);          /* PRIMASK save and disable */
void     board_irq_restore(uint32_t m);
void     board_idle(void);              /* WFI */
void     board_gpio_af(uint32_t base, unsigned pin, unsigned af);  /* alternate function */

/* fw.c: the period interrupt; zero force and amplifier off (any context) */
void fw_period_isr(void);
void fw_force_safe(void);
/* on qemu (SysTick period): whether the period may run, after `waited` ticks */
int  fw_period_ready(uint32_t waited);

#endif
