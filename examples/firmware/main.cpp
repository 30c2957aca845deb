// SPDX-License-Identifier: BSD-3-Clause
// Example firmware main for a Cortex-M4F hand-controller interface: a 1 kHz timer starts
// the A/D conversion of the potentiometer and switch channels, the conversion-complete
// interrupt stamps the frame, and the main loop runs the estimation pipeline
// (estimation::Estimator<float>) on each new frame and hands the pose and flags on. The
// board-specific parts (adc_*, timer, link_send) are stubs here; the test build
// (test/firmware/run_on_qemu.sh) only compiles this file.
#include <atomic>
#include <cstdint>

#include "estimation_cycle.hpp"
#include "parakin/model/builtin.hpp"

namespace {

using namespace parakin;

// Board support (stubs): the converter's result registers and a nanosecond timer.
std::uint16_t adc_result(int channel) { return std::uint16_t(2048 + channel); }
std::int64_t timer_ns() { return 0; }
void link_send(const estimation::Estimate<float>&) {}

// Filled by the ADC interrupt, taken by the main loop: two frames, the interrupt writing one
// while the loop reads the other (a loop slower than a period loses frames, not their order).
firmware::Sample frames[2];
int writing = 0;             // the interrupt's buffer
std::atomic<int> ready{-1};  // the newest complete frame, -1 once taken
std::uint64_t sequence = 0;

}  // namespace

/// The converter's end-of-sequence interrupt: the nine pot channels (18..26 on the RSI
/// device) and the five switches (27..31), as float counts, and the time, into the buffer
/// the main loop is not reading.
extern "C" void ADC_IRQHandler() {
  firmware::Sample& s = frames[writing];
  s.seq = sequence++;
  s.t_mono_ns = timer_ns();
  for (int ch = 18; ch <= 31; ++ch) {
    s.counts[std::size_t(ch)] = float(adc_result(ch));  // 12-bit integer: exact in float
    s.status[std::size_t(ch)] = device::ChannelStatus::ok;
  }
  ready.store(writing, std::memory_order_release);
  writing ^= 1;
}

int main() {
  // Set-up (allocates, not real-time): the model in float, the estimator's model (the
  // fault monitor with it) and the estimator, once.
  const estimation::Settings settings = firmware::settings();
  static estimation::EstimatorModel<float> model(rsi_nominal_model().cast<float>(), settings);
  static estimation::Estimator<float> estimator(settings);
  estimator.set_model(&model);

  // The loop (real-time): one cycle per frame; no allocation, no exception.
  for (;;) {
    const int k = ready.exchange(-1, std::memory_order_acquire);
    if (k < 0) {
      asm volatile("wfi");  // sleep until the next interrupt
      continue;
    }
    const estimation::Estimate<float>& e = firmware::estimation_cycle(estimator, frames[k]);
    link_send(e);  // e.T_0E, e.covariance, e.v_0, e.w_0, e.flags, e.isolated_channel, e.buttons
  }
}
