/* qemu MPS2-AN386: 4 MB SSRAM at 0 (code and data), 4 MB RAM at 0x20000000 (stack). */
MEMORY {
  SSRAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS {
  .text : {
    KEEP(*(.vectors))
    *(.text*)
    *(.rodata*)
    KEEP(*(.init))
    KEEP(*(.fini))
  } > SSRAM
  .ARM.exidx : { *(.ARM.exidx*) } > SSRAM
  .init_array : {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > SSRAM
  .data : { *(.data*) } > SSRAM
  .bss (NOLOAD) : {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > SSRAM
  end = .;
  __stack_bottom = ORIGIN(RAM) + LENGTH(RAM) - 64K;
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
