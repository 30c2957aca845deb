// SPDX-License-Identifier: BSD-3-Clause
// Example firmware main for a Cortex-M4F hand-controller interface: a 1 kHz timer starts
// the A/D conversion of the nine potentiometer channels, the conversion-complete interrupt
// stamps the frame, and the main loop runs the estimation cycle on each new frame and hands
// the pose and flags on. The board-specific parts (adc_*, timer, link_send) are stubs here;
// the test build (test/firmware/run_on_qemu.sh) only compiles this file.
#include <atomic>
#include <cstdint>

#include "estimation_cycle.hpp"
#include "parakin/model/builtin.hpp"

namespace {

using namespace parakin;

// Board support (stubs): the converter's result registers and a microsecond timer.
std::uint16_t adc_result(int channel) { return std::uint16_t(2048 + channel); }
std::int64_t timer_ns() { return 0; }
void link_send(const fault::MonitorStatus<float>&) {}

// Filled by the ADC interrupt, taken by the main loop: two frames, the interrupt writing one
// while the loop reads the other (a loop slower than a period loses frames, not their order).
firmware::Sample frames[2];
int writing = 0;             // the interrupt's buffer
std::atomic<int> ready{-1};  // the newest complete frame, -1 once taken

}  // namespace

/// The converter's end-of-sequence interrupt: copy the nine pot channels (18..26 on the RSI
/// device) and the time into the buffer the main loop is not reading.
extern "C" void ADC_IRQHandler() {
  firmware::Sample& s = frames[writing];
  s.t_ns = timer_ns();
  s.fresh = 0;
  for (int ch = 18; ch <= 26; ++ch) {
    s.counts[std::size_t(ch)] = adc_result(ch);
    s.fresh |= 1u << ch;
  }
  ready.store(writing, std::memory_order_release);
  writing ^= 1;
}

int main() {
  // Set-up (may allocate, not real-time): the model in float and the monitor, once.
  static const Model<float> model = rsi_nominal_model().cast<float>();
  static fault::Monitor<float> monitor(model, firmware::monitor_options());

  // The loop (real-time): one cycle per frame; no allocation, no exception.
  for (;;) {
    const int k = ready.exchange(-1, std::memory_order_acquire);
    if (k < 0) {
      asm volatile("wfi");  // sleep until the next interrupt
      continue;
    }
    const fault::MonitorStatus<float>& s = firmware::estimation_cycle(monitor, frames[k]);
    link_send(s);  // pose s.T_0P, s.covariance if s.pose_valid; s.mode, s.status, s.isolated
  }
}
