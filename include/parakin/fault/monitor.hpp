// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Sensor fault detection, isolation and fault-tolerant pose for three-branch manipulators
/// with nine sensed main-arm joints (thesis chapter 6, made statistical; docs/fault-monitor.md).
///
/// Each cycle, Monitor::update:
///  1. hardware checks per channel (checks.hpp);
///  2. the parity test of the readings not set aside (parity.hpp): chi-square with 3 degrees
///     of freedom for nine readings, threshold from the per-sample false-alarm probability
///     (thresholds.hpp), and with all nine in use the windowed bias test and the geometric
///     sensitivity flags (detection.hpp);
///  3. on an alarm, isolation (isolation.hpp): for each reading, the eight-reading solution
///     without it and the parity of the other eight there; a reading is isolated when it
///     alone explains the inconsistency. Ambiguities get a named status, never a guess;
///  4. the pose (pose.hpp): maximum-likelihood from all readings when they agree, else from
///     the remaining readings with the assembly mode chosen by continuity; with its
///     covariance (the Cramer-Rao bound of the readings used).
/// An isolated reading is latched (after `confirm_samples` agreeing cycles, hardware
/// findings at once) until clear(); one whose signal was lost (missing, out of span) also
/// until it has passed the hardware checks for `reinstate_samples` cycles.
///
/// Real-time safe after construction: update() does not allocate, throw or loop unboundedly
/// (at most 9 + 9 eight-reading solves per cycle). The constructor copies the model (allocates).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "parakin/device/frame.hpp"
#include "parakin/fault/checks.hpp"
#include "parakin/fault/detection.hpp"
#include "parakin/fault/isolation.hpp"
#include "parakin/fault/options.hpp"
#include "parakin/fault/parity.hpp"
#include "parakin/fault/pose.hpp"
#include "parakin/fault/thresholds.hpp"

namespace parakin::fault {

/// Whether the cycle has a pose, and from which readings.
enum class Mode : std::uint8_t {
  nominal,   ///< all nine readings agree; maximum-likelihood pose
  degraded,  ///< a reading is set aside (or a fault is being accumulated); pose from the rest
  lost,      ///< no trustworthy pose
};

/// What the cycle concluded about the readings.
enum class Status : std::uint8_t {
  consistent,      ///< the readings used agree
  fault_detected,  ///< inconsistent, not yet attributed (windowed evidence building)
  fault_isolated,  ///< one reading (or a latched set) explains it; pose from the others
  /// Several single readings explain it equally (joints 1, 2 of a branch on a level
  /// platform, 6.3.1): none named; the pose is the mixture of the hypotheses (mode degraded).
  geometrically_insensitive,
  two_faults_one_branch,  ///< two readings of one branch are bad (suspect branch known)
  two_branches,           ///< no single reading explains it: faults on two branches at once
  too_many_faults,        ///< too few good readings remain for a pose
  unknown_pose,           ///< readings usable but the assembly mode cannot be chosen
};

/// The enumerator's name, e.g. "degraded".
inline const char* to_string(Mode m) {
  switch (m) {
    case Mode::nominal:
      return "nominal";
    case Mode::degraded:
      return "degraded";
    case Mode::lost:
      return "lost";
  }
  return "?";
}

/// The enumerator's name, e.g. "fault_isolated".
inline const char* to_string(Status s) {
  switch (s) {
    case Status::consistent:
      return "consistent";
    case Status::fault_detected:
      return "fault_detected";
    case Status::fault_isolated:
      return "fault_isolated";
    case Status::geometrically_insensitive:
      return "geometrically_insensitive";
    case Status::two_faults_one_branch:
      return "two_faults_one_branch";
    case Status::two_branches:
      return "two_branches";
    case Status::too_many_faults:
      return "too_many_faults";
    case Status::unknown_pose:
      return "unknown_pose";
  }
  return "?";
}

/// What one cycle concluded. Fixed size.
template <class Scalar>
struct MonitorStatus {
  Mode mode = Mode::lost;                ///< lost: no pose (pose_valid false)
  Status status = Status::unknown_pose;  ///< what the readings say
  bool detected = false;                 ///< this cycle's tests (parity or windowed) reject the readings in use
  JointMask excluded = 0;                ///< readings set aside this cycle (latched or failed a hardware check)
  JointMask latched = 0;                 ///< readings latched as failed (until clear())
  int isolated = -1;                     ///< joint index of the reading isolated this cycle or latched last, -1 none
  Reason reason = Reason::none;          ///< why `isolated` is set aside
  int suspect_branch = -1;               ///< branch under suspicion (ambiguous cases), -1 none
  JointMask insensitive = 0;             ///< readings whose fault of insensitive_bias_counts geometry hides or confuses
  bool pose_valid = false;               ///< T_0P holds this cycle's pose
  Pose<Scalar> T_0P;                     ///< platform pose in F0 (model unit)
  /// Covariance of (dt, dw): displacement of F_P's origin (model unit) and small rotation
  /// (rad), both in F0. Valid with pose_valid and covariance_valid.
  Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
  bool covariance_valid = false;  ///< `covariance` holds the pose's
  /// The part of `covariance` for another assembly mode near the one chosen
  /// (PoseEstimate::mode_covariance): a possible error common to every cycle of the mode
  /// choice, not sensor noise; zero when none.
  Matrix6<Scalar> mode_covariance = Matrix6<Scalar>::Zero();
  int assembly_modes = 0;  ///< assembly modes of the closed form used (1 for nine readings)
  Scalar statistic{0};     ///< parity statistic of the readings used
  int dof = 0;             ///< its degrees of freedom
  Scalar threshold{0};     ///< its alarm threshold
  /// Largest windowed bias statistic over the readings (chi-square 1 each without a fault;
  /// alarm above Monitor::window_threshold()); 0 with the windowed test off or a reading set aside.
  Scalar window_statistic{0};
  /// The part of `insensitive` where the bias could be missed within ten cycles (the
  /// rest of it: confused with another reading).
  JointMask undetectable = 0;
  /// This cycle ran the closed form for the pose (a refresh of the tracked mode, or the
  /// first choice of the modes with readings set aside): the heavy part of a latched cycle,
  /// which a caller with a bounded cycle keeps its own heavy work away from.
  bool closed_form = false;

  /// sqrt(trace) of the position covariance (model unit).
  Scalar position_sigma() const {
    using std::sqrt;
    return sqrt(covariance.template topLeftCorner<3, 3>().trace());
  }
};

/// The fault monitor (see the file comment): one update() per cycle, its conclusion in
/// status(). Joint index k = 3 * branch + joint in every mask and index. Scalar: double or
/// float.
template <class Scalar>
class Monitor {
 public:
  /// The arithmetic of the tests and decisions: Scalar's plain value type (float for float,
  /// so a single-precision FPU runs them without software double routines).
  using Real = RealOf<Scalar>;

  /// Builds the monitor for `model` (its sensors' gains and channels). Not real-time.
  Monitor(const Model<Scalar>& model, const MonitorOptions& options)
      : options_(options),
        checks_(options.checks),
        thresholds_(monitor_thresholds<Real>(options.false_alarm, options.isolation_miss, joint_count)),
        poses_(model, options),
        detector_(model, options, thresholds_),
        isolation_(options, thresholds_) {
    for (int k = 0; k < joint_count; ++k) channel_[k] = model.branches[k / 3].sensors[k % 3].channel;
  }

  /// One cycle from an A/D frame at time t (s). Real-time safe.
  const MonitorStatus<Scalar>& update(const device::Frame& frame, double t) noexcept {
    Joints<Scalar> z;
    Sensed have;
    device::joints_from_frame(model(), frame, z, have);
    const ChannelVerdicts v = checks_.check(frame, channel_, t);
    return run(z, v);
  }

  /// One cycle from an A/D frame at its time t_mono_ns; counts of any type (float on a
  /// single-precision MCU: no double arithmetic). Real-time safe.
  template <class Count>
  const MonitorStatus<Scalar>& update(const device::BasicFrame<Count>& frame) noexcept {
    Joints<Scalar> z;
    Sensed have;
    device::joints_from_frame(model(), frame, z, have);
    const ChannelVerdicts v = checks_.check(frame, channel_);
    return run(z, v);
  }

  /// One cycle from joint readings (rad or model unit) and their validity; no hardware
  /// checks beyond validity. Real-time safe.
  const MonitorStatus<Scalar>& update(const Joints<Scalar>& z, const Sensed& have) noexcept {
    ChannelVerdicts v;
    for (int k = 0; k < joint_count; ++k)
      if (!have[k / 3][k % 3] || !std::isfinite(value_of(z[k / 3][k % 3]))) {
        v.reason[k] = Reason::missing;
        v.failed = JointMask(v.failed | bit(k));
      }
    return run(z, v);
  }

  /// Unlatches every reading and restarts the windowed test (operator or recalibration).
  void clear() noexcept {
    latched_ = 0;
    latch_reason_ = {};
    isolation_.clear();
    detector_.restart();
    missing_run_ = {};
    healthy_run_ = {};
  }

  /// Forgets the tracked pose and the recent motion as well (a restart).
  void reset() noexcept {
    clear();
    poses_.forget();
    checks_.reset();
    detector_.forget();
  }

  /// The last update()'s conclusion (before the first: lost, unknown_pose).
  const MonitorStatus<Scalar>& status() const noexcept { return status_; }
  /// The model copied at construction, and its Data.
  ///@{
  const Model<Scalar>& model() const noexcept { return poses_.model(); }
  const Data<Scalar>& data() const noexcept { return poses_.data(); }
  ///@}
  /// Variance of each reading used by the tests (rad^2 or unit^2).
  const Vector9<Scalar>& variance() const noexcept { return poses_.variance(); }
  /// A/D channel of joint index k.
  int channel(int k) const noexcept { return channel_[k]; }
  /// Alarm threshold of the parity statistic with `dof` (1..3) degrees of freedom.
  Real detection_threshold(int dof) const noexcept { return thresholds_.detect[dof]; }
  /// The parity noncentrality a fault needs to be detected within ten cycles with 99.9%
  /// probability by the single-sample test (the sensitivity flag's "missed").
  Real detection_margin() const noexcept { return thresholds_.detect_margin; }
  /// Alarm threshold of the windowed bias test (chi-square 1 at false_alarm / 9).
  Real window_threshold() const noexcept { return thresholds_.window_threshold; }
  /// The windowed statistic's noncentrality detected with 99.9% probability.
  Real window_margin() const noexcept { return thresholds_.window_margin; }
  /// Noncentrality of the windowed test for a bias of `bias_counts` on reading k present
  /// for the newest min(10, window_cycles) cycles of the current window (the recent
  /// motion; the flag compares it with window_margin()).
  Real window_noncentrality(int k, Real bias_counts) const noexcept {
    return detector_.window_noncentrality(k, bias_counts);
  }

 private:
  const MonitorStatus<Scalar>& run(const Joints<Scalar>& z, const ChannelVerdicts& v) noexcept {
    MonitorStatus<Scalar> s;
    // Hardware findings: latched at once, except missing readings, which latch only when
    // missing for confirm_samples cycles in a row (intermittent dropouts are set aside per cycle).
    reinstate(v);
    JointMask excluded = latched_;
    for (int k = 0; k < joint_count; ++k) {
      missing_run_[k] = v.reason[k] == Reason::missing ? missing_run_[k] + 1 : 0;
      if (v.reason[k] == Reason::none || has(latched_, k)) continue;
      excluded = JointMask(excluded | bit(k));
      if (v.reason[k] != Reason::missing || missing_run_[k] >= std::max(1, options_.confirm_samples))
        latch(k, v.reason[k]);
      s.isolated = k;
      s.reason = v.reason[k];
    }
    s.excluded = excluded;
    if (s.isolated < 0) last_isolated(s);

    if (count(excluded) > 2) {
      s.status = Status::too_many_faults;
      finish(s);
      return status_;
    }
    Candidate<Scalar> c;
    poses_.solve(z, excluded, c, How::track);
    if (!c.valid) {
      s.status = c.ambiguous ? Status::unknown_pose : Status::too_many_faults;
      finish(s);
      return status_;
    }
    s.statistic = c.parity.statistic;
    s.dof = c.parity.dof;
    s.threshold = Scalar(thresholds_.detect[c.parity.dof]);
    s.assembly_modes = c.modes;
    const bool sample_alarm = value_of(c.parity.statistic) > thresholds_.detect[c.parity.dof];
    bool window_alarm = false;
    if (excluded == 0) {
      const Detection<Real> d = detector_.observe(c.closure, c.parity);
      s.window_statistic = Scalar(d.window_statistic);
      s.insensitive = d.insensitive;
      s.undetectable = d.undetectable;
      window_alarm = d.window_alarm;
    }
    s.detected = sample_alarm || window_alarm;
    if (!s.detected) {
      s.status = excluded == 0 ? Status::consistent : excluded_status(excluded);
      s.mode = excluded == 0 ? Mode::nominal : Mode::degraded;
      isolation_.end_pending();
      isolation_.end_episode();
      pose_from(z, excluded, c, s);
      finish(s);
      return status_;
    }
    isolate(z, excluded, sample_alarm, s, c);
    finish(s);
    return status_;
  }

  Status excluded_status(JointMask excluded) const {
    int b = -1;
    for (int k = 0; k < joint_count; ++k)
      if (has(excluded, k)) {
        if (b >= 0 && b == k / 3) return Status::two_faults_one_branch;
        b = k / 3;
      }
    return Status::fault_isolated;
  }

  void last_isolated(MonitorStatus<Scalar>& s) const {
    for (int k = 0; k < joint_count; ++k)
      if (has(latched_, k)) {
        s.isolated = k;
        s.reason = latch_reason_[k];
      }
  }

  void latch(int k, Reason r) {
    if (has(latched_, k)) return;
    latched_ = JointMask(latched_ | bit(k));
    latch_reason_[k] = r;
    healthy_run_[k] = 0;
    detector_.restart();
    isolation_.end_episode();
  }

  /// Takes back the readings latched for a lost signal that has been healthy for
  /// reinstate_samples cycles in a row.
  void reinstate(const ChannelVerdicts& v) {
    for (int k = 0; k < joint_count; ++k) {
      const bool signal_lost = latch_reason_[k] == Reason::missing || latch_reason_[k] == Reason::out_of_span;
      if (!has(latched_, k) || !signal_lost) continue;
      healthy_run_[k] = v.reason[k] == Reason::none ? healthy_run_[k] + 1 : 0;
      if (options_.reinstate_samples <= 0 || healthy_run_[k] < options_.reinstate_samples) continue;
      latched_ = JointMask(latched_ & ~bit(k));
      latch_reason_[k] = Reason::none;
      healthy_run_[k] = 0;
      detector_.restart();
      isolation_.end_episode();
    }
  }

  /// An alarm: isolation's verdict turned into the status, the latch and the pose.
  void isolate(const Joints<Scalar>& z, JointMask base, bool sample_alarm, MonitorStatus<Scalar>& s,
               const Candidate<Scalar>& current) {
    s.mode = Mode::degraded;
    if (count(base) >= 2) {  // a third inconsistency: nothing left to test it with
      s.status = Status::too_many_faults;
      s.mode = Mode::lost;
      return;
    }
    // A windowed alarm alone goes the same way: the episode sums then carry the evidence of
    // many small inconsistencies.
    const Reason why = sample_alarm ? Reason::consistency : Reason::sequential;
    const IsolationVerdict<Real> v = isolation_.isolate(z, base, sample_alarm, current, poses_);
    switch (v.explanation) {
      case Explanation::one_reading:
        if (v.confirmed) latch(v.reading, why);
        s.isolated = v.reading;
        s.reason = why;
        if (options_.bounded_cycle)
          settle(z, JointMask(base | bit(v.reading)), isolation_.hypotheses()[std::size_t(v.reading)], s);
        else
          settle(z, JointMask(base | bit(v.reading)), s);
        return;
      case Explanation::evidence_building:
        s.status = Status::fault_detected;
        pose_from(z, base, current, s);
        return;
      case Explanation::several_readings:
        // Several readings explain it (6.3.1: joints 1 and 2 of a branch alike): no reading
        // is named; the pose is the mixture of the explaining hypotheses, its covariance
        // their spread included.
        s.status = Status::geometrically_insensitive;
        s.suspect_branch = common_branch(v.explains);
        s.mode = Mode::lost;
        if (poses_.mixture(z, base, v.solved, v.statistic, isolation_.hypotheses(), options_.ml_iterations, mixture_)) {
          s.T_0P = mixture_.T_0P;
          s.covariance = mixture_.covariance;
          s.pose_valid = true;
          s.covariance_valid = true;
          s.mode = Mode::degraded;
        }
        return;
      case Explanation::two_readings: {
        const int b = common_branch(v.pairs);
        s.status = v.pairs != 0 && b >= 0 ? Status::two_faults_one_branch : Status::two_branches;
        s.suspect_branch = b;
        s.mode = Mode::lost;
        return;
      }
    }
  }

  static int common_branch(JointMask m) {
    int b = -1;
    for (int k = 0; k < joint_count; ++k)
      if (has(m, k)) {
        if (b >= 0 && b != k / 3) return -1;
        b = k / 3;
      }
    return b;
  }

  /// The pose with `free` set aside (continuity choice), and the status that goes with it.
  void settle(const Joints<Scalar>& z, JointMask free, MonitorStatus<Scalar>& s) {
    poses_.solve(z, free, work_, How::track);
    settle(z, free, work_, s);
  }

  /// The same from the solution c with `free` set aside.
  void settle(const Joints<Scalar>& z, JointMask free, const Candidate<Scalar>& c, MonitorStatus<Scalar>& s) {
    s.excluded = free;
    s.status = excluded_status(free);
    if (!c.valid) {
      s.mode = Mode::lost;
      if (c.ambiguous) s.status = Status::unknown_pose;
      return;
    }
    s.assembly_modes = c.modes;
    s.statistic = c.parity.statistic;
    s.dof = c.parity.dof;
    s.threshold = Scalar(thresholds_.detect[c.parity.dof]);
    s.mode = Mode::degraded;
    pose_from(z, free, c, s);
  }

  /// Maximum-likelihood pose from candidate c with its covariance; updates the tracked pose.
  void pose_from(const Joints<Scalar>& z, JointMask free, const Candidate<Scalar>& c, MonitorStatus<Scalar>& s) {
    const bool heavy_cycle = options_.bounded_cycle && (s.detected || poses_.closed_form_ran());
    const int iterations =
        free != 0 && free == latched_ && !heavy_cycle ? options_.degraded_ml_iterations : options_.ml_iterations;
    poses_.estimate(z, free, c, iterations, estimate_);
    s.T_0P = estimate_.T_0P;
    s.covariance = estimate_.covariance;
    s.mode_covariance = estimate_.mode_covariance;
    s.pose_valid = true;
    s.covariance_valid = estimate_.valid;
    if (!estimate_.valid) {
      // Nearly singular for these readings: no pose worth reporting.
      s.pose_valid = false;
      s.mode = Mode::lost;
      return;
    }
    poses_.track(estimate_);
  }

  void finish(MonitorStatus<Scalar>& s) {
    s.latched = latched_;
    s.closed_form = poses_.closed_form_ran();
    if (s.mode == Mode::lost) s.pose_valid = false;
    if (!s.pose_valid) s.covariance_valid = false;
    status_ = s;
    poses_.next_cycle();
  }

  MonitorOptions options_;
  BasicChannelChecks<Real> checks_;
  std::array<int, joint_count> channel_{};
  MonitorThresholds<Real> thresholds_;
  PoseSolver<Scalar> poses_;
  Detector<Scalar> detector_;
  Isolation<Scalar> isolation_;

  JointMask latched_ = 0;
  std::array<Reason, joint_count> latch_reason_{};
  std::array<int, joint_count> missing_run_{};
  std::array<int, joint_count> healthy_run_{};  ///< cycles a reading latched for a lost signal has passed the checks

  MonitorStatus<Scalar> status_;
  Candidate<Scalar> work_;
  PoseEstimate<Scalar> estimate_, mixture_;
};

}  // namespace parakin::fault
