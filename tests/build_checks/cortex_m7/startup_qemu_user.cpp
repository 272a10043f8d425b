// Start-up for running the Cortex-M7 images under qemu-arm's Linux user mode (the same compiled
// core, only this file instead of startup.cpp): the ELF loader has already placed .data and
// zeroed .bss, .sram123 and .sdram, Linux has enabled the FPU and given a stack, so this runs
// the static constructors and main and leaves with main's result as the exit status.
extern "C" {
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();

// Linux exit_group(code) on 32-bit ARM (EABI: the call number in r7).
[[noreturn]] void zenith_m7_exit(int code) {
  register int r0 __asm("r0") = code;
  register int r7 __asm("r7") = 248;
  __asm volatile("svc #0" : : "r"(r0), "r"(r7) : "memory");
  for (;;) {
  }
}

[[noreturn]] void Reset_Handler() {
  for (auto* init = __init_array_start; init != __init_array_end; ++init) (*init)();
  zenith_m7_exit(main());
}

// A failed assert in the core ends the run with a status no step of main uses.
[[noreturn]] void __assert_func(const char*, int, const char*, const char*) { zenith_m7_exit(99); }
}
