/* Memory of an STM32H743 (a typical Cortex-M7): 2 MB flash, 128 KB DTCM (stack), 512 KB AXI
   SRAM (.data, .bss) and 288 KB SRAM1-3 (.sram123: large buffers that do not fit beside the
   rest), and 32 MB of external SDRAM on the FMC as on the STM32H743I-EVAL board (.sdram: only
   the star identifier's state). The catalog image and the code stay in flash. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH   (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  DTCM    (rw)  : ORIGIN = 0x20000000, LENGTH = 128K
  AXISRAM (rw)  : ORIGIN = 0x24000000, LENGTH = 512K
  SRAM123 (rw)  : ORIGIN = 0x30000000, LENGTH = 288K
  SDRAM   (rw)  : ORIGIN = 0xC0000000, LENGTH = 32M
}

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array :
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data :
  {
    . = ALIGN(8);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > AXISRAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(8);
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > AXISRAM

  .sram123 (NOLOAD) :
  {
    . = ALIGN(8);
    __sram123_start = .;
    *(.sram123 .sram123.*)
    . = ALIGN(8);
    __sram123_end = .;
  } > SRAM123

  .sdram (NOLOAD) :
  {
    . = ALIGN(8);
    __sdram_start = .;
    *(.sdram .sdram.*)
    . = ALIGN(8);
    __sdram_end = .;
  } > SDRAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    . = . + 32K;
    _stack_top = .;
  } > DTCM
}
