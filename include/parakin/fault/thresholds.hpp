// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The fault monitor's thresholds and margins, from its false-alarm and miss probabilities
/// (chi_square.hpp's quantiles; docs/fault-monitor.md). Computed once, at construction.

#include <array>
#include <cmath>

#include "parakin/fault/chi_square.hpp"

namespace parakin::fault {

/// In Real, the arithmetic of the tests (float in firmware); computed in double.
template <class Real>
struct MonitorThresholds {
  /// Alarm threshold of the parity statistic with 1, 2, 3 degrees of freedom (index = dof).
  std::array<Real, 4> detect{};
  /// The 1 - isolation_miss quantile: an eight-reading statistic below it explains an alarm.
  std::array<Real, 4> explain{};
  /// Separating evidence x (the expected difference of two episode sums) that beats the
  /// isolation margin detect[1] with 99% probability: x - 2.33 sqrt(4 x) = detect[1] (the
  /// difference's variance is about 4 x).
  Real separate_margin = 0;
  /// Noncentrality the single-sample test detects within ten cycles with 99.9%
  /// probability: its power about 50% per cycle (lambda + 3 - 1 at its threshold: the mean
  /// of the statistic less the skew of its median).
  Real detect_margin = 0;
  /// Alarm threshold of the windowed test: the largest of nine chi-square(1) statistics,
  /// Bonferroni for the per-sample false-alarm probability.
  Real window_threshold = 0;
  /// Its 99.9% detection noncentrality L: P(|Z + sqrt(L)| < sqrt(window_threshold)) = 1e-3.
  Real window_margin = 0;
  /// Standard normal quantile of isolation_miss (the episode sums' Wilson-Hilferty test).
  Real episode_z = 0;
};

/// The thresholds for per-sample false-alarm probability `false_alarm` and isolation miss
/// probability `isolation_miss`, with `readings` readings in the windowed test.
template <class Real>
MonitorThresholds<Real> monitor_thresholds(double false_alarm, double isolation_miss, int readings) {
  MonitorThresholds<Real> t;
  for (int dof = 1; dof <= 3; ++dof) {
    t.detect[dof] = Real(chi_square_threshold(false_alarm, dof));
    t.explain[dof] = Real(chi_square_threshold(isolation_miss, dof));
  }
  const double z = 2 * 2.33;
  const double root = (z + std::sqrt(z * z + 4 * double(t.detect[1]))) / 2;
  t.separate_margin = Real(root * root);
  t.detect_margin = t.detect[3] - 2;
  t.window_threshold = Real(chi_square_threshold(false_alarm / readings, 1));
  const double root_h = std::sqrt(double(t.window_threshold));
  const auto normal_cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double lo = 0, hi = 4 * t.window_threshold + 100;
  for (int it = 0; it < 100; ++it) {
    const double r = std::sqrt(0.5 * (lo + hi));
    if (normal_cdf(root_h - r) - normal_cdf(-root_h - r) > 1e-3)
      lo = 0.5 * (lo + hi);
    else
      hi = 0.5 * (lo + hi);
  }
  t.window_margin = Real(hi);
  t.episode_z = Real(std::sqrt(chi_square_threshold(2 * isolation_miss, 1)));  // z^2 ~ chi-square(1)
  return t;
}

}  // namespace parakin::fault
