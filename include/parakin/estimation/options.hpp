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
  if (s.filter_window < 1 || s.filter_window > max_filter_window)
    return bad("filter_window", s.filter_window, "is not in 1..32");
  if (!(std::isfinite(s.noise_counts) && s.noise_counts >= 0 && s.noise_counts <= 1000))
    return bad("noise_counts", s.noise_counts, "is not in 0..1000 counts");
  if (!(s.false_alarm >= 1e-15 && s.false_alarm <= 0.1))
    return bad("false_alarm", s.false_alarm, "is not in 1e-15..0.1");
  if (!(std::isfinite(s.edge_sigma_m) && s.edge_sigma_m >= 0 && s.edge_sigma_m <= 1))
    return bad("edge_sigma", s.edge_sigma_m, "is not in 0..1 m");
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(s.rest_pose[k]) || std::abs(s.rest_pose[k]) > (k < 3 ? 10.0 : 2 * Constants<double>::pi()))
      return bad("rest_pose", s.rest_pose[k], k < 3 ? "is not a position within 10 m" : "is not an angle within 2 pi");
  if (!(s.near_uncertainty >= 0 && s.near_uncertainty <= 1))
    return bad("near_uncertainty", s.near_uncertainty, "is not in 0..1");
  if (!(s.near_uncertainty_clear >= s.near_uncertainty && s.near_uncertainty_clear <= 1))
    return bad("near_uncertainty_clear", s.near_uncertainty_clear, "is not in near_uncertainty..1");
  if (!(std::isfinite(s.mode_ambiguity_m) && s.mode_ambiguity_m >= 0 && s.mode_ambiguity_m <= 10))
    return bad("mode_ambiguity", s.mode_ambiguity_m, "is not in 0..10 m");
  if (!(s.acceleration_noise_m > 0 && s.acceleration_noise_m <= 1e3))
    return bad("acceleration_noise", s.acceleration_noise_m, "is not in (0, 1000] m/s^1.5");
  if (!(s.angular_acceleration_noise > 0 && s.angular_acceleration_noise <= 1e4))
    return bad("angular_acceleration_noise", s.angular_acceleration_noise, "is not in (0, 10000] rad/s^1.5");
  if (!(s.innovation_gate >= 12.6 && s.innovation_gate <= 1e6))
    return bad("innovation_gate", s.innovation_gate, "is not in 12.6..1e6 (chi-square 6: 12.6 is its 95% point)");
  if (s.hold_cycles < 1 || s.hold_cycles > 1000000) return bad("hold_cycles", s.hold_cycles, "is not in 1..1000000");
  if (s.deadman_button < -1 || s.deadman_button >= device::ButtonMap::count)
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
