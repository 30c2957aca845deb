// SPDX-License-Identifier: BSD-3-Clause
// The emulator test's image: runs the estimation pipeline (estimation::Estimator<float>)
// on every frame of counts.bin (host file, read through semihosting) and prints, per cycle,
// the estimate (flags, isolated channel, modes, pose, covariance, velocity; floats as IEEE
// bits in hex, exact), the instructions the cycle took, its calls to software double
// routines and its stack use; at the end the calls by routine and by calling address.
// firmware_host compares the output with the double reference. Line formats:
// firmware_host.cpp.
#include <malloc.h>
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

std::uint32_t heap_in_use() { return std::uint32_t(mallinfo().uordblks); }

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
  // Set-up, not counted: the model in float, the estimator's model (its fault monitor and
  // the rehearsal copy) and the estimator, on the heap.
  const estimation::Settings settings = firmware::settings();
  const std::uint32_t heap_before = heap_in_use();
  auto* model = new estimation::EstimatorModel<float>(rsi_nominal_model().cast<float>(), settings);
  auto* estimator = new estimation::Estimator<float>(settings);
  estimator->set_model(model);
  std::printf("M %u %u %u %" PRIu32 "\n", unsigned(sizeof(estimation::Estimator<float>)),
              unsigned(sizeof(fault::Monitor<float>)), unsigned(sizeof(estimation::EstimatorModel<float>)),
              heap_in_use() - heap_before);

  std::uint32_t soft_calls_by_routine[firmware::soft_double_routines] = {};
  for (int k = 0; k < 2 * firmware::soft_double_caller_slots; ++k) soft_double_callers[k] = 0;
  firmware::Sample sample;
  std::uint32_t* sp = stack_pointer();
  std::uint32_t* touched = &__stack_limit;
  for (int cycle = 0; std::fread(&sample, sizeof sample, 1, in) == 1; ++cycle) {
    paint_stack(touched, sp);
    const std::uint32_t soft_before = soft_double_total();
    for (int k = 0; k < firmware::soft_double_routines; ++k) soft_calls_by_routine[k] -= soft_double_calls[k];
    const std::uint32_t t0 = InstructionClock::now();
    const estimation::Estimate<float>& e = firmware::estimation_cycle(*estimator, sample);
    const std::uint32_t t1 = InstructionClock::now();
    const std::uint32_t soft = soft_double_total() - soft_before;
    for (int k = 0; k < firmware::soft_double_routines; ++k) soft_calls_by_routine[k] += soft_double_calls[k];
    touched = lowest_touched(sp);
    const fault::MonitorStatus<float>& m = model->monitor->status();
    const estimation::BasicHealth<float>& h = e.health;
    std::printf("C %d %" PRIu32 " %" PRIu32 " %u %u %d %u %d %d %d %" PRIu32, cycle,
                InstructionClock::instructions_between(t0, t1), soft, unsigned((sp - touched) * 4), unsigned(e.flags),
                e.isolated_channel, unsigned(e.modes), int(h.mode), int(h.status), int(h.detected), h.latched_channels);
    for (int k = 0; k < 3; ++k) std::printf(" %08" PRIx32, bits(e.T_0E.p[k]));
    for (int k = 0; k < 9; ++k) std::printf(" %08" PRIx32, bits(e.T_0E.R(k / 3, k % 3)));
    for (int k = 0; k < 6; ++k) std::printf(" %08" PRIx32, bits(e.covariance(k, k)));
    for (int k = 0; k < 3; ++k) std::printf(" %08" PRIx32, bits(e.v_0[k]));
    for (int k = 0; k < 3; ++k) std::printf(" %08" PRIx32, bits(e.w_0[k]));
    std::printf(" %08" PRIx32 " %08" PRIx32 " %08" PRIx32 " %08" PRIx32 "\n", bits(m.statistic), bits(m.threshold),
                bits(m.window_statistic), bits(h.conditioning));
  }
  std::fclose(in);
  for (int k = 0; k < firmware::soft_double_routines; ++k)
    if (soft_calls_by_routine[k] != 0)
      std::printf("D %s %" PRIu32 "\n", firmware::soft_double_names[k], soft_calls_by_routine[k]);
  for (int k = 0; k < firmware::soft_double_caller_slots && soft_double_callers[2 * k] != 0; ++k)
    std::printf("S %08" PRIx32 " %" PRIu32 "\n", soft_double_callers[2 * k], soft_double_callers[2 * k + 1]);
  return 0;
}
