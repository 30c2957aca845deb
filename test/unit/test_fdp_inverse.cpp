// SPDX-License-Identifier: BSD-3-Clause
// Property suite of the branch inverse displacement (kinematics/inverse.hpp), thesis eqs.
// 2.8-2.10 and 5.2.1, checked against forward kinematics and an independent numeric
// inverse (Levenberg-Marquardt from a grid of starts, test/support/designs.hpp).

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/inverse.hpp"
#include "parakin/model/builtin.hpp"
#include "support/checks.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

/// Every closed-form solution reaches p and is inside the limits (if applied); the joints
/// that produced p, and every numeric solution, are among them. Error text, empty if fine.
std::string check_inverse(const Model<double>& m, const Data<double>& d, int i, const Vec3& q_true, bool limits,
                          const StaticVector<Vec3, 8>& sols) {
  std::string err;
  const Branch<double>& b = m.branches[i];
  const Vec3 p = branch_end(m, d, i, q_true);
  for (const Vec3& q : sols) {
    const double e = (branch_end(m, d, i, q) - p).norm();
    if (!(e < 1e-8)) err += " a solution misses p by " + std::to_string(e) + ";";
    for (int j = 0; j < 3; ++j)
      if (limits && !b.joints[j].within_limits(q[j], 1e-9)) err += " a solution is outside the limits;";
  }
  const auto among = [&](const Vec3& q) {
    for (const Vec3& x : sols)
      if (joint_distance(b, x, q) < 1e-6) return true;
    return false;
  };
  if (!among(q_true)) err += " the joints that produced p are missing;";
  for (const Vec3& q : numeric_branch_inverse(m, d, i, p, limits))
    if (!among(q)) err += " numeric solution " + format_vec(q) + " missing;";
  return err;
}

std::string text(const StaticVector<Vec3, 8>& sols) {
  std::string o;
  for (const Vec3& q : sols) o += "\n    got " + format_vec(q);
  return o;
}

// Thesis eqs. 2.8-2.10: up to four solutions (theta3 = +-acos, sigma = +-1) for the example.
TEST(BranchInverse, ExampleModelEq28To210) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  std::mt19937 rng(101);
  int failures = 0, four = 0;
  StaticVector<Vec3, 8> sols;
  for (int n = 0; n < 1000; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, example_box(), rng, c));
    for (int i = 0; i < 3; ++i) {
      branch_inverse(m, d, i, c.p[i], sols);
      const std::string err = check_inverse(m, d, i, c.q[i], false, sols);
      if (sols.size() > 4) ADD_FAILURE() << "more than four solutions" << text(sols);
      four += sols.size() == 4;
      if (!err.empty() && ++failures <= 5)
        ADD_FAILURE() << "branch " << i << " q " << format_vec(c.q[i]) << " p " << format_vec(c.p[i]) << ":" << err
                      << text(sols);
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(four, 1000);
}

// The thesis test vector: each branch's joints are among the solutions.
TEST(BranchInverse, ThesisTestVector) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  StaticVector<Vec3, 8> sols;
  for (int i = 0; i < 3; ++i) {
    branch_inverse(m, d, i, branch_end(m, d, i, q[i]), sols);
    EXPECT_EQ(check_inverse(m, d, i, q[i], false, sols), "") << "branch " << i << text(sols);
  }
}

// Thesis 5.2.1: inside the RSI device's joint limits the inverse displacement is unique.
TEST(BranchInverse, RsiModelUniqueWithinLimits) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  std::mt19937 rng(102);
  int failures = 0;
  StaticVector<Vec3, 8> sols;
  for (int n = 0; n < 1000; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, rsi_box(), rng, c));
    for (int i = 0; i < 3; ++i) {
      branch_inverse(m, d, i, c.p[i], sols);
      std::string err = check_inverse(m, d, i, c.q[i], true, sols);
      if (sols.size() != 1) err += " " + std::to_string(sols.size()) + " solutions;";
      if (!err.empty() && ++failures <= 5)
        ADD_FAILURE() << "branch " << i << " q " << format_vec(c.q[i]) << ":" << err << text(sols);
    }
  }
  EXPECT_EQ(failures, 0);
}

// Random designs (prismatic joints, Hayati beta, special axes, revolute limits).
TEST(BranchInverse, RandomDesigns) {
  std::mt19937 rng(103);
  int failures = 0;
  StaticVector<Vec3, 8> sols;
  for (int n = 0; n < 400; ++n) {
    DesignOptions opt;
    opt.revolute_limits = n % 2 == 1;
    const DesignSample ds = random_design_sample(rng, opt);
    const Data<double> d(ds.model);
    for (int i = 0; i < 3; ++i) {
      for (const bool limits : {true, false}) {
        branch_inverse(ds.model, d, i, ds.config.p[i], sols, limits);
        const std::string err = check_inverse(ds.model, d, i, ds.config.q[i], limits, sols);
        if (!err.empty() && ++failures <= 5)
          ADD_FAILURE() << "design " << n << " (seed 103) branch " << i << (limits ? " with" : " without")
                        << " limits, q " << format_vec(ds.config.q[i]) << ":" << err << text(sols) << "\n"
                        << dump_model(ds.model);
      }
    }
  }
  EXPECT_EQ(failures, 0);
}

// A point out of reach: no solution.
TEST(BranchInverse, UnreachablePoint) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  StaticVector<Vec3, 8> sols;
  branch_inverse(m, d, 0, Vec3(0, 30, 0), sols);
  EXPECT_TRUE(sols.empty()) << text(sols);
}

}  // namespace
}  // namespace parakin
