#pragma once
/// The per-cycle computation of hcd, without timing or I/O: checks -> moving average ->
/// counts to angles -> FDP with assembly-mode tracking -> pose and velocity in the world
/// frame (metres, REP 103). The loop (loop.hpp) calls step() once per cycle; tests feed it
/// recorded frames to recompute the streamed poses. Construct and set_model() outside the
/// loop (allocates); step() is real-time safe: no allocation, no exceptions, bounded time.

#include <Eigen/Cholesky>
#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "parakin/device/frame.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::hcd {

/// A model with everything the loop derives from it; built off the loop, then handed over.
struct ModelState {
  Model<double> model;
  Data<double> data;
  FdpOptions<double> fdp;
  double metres_per_unit = 1;
  std::uint64_t hash = 0;  ///< FNV-1a 64 of format_model(model)
  std::string source;      ///< built-in name or file path

  ModelState(const Model<double>& m, std::uint64_t model_hash, std::string from, double joint_sigma_rad)
      : model(m), data(m), metres_per_unit(metres_per(m.unit)), hash(model_hash), source(std::move(from)) {
    fdp.miss_tolerance = miss_tolerance_for_noise(data, joint_sigma_rad);
  }
};

inline constexpr int max_filter_window = 32;

/// The moving-averaged counts of each joint's sensor (branch-major; NaN where the reading
/// was rejected this cycle).
using SensorCounts = std::array<std::array<double, 3>, 3>;

struct PipelineOptions {
  int filter_window = 5;          ///< moving average over this many samples (thesis D.3), 1..32
  Transform<double> T_W0;         ///< mounting: F0 in the world frame, metres
  device::ButtonMap buttons;
  device::AdSpan span;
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

/// The plain per-channel checks that stand in for the fault monitor: a sensor reading is
/// used if its channel is ok and inside the potentiometer span.
inline bool reading_plausible(const device::Frame& f, int channel, const device::AdSpan& span) noexcept {
  return device::channel_valid(channel) && f.status[channel] == device::ChannelStatus::ok &&
         f.counts[channel] >= span.pot_low && f.counts[channel] <= span.pot_high;
}

class Pipeline {
 public:
  explicit Pipeline(const PipelineOptions& options) : options_(options) {}

  /// Switches to `m` (kept alive by the caller) at a cycle boundary; the filters and the
  /// assembly-mode tracking carry on, the velocity history restarts. Real-time safe.
  void set_model(const ModelState* m) noexcept {
    model_ = m;
    history_size_ = 0;
  }
  const ModelState* model() const noexcept { return model_; }

  /// Forgets the filter contents, the previous pose and the velocity history. Real-time safe.
  void reset() noexcept {
    for (auto& branch : filters_)
      for (ChannelFilter& f : branch) f.reset();
    have_previous_ = false;
    history_size_ = 0;
  }

  /// One cycle on a fresh frame: fills the pose fields, buttons, modes, isolated channel and
  /// the flags (only state_flags: valid, degraded, fault detected, ambiguous, near uncertainty);
  /// false (and `out`'s pose untouched) when no pose could be computed. Real-time safe.
  bool step(const device::Frame& frame, stream::PosePacket& out) noexcept {
    const Model<double>& model = model_->model;
    out.buttons = device::buttons(options_.buttons, frame);
    out.t_mono_ns = std::uint64_t(frame.t_mono_ns);
    Joints<double> q{};
    Sensed sensed{};
    int rejected = 0, rejected_channel = -1;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<double>& s = model.branches[i].sensors[j];
        ChannelFilter& filter = filters_[i][j];
        sensed[i][j] = reading_plausible(frame, s.channel, options_.span);
        if (!sensed[i][j]) {
          filter.reset();
          counts_[i][j] = std::numeric_limits<double>::quiet_NaN();
          if (device::channel_valid(s.channel)) {
            ++rejected;
            rejected_channel = s.channel;
          }
          continue;
        }
        counts_[i][j] = filter.push(frame.counts[s.channel], options_.filter_window);
        q[i][j] = s.gain * counts_[i][j] + s.offset;
      }
    // The fault monitor (include/parakin/fault) plugs in here: from the filtered joints and
    // `sensed` it isolates a faulty sensor, clears its entry in `sensed` and sets the
    // degraded / fault-detected flags and the isolated channel.
    std::uint16_t flags = 0;
    if (rejected > 0) flags |= stream::flag::fault_detected | stream::flag::degraded;
    out.isolated_channel = rejected == 1 ? std::uint8_t(rejected_channel) : stream::no_channel;

    fdp(model, model_->data, q, sensed, result_, model_->fdp);
    out.modes = std::uint8_t(result_.solutions.size());
    if (result_.status != FdpStatus::ok || result_.solutions.empty()) {
      history_size_ = 0;
      have_previous_ = false;
      out.flags = flags;
      return false;
    }
    const FdpSolution<double>& chosen = choose_mode(flags);
    // Noise makes every 3-3-3 solution approximate; with unsensed joints an approximate
    // solution is a near-tangency of the loci: an uncertainty configuration (thesis 2.3).
    if (result_.degenerate || (chosen.approximate && rejected > 0)) flags |= stream::flag::near_uncertainty;
    previous_ = chosen.pose;
    have_previous_ = true;
    write_pose(chosen, out);
    update_velocity(chosen, frame.t_mono_ns, out);
    out.flags = std::uint16_t(flags | stream::flag::pose_valid);
    return true;
  }

  /// The filtered counts of the latest step().
  const SensorCounts& filtered_counts() const noexcept { return counts_; }

  /// The flags step() owns.
  static constexpr std::uint16_t state_flags = stream::flag::pose_valid | stream::flag::degraded |
                                               stream::flag::fault_detected | stream::flag::ambiguous_mode |
                                               stream::flag::near_uncertainty;

 private:
  /// The assembly mode nearest the previous pose (continuity). Ambiguous when there is no
  /// previous pose to tell several modes apart, or when the runner-up is nearly as close.
  const FdpSolution<double>& choose_mode(std::uint16_t& flags) noexcept {
    const auto& sols = result_.solutions;
    if (sols.size() == 1) return sols[0];
    const double L = model_->data.length_scale;
    int best = 0;
    double d_best = Constants<double>::infinity(), d_second = Constants<double>::infinity();
    for (int k = 0; k < int(sols.size()); ++k) {
      const double d = have_previous_ ? (sols[k].pose.p - previous_.p).norm() + L * (sols[k].pose.R - previous_.R).norm()
                                      : sols[k].residual;
      if (d < d_best) {
        d_second = d_best;
        d_best = d;
        best = k;
      } else if (d < d_second) {
        d_second = d;
      }
    }
    if (!have_previous_ || d_second < 2 * d_best + 0.01 * L) flags |= stream::flag::ambiguous_mode;
    return sols[best];
  }

  void write_pose(const FdpSolution<double>& s, stream::PosePacket& out) const noexcept {
    const Transform<double>& T_W0 = options_.T_W0;
    const Pose<double> T_0E = s.pose * model_->model.T_PE;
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
    const Model<double>& model = model_->model;
    std::array<Vector3<double>, 3> v_points;
    Vector3<double> v_c = Vector3<double>::Zero(), c = Vector3<double>::Zero();
    for (int i = 0; i < 3; ++i) {
      std::array<Transform<double>, 4> frames;
      branch_frames(model, model_->data, i, s.joints[i], frames);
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
  const ModelState* model_ = nullptr;
  std::array<std::array<ChannelFilter, 3>, 3> filters_;
  SensorCounts counts_{};
  FdpResult<double> result_;
  Pose<double> previous_;
  bool have_previous_ = false;
  std::array<Sample, max_filter_window + 1> history_{};
  std::uint64_t history_count_ = 0;
  int history_size_ = 0;
};

}  // namespace parakin::hcd
