// Minimal start-up for qemu's MPS2-AN386 (Cortex-M4F): vector table at 0, the image in the 4 MB
// of SSRAM at 0 (qemu loads the ELF there, so .data needs no copy), the stack at the top of the
// RAM at 0x20000000. The reset handler zeroes .bss, paints the stack (for the high-water mark),
// enables the FPU, runs the static constructors and calls main(); when main() returns, qemu exits
// with its status (semihosting).
#include <cstdint>

extern "C" {
extern std::uint32_t __bss_start__, __bss_end__, __stack_bottom, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
void Reset_Handler();
void Default_Handler() {
  for (;;) {
  }
}
/// SysTick's exception: a program that uses SysTick defines it (embedded/cost.cpp).
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
}

__attribute__((section(".vectors"), used)) void (*const g_vectors[16])() = {
    reinterpret_cast<void (*)()>(&__stack_top),
    Reset_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,
    Default_Handler,
    nullptr,
    Default_Handler,
    SysTick_Handler};

extern "C" __attribute__((naked, noreturn)) void Reset_Handler() {
  asm volatile(
      // Paint the stack below the current stack pointer (nothing is on it yet).
      "ldr r0, =__stack_bottom\n"
      "mov r1, sp\n"
      "ldr r2, =0xdeadbeef\n"
      "1: cmp r0, r1\n"
      "bhs 2f\n"
      "str r2, [r0], #4\n"
      "b 1b\n"
      "2: bl azimuth_start\n"
      "b .\n");
}

extern "C" __attribute__((used, noreturn)) void azimuth_start() {
  for (std::uint32_t* p = &__bss_start__; p < &__bss_end__; ++p) *p = 0;
  // CPACR: full access to CP10 and CP11 (the FPU).
  volatile std::uint32_t* cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  for (auto* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int status = main();
  // A main() that returns ends the run: semihosting SYS_EXIT (ADP_Stopped_ApplicationExit for
  // status 0, ADP_Stopped_RunTimeErrorUnknown otherwise), which qemu turns into its exit status.
  register int r0 asm("r0") = 0x18;
  register std::uint32_t r1 asm("r1") = status == 0 ? 0x20026u : 0x20023u;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  for (;;) {
  }
}
