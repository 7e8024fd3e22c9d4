/* SPDX-License-Identifier: BSD-3-Clause */
/* hw.h: the device side of the control period, one implementation per
 * firmware variant: hw_board.c (TIM3 quadrature encoder, TIM4 PWM and a
 * direction pin into a torque-mode amplifier) or hw_plant.c (the library's
 * plant model on the MCU, the virtual-plant variant). Forces in uN as in
 * frame.h (F_act, eq. 40 sign), positions in counts. Called from the period
 * interrupt only, except hw_init and hw_test. */
#ifndef MW_FW_HW_H
#define MW_FW_HW_H

#include <stdint.h>

#define FW_VARIANT_BOARD   0u
#define FW_VARIANT_VIRTUAL 1u
#define FW_FORCE_FULL_N    10.0   /* [N]: PWM duty 100 % (the amplifier's full scale) */

extern const uint8_t hw_variant;
extern const double  hw_delta_m;          /* encoder resolution [m/count] */

/* period_s: the control period T [s]; MW_OK or an mw error code */
int     hw_init(double period_s);
/* the start of a period: the virtual plant integrates the last period here */
void    hw_begin(void);
int32_t hw_counts(void);                  /* the encoder, sampled now [count] */
/* applies F_act [uN] while enable, else zero force; the amplifier enable pin follows */
void    hw_output(int32_t force_un, int enable);
/* the virtual plant's external force [N] (a test command); the board ignores it */
void    hw_test_force_ext(double f_n);
int     hw_fault(void);                   /* 1 if the device side failed (plant diverged) */

#endif
