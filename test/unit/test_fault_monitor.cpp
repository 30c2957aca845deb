// The fault monitor (fault/monitor.hpp, fault/checks.hpp): each hardware check, isolation
// by the eight-reading solutions, the honest statuses (two faults on a branch, two branches,
// the thesis's zero-orientation blind spot, 6.3.1), latch and clear, start-up, and no heap
// allocation in a cycle.

#define EIGEN_RUNTIME_NO_MALLOC
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include "parakin/fault/monitor.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/device.hpp"

namespace parakin::fault {
namespace {

constexpr double kDt = 1e-3;

/// The RSI device held at a pose (or moving along a trajectory), with faults, 0.7 counts.
struct Bench {
  Model<double> model = rsi_nominal_model();
  Data<double> data{model};
  Pose<double> T_0P;
  Joints<double> q;
  sim::SensorSimulator sensors{model, sim::SensorOptions{}, 21};
  MonitorOptions options;
  std::uint64_t seq = 0;

  explicit Bench(const Vector3<double>& rpy = {0.3, -0.25, 0.2}, const Vector3<double>& dp = {0.4, -0.3, 0.2}) {
    T_0P = sim::rsi_workspace().at(dp, rpy);
    EXPECT_TRUE(sim::joints_at_pose(model, data, T_0P, q));
    options.has_rest = true;
    options.rest = sim::rsi_rest_pose();
    options.checks.frozen_samples = 0;  // a device held still
  }
  int channel(int k) const { return model.branches[k / 3].sensors[k % 3].channel; }
  void fault(int k, sim::FaultKind kind, double size, double at_s = 0.05) {
    sensors.add_fault({channel(k), kind, size, at_s});
  }
  device::Frame frame() {
    device::Frame f;
    sensors.sample(q, double(seq) * kDt, seq, f);
    ++seq;
    return f;
  }
  /// Runs `n` cycles; returns the last status.
  MonitorStatus<double> run(Monitor<double>& m, int n) {
    MonitorStatus<double> s;
    for (int i = 0; i < n; ++i) {
      const device::Frame f = frame();
      s = m.update(f, double(f.seq) * kDt);
    }
    return s;
  }
};

TEST(ChannelChecks, EachCheckNamesItsReason) {
  Bench b;
  std::array<int, joint_count> channel;
  for (int k = 0; k < joint_count; ++k) channel[k] = b.channel(k);
  ChannelCheckOptions o;
  o.frozen_samples = 10;
  ChannelChecks checks(o);
  device::Frame f = b.frame();
  for (int n = 0; n < 20; ++n) {
    f = b.frame();
    f.counts[channel[4]] = 2000;  // frozen while the others move with their noise
    const ChannelVerdicts v = checks.check(f, channel, double(n) * kDt);
    EXPECT_EQ(v.failed & ~bit(4), 0);
    if (n >= 10) {
      EXPECT_EQ(v.reason[4], Reason::frozen) << n;
    }
    if (n < 8) {
      EXPECT_EQ(v.reason[4], Reason::none) << n;
    }
  }
  f = b.frame();
  f.counts[channel[0]] = 4095;                               // open supply: the rail
  f.counts[channel[1]] += 60;                                // impossible in 1 ms
  f.status[channel[2]] = device::ChannelStatus::missing;     // dropped
  f.counts[channel[3]] = 900;                                // below the pot's span
  const ChannelVerdicts v = checks.check(f, channel, 20 * kDt);
  EXPECT_EQ(v.reason[0], Reason::out_of_span);
  EXPECT_EQ(v.reason[1], Reason::jump);
  EXPECT_EQ(v.reason[2], Reason::missing);
  EXPECT_EQ(v.reason[3], Reason::out_of_span);
  EXPECT_EQ(v.reason[5], Reason::none);
}

TEST(Monitor, NoFaultIsNominalAndConsistent) {
  Bench b;
  Monitor<double> m(b.model, b.options);
  int alarms = 0;
  for (int i = 0; i < 2000; ++i) {
    const device::Frame f = b.frame();
    const auto& s = m.update(f, double(f.seq) * kDt);
    alarms += s.detected;
    ASSERT_EQ(s.mode, Mode::nominal);
    ASSERT_EQ(s.status, Status::consistent);
    ASSERT_TRUE(s.pose_valid && s.covariance_valid);
    ASSERT_LT((s.T_0P.p - b.T_0P.p).norm(), 0.06);
  }
  EXPECT_EQ(alarms, 0);
}

// A bias below the jump limit on every reading in turn, at a tilted pose where the
// readings are separable: isolated by consistency, latched, and the eight-reading pose
// returned near the truth with a covariance that covers the error.
TEST(Monitor, IsolatesABiasOnEachReadingByConsistency) {
  for (int k = 0; k < joint_count; ++k) {
    Bench b;
    b.options.checks.max_counts_per_s = 1e9;  // no jump check: consistency alone
    b.fault(k, sim::FaultKind::bias, 40);
    Monitor<double> m(b.model, b.options);
    const MonitorStatus<double> s = b.run(m, 300);
    EXPECT_EQ(s.latched, bit(k)) << "reading " << k;
    EXPECT_EQ(s.isolated, k);
    EXPECT_EQ(s.reason, Reason::consistency);
    EXPECT_EQ(s.status, Status::fault_isolated);
    EXPECT_EQ(s.mode, Mode::degraded);
    EXPECT_FALSE(s.detected);  // the other eight agree
    ASSERT_TRUE(s.pose_valid && s.covariance_valid);
    const Vector3<double> e = s.T_0P.p - b.T_0P.p;
    EXPECT_LT(e.dot(s.covariance.topLeftCorner<3, 3>().ldlt().solve(e)), 25) << "reading " << k;
  }
}

TEST(Monitor, HardwareFindingsLatchAtOnceAndClearUnlatches) {
  Bench b;
  b.fault(5, sim::FaultKind::open, 0);
  Monitor<double> m(b.model, b.options);
  MonitorStatus<double> s = b.run(m, 51);
  EXPECT_EQ(s.latched, bit(5));
  EXPECT_EQ(s.reason, Reason::out_of_span);
  EXPECT_TRUE(s.pose_valid);
  m.clear();
  EXPECT_EQ(m.status().latched, bit(5));  // the last status is kept...
  s = b.run(m, 1);
  EXPECT_EQ(s.latched, bit(5));  // ...and a fault still present latches again
  EXPECT_EQ(s.mode, Mode::degraded);
}

TEST(Monitor, OpenWiperAtMidScaleCaughtOnlyByConsistency) {
  Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  b.T_0P = sim::rsi_workspace().at({0.5, 0.3, -0.4}, {0.35, 0.3, -0.3});
  ASSERT_TRUE(sim::joints_at_pose(b.model, b.data, b.T_0P, b.q));
  b.options.checks.max_counts_per_s = 1e9;
  b.fault(2, sim::FaultKind::wiper, 0);  // floats to 2048: in span, no frozen value
  Monitor<double> m(b.model, b.options);
  const MonitorStatus<double> s = b.run(m, 200);
  EXPECT_EQ(s.latched, bit(2));
  EXPECT_TRUE(s.reason == Reason::consistency || s.reason == Reason::sequential);
}

// The sensitivity flag's "hidden" margin: a parity noncentrality of detection_margin() is
// detected within ten cycles, by the single-sample test or the CUSUM, 99.9% of the time
// (Monte Carlo of both tests with the monitor's thresholds), and 10% less is not.
TEST(Monitor, DetectionMarginIsMetWithinTenCycles) {
  const MonitorOptions o;
  const Monitor<double> m(rsi_nominal_model(), o);
  sim::Random rng(5);
  const auto miss_rate = [&](double lambda) {
    const long trials = 200000;
    long missed = 0;
    for (long t = 0; t < trials; ++t) {
      double cusum = 0;
      bool alarm = false;
      for (int c = 0; c < 10; ++c) {
        const double x = rng.normal() + std::sqrt(lambda), y = rng.normal(), z = rng.normal();
        const double T = x * x + y * y + z * z;
        cusum = std::max(0.0, cusum + T - o.cusum_allowance);
        alarm = alarm || cusum > m.cusum_threshold() || T > m.detection_threshold(3);
      }
      missed += !alarm;
    }
    return double(missed) / double(trials);
  };
  const double at_margin = miss_rate(m.detection_margin());
  EXPECT_GT(at_margin, 0.0005);
  EXPECT_LT(at_margin, 0.002);
  EXPECT_GT(miss_rate(0.9 * m.detection_margin()), 0.002);
}

// Joints 1 and 2 of a branch cannot be told apart on a level platform (thesis 6.3.1). Held
// level, both are flagged; rocked through level about a turning axis, the motion separates them, and the flag,
// which judges the separation of the last insensitive_window cycles, is off even at the
// level crossings, where a judgement of the pose alone would set it.
TEST(Monitor, InsensitivityFlagJudgesTheRecentMotion) {
  Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  Monitor<double> m(b.model, b.options);
  MonitorStatus<double> s = b.run(m, 600);
  for (int k = 0; k < joint_count; ++k)
    EXPECT_EQ(has(s.insensitive, k), k % 3 != 2) << "held level, reading " << k;

  int crossings = 0, flagged_at_crossings = 0;
  for (int i = 0; i < 2000; ++i) {
    // Rocking 0.3 rad each way about a horizontal axis that turns about the vertical.
    const double t = double(i) * kDt, two_pi = 2 * Constants<double>::pi();
    const double tilt = 0.3 * std::sin(two_pi * t / 0.4), axis = two_pi * t / 1.3;
    b.T_0P = sim::rsi_workspace().at({0.0, 0.0, 0.0}, {0.0, tilt * std::sin(axis), tilt * std::cos(axis)});
    const Joints<double> near = b.q;
    ASSERT_TRUE(sim::joints_at_pose(b.model, b.data, b.T_0P, b.q, &near));
    s = b.run(m, 1);
    if (i < 1000 || std::abs(tilt) > 0.02) continue;
    ++crossings;
    for (int k = 0; k < joint_count; k += 3) flagged_at_crossings += has(s.insensitive, k + 1);
  }
  EXPECT_GT(crossings, 20);
  EXPECT_EQ(flagged_at_crossings, 0);
}

// Thesis 6.3.1: at zero platform orientation the lines p_i p_j are parallel to joints 1 and
// 2 of the third branch and a fault on either looks the same: a named status, the suspect
// branch, no reading named, and the pose of both hypotheses combined, with a covariance that
// covers the truth.
TEST(Monitor, ZeroOrientationBlindSpotIsNamed) {
  Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  b.options.checks.max_counts_per_s = 1e9;
  b.fault(0, sim::FaultKind::bias, 30);
  Monitor<double> m(b.model, b.options);
  b.run(m, 50);
  bool named = false;
  for (int i = 0; i < 100; ++i) {
    const MonitorStatus<double> s = b.run(m, 1);
    ASSERT_EQ(s.latched, 0) << "a guess at " << i;
    if (s.detected && s.status == Status::geometrically_insensitive) {
      named = true;
      EXPECT_EQ(s.suspect_branch, 0);
      EXPECT_TRUE(has(s.insensitive, 0));
      EXPECT_EQ(s.isolated, -1);
      EXPECT_EQ(s.mode, Mode::degraded);
      ASSERT_TRUE(s.pose_valid && s.covariance_valid);
      const Eigen::Vector3d e = s.T_0P.p - b.T_0P.p;
      EXPECT_LT(e.dot(s.covariance.topLeftCorner<3, 3>().ldlt().solve(e)), 16.27);  // chi-square(3) 0.999
    }
  }
  EXPECT_TRUE(named);
}

TEST(Monitor, TwoFaultsOnOneBranchAndOnTwoBranches) {
  {
    Bench b;
    b.options.checks.max_counts_per_s = 1e9;
    b.fault(4, sim::FaultKind::bias, 60);
    b.fault(5, sim::FaultKind::bias, -60);
    Monitor<double> m(b.model, b.options);
    const MonitorStatus<double> s = b.run(m, 60);
    EXPECT_TRUE(s.detected);
    EXPECT_EQ(s.status, Status::two_faults_one_branch);
    EXPECT_EQ(s.suspect_branch, 1);
    EXPECT_EQ(s.mode, Mode::lost);
    EXPECT_FALSE(s.pose_valid);
    EXPECT_EQ(s.latched, 0);
  }
  {
    Bench b;
    b.options.checks.max_counts_per_s = 1e9;
    b.fault(2, sim::FaultKind::bias, 60);
    b.fault(8, sim::FaultKind::bias, 60);
    Monitor<double> m(b.model, b.options);
    const MonitorStatus<double> s = b.run(m, 60);
    EXPECT_TRUE(s.detected);
    EXPECT_EQ(s.status, Status::two_branches);
    EXPECT_EQ(s.mode, Mode::lost);
    EXPECT_FALSE(s.pose_valid);
  }
}

TEST(Monitor, StartUpWithAFaultUsesTheRestPoseOrSaysUnknown) {
  Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  b.fault(1, sim::FaultKind::open, 0, 0.0);
  Monitor<double> m(b.model, b.options);
  MonitorStatus<double> s = b.run(m, 1);
  EXPECT_EQ(s.latched, bit(1));
  ASSERT_TRUE(s.pose_valid);  // near rest, the rest pose picks the mode
  EXPECT_LT((s.T_0P.p - b.T_0P.p).norm(), 0.05);

  b.options.has_rest = false;
  Monitor<double> blind(b.model, b.options);
  s = b.run(blind, 1);
  if (s.assembly_modes > 1) {
    EXPECT_EQ(s.status, Status::unknown_pose);
    EXPECT_FALSE(s.pose_valid);
  }
}

TEST(Monitor, CycleDoesNotAllocate) {
  Bench b;
  b.options.checks.max_counts_per_s = 1e9;
  b.fault(3, sim::FaultKind::bias, 40, 0.02);
  Monitor<double> m(b.model, b.options);
  std::vector<device::Frame> frames(100);
  for (device::Frame& f : frames) f = b.frame();
  int i = 0;
  long worst = 0;
  bool isolated = false;
  for (const device::Frame& f : frames) {
    const long n = test::allocations_in([&] { m.update(f, double(i++) * kDt); });
    worst = std::max(worst, n);
    isolated = isolated || m.status().latched != 0;
  }
  EXPECT_EQ(worst, 0);
  EXPECT_TRUE(isolated);  // the isolation path (nine closed-form solves) ran too
}

}  // namespace
}  // namespace parakin::fault
