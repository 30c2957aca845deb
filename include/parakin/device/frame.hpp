// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// One sample of the A/D converter, as every backend (drivers/sim, drivers/socketcan,
/// drivers/replay) delivers it, and the channel map that turns it into joint values and
/// buttons (thesis appendix D, Table D.1). Fixed-size value types: real-time safe.

#include <array>
#include <cstdint>

#include "parakin/core/scalar.hpp"

#include "parakin/model/model.hpp"

namespace parakin::device {

/// A/D channels a frame can carry (the RTI600 has 32; the RSI device uses 18..31).
inline constexpr int max_channels = 32;

/// The state of one channel in one frame.
enum class ChannelStatus : std::uint8_t {
  missing = 0,   ///< not delivered in this frame (never seen, or not wired)
  ok,            ///< fresh reading
  stale,         ///< repeated from an earlier frame (its part of the frame was lost)
  out_of_range,  ///< outside the converter's or the sensor's span (rail, short, open supply)
};

/// One sample of every channel, its counts in `Count`: double for the backends and the
/// host (`Frame`), float (or the converter's integers) on a single-precision MCU, where
/// double arithmetic is a software routine. Copyable value, no allocation.
template <class Count>
struct BasicFrame {
  std::uint64_t seq = 0;                             ///< the source's sample counter (gaps = lost samples)
  std::int64_t t_mono_ns = 0;                        ///< sample time, CLOCK_MONOTONIC, ns
  std::array<Count, max_channels> counts{};          ///< indexed by A/D channel; averaged data may be fractional
  std::array<ChannelStatus, max_channels> status{};  ///< missing unless the backend filled the channel
};
using Frame = BasicFrame<double>;  ///< counts as double: the host's frame

/// The 12-bit converter over +-10 V with the pots on +-5 V (appendix D): 0..4095 counts,
/// potentiometers on 1024..3072, rest reading 2048. `AdSpan` in double (configuration);
/// cast<float>() for the per-sample tests on a single-precision MCU.
template <class Real>
struct BasicAdSpan {
  Real converter_max = Real(4095);  ///< the largest reading, counts
  /// The potentiometers' span, counts: readings outside it are a fault (rail, open supply).
  ///@{
  Real pot_low = Real(1024), pot_high = Real(3072);
  ///@}
  /// The same span in another value type.
  template <class To>
  BasicAdSpan<To> cast() const {
    return {To(converter_max), To(pot_low), To(pot_high)};
  }
};
using AdSpan = BasicAdSpan<double>;  ///< in double: the host's

/// The hand controller's switches (Table D.1): bit i of the button byte is channel[i],
/// pressed when its reading is above `threshold` counts. Bit order is the wire format's:
/// trigger in, trigger out, thumb right, thumb left, grip. `ButtonMap` in double, as AdSpan.
template <class Real>
struct BasicButtonMap {
  static constexpr int count = 5;                        ///< switches: the bits of the button byte
  std::array<int, count> channel{{27, 28, 29, 30, 31}};  ///< -1: not wired
  Real threshold = Real(2560);                           ///< counts; above it a switch is pressed
  /// The same map in another value type.
  template <class To>
  BasicButtonMap<To> cast() const {
    return {channel, To(threshold)};
  }
};
using ButtonMap = BasicButtonMap<double>;  ///< in double: the host's

/// 0 <= channel < max_channels (a sensor's -1, "none", is not valid).
inline bool channel_valid(int channel) { return channel >= 0 && channel < max_channels; }

/// A reading inside the potentiometers' span, widened by `margin` counts on each side.
template <class Real>
bool within_span(const BasicAdSpan<Real>& span, Real counts, Real margin = Real(0)) noexcept {
  return counts >= span.pot_low - margin && counts <= span.pot_high + margin;
}

/// A reading the estimator can use: a channel that is ok in this frame, inside the span.
template <class Count, class Real>
bool reading_in_span(const BasicFrame<Count>& f, int channel, const BasicAdSpan<Real>& span) noexcept {
  return channel_valid(channel) && f.status[channel] == ChannelStatus::ok && within_span(span, Real(f.counts[channel]));
}

/// The joint value a sensor's reading gives (q = gain * counts + offset, eq. D.1).
template <class Scalar>
Scalar joint_value(const Sensor<Scalar>& s, RealOf<Scalar> counts) noexcept {
  return s.gain * Scalar(counts) + s.offset;
}

/// The button byte of a frame; a switch whose channel is not ok reads as released.
template <class Real, class Count>
std::uint8_t buttons(const BasicButtonMap<Real>& map, const BasicFrame<Count>& f) noexcept {
  std::uint8_t bits = 0;
  for (int i = 0; i < BasicButtonMap<Real>::count; ++i) {
    const int ch = map.channel[i];
    if (channel_valid(ch) && f.status[ch] == ChannelStatus::ok && Real(f.counts[ch]) > map.threshold)
      bits = std::uint8_t(bits | (1u << i));
  }
  return bits;
}

/// Joint values from a frame through each branch's sensors (q = gain * counts + offset,
/// eq. D.1). `have[i][j]` is true where joint j of branch i has a sensor whose channel
/// is ok in this frame; elsewhere q is left at 0. Real-time safe.
template <class Scalar, class Count>
void joints_from_frame(const Model<Scalar>& model, const BasicFrame<Count>& f, Joints<Scalar>& q,
                       Sensed& have) noexcept {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Sensor<Scalar>& s = model.branches[i].sensors[j];
      have[i][j] = channel_valid(s.channel) && f.status[s.channel] == ChannelStatus::ok;
      q[i][j] = have[i][j] ? joint_value(s, RealOf<Scalar>(f.counts[s.channel])) : Scalar(0);
    }
}

/// The exact (noise-free, unquantised) counts a sensor reads at joint value q: the
/// inverse of eq. D.1. Channels without a sensor are left untouched.
template <class Scalar>
void counts_from_joints(const Model<Scalar>& model, const Joints<Scalar>& q,
                        std::array<double, max_channels>& counts) noexcept {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Sensor<Scalar>& s = model.branches[i].sensors[j];
      if (channel_valid(s.channel) && s.gain != Scalar(0)) counts[s.channel] = value_of((q[i][j] - s.offset) / s.gain);
    }
}

}  // namespace parakin::device
