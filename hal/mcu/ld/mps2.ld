/* Memory map of the MPS2 FPGA images QEMU emulates (AN385 Cortex-M3, AN386 Cortex-M4F): 4 MiB of
 * ZBT SSRAM at 0x00000000 used as flash (code, constants, the embedded trace), 4 MiB at 0x20000000
 * as RAM. The stack is a fixed region at the end of .bss (BRACELET_STACK_SIZE, default 16 KiB); there
 * is no heap (_sbrk always fails). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
__stack_size__ = DEFINED(BRACELET_STACK_SIZE) ? BRACELET_STACK_SIZE : 16K;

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
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH
  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);
  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM
  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_bottom__ = .;
    . = . + __stack_size__;
    __stack_top__ = .;
  } > RAM
  /DISCARD/ : { *(.fini_array*) *(.preinit_array*) }
}
