// SPDX-License-Identifier: BSD-3-Clause
// The estimation pipeline as a library part (parakin/estimation/): its settings checked once
// with a message naming what is wrong, the same estimate in float as in double on the
// simulated RSI device, the start-up mode choice from the rest pose, a real-time step (no
// allocation) for both scalars, and stale channels kept out of the pose.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <random>

#include "parakin/drivers/sim.hpp"
#include "parakin/estimation/estimator.hpp"
#include "parakin/model/builtin.hpp"
#include "support/allocation_counter.hpp"

namespace parakin::estimation {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();

// Each numeric setting set to NaN, infinity or out of its range is refused, by a message
// that names it; the defaults are valid.
TEST(EstimatorSettings, EachBadValueIsNamed) {
  EXPECT_EQ(invalid_reason(Settings{}), "");
  struct Case {
    const char* name;
    void (*spoil)(Settings&, double);
    std::vector<double> bad;
  };
  const std::vector<Case> cases = {
      {"filter_window", [](Settings& s, double v) { s.filter_window = int(v); }, {0, 33, -1}},
      {"noise_counts", [](Settings& s, double v) { s.noise_counts = v; }, {nan, inf, -0.1, 1e4}},
      {"false_alarm", [](Settings& s, double v) { s.false_alarm = v; }, {nan, 0, 0.2, inf}},
      {"edge_sigma", [](Settings& s, double v) { s.edge_sigma_m = v; }, {nan, -1e-3, 2, inf}},
      {"rest_pose", [](Settings& s, double v) { s.rest_pose[2] = v; }, {nan, inf, 11}},
      {"rest_pose", [](Settings& s, double v) { s.rest_pose[4] = v; }, {nan, 7}},
      {"near_uncertainty", [](Settings& s, double v) { s.near_uncertainty = v; }, {nan, -0.1, 1.5}},
      {"near_uncertainty_clear", [](Settings& s, double v) { s.near_uncertainty_clear = v; }, {nan, 0.01, 2}},
      {"mode_ambiguity", [](Settings& s, double v) { s.mode_ambiguity_m = v; }, {nan, -1, 11, inf}},
      {"acceleration_noise", [](Settings& s, double v) { s.acceleration_noise_m = v; }, {nan, 0, -1, inf}},
      {"angular_acceleration_noise", [](Settings& s, double v) { s.angular_acceleration_noise = v; }, {nan, 0, inf}},
      {"innovation_gate", [](Settings& s, double v) { s.innovation_gate = v; }, {nan, 5, inf}},
      {"hold_cycles", [](Settings& s, double v) { s.hold_cycles = int(v); }, {0, -5}},
      {"deadman_button", [](Settings& s, double v) { s.deadman_button = int(v); }, {-2, 5}},
      {"button_threshold", [](Settings& s, double v) { s.buttons.threshold = v; }, {nan, inf}},
      {"span", [](Settings& s, double v) { s.span.pot_high = v; }, {nan, 1000, 5000}},
  };
  for (const Case& c : cases)
    for (double v : c.bad) {
      Settings s;
      c.spoil(s, v);
      const std::string why = invalid_reason(s);
      EXPECT_EQ(why.rfind(c.name, 0), 0u) << c.name << " = " << v << ": \"" << why << "\"";
    }
  Settings layout;
  layout.layout_in_use = false;
  layout.layout = {{{true, true, true}, {true, true, false}, {false, false, false}}};
  EXPECT_EQ(invalid_reason(layout).rfind("uncertainty_layout", 0), 0u) << invalid_reason(layout);
}

/// Poses of the simulated RSI device through an estimator; positions in inches, flags and
/// isolated channels per cycle.
struct Trace {
  std::vector<Vector3<double>> p;
  std::vector<std::uint16_t> flags;
  std::vector<int> isolated;
  long allocations = 0;
};

/// The simulated RSI device (0.7-count noise, a stuck pot from cycle 1500) through an
/// estimator of `Scalar`.
template <class Scalar>
Trace simulate(int cycles, bool bounded_cycle = false) {
  const Model<double> truth = rsi_nominal_model();
  drivers::SimOptions o;
  o.seed = 5;
  sim::Fault stuck;
  stuck.channel = 21;
  stuck.kind = sim::FaultKind::stuck;
  stuck.at_s = 1.5;
  o.faults.push_back(stuck);
  drivers::SimSource sim(truth, o);
  Settings settings;
  settings.bounded_cycle = bounded_cycle;
  EstimatorModel<Scalar> model(truth.template cast<Scalar>(), settings);
  Estimator<Scalar> estimator(settings);
  estimator.set_model(&model);
  Trace r;
  r.p.reserve(std::size_t(cycles));
  r.flags.reserve(std::size_t(cycles));
  r.isolated.reserve(std::size_t(cycles));
  device::Frame f;
  for (int k = 0; k < cycles; ++k) {
    sim.read(0, f);
    const Estimate<Scalar>* e = nullptr;
    r.allocations += test::allocations_in([&] { e = &estimator.step(f); });
    r.p.push_back(e->T_0E.p.template cast<double>());
    r.flags.push_back(e->flags);
    r.isolated.push_back(e->isolated_channel);
  }
  return r;
}

// The float pipeline follows the double one: the same flags and isolated channel in every
// cycle but a handful near a threshold, positions within float's error of the double pose.
TEST(Estimator, FloatFollowsDoubleOnTheSimulatedDevice) {
  const int cycles = 3000;
  const Trace d = simulate<double>(cycles);
  const Trace f = simulate<float>(cycles);
  EXPECT_EQ(d.allocations, 0);
  EXPECT_EQ(f.allocations, 0);
  int differing = 0, posed = 0, isolated = 0;
  double worst = 0;
  for (int k = 0; k < cycles; ++k) {
    differing += d.flags[k] != f.flags[k] || d.isolated[k] != f.isolated[k];
    isolated += d.isolated[k] == 21;
    if (d.flags[k] & f.flags[k] & stream::flag::pose_valid) {
      ++posed;
      worst = std::max(worst, (d.p[k] - f.p[k]).norm());
    }
  }
  EXPECT_GT(posed, cycles * 9 / 10);
  EXPECT_GT(isolated, 1000);  // the stuck pot is found and kept out
  EXPECT_LE(differing, cycles / 100);
  // float: 6e-8 relative on ~3 in lengths, amplified by the solve's conditioning (2e-5 in
  // measured on this trajectory).
  EXPECT_LT(worst, 2e-4);
  std::printf("float against double: %d of %d cycles differ in flags or channel; position %.2e in at most\n", differing,
              cycles, worst);
}

// The bounded cycle (firmware) spreads the closed form over cycles: the same flags and
// isolated channel in all but a handful of cycles, the same pose within the monitor's noise.
TEST(Estimator, BoundedCycleFollowsTheFullCycle) {
  const int cycles = 3000;
  const Trace full = simulate<double>(cycles);
  const Trace bounded = simulate<double>(cycles, true);
  EXPECT_EQ(bounded.allocations, 0);
  int differing = 0, isolated = 0;
  double worst = 0;
  for (int k = 0; k < cycles; ++k) {
    differing += full.flags[k] != bounded.flags[k] || full.isolated[k] != bounded.isolated[k];
    isolated += bounded.isolated[k] == 21;
    if (full.flags[k] & bounded.flags[k] & stream::flag::pose_valid)
      worst = std::max(worst, (full.p[k] - bounded.p[k]).norm());
  }
  EXPECT_GT(isolated, 1000);
  EXPECT_LE(differing, cycles / 100);
  EXPECT_LT(worst, 0.01);  // in: the pose's own noise is 0.008 in RMS
  std::printf("bounded against full cycle: %d of %d cycles differ in flags or channel; position %.2e in at most\n",
              differing, cycles, worst);
}

/// exp([θ]x).
Matrix3<double> exp_so3(const Vector3<double>& theta) {
  const double a = theta.norm();
  return a > 0 ? Matrix3<double>(Eigen::AngleAxisd(a, theta / a)) : Matrix3<double>::Identity();
}

// The filter on a pose that moves as its motion model says (constant velocity driven by
// white linear and angular acceleration of the filter's spectral densities, discretised
// exactly per axis), measured with a known, correlated Gaussian noise: the error of its pose
// against the truth is what its covariance says (mean NEES of each 3-block near 3, 1 kHz,
// seeded); a jump far beyond the covariance restarts it there.
TEST(PoseFilter, CovarianceMatchesItsErrorAndAJumpRestartsIt) {
  constexpr double dt = 1e-3, q_linear = 1e-4, q_angular = 1e-3;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n01;
    Eigen::Matrix<double, 6, 6> C;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) C(r, c) = n01(rng);
    C = 1e-6 * (C * C.transpose() + 0.5 * Eigen::Matrix<double, 6, 6>::Identity());
    const Eigen::Matrix<double, 6, 6> L = C.llt().matrixL();
    // One axis's (position, velocity) increment of white acceleration of density q over dt:
    // covariance q [dt^3/3, dt^2/2; dt^2/2, dt], through its Cholesky factor.
    const auto increment = [&](double q, double& dp, double& dv) {
      const double a = std::sqrt(q * dt * dt * dt / 3), b = q * dt * dt / 2 / a, c = std::sqrt(q * dt - b * b);
      const double z1 = n01(rng), z2 = n01(rng);
      dp = a * z1;
      dv = b * z1 + c * z2;
    };
    PoseFilter<double> f;
    f.set_options(q_linear, q_angular, 60);
    Vector3<double> v(0.01, -0.02, 0.005), w(0.1, 0.05, -0.2);
    Transform<double> truth{Matrix3<double>::Identity(), Vector3<double>::Zero()};
    double nees_p = 0, nees_R = 0;
    int n = 0;
    // 100 s: the error is correlated over the filter's time constant, and the mean NEES of a
    // shorter run strays by more than the tolerance's 0.5 (20 s: 3.52 for one seed).
    constexpr int samples = 100000;
    for (int k = 0; k < samples; ++k) {
      if (k > 0) {
        Vector3<double> dp, dv, dtheta, dw;
        for (int i = 0; i < 3; ++i) {
          increment(q_linear, dp[i], dv[i]);
          increment(q_angular, dtheta[i], dw[i]);
        }
        truth.p += v * dt + dp;
        truth.R = exp_so3(w * dt + dtheta) * truth.R;
        v += dv;
        w += dw;
      }
      Eigen::Matrix<double, 6, 1> z;
      for (int i = 0; i < 6; ++i) z[i] = n01(rng);
      z = L * z;
      const Transform<double> measured{exp_so3(z.tail<3>()) * truth.R, truth.p + z.head<3>()};
      f.update(measured, C, std::int64_t(k) * 1000000);
      if (k < 2000) continue;  // settled
      const Vector3<double> dp = truth.p - f.pose().p;
      const Eigen::AngleAxisd aa(Matrix3<double>(truth.R * f.pose().R.transpose()));
      const Vector3<double> dtheta = aa.angle() * aa.axis();
      const Eigen::Matrix<double, 6, 6> P = f.pose_covariance();
      nees_p += dp.dot(P.topLeftCorner<3, 3>().ldlt().solve(dp));
      nees_R += dtheta.dot(P.bottomRightCorner<3, 3>().ldlt().solve(dtheta));
      ++n;
    }
    EXPECT_NEAR(nees_p / n, 3, 0.5) << seed;
    EXPECT_NEAR(nees_R / n, 3, 0.5) << seed;
    EXPECT_EQ(f.restarts(), 1u);
    Transform<double> jumped = f.pose();
    jumped.p.x() += 0.1;  // over 20 sigma of C along any direction
    EXPECT_FALSE(f.update(jumped, C, std::int64_t(samples) * 1000000));
    EXPECT_EQ(f.restarts(), 2u);
    EXPECT_EQ(f.pose().p, jumped.p);
  }
}

// The streamed estimate carries the covariance (in the model unit) while the monitor runs;
// the deadman's frozen pose keeps the covariance it had.
TEST(Estimator, StreamedPoseCarriesACovariance) {
  const Model<double> truth = rsi_nominal_model();
  drivers::SimOptions o;
  o.seed = 3;
  o.buttons.push_back({4, 0.0, true});
  o.buttons.push_back({4, 0.5, false});
  drivers::SimSource sim(truth, o);
  Settings settings;
  settings.deadman_button = 4;
  EstimatorModel<double> model(truth, settings);
  Estimator<double> estimator(settings);
  estimator.set_model(&model);
  device::Frame f;
  Eigen::Matrix<double, 6, 6> at_release;
  for (int k = 0; k < 700; ++k) {
    sim.read(0, f);
    const Estimate<double>& e = estimator.step(f);
    ASSERT_TRUE(e.flags & stream::flag::pose_valid) << k;
    if (k == 500) at_release = e.covariance;  // the first cycle released: its pose is kept
    if (k < 500) {
      EXPECT_GT(e.covariance(0, 0), 0) << k;
      EXPECT_LT(std::sqrt(e.covariance.topLeftCorner<3, 3>().trace()), 0.01) << k;  // inches
      EXPECT_TRUE(e.covariance.isApprox(e.covariance.transpose())) << k;
    } else {
      EXPECT_TRUE(e.flags & stream::flag::pose_frozen) << k;
      EXPECT_EQ(e.covariance, at_release) << k;
    }
  }
}

// A channel stale in a frame (its CAN part lost to the socket queue, the controller or a
// bus-off) never enters the pose: fed with an older sample's reading marked stale, the
// estimator gives, cycle by cycle, exactly the estimate it gives with that channel missing.
TEST(Estimator, StaleChannelsNeverEnterThePose) {
  const Model<double> truth = rsi_nominal_model();
  drivers::SimOptions o;
  o.seed = 8;
  drivers::SimSource sim(truth, o);
  const Settings settings;
  EstimatorModel<double> model_a(truth, settings), model_b(truth, settings);  // a monitor each
  Estimator<double> with_stale(settings), with_missing(settings);
  with_stale.set_model(&model_a);
  with_missing.set_model(&model_b);
  device::Frame f, older;
  int degraded = 0;
  for (int k = 0; k < 1500; ++k) {
    sim.read(0, f);
    if (k % 50 == 0) older = f;
    device::Frame stale = f, missing = f;
    // One pot, then the three of one classic CAN part (ch24..26), lost for a while.
    std::vector<int> lost;
    if (k >= 300 && k < 500) lost = {24};
    if (k >= 800 && k < 900) lost = {24, 25, 26};
    if (k >= 1100 && k < 1400 && k % 3 == 0) lost = {19};
    for (int ch : lost) {
      stale.status[ch] = device::ChannelStatus::stale;
      stale.counts[ch] = older.counts[ch] + 40;  // another sample's reading
      missing.status[ch] = device::ChannelStatus::missing;
      missing.counts[ch] = 0;
    }
    const Estimate<double>& a = with_stale.step(stale);
    const Estimate<double>& b = with_missing.step(missing);
    ASSERT_EQ(a.flags, b.flags) << k;
    ASSERT_EQ(a.T_0E.p, b.T_0E.p) << k;
    ASSERT_EQ(a.T_0E.R, b.T_0E.R) << k;
    ASSERT_EQ(a.covariance, b.covariance) << k;
    ASSERT_EQ(a.isolated_channel, b.isolated_channel) << k;
    if (!lost.empty()) degraded += (a.flags & stream::flag::degraded) != 0;
  }
  EXPECT_GT(degraded, 200);  // one pot lost: the pose from the eight others
}

// Counts the streamed estimate's error against the truth T beyond chi-square(3)'s 99.9% point
// (16.27) of the position and of the orientation block's NEES.
void count_tails(const Pose<double>& T, const Estimate<double>& e, int& tail_p, int& tail_R) {
  const Vector3<double> dp = T.p - e.T_0E.p;
  const Eigen::AngleAxisd aa(Matrix3<double>(T.R * e.T_0E.R.transpose()));
  const Vector3<double> dtheta = aa.angle() * aa.axis();
  tail_p += dp.dot(e.covariance.topLeftCorner<3, 3>().ldlt().solve(dp)) > 16.266;
  tail_R += dtheta.dot(e.covariance.bottomRightCorner<3, 3>().ldlt().solve(dtheta)) > 16.266;
}

// A drift (20 counts/s) grows below the monitor's thresholds before its alarm and isolation:
// the readings are then more inconsistent than their noise, and where the parity or windowed
// statistic is beyond its 99.9% point the filter's measurement is scaled by it (the
// variance factor). From the drift's onset until the reading is set aside, over six seeds
// and channels, the streamed error lies beyond the 99.9% point of either block's NEES for at
// most 10% of the samples (5% and 4%; with the noise unscaled 17% and 16%).
TEST(Estimator, ADriftBelowTheThresholdWidensTheCovariance) {
  const Model<double> truth = rsi_nominal_model();
  const Settings settings;
  int n = 0, tail_p = 0, tail_R = 0;
  const int channels[] = {19, 22, 23, 25, 20, 26};
  for (int seed = 1; seed <= 6; ++seed) {
    drivers::SimOptions o;
    o.seed = std::uint64_t(seed);
    sim::Fault drift;
    drift.kind = sim::FaultKind::drift;
    drift.size = 20;
    drift.channel = channels[seed - 1];
    drift.at_s = 2;
    drift.for_s = 2;
    o.faults.push_back(drift);
    drivers::SimSource sim(truth, o);
    EstimatorModel<double> model(truth, settings);
    Estimator<double> estimator(settings);
    estimator.set_model(&model);
    device::Frame f;
    for (int k = 0; k < 4000; ++k) {
      sim.read(0, f);
      const Estimate<double>& e = estimator.step(f);
      if (k < 2000) continue;
      if (e.isolated_channel >= 0 || e.health.latched_channels != 0) break;
      ASSERT_TRUE(e.flags & stream::flag::pose_valid) << seed << " " << k;
      count_tails(sim.truth().T_0P * truth.T_PE, e, tail_p, tail_R);
      ++n;
    }
  }
  EXPECT_GT(n, 1000);
  EXPECT_LE(tail_p, n / 10);
  EXPECT_LE(tail_R, n / 10);
}

// A reading set aside near another assembly mode of the eight left: the monitor's term for
// that mode is a possible error common to every cycle, not noise. Kept out of the filter's
// measurement and added to the streamed covariance (position and rotation), the streamed
// error lies beyond the 99.9% point of the position block's NEES for at most 2% of the
// samples and of the orientation block's for at most 3% (0.8% and 2.1%; with the term in
// position only and averaged as noise 1.0% and 5.2%). The simulated device of
// eval_estimator's fault run (seed 1), its bias of 30 counts on ch21 at 210 s, which lies
// near such a mode.
TEST(Estimator, ANearbyModeIsNotAveragedAsNoise) {
  const Model<double> truth = rsi_nominal_model();
  drivers::SimOptions o;
  o.seed = 1;
  const sim::FaultKind kinds[] = {sim::FaultKind::bias, sim::FaultKind::stuck, sim::FaultKind::drift,
                                  sim::FaultKind::open, sim::FaultKind::noise_burst};
  const double sizes[] = {30, 0, 20, 1, 10};
  for (int n = 0; n <= 10; ++n) {  // the fault run's schedule up to the one judged
    sim::Fault f;
    f.kind = kinds[n % 5];
    f.size = sizes[n % 5];
    f.channel = truth.branches[n % 3].sensors[(n / 3) % 3].channel;
    f.at_s = 10 + 20 * n;
    f.for_s = 5;
    o.faults.push_back(f);
  }
  ASSERT_EQ(o.faults.back().channel, 21);
  drivers::SimSource sim(truth, o);
  const Settings settings;
  EstimatorModel<double> model(truth, settings);
  Estimator<double> estimator(settings);
  estimator.set_model(&model);
  device::Frame f;
  for (int k = 0; k < 209000; ++k) sim.read(0, f);  // the estimator starts a second before the fault
  int n = 0, tail_p = 0, tail_R = 0;
  for (int k = 209000; k < 215000; ++k) {
    sim.read(0, f);
    const Estimate<double>& e = estimator.step(f);
    if (k < 210000) continue;
    ASSERT_TRUE(e.flags & stream::flag::pose_valid) << k;
    count_tails(sim.truth().T_0P * truth.T_PE, e, tail_p, tail_R);
    ++n;
  }
  EXPECT_LE(tail_p, n / 50);
  EXPECT_LE(tail_R, 3 * n / 100);
}

struct Modes {
  std::array<Vector3<double>, 3> points;
};

std::vector<Modes> modes_at(std::initializer_list<double> xs) {
  std::vector<Modes> out;
  for (double x : xs) out.push_back({{Vector3<double>(x, 0, 0), Vector3<double>(x, 1, 0), Vector3<double>(x, 0, 1)}});
  return out;
}

// With no history the tracker starts from the rest reference only when one mode is under
// half as far as the next; a step beyond max_step from the prediction is refused, and the
// history is forgotten.
TEST(ModeTracker, StartsFromTheRestPoseAndRefusesAJump) {
  ModeTrackingOptions o;
  o.ambiguity_distance = 0.01;
  o.max_step = 0.05;
  ModeTracker<double, 3> t(o);
  t.start_from(modes_at({0.0})[0].points);
  ModeTrack m = t.update(modes_at({0.4, 0.6}));  // 0.4 is not under half of 0.6
  EXPECT_EQ(m.index, -1);
  EXPECT_EQ(m.verdict, ModeVerdict::ambiguous);
  EXPECT_FALSE(t.initialised());
  m = t.update(modes_at({0.6, 0.2}));
  EXPECT_EQ(m.index, 1);
  EXPECT_EQ(t.update(modes_at({0.21, 0.8})).index, 0);  // one cycle of history: no bound yet
  EXPECT_EQ(t.update(modes_at({0.22, 0.8})).index, 0);  // the prediction 0.22
  m = t.update(modes_at({0.33, 0.9}));                  // 0.11 from the prediction 0.23
  EXPECT_EQ(m.index, -1);
  EXPECT_EQ(m.verdict, ModeVerdict::jumped);
  EXPECT_FALSE(t.initialised());
}

}  // namespace
}  // namespace parakin::estimation
