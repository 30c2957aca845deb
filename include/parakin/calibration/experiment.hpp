#pragma once
/// Calibration experiments: the fixture poses of thesis Table 5.2, simulated pose sets
/// from a known ("true") device, and poses from A/D frames. Header-only, no Ceres.
/// Setup-time code (allocates, throws CalibrationInputError).

#include <array>
#include <cmath>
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
  std::array<double, 6> pose;
  bool reachable;
};

inline std::vector<FixturePose> thesis_fixture_poses() {
  const double lo = -3.966, mid = -2.666, hi = 0.033;
  const double a = -1.5708, b = 0.7859, c = -1.0472, d = -0.2618, e = 1.0472, f = 1.8326;
  struct P {
    double x, y, z, thz;
    bool r;
  };
  const P t[48] = {
      {0, 0, lo, 0, true},           {0, 0, lo, a, true},           {0, 0, mid, 0, true},
      {0, 0, mid, a, true},          {0, -1.5, lo, 0, true},        {0, -1.5, lo, b, true},
      {0, -1.5, mid, 0, true},       {0, -1.5, mid, b, true},       {-1.5, 0, lo, 0, true},
      {-1.5, 0, lo, b, true},        {-1.5, 0, mid, 0, true},       {-1.5, 0, mid, b, true},
      {0, 0, hi, 0, true},           {0, 0, hi, a, true},           {0, -1.5, hi, 0, true},
      {0, -1.5, hi, b, true},        {-1.5, 0, hi, 0, true},        {-1.5, 0, hi, b, true},
      {0, 0, lo, c, true},           {0, 0, mid, c, true},          {1.299, 0.75, lo, c, true},
      {1.299, 0.75, lo, d, true},    {1.299, 0.75, mid, c, true},   {1.299, 0.75, mid, d, true},
      {0.75, -1.299, lo, c, true},   {0.75, -1.299, lo, d, true},   {0.75, -1.299, mid, c, true},
      {0.75, -1.299, mid, d, true},  {0, 0, hi, c, true},           {1.299, 0.75, hi, c, true},
      {1.299, 0.75, hi, d, true},    {0.75, -1.299, hi, c, true},   {0.75, -1.299, hi, d, true},
      {0, 0, lo, e, true},           {0, 0, mid, e, true},          {-1.299, 0.75, lo, e, true},
      {-1.299, 0.75, lo, f, false},  {-1.299, 0.75, mid, e, true},  {-1.299, 0.75, mid, f, false},
      {0.75, 1.299, lo, e, true},    {0.75, 1.299, lo, f, false},   {0.75, 1.299, mid, e, true},
      {0.75, 1.299, mid, f, true},   {0, 0, hi, e, true},           {-1.299, 0.75, hi, e, true},
      {-1.299, 0.75, hi, f, false},  {0.75, 1.299, hi, e, true},    {0.75, 1.299, hi, f, false},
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
        throw CalibrationInputError("line " + std::to_string(line) + ": ch" + std::to_string(ch) + ": counts not finite");
      s.counts[i][j] = f.counts[ch];
    }
  return s;
}

/// One simulated pose: the frame the electronics deliver (averaged counts) and the truth.
struct SimulatedPose {
  device::Frame frame;
  Pose<double> T_0P;
  Joints<double> q;
  bool has_fixture = false;
  std::array<double, 6> fixture{};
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

}  // namespace parakin::calibration
