// SPDX-License-Identifier: BSD-3-Clause
// The parity test and the maximum-likelihood pose (fault/parity.hpp, fault/chi_square.hpp):
// analytic loop-closure Jacobians against finite differences, the chi-square law of the
// statistic under noise, the w-test identity, and the pose against the Cramer-Rao bound.

#include <gtest/gtest.h>

#include "parakin/fault/chi_square.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/device.hpp"

namespace parakin::fault {
namespace {

Vector9<double> rsi_variance(const Model<double>& m, double counts) {
  Vector9<double> v;
  for (int k = 0; k < joint_count; ++k) v[k] = square(counts * m.branches[k / 3].sensors[k % 3].gain);
  return v;
}

TEST(ChiSquare, QuantilesOfTheTables) {
  EXPECT_NEAR(chi_square_threshold(0.05, 1), 3.8415, 1e-4);
  EXPECT_NEAR(chi_square_threshold(0.05, 2), 5.9915, 1e-4);
  EXPECT_NEAR(chi_square_threshold(0.05, 3), 7.8147, 1e-4);
  EXPECT_NEAR(chi_square_threshold(0.001, 3), 16.266, 1e-3);
  for (int dof = 1; dof <= 3; ++dof)
    for (double p : {1e-2, 1e-5, 1e-7, 1e-9})
      EXPECT_NEAR(chi_square_tail(chi_square_threshold(p, dof), dof) / p, 1, 1e-8);
}

TEST(Parity, ClosureJacobianEqualsFiniteDifferences) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  sim::Random rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    Pose<double> T;
    Joints<double> q;
    ASSERT_TRUE(sim::random_reachable_pose(m, d, sim::rsi_workspace(), rng, T, q));
    Closure<double> c;
    evaluate_closure(m, d, q, c);
    EXPECT_LT(c.e.norm(), 1e-9);  // an assembly closes
    for (int k = 0; k < joint_count; ++k) {
      const double h = 1e-6;
      Joints<double> qp = q, qm = q;
      qp[k / 3][k % 3] += h;
      qm[k / 3][k % 3] -= h;
      Closure<double> cp, cm;
      evaluate_closure(m, d, qp, cp);
      evaluate_closure(m, d, qm, cm);
      EXPECT_LT(((cp.e - cm.e) / (2 * h) - c.J_e_q.col(k)).norm(), 1e-6) << "joint " << k;
      const Vector3<double> dp = (cp.p[k / 3] - cm.p[k / 3]) / (2 * h);
      EXPECT_LT((dp - c.J_p_q[k / 3].col(k % 3)).norm(), 1e-6);
    }
  }
}

TEST(Parity, StatisticIsChiSquareThreeUnderNoise) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  const Vector9<double> var = rsi_variance(m, 0.7);
  sim::Random rng(5);
  Pose<double> T;
  Joints<double> q;
  ASSERT_TRUE(sim::random_reachable_pose(m, d, sim::rsi_workspace(), rng, T, q));
  const int n = 20000;
  double sum = 0;
  int over_1pc = 0;
  for (int s = 0; s < n; ++s) {
    Joints<double> z = q;
    for (int k = 0; k < joint_count; ++k) z[k / 3][k % 3] += std::sqrt(var[k]) * rng.normal();
    Closure<double> c;
    Parity<double> p;
    evaluate_closure(m, d, z, c);
    parity(c, Vector9<double>::Zero().eval(), var, 0.0, 0, p);
    ASSERT_TRUE(p.valid);
    EXPECT_EQ(p.dof, 3);
    sum += p.statistic;
    over_1pc += p.statistic > chi_square_threshold(0.01, 3);
  }
  EXPECT_NEAR(sum / n, 3.0, 4 * std::sqrt(6.0 / n));  // mean 3, variance 6
  EXPECT_NEAR(over_1pc, 0.01 * n, 4 * std::sqrt(0.01 * n));
}

TEST(Parity, FreeingAReadingRemovesItsWTest) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  const Vector9<double> var = rsi_variance(m, 0.7);
  sim::Random rng(8);
  for (int trial = 0; trial < 10; ++trial) {
    Pose<double> T;
    Joints<double> q;
    ASSERT_TRUE(sim::random_reachable_pose(m, d, sim::rsi_workspace(), rng, T, q));
    Closure<double> c;
    evaluate_closure(m, d, q, c);
    Vector9<double> offset;
    for (int k = 0; k < joint_count; ++k) offset[k] = 3 * std::sqrt(var[k]) * rng.normal();
    Parity<double> all;
    parity(c, offset, var, 0.0, 0, all);
    for (int k = 0; k < joint_count; ++k) {
      Vector9<double> o = offset;
      o[k] = 0;  // a free reading has no measurement
      Parity<double> without;
      parity(c, o, var, 0.0, bit(k), without);
      EXPECT_EQ(without.dof, 2);
      EXPECT_NEAR(all.statistic - without.statistic, all.w2(k), 1e-7 * (1 + all.statistic));
    }
  }
}

// The maximum-likelihood pose from nine readings reaches the Cramer-Rao bound (within 10%)
// and beats the thesis's 3-3-3 construction (eqs. 2.1-2.4 on the raw branch ends).
TEST(MonitorPose, NineReadingPoseAtTheCramerRaoBound) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  sim::Random rng(12);
  MonitorOptions options;
  options.quantised = false;
  options.checks.frozen_samples = 0;
  for (int trial = 0; trial < 3; ++trial) {
    Pose<double> T;
    Joints<double> q;
    ASSERT_TRUE(sim::random_reachable_pose(m, d, sim::rsi_workspace(), rng, T, q));
    Monitor<double> monitor(m, options);
    const Vector9<double> var = monitor.variance();
    const int n = 4000;
    double ml2 = 0, plain2 = 0, bound = 0;
    for (int s = 0; s < n; ++s) {
      Joints<double> z = q;
      for (int k = 0; k < joint_count; ++k) z[k / 3][k % 3] += std::sqrt(var[k]) * rng.normal();
      const MonitorStatus<double>& st = monitor.update(z, all_sensed());
      ASSERT_TRUE(st.pose_valid && st.covariance_valid);
      ml2 += (st.T_0P.p - T.p).squaredNorm();
      bound += st.covariance.topLeftCorner<3, 3>().trace();
      std::array<Vector3<double>, 3> p;
      for (int i = 0; i < 3; ++i) p[i] = branch_end(m, d, i, z[i]);
      plain2 += (platform_from_points(d, p).p - T.p).squaredNorm();
    }
    EXPECT_NEAR(ml2 / bound, 1.0, 0.1) << "trial " << trial;
    EXPECT_LT(ml2, plain2);
  }
}

// Each branch's three signatures lie in the plane of its two edges; joints 1 and 2 (parallel
// axes z) become indistinguishable (rho^2 = 1) exactly where the platform plane contains z:
// the Binet-Cauchy determinant of the two signatures is ((p - o_1) x (p - o_2)) . z times
// z . n (thesis 6.3.1). Level platform: n vertical, every branch's z horizontal.
TEST(Parity, JointsOneAndTwoAlikeWhereThePlatformPlaneContainsTheirAxis) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  const Vector9<double> var = rsi_variance(m, 0.7);
  const auto rho2 = [&](const Pose<double>& T, int i) {
    Joints<double> q;
    EXPECT_TRUE(sim::joints_at_pose(m, d, T, q));
    Closure<double> c;
    evaluate_closure(m, d, q, c);
    Parity<double> p;
    parity(c, Vector9<double>::Zero(), var, 0.0, 0, p);
    EXPECT_NEAR(c.J_e_q.col(3 * i)[i], 0, 1e-12);  // the edge opposite branch i does not see it
    const Eigen::Matrix<double, 9, 9> I = c.J_e_q.transpose() * p.M * c.J_e_q;
    return square(I(3 * i, 3 * i + 1)) / (I(3 * i, 3 * i) * I(3 * i + 1, 3 * i + 1));
  };
  for (const auto& offset : {Vector3<double>(0, 0, 0), Vector3<double>(0.8, -0.5, 0.4)})
    for (double yaw : {0.0, 0.4}) {
      const Pose<double> level{rot_z(yaw), sim::rsi_rest_pose().p + offset};
      for (int i = 0; i < 3; ++i) EXPECT_GT(rho2(level, i), 1 - 1e-9) << i;
      const Pose<double> tilted{rot_x(0.3) * rot_y(-0.2) * rot_z(yaw), level.p};
      for (int i = 0; i < 3; ++i) EXPECT_LT(rho2(tilted, i), 0.99) << i;
    }
}

// The model-error term of the pose covariance: isotropic independent errors on the three
// branch ends, through the platform fit, against Monte Carlo.
TEST(Parity, BranchEndCovarianceMatchesMonteCarlo) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  const Pose<double> T{rot_x(0.2) * rot_z(0.5), Vector3<double>(0.3, -0.2, -2.5)};
  std::array<Vector3<double>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = T * m.branches[i].attachment_P;
  Matrix6<double> P = Matrix6<double>::Zero();
  const double sigma = 0.01;
  ASSERT_TRUE(add_branch_end_covariance(p, T.p, sigma * sigma, P));
  sim::Random rng(9);
  Eigen::Matrix3d position = Eigen::Matrix3d::Zero();
  const int n = 20000;
  for (int t = 0; t < n; ++t) {
    std::array<Vector3<double>, 3> pe = p;
    for (auto& x : pe) x += sigma * Vector3<double>(rng.normal(), rng.normal(), rng.normal());
    const Vector3<double> e = platform_from_points(d, pe).p - T.p;
    position += e * e.transpose() / n;
  }
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(position(r, r) / P(r, r), 1, 0.05) << r;
}
}  // namespace
}  // namespace parakin::fault
