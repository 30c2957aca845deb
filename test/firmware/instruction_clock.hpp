// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Instructions executed, read from SysTick. Under `qemu-system-arm -icount shift=0` the
// virtual clock advances 1 ns per guest instruction, and SysTick (processor clock source)
// counts the mps2-an386 system clock of 25 MHz on it: one tick per 40 instructions. The
// test checks this against a loop of known length (known_loop.S).
#include <cstdint>

namespace parakin::firmware {

class InstructionClock {
 public:
  static constexpr std::uint32_t instructions_per_tick = 40;  // 1 ns per instruction / 25 MHz

  /// Starts SysTick free-running over its 24 bits (an interval must stay under 2^24 ticks,
  /// 671 M instructions).
  static void start() {
    reg(0x14) = 0x00FFFFFF;  // SYST_RVR
    reg(0x18) = 0;           // SYST_CVR
    reg(0x10) = 0x5;         // SYST_CSR: enable, processor clock, no interrupt
  }
  /// The tick count (counts up, modulo 2^24).
  static std::uint32_t now() { return (0x00FFFFFFu - reg(0x18)) & 0x00FFFFFFu; }
  static std::uint32_t instructions_between(std::uint32_t from, std::uint32_t to) {
    return ((to - from) & 0x00FFFFFFu) * instructions_per_tick;
  }

 private:
  static volatile std::uint32_t& reg(std::uint32_t offset) {
    return *reinterpret_cast<volatile std::uint32_t*>(0xE000E000u + offset);
  }
};

}  // namespace parakin::firmware
