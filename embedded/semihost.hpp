// Semihosting (ARM's debug-monitor calls, which qemu implements) for the embedded tier's
// programs: SYS_WRITE0 (a NUL-terminated text to the host) and SYS_EXIT.
#pragma once

namespace azimuth_embedded {

inline int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
inline void writeText(const char* s) {
  semihost(0x04, s);
}
/// SYS_EXIT with ADP_Stopped_ApplicationExit (exit status 0) or ADP_Stopped_RunTimeErrorUnknown.
[[noreturn]] inline void exitWith(int code) {
  semihost(0x18, reinterpret_cast<const void*>(code == 0 ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

}  // namespace azimuth_embedded
