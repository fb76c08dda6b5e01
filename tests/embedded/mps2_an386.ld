/* Linker script for QEMU's mps2-an386 (Cortex-M4F): code in ZBT SSRAM1 at 0x0 (where the
 * vector table must be), data in SSRAM2/3 at 0x20000000. The lengths are those of a common
 * 168 MHz Cortex-M4F part (STM32F407: 1 MiB flash, 128 KiB SRAM), so a firmware that would not
 * fit there fails to link here. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
ENTRY(reset_handler)
_stack_top = ORIGIN(RAM) + LENGTH(RAM);
_stack_size = 24K;  /* reserved below _stack_top (fsmc_create needs about 18 KB); the link fails if data+bss leave less */

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text .text.*) *(.glue_7 .glue_7t) } > FLASH
  .rodata : { *(.rodata .rodata.*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx .ARM.exidx.*) } > FLASH
  _data_load = LOADADDR(.data);
  .data : ALIGN(8) { _data_start = .; *(.data .data.*) . = ALIGN(8); _data_end = .; } > RAM AT > FLASH
  .bss (NOLOAD) : ALIGN(8) { _bss_start = .; *(.bss .bss.* COMMON) . = ALIGN(8); _bss_end = .; } > RAM
  /* Not cleared by the startup code and not in the image: survives a reset. */
  .uninit (NOLOAD) : ALIGN(8) { *(.uninit .uninit.*) } > RAM
  . = ALIGN(8);
  _ram_used_end = .;
  ASSERT(_ram_used_end + _stack_size <= _stack_top, "RAM: data + bss + uninit + stack do not fit")
}
