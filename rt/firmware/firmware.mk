# SPDX-License-Identifier: BSD-3-Clause
# rt/firmware/firmware.mk: the reference firmware for an STM32F405/F407/F446
# (included by the top-level Makefile).
#
#   make firmware   both variants, build/firmware/{board,virtual}/mwidth-fw.{elf,bin}:
#                   board   = TIM3 encoder, TIM4 PWM, the IWDG
#                   virtual = the library's plant model in place of the encoder
#                             and the output, and the IWDG's stand-in qemu runs
#                   then prints their sizes (text/data/bss) and the deepest
#                   stack frames (-fstack-usage)
#   make check-hil  the virtual image in qemu-system-arm -M netduinoplus2 (an
#                   STM32F405) against the host side of the link (tests/hil/)
#
# Both link libmwidth-core.a cross-built for Cortex-M4F by lib/core.mk's rule
# ($(EMB)/m4); the virtual variant adds the plant model, lib/sim/plant.c, with
# lib/model/device.c and lib/model/expm.c (the plant's matrix exponential).

FW      := $(B)/firmware
FW_VARIANTS := board virtual
FW_SRC_board   := rt/firmware/hw_board.c
FW_SRC_virtual := rt/firmware/hw_plant.c lib/sim/plant.c lib/model/device.c lib/model/expm.c
FW_DEFS_board   :=
FW_DEFS_virtual := -DFW_VIRTUAL_PLANT -DFW_SOFT_WDOG
FW_COMMON := rt/firmware/startup.c rt/firmware/board.c rt/firmware/uart.c rt/firmware/fw.c \
             rt/link.c rt/frame.c
FW_HDR    := $(wildcard rt/firmware/*.h) rt/link.h rt/frame.h $(LIB_HDR)
FW_BUILD_ID := $(shell git rev-parse --short=8 HEAD 2>/dev/null || echo 0)
FW_CFLAGS := $(EMB_FLAGS_m4) -std=c99 -pedantic -Wall -Wextra -Werror -O2 -g -ffreestanding \
             -ffp-contract=off -ffunction-sections -fdata-sections -fstack-usage \
             -Ilib/include $(MW_LAYER_INC) -Irt -Irt/firmware \
             -DFW_VERSION='"$(VERSION)"' -DFW_BUILD_ID=0x$(FW_BUILD_ID)u
FW_LDFLAGS := -nostdlib -T rt/firmware/stm32f4.ld -Wl,--gc-sections
FW_LDLIBS  := -lm -lc -lgcc

define FW_VARIANT_RULES
$(FW)/$(1)/%.o: %.c $(FW_HDR)
	@mkdir -p $$(@D)
	$(EMB_CC) $(FW_CFLAGS) $(FW_DEFS_$(1)) -c $$< -o $$@
$(FW)/$(1)/mwidth-fw.elf: $(patsubst %.c,$(FW)/$(1)/%.o,$(FW_COMMON) $(FW_SRC_$(1))) \
                          $(EMB)/m4/libmwidth-core.a rt/firmware/stm32f4.ld
	$(EMB_CC) $(EMB_FLAGS_m4) $(FW_LDFLAGS) -Wl,-Map,$$(@:.elf=.map) -o $$@ \
	    $$(filter %.o,$$^) $(EMB)/m4/libmwidth-core.a $(FW_LDLIBS)
$(FW)/$(1)/mwidth-fw.bin: $(FW)/$(1)/mwidth-fw.elf
	arm-none-eabi-objcopy -O binary $$< $$@
endef
$(foreach v,$(FW_VARIANTS),$(eval $(call FW_VARIANT_RULES,$(v))))

FW_IMAGES := $(foreach v,$(FW_VARIANTS),$(FW)/$(v)/mwidth-fw.elf $(FW)/$(v)/mwidth-fw.bin)

.PHONY: firmware check-hil
firmware: $(FW_IMAGES)
	@python3 rt/firmware/fwsize.py --su=$(EMB)/m4/lib $(foreach v,$(FW_VARIANTS),$(FW)/$(v)/mwidth-fw.elf)

check-hil: firmware $(B)/tests/hil/replay $(RTD)
	python3 tests/hil/run_hil.py --qemu $(EMB_QEMU) --image $(FW)/virtual/mwidth-fw.elf \
	    --replay $(B)/tests/hil/replay --rtd $(RTD) --json $(FW)/hil.json

$(B)/tests/hil/replay: tests/hil/replay.c $(CORE_A) rt/frame.c rt/frame.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) -Irt $< rt/frame.c -o $@ $(CORE_A) -lm
