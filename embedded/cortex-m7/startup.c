/* startup.c — vector table and reset for QEMU's mps2-an500 (Cortex-M7), bare metal.
 *
 * Reset order matters: the FPU must be enabled (CPACR CP10/CP11 full access) before any code
 * that may touch s/d registers — with -mfloat-abi=hard the compiler is free to use them for
 * plain copies too — so reset_handler is naked assembly up to that point, and only then calls C.
 * Output and exit go through Arm semihosting (semihost.h), which QEMU implements with
 * -semihosting; no UART driver is needed. */
#include <stdint.h>
#include <string.h>

#include "semihost.h"

extern uint32_t __stack_top;
extern uint32_t __data_start, __data_end, __data_load, __bss_start__, __bss_end__;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);
void reset_handler(void);
void reset_c(void);

/* Any fault or unexpected interrupt: report it and stop QEMU with a failure (a hang would only
 * show up as the script's timeout). */
void default_handler(void) {
  sh_write0("FAIL: unexpected exception (fault or interrupt)\n");
  sh_exit(1);
}

/* The Cortex-M vector table: initial SP, reset, then the 14 system exceptions (NMI, HardFault,
 * MemManage, BusFault, UsageFault, ..., SysTick). No device IRQs are enabled by the test. */
__attribute__((section(".vectors"), used)) void (*const vector_table[16])(void) = {
    (void (*)(void))(&__stack_top), reset_handler, default_handler, default_handler,
    default_handler, default_handler, default_handler, 0, 0, 0, 0, default_handler,
    default_handler, 0, default_handler, default_handler,
};

__attribute__((naked, noreturn)) void reset_handler(void) {
  __asm volatile(
      "ldr r0, =0xE000ED88\n"   /* SCB->CPACR */
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n" /* CP10, CP11: full access */
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"                    /* the FPU is usable from the next instruction */
      "ldr r0, =__stack_top\n"   /* QEMU sets SP from the vector table; a debugger may not */
      "mov sp, r0\n"
      "b reset_c\n");
}

void reset_c(void) {
  /* .data from its load address in "flash", .bss zeroed: before any C++ constructor. */
  memcpy(&__data_start, &__data_load, (size_t)((char*)&__data_end - (char*)&__data_start));
  memset(&__bss_start__, 0, (size_t)((char*)&__bss_end__ - (char*)&__bss_start__));
  for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();
  sh_exit(main() == 0 ? 0 : 1);
}
