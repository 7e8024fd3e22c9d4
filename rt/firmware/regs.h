/* SPDX-License-Identifier: BSD-3-Clause */
/* regs.h: the STM32F405/F407/F446 registers the reference firmware touches,
 * by address (RM0090 / RM0390 and the Cortex-M4 core). No vendor headers:
 * each peripheral is a base address and the offsets used. */
#ifndef MW_FW_REGS_H
#define MW_FW_REGS_H

#include <stdint.h>

#define REG(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* ---- core ---------------------------------------------------------------- */
#define SYST_CSR    REG(0xE000E010u)
#define SYST_RVR    REG(0xE000E014u)
#define SYST_CVR    REG(0xE000E018u)
#define NVIC_ISER(n) REG(0xE000E100u + 4u * (n))
#define NVIC_ICER(n) REG(0xE000E180u + 4u * (n))
#define NVIC_IPR8(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (n)))
#define SCB_VTOR    REG(0xE000ED08u)
#define SCB_AIRCR   REG(0xE000ED0Cu)
#define SCB_CPACR   REG(0xE000ED88u)
#define SCB_DEMCR   REG(0xE000EDFCu)
#define DWT_CTRL    REG(0xE0001000u)
#define DWT_CYCCNT  REG(0xE0001004u)
#define AIRCR_SYSRESETREQ 0x05FA0004u   /* VECTKEY | SYSRESETREQ */

/* ---- RCC, flash ------------------------------------------------------------ */
#define RCC_BASE    0x40023800u
#define RCC_CR      REG(RCC_BASE + 0x00u)
#define RCC_PLLCFGR REG(RCC_BASE + 0x04u)
#define RCC_CFGR    REG(RCC_BASE + 0x08u)
#define RCC_AHB1ENR REG(RCC_BASE + 0x30u)
#define RCC_APB1ENR REG(RCC_BASE + 0x40u)
#define RCC_APB2ENR REG(RCC_BASE + 0x44u)
#define RCC_CSR     REG(RCC_BASE + 0x74u)
#define RCC_CR_HSIRDY  (1u << 1)
#define RCC_CR_PLLON   (1u << 24)
#define RCC_CR_PLLRDY  (1u << 25)
#define RCC_CSR_RMVF   (1u << 24)
#define RCC_CSR_SFTRSTF (1u << 28)
#define RCC_CSR_IWDGRSTF (1u << 29)
#define FLASH_ACR   REG(0x40023C00u)

/* ---- GPIO ------------------------------------------------------------------- */
#define GPIOA_BASE  0x40020000u
#define GPIOB_BASE  0x40020400u
#define GPIOC_BASE  0x40020800u
#define GPIO_MODER(b)   REG((b) + 0x00u)
#define GPIO_OTYPER(b)  REG((b) + 0x04u)
#define GPIO_OSPEEDR(b) REG((b) + 0x08u)
#define GPIO_PUPDR(b)   REG((b) + 0x0Cu)
#define GPIO_IDR(b)     REG((b) + 0x10u)
#define GPIO_BSRR(b)    REG((b) + 0x18u)
#define GPIO_AFR(b, i)  REG((b) + 0x20u + 4u * (i))

/* ---- timers (TIM2..TIM5 share the layout) --------------------------------- */
#define TIM2_BASE   0x40000000u
#define TIM3_BASE   0x40000400u
#define TIM4_BASE   0x40000800u
#define TIM5_BASE   0x40000C00u
#define TIM_CR1(b)   REG((b) + 0x00u)
#define TIM_SMCR(b)  REG((b) + 0x08u)
#define TIM_DIER(b)  REG((b) + 0x0Cu)
#define TIM_SR(b)    REG((b) + 0x10u)
#define TIM_EGR(b)   REG((b) + 0x14u)
#define TIM_CCMR1(b) REG((b) + 0x18u)
#define TIM_CCER(b)  REG((b) + 0x20u)
#define TIM_CNT(b)   REG((b) + 0x24u)
#define TIM_PSC(b)   REG((b) + 0x28u)
#define TIM_ARR(b)   REG((b) + 0x2Cu)
#define TIM_CCR1(b)  REG((b) + 0x34u)
#define TIM_CR1_CEN  (1u << 0)
#define TIM_CR1_ARPE (1u << 7)

/* ---- USART1 -------------------------------------------------------------- */
#define USART1_BASE 0x40011000u
#define USART_SR(b)  REG((b) + 0x00u)
#define USART_DR(b)  REG((b) + 0x04u)
#define USART_BRR(b) REG((b) + 0x08u)
#define USART_CR1(b) REG((b) + 0x0Cu)
#define USART_SR_ORE  (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE  (1u << 7)
#define USART_CR1_RE     (1u << 2)
#define USART_CR1_TE     (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE  (1u << 7)
#define USART_CR1_UE     (1u << 13)

/* ---- IWDG ----------------------------------------------------------------- */
#define IWDG_KR     REG(0x40003000u)
#define IWDG_PR     REG(0x40003004u)
#define IWDG_RLR    REG(0x40003008u)

/* IRQ numbers (position in the vector table after the 16 core entries) */
#define IRQ_TIM2    28
#define IRQ_TIM5    50
#define IRQ_USART1  37
#define IRQ_COUNT   82

#endif
