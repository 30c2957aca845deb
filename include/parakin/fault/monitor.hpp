// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Sensor fault detection, isolation and fault-tolerant pose for three-branch manipulators
/// with nine sensed main-arm joints (thesis chapter 6, made statistical; docs/fault-monitor.md).
///
/// Each cycle, Monitor::update:
///  1. hardware checks per channel (checks.hpp);
///  2. the parity test of the readings not set aside (parity.hpp): chi-square with 3 degrees
///     of freedom for nine readings, threshold from the per-sample false-alarm probability,
///     plus a CUSUM of the statistic for small persistent faults and the windowed bias test
///     (window.hpp: a constant bias on one reading, ten cycles of evidence summed coherently);
///  3. on an alarm, isolation: for each reading, the closed-form eight-reading solutions
///     without it (fdp, every assembly mode, closest points for near misses) and the parity
///     of the other eight there (the generalised likelihood ratio with that reading free);
///     a reading is isolated when it alone explains the inconsistency. Ambiguities get a
///     named status, never a guess;
///  4. the pose: maximum-likelihood from all readings when they agree (Gauss-Newton on the
///     constraint manifold from the 3-3-3 closed form), else closed form from the remaining
///     readings with the assembly mode chosen by continuity, polished the same way; with
///     its covariance (the Cramer-Rao bound of the readings used).
/// An isolated reading is latched (after `confirm_samples` agreeing cycles, hardware
/// findings at once) until clear(); one whose signal was lost (missing, out of span) also
/// until it has passed the hardware checks for `reinstate_samples` cycles.
///
/// Real-time safe after construction: update() does not allocate, throw or loop unboundedly
/// (at most 9 + 9 closed-form solves per cycle). The constructor copies the model (allocates).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Geometry>

#include "parakin/device/frame.hpp"
#include "parakin/fault/checks.hpp"
#include "parakin/fault/chi_square.hpp"
#include "parakin/fault/parity.hpp"
#include "parakin/fault/window.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"

namespace parakin::fault {

struct MonitorOptions {
  /// Standard deviation of one reading of each potentiometer (joint index order), counts.
  std::array<double, joint_count> noise_counts{{0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7}};
  bool quantised = true;       ///< readings are whole counts: adds 1/12 count^2 of variance
  double false_alarm = 1e-7;   ///< per-sample false-alarm probability of each test
  /// Probability that the true single-fault explanation fails its eight-reading test.
  double isolation_miss = 1e-3;
  /// Model error: standard deviation of each platform edge closure, model length unit (e.g.
  /// from a calibration's residuals). Enters the tests and, as independent branch-end errors
  /// of edge_sigma / sqrt(2) per axis, the pose covariance.
  double edge_sigma = 0;
  /// CUSUM of the parity statistic for small faults. Off by default: under a calibrated
  /// model's pose-dependent closure error it sums that error itself (12.5 alarm events per
  /// hour in a 2 h fault-free run, docs/fault-monitor.md), and the windowed test covers the
  /// small faults with the true model.
  bool sequential = false;
  double cusum_allowance = 9;    ///< subtracted from each statistic (chi-square(3) mean is 3)
  /// Windowed bias test (window.hpp): the generalised likelihood ratio of a constant bias on
  /// each reading from the evidence of the last `window_cycles` cycles summed coherently,
  /// the largest of the nine tested at false_alarm / 9 per sample (chi-square 1). Detects a
  /// bias within ten cycles with 99.9% probability from a noncentrality of 7.75 per cycle
  /// (held still), against 16.7 for the single-sample test and the CUSUM; the model error
  /// (window_edge_sigma) counts as the same in every cycle of the window. Off: the single-sample test and the CUSUM alone (and the flag without it).
  bool windowed = true;
  /// Cycles of the windowed bias test (1..window_capacity; 10: 10 ms at 1 kHz).
  int window_cycles = 10;
  /// Model error the windowed test allows for, as the standard deviation of each edge
  /// closure (model unit), counted as the same in every cycle of the window; negative: use
  /// edge_sigma. A coherent sum is hurt by the model error's largest values, not its RMS.
  double window_edge_sigma = -1;
  int confirm_samples = 3;       ///< agreeing isolations before a consistency finding latches
  /// A reading latched because its signal was gone (missing, out of span) is taken back
  /// after passing every hardware check this many samples in a row (100 ms at 1 kHz); the
  /// parity test then judges it again. 0: such latches stay until clear(). Latches on a
  /// wrong value (consistency, frozen, jump) always stay until clear().
  int reinstate_samples = 100;
  /// Eight-reading least-squares solves per isolating cycle at least (the hypotheses the
  /// linearised w-tests rank best; every hypothesis the linear test does not reject clearly
  /// is solved too). 9: all.
  int isolation_solves = 3;
  /// Bias (counts) for which the geometric sensitivity of each reading is judged: a reading
  /// is flagged insensitive where a bias this large could be missed or confused.
  double insensitive_bias_counts = 20;
  /// Cycles of evidence the confusion flag allows for: a reading is flagged where the
  /// platform's motion over about this many cycles (the separation each cycle gives,
  /// averaged with exponential weights over the window) would not separate its fault from
  /// another reading's (500 ms at 1 kHz). A platform held still is judged by its pose alone.
  int insensitive_window = 500;
  /// Cycles between closed-form refreshes of the assembly modes while a reading is set
  /// aside (in between, the tracked mode is continued by least squares).
  int mode_refresh_cycles = 20;
  /// Gauss-Newton steps of the maximum-likelihood polish (one reaches the Cramer-Rao bound
  /// from the closed form: the second changes the pose by noise squared).
  int ml_iterations = 1;
  /// The same with readings latched: the closed form of fewer readings starts farther from
  /// the maximum-likelihood pose (one step: FT NEES 4.3 after a stuck pot; three: 3.05).
  /// Isolating cycles keep ml_iterations, within their time budget.
  int degraded_ml_iterations = 3;
  /// Largest sqrt(trace) of the position covariance (model unit) of a pose still reported;
  /// beyond it the mode is lost. None by default: near a singularity of the readings in use
  /// the pose comes with the large covariance that says so.
  double max_position_sigma = std::numeric_limits<double>::infinity();
  /// Another assembly mode closer than this (model unit) may be the true one (near a
  /// tangency continuity cannot tell): its offset is added to the position covariance.
  double mode_ambiguity = 0.5;
  /// Tolerance on the joint limits of solved joints (rad or model unit).
  double limit_tolerance = 0.05;
  ChannelCheckOptions checks;
  /// Start-up choice among assembly modes with no tracked pose: the mode nearest `rest`
  /// when it is nearer than `rest_ratio` times the next one; otherwise the pose is unknown.
  bool has_rest = false;
  Pose<double> rest;
  double rest_ratio = 0.5;
};

/// Variance of one reading of potentiometer k (joint index order), counts^2: its noise and,
/// for whole-count readings, the quantisation's 1/12.
inline double reading_variance(const MonitorOptions& o, int k) {
  return o.noise_counts[k] * o.noise_counts[k] + (o.quantised ? 1.0 / 12.0 : 0.0);
}

enum class Mode : std::uint8_t {
  nominal,   ///< all nine readings agree; maximum-likelihood pose
  degraded,  ///< a reading is set aside (or a fault is being accumulated); pose from the rest
  lost,      ///< no trustworthy pose
};

enum class Status : std::uint8_t {
  consistent,                 ///< the readings used agree
  fault_detected,             ///< inconsistent, not yet attributed (sequential evidence building)
  fault_isolated,             ///< one reading (or a latched set) explains it; pose from the others
  /// Several single readings explain it equally (joints 1, 2 of a branch on a level
  /// platform, 6.3.1): none named; the pose is the mixture of the hypotheses (mode degraded).
  geometrically_insensitive,
  two_faults_one_branch,      ///< two readings of one branch are bad (suspect branch known)
  two_branches,               ///< no single reading explains it: faults on two branches at once
  too_many_faults,            ///< too few good readings remain for a pose
  unknown_pose,               ///< readings usable but the assembly mode cannot be chosen
};

inline const char* to_string(Mode m) {
  switch (m) {
    case Mode::nominal: return "nominal";
    case Mode::degraded: return "degraded";
    case Mode::lost: return "lost";
  }
  return "?";
}

inline const char* to_string(Status s) {
  switch (s) {
    case Status::consistent: return "consistent";
    case Status::fault_detected: return "fault_detected";
    case Status::fault_isolated: return "fault_isolated";
    case Status::geometrically_insensitive: return "geometrically_insensitive";
    case Status::two_faults_one_branch: return "two_faults_one_branch";
    case Status::two_branches: return "two_branches";
    case Status::too_many_faults: return "too_many_faults";
    case Status::unknown_pose: return "unknown_pose";
  }
  return "?";
}

/// What one cycle concluded. Fixed size.
template <class Scalar>
struct MonitorStatus {
  Mode mode = Mode::lost;
  Status status = Status::unknown_pose;
  bool detected = false;     ///< this cycle's tests (parity or CUSUM) reject the readings in use
  JointMask excluded = 0;    ///< readings set aside this cycle (latched or failed a hardware check)
  JointMask latched = 0;     ///< readings latched as failed (until clear())
  int isolated = -1;         ///< joint index of the reading isolated this cycle or latched last, -1 none
  Reason reason = Reason::none;  ///< why `isolated` is set aside
  int suspect_branch = -1;   ///< branch under suspicion (ambiguous cases), -1 none
  JointMask insensitive = 0; ///< readings whose fault of insensitive_bias_counts geometry hides or confuses
  bool pose_valid = false;
  Pose<Scalar> T_0P;         ///< platform pose in F0 (model unit)
  /// Covariance of (dt, dw): displacement of F_P's origin (model unit) and small rotation
  /// (rad), both in F0. Valid with pose_valid and covariance_valid.
  Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
  bool covariance_valid = false;
  int assembly_modes = 0;    ///< assembly modes of the closed form used (1 for nine readings)
  Scalar statistic{0};       ///< parity statistic of the readings used
  int dof = 0;               ///< its degrees of freedom
  Scalar threshold{0};       ///< its alarm threshold
  Scalar cusum{0};           ///< CUSUM of the nine-reading statistic
  /// Largest windowed bias statistic over the readings (chi-square 1 each without a fault;
  /// alarm above Monitor::window_threshold()); 0 with the windowed test off or a reading set aside.
  Scalar window_statistic{0};
  /// The part of `insensitive` where the bias could be missed within ten cycles (the
  /// rest of it: confused with another reading).
  JointMask undetectable = 0;

  /// sqrt(trace) of the position covariance (model unit).
  Scalar position_sigma() const {
    using std::sqrt;
    return sqrt(covariance.template topLeftCorner<3, 3>().trace());
  }
};

template <class Scalar>
class Monitor {
 public:
  /// The arithmetic of the tests and decisions: Scalar's plain value type (float for float,
  /// so a single-precision FPU runs them without software double routines).
  using Real = RealOf<Scalar>;

  /// Builds the monitor for `model` (its sensors' gains and channels). Not real-time.
  Monitor(const Model<Scalar>& model, const MonitorOptions& options)
      : model_(model), data_(model), options_(options), checks_(options.checks),
        window_(options.window_cycles, Real(square(options.window_edge_sigma >= 0 ? options.window_edge_sigma : options.edge_sigma))),
        mode_ambiguity_(Real(options.mode_ambiguity)), max_position_sigma_(Real(options.max_position_sigma)),
        insensitive_bias_counts_(Real(options.insensitive_bias_counts)) {
    for (int k = 0; k < joint_count; ++k) {
      const Sensor<Scalar>& s = model.branches[k / 3].sensors[k % 3];
      channel_[k] = s.channel;
      gain_[k] = std::abs(double(value_of(s.gain)));
      variance_[k] = Scalar(reading_variance(options, k) * gain_[k] * gain_[k]);
    }
    edge_variance_ = Scalar(square(options.edge_sigma));
    for (int dof = 1; dof <= 3; ++dof) {
      detect_[dof] = chi_square_threshold(options.false_alarm, dof);
      explain_[dof] = chi_square_threshold(options.isolation_miss, dof);
    }
    // CUSUM of (T - allowance): the false-alarm exponent theta solves E exp(theta (T - a)) = 1
    // for T ~ chi-square(3), (1 - 2 theta)^(-3/2) = exp(theta a); the run length to a false
    // alarm is about exp(theta h).
    double lo = 1e-6, hi = 0.5 - 1e-9;
    for (int it = 0; it < 100; ++it) {
      const double th = 0.5 * (lo + hi);
      if (-1.5 * std::log(1 - 2 * th) - th * options.cusum_allowance < 0) lo = th; else hi = th;
    }
    cusum_threshold_ = -std::log(options.false_alarm) / lo;
    // Separating evidence x (the expected difference of two episode sums) that beats the
    // isolation margin detect_[1] with 99% probability: x - 2.33 sqrt(4 x) = detect_[1]
    // (the difference's variance is about 4 x).
    const double z = 2 * 2.33;
    separate_margin_ = square((z + std::sqrt(z * z + 4 * detect_[1])) / 2);
    // Noncentrality detected within ten cycles with 99.9% probability: the single-sample
    // test's power about 50% (lambda + 3 - 1 at its threshold: the mean of the statistic
    // less the skew of its median), or the CUSUM's ten-cycle sum, noncentral chi-square
    // (30, 10 lambda) less ten allowances, past its threshold at its 0.1% quantile
    // (Patnaik's central approximation c chi-square(nu), its quantile by Wilson-Hilferty).
    detect_margin_ = detect_[3] - 2;
    if (options.sequential) {
      lo = 0;
      hi = detect_margin_;
      for (int it = 0; it < 60; ++it) {
        const double l = 0.5 * (lo + hi), k = 30, L = 10 * l;
        const double c = (k + 2 * L) / (k + L), nu = square(k + L) / (k + 2 * L);
        const double low = c * nu * std::pow(1 - 2 / (9 * nu) - 3.09 * std::sqrt(2 / (9 * nu)), 3);
        if (low - 10 * options.cusum_allowance < cusum_threshold_) lo = l; else hi = l;
      }
      detect_margin_ = hi;
    }
    // The windowed test: the largest of nine chi-square(1) statistics, Bonferroni for the
    // per-sample false-alarm probability. Its 99.9% detection noncentrality L solves
    // P(|Z + sqrt(L)| < sqrt(h)) = 1e-3.
    window_threshold_ = chi_square_threshold(options.false_alarm / joint_count, 1);
    const double root_h = std::sqrt(double(window_threshold_));
    const auto normal_cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
    lo = 0;
    hi = 4 * window_threshold_ + 100;
    for (int it = 0; it < 100; ++it) {
      const double r = std::sqrt(0.5 * (lo + hi));
      if (normal_cdf(root_h - r) - normal_cdf(-root_h - r) > 1e-3) lo = 0.5 * (lo + hi); else hi = 0.5 * (lo + hi);
    }
    window_margin_ = hi;
    episode_z_ = std::sqrt(chi_square_threshold(2 * options.isolation_miss, 1));  // z^2 ~ chi-square(1)
  }

  /// One cycle from an A/D frame at time t (s). Real-time safe.
  const MonitorStatus<Scalar>& update(const device::Frame& frame, double t) noexcept {
    Joints<Scalar> z;
    Sensed have;
    device::joints_from_frame(model_, frame, z, have);
    const ChannelVerdicts v = checks_.check(frame, channel_, t);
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

  /// Unlatches every reading and resets the sequential test (operator or recalibration).
  void clear() noexcept {
    latched_ = 0;
    latch_reason_ = {};
    pending_ = -1;
    pending_count_ = 0;
    reset_sequential();
    end_episode();
    missing_run_ = {};
    healthy_run_ = {};
  }

  /// Forgets the tracked pose as well (a restart).
  void reset() noexcept {
    clear();
    tracked_ = false;
    has_close_mode_ = false;
    checks_.reset();
    separation_ = {};
    separation_weight_ = 0;
  }

  const MonitorStatus<Scalar>& status() const noexcept { return status_; }
  const Model<Scalar>& model() const noexcept { return model_; }
  const Data<Scalar>& data() const noexcept { return data_; }
  /// Variance of each reading used by the tests (rad^2 or unit^2).
  const Vector9<Scalar>& variance() const noexcept { return variance_; }
  /// A/D channel of joint index k.
  int channel(int k) const noexcept { return channel_[k]; }
  Real detection_threshold(int dof) const noexcept { return detect_[dof]; }
  Real cusum_threshold() const noexcept { return cusum_threshold_; }
  /// The parity noncentrality a fault needs to be detected within ten cycles with 99.9%
  /// probability by the single-sample test or the CUSUM (the sensitivity flag's "missed").
  Real detection_margin() const noexcept { return detect_margin_; }
  /// Alarm threshold of the windowed bias test (chi-square 1 at false_alarm / 9).
  Real window_threshold() const noexcept { return window_threshold_; }
  /// The windowed statistic's noncentrality detected with 99.9% probability.
  Real window_margin() const noexcept { return window_margin_; }
  /// Noncentrality of the windowed test for a bias of `bias_counts` on reading k present
  /// for the newest min(10, window_cycles) cycles of the current window (the recent
  /// motion; the flag compares it with window_margin()).
  Real window_noncentrality(int k, Real bias_counts) const noexcept {
    return window_.noncentrality(k, bias_counts * gain_[k], flag_cycles);
  }

 private:
  /// One candidate solution with a set of readings set aside.
  struct Candidate {
    bool valid = false;
    Joints<Scalar> q;        ///< linearisation point (closed-form assembly)
    Closure<Scalar> closure;
    Parity<Scalar> parity;
    int modes = 0;           ///< assembly modes of the closed form
    bool ambiguous = false;  ///< several modes and no way to choose
    /// Platform position of the nearest other assembly mode minus the chosen one's: near a
    /// tangency the choice by continuity may be wrong, and the covariance must say so.
    Vector3<Scalar> other_mode = Vector3<Scalar>::Zero();
    bool has_other_mode = false;
  };

  const MonitorStatus<Scalar>& run(const Joints<Scalar>& z, const ChannelVerdicts& v) noexcept {
    MonitorStatus<Scalar> s;
    s.cusum = Scalar(cusum_);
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
    Candidate c;
    solve(z, excluded, c, How::track);
    if (!c.valid) {
      s.status = c.ambiguous ? Status::unknown_pose : Status::too_many_faults;
      finish(s);
      return status_;
    }
    s.statistic = c.parity.statistic;
    s.dof = c.parity.dof;
    s.threshold = Scalar(detect_[c.parity.dof]);
    s.assembly_modes = c.modes;
    const Real T = value_of(c.parity.statistic);
    bool cusum_alarm = false, window_alarm = false;
    if (excluded == 0) {
      if (options_.windowed) {
        window_.push(c.closure, c.parity);
        int reading = -1;
        const Real g = window_.largest(reading);
        s.window_statistic = Scalar(g);
        window_alarm = g > window_threshold_;
      }
      s.insensitive = insensitive(c, s.undetectable);
      if (options_.sequential) cusum_alarm = update_cusum(c.parity);
      s.cusum = Scalar(cusum_);
    }
    s.detected = T > detect_[c.parity.dof] || cusum_alarm || window_alarm;
    if (!s.detected) {
      s.status = excluded == 0 ? Status::consistent : excluded_status(excluded);
      s.mode = excluded == 0 ? Mode::nominal : Mode::degraded;
      pending_count_ = 0;
      end_episode();
      pose_from(z, excluded, c, s);
      finish(s);
      return status_;
    }
    isolate(z, excluded, T > detect_[c.parity.dof], s, c);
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
    reset_sequential();
    end_episode();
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
      reset_sequential();
      end_episode();
    }
  }

  void end_episode() {
    episode_ = {};
    episode_length_ = 0;
  }

  /// The sequential tests (CUSUM and window) start afresh.
  void reset_sequential() {
    cusum_ = 0;
    window_.reset();
  }

  /// CUSUM of the statistic; true on an alarm.
  bool update_cusum(const Parity<Scalar>& p) {
    cusum_ = std::max(Real(0), cusum_ + value_of(p.statistic) - Real(options_.cusum_allowance));
    return cusum_ > cusum_threshold_;
  }

  /// The closure at this cycle's readings (once per cycle).
  const Closure<Scalar>& nominal_closure(const Joints<Scalar>& z) {
    if (!nominal_valid_) {
      evaluate(model_, data_, z, nominal_branches_);
      evaluate_closure(model_, data_, nominal_branches_, nominal_closure_);
      nominal_valid_ = true;
    }
    return nominal_closure_;
  }

  /// Miss tolerance of the closed forms: five standard deviations of an edge closure (also
  /// the distance within which fdp merges two modes).
  Scalar miss_tolerance(const Closure<Scalar>& c) const {
    Real worst = 0;
    for (int e = 0; e < 3; ++e) {
      Real var = value_of(edge_variance_);
      for (int k = 0; k < joint_count; ++k) var += value_of(variance_[k] * square(c.J_e_q(e, k)));
      worst = std::max(worst, var);
    }
    return Scalar(5 * std::sqrt(worst));
  }

  /// The closed-form assembly with the readings `free` set aside: for none, the nine
  /// readings themselves (3-3-3); else every mode of fdp, then the one chosen by continuity
  /// (`choose`) or the most consistent (for isolation). Parity evaluated there.
  enum class How : std::uint8_t {
    test,   ///< isolation: least squares from the readings (the nearest assembly), no mode choice
    exact,  ///< isolation, robust pass: every closed-form mode, the most consistent
    track,  ///< the pose: tracked mode continued, closed form refreshed every few cycles
  };

  void solve(const Joints<Scalar>& z, JointMask free, Candidate& out, How how) {
    out = Candidate{};
    const bool choose = how == How::track;
    if (free == 0) {
      out.q = z;
      evaluate_closure(model_, data_, z, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, 0, out.parity);
      out.modes = 1;
      out.valid = out.parity.valid;
      return;
    }
    Sensed sensed = all_sensed();
    for (int k = 0; k < joint_count; ++k) sensed[k / 3][k % 3] = !has(free, k);
    if (count(free) > 2 || sensing_case(sensed) == SensingCase::invalid) return;
    const Scalar miss = miss_tolerance(nominal_closure(z));
    if (how == How::test) {
      // The parity at out.q tests the readings kept: an error d in the free ones moves it
      // by O(d^2), so a thousandth of their noise is converged. A fit that stays beyond
      // twice the miss tolerance is given up (the hypothesis fails below).
      NewtonOptions no;
      no.max_iterations = 8;
      no.step_tolerance = std::numeric_limits<double>::infinity();
      for (int k = 0; k < joint_count; ++k)
        if (has(free, k)) no.step_tolerance = std::min(no.step_tolerance, 1e-3 * std::sqrt(double(value_of(variance_[k]))));
      no.give_up_residual = 2 * double(value_of(miss));
      out.q = z;
      const Scalar residual = refine_unsensed(model_, data_, sensed, out.q, no, nominal_branches_).residual;
      if (!(value_of(residual) <= value_of(miss))) return;
      evaluate_closure(model_, data_, out.q, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
      out.modes = 1;
      out.valid = out.parity.valid;
      return;
    }
    if (how == How::track && tracked_ && free == fdp_free_ && fdp_age_ < options_.mode_refresh_cycles) {
      // Between closed-form refreshes: the tracked mode continued by least squares.
      Joints<Scalar> q = tracked_q_;
      for (int k = 0; k < joint_count; ++k)
        if (!has(free, k)) q[k / 3][k % 3] = z[k / 3][k % 3];
      const Scalar residual = refine_unsensed(model_, data_, sensed, q, 10, Scalar(1e-12));
      if (value_of(residual) <= value_of(miss)) {
        ++fdp_age_;
        out.q = q;
        evaluate_closure(model_, data_, q, out.closure);
        parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
        out.modes = fdp_modes_;
        out.other_mode = fdp_other_mode_;
        out.has_other_mode = fdp_has_other_mode_;
        out.valid = out.parity.valid;
        return;
      }
    }
    FdpOptions<Scalar> fo;
    fo.miss_tolerance = miss;
    // Limits with a tolerance: a solved joint at its stop is beyond it half the time by noise.
    fo.apply_joint_limits = false;
    fdp(model_, data_, z, sensed, fdp_, fo);
    for (int m = int(fdp_.solutions.size()) - 1; m >= 0; --m) {
      bool inside = true;
      for (int k = 0; k < joint_count; ++k)
        inside = inside && (!has(free, k) || model_.branches[k / 3].joints[k % 3].within_limits(
                                                 fdp_.solutions[m].joints[k / 3][k % 3], Scalar(options_.limit_tolerance)));
      if (!inside) fdp_.solutions.erase(std::size_t(m));
    }
    // Near a tangency the closed form may return only one of two close modes, and not the
    // one the device is in: the tracked one continued by least squares.
    if (choose && tracked_) add_continued_mode(model_, data_, sensed, z, tracked_q_, double(value_of(miss)), fdp_);
    out.modes = int(fdp_.solutions.size());
    if (choose && fdp_.degenerate) {
      // A locus coincides with another (thesis 6.3.1): the pose is not determined.
      out.ambiguous = true;
      return;
    }
    int best = -1;
    Real best_key = 0;
    std::array<Real, 16> distance{};
    for (int m = 0; m < out.modes; ++m) {
      const auto& sol = fdp_.solutions[m];
      if (choose) {
        distance[m] = tracked_ ? point_set_distance(sol.points, tracked_points_) : rest_distance(sol.points);
        if (best < 0 || distance[m] < best_key) {
          best = m;
          best_key = distance[m];
        }
      } else {
        Closure<Scalar> c;
        Parity<Scalar> p;
        evaluate_closure(model_, data_, sol.joints, c);
        parity(c, zero_, variance_, edge_variance_, free, p);
        if (!p.valid) continue;
        const Real T = value_of(p.statistic);
        if (best < 0 || T < best_key) {
          best = m;
          best_key = T;
          out.closure = c;
          out.parity = p;
        }
      }
    }
    if (best < 0) return;
    if (choose && !tracked_ && out.modes > 1) {
      // Start-up: the rest pose must single out one mode.
      Real second = std::numeric_limits<Real>::infinity();
      for (int m = 0; m < out.modes; ++m)
        if (m != best) second = std::min(second, distance[m]);
      if (!options_.has_rest || !(best_key < Real(options_.rest_ratio) * second)) {
        out.ambiguous = true;
        return;
      }
    }
    out.q = fdp_.solutions[best].joints;
    if (choose) {
      for (int m = 0; m < out.modes; ++m) {
        if (m == best) continue;
        const Vector3<Scalar> d = fdp_.solutions[m].pose.p - fdp_.solutions[best].pose.p;
        if (!out.has_other_mode || value_of(d.norm()) < value_of(out.other_mode.norm())) out.other_mode = d;
        out.has_other_mode = true;
      }
      remember_close_mode(free, fdp_.solutions[best].pose.p, out);
      evaluate_closure(model_, data_, out.q, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
      fdp_free_ = free;
      fdp_age_ = 0;
      fdp_modes_ = out.modes;
      fdp_other_mode_ = out.other_mode;
      fdp_has_other_mode_ = out.has_other_mode;
    }
    out.valid = out.parity.valid;
  }

  /// At a fold of the loci two modes merge. Near it, noise moves them by more than their
  /// separation: the closed form finds both, one, or one near miss between them, the
  /// tracked mode may hop, and a single refresh's separation understates the spread (errors
  /// of 0.1 in at a sigma of 0.01 in were seen). So the largest close-mode offset found
  /// near here (within twice its length of where it was found, the same readings set
  /// aside) stays in the covariance.
  void remember_close_mode(JointMask free, const Vector3<Scalar>& p, Candidate& out) {
    const bool near = has_close_mode_ && free == close_mode_free_ &&
                      value_of((p - close_mode_at_).norm()) < 2 * value_of(close_mode_.norm());
    const bool close = out.has_other_mode && value_of(out.other_mode.norm()) < mode_ambiguity_;
    if (close && !(near && value_of(out.other_mode.norm()) <= value_of(close_mode_.norm()))) {
      close_mode_ = out.other_mode;
      close_mode_at_ = p;
      close_mode_free_ = free;
      has_close_mode_ = true;
    } else if (near) {
      out.other_mode = close_mode_;
      out.has_other_mode = true;
    } else {
      has_close_mode_ = false;
    }
  }

  Real rest_distance(const std::array<Vector3<Scalar>, 3>& p) const {
    if (!options_.has_rest) return 0;
    std::array<Vector3<Scalar>, 3> r;
    for (int i = 0; i < 3; ++i)
      r[i] = (options_.rest.template cast<Scalar>() * model_.branches[i].attachment_P);
    return point_set_distance(p, r);
  }

  /// A pose with its covariance and the branch ends and joints it rests on.
  struct PoseEstimate {
    Pose<Scalar> T_0P;
    Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
    std::array<Vector3<Scalar>, 3> p;
    Joints<Scalar> q;
    bool valid = false;  ///< covariance valid and sqrt(trace) of its position part within max_position_sigma
  };

  /// Maximum-likelihood pose from candidate c (Gauss-Newton on the constraint manifold,
  /// readings `free` solved as unknowns) with its covariance; updates the tracked pose.
  void pose_from(const Joints<Scalar>& z, JointMask free, const Candidate& c, MonitorStatus<Scalar>& s) {
    estimate(z, free, c, estimate_);
    s.T_0P = estimate_.T_0P;
    s.covariance = estimate_.covariance;
    s.pose_valid = true;
    s.covariance_valid = estimate_.valid;
    if (!estimate_.valid) {
      // Nearly singular for these readings: no pose worth reporting.
      s.pose_valid = false;
      s.mode = Mode::lost;
      return;
    }
    track(estimate_);
  }

  void track(const PoseEstimate& e) {
    tracked_ = true;
    tracked_points_ = e.p;
    tracked_q_ = e.q;
  }

  /// The pose of pose_from, without touching the tracked pose.
  void estimate(const Joints<Scalar>& z, JointMask free, const Candidate& c, PoseEstimate& out) {
    Vector9<Scalar> q = stack(c.q) + c.parity.step;
    const Vector9<Scalar> zs = stack(z);
    const Closure<Scalar>* lin = &c.closure;
    const int iterations = free != 0 && free == latched_ ? options_.degraded_ml_iterations : options_.ml_iterations;
    for (int it = 1; it < iterations; ++it) {
      evaluate_closure(model_, data_, unstack(q), work_closure_);
      Vector9<Scalar> offset = zs - q;
      for (int k = 0; k < joint_count; ++k)
        if (has(free, k)) offset[k] = Scalar(0);
      parity(work_closure_, offset, variance_, edge_variance_, free, work_parity_);
      if (!work_parity_.valid) break;
      q += work_parity_.step;
      lin = &work_closure_;
    }
    out.q = unstack(q);
    for (int i = 0; i < 3; ++i) out.p[i] = branch_end(model_, data_, i, out.q[i]);
    out.T_0P = platform_from_points(data_, out.p);
    out.valid = pose_covariance(*lin, out.T_0P.p, variance_, free, out.covariance);
    if (out.valid && value_of(edge_variance_) > 0)
      out.valid = add_branch_end_covariance(out.p, out.T_0P.p, Scalar(edge_variance_ / Scalar(2)), out.covariance);
    if (out.valid && c.has_other_mode && value_of(c.other_mode.norm()) < mode_ambiguity_)
      out.covariance.template topLeftCorner<3, 3>() += c.other_mode * c.other_mode.transpose();
    out.valid = out.valid && position_sigma_ok(out.covariance);
  }

  bool position_sigma_ok(const Matrix6<Scalar>& covariance) const {
    using std::sqrt;
    return value_of(sqrt(covariance.template topLeftCorner<3, 3>().trace())) <= max_position_sigma_;
  }

  /// Several single readings explain the alarm: the pose is the mixture of the eight-reading
  /// poses of the hypotheses `solved`, each weighted by its likelihood in this cycle
  /// (exp(-T_k / 2), equal priors; weights below 1e-6 of the largest dropped), with the
  /// covariance of the mixture (theirs plus the spread of the means). The tracked pose
  /// follows the most probable hypothesis.
  void mixture_pose(const Joints<Scalar>& z, JointMask base, JointMask solved, const std::array<Real, joint_count>& T,
                    MonitorStatus<Scalar>& s) {
    Real best_sum = std::numeric_limits<Real>::infinity();
    for (int k = 0; k < joint_count; ++k)
      if (has(solved, k)) best_sum = std::min(best_sum, T[k]);
    Real total = 0;
    int best = -1, n = 0;
    std::array<Real, joint_count> weight{};
    for (int k = 0; k < joint_count; ++k) {
      if (!has(solved, k) || !(T[k] - best_sum < Real(27.6))) continue;  // exp(-27.6 / 2) = 1e-6
      estimate(z, JointMask(base | bit(k)), hypotheses_[k], hypothesis_pose_[k]);
      if (!hypothesis_pose_[k].valid) continue;
      weight[k] = std::exp(Real(-0.5) * (T[k] - best_sum));
      total += weight[k];
      if (best < 0 || weight[k] > weight[best]) best = k;
      ++n;
    }
    if (n == 0 || !(total > 0)) return;
    const PoseEstimate& ref = hypothesis_pose_[best];
    Vector6<Scalar> mean = Vector6<Scalar>::Zero();
    std::array<Vector6<Scalar>, joint_count> x;
    for (int k = 0; k < joint_count; ++k) {
      if (!(weight[k] > 0)) continue;
      const PoseEstimate& h = hypothesis_pose_[k];
      x[k].template head<3>() = h.T_0P.p - ref.T_0P.p;
      const Eigen::AngleAxis<Scalar> aa(Matrix3<Scalar>(h.T_0P.R * ref.T_0P.R.transpose()));
      x[k].template tail<3>() = aa.axis() * aa.angle();
      mean += Scalar(weight[k] / total) * x[k];
    }
    Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
    for (int k = 0; k < joint_count; ++k) {
      if (!(weight[k] > 0)) continue;
      const Vector6<Scalar> d = x[k] - mean;
      covariance += Scalar(weight[k] / total) * (hypothesis_pose_[k].covariance + d * d.transpose());
    }
    if (!position_sigma_ok(covariance)) return;
    s.T_0P.p = ref.T_0P.p + mean.template head<3>();
    const Scalar angle = mean.template tail<3>().norm();
    s.T_0P.R = value_of(angle) > 0
                   ? Matrix3<Scalar>(Eigen::AngleAxis<Scalar>(angle, Vector3<Scalar>(mean.template tail<3>() / angle)).toRotationMatrix() * ref.T_0P.R)
                   : ref.T_0P.R;
    s.covariance = covariance;
    s.pose_valid = true;
    s.covariance_valid = true;
    s.mode = Mode::degraded;
    track(ref);
  }

  /// Readings whose bias of insensitive_bias_counts the geometry hides or confuses with
  /// another reading l (the hidden ones also in `undetectable`). Hidden: ten cycles (10 ms
  /// at 1 kHz) could miss it more than 0.1% of the time, by every test: this sample's
  /// noncentrality lambda below detect_margin_ (single-sample test and CUSUM), and the
  /// windowed test's noncentrality over the newest ten cycles of its window (the recent
  /// motion) below window_margin_. Confused: a bias b on k moves the closures along b J_k; the isolation's episode
  /// sums then separate k from l by lambda (1 - rho_kl^2) per cycle in expectation
  /// (lambda = b^2 J_k^T M J_k, rho_kl the correlation of the two signatures in the metric
  /// M), and the flag says that `insensitive_window` cycles at the separation rate of the
  /// recent motion (its exponentially weighted mean over the window) would not reach the
  /// isolation margin with 99% probability. rho_kl^2 = 1 exactly where isolation is
  /// impossible: on the RSI geometry joints 1 and 2 of branch i where the platform plane
  /// contains their (parallel) axis direction, z_i . n = 0 (the Binet-Cauchy determinant of
  /// their two signatures is ((p - o_1) x (p - o_2)) . z_i times z_i . n; thesis 6.3.1's
  /// zero orientation), or where the branch's links 1 and 2 are aligned.
  JointMask insensitive(const Candidate& c, JointMask& undetectable) {
    const Eigen::Matrix<Scalar, 9, 9> I = (c.closure.J_e_q.transpose() * c.parity.M).lazyProduct(c.closure.J_e_q);
    const Real window = Real(std::max(1, options_.insensitive_window));
    const Real keep = 1 - 1 / window, bias_counts = insensitive_bias_counts_;
    separation_weight_ = keep * separation_weight_ + 1;
    JointMask out = 0;
    undetectable = 0;
    for (int k = 0; k < joint_count; ++k) {
      const Real ck = value_of(I(k, k));
      const Real lambda = square(bias_counts * gain_[k]) * ck;
      bool bad = !(lambda >= detect_margin_) &&
                 !(options_.windowed && window_noncentrality(k, bias_counts) >= window_margin_);
      if (bad) undetectable = JointMask(undetectable | bit(k));
      for (int l = 0; l < joint_count; ++l) {
        if (l == k) continue;
        const Real cl = value_of(I(l, l));
        const Real rho2 = cl > 0 && ck > 0 ? square(value_of(I(k, l))) / (ck * cl) : Real(1);
        Real& rate = separation_[std::size_t(k)][std::size_t(l)];
        rate = keep * rate + (std::isfinite(lambda) ? lambda * (1 - rho2) : Real(0));
        bad = bad || !(window * rate / separation_weight_ >= separate_margin_);
      }
      if (bad) out = JointMask(out | bit(k));
    }
    return out;
  }

  void isolate(const Joints<Scalar>& z, JointMask base, bool sample_alarm, MonitorStatus<Scalar>& s,
               const Candidate& current) {
    s.mode = Mode::degraded;
    if (count(base) >= 2) {  // a third inconsistency: nothing left to test it with
      s.status = Status::too_many_faults;
      s.mode = Mode::lost;
      return;
    }
    // A cumulative (CUSUM) alarm goes the same way: the episode sums then carry the
    // evidence of many small inconsistencies.
    const Reason why = sample_alarm ? Reason::consistency : Reason::sequential;
    // The nine (or fewer) exclusions, each judged by its parity with that reading free;
    // the statistics are summed over the alarm episode, a sequential likelihood-ratio test
    // between the single-fault hypotheses (a fault of any time profile on reading k).
    // Least squares from the readings first; the closed forms (every mode) only when no
    // reading explains the alarm that way (a fault too large for the nearest assembly).
    // The least-squares pass solves only the hypotheses the linearised test at the current
    // point does not already reject: the `isolation_solves` smallest T - w_k^2 and any below
    // twice the explanation threshold; the others keep that linear statistic.
    JointMask explains = 0;
    const Real cap = 1e3;
    std::array<Real, joint_count> T{};
    const Real linear_gate = current.parity.dof >= 2 ? 2 * explain_[current.parity.dof - 1] : cap;
    for (int k = 0; k < joint_count; ++k)
      T[k] = has(base, k) ? cap : std::min(cap, std::max(Real(0), value_of(current.parity.statistic - current.parity.w2(k))));
    JointMask screened = 0;
    for (int k = 0; k < joint_count; ++k) {
      if (has(base, k)) continue;
      int rank = 0;
      for (int l = 0; l < joint_count; ++l) rank += !has(base, l) && (T[l] < T[k] || (T[l] == T[k] && l < k));
      if (rank < options_.isolation_solves || T[k] < linear_gate) screened = JointMask(screened | bit(k));
    }
    nominal_closure(z);
    JointMask solved = 0;  // hypotheses with a valid eight-reading solution in the last pass
    for (How how : {How::test, How::exact}) {
      solved = 0;
      for (int k = 0; k < joint_count; ++k) {
        if (has(base, k) || (how == How::test && !has(screened, k))) continue;
        Candidate& h = hypotheses_[k];
        solve(z, JointMask(base | bit(k)), h, how);
        T[k] = h.valid ? std::min(cap, value_of(h.parity.statistic)) : cap;
        if (h.valid) solved = JointMask(solved | bit(k));
        if (h.valid && T[k] < explain_[h.parity.dof]) explains = JointMask(explains | bit(k));
      }
      if (explains != 0) break;
    }
    if (explains == 0 && sample_alarm && episode_length_ > 0) {
      // The per-cycle test at isolation_miss rejects the true reading in a thousandth of the
      // cycles of a long episode (6.3.1's confusable pairs); its episode sum, chi-square of
      // dof times the cycles, fails the same test once per episode at that rate. Two faults
      // are claimed only where no single reading's sum is consistent.
      const double cycles = episode_length_ + 1;
      for (int k = 0; k < joint_count; ++k) {
        const int dof = hypotheses_[k].parity.dof;
        if (has(solved, k) && T[k] < detect_[dof] && episode_[k] + T[k] < Real(chi_square_quantile_wh(episode_z_, dof * cycles)))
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
      if (margin > detect_[1]) {
        pending_count_ = pending_ == best ? pending_count_ + 1 : 1;
        pending_ = best;
        if (pending_count_ >= std::max(1, options_.confirm_samples) && episode_length_ >= options_.confirm_samples)
          latch(best, why);
        s.isolated = best;
        s.reason = why;
        settle(z, JointMask(base | bit(best)), s);
        return;
      }
    }
    pending_count_ = 0;
    if (!sample_alarm) {
      // Only the cumulative test has fired: evidence still building.
      s.status = Status::fault_detected;
      pose_from(z, base, current, s);
      return;
    }
    if (n >= 1) {
      // Several readings explain it (6.3.1: joints 1 and 2 of a branch alike): no reading
      // is named; the pose is the mixture of the explaining hypotheses, its covariance
      // their spread included.
      s.status = Status::geometrically_insensitive;
      s.suspect_branch = common_branch(explains);
      s.mode = Mode::lost;
      mixture_pose(z, base, solved, T, s);
      return;
    }
    // No single reading: two on one branch?
    JointMask pairs = 0;
    for (int k = 0; k < joint_count; ++k)
      for (int l = k + 1; l < joint_count; ++l) {
        if (k / 3 != l / 3 || has(base, k) || has(base, l) || count(JointMask(base | bit(k) | bit(l))) > 2) continue;
        solve(z, JointMask(base | bit(k) | bit(l)), work_, How::exact);
        if (work_.valid && value_of(work_.parity.statistic) < explain_[work_.parity.dof])
          pairs = JointMask(pairs | bit(k) | bit(l));
      }
    const int b = common_branch(pairs);
    s.status = pairs != 0 && b >= 0 ? Status::two_faults_one_branch : Status::two_branches;
    s.suspect_branch = b;
    s.mode = Mode::lost;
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
    s.excluded = free;
    solve(z, free, work_, How::track);
    s.status = excluded_status(free);
    if (!work_.valid) {
      s.mode = Mode::lost;
      if (work_.ambiguous) s.status = Status::unknown_pose;
      return;
    }
    s.assembly_modes = work_.modes;
    s.statistic = work_.parity.statistic;
    s.dof = work_.parity.dof;
    s.threshold = Scalar(detect_[work_.parity.dof]);
    s.mode = Mode::degraded;
    pose_from(z, free, work_, s);
  }

  void finish(MonitorStatus<Scalar>& s) {
    s.latched = latched_;
    if (s.mode == Mode::lost) s.pose_valid = false;
    if (!s.pose_valid) s.covariance_valid = false;
    status_ = s;
    nominal_valid_ = false;
  }

  Model<Scalar> model_;
  Data<Scalar> data_;
  MonitorOptions options_;
  ChannelChecks checks_;
  std::array<int, joint_count> channel_{};
  std::array<Real, joint_count> gain_{};
  Vector9<Scalar> variance_ = Vector9<Scalar>::Zero(), zero_ = Vector9<Scalar>::Zero();
  Scalar edge_variance_{0};
  std::array<Real, 4> detect_{}, explain_{};
  Real cusum_threshold_ = 0, separate_margin_ = 0, detect_margin_ = 0;
  Real window_threshold_ = 0, window_margin_ = 0;
  double episode_z_ = 0;  ///< standard normal quantile of isolation_miss (episode sums)
  /// Cycles within which the sensitivity flag asks for detection (10 ms at 1 kHz).
  static constexpr int flag_cycles = 10;

  JointMask latched_ = 0;
  std::array<Reason, joint_count> latch_reason_{};
  std::array<int, joint_count> missing_run_{};
  std::array<int, joint_count> healthy_run_{};  ///< cycles a reading latched for a lost signal has passed the checks
  int pending_ = -1, pending_count_ = 0;
  std::array<Real, joint_count> episode_{};  ///< sums of the eight-reading statistics over the alarm
  int episode_length_ = 0;
  Real cusum_ = 0;
  BasicWindowedBiasTest<Real> window_;
  Real mode_ambiguity_, max_position_sigma_, insensitive_bias_counts_;  ///< the options of these names
  /// Per pair (k, l): exponentially weighted sum of the separation per cycle, and the sum
  /// of the weights (insensitive()).
  std::array<std::array<Real, joint_count>, joint_count> separation_{};
  Real separation_weight_ = 0;
  bool tracked_ = false;
  std::array<Vector3<Scalar>, 3> tracked_points_{};
  Joints<Scalar> tracked_q_{};
  JointMask fdp_free_ = 0;  ///< readings set aside at the last closed-form refresh
  Vector3<Scalar> close_mode_ = Vector3<Scalar>::Zero(), close_mode_at_ = Vector3<Scalar>::Zero();
  JointMask close_mode_free_ = 0;
  bool has_close_mode_ = false;  ///< a close mode remembered (remember_close_mode)
  int fdp_age_ = 0, fdp_modes_ = 0;
  Vector3<Scalar> fdp_other_mode_ = Vector3<Scalar>::Zero();
  bool fdp_has_other_mode_ = false;

  MonitorStatus<Scalar> status_;
  FdpResult<Scalar> fdp_;
  Candidate work_;
  std::array<Candidate, joint_count> hypotheses_;  ///< the eight-reading solutions of the last isolation
  std::array<PoseEstimate, joint_count> hypothesis_pose_;
  PoseEstimate estimate_;
  Closure<Scalar> nominal_closure_, work_closure_;
  Evaluation<Scalar> nominal_branches_;  ///< branch frames at this cycle's readings
  Parity<Scalar> work_parity_;
  bool nominal_valid_ = false;
};

}  // namespace parakin::fault
