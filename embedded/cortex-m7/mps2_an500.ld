/* mps2_an500.ld — memory map of QEMU's mps2-an500 (Cortex-M7, Arm AN500 FPGA image):
 *   ZBT SSRAM1   0x00000000, 4 MB: code and read-only data (stands in for the MCU's flash;
 *                the vector table must sit at 0x0, where VTOR points at reset)
 *   ZBT SSRAM2/3 0x20000000, 4 MB: .data, .bss, the stack
 * QEMU loads the ELF's LMAs, so .data is stored after .text and copied by reset_handler (as on
 * a real flash part). Sizes are QEMU's; an STM32H7 (2 MB flash, 128 KB DTCM) fits everything
 * this image needs (see docs/onboard-mcu.md for the figures). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack: the top of RAM, growing down. Its size is only a reservation checked at link
 * time (and the region the self-test paints to measure stack high-water marks). */
__stack_size = 32K;
__stack_top = ORIGIN(RAM) + LENGTH(RAM);

ENTRY(reset_handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Unwind tables: none with -fno-exceptions in our code; newlib/libgcc may still carry some. */
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH

  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > RAM

  /* newlib's _sbrk (libnosys) grows the heap from `end`; the self-test fails if anything on the
   * estimator path allocates, so this heap only serves newlib itself, if at all. */
  end = .;
  _end = .;

  ASSERT(__bss_end__ + __stack_size <= __stack_top, "RAM: no space left for the stack")
  __stack_limit = __stack_top - __stack_size;
}
