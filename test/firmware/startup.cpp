// SPDX-License-Identifier: BSD-3-Clause
// Start-up of the bare-metal image for QEMU's mps2-an386: the vector table, Reset_Handler
// (copy .data, zero .bss, enable the FPU, semihosting handles, static constructors) and the
// hooks newlib wants when its crt0 is left out.
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start__, __bss_end__, __stack_top;
void initialise_monitor_handles();
void __libc_init_array();
int main();
void _init() {}
void _fini() {}

[[noreturn]] void Reset_Handler() {
  std::memcpy(&__data_start, &__data_load, std::size_t(&__data_end - &__data_start) * 4);
  std::memset(&__bss_start__, 0, std::size_t(&__bss_end__ - &__bss_start__) * 4);
  volatile std::uint32_t& cpacr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88);
  cpacr = cpacr | (0xFu << 20);  // CP10, CP11: full access to the FPU
  asm volatile("dsb\n isb" ::: "memory");
  initialise_monitor_handles();
  __libc_init_array();
  std::exit(main());
}

[[noreturn]] void Default_Handler() { std::_Exit(3); }

__attribute__((section(".vectors"), used)) const void* const vector_table[16] = {
    &__stack_top,
    reinterpret_cast<const void*>(&Reset_Handler),
    reinterpret_cast<const void*>(&Default_Handler),  // NMI
    reinterpret_cast<const void*>(&Default_Handler),  // HardFault
    reinterpret_cast<const void*>(&Default_Handler),  // MemManage
    reinterpret_cast<const void*>(&Default_Handler),  // BusFault
    reinterpret_cast<const void*>(&Default_Handler),  // UsageFault
};
}
