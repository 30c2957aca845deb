// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// What firmware runs once per sample: one A/D frame in, the estimation pipeline's cycle
/// (parakin::estimation::Estimator, what hcd runs) out: pose and covariance of the handle,
/// velocity, flags, isolated channel, buttons. Templated on the scalar: float on the MCU,
/// double on the host for the reference the emulator test compares with.
///
/// The frame carries its counts in float (device::BasicFrame<float>): the converter's
/// integers convert in the FPU, and no double arithmetic enters the cycle.

#include "parakin/estimation/estimator.hpp"

namespace parakin::firmware {

/// One A/D frame as an MCU's converter delivers it: counts (float) and status per A/D
/// channel, the sample time.
using Sample = device::BasicFrame<float>;

/// The estimator's settings on the MCU: hcd's defaults (RSI rest pose for the start-up
/// mode, 0.7-count noise, false alarm 1e-7 per sample), with the monitor's heavy work of a
/// faulty episode spread over cycles (Settings::bounded_cycle; docs/fault-monitor.md,
/// "Cycle schedule"). Built once, before the loop.
inline estimation::Settings settings() {
  estimation::Settings s;
  s.bounded_cycle = true;
  return s;
}

/// One cycle. Real-time safe: no allocation, no exception, bounded time.
template <class Scalar, class Count>
const estimation::Estimate<Scalar>& estimation_cycle(estimation::Estimator<Scalar>& estimator,
                                                     const device::BasicFrame<Count>& in) noexcept {
  return estimator.step(in);
}

}  // namespace parakin::firmware
