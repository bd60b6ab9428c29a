/* boards/mps2-an500/mps2-an500.ld — memory map of QEMU's mps2-an500 (ARM MPS2 + AN500, Cortex-M7).
 * QEMU (hw/arm/mps2.c) gives this board ZBT SSRAM1 at 0x00000000 (4 MB, where the core fetches its
 * vector table: used here as the "flash", code and constants) and ZBT SSRAM2/3 at 0x20000000
 * (4 MB: data, bss, the start-up heap, the stack). -kernel loads the ELF's segments; .data is
 * still copied from its load address by the reset handler, as on a part with real flash. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)

_stack_size = 64K;
_heap_size  = 16K;   /* start-up only: _sbrk refuses every request once the cycle runs (sbrk.cpp) */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text : {
    *(.text .text.*)
    KEEP(*(.init)) KEEP(*(.fini))
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*)) PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH

  _data_load = LOADADDR(.data);
  .data : ALIGN(8) { _data_start = .; *(.data .data.*) . = ALIGN(8); _data_end = .; } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(8) { _bss_start = .; *(.bss .bss.*) *(COMMON) . = ALIGN(8); _bss_end = .; } > RAM

  .heap (NOLOAD) : ALIGN(8) { _heap_start = .; . += _heap_size; _heap_end = .; } > RAM
  .stack (NOLOAD) : ALIGN(8) { _stack_bottom = .; . += _stack_size; _stack_top = .; } > RAM
}
