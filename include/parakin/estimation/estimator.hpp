// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The estimation pipeline: one A/D sample in, one cycle's estimate out. Fault monitor
/// (hardware checks, parity test, isolation) -> moving average of the readings it accepts ->
/// counts to angles (eq. D.1) -> FDP (3-3-3, or the fault-tolerant case) with assembly-mode
/// tracking -> conditioning of the layout in use -> velocity of the handle frame E in F0,
/// flags of the wire format (stream/packet.hpp); the pose and its covariance: the monitor's
/// per-sample pose through PoseFilter (pose_filter.hpp). A four-branch model (the 3-4 form)
/// takes the same path with fdp_four, without the monitor, streaming the closed form. A cycle
/// without a fresh sample (or without a pose) repeats the last pose, valid for fewer than
/// `hold_cycles` cycles; the deadman switch freezes it.
///
/// The monitor sees every raw sample: its tests assume independent samples of the stated
/// noise, which the moving average would correlate. hcd runs it once per cycle, `parakin
/// monitor` once per row of a counts log, firmware once per ADC sample.
///
/// Build EstimatorModel and Estimator off the real-time path (they allocate); set_model(),
/// reset(), step() and hold() are real-time safe: no allocation, no exception, bounded time.

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "parakin/device/frame.hpp"
#include "parakin/estimation/options.hpp"
#include "parakin/estimation/pose_filter.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/wrench_system.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::estimation {

/// A four-branch model (3-4 form) and the three-branch views its algorithms use.
template <class Scalar>
struct FourBranchKinematics {
  FourBranchModel<Scalar> model;  ///< the model
  FourBranchData<Scalar> data;    ///< its Data and the three-branch views
  /// Copies `m` and derives the data (not real-time).
  explicit FourBranchKinematics(const FourBranchModel<Scalar>& m) : model(m), data(model) {}
};

/// A model with everything the estimator derives from it, the fault monitor included (its
/// latched faults belong to this calibration: a reload or a tare starts a fresh one). Three
/// branches: `monitor` owns the model and its Data, which the whole cycle uses. Four
/// branches: `four` does, and there is no monitor. Built off the loop, then handed to
/// Estimator::set_model().
template <class Scalar>
struct EstimatorModel {
  std::unique_ptr<fault::Monitor<Scalar>> monitor;  ///< three branches: the fault monitor; else null
  /// A copy of `monitor` for a warm-up estimator (Estimator::Role::rehearsal), whose state
  /// it changes instead of the live one's.
  std::unique_ptr<fault::Monitor<Scalar>> rehearsal;
  std::unique_ptr<const FourBranchKinematics<Scalar>> four;  ///< four branches: the model; else null
  /// The FDP's options: the miss tolerance from the sensor noise after the moving average.
  FdpOptions<Scalar> fdp;
  bool monitored = false;      ///< every joint of three branches has a sensor: the monitor's redundancy is there
  Pose<Scalar> rest;           ///< T_0P at rest (model unit): the start-up choice of assembly mode
  double metres_per_unit = 1;  ///< metres in the model's length unit

  /// Three branches, with the monitor built from `settings` (monitor_options()).
  EstimatorModel(const Model<Scalar>& m, const Settings& settings)
      : monitor(std::make_unique<fault::Monitor<Scalar>>(m, monitor_options(settings, metres_per(m.unit)))),
        rehearsal(std::make_unique<fault::Monitor<Scalar>>(*monitor)),
        rest(rest_pose(settings, metres_per(m.unit)).template cast<Scalar>()),
        metres_per_unit(metres_per(m.unit)) {
    monitored = true;
    for (int k = 0; k < fault::joint_count; ++k) monitored = monitored && device::channel_valid(monitor->channel(k));
    // The largest joint noise after averaging, with a floor for unmodelled error.
    double variance = 0;
    for (int k = 0; k < fault::joint_count; ++k)
      if (device::channel_valid(monitor->channel(k))) variance = std::max(variance, double(monitor->variance()[k]));
    fdp.miss_tolerance =
        miss_tolerance_for_noise(data(), Scalar(filtered_joint_sigma(variance, settings.filter_window)));
  }

  /// The 3-4 form.
  EstimatorModel(const FourBranchModel<Scalar>& m, const Settings& settings)
      : four(std::make_unique<const FourBranchKinematics<Scalar>>(m)),
        rest(rest_pose(settings, metres_per(m.unit)).template cast<Scalar>()),
        metres_per_unit(metres_per(m.unit)) {
    const fault::MonitorOptions o = monitor_options(settings, metres_per_unit);
    double variance = 0;  // the largest joint noise, as for three branches
    for (const Branch<Scalar>& b : m.branches)
      for (const Sensor<Scalar>& s : b.sensors)
        if (device::channel_valid(s.channel))
          variance = std::max(variance, fault::reading_variance(o, 0) * double(s.gain) * double(s.gain));
    const Scalar sigma(filtered_joint_sigma(variance, settings.filter_window));
    fdp.miss_tolerance = std::max(miss_tolerance_for_noise(four->data.data[0], sigma),
                                  miss_tolerance_for_noise(four->data.data[1], sigma));
  }

  /// The model's T_PE: the handle frame E in F_P.
  const Transform<Scalar>& T_PE() const noexcept { return four ? four->model.T_PE : monitor->model().T_PE; }
  /// The model and its Data, as the monitor holds them. Three-branch models only (`four` null).
  ///@{
  const Model<Scalar>& model() const noexcept { return monitor->model(); }
  const Data<Scalar>& data() const noexcept { return monitor->data(); }
  ///@}

 private:
  /// The standard deviation of a joint value averaged over the filter window, with a floor
  /// for unmodelled error.
  static double filtered_joint_sigma(double sample_variance, int filter_window) {
    return std::max(1e-4, std::sqrt(sample_variance / filter_window));
  }
};

/// The moving-averaged counts of each joint's sensor (branch-major, three or four branches;
/// NaN where the channel is not ok or out of the potentiometer's span this cycle), also of
/// readings the monitor sets aside. In the estimator's plain value type (RealOf<Scalar>).
template <class Real>
using SensorCountsOf = std::array<std::array<Real, 3>, 4>;
using SensorCounts = SensorCountsOf<double>;  ///< in double: the host's

/// What the latest cycle concluded about the readings and the configuration; its numbers in
/// the estimator's plain value type (`Health`: double).
template <class Real>
struct BasicHealth {
  /// The monitor's mode and status (without the monitor: from the span checks alone).
  ///@{
  fault::Mode mode = fault::Mode::lost;
  fault::Status status = fault::Status::unknown_pose;
  ///@}
  int isolated_channel = -1;                   ///< A/D channel set aside or latched last, -1 none
  fault::Reason reason = fault::Reason::none;  ///< why isolated_channel is set aside
  std::uint32_t latched_channels = 0;          ///< bit per A/D channel latched as failed
  int suspect_branch = -1;                     ///< the monitor's branch under suspicion (ambiguous cases), -1 none
  Real position_sigma{0};  ///< sqrt(trace) of the monitor's position covariance, metres (0: unknown)
  bool detected = false;   ///< the monitor's tests raised an alarm this cycle
  Real statistic{0};       ///< the monitor's parity statistic (chi-square 3 without a fault)
  Real conditioning{1};    ///< conditioning index of the layout judged (1 when not computed)
};
using Health = BasicHealth<double>;  ///< in double: the host's

/// One cycle's result. Pose and velocity of the handle frame E in F0, model unit.
template <class Scalar>
struct Estimate {
  std::uint16_t flags = 0;                        ///< stream::flag bits: pose_valid, degraded, fault_detected,
                                                  ///< ambiguous_mode, near_uncertainty, stale_input, pose_frozen
  std::int64_t t_ns = 0;                          ///< time of the sample the pose was computed from (CLOCK_MONOTONIC)
  Pose<Scalar> T_0E;                              ///< the handle frame in F0 (model unit)
  Vector3<Scalar> v_0 = Vector3<Scalar>::Zero();  ///< velocity of E's origin in F0, model unit / s
  Vector3<Scalar> w_0 = Vector3<Scalar>::Zero();  ///< angular velocity in F0, rad / s
  /// Covariance of T_0E's error: position (model unit) then a small rotation dθ about F0's
  /// axes (rad), T_true = exp([dθ]x) T_est; zero when unknown.
  Eigen::Matrix<Scalar, 6, 6> covariance = Eigen::Matrix<Scalar, 6, 6>::Zero();
  std::uint8_t buttons = 0;            ///< device::buttons() of the sample
  std::uint8_t modes = 0;              ///< assembly modes found
  int isolated_channel = -1;           ///< A/D channel set aside, -1 none
  bool fresh = false;                  ///< computed from this cycle's sample (false: the last pose held)
  BasicHealth<RealOf<Scalar>> health;  ///< the readings and the monitor this cycle
};

/// The pipeline (see the file comment): set_model() before the first cycle, then step() or
/// hold() once per cycle. Not thread-safe; the model is the caller's.
template <class Scalar>
class Estimator {
 public:
  /// live: the loop's own. rehearsal: the same steps on the model's `rehearsal` monitor,
  /// outputs discarded: run on the previous sample before each read, it brings the cycle's
  /// code and the model's data into the caches for the live step.
  enum class Role : std::uint8_t { live, rehearsal };

  /// The plain value type of the cycle's own arithmetic: float for float, so that a
  /// single-precision FPU runs the whole step without software double routines.
  using Real = RealOf<Scalar>;

  /// `options` must be valid (options.hpp: invalid_reason() empty).
  explicit Estimator(const Settings& options, Role role = Role::live)
      : options_(options),
        role_(role),
        span_(options.span.cast<Real>()),
        buttons_(options.buttons.cast<Real>()),
        near_uncertainty_(Real(options.near_uncertainty)),
        near_uncertainty_clear_(Real(options.near_uncertainty_clear)) {}

  /// Switches to `m` (kept alive by the caller; its monitor is used by this estimator alone)
  /// at a cycle boundary; the filters and the assembly-mode tracking carry on, the velocity
  /// history restarts. Real-time safe.
  void set_model(EstimatorModel<Scalar>* m) noexcept {
    model_ = m;
    history_size_ = 0;
    ModeTrackingOptions o;
    o.ambiguity_distance = options_.mode_ambiguity_m / m->metres_per_unit;
    o.max_step = m->four ? max_step_tolerances * double(m->fdp.miss_tolerance) : 0;
    tracker_.set_options(o);
    tracker_.start_from(rest_points());
    const double unit2 = m->metres_per_unit * m->metres_per_unit;
    filter_.set_options(square(options_.acceleration_noise_m) / unit2, square(options_.angular_acceleration_noise),
                        options_.innovation_gate);
    filter_.reset();
    metres_per_unit_ = Real(m->metres_per_unit);
  }
  /// The model set last (null before set_model()).
  const EstimatorModel<Scalar>* model() const noexcept { return model_; }

  /// Forgets the filter contents, the tracked assembly mode, the velocity history and the
  /// monitor's latched faults (the operator's clear); the held pose stays. Real-time safe.
  void reset() noexcept {
    for (auto& branch : filters_)
      for (ChannelFilter& f : branch) f.reset();
    forget_pose();
    near_ = false;
    filter_.reset();
    if (model_->monitor) monitor().reset();
  }

  /// One cycle on a fresh sample: a device::Frame, or a frame of float counts
  /// (device::BasicFrame<float>) for a single-precision MCU. Real-time safe.
  template <class Count>
  const Estimate<Scalar>& step(const device::BasicFrame<Count>& frame) noexcept {
    Estimate<Scalar>& e = estimate_;
    e.buttons = device::buttons(buttons_, frame);
    e.t_ns = frame.t_mono_ns;
    e.fresh = true;
    e.health = {};
    e.v_0.setZero();
    e.w_0.setZero();
    e.covariance.setZero();
    const bool ok = model_->four ? step_four(frame, e) : step_three(frame, e);
    if (ok) {
      e.flags = std::uint16_t(e.flags | stream::flag::pose_valid);
      held_ = e;
      have_held_ = true;
      invalid_ = 0;
    } else {
      hold(e.flags);
    }
    apply_deadman();
    return e;
  }

  /// One cycle without a sample (none arrived in time): the last pose held. Real-time safe.
  const Estimate<Scalar>& hold() noexcept {
    estimate_.fresh = false;
    estimate_.modes = 0;
    hold(0);
    apply_deadman();
    return estimate_;
  }

  /// The settings given at construction.
  const Settings& settings() const noexcept { return options_; }
  /// The latest cycle's result, as step() or hold() returned it.
  const Estimate<Scalar>& estimate() const noexcept { return estimate_; }
  /// Cycles in a row without a pose computed.
  std::uint64_t invalid_cycles() const noexcept { return invalid_; }
  /// The filtered counts of the latest step().
  const SensorCountsOf<Real>& filtered_counts() const noexcept { return counts_; }
  /// The closed form's T_0E on the moving-averaged readings of the latest step that found
  /// one, which the mode tracking and the flags judge (the monitor's mixture when the
  /// readings are geometrically insensitive); the streamed pose where the filter does not run.
  const Pose<Scalar>& closed_form_pose() const noexcept { return closed_form_T_0E_; }
  /// The streamed pose's filter (three branches with the monitor).
  const PoseFilter<Scalar>& pose_filter() const noexcept { return filter_; }

 private:
  using Points = std::array<Vector3<Scalar>, 3>;
  template <std::size_t N>
  using BranchJoints = std::array<Vector3<Scalar>, N>;
  template <std::size_t N>
  using BranchSensed = std::array<std::array<bool, 3>, N>;

  /// One A/D channel's moving average over the last `window` accepted samples.
  class ChannelFilter {
   public:
    void reset() noexcept { size_ = next_ = 0; }
    Real push(Real x, int window) noexcept {
      samples_[next_] = x;
      next_ = (next_ + 1) % window;
      if (size_ < window) ++size_;
      Real sum(0);
      for (int k = 0; k < size_; ++k) sum += samples_[k];
      return sum / Real(size_);
    }

   private:
    std::array<Real, max_filter_window> samples_{};
    int size_ = 0, next_ = 0;
  };

  /// No pose computed this cycle: the last one repeated, valid for fewer than hold_cycles
  /// cycles; `flags` are the state this cycle found (its pose_valid cleared).
  void hold(std::uint16_t flags) noexcept {
    Estimate<Scalar>& e = estimate_;
    ++invalid_;
    const bool still_valid = have_held_ && invalid_ < std::uint64_t(options_.hold_cycles);
    if (have_held_) {
      e.T_0E = held_.T_0E;
      e.covariance = held_.covariance;
      e.t_ns = held_.t_ns;
    }
    e.v_0.setZero();
    e.w_0.setZero();
    e.flags = std::uint16_t((flags & ~stream::flag::pose_valid) | stream::flag::stale_input |
                            (still_valid ? stream::flag::pose_valid : 0));
  }

  /// The deadman's release freezes the pose: the one at the release, or the first valid one
  /// after it.
  void apply_deadman() noexcept {
    if (options_.deadman_button < 0) return;
    Estimate<Scalar>& e = estimate_;
    const bool engaged = (e.buttons >> options_.deadman_button) & 1u;
    if (!engaged && (!frozen_ || !(frozen_pose_.flags & stream::flag::pose_valid))) frozen_pose_ = e;
    frozen_ = !engaged;
    if (frozen_) {
      e.T_0E = frozen_pose_.T_0E;
      e.covariance = frozen_pose_.covariance;
      e.v_0.setZero();
      e.w_0.setZero();
      e.flags = std::uint16_t(e.flags | stream::flag::pose_frozen);
    }
  }

  template <class Count>
  bool step_three(const device::BasicFrame<Count>& frame, Estimate<Scalar>& e) noexcept {
    const Model<Scalar>& model = model_->model();
    e.flags = 0;
    fault::JointMask excluded = 0;
    const bool monitored = options_.monitor && model_->monitored;
    const fault::MonitorStatus<Scalar>* verdict = nullptr;
    if (monitored) {
      verdict = &monitor().update(frame);
      excluded = verdict->excluded;
      note_monitor(*verdict, e);
    }
    Joints<Scalar> q{};
    Sensed sensed{};
    const Rejected rejected = read_sensors(frame, model.branches, excluded, q, sensed);
    note_rejected(rejected, !monitored, e);
    if (verdict && verdict->mode == fault::Mode::lost) {
      // Two faults, or too few good readings: no pose rather than a guess.
      e.modes = 0;
      return no_pose();
    }
    if (verdict && verdict->status == fault::Status::geometrically_insensitive) {
      // Several readings explain the fault equally: the monitor's mixture of their
      // hypotheses, whose covariance covers the spread (no reading to leave out here).
      Points p;
      for (int i = 0; i < 3; ++i) p[i] = verdict->T_0P * model.branches[i].attachment_P;
      tracker_.reset(p);
      history_size_ = 0;
      e.modes = std::uint8_t(verdict->assembly_modes);
      e.T_0E = closed_form_T_0E_ = verdict->T_0P * model_->T_PE();
      filter_pose(*verdict, frame.t_mono_ns, e);
      return true;
    }

    const SensingCase sensing = sensing_case(sensed);
    const bool continuable = tracker_.initialised() && sensing != SensingCase::s333 && sensing != SensingCase::invalid;
    // bounded_cycle, a reading set aside and the mode tracked: the tracked mode continued by
    // least squares, the closed form (every mode) only as a refresh, due refresh_cycles
    // cycles after the last or when the readings set aside change, and run on a cycle where
    // the monitor did none of its heavy work (an alarm's isolation, its own closed form).
    bool held = false;
    if (options_.bounded_cycle && continuable) {
      if (sensed != refreshed_sensed_) {
        refreshed_sensed_ = sensed;
        since_refresh_ = refresh_cycles;  // due; until then one mode known, no verdicts
        refresh_modes_ = 1;
        refresh_flags_ = 0;
      }
      const bool monitor_heavy = verdict && (verdict->detected || verdict->closed_form);
      if (since_refresh_ < refresh_cycles || monitor_heavy) {
        result_.solutions.clear();
        result_.status = FdpStatus::no_solution;
        result_.degenerate = false;
        result_.sensing_case = sensing;
        held =
            add_continued_mode(model, model_->data(), sensed, q, previous_joints_, model_->fdp.miss_tolerance, result_);
      }
    }
    bool continued = false;
    if (held) {
      ++since_refresh_;
    } else {
      fdp(model, model_->data(), q, sensed, result_, model_->fdp);
      continued = continuable && add_continued_mode(model, model_->data(), sensed, q, previous_joints_,
                                                    model_->fdp.miss_tolerance, result_);
      refreshed_sensed_ = sensed;
      since_refresh_ = 0;
    }
    e.modes = std::uint8_t(held ? refresh_modes_ : result_.solutions.size());
    if (result_.status != FdpStatus::ok || result_.solutions.empty()) return no_pose();
    const int mode = choose_mode(result_.solutions, e);
    if (mode < 0) return no_pose();
    const FdpSolution<Scalar>& chosen = result_.solutions[mode];
    // A tracked mode the closed form no longer finds has merged with another: at an
    // uncertainty configuration (thesis 2.3), as are coincident loci (degenerate).
    const bool merged = continued && mode == int(result_.solutions.size()) - 1;
    // Between refreshes the last refresh's mode count and verdicts (ambiguous mode, modes
    // merged or degenerate) hold.
    if (held) {
      e.flags = std::uint16_t(e.flags | refresh_flags_);
    } else {
      refresh_modes_ = e.modes;
      refresh_flags_ = std::uint16_t((e.flags & stream::flag::ambiguous_mode) |
                                     (result_.degenerate || merged ? stream::flag::near_uncertainty : 0));
    }
    const Actuated& layout = options_.layout_in_use ? sensed : options_.layout;
    // Nine readings in use cannot lose rank (thesis Table 3.1): not computed then. A
    // bounded cycle's refresh keeps the conditioning of the cycle before (same layout).
    const bool keep = options_.bounded_cycle && !held && continuable && layout == conditioning_layout_;
    conditioning_layout_ = layout;
    const bool near =
        layout == all_sensed() ? clear_near()
        : keep                 ? near_uncertainty(conditioning_, e)
               : near_uncertainty(Real(conditioning_index(model, model_->data(), chosen.joints, layout, wrenches_)), e);
    if (near || result_.degenerate || merged) e.flags |= stream::flag::near_uncertainty;
    previous_joints_ = chosen.joints;
    e.T_0E = closed_form_T_0E_ = chosen.pose * model_->T_PE();
    const Data<Scalar>& data = model_->data();
    update_velocity(chosen.pose, chosen.points, chosen.joints, model.branches, frame.t_mono_ns, e,
                    [&](int i, const Vector3<Scalar>& q_i, std::array<Transform<Scalar>, 4>& frames) {
                      branch_frames(model, data, i, q_i, frames);
                    });
    if (verdict) filter_pose(*verdict, frame.t_mono_ns, e);
    return true;
  }

  /// The 3-4 form: fdp_four on the readings that pass the plain checks, its modes tracked
  /// by their platform triangle p_01 p_2 p_3 (branch 1's end is branch 0's).
  template <class Count>
  bool step_four(const device::BasicFrame<Count>& frame, Estimate<Scalar>& e) noexcept {
    const FourBranchKinematics<Scalar>& k = *model_->four;
    e.flags = 0;
    FourJoints<Scalar> q{};
    FourSensed sensed{};
    const Rejected rejected = read_sensors(frame, k.model.branches, 0, q, sensed);
    note_rejected(rejected, true, e);
    if (rejected.count > 0) {
      // What is left (2-2-1-2, say) is closed form but often near uncertainty with many
      // modes, where tracking cannot vouch for the mode: no pose until the reading is back.
      e.health.mode = fault::Mode::lost;
      e.modes = 0;
      return no_pose();
    }
    fdp_four(k.model, k.data, q, sensed, result_four_, model_->fdp);
    e.modes = std::uint8_t(result_four_.solutions.size());
    if (result_four_.status != FdpStatus::ok || result_four_.solutions.empty()) return no_pose();
    platforms_.clear();
    for (const FourBranchSolution<Scalar>& s : result_four_.solutions)
      platforms_.push_back(PlatformPoints{Points{s.points[0], s.points[2], s.points[3]}});
    // No least-squares continuation here (add_continued_mode is three-branch): where the
    // closed form loses the tracked mode, the nearest left is another mode, refused as a
    // jump of more than noise and motion allow in a cycle (set_model: max_step).
    const int mode = choose_mode(platforms_, e);
    if (mode < 0) return no_pose();
    const FourBranchSolution<Scalar>& chosen = result_four_.solutions[mode];
    const bool near =
        near_uncertainty(Real(conditioning_index(k.model, k.data, chosen.joints, sensed, wrenches_four_)), e);
    if (near || result_four_.degenerate) e.flags |= stream::flag::near_uncertainty;
    e.T_0E = closed_form_T_0E_ = chosen.pose * model_->T_PE();
    update_velocity(chosen.pose, chosen.points, chosen.joints, k.model.branches, frame.t_mono_ns, e,
                    [&](int i, const Vector3<Scalar>& q_i, std::array<Transform<Scalar>, 4>& frames) {
                      const int v = view_of_branch[i];
                      branch_frames(k.data.views[v], k.data.data[v], slot_in_view[i], q_i, frames);
                    });
    return true;
  }

  /// How far (in miss tolerances) a four-branch mode may move in a cycle before it is
  /// taken for another.
  static constexpr double max_step_tolerances = 3;
  /// bounded_cycle: cycles between closed-form refreshes while a reading is set aside (the
  /// monitor's mode_refresh_cycles).
  static constexpr int refresh_cycles = 20;

  struct Rejected {
    int count = 0, channel = -1;  ///< readings with a sensor not used this cycle; the last one's channel
  };

  /// Each sensor's reading through the span check and its moving average, to joint values
  /// (eq. D.1); sensed where it passed and the monitor did not set it aside.
  template <std::size_t N, class Count>
  Rejected read_sensors(const device::BasicFrame<Count>& frame, const std::array<Branch<Scalar>, N>& branches,
                        fault::JointMask excluded, BranchJoints<N>& q, BranchSensed<N>& sensed) noexcept {
    Rejected r;
    for (std::size_t i = 0; i < N; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<Scalar>& s = branches[i].sensors[j];
        ChannelFilter& filter = filters_[i][j];
        if (device::reading_in_span(frame, s.channel, span_)) {
          counts_[i][j] = filter.push(Real(frame.counts[s.channel]), options_.filter_window);
          q[i][j] = device::joint_value(s, counts_[i][j]);
        } else {
          filter.reset();
          counts_[i][j] = std::numeric_limits<Real>::quiet_NaN();
        }
        sensed[i][j] = !fault::has(excluded, int(3 * i) + j) && std::isfinite(counts_[i][j]);
        if (!sensed[i][j] && device::channel_valid(s.channel)) {
          ++r.count;
          r.channel = s.channel;
        }
      }
    return r;
  }

  /// Readings left out are a fault detected and a degraded pose; without the monitor, one
  /// such reading is also the isolated channel.
  void note_rejected(const Rejected& r, bool unmonitored, Estimate<Scalar>& e) noexcept {
    if (r.count > 0) e.flags |= stream::flag::fault_detected | stream::flag::degraded;
    if (unmonitored) {
      e.health.isolated_channel = r.count == 1 ? r.channel : -1;
      e.health.mode = r.count ? fault::Mode::degraded : fault::Mode::nominal;
      e.health.status = r.count ? fault::Status::fault_isolated : fault::Status::consistent;
    }
    e.isolated_channel = e.health.isolated_channel;
  }

  bool no_pose() noexcept {
    forget_pose();
    return false;
  }

  void forget_pose() noexcept {
    history_size_ = 0;
    tracker_.clear();
    filter_.reset();
    refreshed_sensed_ = Sensed{};
  }

  /// The readings' variance factor this cycle: the monitor's parity statistic over its
  /// degrees of freedom, or its windowed bias statistic (one degree), the larger, where
  /// either lies beyond its chi-square 99.9% point; else 1. A fault building up below the
  /// alarm threshold makes the readings more inconsistent than their stated noise, and the
  /// pose that rests on them less certain (docs/estimation.md).
  static Real variance_factor(const fault::MonitorStatus<Scalar>& m) noexcept {
    constexpr Real significant[] = {Real(0), Real(10.828), Real(13.816), Real(16.266)};  // chi-square 99.9%, 1-3 dof
    Real factor(1);
    const Real parity(m.statistic), window(m.window_statistic);
    if (m.dof >= 1 && m.dof <= 3 && parity > significant[m.dof]) factor = parity / Real(m.dof);
    if (window > significant[1]) factor = std::max(factor, window);
    return factor;
  }

  /// The streamed pose and its covariance: the monitor's per-sample maximum-likelihood pose
  /// of E through the constant-velocity filter. Without a covariance from the monitor the
  /// closed form's pose stays, with none (zero), and the filter restarts at the next. An
  /// alarm, or a change in the readings set aside, restarts it too: what it averaged before
  /// may hold the fault. The measurement's noise is scaled by the readings' variance factor.
  /// The monitor's term for a nearby assembly mode is an error common to every cycle, not
  /// noise: the filter neither averages it down nor lets it outweigh the samples; it is added
  /// to the streamed covariance instead (docs/estimation.md).
  void filter_pose(const fault::MonitorStatus<Scalar>& m, std::int64_t t_ns, Estimate<Scalar>& e) noexcept {
    if (m.detected || m.excluded != filtered_excluded_) filter_.restart_pose();
    filtered_excluded_ = m.excluded;
    if (!m.pose_valid || !m.covariance_valid) {
      filter_.reset();
      return;
    }
    // The covariance of F_P's origin and rotation to E's: dp_E = dp_P - [R_0P p_PE]x dθ.
    const Transform<Scalar>& T_PE = model_->T_PE();
    const Vector3<Scalar> r = m.T_0P.R * T_PE.p;
    Eigen::Matrix<Scalar, 6, 6> A = Eigen::Matrix<Scalar, 6, 6>::Identity();
    A.template topRightCorner<3, 3>() << Scalar(0), r.z(), -r.y(), -r.z(), Scalar(0), r.x(), r.y(), -r.x(), Scalar(0);
    filter_.update(m.T_0P * T_PE, Scalar(variance_factor(m)) * A * (m.covariance - m.mode_covariance) * A.transpose(),
                   t_ns);
    e.T_0E = filter_.pose();
    e.covariance = filter_.pose_covariance() + A * m.mode_covariance * A.transpose();
  }

  void note_monitor(const fault::MonitorStatus<Scalar>& m, Estimate<Scalar>& e) noexcept {
    const fault::Monitor<Scalar>& monitor = this->monitor();
    BasicHealth<Real>& h = e.health;
    h.mode = m.mode;
    h.status = m.status;
    h.reason = m.reason;
    h.suspect_branch = m.suspect_branch;
    h.detected = m.detected;
    h.statistic = Real(m.statistic);
    h.isolated_channel = m.isolated >= 0 ? monitor.channel(m.isolated) : -1;
    for (int k = 0; k < fault::joint_count; ++k)
      if (fault::has(m.latched, k)) h.latched_channels |= 1u << monitor.channel(k);
    if (m.covariance_valid) h.position_sigma = metres_per_unit_ * Real(m.position_sigma());
    if (m.status != fault::Status::consistent || m.detected) e.flags |= stream::flag::fault_detected;
    if (m.mode == fault::Mode::degraded) e.flags |= stream::flag::degraded;
  }

  /// The conditioning index of the judged layout at the chosen pose, through the hysteresis band.
  bool near_uncertainty(Real conditioning, Estimate<Scalar>& e) noexcept {
    e.health.conditioning = conditioning_ = conditioning;
    if (conditioning < near_uncertainty_) near_ = true;
    if (conditioning > near_uncertainty_clear_) near_ = false;
    return near_;
  }
  bool clear_near() noexcept { return near_ = false; }

  /// The assembly mode continuous with the tracked one (ModeTracker), -1 if none; the
  /// ambiguous flag where continuity cannot decide.
  template <class Solutions>
  int choose_mode(const Solutions& sols, Estimate<Scalar>& e) noexcept {
    const BasicModeTrack<Real> t = tracker_.update(sols);
    if (t.verdict != ModeVerdict::tracked && t.verdict != ModeVerdict::none) e.flags |= stream::flag::ambiguous_mode;
    return t.index;
  }

  /// The platform's attachment points at the rest pose (three branches; the 3-4 form's
  /// p_01 p_2 p_3).
  Points rest_points() const noexcept {
    Points p;
    for (int i = 0; i < 3; ++i) {
      const Vector3<Scalar>& a = model_->four ? model_->four->model.branches[i == 0 ? 0 : i + 1].attachment_P
                                              : model_->model().branches[i].attachment_P;
      p[i] = model_->rest * a;
    }
    return p;
  }

  /// Joint rates over the filter window, through the branch Jacobians (thesis C.19-C.22) to
  /// the branch-end velocities, and the rigid twist that best fits them; zeros until the
  /// window is full. `branch_frames_of(i, q_i, frames)` gives branch i's joint frames.
  template <std::size_t N, class BranchFrames>
  void update_velocity(const Pose<Scalar>& T_0P, const BranchJoints<N>& points, const BranchJoints<N>& joints,
                       const std::array<Branch<Scalar>, N>& branches, std::int64_t t_ns, Estimate<Scalar>& e,
                       BranchFrames branch_frames_of) noexcept {
    const int window = options_.filter_window;
    const int slot = int(history_count_ % std::uint64_t(window + 1));
    std::copy(joints.begin(), joints.end(), history_[slot].joints.begin());
    history_[slot].t_ns = t_ns;
    ++history_count_;
    if (history_size_ <= window) ++history_size_;
    if (history_size_ <= window) return;
    const Sample& old = history_[(slot + 1) % (window + 1)];
    const Scalar dt(seconds_between<Real>(old.t_ns, t_ns));
    if (!(dt > Scalar(0))) return;
    BranchJoints<N> v_points;
    Vector3<Scalar> v_c = Vector3<Scalar>::Zero(), c = Vector3<Scalar>::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      std::array<Transform<Scalar>, 4> frames;
      branch_frames_of(int(i), joints[i], frames);
      v_points[i].setZero();
      for (int j = 0; j < 3; ++j) {
        const Vector3<Scalar> z = frames[j].R.col(2);
        const bool revolute = branches[i].joints[j].type == JointType::revolute;
        Scalar dq = joints[i][j] - old.joints[i][j];
        using std::remainder;
        if (revolute) dq = remainder(dq, 2 * Constants<Scalar>::pi());  // angles are wrapped
        v_points[i] += dq / dt * (revolute ? Vector3<Scalar>(z.cross(points[i] - frames[j].p)) : z);
      }
      v_c += v_points[i] / Scalar(N);
      c += points[i] / Scalar(N);
    }
    Matrix3<Scalar> M = Matrix3<Scalar>::Zero();
    Vector3<Scalar> b = Vector3<Scalar>::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      const Vector3<Scalar> r = points[i] - c;
      M += r.squaredNorm() * Matrix3<Scalar>::Identity() - r * r.transpose();
      b += r.cross(v_points[i] - v_c);
    }
    e.w_0 = M.ldlt().solve(b);
    const Vector3<Scalar> p_E = (T_0P * model_->T_PE()).p;
    e.v_0 = v_c + e.w_0.cross(p_E - c);
  }

  struct Sample {
    std::array<Vector3<Scalar>, 4> joints;  ///< of three or four branches
    std::int64_t t_ns;
  };
  struct PlatformPoints {
    Points points;
  };

  fault::Monitor<Scalar>& monitor() const noexcept {
    return role_ == Role::rehearsal ? *model_->rehearsal : *model_->monitor;
  }

  Settings options_;
  Role role_;
  device::BasicAdSpan<Real> span_;        ///< options_.span, in Real
  device::BasicButtonMap<Real> buttons_;  ///< options_.buttons, in Real
  Real near_uncertainty_, near_uncertainty_clear_;
  Real metres_per_unit_{1};
  EstimatorModel<Scalar>* model_ = nullptr;
  Estimate<Scalar> estimate_;
  Estimate<Scalar> held_;  ///< the last pose computed
  bool have_held_ = false;
  std::uint64_t invalid_ = 0;     ///< cycles in a row without a pose computed
  Estimate<Scalar> frozen_pose_;  ///< the pose when the deadman switch was released
  bool frozen_ = false;
  WrenchSystem<Scalar> wrenches_;
  WrenchSystem<Scalar, 4> wrenches_four_;
  bool near_ = false;
  std::array<std::array<ChannelFilter, 3>, 4> filters_;
  SensorCountsOf<Real> counts_{};
  FdpResult<Scalar> result_;
  FourBranchFdpResult<Scalar> result_four_;
  StaticVector<PlatformPoints, 16> platforms_;  ///< the 3-4 form's modes by their platform points
  ModeTracker<Scalar, 3> tracker_;              ///< of the platform points
  PoseFilter<Scalar> filter_;                   ///< the streamed pose (three branches, monitored)
  Pose<Scalar> closed_form_T_0E_;
  fault::JointMask filtered_excluded_ = 0;  ///< the readings set aside when the filter last ran
  Joints<Scalar> previous_joints_{};
  Sensed refreshed_sensed_{};        ///< bounded_cycle: the readings in use at the last refresh
  int since_refresh_ = 0;            ///< cycles continued since it
  std::uint8_t refresh_modes_ = 0;   ///< its mode count
  std::uint16_t refresh_flags_ = 0;  ///< its ambiguous_mode and near_uncertainty verdicts
  Actuated conditioning_layout_{};   ///< the layout of conditioning_
  Real conditioning_{1};             ///< the last conditioning index computed
  std::array<Sample, max_filter_window + 1> history_{};
  std::uint64_t history_count_ = 0;
  int history_size_ = 0;
};

}  // namespace parakin::estimation
