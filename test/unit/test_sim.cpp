// SPDX-License-Identifier: BSD-3-Clause
// The simulated device (include/parakin/sim) and the A/D frame helpers
// (include/parakin/device/frame.hpp): counts round-trip eq. D.1, the trajectory stays
// reachable and smooth, the noise has the configured statistics, each fault kind does
// what it says, the same seed gives the same frames, and sampling allocates nothing; the
// 3-4 form's simulator keeps the concurrent branch ends together.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>

#include "parakin/kinematics/forward.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/model/four_branch.hpp"
#include "parakin/sim/device.hpp"
#include "support/allocation_counter.hpp"

namespace parakin {
namespace {

using device::ChannelStatus;
using device::Frame;

const Model<double>& rsi() {
  static const Model<double> m = rsi_nominal_model();
  return m;
}

sim::SensorOptions quiet() {
  sim::SensorOptions o;
  o.noise_counts = 0;
  o.quantise = false;
  return o;
}

TEST(Frame, CountsFromJointsInvertsEqD1) {
  const Data<double> data(rsi());
  sim::Random rng(3);
  for (int n = 0; n < 50; ++n) {
    Pose<double> T;
    Joints<double> q, back;
    ASSERT_TRUE(sim::random_reachable_pose(rsi(), data, sim::rsi_workspace(), rng, T, q));
    Frame f;
    device::counts_from_joints(rsi(), q, f.counts);
    f.status.fill(ChannelStatus::ok);
    Sensed have;
    device::joints_from_frame(rsi(), f, back, have);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT((back[i] - q[i]).norm(), 1e-12);
      for (int j = 0; j < 3; ++j) EXPECT_TRUE(have[i][j]);
    }
    // Every reachable pose of the default workspace keeps the pots inside their span.
    for (int ch = 18; ch <= 26; ++ch) {
      EXPECT_GT(f.counts[ch], 1024) << "ch" << ch;
      EXPECT_LT(f.counts[ch], 3072) << "ch" << ch;
    }
  }
}

TEST(Frame, JointsFromFrameSkipsChannelsThatAreNotOk) {
  Frame f;
  f.status.fill(ChannelStatus::ok);
  f.status[22] = ChannelStatus::stale;
  f.status[25] = ChannelStatus::out_of_range;
  Joints<double> q;
  Sensed have;
  device::joints_from_frame(rsi(), f, q, have);
  EXPECT_FALSE(have[1][1]);
  EXPECT_FALSE(have[2][1]);
  EXPECT_TRUE(have[0][0]);
  EXPECT_EQ(q[1][1], 0.0);
}

TEST(Frame, ButtonsFollowThresholdAndStatus) {
  Frame f;
  device::ButtonMap map;
  for (int ch = 27; ch <= 31; ++ch) {
    f.counts[ch] = 2048;
    f.status[ch] = ChannelStatus::ok;
  }
  f.counts[27] = 3072;
  f.counts[31] = 3000;
  EXPECT_EQ(device::buttons(map, f), 0b10001);
  f.status[31] = ChannelStatus::stale;
  EXPECT_EQ(device::buttons(map, f), 0b00001);
}

TEST(Trajectory, StaysReachableAndSmoothForTenMinutes) {
  const Data<double> data(rsi());
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const sim::Trajectory traj(sim::rsi_workspace(), seed);
    Pose<double> T, previous;
    Joints<double> q, q_prev{};
    double max_step = 0, max_joint_step = 0;
    const double dt = 0.01;
    for (int k = 0; k < 60000; ++k) {
      ASSERT_TRUE(traj.sample(rsi(), data, k * dt, T, q, k ? &q_prev : nullptr)) << "t=" << k * dt;
      if (k) {
        max_step = std::max(max_step, (T.p - previous.p).norm());
        for (int i = 0; i < 3; ++i) max_joint_step = std::max(max_joint_step, (q[i] - q_prev[i]).cwiseAbs().maxCoeff());
      }
      previous = T;
      q_prev = q;
    }
    // 0.4 Hz at most over +-1.5 in: |dp/dt| <= 2 pi 0.4 * 1.5 sqrt(3) in/s = 6.5 in/s.
    EXPECT_LT(max_step, 6.6 * dt) << "seed " << seed;
    EXPECT_LT(max_joint_step, 0.1) << "seed " << seed;
  }
}

TEST(SensorSimulator, NoiseHasTheConfiguredSpreadAndAveragingDividesIt) {
  const Data<double> data(rsi());
  Joints<double> q;
  ASSERT_TRUE(sim::joints_at_pose(rsi(), data, sim::rsi_rest_pose(), q));
  std::array<double, device::max_channels> exact{};
  device::counts_from_joints(rsi(), q, exact);
  for (int n_avg : {1, 20}) {
    sim::SensorOptions o;
    o.noise_counts = 3.0;
    o.quantise = false;
    o.samples_averaged = n_avg;
    sim::SensorSimulator s(rsi(), o, 11);
    double sum = 0, sum2 = 0;
    const int n = 20000;
    Frame f;
    for (int k = 0; k < n; ++k) {
      s.sample(q, 0, k, f);
      const double e = f.counts[21] - exact[21];
      sum += e;
      sum2 += e * e;
    }
    const double sigma = 3.0 / std::sqrt(double(n_avg));
    EXPECT_NEAR(sum / n, 0.0, 4 * sigma / std::sqrt(double(n)));
    EXPECT_NEAR(std::sqrt(sum2 / n), sigma, 0.03 * sigma);
  }
}

TEST(SensorSimulator, EachFaultKindActsOnItsChannelOnly) {
  const Data<double> data(rsi());
  Joints<double> q;
  ASSERT_TRUE(sim::joints_at_pose(rsi(), data, sim::rsi_rest_pose(), q));
  std::array<double, device::max_channels> exact{};
  device::counts_from_joints(rsi(), q, exact);
  const double mid = 2048, half = 1024;
  struct Case {
    sim::FaultKind kind;
    double size;
    double expected_at_2s;  // counts on ch20 at t = 2 s for a fault from t = 1 s
  };
  const Case cases[] = {
      {sim::FaultKind::bias, 20, exact[20] + 20},
      {sim::FaultKind::drift, 5, exact[20] + 5},
      {sim::FaultKind::gain, 30, exact[20] + (exact[20] - mid) / half * 30},
      {sim::FaultKind::open, 1, 4095},
      {sim::FaultKind::open, -1, 0},
      {sim::FaultKind::wiper, 3, mid + 3},
      {sim::FaultKind::stuck, 0, exact[20]},
  };
  for (const Case& c : cases) {
    sim::SensorSimulator s(rsi(), quiet(), 1);
    s.add_fault({20, c.kind, c.size, 1.0});
    Frame f;
    s.sample(q, 0.5, 0, f);
    EXPECT_NEAR(f.counts[20], exact[20], 1e-9) << to_string(c.kind) << " before onset";
    s.sample(q, 1.0, 1, f);
    Joints<double> moved = q;
    moved[0][2] += 0.05;  // a stuck channel must not follow this
    s.sample(c.kind == sim::FaultKind::stuck ? moved : q, 2.0, 2, f);
    const double tol = c.kind == sim::FaultKind::stuck ? 0.5 : 1e-9;
    EXPECT_NEAR(f.counts[20], c.expected_at_2s, tol) << to_string(c.kind);
    const bool rail = c.kind == sim::FaultKind::open;
    EXPECT_EQ(f.status[20], rail ? ChannelStatus::out_of_range : ChannelStatus::ok) << to_string(c.kind);
    EXPECT_NEAR(f.counts[21], exact[21], 1e-9) << to_string(c.kind) << " leaked to ch21";
  }
}

TEST(SensorSimulator, FaultEndsAfterItsDurationAndDropoutIsIntermittent) {
  const Data<double> data(rsi());
  Joints<double> q;
  ASSERT_TRUE(sim::joints_at_pose(rsi(), data, sim::rsi_rest_pose(), q));
  sim::SensorSimulator s(rsi(), quiet(), 5);
  s.add_fault({18, sim::FaultKind::bias, 50, 1.0, 0.5});
  s.add_fault({19, sim::FaultKind::dropout, 30, 0.0});
  Frame f0, f1, f2;
  s.sample(q, 0.9, 0, f0);
  s.sample(q, 1.2, 1, f1);
  s.sample(q, 1.6, 2, f2);
  EXPECT_NEAR(f1.counts[18] - f0.counts[18], 50, 1e-9);
  EXPECT_NEAR(f2.counts[18], f0.counts[18], 1e-9);
  int missing = 0;
  Frame f;
  for (int k = 0; k < 2000; ++k) {
    s.sample(q, 2.0, k, f);
    missing += f.status[19] == ChannelStatus::missing;
  }
  EXPECT_NEAR(missing / 2000.0, 0.30, 0.04);
}

TEST(DeviceSimulator, SameSeedSameFramesAndButtonsFollowEvents) {
  auto make = [](std::uint64_t seed) {
    sim::DeviceSimulator d(rsi(), sim::Trajectory(sim::rsi_workspace(), 7), sim::SensorOptions{}, seed);
    d.sensors().add_button_event({4, 0.5, true});
    d.sensors().add_button_event({4, 0.8, false});
    return d;
  };
  sim::DeviceSimulator a = make(9), b = make(9), c = make(10);
  bool any_difference = false;
  for (int k = 0; k < 1000; ++k) {
    Frame fa, fb, fc;
    sim::Truth truth;
    a.sample(k * 1e-3, k, fa, &truth);
    b.sample(k * 1e-3, k, fb);
    c.sample(k * 1e-3, k, fc);
    for (int ch = 18; ch <= 31; ++ch) {
      ASSERT_EQ(fa.counts[ch], fb.counts[ch]);
      any_difference = any_difference || fa.counts[ch] != fc.counts[ch];
    }
    const bool grip = k * 1e-3 >= 0.5 && k * 1e-3 < 0.8;
    EXPECT_EQ(device::buttons(device::ButtonMap{}, fa), grip ? 0b10000 : 0) << "t=" << k * 1e-3;
    // The truth is the pose of the true joints.
    const Data<double> data(rsi());
    std::array<Vector3<double>, 3> p;
    for (int i = 0; i < 3; ++i) p[i] = branch_end(rsi(), data, i, truth.q[i]);
    EXPECT_LT((platform_from_points(data, p).p - truth.T_0P.p).norm(), 1e-9);
  }
  EXPECT_TRUE(any_difference);
}

TEST(DeviceSimulator, SamplingAllocatesNothing) {
  sim::DeviceSimulator d(rsi(), sim::Trajectory(sim::rsi_workspace(), 7), sim::SensorOptions{}, 1);
  d.sensors().add_fault({22, sim::FaultKind::drift, 10, 0.1});
  Frame f;
  const long n = test::allocations_in([&] {
    for (int k = 0; k < 2000; ++k) d.sample(k * 1e-3, k, f);
  });
  EXPECT_EQ(n, 0);
}

// A 3-4 form: the RSI with a fourth branch D at -150 deg meeting A's end (as
// models/rsi-four-branch.yaml), D's pots on channels 10..12.
FourBranchModel<double> rsi_four_branch() {
  const Model<double> m = rsi();
  FourBranchModel<double> f;
  f.unit = m.unit;
  f.branches = {m.branches[0], m.branches[0], m.branches[1], m.branches[2]};
  f.branches[1].name = "D";
  f.branches[1].base.phi = -5 * Constants<double>::pi() / 6;
  for (int j = 0; j < 3; ++j) f.branches[1].sensors[j].channel = 10 + j;
  return f;
}

// Every frame: the concurrent ends meet at the platform point, each branch reaches its
// attachment, and the counts are eq. D.1 of the true joints for all twelve channels.
TEST(DeviceSimulator, FourBranchTruthIsAssembledAndReadByItsTwelveSensors) {
  const FourBranchModel<double> m = rsi_four_branch();
  const FourBranchData<double> data(m);
  sim::FourBranchDeviceSimulator d(m, sim::Trajectory(sim::rsi_workspace(), 5), quiet(), 2);
  double moved = 0;
  Vector3<double> first;
  for (int k = 0; k < 2000; ++k) {
    Frame f;
    sim::BasicTruth<FourJoints<double>> truth;
    d.sample(k * 1e-3, k, f, &truth);
    const std::array<Vector3<double>, 4> p = branch_ends(m, data, truth.q);
    for (int i = 0; i < 4; ++i) ASSERT_LT((p[i] - truth.T_0P * m.branches[i].attachment_P).norm(), 1e-9) << k;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<double>& s = m.branches[i].sensors[j];
        ASSERT_EQ(f.status[s.channel], ChannelStatus::ok);
        ASSERT_NEAR(s.gain * f.counts[s.channel] + s.offset, truth.q[i][j], 1e-9);
      }
    if (k == 0) first = truth.T_0P.p;
    moved = std::max(moved, (truth.T_0P.p - first).norm());
  }
  EXPECT_GT(moved, 0.5);
}

}  // namespace
}  // namespace parakin
