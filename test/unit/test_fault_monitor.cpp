// SPDX-License-Identifier: BSD-3-Clause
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
  device::Frame frame() { return frame(q); }
  /// A frame of readings of joints q_now (e.g. q with a bias added before quantisation).
  device::Frame frame(const Joints<double>& q_now) {
    device::Frame f;
    sensors.sample(q_now, double(seq) * kDt, seq, f);
    ++seq;
    return f;
  }
  /// q with a bias of `counts` on reading k.
  Joints<double> biased(int k, double counts) const {
    Joints<double> out = q;
    out[k / 3][k % 3] += counts * model.branches[k / 3].sensors[k % 3].gain;
    return out;
  }
  /// Closure and parity (nothing set aside) of one noisy sample of joints q_now, its edge
  /// closures offset by `edge_error` (a model error).
  void sample_parity(const Joints<double>& q_now, const Vector9<double>& variance, double edge_variance,
                     const Vector3<double>& edge_error, Closure<double>& c, Parity<double>& p) {
    Joints<double> z;
    Sensed have;
    device::joints_from_frame(model, frame(q_now), z, have);
    evaluate_closure(model, data, z, c);
    c.e += edge_error;
    parity(c, Vector9<double>::Zero(), variance, edge_variance, 0, p);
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
  f.counts[channel[0]] = 4095;                            // open supply: the rail
  f.counts[channel[1]] += 60;                             // impossible in 1 ms
  f.status[channel[2]] = device::ChannelStatus::missing;  // dropped
  f.counts[channel[3]] = 900;                             // below the pot's span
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

// The bounded cycle (MonitorOptions::bounded_cycle) spreads the work of a faulty episode
// over cycles but decides alike: on the same frames, a bias of random size and sign on each
// reading in turn, at a random tilted pose, is detected, isolated and latched on the same cycles,
// and the pose stays within a sigma of the full cycle's (one Gauss-Newton step instead of
// three on its closed-form cycles).
TEST(Monitor, BoundedCycleDecidesAsTheFullCycle) {
  sim::Random rng(29);
  for (int trial = 0; trial < 9; ++trial) {
    const auto tilt = [&rng] { return (rng.uniform() < 0.5 ? -1 : 1) * rng.uniform(0.2, 0.4); };  // off level (6.3.1)
    const Vector3<double> rpy(tilt(), tilt(), rng.uniform(-0.4, 0.4));
    const Vector3<double> dp(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5));
    Bench b(rpy, dp);
    b.options.checks.max_counts_per_s = 1e9;  // consistency alone
    const int k = trial;
    const double bias = (rng.uniform() < 0.5 ? -1 : 1) * rng.uniform(15, 60);
    b.fault(k, sim::FaultKind::bias, bias);
    Monitor<double> full(b.model, b.options);
    b.options.bounded_cycle = true;
    Monitor<double> bounded(b.model, b.options);
    for (int i = 0; i < 300; ++i) {
      const device::Frame f = b.frame();
      const MonitorStatus<double> a = full.update(f, double(f.seq) * kDt);
      const MonitorStatus<double>& c = bounded.update(f, double(f.seq) * kDt);
      ASSERT_EQ(a.detected, c.detected) << "reading " << k << " bias " << bias << " cycle " << i;
      ASSERT_EQ(a.isolated, c.isolated) << "reading " << k << " bias " << bias << " cycle " << i;
      ASSERT_EQ(a.latched, c.latched) << "reading " << k << " bias " << bias << " cycle " << i;
      ASSERT_EQ(a.pose_valid, c.pose_valid) << "reading " << k << " bias " << bias << " cycle " << i;
      if (!a.pose_valid) continue;
      const Vector3<double> d = c.T_0P.p - a.T_0P.p;
      EXPECT_LT(d.dot(a.covariance.topLeftCorner<3, 3>().ldlt().solve(d)), 1.0)
          << "reading " << k << " bias " << bias << " cycle " << i;
    }
    EXPECT_EQ(bounded.status().latched, bit(k)) << "reading " << k << " bias " << bias;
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

// A connector glitch: branch B's three pots open (at the rail) for 100 ms. The pose is lost
// while three readings are gone; each reading is taken back after reinstate_samples healthy
// cycles and the pose is nominal again, without an operator's clear. A wrong value
// (consistency) stays latched.
TEST(Monitor, ASignalLostAndBackIsReinstatedAWrongValueIsNot) {
  Bench b;
  for (int k = 3; k < 6; ++k) b.sensors.add_fault({b.channel(k), sim::FaultKind::open, 0, 0.05, 0.1});
  Monitor<double> m(b.model, b.options);
  const int reinstate = b.options.reinstate_samples;
  MonitorStatus<double> s = b.run(m, 60);
  EXPECT_EQ(s.latched, JointMask(bit(3) | bit(4) | bit(5)));
  EXPECT_EQ(s.mode, Mode::lost);
  EXPECT_FALSE(s.pose_valid);
  s = b.run(m, 100 + reinstate - 10);  // back in span at cycle 150: not yet reinstated
  EXPECT_EQ(s.latched, JointMask(bit(3) | bit(4) | bit(5)));
  EXPECT_FALSE(s.pose_valid);
  s = b.run(m, 20);
  EXPECT_EQ(s.latched, 0);
  EXPECT_EQ(s.mode, Mode::nominal);
  EXPECT_EQ(s.status, Status::consistent);
  ASSERT_TRUE(s.pose_valid);
  EXPECT_LT((s.T_0P.p - b.T_0P.p).norm(), 0.06);

  Bench biased;
  biased.options.checks.max_counts_per_s = 1e9;
  biased.sensors.add_fault({biased.channel(4), sim::FaultKind::bias, 40, 0.05, 0.1});
  Monitor<double> held(biased.model, biased.options);
  s = biased.run(held, 150 + 3 * reinstate);
  EXPECT_EQ(s.latched, bit(4));
  EXPECT_EQ(s.reason, Reason::consistency);

  Bench glitch;
  glitch.options.reinstate_samples = 0;
  glitch.sensors.add_fault({glitch.channel(0), sim::FaultKind::open, 0, 0.05, 0.005});
  Monitor<double> sticky(glitch.model, glitch.options);
  s = glitch.run(sticky, 60 + 3 * reinstate);
  EXPECT_EQ(s.latched, bit(0));
  EXPECT_EQ(s.reason, Reason::out_of_span);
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

/// Fractions of windowed statistics over non-overlapping windows: mean, and beyond the
/// chi-square(1) 95% and 99% quantiles.
struct Tally {
  double sum = 0;
  long n = 0, beyond_95 = 0, beyond_99 = 0;
  void add(double g) {
    sum += g;
    ++n;
    beyond_95 += g > 3.841;
    beyond_99 += g > 6.635;
  }
  double mean() const { return sum / double(n); }
  double p95() const { return double(beyond_95) / double(n); }
  double p99() const { return double(beyond_99) / double(n); }
};

// Without a fault each reading's windowed statistic is chi-square(1), held still and along
// a trajectory (the pose, M and J change from cycle to cycle; the sums live in reading space).
TEST(WindowedBiasTest, IsChiSquareOneWithoutAFault) {
  for (const bool moving : {false, true}) {
    Bench b;
    const Monitor<double> m(b.model, b.options);
    sim::Trajectory trajectory(sim::rsi_workspace(), 8);
    WindowedBiasTest w(10);
    Tally tally;
    Closure<double> c;
    Parity<double> p;
    for (int i = 0; i < 60000; ++i) {
      if (moving) {
        const Joints<double> near = b.q;
        ASSERT_TRUE(trajectory.sample(b.model, b.data, double(i) * kDt, b.T_0P, b.q, &near));
      }
      b.sample_parity(b.q, m.variance(), 0, Vector3<double>::Zero(), c, p);
      w.push(c, p);
      if (w.size() < 10) continue;
      for (int k = 0; k < joint_count; ++k) tally.add(w.statistic(k));
      w.reset();  // non-overlapping windows: independent samples
    }
    EXPECT_NEAR(tally.mean(), 1.0, 0.05) << "moving " << moving;
    EXPECT_NEAR(tally.p95(), 0.05, 0.007) << "moving " << moving;
    EXPECT_NEAR(tally.p99(), 0.01, 0.003) << "moving " << moving;
  }
}

// A model error persists over the window: its variance counts N^2 times, not N. With a
// closure error drawn from N(0, s^2 I) for each window the statistic stays chi-square(1);
// counted as independent from cycle to cycle it would be inflated several times.
TEST(WindowedBiasTest, PersistentModelErrorIsFullyCorrelated) {
  Bench b;
  const Monitor<double> m(b.model, b.options);
  const double s = 0.01, s2 = s * s;  // about the noise of one edge closure (in)
  WindowedBiasTest correlated(10, s2), independent(10, 0);
  Tally tally, naive;
  sim::Random rng(3);
  Vector3<double> delta(s * rng.normal(), s * rng.normal(), s * rng.normal());
  Closure<double> c;
  Parity<double> p;
  for (int i = 0; i < 60000; ++i) {
    b.sample_parity(b.q, m.variance(), s2, delta, c, p);
    correlated.push(c, p);
    independent.push(c, p);
    if (correlated.size() < 10) continue;
    for (int k = 0; k < joint_count; ++k) {
      tally.add(correlated.statistic(k));
      naive.add(independent.statistic(k));
    }
    correlated.reset();
    independent.reset();
    delta = Vector3<double>(s * rng.normal(), s * rng.normal(), s * rng.normal());
  }
  EXPECT_NEAR(tally.mean(), 1.0, 0.06);
  EXPECT_NEAR(tally.p95(), 0.05, 0.008);
  EXPECT_NEAR(tally.p99(), 0.01, 0.004);
  EXPECT_GT(naive.mean(), 2.0);
}

// The device simulated from a model whose branch B base is 0.1 in further out: the
// monitor's closures carry that error (ten times the noise of an edge closure) in every
// cycle. Given it as edge_sigma, the windowed statistic stays near its no-fault level (its
// model-error part, fully correlated over the window, is bounded by |e|^2 / edge_sigma^2 <=
// 3; counted as independent from cycle to cycle it reaches about 18 here) and nothing alarms;
// not given it, the coherent sum alarms.
TEST(Monitor, PersistentModelErrorDoesNotAlarmTheWindowedTest) {
  Bench b;
  const Model<double> nominal = b.model;
  b.model.branches[1].base.r_b += 0.1;
  b.data = Data<double>(b.model);
  ASSERT_TRUE(sim::joints_at_pose(b.model, b.data, b.T_0P, b.q));
  b.sensors = sim::SensorSimulator(b.model, sim::SensorOptions{}, 21);
  Closure<double> c;
  evaluate_closure(nominal, Data<double>(nominal), b.q, c);
  const double error = c.e.cwiseAbs().maxCoeff();
  ASSERT_GT(error, 0.05);
  for (const bool given : {true, false}) {
    b.options.edge_sigma = given ? error : 0.0;
    Monitor<double> m(nominal, b.options);
    int alarms = 0;
    double largest = 0;
    for (int i = 0; i < 3000; ++i) {
      const device::Frame f = b.frame();
      const auto& s = m.update(f, double(f.seq) * kDt);
      alarms += s.detected;
      largest = std::max(largest, s.window_statistic);
    }
    if (given) {
      EXPECT_EQ(alarms, 0);
      EXPECT_LT(largest, 8.0);
    } else {
      EXPECT_GT(largest, m.window_threshold());
    }
  }
}

/// Trials (fresh monitor state each) of `bias` counts on reading k after 20 clean cycles:
/// how many are not detected within ten cycles.
int missed_within_ten(Bench& b, Monitor<double>& m, int k, double bias, int trials) {
  int missed = 0;
  for (int t = 0; t < trials; ++t) {
    m.reset();
    b.run(m, 20);
    bool detected = false;
    for (int i = 0; i < 10; ++i) {
      const device::Frame f = b.frame(b.biased(k, bias));
      detected = detected || m.update(f, double(f.seq) * kDt).detected;
    }
    missed += !detected;
  }
  return missed;
}

// A bias whose single-sample noncentrality is 9.5 (below the single-sample and CUSUM margin
// of 16.7): those tests miss it within ten cycles in a large share of the trials; the
// windowed test (ten cycles of information, 95 against its margin of 77.5) almost never,
// and the sensitivity flag, judged for that bias, says so either way. reset() clears the
// window.
TEST(Monitor, WindowedTestDetectsABiasThePerSampleTestsMiss) {
  Bench b;
  b.options.checks.max_counts_per_s = 1e9;
  const int k = 0;
  Closure<double> c;
  Parity<double> p;
  {
    const Monitor<double> probe(b.model, b.options);
    evaluate_closure(b.model, b.data, b.q, c);
    parity(c, Vector9<double>::Zero(), probe.variance(), 0, 0, p);
  }
  const double bias = std::sqrt(9.5 / p.w_information[k]) / std::abs(b.model.branches[0].sensors[0].gain);
  b.options.insensitive_bias_counts = bias;
  Monitor<double> with(b.model, b.options);
  EXPECT_FALSE(has(b.run(with, 20).undetectable, k));
  EXPECT_GE(with.window_noncentrality(k, bias), with.window_margin());
  EXPECT_LE(missed_within_ten(b, with, k, bias, 300), 2);
  with.reset();
  EXPECT_EQ(with.window_noncentrality(k, bias), 0.0);

  b.options.windowed = false;
  Monitor<double> without(b.model, b.options);
  EXPECT_TRUE(has(b.run(without, 20).undetectable, k));
  EXPECT_GT(missed_within_ten(b, without, k, bias, 300), 60);
}

// The sensitivity flag's "hidden" margin: a parity noncentrality of detection_margin() is
// detected within ten cycles by the single-sample test 99.9% of the time (Monte Carlo with
// the monitor's threshold), and 10% less is not.
TEST(Monitor, DetectionMarginIsMetWithinTenCycles) {
  const Monitor<double> m(rsi_nominal_model(), MonitorOptions{});
  sim::Random rng(5);
  const auto miss_rate = [&](double lambda) {
    const long trials = 200000;
    long missed = 0;
    for (long t = 0; t < trials; ++t) {
      bool alarm = false;
      for (int c = 0; c < 10; ++c) {
        const double x = rng.normal() + std::sqrt(lambda), y = rng.normal(), z = rng.normal();
        alarm = alarm || x * x + y * y + z * z > m.detection_threshold(3);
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

// The windowed test's margin: a bias whose windowed noncentrality over ten cycles is
// window_margin() is detected within ten cycles 99.9% of the time by the monitor (the
// single-sample test has about 0.01% power per cycle there), and 0.8 of it is not.
TEST(Monitor, WindowMarginIsMetWithinTenCycles) {
  Bench b;
  b.options.checks.max_counts_per_s = 1e9;
  Monitor<double> m(b.model, b.options);
  const int k = 0;
  b.run(m, 20);
  const double per_count2 = m.window_noncentrality(k, 1.0);
  ASSERT_GT(per_count2, 0);
  const double bias = std::sqrt(m.window_margin() / per_count2);
  const int trials = 4000;
  const double at_margin = double(missed_within_ten(b, m, k, bias, trials)) / trials;
  EXPECT_LT(at_margin, 0.0025);
  EXPECT_GT(double(missed_within_ten(b, m, k, bias * std::sqrt(0.8), trials)) / trials, 0.003);
}

// Joints 1 and 2 of a branch cannot be told apart on a level platform (thesis 6.3.1). Held
// level, both are flagged; rocked through level about a turning axis, the motion separates them, and the flag,
// which judges the separation of the last insensitive_window cycles, is off even at the
// level crossings, where a judgement of the pose alone would set it.
TEST(Monitor, InsensitivityFlagJudgesTheRecentMotion) {
  Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  Monitor<double> m(b.model, b.options);
  MonitorStatus<double> s = b.run(m, 600);
  for (int k = 0; k < joint_count; ++k) EXPECT_EQ(has(s.insensitive, k), k % 3 != 2) << "held level, reading " << k;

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

// A long episode at the blind spot: the pair's per-cycle explanation test (at
// isolation_miss) rejects the true reading now and then, yet a single fault is never called
// two faults, and every cycle has a pose.
TEST(Monitor, ALongBlindSpotEpisodeKeepsItsPoseAndNeverClaimsTwoFaults) {
  for (const double bias : {8.0, 12.0, 16.0}) {
    Bench b({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
    b.options.checks.max_counts_per_s = 1e9;
    b.fault(0, sim::FaultKind::bias, bias);
    Monitor<double> m(b.model, b.options);
    b.run(m, 50);
    int alarms = 0;
    for (int i = 0; i < 3000; ++i) {
      const MonitorStatus<double> s = b.run(m, 1);
      alarms += s.detected;
      ASSERT_NE(s.status, Status::two_branches) << bias << " at " << i;
      ASSERT_NE(s.status, Status::two_faults_one_branch) << bias << " at " << i;
      ASSERT_TRUE(s.pose_valid && s.covariance_valid) << bias << " at " << i << ": " << to_string(s.status);
    }
    EXPECT_GT(alarms, 100) << bias;
  }
}

// C1 set aside at a fold of the eight-reading loci (a pose seen in eval_monitor, stuck C1),
// the device held still: the noisy readings give two modes 0.03-0.18 in apart, one, or one
// near miss between them, and the tracked mode hops. The covariance must cover the spread.
TEST(Monitor, AtAFoldOfTheEightReadingLociTheCovarianceCoversBothModes) {
  Bench b;
  b.q = {Vector3<double>(0.26371717848324328, -2.0059874079418192, 1.7990790425512238),
         Vector3<double>(0.38509897405217558, -2.0063048395305927, 1.4213209607311268),
         Vector3<double>(0.5539381413176655, -1.781565067224677, 1.6977640131828353)};
  std::array<Vector3<double>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = branch_end(b.model, b.data, i, b.q[i]);
  b.T_0P = platform_from_points(b.data, p);
  b.fault(6, sim::FaultKind::bias, 300, 0.0);
  Monitor<double> m(b.model, b.options);
  b.run(m, 20);
  int samples = 0, beyond_999 = 0, beyond_30 = 0;
  for (int i = 0; i < 4000; ++i) {
    const MonitorStatus<double> s = b.run(m, 1);
    ASSERT_EQ(s.latched, bit(6)) << i;
    ASSERT_TRUE(s.pose_valid && s.covariance_valid) << i;
    const Vector3<double> e = s.T_0P.p - b.T_0P.p;
    const double nees = e.dot(s.covariance.topLeftCorner<3, 3>().ldlt().solve(e));
    ++samples;
    beyond_999 += nees > 16.27;  // chi-square(3) 99.9% quantile
    beyond_30 += nees > 30;
  }
  // Without the remembered close mode: 408 and 232 of the 4000; with it 3 and 2 (the
  // tracked mode hopping to a third mode 0.4-0.7 in away).
  EXPECT_LT(beyond_999, samples / 100);
  EXPECT_LT(beyond_30, samples / 1000);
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
  double window = 0;
  for (const device::Frame& f : frames) {
    const long n = test::allocations_in([&] { m.update(f, double(i++) * kDt); });
    worst = std::max(worst, n);
    isolated = isolated || m.status().latched != 0;
    window = std::max(window, m.status().window_statistic);
  }
  EXPECT_EQ(worst, 0);
  EXPECT_TRUE(isolated);                    // the isolation path (nine closed-form solves) ran too
  EXPECT_GT(window, m.window_threshold());  // and the windowed test's ring, to an alarm
  EXPECT_EQ(test::allocations_in([&] { m.reset(); }), 0);
}

}  // namespace
}  // namespace parakin::fault
