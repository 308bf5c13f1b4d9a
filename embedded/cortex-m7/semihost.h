/* semihost.h — the three Arm semihosting calls the self-test needs (Arm "Semihosting for
 * AArch32 and AArch64", v3): BKPT 0xAB with the operation in r0 and its argument in r1.
 * Without a debugger or QEMU's -semihosting these trap (HardFault), so this image is for the
 * emulator or a probe, not for flying. */
#ifndef RELALT_M7_SEMIHOST_H
#define RELALT_M7_SEMIHOST_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

static inline uintptr_t sh_call(uintptr_t op, const void* arg) {
  register uintptr_t r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/* SYS_WRITE0: a NUL-terminated string to the host's stdout. */
static inline void sh_write0(const char* s) { sh_call(0x04, s); }

/* SYS_EXIT with ADP_Stopped_ApplicationExit (QEMU exits 0) or ADP_Stopped_RunTimeErrorUnknown
 * (QEMU exits 1). On AArch32 SYS_EXIT takes the reason in r1 itself, not a pointer. */
__attribute__((noreturn)) static inline void sh_exit(int code) {
  sh_call(0x18, (const void*)(uintptr_t)(code == 0 ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

#ifdef __cplusplus
}
#endif

#endif
