// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The estimation pipeline's configuration (estimator.hpp), in the units a user gives it:
/// `Settings` is what hcd's configuration and `parakin monitor`'s flags both fill (metres,
/// radians and counts, whatever the model's unit); monitor_options() derives the fault
/// monitor's, for a model of a given length unit. invalid_reason() checks a
/// Settings once, before anything is built, and says what is wrong. Setup-time code.

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "parakin/device/frame.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/screw/wrench_system.hpp"

namespace parakin::estimation {

/// Longest moving average of the readings (samples).
inline constexpr int max_filter_window = 32;

/// The closed range [lo, hi] of a numeric setting.
struct Range {
  double lo;  ///< smallest valid value
  double hi;  ///< largest valid value
  /// `v` lies in the range (false for NaN).
  constexpr bool contains(double v) const noexcept { return v >= lo && v <= hi; }
};

/// The ranges of Settings' numeric members, which invalid_reason() checks; hcd's
/// configuration keys of the same names check the same ranges.
namespace range {
inline constexpr Range filter_window{1, max_filter_window};               ///< samples
inline constexpr Range noise_counts{0.01, 1000};                          ///< counts
inline constexpr Range false_alarm{1e-15, 0.1};                           ///< probability per sample
inline constexpr Range edge_sigma_m{0, 1};                                ///< m
inline constexpr Range near_uncertainty{0, 1};                            ///< conditioning index
inline constexpr Range mode_ambiguity_m{0, 10};                           ///< m
inline constexpr Range hold_cycles{1, 1000000};                           ///< cycles
inline constexpr Range deadman_button{-1, device::ButtonMap::count - 1};  ///< button bit, -1 none
inline constexpr Range acceleration_noise_m{1e-12, 1e3};                  ///< m / s^1.5
inline constexpr Range angular_acceleration_noise{1e-12, 1e4};            ///< rad / s^1.5
inline constexpr Range innovation_gate{12.6, 1e6};                        ///< chi-square 6
}  // namespace range

/// The pipeline's settings, in metres, radians and counts (see the file comment); check
/// them with invalid_reason().
struct Settings {
  int filter_window = 5;      ///< moving average over this many samples (thesis D.3), 1..max_filter_window
  device::AdSpan span;        ///< the converter's and the potentiometers' span, counts
  device::ButtonMap buttons;  ///< the switches' channels and threshold
  bool monitor = true;        ///< run the fault monitor; off: only the span check per channel
  double noise_counts = 0.7;  ///< the device's sensor noise, counts (one sigma per sample)
  double false_alarm = 1e-7;  ///< the monitor's per-sample false-alarm probability
  double edge_sigma_m = 0;    ///< model error of a platform edge closure, m (one sigma)
  /// The platform in F0 at rest: x y z (m), roll pitch yaw (rad); the start-up choice of
  /// assembly mode. The RSI hand controller's (hand-controller.md).
  std::array<double, 6> rest_pose{{0, 0, -0.0677164, 0, 0, 0}};
  /// The layout whose conditioning sets the near-uncertainty flag: the readings in use
  /// (`layout_in_use`), or a fixed actuation layout (a force-feedback master's motors).
  ///@{
  bool layout_in_use = true;
  Actuated layout = all_sensed();
  ///@}
  double near_uncertainty = 0.05;        ///< flag when the conditioning index falls below this
  double near_uncertainty_clear = 0.08;  ///< and clear it when it rises above this (hysteresis)
  double mode_ambiguity_m = 0.002;       ///< another assembly mode this near (m): the ambiguous flag
  /// The streamed pose's motion model (pose_filter.hpp): white linear and angular
  /// acceleration of these spectral densities' square roots, m / s^1.5 and rad / s^1.5
  /// (chosen on the simulated RSI device: docs/estimation.md).
  ///@{
  double acceleration_noise_m = 0.015;
  double angular_acceleration_noise = 0.3;
  ///@}
  /// An innovation statistic (chi-square 6) beyond this restarts the filter at the sample.
  double innovation_gate = 60;
  int hold_cycles = 20;     ///< cycles without a pose after which the held pose is no longer valid
  int deadman_button = -1;  ///< button bit whose release freezes the pose; -1: none
  /// The heavy work of a faulty episode spread over cycles, for a small target's worst
  /// cycle (firmware): the monitor's (fault::MonitorOptions::bounded_cycle), and the
  /// estimator's own closed form while a reading is set aside: the tracked mode is then
  /// continued by least squares, the closed form refreshed every 20 cycles on a cycle where
  /// the monitor did no heavy work (docs/estimation.md, "Cycle schedule").
  bool bounded_cycle = false;
};

/// The rest pose T_0P in the model's unit.
inline Pose<double> rest_pose(const Settings& s, double metres_per_unit) {
  Pose<double> T;
  T.p = Vector3<double>(s.rest_pose[0], s.rest_pose[1], s.rest_pose[2]) / metres_per_unit;
  T.R = rotation_from_rpy(Vector3<double>(s.rest_pose[5], s.rest_pose[4], s.rest_pose[3]));
  return T;
}

/// The fault monitor's options for a model whose length unit is `metres_per_unit` metres.
inline fault::MonitorOptions monitor_options(const Settings& s, double metres_per_unit) {
  fault::MonitorOptions o;
  o.noise_counts.fill(s.noise_counts);
  o.false_alarm = s.false_alarm;
  o.edge_sigma = s.edge_sigma_m / metres_per_unit;
  o.has_rest = true;
  o.rest = rest_pose(s, metres_per_unit);
  o.checks.span = s.span;
  o.bounded_cycle = s.bounded_cycle;
  // Below about a third of a count two healthy readings agree too often for the frozen check.
  if (s.noise_counts < 0.3) o.checks.frozen_samples = 0;
  return o;
}

/// Empty when `s` is usable; else one line saying which setting is wrong and why
/// (Ceres' Solver::Options::IsValid).
inline std::string invalid_reason(const Settings& s) {
  char b[200];
  const auto bad = [&](const char* name, double v, const char* want) {
    std::snprintf(b, sizeof b, "%s: %.9g %s", name, v, want);
    return std::string(b);
  };
  const auto outside = [&](const char* name, double v, const Range& r, const char* unit) {
    std::snprintf(b, sizeof b, "%s: %.9g is not in %.9g..%.9g%s%s", name, v, r.lo, r.hi, *unit ? " " : "", unit);
    return std::string(b);
  };
  if (!range::filter_window.contains(s.filter_window))
    return outside("filter_window", s.filter_window, range::filter_window, "");
  if (!range::noise_counts.contains(s.noise_counts))
    return outside("noise_counts", s.noise_counts, range::noise_counts, "counts");
  if (!range::false_alarm.contains(s.false_alarm)) return outside("false_alarm", s.false_alarm, range::false_alarm, "");
  if (!range::edge_sigma_m.contains(s.edge_sigma_m))
    return outside("edge_sigma", s.edge_sigma_m, range::edge_sigma_m, "m");
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(s.rest_pose[k]) || std::abs(s.rest_pose[k]) > (k < 3 ? 10.0 : 2 * Constants<double>::pi()))
      return bad("rest_pose", s.rest_pose[k], k < 3 ? "is not a position within 10 m" : "is not an angle within 2 pi");
  if (!range::near_uncertainty.contains(s.near_uncertainty))
    return outside("near_uncertainty", s.near_uncertainty, range::near_uncertainty, "");
  if (!(s.near_uncertainty_clear >= s.near_uncertainty && range::near_uncertainty.contains(s.near_uncertainty_clear)))
    return bad("near_uncertainty_clear", s.near_uncertainty_clear, "is not in near_uncertainty..1");
  if (!range::mode_ambiguity_m.contains(s.mode_ambiguity_m))
    return outside("mode_ambiguity", s.mode_ambiguity_m, range::mode_ambiguity_m, "m");
  if (!range::acceleration_noise_m.contains(s.acceleration_noise_m))
    return outside("acceleration_noise", s.acceleration_noise_m, range::acceleration_noise_m, "m/s^1.5");
  if (!range::angular_acceleration_noise.contains(s.angular_acceleration_noise))
    return outside("angular_acceleration_noise", s.angular_acceleration_noise, range::angular_acceleration_noise,
                   "rad/s^1.5");
  if (!range::innovation_gate.contains(s.innovation_gate))
    return bad("innovation_gate", s.innovation_gate, "is not in 12.6..1e6 (chi-square 6: 12.6 is its 95% point)");
  if (!range::hold_cycles.contains(s.hold_cycles)) return outside("hold_cycles", s.hold_cycles, range::hold_cycles, "");
  if (!range::deadman_button.contains(s.deadman_button))
    return bad("deadman_button", s.deadman_button, "is not -1 (none) or a button bit 0..4");
  const device::AdSpan& a = s.span;
  if (!(a.converter_max > 0 && a.pot_low >= 0 && a.pot_low < a.pot_high && a.pot_high <= a.converter_max &&
        std::isfinite(a.converter_max)))
    return "span: needs 0 <= pot_low < pot_high <= converter_max";
  if (!std::isfinite(s.buttons.threshold)) return bad("button_threshold", s.buttons.threshold, "is not finite");
  if (!s.layout_in_use) {
    int total = 0;
    for (int i = 0; i < 3; ++i) {
      const int n = sensed_count(s.layout, i);
      if (n == 0) return "uncertainty_layout: a fixed layout needs a joint in each branch";
      total += n;
    }
    if (total < 6) return "uncertainty_layout: a fixed layout needs at least six joints";
  }
  return {};
}

}  // namespace parakin::estimation
