// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The simulated hand controller's electronics: exact counts from joint values (eq. D.1
/// inverted), Gaussian noise per sample, N-sample averaging, 12-bit quantisation and the
/// converter's span, scripted switch events, and injected sensor faults. Deterministic
/// for a seed. Configure (may allocate), then sample() is real-time safe.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "parakin/device/frame.hpp"
#include "parakin/sim/random.hpp"
#include "parakin/sim/workspace.hpp"

namespace parakin::sim {

/// What an injected fault does to a channel's reading (`size` as Fault::size).
enum class FaultKind : std::uint8_t {
  stuck,        ///< holds the reading it had when the fault began
  bias,         ///< + size counts
  drift,        ///< + size counts per second since the fault began (a ramp)
  gain,         ///< deviation from mid-scale scaled so that it grows by `size` counts at the end of the span
  noise_burst,  ///< extra Gaussian noise of `size` counts per sample
  open,         ///< open supply or short: the reading goes to the converter rail (size < 0: to 0)
  wiper,        ///< open wiper: floats to mid-scale (2048) plus `size` counts
  dropout,      ///< intermittent: each sample is missing with probability size/100
};

/// The fault's name in configuration files and flags: "stuck", "bias", "drift", "gain",
/// "noise", "open", "wiper", "dropout" (a static string).
inline const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::stuck:
      return "stuck";
    case FaultKind::bias:
      return "bias";
    case FaultKind::drift:
      return "drift";
    case FaultKind::gain:
      return "gain";
    case FaultKind::noise_burst:
      return "noise";
    case FaultKind::open:
      return "open";
    case FaultKind::wiper:
      return "wiper";
    case FaultKind::dropout:
      return "dropout";
  }
  return "?";
}

/// The FaultKind named by `name` (as to_string gives it); false if there is none.
inline bool fault_kind_from_string(const std::string& name, FaultKind& out) {
  for (FaultKind k : {FaultKind::stuck, FaultKind::bias, FaultKind::drift, FaultKind::gain, FaultKind::noise_burst,
                      FaultKind::open, FaultKind::wiper, FaultKind::dropout})
    if (name == to_string(k)) {
      out = k;
      return true;
    }
  return false;
}

/// A fault on one A/D channel from `at_s` for `for_s` seconds (infinite: to the end).
struct Fault {
  int channel = -1;                  ///< A/D channel, 0..31
  FaultKind kind = FaultKind::bias;  ///< what it does
  double size = 0;                   ///< counts (counts per second for a drift, percent for a dropout)
  double at_s = 0;                   ///< start, s of simulated time
  double for_s = std::numeric_limits<double>::infinity();  ///< duration, s
  /// at_s <= t < at_s + for_s (t in s).
  bool active(double t) const { return t >= at_s && t < at_s + for_s; }
};

/// A switch pressed or released at `at_s` (bit as in ButtonMap).
struct ButtonEvent {
  int bit = 0;          ///< 0..4: trigger in, trigger out, thumb right, thumb left, grip
  double at_s = 0;      ///< s of simulated time
  bool pressed = true;  ///< false: released
};

/// The simulated electronics: noise, averaging, quantisation, span and switches.
struct SensorOptions {
  double noise_counts = 0.7;  ///< standard deviation of one sample, counts
  int samples_averaged = 1;   ///< each frame is the mean of this many samples (20 for calibration data)
  bool quantise = true;       ///< round each sample to whole counts
  device::AdSpan span;        ///< readings are clamped to 0..span.converter_max
  device::ButtonMap buttons;  ///< the channels the switches are read on
  /// Counts of a switch channel, released and pressed.
  ///@{
  double switch_released = 2048, switch_pressed = 3072;
  ///@}
};

/// Counts of one frame from exact joint values, with the faults and switch events added
/// before the loop starts.
class SensorSimulator {
 public:
  /// `branches`: the true device's, three or the 3-4 form's four (their sensors are read).
  template <std::size_t N>
  SensorSimulator(const std::array<Branch<double>, N>& branches, SensorOptions options, std::uint64_t seed)
      : branch_count_(int(N)), options_(options), rng_(seed) {
    static_assert(N <= max_branches, "three or four branches");
    for (std::size_t i = 0; i < N; ++i)
      for (int j = 0; j < 3; ++j) sensors_[i][j] = branches[i].sensors[j];
  }
  /// The sensors of a three-branch model; `seed` fixes the noise.
  SensorSimulator(const Model<double>& truth, SensorOptions options, std::uint64_t seed)
      : SensorSimulator(truth.branches, options, seed) {}

  /// Adds a fault or a switch event (allocates: call before the loop).
  ///@{
  void add_fault(const Fault& f) { faults_.push_back({f, 0.0, false}); }
  void add_button_event(const ButtonEvent& e) { buttons_.push_back(e); }
  ///@}
  /// The options it was built with.
  const SensorOptions& options() const { return options_; }

  /// Fills `out` (counts, status, t_mono_ns, seq) for joint values q (one per branch) at
  /// time t. Real-time safe.
  template <std::size_t N>
  void sample(const std::array<Vector3<double>, N>& q, double t, std::uint64_t seq, device::Frame& out) noexcept {
    PARAKIN_ASSERT(int(N) == branch_count_, "joint values for every branch the simulator was built with");
    out = device::Frame{};
    out.seq = seq;
    out.t_mono_ns = std::int64_t(std::llround(t * 1e9));
    for (std::size_t i = 0; i < N; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<double>& s = sensors_[i][j];  // eq. D.1 inverted
        if (device::channel_valid(s.channel) && s.gain != 0) read(s.channel, (q[i][j] - s.offset) / s.gain, t, out);
      }
    for (int b = 0; b < device::ButtonMap::count; ++b) {
      const int ch = options_.buttons.channel[b];
      if (device::channel_valid(ch)) read(ch, switch_counts(b, t), t, out);
    }
  }

 private:
  struct ActiveFault {
    Fault fault;
    double held;
    bool holding;
  };

  double switch_counts(int bit, double t) const noexcept {
    bool pressed = false;
    double latest = -std::numeric_limits<double>::infinity();
    for (const ButtonEvent& e : buttons_)
      if (e.bit == bit && e.at_s <= t && e.at_s >= latest) {
        latest = e.at_s;
        pressed = e.pressed;
      }
    return pressed ? options_.switch_pressed : options_.switch_released;
  }

  void read(int ch, double exact, double t, device::Frame& out) noexcept {
    double extra_noise = 0, value_shift = 0, drop_percent = 0;
    double forced = std::numeric_limits<double>::quiet_NaN();
    const double mid = 0.5 * (options_.span.pot_low + options_.span.pot_high);
    const double half = 0.5 * (options_.span.pot_high - options_.span.pot_low);
    for (ActiveFault& a : faults_) {
      const Fault& f = a.fault;
      if (f.channel != ch || !f.active(t)) {
        if (f.channel == ch) a.holding = false;
        continue;
      }
      switch (f.kind) {
        case FaultKind::stuck:
          if (!a.holding) {
            a.held = std::round(exact);
            a.holding = true;
          }
          forced = a.held;
          break;
        case FaultKind::bias:
          value_shift += f.size;
          break;
        case FaultKind::drift:
          value_shift += f.size * (t - f.at_s);
          break;
        case FaultKind::gain:
          value_shift += (exact - mid) / half * f.size;
          break;
        case FaultKind::noise_burst:
          extra_noise = std::hypot(extra_noise, f.size);
          break;
        case FaultKind::open:
          forced = f.size < 0 ? 0.0 : options_.span.converter_max;
          break;
        case FaultKind::wiper:
          exact = mid + f.size;
          break;
        case FaultKind::dropout:
          drop_percent = std::max(drop_percent, f.size);
          break;
      }
    }
    if (drop_percent > 0 && rng_.uniform() * 100 < drop_percent) {
      out.status[ch] = device::ChannelStatus::missing;
      return;
    }
    double sum = 0;
    const int n = std::max(1, options_.samples_averaged);
    for (int k = 0; k < n; ++k) {
      double x = std::isnan(forced)
                     ? exact + value_shift + options_.noise_counts * rng_.normal() + extra_noise * rng_.normal()
                     : forced;
      if (options_.quantise) x = std::round(x);
      sum += std::clamp(x, 0.0, options_.span.converter_max);
    }
    out.counts[ch] = sum / n;
    const bool in_span = out.counts[ch] > 0 && out.counts[ch] < options_.span.converter_max;
    out.status[ch] = in_span ? device::ChannelStatus::ok : device::ChannelStatus::out_of_range;
  }

  static constexpr std::size_t max_branches = 4;
  std::array<std::array<Sensor<double>, 3>, max_branches> sensors_{};
  int branch_count_;
  SensorOptions options_;
  Random rng_;
  std::vector<ActiveFault> faults_;
  std::vector<ButtonEvent> buttons_;
};

/// Ground truth of one simulated sample (for tests and evaluation).
template <class JointValues>
struct BasicTruth {
  Pose<double> T_0P;  ///< the true platform pose, F_P in F0 (model unit)
  JointValues q;      ///< exact joint values of every branch
};

/// The whole simulated device: a trajectory, the true model (three branches, or the 3-4
/// form's four) and its electronics.
template <class DeviceModel, class DeviceData, class JointValues>
class BasicDeviceSimulator {
 public:
  using Model = DeviceModel;              ///< Model<double> or FourBranchModel<double>
  using Truth = BasicTruth<JointValues>;  ///< what sample() reports as ground truth

  /// Copies `truth` (the device as it really is) and `trajectory`; `seed` fixes the noise.
  /// Allocates.
  BasicDeviceSimulator(const DeviceModel& truth, const Trajectory& trajectory, SensorOptions options,
                       std::uint64_t seed)
      : model_(truth), data_(truth), trajectory_(trajectory), sensors_(truth.branches, options, seed) {}

  /// The electronics, to add faults and switch events before sampling.
  SensorSimulator& sensors() { return sensors_; }
  /// The true model.
  const DeviceModel& model() const { return model_; }

  /// The frame at t seconds (seq = sample number). Real-time safe.
  void sample(double t, std::uint64_t seq, device::Frame& out, Truth* truth = nullptr) noexcept {
    Truth now;
    trajectory_.sample(model_, data_, t, now.T_0P, now.q, have_previous_ ? &previous_ : nullptr);
    previous_ = now.q;
    have_previous_ = true;
    sensors_.sample(now.q, t, seq, out);
    if (truth) *truth = now;
  }

 private:
  DeviceModel model_;
  DeviceData data_;
  Trajectory trajectory_;
  SensorSimulator sensors_;
  JointValues previous_{};
  bool have_previous_ = false;
};

/// The simulators of a three-branch device and of the 3-4 form, and the former's truth.
///@{
using Truth = BasicTruth<Joints<double>>;
using DeviceSimulator = BasicDeviceSimulator<parakin::Model<double>, Data<double>, Joints<double>>;
using FourBranchDeviceSimulator =
    BasicDeviceSimulator<FourBranchModel<double>, FourBranchData<double>, FourJoints<double>>;
///@}

}  // namespace parakin::sim
