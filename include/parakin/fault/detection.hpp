// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The fault monitor's detection statistics beside the single-sample parity test, while all
/// nine readings are in use (monitor.hpp; docs/fault-monitor.md): the windowed bias test
/// (window.hpp) and the geometric sensitivity flags (which readings' faults the geometry
/// hides within ten cycles, or confuses with another reading's over the recent motion).
/// Real-time safe: fixed-size state, no exceptions.

#include <algorithm>
#include <array>
#include <cmath>

#include "parakin/fault/options.hpp"
#include "parakin/fault/parity.hpp"
#include "parakin/fault/thresholds.hpp"
#include "parakin/fault/window.hpp"

namespace parakin::fault {

/// What the detection statistics of one nine-reading cycle say.
template <class Real>
struct Detection {
  bool window_alarm = false;   ///< the windowed bias test rejects the readings
  Real window_statistic = 0;   ///< its largest statistic over the readings (0 with it off)
  JointMask insensitive = 0;   ///< readings whose fault of insensitive_bias_counts geometry hides or confuses
  JointMask undetectable = 0;  ///< the part of `insensitive` that could be missed within ten cycles
};

/// The Monitor's detection part: the windowed bias test's window and the recent motion the
/// sensitivity flags weigh.
template <class Scalar>
class Detector {
 public:
  using Real = RealOf<Scalar>;  ///< as Monitor::Real

  /// For the sensor gains of `model` (not kept) with `options` and the monitor's thresholds.
  Detector(const Model<Scalar>& model, const MonitorOptions& options, const MonitorThresholds<Real>& thresholds)
      : windowed_(options.windowed),
        insensitive_window_(options.insensitive_window),
        insensitive_bias_counts_(Real(options.insensitive_bias_counts)),
        thresholds_(thresholds),
        window_(options.window_cycles,
                Real(square(options.window_edge_sigma >= 0 ? options.window_edge_sigma : options.edge_sigma))) {
    for (int k = 0; k < joint_count; ++k)
      gain_[k] = Real(std::abs(double(value_of(model.branches[k / 3].sensors[k % 3].gain))));
  }

  /// One cycle with all nine readings in use: their closure and parity.
  Detection<Real> observe(const Closure<Scalar>& closure, const Parity<Scalar>& parity) {
    Detection<Real> d;
    if (windowed_) {
      window_.push(closure, parity);
      int reading = -1;
      d.window_statistic = window_.largest(reading);
      d.window_alarm = d.window_statistic > thresholds_.window_threshold;
    }
    d.insensitive = insensitive(closure, parity, d.undetectable);
    return d;
  }

  /// The windowed test starts afresh (a latch, a reinstatement, clear()).
  void restart() noexcept { window_.reset(); }

  /// Forgets the recent motion as well (a restart).
  void forget() noexcept {
    restart();
    separation_ = {};
    separation_weight_ = 0;
  }

  /// Noncentrality of the windowed test for a bias of `bias_counts` on reading k present
  /// for the newest min(10, window_cycles) cycles of the current window.
  Real window_noncentrality(int k, Real bias_counts) const noexcept {
    return window_.noncentrality(k, bias_counts * gain_[k], flag_cycles);
  }

 private:
  /// Cycles within which the sensitivity flag asks for detection (10 ms at 1 kHz).
  static constexpr int flag_cycles = 10;

  /// Readings whose bias of insensitive_bias_counts the geometry hides or confuses with
  /// another reading l (the hidden ones also in `undetectable`). Hidden: ten cycles (10 ms
  /// at 1 kHz) could miss it more than 0.1% of the time, by every test: this sample's
  /// noncentrality lambda below detect_margin (single-sample test), and the windowed
  /// test's noncentrality over the newest ten cycles of its window (the recent motion)
  /// below window_margin. Confused: a bias b on k moves the closures along b J_k; the
  /// isolation's episode sums then separate k from l by lambda (1 - rho_kl^2) per cycle in
  /// expectation (lambda = b^2 J_k^T M J_k, rho_kl the correlation of the two signatures in
  /// the metric M), and the flag says that `insensitive_window` cycles at the separation
  /// rate of the recent motion (its exponentially weighted mean over the window) would not
  /// reach the isolation margin with 99% probability. rho_kl^2 = 1 exactly where isolation
  /// is impossible: on the RSI geometry joints 1 and 2 of branch i where the platform plane
  /// contains their (parallel) axis direction, z_i . n = 0 (the Binet-Cauchy determinant of
  /// their two signatures is ((p - o_1) x (p - o_2)) . z_i times z_i . n; thesis 6.3.1's
  /// zero orientation), or where the branch's links 1 and 2 are aligned.
  JointMask insensitive(const Closure<Scalar>& closure, const Parity<Scalar>& parity, JointMask& undetectable) {
    const Eigen::Matrix<Scalar, 9, 9> I = (closure.J_e_q.transpose() * parity.M).lazyProduct(closure.J_e_q);
    const Real window = Real(std::max(1, insensitive_window_));
    const Real keep = 1 - 1 / window, bias_counts = insensitive_bias_counts_;
    separation_weight_ = keep * separation_weight_ + 1;
    JointMask out = 0;
    undetectable = 0;
    for (int k = 0; k < joint_count; ++k) {
      const Real ck = value_of(I(k, k));
      const Real lambda = square(bias_counts * gain_[k]) * ck;
      bool bad = !(lambda >= thresholds_.detect_margin) &&
                 !(windowed_ && window_noncentrality(k, bias_counts) >= thresholds_.window_margin);
      if (bad) undetectable = JointMask(undetectable | bit(k));
      for (int l = 0; l < joint_count; ++l) {
        if (l == k) continue;
        const Real cl = value_of(I(l, l));
        const Real rho2 = cl > 0 && ck > 0 ? square(value_of(I(k, l))) / (ck * cl) : Real(1);
        Real& rate = separation_[std::size_t(k)][std::size_t(l)];
        rate = keep * rate + (std::isfinite(lambda) ? lambda * (1 - rho2) : Real(0));
        bad = bad || !(window * rate / separation_weight_ >= thresholds_.separate_margin);
      }
      if (bad) out = JointMask(out | bit(k));
    }
    return out;
  }

  bool windowed_;
  int insensitive_window_;
  Real insensitive_bias_counts_;
  MonitorThresholds<Real> thresholds_;
  std::array<Real, joint_count> gain_{};
  BasicWindowedBiasTest<Real> window_;
  /// Per pair (k, l): exponentially weighted sum of the separation per cycle, and the sum
  /// of the weights.
  std::array<std::array<Real, joint_count>, joint_count> separation_{};
  Real separation_weight_ = 0;
};

}  // namespace parakin::fault
