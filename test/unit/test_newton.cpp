// SPDX-License-Identifier: BSD-3-Clause
// Iterative FDP (newton.hpp) in double: convergence from every sensing pattern with >= 6
// sensed joints, the analytic Jacobian against finite differences, refusal to report an
// unconverged or inconsistent iterate, and no heap allocation (float and ceres::Jet:
// test_newton_scalars.cpp).
#define EIGEN_RUNTIME_NO_MALLOC

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "support/newton_truth.hpp"

// A counting global operator new: every heap allocation of the process goes through it.
// (malloc-backed, so the matching deletes call free.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace parakin {
namespace {

using namespace test;

void expect_solution_is_truth(const Truth& t, const Sensed& s, const Joints<double>& start,
                              const FdpSolution<double>& sol) {
  EXPECT_LT((sol.pose.R - t.pose.R).norm(), 1e-9) << describe(s);
  EXPECT_LT((sol.pose.p - t.pose.p).norm(), 1e-9) << describe(s);
  EXPECT_LT(sol.residual, 1e-11) << describe(s);
  EXPECT_FALSE(sol.approximate) << describe(s);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((sol.points[i] - t.pose * t.model.branches[i].attachment_P).norm(), 1e-9) << describe(s);
    for (int j = 0; j < 3; ++j) {
      if (s[i][j]) {
        EXPECT_EQ(sol.joints[i][j], start[i][j]) << "sensed joints are measurements";
      } else {
        EXPECT_LT(std::abs(angle_diff(sol.joints[i][j], t.q[i][j])), 1e-9) << describe(s);
      }
    }
  }
}

// Local convergence to the true pose from every corner of a box of half-width
// delta = min(0.05 rad, 0.05 rad * sigma_min) about the truth. The box shrinks with sigma_min
// because the thesis pose lies near tangencies for many patterns: other exact assembly
// modes sit 0.003-0.15 rad away in joint space (e.g. 0.0031 rad for 0-1&3-0), and from a
// fixed 0.05 rad Newton may rightly land on one of them (see FromFiveHundredthsRad...).
void expect_converges_everywhere(const Truth& t) {
  const std::vector<Sensed> patterns = valid_patterns();
  ASSERT_EQ(patterns.size(), 127u);
  int full_box = 0;
  for (const Sensed& s : patterns) {
    const double delta = std::min(0.05, 0.05 * sigma_min(t, s));
    full_box += delta == 0.05;
    for (int signs = 0; signs < (1 << unknown_count(s)); ++signs) {
      const Joints<double> start = signed_start(t.q, s, signs, delta);
      FdpSolution<double> sol;
      NewtonSummary<double> summary;
      ASSERT_TRUE(newton_fdp(t.model, t.data, start, s, sol, {}, &summary))
          << describe(s) << " delta " << delta << " residual " << summary.residual << " step " << summary.step;
      expect_solution_is_truth(t, s, start, sol);
    }
  }
  EXPECT_GE(full_box, 20) << "patterns converging from the full 0.05 rad box";
}

// Table 2.6/2.7 test vector, all 127 sensing patterns.
TEST(Newton, ConvergesFromEveryPatternExampleModelTable27) { expect_converges_everywhere(example_truth()); }

TEST(Newton, ConvergesFromEveryPatternRsiModel) { expect_converges_everywhere(rsi_truth()); }

// From every corner of the fixed 0.05 rad box: the outcome is the truth, another exact
// assembly mode with the same measurements, or false; never an unconverged iterate.
TEST(Newton, FromFiveHundredthsRadEveryOutcomeIsExactOrRefused) {
  for (const Truth& t : {example_truth(), rsi_truth()}) {
    int truth = 0, other = 0, refused = 0;
    for (const Sensed& s : valid_patterns()) {
      for (int signs = 0; signs < (1 << unknown_count(s)); ++signs) {
        const Joints<double> start = signed_start(t.q, s, signs, 0.05);
        FdpSolution<double> sol;
        if (!newton_fdp(t.model, t.data, start, s, sol)) {
          ++refused;
          continue;
        }
        const bool is_truth = (sol.pose.p - t.pose.p).norm() < 1e-9 && (sol.pose.R - t.pose.R).norm() < 1e-9;
        (is_truth ? truth : other) += 1;
        EXPECT_LT(sol.residual, 1e-11) << describe(s);
        for (int i = 0; i < 3; ++i) {
          EXPECT_LT((branch_end(t.model, t.data, i, sol.joints[i]) - sol.points[i]).norm(), 1e-12);
          EXPECT_LT((sol.pose * t.model.branches[i].attachment_P - sol.points[i]).norm(), 1e-9);
          for (int j = 0; j < 3; ++j) {
            if (s[i][j]) {
              EXPECT_EQ(sol.joints[i][j], start[i][j]);
            }
          }
        }
      }
    }
    std::printf("[ info ] %s: from 0.05 rad: truth %d, other mode %d, refused %d\n", t.model.name.c_str(), truth, other,
                refused);
    EXPECT_GT(truth, 4 * (other + refused)) << "the truth should be the usual outcome";
  }
}

TEST(Newton, RsiTruthIsTheThesisPose) {
  const Truth t = rsi_truth();
  std::array<Vector3<double>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = branch_end(t.model, t.data, i, t.q[i]);
  const Pose<double> T = platform_from_points(t.data, p);
  EXPECT_LT((T.R - t.pose.R).norm(), 1e-12);
  EXPECT_LT((T.p - t.pose.p).norm(), 1e-12);
}

TEST(Newton, AnalyticJacobianEqualsFiniteDifferences) {
  for (const Model<double>& m : {example_model(), rsi_nominal_model()}) {
    const Data<double> d(m);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    int checked = 0;
    for (int mask = 0; mask < 512; ++mask) {
      const Sensed s = sensed_from_mask(mask);
      if (9 - (sensed_count(s, 0) + sensed_count(s, 1) + sensed_count(s, 2)) > 3) continue;
      Joints<double> q;
      for (auto& b : q) b = Vector3<double>(angle(rng), angle(rng), angle(rng));
      Vector3<double> e;
      Matrix3<double> J;
      const int n = edge_errors(m, d, s, q, e, J);
      const double h = 1e-6;
      int col = 0;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (s[i][j]) continue;
          Joints<double> qp = q, qm = q;
          qp[i][j] += h;
          qm[i][j] -= h;
          Vector3<double> ep, em;
          Matrix3<double> unused;
          edge_errors(m, d, s, qp, ep, unused);
          edge_errors(m, d, s, qm, em, unused);
          const Vector3<double> fd = (ep - em) / (2 * h);
          EXPECT_LT((J.col(col) - fd).norm(), 1e-7 * (1 + fd.norm())) << describe(s) << " column " << col;
          ++col;
        }
      }
      ASSERT_EQ(col, n);
      for (int c = n; c < 3; ++c) EXPECT_EQ(J.col(c).norm(), 0.0);
      ++checked;
    }
    EXPECT_EQ(checked, 130);
  }
}

TEST(Newton, ZeroUnknownsReturnsTheEdgeError) {
  const Truth t = example_truth();
  Joints<double> q = t.q;
  EXPECT_LT(refine_unsensed(t.model, t.data, all_sensed(), q, 20, 1e-12), 1e-9);
  q[0][1] += 0.1;
  const Joints<double> before = q;
  EXPECT_GT(refine_unsensed(t.model, t.data, all_sensed(), q, 20, 1e-12), 1e-3);
  EXPECT_EQ(q, before);
}

TEST(Newton, RefineUnsensedNeverIncreasesTheError) {
  const Truth t = example_truth();
  std::mt19937 rng(3);
  for (const Sensed& s : valid_patterns()) {
    Joints<double> q = perturbed_start(t.q, s, rng, 0.8);
    Vector3<double> e0;
    Matrix3<double> J;
    edge_errors(t.model, t.data, s, q, e0, J);
    const double r = refine_unsensed(t.model, t.data, s, q, 5, 1e-12);
    EXPECT_LE(r, std::sqrt(e0.squaredNorm() / 3) + 1e-15) << describe(s);
  }
}

// A fit from a shared evaluation of the start is the same fit, bit for bit.
TEST(Newton, RefineFromASharedEvaluationIsTheSameFit) {
  const Truth t = rsi_truth();
  std::mt19937 rng(5);
  for (const Sensed& s : valid_patterns()) {
    const Joints<double> start = perturbed_start(t.q, s, rng, 0.3);
    Evaluation<double> at_start;
    evaluate(t.model, t.data, start, at_start);
    Joints<double> a = start, b = start;
    const NewtonOptions options;
    const NewtonSummary<double> sa = refine_unsensed(t.model, t.data, s, a, options);
    const NewtonSummary<double> sb = refine_unsensed(t.model, t.data, s, b, options, at_start);
    EXPECT_EQ(a, b) << describe(s);
    EXPECT_EQ(sa.residual, sb.residual) << describe(s);
    EXPECT_EQ(sa.iterations, sb.iterations) << describe(s);
  }
}

// One unsensed joint (3-3-2) is fitted on its locus: against a reference root of the cost's
// derivative along that joint, bisected with the frame-product Jacobian (edge_errors), for
// noisy readings (5e-4 rad) from starts up to 0.05 rad off, every joint in turn. The fit
// stops where the cost no longer resolves a step: within 1e-8 rad of the root (2e-9 seen).
TEST(Newton, OneUnknownFitsTheMinimumOnItsLocus) {
  const Truth t = rsi_truth();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 5e-4);
  std::uniform_real_distribution<double> offset(-0.05, 0.05);
  int compared = 0;
  for (int unknown = 0; unknown < 9; ++unknown) {
    const Sensed s = sensed_from_mask(1 << unknown);
    const int bi = unknown / 3, bj = unknown % 3;
    for (int trial = 0; trial < 40; ++trial) {
      Joints<double> z = t.q;
      for (int k = 0; k < 9; ++k)
        if (k != unknown) z[k / 3][k % 3] += noise(rng);
      const auto slope = [&](double x) {
        Joints<double> q = z;
        q[bi][bj] = x;
        Vector3<double> e;
        Matrix3<double> J;
        edge_errors(t.model, t.data, s, q, e, J);
        return J.col(0).dot(e);
      };
      double lo = t.q[bi][bj] - 0.1, hi = t.q[bi][bj] + 0.1;
      if (!(slope(lo) < 0 && slope(hi) > 0)) continue;
      for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) (slope(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
      Joints<double> q = z;
      q[bi][bj] = t.q[bi][bj] + offset(rng);
      NewtonOptions o;
      o.max_iterations = 30;
      o.step_tolerance = 1e-13;
      const NewtonSummary<double> r = refine_unsensed(t.model, t.data, s, q, o);
      EXPECT_TRUE(r.step_converged) << describe(s);
      EXPECT_NEAR(q[bi][bj], 0.5 * (lo + hi), 1e-8) << describe(s) << " trial " << trial;
      Joints<double> at_ref = z;
      at_ref[bi][bj] = 0.5 * (lo + hi);
      Vector3<double> e;
      Matrix3<double> J;
      edge_errors(t.model, t.data, s, at_ref, e, J);
      EXPECT_NEAR(double(r.residual), std::sqrt(e.squaredNorm() / 3), 1e-12) << describe(s);
      ++compared;
    }
  }
  EXPECT_GE(compared, 300);
}

// give_up_residual: a 3-3-2 fit left with a large residual (a reading 0.2 rad off) stops
// within a few steps, unconverged and no worse than it started; a consistent one (1.5
// counts of noise) still converges to the same fit as without it.
TEST(Newton, GivesUpOnlyAFitThatStaysOff) {
  const Truth t = rsi_truth();
  const Sensed s332{{{true, true, true}, {true, true, true}, {true, true, false}}};
  NewtonOptions plain;
  plain.max_iterations = 30;
  plain.step_tolerance = 1e-14;
  NewtonOptions giving_up = plain;
  giving_up.give_up_residual = 0.02;

  Joints<double> off = t.q;
  off[0][1] += 0.2;
  Joints<double> a = off, b = off;
  const NewtonSummary<double> full = refine_unsensed(t.model, t.data, s332, a, plain);
  const NewtonSummary<double> early = refine_unsensed(t.model, t.data, s332, b, giving_up);
  ASSERT_GT(double(full.residual), 2 * giving_up.give_up_residual);
  EXPECT_FALSE(early.step_converged);
  EXPECT_LT(early.iterations, full.iterations);
  EXPECT_LE(early.iterations, 3);
  EXPECT_GT(double(early.residual), giving_up.give_up_residual);
  EXPECT_LT(double(early.residual), 1.01 * double(full.residual));

  Joints<double> noisy = t.q;
  noisy[0][1] += 0.0045;
  Joints<double> c = noisy, d = noisy;
  const NewtonSummary<double> sc = refine_unsensed(t.model, t.data, s332, c, plain);
  const NewtonSummary<double> sd = refine_unsensed(t.model, t.data, s332, d, giving_up);
  ASSERT_LT(double(sc.residual), giving_up.give_up_residual);
  EXPECT_TRUE(sd.step_converged);
  EXPECT_EQ(c, d);
}

// Far from the truth with only two iterations: never a (wrong) pose, out untouched.
TEST(Newton, FalseWhenCappedFarAway) {
  const Truth t = example_truth();
  std::mt19937 rng(11);
  NewtonOptions opt;
  opt.max_iterations = 2;
  for (const Sensed& s : valid_patterns()) {
    FdpSolution<double> sol;
    sol.residual = -1;
    const Joints<double> start = perturbed_start(t.q, s, rng, 1.0);
    if (start == t.q) continue;  // 3-3-3: nothing to solve
    EXPECT_FALSE(newton_fdp(t.model, t.data, start, s, sol, opt)) << describe(s);
    EXPECT_EQ(sol.residual, -1) << "out must be left unchanged";
  }
}

// From random far starts with the full budget: whenever it says true, the pose is an exact
// assembly with the measured joints (possibly another mode), never an unconverged iterate.
TEST(Newton, TrueOnlyForExactAssemblies) {
  const Truth t = example_truth();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  int converged = 0, total = 0;
  for (const Sensed& s : valid_patterns()) {
    for (int trial = 0; trial < 4; ++trial) {
      Joints<double> start = t.q;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (!s[i][j]) start[i][j] = angle(rng);
        }
      }
      FdpSolution<double> sol;
      ++total;
      if (!newton_fdp(t.model, t.data, start, s, sol)) continue;
      ++converged;
      for (int k = 0; k < 3; ++k) {
        const int a = k == 0 ? 1 : 0, b = k == 2 ? 1 : 2;
        EXPECT_NEAR((sol.points[a] - sol.points[b]).norm(), t.data.edge[k], 1e-9) << describe(s);
      }
      for (int i = 0; i < 3; ++i) {
        EXPECT_LT((branch_end(t.model, t.data, i, sol.joints[i]) - sol.points[i]).norm(), 1e-12);
        EXPECT_LT((sol.pose * t.model.branches[i].attachment_P - sol.points[i]).norm(), 1e-9);
      }
    }
  }
  EXPECT_GT(converged, total / 4) << "the iteration should usually find some assembly";
}

TEST(Newton, FalseOnInconsistentData) {
  const Truth t = example_truth();
  // 3-3-3 with one measurement off by 0.05 rad: the fixed points miss the platform.
  Joints<double> q = t.q;
  q[1][2] += 0.05;
  FdpSolution<double> sol;
  EXPECT_FALSE(newton_fdp(t.model, t.data, q, all_sensed(), sol));
  // 2-2-2 on a platform far larger than the reach: no assembly at all.
  Data<double> big = t.data;
  big.edge = Vector3<double>(40, 40, 40);
  const Sensed s222{{{true, true, false}, {true, false, true}, {false, true, true}}};
  EXPECT_FALSE(newton_fdp(t.model, big, t.q, s222, sol));
  // Non-finite measurement or invalid sensing.
  q = t.q;
  q[0][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(newton_fdp(t.model, t.data, q, s222, sol));
  const Sensed five{{{true, true, false}, {true, false, false}, {false, true, true}}};
  EXPECT_FALSE(newton_fdp(t.model, t.data, t.q, five, sol));
}

// Noisy redundant sensing (3-3-2): the least-squares fit is refused at the default
// residual tolerance and accepted, flagged approximate, with a noise-level tolerance.
TEST(Newton, NoisyRedundantSensingIsApproximate) {
  const Truth t = example_truth();
  Joints<double> q = t.q;
  q[0][1] += 0.0045;  // 1.5 counts (hand-controller.md section 2)
  const Sensed s332{{{true, true, true}, {true, true, true}, {true, true, false}}};
  FdpSolution<double> sol;
  EXPECT_FALSE(newton_fdp(t.model, t.data, q, s332, sol));
  NewtonOptions opt;
  opt.residual_tolerance = 0.05;
  ASSERT_TRUE(newton_fdp(t.model, t.data, q, s332, sol, opt));
  EXPECT_TRUE(sol.approximate);
  EXPECT_GT(sol.residual, 1e-4);
  EXPECT_LT((sol.pose.p - t.pose.p).norm(), 0.05);
}

TEST(Newton, JointLimitsRejectOrWrap) {
  const Truth t = rsi_truth();
  const Sensed s332{{{true, true, true}, {true, true, true}, {false, true, true}}};
  // Starting 2 pi away, the solution is moved back into the limits.
  Joints<double> start = t.q;
  start[2][0] += 2 * kPi + 0.01;
  FdpSolution<double> sol;
  ASSERT_TRUE(newton_fdp(t.model, t.data, start, s332, sol));
  EXPECT_NEAR(sol.joints[2][0], t.q[2][0], 1e-9);
  // A model whose limits exclude the solution refuses it, unless told to ignore limits.
  Model<double> tight = t.model;
  tight.branches[2].joints[0].upper = t.q[2][0] - 0.1;
  EXPECT_FALSE(newton_fdp(tight, t.data, t.q, s332, sol));
  NewtonOptions no_limits;
  no_limits.apply_limits = false;
  EXPECT_TRUE(newton_fdp(tight, t.data, t.q, s332, sol, no_limits));
}

// Cold start from a pose: from the true pose itself every pattern lands on the truth (the
// inverse solution nearest the measured joints is the true branch configuration).
TEST(Newton, FromPoseConvergesToTruth) {
  for (const Truth& t : {example_truth(), rsi_truth()}) {
    for (const Sensed& s : valid_patterns()) {
      Joints<double> measured = t.q;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (!s[i][j]) measured[i][j] = 0;  // unsensed entries are ignored when reachable
        }
      }
      FdpSolution<double> sol;
      NewtonSummary<double> summary;
      ASSERT_TRUE(newton_fdp_from_pose(t.model, t.data, measured, s, t.pose, sol, {}, &summary)) << describe(s);
      EXPECT_LE(summary.iterations, 2) << describe(s);
      expect_solution_is_truth(t, s, measured, sol);
    }
  }
}

// The RSI rest pose (hand-controller.md section 2) as the cold start for the thesis pose:
// whatever it returns is an exact assembly with the measured joints.
TEST(Newton, FromRestPoseIsExactOrRefused) {
  const Truth t = rsi_truth();
  Pose<double> rest;
  rest.p = Vector3<double>(0, 0, -2.666);
  int truth = 0;
  for (const Sensed& s : valid_patterns()) {
    FdpSolution<double> sol;
    if (!newton_fdp_from_pose(t.model, t.data, t.q, s, rest, sol)) continue;
    EXPECT_LT(sol.residual, 1e-11) << describe(s);
    truth += (sol.pose.p - t.pose.p).norm() < 1e-9;
  }
  std::printf("[ info ] rsi-nominal: cold from rest: truth for %d of 127 patterns\n", truth);
  EXPECT_GT(truth, 0);
}

TEST(Newton, AllocationCounterSeesAllocations) {
  const long before = g_allocations.load();
  void* p = ::operator new(16);  // a direct call: not elided like a new-expression may be
  ::operator delete(p);
  EXPECT_GT(g_allocations.load(), before);
}

TEST(Newton, NoHeapAllocation) {
  for (const Truth& t : {example_truth(), rsi_truth()}) {
    std::mt19937 rng(1);
    const std::vector<Sensed> patterns = valid_patterns();
    std::vector<Joints<double>> starts;
    for (const Sensed& s : patterns) starts.push_back(perturbed_start(t.q, s, rng, 0.05));
    Pose<double> rest;
    rest.p = Vector3<double>(0, 0, -2.666);
    FdpSolution<double> sol;
    int ok = 0;
    const long before = g_allocations.load();
    Eigen::internal::set_is_malloc_allowed(false);
    for (std::size_t k = 0; k < patterns.size(); ++k) {
      ok += newton_fdp(t.model, t.data, starts[k], patterns[k], sol);
      ok += newton_fdp_from_pose(t.model, t.data, starts[k], patterns[k], rest, sol);
      Joints<double> q = starts[k];
      refine_unsensed(t.model, t.data, patterns[k], q, 20, 1e-12);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(g_allocations.load(), before);
    EXPECT_GT(ok, int(patterns.size()));  // the calls did real work
  }
}

}  // namespace
}  // namespace parakin
