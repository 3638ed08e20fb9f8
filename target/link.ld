/* Memory of QEMU's mps2-an386 (Cortex-M4) and mps2-an500 (Cortex-M7):
 * code in the SSRAM at 0, data, heap and stack in the SRAM at 0x20000000. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 2M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 1M
}
STACK_SIZE = 0x8000;
ENTRY(reset_handler)
SECTIONS
{
    .text : {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
        __preinit_array_start = .; KEEP(*(.preinit_array)) __preinit_array_end = .;
        __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .;
        __fini_array_start = .; KEEP(*(.fini_array*)) __fini_array_end = .;
    } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .data : { *(.data*) . = ALIGN(4); } > RAM
    .bss (NOLOAD) : {
        __bss_start__ = .;
        *(.bss*) *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM
    .stack (NOLOAD) : {
        . = ALIGN(8);
        __stack_limit = .;
        . += STACK_SIZE;
        __stack_top = .;
    } > RAM
    end = .;
    __end__ = .;
    _end = .;
}
