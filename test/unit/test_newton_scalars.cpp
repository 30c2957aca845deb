// SPDX-License-Identifier: BSD-3-Clause
// Iterative FDP (newton.hpp) in other scalar types: float converges from every sensing
// pattern, and ceres::Jet derivatives through the iteration equal finite differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "support/newton_truth.hpp"

#if __has_include(<ceres/jet.h>)
#include <ceres/jet.h>
#define PARAKIN_TEST_HAS_JET 1
#endif

namespace parakin {
namespace {

using namespace test;

TEST(Newton, FloatConvergesFromEveryPattern) {
  const Truth t = example_truth();
  const Model<float> m = t.model.cast<float>();
  const Data<float> d(m);
  for (const Sensed& s : valid_patterns()) {
    const double delta = std::min(0.05, 0.05 * sigma_min(t, s));
    for (int signs = 0; signs < (1 << unknown_count(s)); ++signs) {
      const Joints<double> start = signed_start(t.q, s, signs, delta);
      Joints<float> startf;
      for (int i = 0; i < 3; ++i) startf[i] = start[i].cast<float>();
      FdpSolution<float> sol;
      NewtonSummary<float> summary;
      ASSERT_TRUE(newton_fdp(m, d, startf, s, sol, {}, &summary))
          << describe(s) << " residual " << summary.residual << " step " << summary.step;
      // float joint readings carry ~1e-7 rad; near tangencies that is amplified by 1/sigma.
      const double tol = 1e-5 / std::min(1.0, sigma_min(t, s));
      EXPECT_LT((sol.pose.R.cast<double>() - t.pose.R).norm(), tol) << describe(s);
      EXPECT_LT((sol.pose.p.cast<double>() - t.pose.p).norm(), tol) << describe(s);
      Joints<float> q = startf;
      EXPECT_LT(refine_unsensed(m, d, s, q, 20, 1e-6), 1e-4f);
    }
  }
}

#ifdef PARAKIN_TEST_HAS_JET
// Derivatives through the iteration equal the implicit-function derivative (central
// differences of the double solver) for the 2-2-2 case, which has no closed form.
TEST(Newton, JetDerivativeOfPoseMatchesFiniteDifferences) {
  using Jet = ceres::Jet<double, 1>;
  const Truth t = example_truth();
  const Model<Jet> m = t.model.cast<Jet>();
  const Data<Jet> d(m);
  const Sensed s222{{{true, true, false}, {true, false, true}, {false, true, true}}};
  Joints<Jet> q;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) q[i][j] = Jet(t.q[i][j] + (s222[i][j] ? 0.0 : 0.03));
  }
  q[1][0].v[0] = 1;  // d / d(sensed joint 1 of branch 2)
  FdpSolution<Jet> sol;
  ASSERT_TRUE(newton_fdp(m, d, q, s222, sol));
  const double h = 1e-6;
  FdpSolution<double> sp, sm;
  Joints<double> qp = t.q, qm = t.q;
  qp[1][0] += h;
  qm[1][0] -= h;
  ASSERT_TRUE(newton_fdp(t.model, t.data, qp, s222, sp));
  ASSERT_TRUE(newton_fdp(t.model, t.data, qm, s222, sm));
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(sol.pose.p[r].a, t.pose.p[r], 1e-9);
    EXPECT_NEAR(sol.pose.p[r].v[0], (sp.pose.p[r] - sm.pose.p[r]) / (2 * h), 1e-6);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(sol.pose.R(r, c).v[0], (sp.pose.R(r, c) - sm.pose.R(r, c)) / (2 * h), 1e-6);
    }
  }
  EXPECT_TRUE(std::isfinite(sol.residual.v[0]));
}
#endif

}  // namespace
}  // namespace parakin
