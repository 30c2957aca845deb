// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// What firmware runs once per sample: the A/D counts of one frame and its time in, the
/// pose and the fault monitor's verdict out. Templated on the scalar: float on the MCU,
/// double on the host for the reference the emulator test compares with.
///
/// Counts become joint values in Scalar (q = gain * counts + offset, eq. D.1) and go to the
/// monitor's joint-reading update, so no double arithmetic enters the cycle.

#include <array>
#include <cstdint>

#include "parakin/device/frame.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/sim/workspace.hpp"

namespace parakin::firmware {

/// One A/D frame as an MCU's converter delivers it.
struct Sample {
  std::int64_t t_ns = 0;                                   ///< sample time, ns
  std::array<std::uint16_t, device::max_channels> counts{};  ///< indexed by A/D channel
  std::uint32_t fresh = 0;                                 ///< bit per channel: converted in this frame
};

/// The monitor's options on the MCU: the daemon's defaults, start-up mode chosen by the
/// RSI rest pose, and the heavy work of a faulty episode spread over cycles
/// (MonitorOptions::bounded_cycle). Built once, before the loop.
inline fault::MonitorOptions monitor_options() {
  fault::MonitorOptions o;
  o.bounded_cycle = true;
  o.has_rest = true;
  o.rest = sim::rsi_rest_pose();
  return o;
}

/// One cycle. Real-time safe: no allocation, no exception, bounded time.
template <class Scalar>
const fault::MonitorStatus<Scalar>& estimation_cycle(fault::Monitor<Scalar>& monitor, const Sample& in) noexcept {
  const Model<Scalar>& model = monitor.model();
  Joints<Scalar> q;
  Sensed have;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Sensor<Scalar>& s = model.branches[i].sensors[j];
      have[i][j] = device::channel_valid(s.channel) && ((in.fresh >> s.channel) & 1u) != 0;
      q[i][j] = have[i][j] ? s.gain * Scalar(in.counts[std::size_t(s.channel)]) + s.offset : Scalar(0);
    }
  return monitor.update(q, have);
}

}  // namespace parakin::firmware
