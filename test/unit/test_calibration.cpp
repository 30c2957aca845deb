// SPDX-License-Identifier: BSD-3-Clause
// Kinematic calibration (thesis chapter 5): parameters by name, the templated
// residuals' derivatives, identifiability from the data, recovery of the thesis's
// identified devices (Tables 5.3/5.4, 5.6/5.7, 5.9/5.10) from simulated data, honest
// standard errors, held-out validation, convergence from far, and bad input.

#include <gtest/gtest.h>

#include <ceres/jet.h>
#include <Eigen/Geometry>

#include <cmath>
#include <iostream>

#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/model/builtin.hpp"

namespace parakin::calibration {
namespace {

Model<double> thesis_device(const std::string& level) {
  return load_model_file(std::string(PARAKIN_MODELS_DIR) + "/rsi-thesis-" + level + ".yaml");
}

/// Calibration-grade data: 20-sample averages of 0.7-count noise, quantised (D.3, 5.3.1).
sim::SensorOptions thesis_noise() {
  sim::SensorOptions so;
  so.noise_counts = 0.7;
  so.samples_averaged = 20;
  return so;
}

int count_free(const std::array<bool, parameter_count>& f) {
  int n = 0;
  for (bool b : f) n += b;
  return n;
}

TEST(CalibrationParameters, LevelsHaveTheThesisCounts) {  // 5.2: 29, 44, 59 free
  const Model<double> m = rsi_nominal_model();
  EXPECT_EQ(count_free(free_parameters(m, Level::original)), 29);
  EXPECT_EQ(count_free(free_parameters(m, Level::improved)), 44);
  EXPECT_EQ(count_free(free_parameters(m, Level::complete)), 59);
  EXPECT_FALSE(free_parameters(m, Level::complete)[find_parameter(m, "phi_A")]);
  // The thesis's other runs (Tables 5.3-5.10): 18 pots only, 11/26/41 geometry only, 56 without z_b.
  EXPECT_EQ(count_free(free_parameters(m, Level::original, "", "geometry")), 18);
  EXPECT_EQ(count_free(free_parameters(m, Level::original, "", "pots")), 11);
  EXPECT_EQ(count_free(free_parameters(m, Level::improved, "", "pots")), 26);
  EXPECT_EQ(count_free(free_parameters(m, Level::complete, "", "pots")), 41);
  EXPECT_EQ(count_free(free_parameters(m, Level::complete, "", "zb_*")), 56);
  EXPECT_EQ(count_free(free_parameters(m, Level::original, "zb_B, m_C")), 31);
}

TEST(CalibrationParameters, NamesMapOntoModelFields) {  // Table 5.1 / eq. 5.26
  Model<double> m = rsi_nominal_model();
  parameter(m, find_parameter(m, "h_B")) = 4.1;
  parameter(m, find_parameter(m, "k_C")) = 0.02;
  parameter(m, find_parameter(m, "l_A")) = -0.03;
  parameter(m, find_parameter(m, "beta1_A")) = 0.01;
  parameter(m, find_parameter(m, "offset_C3")) = -4.2;
  EXPECT_EQ(m.branches[1].centre_3.z(), 4.1);
  EXPECT_EQ(m.branches[2].joints[1].d, 0.02);
  EXPECT_EQ(m.branches[0].joints[2].d, -0.03);
  EXPECT_EQ(m.branches[0].joints[0].beta, 0.01);
  EXPECT_EQ(m.branches[2].sensors[2].offset, -4.2);
  for (int i = 0; i < parameter_count; ++i) EXPECT_EQ(find_parameter(m, parameter_name(m, i)), i);
  EXPECT_THROW(free_parameters(m, Level::improved, "bogus"), std::invalid_argument);
  EXPECT_THROW(free_parameters(m, Level::improved, "", "h_D"), std::invalid_argument);
}

TEST(CalibrationParameters, SolverCoordinatesRoundTrip) {
  const Model<double> truth = thesis_device("complete");
  const auto y = to_solver(truth, 2048);
  Model<double> m = rsi_nominal_model();
  apply_solver(y.data(), 2048, m);
  for (int i = 0; i < parameter_count; ++i) EXPECT_NEAR(parameter(m, i), parameter(truth, i), 1e-12) << i;
}

// The residuals differentiate (Jets) as their finite differences do, at a thesis device.
TEST(CalibrationResiduals, JetDerivativesMatchFiniteDifferences) {
  using Jet = ceres::Jet<double, solver_size>;
  const Model<double> truth = thesis_device("complete");
  const auto poses = pose_samples(truth, simulate_random_poses(truth, 3, thesis_noise(), 3));
  const std::vector<PoseSample> fixture = pose_samples(truth, simulate_fixture_poses(truth, thesis_noise(), 4));
  const auto y = to_solver(truth, 2048);
  std::array<Jet, solver_size> yj;
  for (int k = 0; k < solver_size; ++k) yj[k] = Jet(y[k], k);
  const DistanceResidual dist{truth, poses[1].counts, platform_edges(truth), 2048};
  const PoseResidual pose{truth, fixture[5].counts, fixture_pose(fixture[5].fixture), 2.0, 2048};
  Jet rd[3], rp[6];
  dist(yj.data(), rd);
  pose(yj.data(), rp);
  for (int k = 0; k < solver_size; ++k) {
    const double h = 1e-6;
    auto yp = y, ym = y;
    yp[k] += h;
    ym[k] -= h;
    double dp[3], dm[3], pp[6], pm[6];
    dist(yp.data(), dp);
    dist(ym.data(), dm);
    pose(yp.data(), pp);
    pose(ym.data(), pm);
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(rd[r].v[k], (dp[r] - dm[r]) / (2 * h), 1e-6 * (1 + std::abs(rd[r].v[k]))) << k;
    for (int r = 0; r < 6; ++r)
      EXPECT_NEAR(rp[r].v[k], (pp[r] - pm[r]) / (2 * h), 1e-6 * (1 + std::abs(rp[r].v[k]))) << k;
  }
}

TEST(CalibrationResiduals, ExactDataGiveZeroResiduals) {
  const Model<double> truth = thesis_device("complete");
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  const auto poses = pose_samples(truth, simulate_fixture_poses(truth, exact, 1));
  for (const auto& e : distance_errors(truth, poses, platform_edges(truth)))
    for (double x : e) EXPECT_LT(std::abs(x), 1e-9);
  for (const PoseSample& s : poses) {
    const PoseResidual r{truth, s.counts, fixture_pose(s.fixture), 1.0, 2048};
    double out[6];
    r(to_solver(truth, 2048).data(), out);
    for (double x : out) EXPECT_LT(std::abs(x), 1e-9);
  }
}

struct Recovery {
  Model<double> truth;
  std::vector<PoseSample> poses;
  Result result;
  std::array<EdgeStats, 3> floor;
};

Recovery recover(const std::string& level, int poses, std::uint64_t seed,
                 const Model<double>& start = rsi_nominal_model()) {
  Recovery rec;
  rec.truth = thesis_device(level);
  rec.poses = pose_samples(rec.truth, simulate_random_poses(rec.truth, poses, thesis_noise(), seed));
  Level l = Level::original;
  level_from_string(level, l);
  Options o;
  o.free = free_parameters(start, l);
  rec.result = calibrate(start, rec.poses, o);
  rec.floor = edge_stats(distance_errors(rec.truth, rec.poses, platform_edges(rec.truth)));
  return rec;
}

// Distance-only data leave the improved model's 44 parameters rank 36 (a rigid
// motion of the base: 5 with phi_A fixed; n against h and the joint-3 offset: 3).
TEST(CalibrationIdentifiability, ImprovedModelHasRank36OnDistances) {
  const Recovery rec = recover("improved", 100, 21);
  const Identifiability& id = rec.result.identifiability;
  EXPECT_EQ(rec.result.free_count, 44);
  EXPECT_EQ(id.rank, 36);
  EXPECT_EQ(id.not_identifiable.size(), 8u);
  EXPECT_LT(id.condition_number, 1000);
  EXPECT_GT(id.O4, 0);
  bool names_n = false;
  for (const std::string& s : id.not_identifiable) names_n = names_n || s.find("n_B") != std::string::npos;
  EXPECT_TRUE(names_n);
  // Gains are always determined; the joint-3 offset is not (it trades with n).
  EXPECT_FALSE(id.undetermined[find_parameter(rec.truth, "gain_A1")]);
  EXPECT_TRUE(id.undetermined[find_parameter(rec.truth, "offset_A3")]);
}

TEST(CalibrationIdentifiability, OriginalModelIsFullRank) {
  const Recovery rec = recover("original", 100, 22);
  EXPECT_EQ(rec.result.identifiability.rank, 29);
  EXPECT_TRUE(rec.result.identifiability.not_identifiable.empty());
}

/// Every determined parameter within 4 reported sigma of the truth and 85% within 2.5
/// sigma; the residual std at the noise floor within 10%.
void expect_recovered(const Recovery& rec) {
  const Result& r = rec.result;
  EXPECT_TRUE(r.converged) << r.message;
  int determined = 0, within = 0;
  for (int i = 0; i < parameter_count; ++i) {
    if (!r.free[i] || r.identifiability.undetermined[i]) continue;
    const double z = (r.values[i] - parameter(rec.truth, i)) / r.std_errors[i];
    EXPECT_LT(std::abs(z), 4.0) << parameter_name(rec.truth, i);
    ++determined;
    within += std::abs(z) < 2.5;
  }
  EXPECT_GT(determined, 0);
  EXPECT_GE(within, 0.85 * determined);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(r.after[k].std, 1.1 * rec.floor[k].std) << k;
    EXPECT_GT(r.after[k].std, 0.8 * rec.floor[k].std) << k;  // not overfitted below the noise
    EXPECT_GT(r.before[k].std, 2 * r.after[k].std) << k;
  }
}

TEST(CalibrationRecovery, OriginalModelTable5_3) { expect_recovered(recover("original", 150, 31)); }
TEST(CalibrationRecovery, ImprovedModelTable5_6) { expect_recovered(recover("improved", 150, 32)); }
TEST(CalibrationRecovery, CompleteModelTable5_9) { expect_recovered(recover("complete", 200, 33)); }

// Held-out poses: the calibrated model closes the loops on poses it never saw. Exact
// (noise-free) counts of new poses: the remaining error is the model's, well under the noise.
TEST(CalibrationRecovery, HeldOutPosesCloseTheLoops) {
  const Recovery rec = recover("complete", 150, 34);
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  const auto held_out = pose_samples(rec.truth, simulate_random_poses(rec.truth, 100, exact, 99));
  const auto after = edge_stats(distance_errors(rec.result.model, held_out, platform_edges(rec.truth)));
  const auto nominal = edge_stats(distance_errors(rsi_nominal_model(), held_out, platform_edges(rec.truth)));
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(after[k].std, 0.5 * rec.floor[k].std) << k;
    EXPECT_GT(nominal[k].std, 5 * after[k].std) << k;
  }
  // Gauge-free: the calibrated model puts every branch end where the true one does, up to
  // one rigid motion of the base (the undetermined directions), for counts it never saw.
  const Data<double> dt(rec.truth), de(rec.result.model);
  Eigen::Matrix3Xd pt(3, 3 * held_out.size()), pe(3, 3 * held_out.size());
  for (std::size_t n = 0; n < held_out.size(); ++n) {
    const auto a = branch_ends(rec.truth, dt, held_out[n].counts),
               b = branch_ends(rec.result.model, de, held_out[n].counts);
    for (int i = 0; i < 3; ++i) {
      pt.col(Eigen::Index(3 * n) + i) = a[i];
      pe.col(Eigen::Index(3 * n) + i) = b[i];
    }
  }
  const Eigen::Matrix4d T = Eigen::umeyama(pe, pt, false);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * pe).colwise() + T.topRightCorner<3, 1>();
  const double rms = std::sqrt((aligned - pt).colwise().squaredNorm().mean());
  const double rms_nominal = [&] {
    const Model<double> nominal = rsi_nominal_model();
    const Data<double> dn(nominal);
    Eigen::Matrix3Xd pn(3, pt.cols());
    for (std::size_t n = 0; n < held_out.size(); ++n) {
      const auto c = branch_ends(nominal, dn, held_out[n].counts);
      for (int i = 0; i < 3; ++i) pn.col(Eigen::Index(3 * n) + i) = c[i];
    }
    const Eigen::Matrix4d Tn = Eigen::umeyama(pn, pt, false);
    return std::sqrt(
        (((Tn.topLeftCorner<3, 3>() * pn).colwise() + Tn.topRightCorner<3, 1>()) - pt).colwise().squaredNorm().mean());
  }();
  std::cout << "branch ends vs truth after one rigid alignment (rms): calibrated " << rms << ", nominal " << rms_nominal
            << "\n";
  EXPECT_LT(rms, 1.5 * rec.floor[0].std) << rms;
  EXPECT_GT(rms_nominal, 8 * rms) << rms_nominal;
}

// Honest standard errors: over repeated simulations with fresh noise about 95% of the
// determined parameters fall within 2 reported sigma of the truth.
TEST(CalibrationRecovery, StandardErrorsAreHonest) {
  int total = 0, within = 0;
  for (std::uint64_t seed = 100; seed < 108; ++seed) {
    const Recovery rec = recover("original", 100, seed);
    for (int i = 0; i < parameter_count; ++i) {
      if (!rec.result.free[i]) continue;
      ++total;
      within += std::abs(rec.result.values[i] - parameter(rec.truth, i)) < 2 * rec.result.std_errors[i];
    }
  }
  const double fraction = double(within) / total;
  std::cout << "within 2 sigma: " << within << "/" << total << "\n";
  EXPECT_GT(fraction, 0.90) << within << "/" << total;
  EXPECT_LT(fraction, 0.99) << within << "/" << total;
}

// Convergence from far: gains 20% off about count 2048 and mid-span angles 0.2
// rad off. Converged = at the noise floor with the gains back within 1% (a collapsing gain
// also lowers the cost: the trivial null solution, thesis 1.3.3).
TEST(CalibrationConvergence, FromGains20PercentOff) {
  const Model<double> truth = thesis_device("improved");
  const auto poses = pose_samples(truth, simulate_random_poses(truth, 100, thesis_noise(), 41));
  const auto floor = edge_stats(distance_errors(truth, poses, platform_edges(truth)));
  sim::Random rng(42);
  int converged = 0;
  const int trials = 6;
  for (int t = 0; t < trials; ++t) {
    Model<double> start = rsi_nominal_model();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        Sensor<double>& s = start.branches[i].sensors[j];
        const Sensor<double>& ts = truth.branches[i].sensors[j];
        const double mid = ts.gain * 2048 + ts.offset + rng.uniform(-0.2, 0.2);
        s.gain = ts.gain * (rng.uniform() < 0.5 ? 0.8 : 1.2);
        s.offset = mid - s.gain * 2048;
      }
    Options o;
    o.free = free_parameters(start, Level::improved);
    const Result r = calibrate(start, poses, o);
    bool ok = r.converged;
    for (int k = 0; k < 3; ++k) ok = ok && r.after[k].std < 1.1 * floor[k].std;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        ok = ok && std::abs(r.model.branches[i].sensors[j].gain / truth.branches[i].sensors[j].gain - 1) < 0.01;
    converged += ok;
  }
  EXPECT_EQ(converged, trials);
}

TEST(CalibrationFixture, PoseObjectiveWithMountRecoversTheDevice) {  // eq. 5.6, Table 5.2
  const Model<double> truth = thesis_device("original");
  std::vector<PoseSample> poses = pose_samples(truth, simulate_fixture_poses(truth, thesis_noise(), 51));
  // A fixture mounted 0.01 rad and (0.02, -0.01, 0.03) in off: the logged poses are in the
  // fixture's frame, the device saw them in F0.
  Pose<double> T_0F;
  T_0F.R = rotation_from_rpy(Vector3<double>(0.01, 0, 0));
  T_0F.p = {0.02, -0.01, 0.03};
  const Data<double> data(truth);
  for (PoseSample& s : poses) {
    const Pose<double> T_FP = fixture_pose(s.fixture);
    const Pose<double> T_0P = T_0F * T_FP;
    Joints<double> q;
    ASSERT_TRUE(sim::joints_at_pose(truth, data, T_0P, q));
    std::array<double, device::max_channels> counts{};
    device::counts_from_joints(truth, q, counts);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s.counts[i][j] = counts[truth.branches[i].sensors[j].channel];
  }
  Options o;
  o.free = free_parameters(truth, Level::original);
  o.objective = Objective::both;
  o.fixture_mount = true;
  const Result r = calibrate(rsi_nominal_model(), poses, o);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.mount[2], 0.01, 1e-4);  // rz
  EXPECT_NEAR(r.mount[3], 0.02, 1e-3);
  for (int k = 0; k < 3; ++k) EXPECT_LT(r.after[k].std, 1e-4);
}

// 5.3.1: with the device's true geometry the regression recovers its pots from exact data.
TEST(CalibrationJointLevel, RegressionRecoversPotsFromFixturePoses) {
  const Model<double> truth = thesis_device("original");
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  const auto poses = pose_samples(truth, simulate_fixture_poses(truth, exact, 1));
  Model<double> guess = truth;
  for (auto& b : guess.branches)
    for (auto& s : b.sensors) s = {s.channel, s.gain * 1.1, s.offset + 0.1};
  const Model<double> fitted = joint_level_calibration(guess, poses);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(fitted.branches[i].sensors[j].gain, truth.branches[i].sensors[j].gain, 1e-9);
      EXPECT_NEAR(fitted.branches[i].sensors[j].offset, truth.branches[i].sensors[j].offset, 1e-6);
    }
  EXPECT_THROW(joint_level_calibration(guess, {}), CalibrationInputError);
}

// The capture workflow: a recording held still at 30 poses gives those 30 poses back
// (averaged to well under a count), a well-spread subset, and a set good enough to solve.
TEST(CalibrationCapture, StillPosesFromARecording) {
  const Model<double> truth = thesis_device("improved");
  sim::SensorOptions raw;
  raw.samples_averaged = 1;
  const auto frames = simulate_recording(truth, 30, 40, 25, raw, 71);
  ASSERT_EQ(frames.size(), 30u * 65u);
  const auto still = still_poses(truth, frames, 0.4, 4.0);  // 20 samples at 50 Hz
  ASSERT_EQ(still.size(), 30u);
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  const auto truth_poses = pose_samples(truth, simulate_random_poses(truth, 30, exact, 71));
  for (std::size_t k = 0; k < still.size(); ++k)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(still[k].counts[i][j], truth_poses[k].counts[i][j], 0.6);
  const auto spread = spread_poses(still, 20, 30.0);
  EXPECT_EQ(spread.size(), 20u);
  for (const auto& c : coverage(spread))
    for (double x : c) EXPECT_GT(x, 0.05);
  Options o;
  o.free = free_parameters(truth, Level::original);
  const Identifiability id = assess(rsi_nominal_model(), spread, o);
  EXPECT_EQ(id.rank, 29);
  EXPECT_LT(id.condition_number, 1000);
}

TEST(CalibrationBadInput, EachIsACalibrationError) {
  const Model<double> m = rsi_nominal_model();
  Options o;
  o.free = free_parameters(m, Level::improved);
  EXPECT_THROW(calibrate(m, {}, o), CalibrationError);
  const auto poses = pose_samples(m, simulate_random_poses(m, 14, thesis_noise(), 61));
  EXPECT_THROW(calibrate(m, poses, o), CalibrationError);  // 42 residuals for 44 parameters
  auto bad = pose_samples(m, simulate_random_poses(m, 30, thesis_noise(), 62));
  bad[7].counts[1][2] = std::nan("");
  try {
    calibrate(m, bad, o);
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("ch23"), std::string::npos) << e.what();
  }
  o.objective = Objective::fixture;
  EXPECT_THROW(calibrate(m, poses, o), CalibrationError);  // no fixture poses
}

}  // namespace
}  // namespace parakin::calibration
