// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Hardware-level checks of the nine potentiometer channels, before any kinematics: the
/// A/D layer's own verdict (missing, stale, out of range), counts outside the pot's span
/// (a short, or an open supply), a channel frozen while the others move, and physically
/// impossible jumps. An open wiper floating near mid-scale passes all of them: only the
/// consistency test (parity.hpp) catches it. Real-time safe: fixed-size state.

#include <array>
#include <cmath>
#include <cstdint>

#include "parakin/device/frame.hpp"
#include "parakin/fault/parity.hpp"

namespace parakin::fault {

/// Why a channel is excluded. Values other than none and consistency are hardware findings.
enum class Reason : std::uint8_t {
  none,         ///< not excluded
  consistency,  ///< the parity test and the eight-reading solutions point at it
  sequential,   ///< the windowed bias test and the episode sums of the eight-reading tests point at it
  missing,      ///< the A/D layer did not deliver it (or marked it stale)
  out_of_span,  ///< outside the potentiometer's span, or the converter's rail
  frozen,       ///< bit-identical for `frozen_samples` samples while others changed
  jump,         ///< changed by more than a joint can move in one sample
};

/// The enumerator's name, e.g. "out_of_span".
inline const char* to_string(Reason r) {
  switch (r) {
    case Reason::none:
      return "none";
    case Reason::consistency:
      return "consistency";
    case Reason::sequential:
      return "sequential";
    case Reason::missing:
      return "missing";
    case Reason::out_of_span:
      return "out_of_span";
    case Reason::frozen:
      return "frozen";
    case Reason::jump:
      return "jump";
  }
  return "?";
}

/// Configuration of ChannelChecks.
struct ChannelCheckOptions {
  device::AdSpan span;            ///< the converter's range and the pots' span (counts)
  double span_margin_counts = 8;  ///< readings this far outside [pot_low, pot_high] are out of span
  /// Identical readings in a row that make a channel frozen while another changed within
  /// that window; 0 disables (noise-free data). At 0.7 counts of noise two quantised
  /// readings agree with probability ~0.4, so 40 in a row is ~1e-16 for a healthy pot.
  int frozen_samples = 40;
  /// Largest plausible change between samples, counts per second (a joint at 10 rad/s
  /// turns 3400 counts/s at 0.0029 rad/count), plus `jump_noise_counts` for the noise.
  double max_counts_per_s = 3500;
  double jump_noise_counts = 10;  ///< allowance for noise on a difference (~10 sigma at 0.7)
};

/// Per-channel hardware findings of one frame.
struct ChannelVerdicts {
  std::array<Reason, joint_count> reason{};  ///< joint index order; none: the channel passed
  JointMask failed = 0;                      ///< the joints whose reason is not none
};

/// The state the checks keep between frames (last reading, identical-run length), with
/// its arithmetic in Real: `ChannelChecks` in double; float on a single-precision MCU,
/// the options converted once at construction.
template <class Real>
class BasicChannelChecks {
 public:
  /// Checks with the default options, no frame seen yet.
  BasicChannelChecks() : BasicChannelChecks(ChannelCheckOptions{}) {}
  /// Checks with `options`, no frame seen yet.
  explicit BasicChannelChecks(const ChannelCheckOptions& options)
      : options_(options),
        span_(options.span.cast<Real>()),
        span_margin_(Real(options.span_margin_counts)),
        max_counts_per_s_(Real(options.max_counts_per_s)),
        jump_noise_(Real(options.jump_noise_counts)) {}

  /// Checks the nine channels of `frame` (their A/D channel numbers in `channel`, joint
  /// index order) at the frame's time t_mono_ns. Real-time safe.
  template <class Count>
  ChannelVerdicts check(const device::BasicFrame<Count>& frame, const std::array<int, joint_count>& channel) noexcept {
    return check(frame, channel, frame.t_mono_ns);
  }
  /// The same at time t (s).
  ChannelVerdicts check(const device::Frame& frame, const std::array<int, joint_count>& channel, double t) noexcept {
    return check(frame, channel, std::int64_t(std::llround(t * 1e9)));
  }

  /// Forgets the previous frames (the options are kept).
  void reset() noexcept { *this = BasicChannelChecks(options_); }

 private:
  template <class Count>
  ChannelVerdicts check(const device::BasicFrame<Count>& frame, const std::array<int, joint_count>& channel,
                        std::int64_t t_ns) noexcept {
    ChannelVerdicts v;
    using std::max;
    const Real dt = have_last_ ? max(seconds_between<Real>(last_t_ns_, t_ns), Real(0)) : Real(0);
    int moving = 0;
    for (int k = 0; k < joint_count; ++k) {
      const int ch = channel[k];
      if (!device::channel_valid(ch) || frame.status[ch] != device::ChannelStatus::ok) {
        v.reason[k] = device::channel_valid(ch) && frame.status[ch] == device::ChannelStatus::out_of_range
                          ? Reason::out_of_span
                          : Reason::missing;
        seen_[k] = false;
        continue;
      }
      const Real x = Real(frame.counts[ch]);
      using std::abs;
      if (!std::isfinite(x) || !device::within_span(span_, x, span_margin_)) {
        v.reason[k] = Reason::out_of_span;
      } else if (seen_[k] && have_last_ && abs(x - last_[k]) > max_counts_per_s_ * dt + jump_noise_) {
        v.reason[k] = Reason::jump;
      }
      if (seen_[k] && x == last_[k]) {
        ++same_[k];
      } else {
        same_[k] = 0;
      }
      if (same_[k] < options_.frozen_samples / 2) ++moving;
      last_[k] = x;
      seen_[k] = true;
    }
    for (int k = 0; k < joint_count; ++k) {
      const bool others_move = moving > (same_[k] < options_.frozen_samples / 2 ? 1 : 0);
      if (v.reason[k] == Reason::none && options_.frozen_samples > 0 && seen_[k] &&
          same_[k] + 1 >= options_.frozen_samples && others_move)
        v.reason[k] = Reason::frozen;
      if (v.reason[k] != Reason::none) v.failed = JointMask(v.failed | bit(k));
    }
    last_t_ns_ = t_ns;
    have_last_ = true;
    return v;
  }

  ChannelCheckOptions options_;
  device::BasicAdSpan<Real> span_;
  Real span_margin_, max_counts_per_s_, jump_noise_;
  std::array<Real, joint_count> last_{};
  std::array<int, joint_count> same_{};
  std::array<bool, joint_count> seen_{};
  std::int64_t last_t_ns_ = 0;
  bool have_last_ = false;
};
using ChannelChecks = BasicChannelChecks<double>;  ///< in double: the host's

}  // namespace parakin::fault
