/* SPDX-License-Identifier: BSD-3-Clause */
/* stm32f4.ld: STM32F405/F407/F446 memory map for the reference firmware:
 * 1 MiB flash at 0x08000000 (vector table first: the reset SP and handler),
 * 128 KiB SRAM at 0x20000000 (.data copied from flash, .bss zeroed by
 * startup.c; .noinit survives a reset: the watchdog's reset marker). The F446
 * has 512 KiB flash: the images are far smaller. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
ENTRY(fw_reset)
_stack_size = 8K;
SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > FLASH
    .text    : { *(.text .text.*) *(.rodata .rodata.*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _data_load = LOADADDR(.data);
    .data : { _data_start = .; *(.data .data.*) . = ALIGN(4); _data_end = .; } > RAM AT > FLASH
    .bss (NOLOAD) : { _bss_start = .; *(.bss .bss.*) *(COMMON); . = ALIGN(4); _bss_end = .; } > RAM
    .noinit (NOLOAD) : { *(.noinit .noinit.*) . = ALIGN(8); } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); _stack_bottom = .; . += _stack_size; _stack_top = .; } > RAM
    end = .;
}
