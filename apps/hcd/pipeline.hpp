#pragma once
/// The per-cycle computation of hcd, without timing or I/O: fault monitor (hardware checks,
/// parity test, isolation) -> moving average of the readings it accepts -> counts to angles
/// -> FDP (3-3-3, or the fault-tolerant case) with assembly-mode tracking -> conditioning of
/// the sensing layout in use -> pose and velocity in the world frame (metres, REP 103).
/// A four-branch model (the 3-4 form, 2-2-2-2 or 3-3-1-1 sensing) takes the same path with
/// fdp_four and without the monitor (its sensors have no redundancy to test).
/// The monitor sees every raw sample: its tests assume independent samples of the stated
/// noise, which the moving average would correlate. The loop (loop.hpp) calls step() once
/// per cycle; tests feed it recorded frames to recompute the streamed poses. Construct
/// ModelState and the Pipeline outside the loop (allocates); set_model() and step() are
/// real-time safe: no allocation, no exceptions, bounded time.

#include <Eigen/Cholesky>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "parakin/device/frame.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/wrench_system.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::hcd {

/// A four-branch model (3-4 form) and the three-branch views its algorithms use.
struct FourBranchKinematics {
  FourBranchModel<double> model;
  FourBranchData<double> data;
  explicit FourBranchKinematics(const FourBranchModel<double>& m) : model(m), data(model) {}
};

/// A model with everything the loop derives from it, the fault monitor included (its
/// latched faults belong to this calibration: a reload or a tare starts a fresh one); built
/// off the loop, then handed over. Three branches: `monitor` owns the model and its Data,
/// which the whole cycle uses. Four branches: `four` does, and there is no monitor.
struct ModelState {
  std::unique_ptr<fault::Monitor<double>> monitor;
  /// A copy of `monitor` for the loop's warm-up step (Pipeline::Role::rehearsal), whose
  /// state it changes instead of the live one's.
  std::unique_ptr<fault::Monitor<double>> rehearsal;
  std::unique_ptr<const FourBranchKinematics> four;
  FdpOptions<double> fdp;
  bool monitored = false;  ///< every joint of three branches has a sensor: the monitor's redundancy is there
  Pose<double> rest;       ///< T_0P at rest (model unit): the start-up choice of assembly mode
  double metres_per_unit = 1;
  std::uint64_t hash = 0;  ///< FNV-1a 64 of format_model(model)
  std::string source;      ///< built-in name or file path

  /// `filter_window`: the moving average the FDP's readings pass through (their noise).
  ModelState(const Model<double>& m, std::uint64_t model_hash, std::string from, const fault::MonitorOptions& monitor_options,
             int filter_window)
      : monitor(std::make_unique<fault::Monitor<double>>(m, monitor_options)),
        rehearsal(std::make_unique<fault::Monitor<double>>(*monitor)),
        rest(monitor_options.rest),
        metres_per_unit(metres_per(m.unit)),
        hash(model_hash),
        source(std::move(from)) {
    monitored = true;
    for (int k = 0; k < fault::joint_count; ++k) monitored = monitored && device::channel_valid(monitor->channel(k));
    // The largest joint noise after averaging, with a floor for unmodelled error.
    double variance = 0;
    for (int k = 0; k < fault::joint_count; ++k)
      if (device::channel_valid(monitor->channel(k))) variance = std::max(variance, monitor->variance()[k]);
    fdp.miss_tolerance = miss_tolerance_for_noise(data(), joint_sigma(variance, filter_window));
  }

  /// The 3-4 form: `monitor_options` gives the rest pose and the sensor noise.
  ModelState(const FourBranchModel<double>& m, std::uint64_t model_hash, std::string from,
             const fault::MonitorOptions& monitor_options, int filter_window)
      : four(std::make_unique<const FourBranchKinematics>(m)),
        rest(monitor_options.rest),
        metres_per_unit(metres_per(m.unit)),
        hash(model_hash),
        source(std::move(from)) {
    const double counts2 = square(monitor_options.noise_counts[0]) + (monitor_options.quantised ? 1.0 / 12.0 : 0.0);
    double variance = 0;
    for (const Branch<double>& b : m.branches)
      for (const Sensor<double>& s : b.sensors)
        if (device::channel_valid(s.channel)) variance = std::max(variance, counts2 * s.gain * s.gain);
    const double sigma = joint_sigma(variance, filter_window);
    fdp.miss_tolerance = std::max(miss_tolerance_for_noise(four->data.data[0], sigma),
                                  miss_tolerance_for_noise(four->data.data[1], sigma));
  }

  const std::string& name() const noexcept { return four ? four->model.name : monitor->model().name; }
  const Transform<double>& T_PE() const noexcept { return four ? four->model.T_PE : monitor->model().T_PE; }
  /// Three-branch models only (`four` null).
  const Model<double>& model() const noexcept { return monitor->model(); }
  const Data<double>& data() const noexcept { return monitor->data(); }

 private:
  static double joint_sigma(double sample_variance, int filter_window) {
    return std::max(1e-4, std::sqrt(sample_variance / filter_window));
  }
};

inline constexpr int max_filter_window = 32;

/// The moving-averaged counts of each joint's sensor (branch-major, three or four branches;
/// NaN where the channel is not ok or out of the potentiometer's span this cycle), also of
/// readings the monitor sets aside.
using SensorCounts = std::array<std::array<double, 3>, 4>;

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
  /// live: the loop's own. rehearsal: the same steps on the model's `rehearsal` monitor,
  /// outputs discarded: run on the previous frame before each read, it brings the cycle's
  /// code and the model's data into the caches for the live step (LoopOptions::warm_up).
  enum class Role : std::uint8_t { live, rehearsal };

  explicit Pipeline(const PipelineOptions& options, Role role = Role::live) : options_(options), role_(role) {}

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
    if (model_->monitor) monitor().reset();
  }

  /// One cycle on a fresh frame: fills the pose fields, buttons, modes, isolated channel and
  /// the flags (only state_flags: valid, degraded, fault detected, ambiguous, near uncertainty);
  /// false (and `out`'s pose untouched) when no pose could be computed. Real-time safe.
  bool step(const device::Frame& frame, stream::PosePacket& out) noexcept {
    out.buttons = device::buttons(options_.buttons, frame);
    out.t_mono_ns = std::uint64_t(frame.t_mono_ns);
    health_ = Health{};
    return model_->four ? step_four(frame, out) : step_three(frame, out);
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
  using Points = std::array<Vector3<double>, 3>;
  template <std::size_t N>
  using BranchJoints = std::array<Vector3<double>, N>;
  template <std::size_t N>
  using BranchSensed = std::array<std::array<bool, 3>, N>;

  bool step_three(const device::Frame& frame, stream::PosePacket& out) noexcept {
    const Model<double>& model = model_->model();
    std::uint16_t flags = 0;
    fault::JointMask excluded = 0;
    const bool monitored = options_.monitor && model_->monitored;
    const fault::MonitorStatus<double>* verdict = nullptr;
    if (monitored) {
      verdict = &monitor().update(frame, 1e-9 * double(frame.t_mono_ns));
      excluded = verdict->excluded;
      note_monitor(*verdict, flags);
    }
    Joints<double> q{};
    Sensed sensed{};
    const Rejected rejected = read_sensors(frame, model.branches, excluded, q, sensed);
    note_rejected(rejected, !monitored, flags, out);
    if (verdict && verdict->mode == fault::Mode::lost) {
      // Two faults, or too few good readings: no pose rather than a guess.
      out.modes = 0;
      return no_pose(flags, out);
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
    if (result_.status != FdpStatus::ok || result_.solutions.empty()) return no_pose(flags, out);
    const int mode = choose_mode(result_.solutions, flags);
    if (mode < 0) return no_pose(flags, out);
    const FdpSolution<double>& chosen = result_.solutions[mode];
    // A tracked mode the closed form no longer finds has merged with another: at an
    // uncertainty configuration (thesis 2.3), as are coincident loci (degenerate).
    const bool merged = continued && mode == int(result_.solutions.size()) - 1;
    const Actuated& layout = options_.layout_in_use ? sensed : options_.layout;
    // Nine readings in use cannot lose rank (thesis Table 3.1): not computed then.
    const bool near = layout == all_sensed() ? clear_near()
                                             : near_uncertainty(conditioning_index(model, model_->data(), chosen.joints,
                                                                                   layout, wrenches_));
    if (near || result_.degenerate || merged) flags |= stream::flag::near_uncertainty;
    track(chosen.points, true);
    previous_joints_ = chosen.joints;
    write_pose(chosen.pose, out);
    const Data<double>& data = model_->data();
    update_velocity(chosen.pose, chosen.points, chosen.joints, model.branches, frame.t_mono_ns, out,
                    [&](int i, const Vector3<double>& q_i, std::array<Transform<double>, 4>& frames) {
                      branch_frames(model, data, i, q_i, frames);
                    });
    out.flags = std::uint16_t(flags | stream::flag::pose_valid);
    return true;
  }

  /// The 3-4 form: fdp_four on the readings that pass the plain checks, its modes tracked
  /// by their platform triangle p_01 p_2 p_3 (branch 1's end is branch 0's).
  bool step_four(const device::Frame& frame, stream::PosePacket& out) noexcept {
    const FourBranchKinematics& k = *model_->four;
    std::uint16_t flags = 0;
    FourJoints<double> q{};
    FourSensed sensed{};
    const Rejected rejected = read_sensors(frame, k.model.branches, 0, q, sensed);
    note_rejected(rejected, true, flags, out);
    if (rejected.count > 0) {
      // What is left (2-2-1-2, say) is closed form but often near uncertainty with many
      // modes, where tracking cannot vouch for the mode: no pose until the reading is back.
      health_.mode = fault::Mode::lost;
      out.modes = 0;
      return no_pose(flags, out);
    }
    fdp_four(k.model, k.data, q, sensed, result_four_, model_->fdp);
    out.modes = std::uint8_t(result_four_.solutions.size());
    if (result_four_.status != FdpStatus::ok || result_four_.solutions.empty()) return no_pose(flags, out);
    platforms_.clear();
    for (const FourBranchSolution<double>& s : result_four_.solutions)
      platforms_.push_back(PlatformPoints{Points{s.points[0], s.points[2], s.points[3]}});
    // No least-squares continuation here (add_continued_mode is three-branch): where the
    // closed form loses the tracked mode, the nearest left is another mode, refused as a
    // jump of more than noise and motion allow in a cycle.
    const int mode = choose_mode(platforms_, flags, max_step_tolerances * model_->fdp.miss_tolerance);
    if (mode < 0) return no_pose(flags, out);
    const FourBranchSolution<double>& chosen = result_four_.solutions[mode];
    const bool near = near_uncertainty(conditioning_index(k.model, k.data, chosen.joints, sensed, wrenches_four_));
    if (near || result_four_.degenerate) flags |= stream::flag::near_uncertainty;
    track(platforms_[mode].points, true);
    write_pose(chosen.pose, out);
    update_velocity(chosen.pose, chosen.points, chosen.joints, k.model.branches, frame.t_mono_ns, out,
                    [&](int i, const Vector3<double>& q_i, std::array<Transform<double>, 4>& frames) {
                      const int v = view_of_branch[i];
                      branch_frames(k.data.views[v], k.data.data[v], slot_in_view[i], q_i, frames);
                    });
    out.flags = std::uint16_t(flags | stream::flag::pose_valid);
    return true;
  }

  static constexpr double max_step_tolerances = 3;

  struct Rejected {
    int count = 0, channel = -1;  ///< readings with a sensor not used this cycle; the last one's channel
  };

  /// Each sensor's reading through the plain checks and its moving average, to joint
  /// values (eq. D.1); sensed where it passed and the monitor did not set it aside.
  template <std::size_t N>
  Rejected read_sensors(const device::Frame& frame, const std::array<Branch<double>, N>& branches,
                        fault::JointMask excluded, BranchJoints<N>& q, BranchSensed<N>& sensed) noexcept {
    Rejected r;
    for (std::size_t i = 0; i < N; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<double>& s = branches[i].sensors[j];
        ChannelFilter& filter = filters_[i][j];
        if (reading_plausible(frame, s.channel, options_.span)) {
          counts_[i][j] = filter.push(frame.counts[s.channel], options_.filter_window);
          q[i][j] = s.gain * counts_[i][j] + s.offset;
        } else {
          filter.reset();
          counts_[i][j] = std::numeric_limits<double>::quiet_NaN();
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
  void note_rejected(const Rejected& r, bool unmonitored, std::uint16_t& flags, stream::PosePacket& out) noexcept {
    if (r.count > 0) flags |= stream::flag::fault_detected | stream::flag::degraded;
    if (unmonitored) {
      health_.isolated_channel = r.count == 1 ? r.channel : -1;
      health_.mode = r.count ? fault::Mode::degraded : fault::Mode::nominal;
      health_.status = r.count ? fault::Status::fault_isolated : fault::Status::consistent;
    }
    out.isolated_channel = health_.isolated_channel >= 0 ? std::uint8_t(health_.isolated_channel) : stream::no_channel;
  }

  bool no_pose(std::uint16_t flags, stream::PosePacket& out) noexcept {
    forget_pose();
    out.flags = flags;
    return false;
  }

  void forget_pose() noexcept {
    history_size_ = 0;
    tracked_ = 0;
  }

  void note_monitor(const fault::MonitorStatus<double>& m, std::uint16_t& flags) noexcept {
    const fault::Monitor<double>& monitor = this->monitor();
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

  /// The conditioning index of the judged layout at the chosen pose, through the hysteresis band.
  bool near_uncertainty(double conditioning) noexcept {
    health_.conditioning = conditioning;
    if (conditioning < options_.near_uncertainty) near_ = true;
    if (conditioning > options_.near_uncertainty_clear) near_ = false;
    return near_;
  }
  bool clear_near() noexcept { return near_ = false; }

  /// The assembly mode continuous with the tracked one (kinematics/mode_tracking.hpp): the
  /// nearest to the constant-velocity prediction of the platform points, ambiguous when
  /// another mode is within mode_ambiguity of it or of the prediction. None (-1: the pose
  /// is unknown, ambiguous) if even the nearest is farther than `max_step` (> 0) from the
  /// prediction: the tracked mode is lost, and what is left is another. With no tracked
  /// mode, the one nearest the rest pose if it is under half as far as the next; else none.
  template <class Solutions>
  int choose_mode(const Solutions& sols, std::uint16_t& flags, double max_step = 0) noexcept {
    ModeTrackingOptions o;
    o.ambiguity_distance = options_.mode_ambiguity / model_->metres_per_unit;
    if (tracked_ > 1) o.max_step = max_step;
    Points reference = tracked_ > 0 ? points_ : rest_points();
    if (tracked_ > 1)
      for (int i = 0; i < 3; ++i) reference[i] = 2 * points_[i] - points_before_[i];
    const ModeTrack t = track_mode(sols, reference, o);
    if (t.index < 0) return -1;
    if (t.verdict == ModeVerdict::jumped || (tracked_ == 0 && !(t.step < 0.5 * (t.step + t.margin)))) {
      flags |= stream::flag::ambiguous_mode;
      return -1;
    }
    if (t.verdict != ModeVerdict::tracked) flags |= stream::flag::ambiguous_mode;
    return t.index;
  }

  /// The platform's attachment points at the rest pose (three branches; the 3-4 form's
  /// p_01 p_2 p_3).
  Points rest_points() const noexcept {
    Points p;
    for (int i = 0; i < 3; ++i) {
      const Vector3<double>& a = model_->four ? model_->four->model.branches[i == 0 ? 0 : i + 1].attachment_P
                                              : model_->model().branches[i].attachment_P;
      p[i] = model_->rest * a;
    }
    return p;
  }

  /// The platform points of the pose just streamed become the tracked mode's.
  void track(const Points& p, bool continuous) noexcept {
    points_before_ = points_;
    points_ = p;
    tracked_ = continuous ? std::min(tracked_ + 1, 2) : 1;
  }

  void write_pose(const Pose<double>& T_0P, stream::PosePacket& out) const noexcept {
    const Transform<double>& T_W0 = options_.T_W0;
    const Pose<double> T_0E = T_0P * model_->T_PE();
    const Vector3<double> p_W = T_W0.R * (model_->metres_per_unit * T_0E.p) + T_W0.p;
    const Eigen::Vector4d q_WE = quaternion_from_rotation<double>(T_W0.R * T_0E.R);
    for (int k = 0; k < 3; ++k) out.position[k] = p_W[k];
    for (int k = 0; k < 4; ++k) out.quaternion[k] = q_WE[k];
  }

  /// Joint rates over the filter window, through the branch Jacobians (thesis C.19-C.22) to
  /// the branch-end velocities, and the rigid twist that best fits them; zeros until the
  /// window is full. `branch_frames_of(i, q_i, frames)` gives branch i's joint frames.
  template <std::size_t N, class BranchFrames>
  void update_velocity(const Pose<double>& T_0P, const BranchJoints<N>& points, const BranchJoints<N>& joints,
                       const std::array<Branch<double>, N>& branches, std::int64_t t_ns, stream::PosePacket& out,
                       BranchFrames branch_frames_of) noexcept {
    const int window = options_.filter_window;
    const int slot = int(history_count_ % std::uint64_t(window + 1));
    std::copy(joints.begin(), joints.end(), history_[slot].joints.begin());
    history_[slot].t_ns = t_ns;
    ++history_count_;
    if (history_size_ <= window) ++history_size_;
    out.linear_velocity = {};
    out.angular_velocity = {};
    if (history_size_ <= window) return;
    const Sample& old = history_[(slot + 1) % (window + 1)];
    const double dt = 1e-9 * double(t_ns - old.t_ns);
    if (!(dt > 0)) return;
    BranchJoints<N> v_points;
    Vector3<double> v_c = Vector3<double>::Zero(), c = Vector3<double>::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      std::array<Transform<double>, 4> frames;
      branch_frames_of(int(i), joints[i], frames);
      v_points[i].setZero();
      for (int j = 0; j < 3; ++j) {
        const Vector3<double> z = frames[j].R.col(2);
        const bool revolute = branches[i].joints[j].type == JointType::revolute;
        double dq = joints[i][j] - old.joints[i][j];
        if (revolute) dq = std::remainder(dq, 2 * Constants<double>::pi());  // angles are wrapped
        v_points[i] += dq / dt * (revolute ? Vector3<double>(z.cross(points[i] - frames[j].p)) : z);
      }
      v_c += v_points[i] / double(N);
      c += points[i] / double(N);
    }
    Matrix3<double> M = Matrix3<double>::Zero();
    Vector3<double> b = Vector3<double>::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      const Vector3<double> r = points[i] - c;
      M += r.squaredNorm() * Matrix3<double>::Identity() - r * r.transpose();
      b += r.cross(v_points[i] - v_c);
    }
    const Vector3<double> w_0 = M.ldlt().solve(b);
    const Vector3<double> p_E = (T_0P * model_->T_PE()).p;
    const Vector3<double> v_0 = v_c + w_0.cross(p_E - c);
    const Vector3<double> v_W = options_.T_W0.R * (model_->metres_per_unit * v_0), w_W = options_.T_W0.R * w_0;
    for (int k = 0; k < 3; ++k) {
      out.linear_velocity[k] = v_W[k];
      out.angular_velocity[k] = w_W[k];
    }
  }

  struct Sample {
    std::array<Vector3<double>, 4> joints;  ///< of three or four branches
    std::int64_t t_ns;
  };
  struct PlatformPoints {
    Points points;
  };

  fault::Monitor<double>& monitor() const noexcept {
    return role_ == Role::rehearsal ? *model_->rehearsal : *model_->monitor;
  }

  PipelineOptions options_;
  Role role_;
  ModelState* model_ = nullptr;
  Health health_;
  WrenchSystem<double> wrenches_;
  WrenchSystem<double, 4> wrenches_four_;
  bool near_ = false;
  std::array<std::array<ChannelFilter, 3>, 4> filters_;
  SensorCounts counts_{};
  FdpResult<double> result_;
  FourBranchFdpResult<double> result_four_;
  StaticVector<PlatformPoints, 16> platforms_;  ///< the 3-4 form's modes by their platform points
  Points points_{}, points_before_{};  ///< platform points of the tracked mode, this cycle and the one before
  int tracked_ = 0;                    ///< cycles of tracking history (0: none; 2: enough to extrapolate)
  Joints<double> previous_joints_{};
  std::array<Sample, max_filter_window + 1> history_{};
  std::uint64_t history_count_ = 0;
  int history_size_ = 0;
};

}  // namespace parakin::hcd
