// SPDX-License-Identifier: BSD-3-Clause
// The emulator test's image: runs the estimation cycle in float on every sample of
// counts.bin (host file, read through semihosting) and prints, per cycle, the verdict, the
// pose (IEEE bits in hex, exact), the instructions the cycle took, its calls to software
// double routines and its stack use. firmware_host compares the output with the double
// reference. Line formats: firmware_host.cpp.
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "estimation_cycle.hpp"
#include "instruction_clock.hpp"
#include "parakin/model/builtin.hpp"
#include "soft_double.hpp"

extern "C" std::uint32_t known_loop(std::uint32_t n);
extern "C" std::uint32_t __stack_limit;

namespace {

using parakin::firmware::InstructionClock;
constexpr std::uint32_t paint = 0xC5C5C5C5u;

// Stack painting: every word from the stack's limit up to the current stack pointer gets
// the pattern; after the work, the lowest word that lost it is the high-water mark.
__attribute__((always_inline)) inline std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}
__attribute__((always_inline)) inline void paint_stack(std::uint32_t* from, std::uint32_t* sp) {
  for (volatile std::uint32_t* p = from; p < sp; ++p) *p = paint;
}
std::uint32_t* lowest_touched(std::uint32_t* sp) {
  std::uint32_t* p = &__stack_limit;
  while (p < sp && *p == paint) ++p;
  return p;
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

std::uint32_t soft_double_total() {
  std::uint32_t n = 0;
  for (int k = 0; k < parakin::firmware::soft_double_routines; ++k) n += soft_double_calls[k];
  return n;
}

}  // namespace

int main() {
  using namespace parakin;
  InstructionClock::start();
  for (std::uint32_t n : {1000000u, 3000000u}) {
    const std::uint32_t t0 = InstructionClock::now();
    known_loop(n);
    const std::uint32_t t1 = InstructionClock::now();
    std::printf("K %" PRIu32 " %" PRIu32 "\n", n, InstructionClock::instructions_between(t0, t1));
  }

  std::FILE* in = std::fopen("counts.bin", "rb");
  if (!in) {
    std::printf("emulated_run: cannot open counts.bin (semihosting, QEMU's working directory)\n");
    return 1;
  }
  // Set-up, not counted: the model in float and the monitor.
  const Model<float> model = rsi_nominal_model().cast<float>();
  auto* monitor = new fault::Monitor<float>(model, firmware::monitor_options());

  std::uint32_t soft_calls_by_routine[firmware::soft_double_routines] = {};
  firmware::Sample sample;
  std::uint32_t* sp = stack_pointer();
  std::uint32_t* touched = &__stack_limit;
  for (int cycle = 0; std::fread(&sample, sizeof sample, 1, in) == 1; ++cycle) {
    paint_stack(touched, sp);
    const std::uint32_t soft_before = soft_double_total();
    for (int k = 0; k < firmware::soft_double_routines; ++k) soft_calls_by_routine[k] -= soft_double_calls[k];
    const std::uint32_t t0 = InstructionClock::now();
    const fault::MonitorStatus<float>& s = firmware::estimation_cycle(*monitor, sample);
    const std::uint32_t t1 = InstructionClock::now();
    const std::uint32_t soft = soft_double_total() - soft_before;
    for (int k = 0; k < firmware::soft_double_routines; ++k) soft_calls_by_routine[k] += soft_double_calls[k];
    touched = lowest_touched(sp);
    std::printf("C %d %" PRIu32 " %" PRIu32 " %u %d %d %d %d %d %d %d %d", cycle,
                InstructionClock::instructions_between(t0, t1), soft, unsigned((sp - touched) * 4), int(s.mode),
                int(s.status), int(s.detected), s.isolated, int(s.excluded), int(s.latched), int(s.insensitive),
                int(s.pose_valid));
    for (int k = 0; k < 3; ++k) std::printf(" %08" PRIx32, bits(s.T_0P.p[k]));
    for (int k = 0; k < 9; ++k) std::printf(" %08" PRIx32, bits(s.T_0P.R(k / 3, k % 3)));
    std::printf(" %08" PRIx32 " %08" PRIx32 " %08" PRIx32 "\n", bits(s.statistic), bits(s.threshold),
                bits(s.window_statistic));
  }
  std::fclose(in);
  for (int k = 0; k < firmware::soft_double_routines; ++k)
    if (soft_calls_by_routine[k] != 0)
      std::printf("D %s %" PRIu32 "\n", firmware::soft_double_names[k], soft_calls_by_routine[k]);
  return 0;
}
