// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The fault monitor's isolation (monitor.hpp; docs/fault-monitor.md, "Isolation"): on an
/// alarm, which single reading explains it, judged by the eight-reading solutions without
/// each reading and their parity, summed over the alarm episode (a sequential likelihood
/// ratio test between the single-fault hypotheses); else whether several do, or two of one
/// branch. Real-time safe: fixed-size state, no exceptions, at most 9 + 9 eight-reading
/// solves and 9 seven-reading ones per cycle.

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>

#include "parakin/fault/options.hpp"
#include "parakin/fault/pose.hpp"
#include "parakin/fault/thresholds.hpp"

namespace parakin::fault {

/// What explains an alarm.
enum class Explanation : std::uint8_t {
  one_reading,        ///< `reading`, its episode sum beating every other's by the margin
  evidence_building,  ///< none yet, and only a windowed test fired
  several_readings,   ///< `explains`, alike (geometrically insensitive)
  two_readings,       ///< no single one: `pairs` of one branch explain it, or none do
};

/// Isolation's finding in one alarm cycle. Readings by joint index.
template <class Real>
struct IsolationVerdict {
  Explanation explanation = Explanation::two_readings;  ///< which of the fields below apply
  int reading = -1;                                     ///< one_reading: the reading
  bool confirmed = false;                     ///< one_reading: isolated confirm_samples cycles in a row (latch it)
  JointMask explains = 0;                     ///< the readings whose eight-reading solution explains the alarm
  JointMask solved = 0;                       ///< the hypotheses with a valid eight-reading solution
  JointMask pairs = 0;                        ///< two_readings: readings of the pairs of one branch that explain it
  std::array<Real, joint_count> statistic{};  ///< eight-reading statistic of each hypothesis
};

/// The Monitor's isolation part: the episode sums of the single-fault hypotheses and the
/// run of agreeing isolations.
template <class Scalar>
class Isolation {
 public:
  using Real = RealOf<Scalar>;  ///< as Monitor::Real

  /// With `options` and the monitor's thresholds.
  Isolation(const MonitorOptions& options, const MonitorThresholds<Real>& thresholds)
      : solves_(options.isolation_solves),
        confirm_samples_(options.confirm_samples),
        bounded_(options.bounded_cycle),
        thresholds_(thresholds) {}

  /// The alarm of this cycle (readings z, `base` already set aside, at most one; `current`
  /// the solution with base set aside; `sample_alarm`: the single-sample test fired).
  IsolationVerdict<Real> isolate(const Joints<Scalar>& z, JointMask base, bool sample_alarm,
                                 const Candidate<Scalar>& current, PoseSolver<Scalar>& poses) {
    const std::array<Real, 4>& detect = thresholds_.detect;
    const std::array<Real, 4>& explain = thresholds_.explain;
    IsolationVerdict<Real> v;
    // The nine (or fewer) exclusions, each judged by its parity with that reading free;
    // the statistics are summed over the alarm episode, a sequential likelihood-ratio test
    // between the single-fault hypotheses (a fault of any time profile on reading k).
    // Least squares from the readings first; the closed forms (every mode) only when no
    // reading explains the alarm that way (a fault too large for the nearest assembly).
    // The least-squares pass solves only the hypotheses the linearised test at the current
    // point does not already reject: the `isolation_solves` smallest T - w_k^2 and any below
    // twice the explanation threshold; the others keep that linear statistic. With
    // bounded_cycle, an alarm of the windowed test alone (evidence building: a fault still
    // small, where the linearised statistics hold) solves only the `isolation_solves` best.
    JointMask& explains = v.explains;
    std::array<Real, joint_count>& T = v.statistic;
    const Real cap = 1e3;
    const Real linear_gate = current.parity.dof >= 2 ? 2 * explain[current.parity.dof - 1] : cap;
    for (int k = 0; k < joint_count; ++k)
      T[k] = has(base, k) ? cap
                          : std::min(cap, std::max(Real(0), value_of(current.parity.statistic - current.parity.w2(k))));
    JointMask screened = 0;
    for (int k = 0; k < joint_count; ++k) {
      if (has(base, k)) continue;
      int rank = 0;
      for (int l = 0; l < joint_count; ++l) rank += !has(base, l) && (T[l] < T[k] || (T[l] == T[k] && l < k));
      const bool gate = !(bounded_ && !sample_alarm) && T[k] < linear_gate;
      if (rank < solves_ || gate) screened = JointMask(screened | bit(k));
    }
    poses.nominal_closure(z);
    for (How how : {How::test, How::exact}) {
      v.solved = 0;
      for (int k = 0; k < joint_count; ++k) {
        if (has(base, k) || (how == How::test && !has(screened, k))) continue;
        Candidate<Scalar>& h = hypotheses_[k];
        poses.solve(z, JointMask(base | bit(k)), h, how);
        T[k] = h.valid ? std::min(cap, value_of(h.parity.statistic)) : cap;
        if (h.valid) v.solved = JointMask(v.solved | bit(k));
        if (h.valid && T[k] < explain[h.parity.dof]) explains = JointMask(explains | bit(k));
      }
      if (explains != 0) break;
    }
    if (explains == 0 && sample_alarm && episode_length_ > 0) {
      // The per-cycle test at isolation_miss rejects the true reading in a thousandth of the
      // cycles of a long episode (6.3.1's confusable pairs); its episode sum, chi-square of
      // dof times the cycles, fails the same test once per episode at that rate. Two faults
      // are claimed only where no single reading's sum is consistent.
      const Real cycles = Real(episode_length_ + 1);
      for (int k = 0; k < joint_count; ++k) {
        const int dof = hypotheses_[k].parity.dof;
        if (has(v.solved, k) && T[k] < detect[dof] &&
            episode_[k] + T[k] < chi_square_quantile_wh(thresholds_.episode_z, Real(dof) * cycles))
          explains = JointMask(explains | bit(k));
      }
    }
    for (int k = 0; k < joint_count; ++k) episode_[k] += T[k];
    ++episode_length_;
    const int n = count(explains);
    if (n >= 1) {
      int best = -1;
      for (int k = 0; k < joint_count; ++k)
        if (has(explains, k) && (best < 0 || episode_[k] < episode_[best])) best = k;
      Real margin = std::numeric_limits<Real>::infinity();
      for (int l = 0; l < joint_count; ++l)
        if (l != best && !has(base, l)) margin = std::min(margin, episode_[l] - episode_[best]);
      if (margin > detect[1]) {
        pending_count_ = pending_ == best ? pending_count_ + 1 : 1;
        pending_ = best;
        v.explanation = Explanation::one_reading;
        v.reading = best;
        v.confirmed = pending_count_ >= std::max(1, confirm_samples_) && episode_length_ >= confirm_samples_;
        return v;
      }
    }
    pending_count_ = 0;
    if (!sample_alarm) {
      v.explanation = Explanation::evidence_building;
      return v;
    }
    if (n >= 1) {
      v.explanation = Explanation::several_readings;
      return v;
    }
    // No single reading: two on one branch?
    for (int k = 0; k < joint_count; ++k)
      for (int l = k + 1; l < joint_count; ++l) {
        if (k / 3 != l / 3 || has(base, k) || has(base, l) || count(JointMask(base | bit(k) | bit(l))) > 2) continue;
        poses.solve(z, JointMask(base | bit(k) | bit(l)), work_, How::exact);
        if (work_.valid && value_of(work_.parity.statistic) < explain[work_.parity.dof])
          v.pairs = JointMask(v.pairs | bit(k) | bit(l));
      }
    v.explanation = Explanation::two_readings;
    return v;
  }

  /// The eight-reading solutions of the last isolation, by the reading set aside.
  const std::array<Candidate<Scalar>, joint_count>& hypotheses() const noexcept { return hypotheses_; }

  /// The alarm episode is over: its sums start afresh.
  void end_episode() noexcept {
    episode_ = {};
    episode_length_ = 0;
  }

  /// No isolation pending: the next one needs confirm_samples agreeing cycles again.
  void end_pending() noexcept { pending_count_ = 0; }

  /// Forgets everything (clear()).
  void clear() noexcept {
    pending_ = -1;
    pending_count_ = 0;
    end_episode();
  }

 private:
  int solves_, confirm_samples_;
  bool bounded_;
  MonitorThresholds<Real> thresholds_;
  int pending_ = -1, pending_count_ = 0;
  std::array<Real, joint_count> episode_{};  ///< sums of the eight-reading statistics over the alarm
  int episode_length_ = 0;
  std::array<Candidate<Scalar>, joint_count> hypotheses_;
  Candidate<Scalar> work_;
};

}  // namespace parakin::fault
