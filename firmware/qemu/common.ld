/* Sections shared by the board linker scripts (included after MEMORY). */
ENTRY(Reset_Handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.isr_vector))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*); __exidx_end = .; } > FLASH

    .init_array : { __init_array_start = .; KEEP(*(.init_array*)); __init_array_end = .; } > FLASH
    .fini_array : { __fini_array_start = .; KEEP(*(.fini_array*)); __fini_array_end = .; } > FLASH
    __preinit_array_start = .;
    __preinit_array_end = .;

    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        __bss_start__ = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
        __bss_end__ = .;
    } > RAM

    /* Heap (newlib's _sbrk grows from `end`) up to the stack. */
    . = ALIGN(8);
    end = .;
    _end = .;
    __end__ = .;

    _estack = ORIGIN(RAM) + LENGTH(RAM);
    __stack = _estack;
    __StackTop = _estack;
    __StackLimit = _estack - STACK_SIZE;
    __HeapLimit = __StackLimit;
    ASSERT(end <= __StackLimit, "RAM overflow: .data + .bss + stack do not fit")
}
