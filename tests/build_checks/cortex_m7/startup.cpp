// Minimal Cortex-M7 start-up for the core link check: the vector table (initial stack pointer,
// reset and fault handlers), copying .data from flash, zeroing .bss, .sram123 and .sdram, the
// static constructors, then main. No clocks, caches, FMC (SDRAM) set-up or FPU enable beyond
// CPACR: enough to run the core's computation after reset.
#include <cstddef>
#include <cstdint>
#include <cstring>

extern "C" {
extern std::uint32_t _stack_top;
extern std::uint8_t __data_start, __data_end, __data_load;
extern std::uint8_t __bss_start, __bss_end, __sram123_start, __sram123_end, __sdram_start,
    __sdram_end;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();

// Written by main's caller; read with a debugger after the program stops.
volatile int zenith_m7_exit_code = -1;

[[noreturn]] void zenith_m7_halt() {
  for (;;) {
    __asm volatile("bkpt #0");
  }
}

void Default_Handler() { zenith_m7_halt(); }

[[noreturn]] void Reset_Handler() {
  // Full access to the FPU (CP10, CP11) before any floating-point instruction.
  volatile std::uint32_t& cpacr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  cpacr = cpacr | (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");
  std::memcpy(&__data_start, &__data_load, static_cast<std::size_t>(&__data_end - &__data_start));
  std::memset(&__bss_start, 0, static_cast<std::size_t>(&__bss_end - &__bss_start));
  std::memset(&__sram123_start, 0, static_cast<std::size_t>(&__sram123_end - &__sram123_start));
  std::memset(&__sdram_start, 0, static_cast<std::size_t>(&__sdram_end - &__sdram_start));
  for (auto* init = __init_array_start; init != __init_array_end; ++init) (*init)();
  zenith_m7_exit_code = main();
  zenith_m7_halt();
}

// A failed assert in the core stops the program where a debugger sees it (newlib's version
// would print through stdio).
[[noreturn]] void __assert_func(const char*, int, const char*, const char*) { zenith_m7_halt(); }

// The first 16 entries of the Cortex-M vector table: the stack and the system exceptions.
using Handler = void (*)();
__attribute__((section(".isr_vector"), used)) const Handler zenith_m7_vectors[16] = {
    reinterpret_cast<Handler>(&_stack_top),
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    Default_Handler,  // SysTick
};
}
