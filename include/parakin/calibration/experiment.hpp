// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Calibration experiments: the fixture poses of thesis Table 5.2, simulated pose sets
/// from a known ("true") device, and poses from A/D frames. Header-only, no Ceres.
/// Setup-time code (allocates, throws CalibrationInputError).

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/calibration/calibrate.hpp"
#include "parakin/device/frame.hpp"
#include "parakin/sim/device.hpp"
#include "parakin/sim/workspace.hpp"

namespace parakin::calibration {

/// A pose whose frame misses a channel or reads outside the converter.
class CalibrationInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Thesis Table 5.2: the 48 poses of the RSI calibration fixture, x y z thx thy thz (inch,
/// rad; R = Rz(thz)); `reachable` as the thesis marks them (43 of 48).
struct FixturePose {
  std::array<double, 6> pose;  ///< T_FP as PoseSample::fixture holds it (thx = thy = 0)
  bool reachable;              ///< the RSI hand controller reaches it, as the thesis marks it
};

/// The 48 poses in the table's order.
inline std::vector<FixturePose> thesis_fixture_poses() {
  const double lo = -3.966, mid = -2.666, hi = 0.033;
  const double a = -1.5708, b = 0.7859, c = -1.0472, d = -0.2618, e = 1.0472, f = 1.8326;
  struct P {
    double x, y, z, thz;
    bool r;
  };
  const P t[48] = {
      {0, 0, lo, 0, true},          {0, 0, lo, a, true},          {0, 0, mid, 0, true},
      {0, 0, mid, a, true},         {0, -1.5, lo, 0, true},       {0, -1.5, lo, b, true},
      {0, -1.5, mid, 0, true},      {0, -1.5, mid, b, true},      {-1.5, 0, lo, 0, true},
      {-1.5, 0, lo, b, true},       {-1.5, 0, mid, 0, true},      {-1.5, 0, mid, b, true},
      {0, 0, hi, 0, true},          {0, 0, hi, a, true},          {0, -1.5, hi, 0, true},
      {0, -1.5, hi, b, true},       {-1.5, 0, hi, 0, true},       {-1.5, 0, hi, b, true},
      {0, 0, lo, c, true},          {0, 0, mid, c, true},         {1.299, 0.75, lo, c, true},
      {1.299, 0.75, lo, d, true},   {1.299, 0.75, mid, c, true},  {1.299, 0.75, mid, d, true},
      {0.75, -1.299, lo, c, true},  {0.75, -1.299, lo, d, true},  {0.75, -1.299, mid, c, true},
      {0.75, -1.299, mid, d, true}, {0, 0, hi, c, true},          {1.299, 0.75, hi, c, true},
      {1.299, 0.75, hi, d, true},   {0.75, -1.299, hi, c, true},  {0.75, -1.299, hi, d, true},
      {0, 0, lo, e, true},          {0, 0, mid, e, true},         {-1.299, 0.75, lo, e, true},
      {-1.299, 0.75, lo, f, false}, {-1.299, 0.75, mid, e, true}, {-1.299, 0.75, mid, f, false},
      {0.75, 1.299, lo, e, true},   {0.75, 1.299, lo, f, false},  {0.75, 1.299, mid, e, true},
      {0.75, 1.299, mid, f, true},  {0, 0, hi, e, true},          {-1.299, 0.75, hi, e, true},
      {-1.299, 0.75, hi, f, false}, {0.75, 1.299, hi, e, true},   {0.75, 1.299, hi, f, false},
  };
  std::vector<FixturePose> out;
  for (const P& p : t) out.push_back({{p.x, p.y, p.z, 0, 0, p.thz}, p.r});
  return out;
}

/// The pose's counts from an A/D frame through the model's channel map. Throws
/// CalibrationInputError naming the line and channel when a pot's channel is not ok.
inline PoseSample pose_from_frame(const Model<double>& model, const device::Frame& f, int line) {
  PoseSample s;
  s.line = line;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int ch = model.branches[i].sensors[j].channel;
      if (!device::channel_valid(ch) || f.status[ch] != device::ChannelStatus::ok)
        throw CalibrationInputError("line " + std::to_string(line) + ": ch" + std::to_string(ch) +
                                    ": no reading for pot " + model.branches[i].name + std::to_string(j + 1));
      if (!std::isfinite(f.counts[ch]))
        throw CalibrationInputError("line " + std::to_string(line) + ": ch" + std::to_string(ch) +
                                    ": counts not finite");
      s.counts[i][j] = f.counts[ch];
    }
  return s;
}

/// One simulated pose: the frame the electronics deliver (averaged counts) and the truth.
struct SimulatedPose {
  device::Frame frame;              ///< the counts as the electronics read them (sim::SensorOptions)
  Pose<double> T_0P;                ///< the true platform pose in F0 (the model's unit)
  Joints<double> q;                 ///< the true joint values
  bool has_fixture = false;         ///< a fixture pose (simulate_fixture_poses)
  std::array<double, 6> fixture{};  ///< as PoseSample::fixture, with T_0F the identity
};

/// `count` random reachable poses of `truth` over `ws` (uniform in the box, inside the
/// joint limits), each read through `sensors` (noise, averaging, quantisation).
inline std::vector<SimulatedPose> simulate_random_poses(const Model<double>& truth, int count,
                                                        const sim::SensorOptions& sensors, std::uint64_t seed,
                                                        const sim::Workspace& ws = sim::rsi_workspace()) {
  const Data<double> data(truth);
  sim::Random rng(seed);
  sim::SensorSimulator electronics(truth, sensors, seed ^ 0x9e3779b97f4a7c15ull);
  std::vector<SimulatedPose> out;
  for (int n = 0; n < count; ++n) {
    SimulatedPose p;
    if (!sim::random_reachable_pose(truth, data, ws, rng, p.T_0P, p.q))
      throw CalibrationInputError("no reachable pose found in the workspace for model \"" + truth.name + "\"");
    electronics.sample(p.q, double(n), std::uint64_t(n), p.frame);
    out.push_back(p);
  }
  return out;
}

/// The fixture poses of Table 5.2 that `truth` reaches (joint limits), read through
/// `sensors`; `skipped` counts the others.
inline std::vector<SimulatedPose> simulate_fixture_poses(const Model<double>& truth, const sim::SensorOptions& sensors,
                                                         std::uint64_t seed, int* skipped = nullptr) {
  const Data<double> data(truth);
  sim::SensorSimulator electronics(truth, sensors, seed);
  std::vector<SimulatedPose> out;
  int n = 0, missed = 0;
  for (const FixturePose& f : thesis_fixture_poses()) {
    SimulatedPose p;
    p.T_0P = fixture_pose(f.pose);
    p.has_fixture = true;
    p.fixture = f.pose;
    if (!sim::joints_at_pose(truth, data, p.T_0P, p.q)) {
      ++missed;
      continue;
    }
    electronics.sample(p.q, double(n), std::uint64_t(n), p.frame);
    ++n;
    out.push_back(p);
  }
  if (skipped) *skipped = missed;
  return out;
}

/// A recording for the capture workflow: `count` random reachable poses, each held still
/// for `hold` samples and left over `move` samples of joint-space motion toward the next,
/// every sample read through `sensors` (use samples_averaged = 1: raw samples) at `rate_hz`.
inline std::vector<device::Frame> simulate_recording(const Model<double>& truth, int count, int hold, int move,
                                                     const sim::SensorOptions& sensors, std::uint64_t seed,
                                                     double rate_hz = 50,
                                                     const sim::Workspace& ws = sim::rsi_workspace()) {
  const std::vector<SimulatedPose> poses = simulate_random_poses(truth, count, sensors, seed, ws);
  sim::SensorSimulator electronics(truth, sensors, seed + 1);
  std::vector<device::Frame> out;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Joints<double>& q = poses[k].q;
    const Joints<double>& next = poses[(k + 1) % poses.size()].q;
    for (int n = 0; n < hold + move; ++n) {
      Joints<double> now = q;
      if (n >= hold)
        for (int i = 0; i < 3; ++i) now[i] = q[i] + (next[i] - q[i]) * (double(n - hold + 1) / (move + 1));
      device::Frame f;
      electronics.sample(now, double(out.size()) / rate_hz, out.size(), f);
      out.push_back(f);
    }
  }
  return out;
}

/// Poses for calibrate() from simulated ones.
inline std::vector<PoseSample> pose_samples(const Model<double>& model, const std::vector<SimulatedPose>& sim) {
  std::vector<PoseSample> out;
  for (std::size_t k = 0; k < sim.size(); ++k) {
    PoseSample s = pose_from_frame(model, sim[k].frame, int(k) + 2);
    s.has_fixture = sim[k].has_fixture;
    s.fixture = sim[k].fixture;
    out.push_back(s);
  }
  return out;
}

/// The capture workflow's first step: the still poses of a recording (the handle moved
/// around and held still now and then). A still pose is a run of consecutive frames lasting
/// at least `min_hold_s` seconds (by the frames' t_mono_ns, whatever the sample rate) in
/// which every pot stays within `tolerance` counts of the run's mean so far; it becomes one
/// pose, the mean of the run (averaging as the thesis's 20 samples per pose, D.3), with
/// the run's length and scatter (`samples`, `spread_counts`: the sensor noise as a hold sees
/// it). `first_line` numbers frame 0 in messages. Frames whose pots are not all ok end a run.
inline std::vector<PoseSample> still_poses(const Model<double>& model, const std::vector<device::Frame>& frames,
                                           double min_hold_s, double tolerance, int first_line = 2) {
  std::vector<PoseSample> out;
  std::size_t begin = 0;
  PoseSample sum;
  PoseCounts squares{};
  const auto close_run = [&](std::size_t end) {
    const std::size_t n = end - begin;
    // n samples last n sample periods: the first to the last frame, and one period more.
    const double held_s =
        n < 2 ? 0 : double(frames[end - 1].t_mono_ns - frames[begin].t_mono_ns) * 1e-9 * double(n) / double(n - 1);
    if (held_s >= min_hold_s * (1 - 1e-9)) {
      double scatter = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          double& c = sum.counts[i][j];
          c /= double(n);
          scatter += std::max(0.0, squares[i][j] - double(n) * c * c) / double(n - 1);
        }
      sum.samples = int(n);
      sum.spread_counts = std::sqrt(scatter / 9);
      sum.line = first_line + int(begin);
      out.push_back(sum);
    }
  };
  bool in_run = false;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    PoseSample p;
    try {
      p = pose_from_frame(model, frames[k], first_line + int(k));
    } catch (const CalibrationInputError&) {
      if (in_run) close_run(k);
      in_run = false;
      continue;
    }
    bool still = in_run;
    const double n = double(k - begin);
    for (int i = 0; i < 3 && still; ++i)
      for (int j = 0; j < 3 && still; ++j) still = std::abs(p.counts[i][j] - sum.counts[i][j] / n) <= tolerance;
    if (!still) {
      if (in_run) close_run(k);
      begin = k;
      sum = p;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) squares[i][j] = p.counts[i][j] * p.counts[i][j];
      in_run = true;
      continue;
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        sum.counts[i][j] += p.counts[i][j];
        squares[i][j] += p.counts[i][j] * p.counts[i][j];
      }
  }
  if (in_run) close_run(frames.size());
  return out;
}

/// Well-spread poses: farthest-point selection in the space of the nine readings, at most
/// `max_poses`, none within `min_separation` counts (Euclidean over the nine) of another.
inline std::vector<PoseSample> spread_poses(const std::vector<PoseSample>& poses, int max_poses,
                                            double min_separation) {
  std::vector<PoseSample> chosen;
  if (poses.empty()) return chosen;
  const auto distance = [](const PoseSample& a, const PoseSample& b) {
    double d = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) d += square(a.counts[i][j] - b.counts[i][j]);
    return std::sqrt(d);
  };
  std::vector<double> nearest(poses.size(), std::numeric_limits<double>::infinity());
  std::size_t next = 0;
  while (int(chosen.size()) < max_poses) {
    const std::size_t current = next;
    chosen.push_back(poses[current]);
    double best = -1;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      nearest[k] = std::min(nearest[k], distance(poses[k], poses[current]));
      if (nearest[k] > best) {
        best = nearest[k];
        next = k;
      }
    }
    if (!(best >= min_separation)) break;
  }
  return chosen;
}

/// Per pot (branch-major) the span of its readings over `poses` as a fraction of the
/// pots' span (1024..3072 counts, appendix D): how much of each joint's range the set covers.
inline std::array<std::array<double, 3>, 3> coverage(const std::vector<PoseSample>& poses,
                                                     const device::AdSpan& span = {}) {
  std::array<std::array<double, 3>, 3> c{};
  if (poses.empty()) return c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double lo = poses[0].counts[i][j], hi = lo;
      for (const PoseSample& p : poses) {
        lo = std::min(lo, p.counts[i][j]);
        hi = std::max(hi, p.counts[i][j]);
      }
      c[i][j] = (hi - lo) / (span.pot_high - span.pot_low);
    }
  return c;
}

/// Joint-level calibration (thesis 5.3.1): the joint values of each fixture pose from the
/// inverse displacement of `model` (joint limits applied), and per pot the straight line
/// q = gain * counts + offset fitted to them (least squares). Returns `model` with those
/// gains and offsets: the thesis's starting point for the kinematic calibration. Throws
/// CalibrationInputError with fewer than two reachable fixture poses.
inline Model<double> joint_level_calibration(const Model<double>& model, const std::vector<PoseSample>& poses) {
  const Data<double> data(model);
  std::array<std::array<double, 5>, 9> sums{};  // n, sum c, sum q, sum c^2, sum c q
  for (const PoseSample& s : poses) {
    if (!s.has_fixture) continue;
    Joints<double> q;
    if (!sim::joints_at_pose(model, data, fixture_pose(s.fixture), q)) continue;
    for (int k = 0; k < 9; ++k) {
      const double c = s.counts[k / 3][k % 3], x = q[k / 3][k % 3];
      auto& a = sums[std::size_t(k)];
      a[0] += 1;
      a[1] += c;
      a[2] += x;
      a[3] += c * c;
      a[4] += c * x;
    }
  }
  Model<double> out = model;
  for (int k = 0; k < 9; ++k) {
    const auto& a = sums[std::size_t(k)];
    const double det = a[0] * a[3] - a[1] * a[1];
    if (a[0] < 2 || !(std::abs(det) > 1e-9 * a[0] * a[3]))
      throw CalibrationInputError(
          "joint-level calibration needs at least two reachable fixture poses with different readings");
    Sensor<double>& s = out.branches[k / 3].sensors[k % 3];
    s.gain = (a[0] * a[4] - a[1] * a[2]) / det;
    s.offset = (a[2] - s.gain * a[1]) / a[0];
  }
  return out;
}

}  // namespace parakin::calibration
