#pragma once
/// The per-cycle computation of hcd, without timing or I/O: fault monitor (hardware checks,
/// parity test, isolation) -> moving average of the readings it accepts -> counts to angles
/// -> FDP (3-3-3, or the fault-tolerant case) with assembly-mode tracking -> conditioning of
/// the sensing layout in use -> pose and velocity in the world frame (metres, REP 103).
/// The monitor sees every raw sample: its tests assume independent samples of the stated
/// noise, which the moving average would correlate. The loop (loop.hpp) calls step() once
/// per cycle; tests feed it recorded frames to recompute the streamed poses. Construct
/// ModelState and the Pipeline outside the loop (allocates); set_model() and step() are
/// real-time safe: no allocation, no exceptions, bounded time.

#include <Eigen/Cholesky>
#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "parakin/device/frame.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/screw/wrench_system.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::hcd {

/// A model with everything the loop derives from it, the fault monitor included (its
/// latched faults belong to this calibration: a reload or a tare starts a fresh one); built
/// off the loop, then handed over.
struct ModelState {
  fault::Monitor<double> monitor;  ///< owns the model and its Data, which the whole cycle uses
  FdpOptions<double> fdp;
  bool monitored = false;  ///< every joint has a sensor: the monitor's redundancy is there
  Pose<double> rest;       ///< T_0P at rest (model unit): the start-up choice of assembly mode
  double metres_per_unit = 1;
  std::uint64_t hash = 0;  ///< FNV-1a 64 of format_model(model)
  std::string source;      ///< built-in name or file path

  /// `filter_window`: the moving average the FDP's readings pass through (their noise).
  ModelState(const Model<double>& m, std::uint64_t model_hash, std::string from, const fault::MonitorOptions& monitor_options,
             int filter_window)
      : monitor(m, monitor_options),
        rest(monitor_options.rest),
        metres_per_unit(metres_per(m.unit)),
        hash(model_hash),
        source(std::move(from)) {
    monitored = true;
    for (int k = 0; k < fault::joint_count; ++k) monitored = monitored && device::channel_valid(monitor.channel(k));
    // The largest joint noise after averaging, with a floor for unmodelled error.
    double sigma = 0;
    for (int k = 0; k < fault::joint_count; ++k)
      if (device::channel_valid(monitor.channel(k))) sigma = std::max(sigma, monitor.variance()[k]);
    fdp.miss_tolerance = miss_tolerance_for_noise(data(), std::max(1e-4, std::sqrt(sigma / filter_window)));
  }

  const Model<double>& model() const noexcept { return monitor.model(); }
  const Data<double>& data() const noexcept { return monitor.data(); }
};

inline constexpr int max_filter_window = 32;

/// The moving-averaged counts of each joint's sensor (branch-major; NaN where the channel
/// is not ok or out of the potentiometer's span this cycle), also of readings the monitor
/// sets aside.
using SensorCounts = std::array<std::array<double, 3>, 3>;

struct PipelineOptions {
  int filter_window = 5;          ///< moving average over this many samples (thesis D.3), 1..32
  Transform<double> T_W0;         ///< mounting: F0 in the world frame, metres
  device::ButtonMap buttons;
  device::AdSpan span;
  bool monitor = true;            ///< run the fault monitor; off: only the plain per-channel checks
  /// The layout whose conditioning sets the near-uncertainty flag: the readings in use
  /// (`layout_in_use`), or a fixed actuation layout (a force-feedback master's motors).
  bool layout_in_use = true;
  Actuated layout = all_sensed();
  double near_uncertainty = 0.05;        ///< flag when the conditioning index falls below this
  double near_uncertainty_clear = 0.08;  ///< and clear it when it rises above this (hysteresis)
  /// Another assembly mode within this distance (m) of the tracked one: the ambiguous flag.
  double mode_ambiguity = 0.002;
};

/// One A/D channel's moving average over the last `window` accepted samples.
class ChannelFilter {
 public:
  void reset() noexcept { size_ = next_ = 0; }
  double push(double x, int window) noexcept {
    samples_[next_] = x;
    next_ = (next_ + 1) % window;
    if (size_ < window) ++size_;
    double sum = 0;
    for (int k = 0; k < size_; ++k) sum += samples_[k];
    return sum / size_;
  }

 private:
  std::array<double, max_filter_window> samples_{};
  int size_ = 0, next_ = 0;
};

/// The plain per-channel check, also with the monitor on: a reading is used only if its
/// channel is ok and inside the potentiometer span.
inline bool reading_plausible(const device::Frame& f, int channel, const device::AdSpan& span) noexcept {
  return device::channel_valid(channel) && f.status[channel] == device::ChannelStatus::ok &&
         f.counts[channel] >= span.pot_low && f.counts[channel] <= span.pot_high;
}

/// What the latest cycle concluded about the readings and the configuration.
struct Health {
  fault::Mode mode = fault::Mode::lost;
  fault::Status status = fault::Status::unknown_pose;
  int isolated_channel = -1;   ///< A/D channel set aside or latched last, -1 none
  fault::Reason reason = fault::Reason::none;
  std::uint32_t latched_channels = 0;  ///< bit per A/D channel latched as failed
  int suspect_branch = -1;
  double position_sigma = 0;   ///< sqrt(trace) of the position covariance, metres (0: unknown)
  double conditioning = 1;     ///< conditioning index of the layout judged (1 when not computed)
};

class Pipeline {
 public:
  explicit Pipeline(const PipelineOptions& options) : options_(options) {}

  /// Switches to `m` (kept alive by the caller; its monitor is used by this pipeline alone)
  /// at a cycle boundary; the filters and the assembly-mode tracking carry on, the velocity
  /// history restarts. Real-time safe.
  void set_model(ModelState* m) noexcept {
    model_ = m;
    history_size_ = 0;
  }
  const ModelState* model() const noexcept { return model_; }

  /// Forgets the filter contents, the previous pose, the velocity history and the
  /// monitor's latched faults (the operator's clear). Real-time safe.
  void reset() noexcept {
    for (auto& branch : filters_)
      for (ChannelFilter& f : branch) f.reset();
    forget_pose();
    near_ = false;
    model_->monitor.reset();
  }

  /// One cycle on a fresh frame: fills the pose fields, buttons, modes, isolated channel and
  /// the flags (only state_flags: valid, degraded, fault detected, ambiguous, near uncertainty);
  /// false (and `out`'s pose untouched) when no pose could be computed. Real-time safe.
  bool step(const device::Frame& frame, stream::PosePacket& out) noexcept {
    const Model<double>& model = model_->model();
    out.buttons = device::buttons(options_.buttons, frame);
    out.t_mono_ns = std::uint64_t(frame.t_mono_ns);
    std::uint16_t flags = 0;
    fault::JointMask excluded = 0;
    health_ = Health{};
    const bool monitored = options_.monitor && model_->monitored;
    const fault::MonitorStatus<double>* verdict = nullptr;
    if (monitored) {
      verdict = &model_->monitor.update(frame, 1e-9 * double(frame.t_mono_ns));
      excluded = verdict->excluded;
      note_monitor(*verdict, flags);
    }
    Joints<double> q{};
    Sensed sensed{};
    int rejected = 0, rejected_channel = -1;
    for (int k = 0; k < fault::joint_count; ++k) {
      const int i = k / 3, j = k % 3;
      const Sensor<double>& s = model.branches[i].sensors[j];
      ChannelFilter& filter = filters_[i][j];
      if (reading_plausible(frame, s.channel, options_.span)) {
        counts_[i][j] = filter.push(frame.counts[s.channel], options_.filter_window);
        q[i][j] = s.gain * counts_[i][j] + s.offset;
      } else {
        filter.reset();
        counts_[i][j] = std::numeric_limits<double>::quiet_NaN();
      }
      sensed[i][j] = !fault::has(excluded, k) && std::isfinite(counts_[i][j]);
      if (!sensed[i][j] && device::channel_valid(s.channel)) {
        ++rejected;
        rejected_channel = s.channel;
      }
    }
    if (rejected > 0) flags |= stream::flag::fault_detected | stream::flag::degraded;
    if (!monitored) {
      out.isolated_channel = rejected == 1 ? std::uint8_t(rejected_channel) : stream::no_channel;
      health_.isolated_channel = rejected == 1 ? rejected_channel : -1;
      health_.mode = rejected ? fault::Mode::degraded : fault::Mode::nominal;
      health_.status = rejected ? fault::Status::fault_isolated : fault::Status::consistent;
    } else {
      out.isolated_channel = health_.isolated_channel >= 0 ? std::uint8_t(health_.isolated_channel) : stream::no_channel;
    }
    if (verdict && verdict->mode == fault::Mode::lost) {
      // Two faults, or too few good readings: no pose rather than a guess.
      forget_pose();
      out.modes = 0;
      out.flags = flags;
      return false;
    }
    if (verdict && verdict->status == fault::Status::geometrically_insensitive) {
      // Several readings explain the fault equally: the monitor's mixture of their
      // hypotheses, whose covariance covers the spread (no reading to leave out here).
      Points p;
      for (int i = 0; i < 3; ++i) p[i] = verdict->T_0P * model.branches[i].attachment_P;
      track(p, false);
      history_size_ = 0;
      write_pose(verdict->T_0P, out);
      out.linear_velocity = {};
      out.angular_velocity = {};
      out.modes = std::uint8_t(verdict->assembly_modes);
      out.flags = std::uint16_t(flags | stream::flag::pose_valid);
      return true;
    }

    fdp(model, model_->data(), q, sensed, result_, model_->fdp);
    const bool continued = tracked_ > 0 && result_.sensing_case != SensingCase::s333 &&
                           result_.sensing_case != SensingCase::invalid &&
                           add_continued_mode(model, model_->data(), sensed, q, previous_joints_,
                                              model_->fdp.miss_tolerance, result_);
    out.modes = std::uint8_t(result_.solutions.size());
    if (result_.status != FdpStatus::ok || result_.solutions.empty()) {
      forget_pose();
      out.flags = flags;
      return false;
    }
    const FdpSolution<double>* mode = choose_mode(flags);
    if (!mode) {
      forget_pose();
      out.flags = flags;
      return false;
    }
    const FdpSolution<double>& chosen = *mode;
    // A tracked mode the closed form no longer finds has merged with another: at an
    // uncertainty configuration (thesis 2.3), as are coincident loci (degenerate).
    const bool merged = continued && &chosen == &result_.solutions.back();
    if (near_uncertainty(chosen, sensed) || result_.degenerate || merged) flags |= stream::flag::near_uncertainty;
    track(chosen.points, true);
    previous_joints_ = chosen.joints;
    write_pose(chosen.pose, out);
    update_velocity(chosen, frame.t_mono_ns, out);
    out.flags = std::uint16_t(flags | stream::flag::pose_valid);
    return true;
  }

  /// The filtered counts of the latest step().
  const SensorCounts& filtered_counts() const noexcept { return counts_; }
  /// The monitor's and the conditioning's verdict of the latest step().
  const Health& health() const noexcept { return health_; }

  /// The flags step() owns.
  static constexpr std::uint16_t state_flags = stream::flag::pose_valid | stream::flag::degraded |
                                               stream::flag::fault_detected | stream::flag::ambiguous_mode |
                                               stream::flag::near_uncertainty;

 private:
  void forget_pose() noexcept {
    history_size_ = 0;
    tracked_ = 0;
  }

  void note_monitor(const fault::MonitorStatus<double>& m, std::uint16_t& flags) noexcept {
    const fault::Monitor<double>& monitor = model_->monitor;
    health_.mode = m.mode;
    health_.status = m.status;
    health_.reason = m.reason;
    health_.suspect_branch = m.suspect_branch;
    health_.isolated_channel = m.isolated >= 0 ? monitor.channel(m.isolated) : -1;
    for (int k = 0; k < fault::joint_count; ++k)
      if (fault::has(m.latched, k)) health_.latched_channels |= 1u << monitor.channel(k);
    if (m.covariance_valid) health_.position_sigma = model_->metres_per_unit * m.position_sigma();
    if (m.status != fault::Status::consistent || m.detected) flags |= stream::flag::fault_detected;
    if (m.mode == fault::Mode::degraded) flags |= stream::flag::degraded;
  }

  /// The conditioning index of the judged layout at the chosen pose, through the hysteresis
  /// band. Nine readings in use cannot lose rank (thesis Table 3.1): not computed then.
  bool near_uncertainty(const FdpSolution<double>& s, const Sensed& in_use) noexcept {
    const Actuated& layout = options_.layout_in_use ? in_use : options_.layout;
    if (layout == all_sensed()) {
      near_ = false;
      return false;
    }
    health_.conditioning = conditioning_index(model_->model(), model_->data(), s.joints, layout, wrenches_);
    if (health_.conditioning < options_.near_uncertainty) near_ = true;
    if (health_.conditioning > options_.near_uncertainty_clear) near_ = false;
    return near_;
  }

  /// The assembly mode continuous with the tracked one (kinematics/mode_tracking.hpp): the
  /// nearest to the constant-velocity prediction of the branch ends, ambiguous when another
  /// mode is within mode_ambiguity of it or of the prediction. With no tracked mode, the
  /// one nearest the rest pose if it is under half as far as the next; else none (the pose
  /// is unknown, ambiguous).
  const FdpSolution<double>* choose_mode(std::uint16_t& flags) noexcept {
    const auto& sols = result_.solutions;
    ModeTrackingOptions o;
    o.ambiguity_distance = options_.mode_ambiguity / model_->metres_per_unit;
    Points reference = tracked_ > 0 ? points_ : rest_points();
    if (tracked_ > 1)
      for (int i = 0; i < 3; ++i) reference[i] = 2 * points_[i] - points_before_[i];
    const ModeTrack t = track_mode(sols, reference, o);
    if (t.index < 0) return nullptr;
    if (tracked_ == 0 && !(t.step < 0.5 * (t.step + t.margin))) {
      flags |= stream::flag::ambiguous_mode;
      return nullptr;
    }
    if (t.verdict != ModeVerdict::tracked) flags |= stream::flag::ambiguous_mode;
    return &sols[t.index];
  }

  using Points = std::array<Vector3<double>, 3>;

  Points rest_points() const noexcept {
    Points p;
    for (int i = 0; i < 3; ++i) p[i] = model_->rest * model_->model().branches[i].attachment_P;
    return p;
  }

  /// The branch ends of the pose just streamed become the tracked mode's.
  void track(const Points& p, bool continuous) noexcept {
    points_before_ = points_;
    points_ = p;
    tracked_ = continuous ? std::min(tracked_ + 1, 2) : 1;
  }

  void write_pose(const Pose<double>& T_0P, stream::PosePacket& out) const noexcept {
    const Transform<double>& T_W0 = options_.T_W0;
    const Pose<double> T_0E = T_0P * model_->model().T_PE;
    const Vector3<double> p_W = T_W0.R * (model_->metres_per_unit * T_0E.p) + T_W0.p;
    const Eigen::Vector4d q_WE = quaternion_from_rotation<double>(T_W0.R * T_0E.R);
    for (int k = 0; k < 3; ++k) out.position[k] = p_W[k];
    for (int k = 0; k < 4; ++k) out.quaternion[k] = q_WE[k];
  }

  /// Joint rates over the filter window, through the branch Jacobians (thesis C.19-C.22) to
  /// the branch-end velocities, and the rigid twist that best fits them; zeros until the
  /// window is full.
  void update_velocity(const FdpSolution<double>& s, std::int64_t t_ns, stream::PosePacket& out) noexcept {
    const int window = options_.filter_window;
    const int slot = int(history_count_ % std::uint64_t(window + 1));
    history_[slot] = {s.joints, t_ns};
    ++history_count_;
    if (history_size_ <= window) ++history_size_;
    out.linear_velocity = {};
    out.angular_velocity = {};
    if (history_size_ <= window) return;
    const Sample& old = history_[(slot + 1) % (window + 1)];
    const double dt = 1e-9 * double(t_ns - old.t_ns);
    if (!(dt > 0)) return;
    const Model<double>& model = model_->model();
    std::array<Vector3<double>, 3> v_points;
    Vector3<double> v_c = Vector3<double>::Zero(), c = Vector3<double>::Zero();
    for (int i = 0; i < 3; ++i) {
      std::array<Transform<double>, 4> frames;
      branch_frames(model, model_->data(), i, s.joints[i], frames);
      v_points[i].setZero();
      for (int j = 0; j < 3; ++j) {
        const Vector3<double> z = frames[j].R.col(2);
        const bool revolute = model.branches[i].joints[j].type == JointType::revolute;
        double dq = s.joints[i][j] - old.joints[i][j];
        if (revolute) dq = std::remainder(dq, 2 * Constants<double>::pi());  // angles are wrapped
        v_points[i] += dq / dt * (revolute ? Vector3<double>(z.cross(s.points[i] - frames[j].p)) : z);
      }
      v_c += v_points[i] / 3;
      c += s.points[i] / 3;
    }
    Matrix3<double> M = Matrix3<double>::Zero();
    Vector3<double> b = Vector3<double>::Zero();
    for (int i = 0; i < 3; ++i) {
      const Vector3<double> r = s.points[i] - c;
      M += r.squaredNorm() * Matrix3<double>::Identity() - r * r.transpose();
      b += r.cross(v_points[i] - v_c);
    }
    const Vector3<double> w_0 = M.ldlt().solve(b);
    const Vector3<double> p_E = (s.pose * model.T_PE).p;
    const Vector3<double> v_0 = v_c + w_0.cross(p_E - c);
    const Vector3<double> v_W = options_.T_W0.R * (model_->metres_per_unit * v_0), w_W = options_.T_W0.R * w_0;
    for (int k = 0; k < 3; ++k) {
      out.linear_velocity[k] = v_W[k];
      out.angular_velocity[k] = w_W[k];
    }
  }

  struct Sample {
    Joints<double> joints;
    std::int64_t t_ns;
  };

  PipelineOptions options_;
  ModelState* model_ = nullptr;
  Health health_;
  WrenchSystem<double> wrenches_;
  bool near_ = false;
  std::array<std::array<ChannelFilter, 3>, 3> filters_;
  SensorCounts counts_{};
  FdpResult<double> result_;
  Points points_{}, points_before_{};  ///< branch ends of the tracked mode, this cycle and the one before
  int tracked_ = 0;                    ///< cycles of tracking history (0: none; 2: enough to extrapolate)
  Joints<double> previous_joints_{};
  std::array<Sample, max_filter_window + 1> history_{};
  std::uint64_t history_count_ = 0;
  int history_size_ = 0;
};

}  // namespace parakin::hcd
