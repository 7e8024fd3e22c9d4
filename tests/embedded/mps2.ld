/* mps2.ld: memory map shared by qemu's mps2-an386 (Cortex-M4) and mps2-an500
 * (Cortex-M7): code in ZBT SSRAM1 at 0 (where the vector table must be at
 * reset), data and stack in ZBT SSRAM2/3 at 0x20000000, 4 MiB each. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset_handler)
SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > CODE
    .text    : { *(.text .text.*) *(.rodata .rodata.*) } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .data    : { *(.data .data.*) } > RAM
    .bss (NOLOAD) : { __bss_start = .; *(.bss .bss.*) *(COMMON); . = ALIGN(4); __bss_end = .; } > RAM
    end = .;
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
