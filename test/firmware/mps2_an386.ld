/* ARM MPS2 AN386 (Cortex-M4F) as QEMU emulates it: 4 MiB code memory at 0x0, 4 MiB SRAM at
   0x20000000. Vector table first; .data loaded from code memory; the heap (newlib's _sbrk,
   set-up only) runs up from the end of .bss to the stack. */
MEMORY
{
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  SRAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 64K;
ENTRY(Reset_Handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > CODE

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  .init_array :
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > CODE
  .fini_array :
  {
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    PROVIDE_HIDDEN(__fini_array_end = .);
  } > CODE
  __preinit_array_start = .;
  __preinit_array_end = .;

  .data :
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > SRAM AT > CODE
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > SRAM

  end = .;
  __end__ = .;
  __stack_limit = ORIGIN(SRAM) + LENGTH(SRAM) - STACK_SIZE;
  __stack_top = ORIGIN(SRAM) + LENGTH(SRAM);
  __heap_limit = __stack_limit;
}
