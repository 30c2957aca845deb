// SPDX-License-Identifier: BSD-3-Clause
// 2-2-2 forward displacement (thesis 2.2.6, Table 2.4): every real assembly mode from the
// degree-16 eliminant (geometry/three_curves.hpp). Checked against an independent
// solver: Levenberg-Marquardt (newton_fdp) from hundreds of random starts must find no mode
// that fdp() missed, and every fdp() mode must satisfy the loop equations with the sensed
// joints untouched. Random designs with revolute and prismatic unsensed joints.

#include <gtest/gtest.h>

#include <random>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/model/builtin.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

/// The 27 patterns with one unsensed joint per branch.
std::vector<Sensed> patterns_222() {
  std::vector<Sensed> out;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        Sensed s = all_sensed();
        s[0][a] = s[1][b] = s[2][c] = false;
        out.push_back(s);
      }
  return out;
}

double point_distance(const Points& a, const Points& b) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

struct Checked {
  int modes = 0, newton_found = 0, newton_missed = 0, degenerate = 0;
};

/// fdp() on one configuration: the truth is a mode, every mode closes the loop, and every
/// mode a multi-start Newton finds is among them.
Checked check(const Model<double>& m, const Data<double>& d, const Configuration& cfg, const Sensed& s,
              std::mt19937& rng, int starts, const std::string& what) {
  Checked out;
  FdpResult<double> r;
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  fdp(m, d, cfg.q, s, r, opt);
  EXPECT_EQ(r.sensing_case, SensingCase::s222) << what;
  if (r.degenerate) {
    ++out.degenerate;  // a branch near its singularity: modes may merge, so no completeness check
    return out;
  }
  out.modes = int(r.solutions.size());
  EXPECT_LE(out.modes, 16) << what;
  bool truth = false;
  for (const FdpSolution<double>& sol : r.solutions) {
    truth = truth || point_distance(sol.points, cfg.p) < 1e-7 * d.length_scale;
    EXPECT_LT(sol.residual, 1e-9 * d.length_scale) << what;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (s[i][j]) {
          EXPECT_EQ(sol.joints[i][j], cfg.q[i][j]) << what;
        }
    const Points p = branch_ends(m, d, sol.joints);
    EXPECT_LT(point_distance(p, sol.points), 1e-9 * d.length_scale) << what;
  }
  EXPECT_TRUE(truth) << what << ": the true assembly is not among " << out.modes << " modes";

  NewtonOptions nopt;
  nopt.apply_limits = false;
  nopt.max_iterations = 60;
  std::vector<Points> found;
  for (int n = 0; n < starts; ++n) {
    Joints<double> q0 = cfg.q;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!s[i][j])
          q0[i][j] = m.branches[i].joints[j].type == JointType::revolute ? uniform(rng, -3.14159, 3.14159)
                                                                         : uniform(rng, -3.0, 3.0);
    FdpSolution<double> sol;
    if (!newton_fdp(m, d, q0, s, sol, nopt) || sol.residual > 1e-10 * d.length_scale) continue;
    bool seen = false;
    for (const Points& f : found) seen = seen || point_distance(f, sol.points) < 1e-6 * d.length_scale;
    if (seen) continue;
    found.push_back(sol.points);
    bool in_fdp = false;
    for (const FdpSolution<double>& mode : r.solutions)
      in_fdp = in_fdp || point_distance(mode.points, sol.points) < 1e-6 * d.length_scale;
    ++out.newton_found;
    if (!in_fdp) {
      ++out.newton_missed;
      ADD_FAILURE() << what << ": Newton found a mode fdp() missed (fdp has " << out.modes << ")";
    }
  }
  return out;
}

TEST(Fdp222, ThesisExampleEveryPatternAgainstMultiStartNewton) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  Configuration cfg;
  cfg.q = thesis_test_joints();
  cfg.p = branch_ends(m, d, cfg.q);
  std::mt19937 rng(222);
  int total = 0, newton = 0;
  for (const Sensed& s : patterns_222()) {
    const Checked c = check(m, d, cfg, s, rng, 300, unsensed_name(s));
    total += c.modes;
    newton += c.newton_found;
  }
  EXPECT_GE(total, 27 * 2);  // at least the true mode and, generically, a reflection of it
  std::printf("example, 27 patterns: %d modes in all, multi-start Newton found %d\n", total, newton);
}

// rsi-nominal, joints 2 and 3 of each branch sensed: eight modes, two of them 7e-5 rad apart
// in joint 1 of branch A, so that the eliminant has two roots that close together in its
// variable (the angle on A's circle) and its companion matrix gives them as a complex pair.
TEST(Fdp222, RsiNominalModesCloseInTheEliminantAreAllFound) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  Configuration cfg;
  const double sensed[3][2] = {{-1.5994722412002966, 2.1372582345417532},
                               {-2.563378560269099, 1.8349734882315394},
                               {-1.8269796676123993, 1.3801158416632129}};
  Sensed s = all_sensed();
  for (int i = 0; i < 3; ++i) {
    cfg.q[i] = Vec3(0, sensed[i][0], sensed[i][1]);
    s[i][0] = false;
  }
  FdpResult<double> r;
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  fdp(m, d, cfg.q, s, r, opt);
  ASSERT_EQ(r.status, FdpStatus::ok);
  EXPECT_EQ(r.solutions.size(), 8u);
  EXPECT_FALSE(r.degenerate);
  int close_in_a = 0;
  for (std::size_t a = 0; a < r.solutions.size(); ++a)
    for (std::size_t b = a + 1; b < r.solutions.size(); ++b)
      close_in_a += std::abs(wrap_angle(r.solutions[a].joints[0][0] - r.solutions[b].joints[0][0])) < 1e-4;
  EXPECT_EQ(close_in_a, 2);  // two such pairs
  // Each mode cfg.q of the first found, as the truth: every mode found by multi-start Newton is listed.
  cfg.q = r.solutions[0].joints;
  cfg.p = r.solutions[0].points;
  std::mt19937 rng(18);
  const Checked c = check(m, d, cfg, s, rng, 2000, "rsi-nominal 1-1-1");
  EXPECT_EQ(c.newton_found, 8);
  EXPECT_EQ(c.newton_missed, 0);
}

TEST(Fdp222, RandomDesignsWithRevoluteAndPrismaticUnsensedJoints) {
  std::mt19937 rng(2022);
  int designs = 0, degenerate = 0, max_modes[2] = {0, 0};
  for (int n = 0; n < 200; ++n) {
    const DesignSample ds = random_design_sample(rng);
    const Data<double> d(ds.model);
    const std::vector<Sensed> all = patterns_222();
    const Sensed s = all[std::uniform_int_distribution<int>(0, 26)(rng)];
    bool prismatic = false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        prismatic = prismatic || (!s[i][j] && ds.model.branches[i].joints[j].type == JointType::prismatic);
    const Checked c =
        check(ds.model, d, ds.config, s, rng, 200, "design " + std::to_string(n) + " " + unsensed_name(s));
    max_modes[prismatic] = std::max(max_modes[prismatic], c.modes);
    degenerate += c.degenerate;
    if (prismatic) {
      EXPECT_LE(c.modes, 12) << "design " << n;
    }
    ++designs;
  }
  std::printf("%d designs (%d flagged degenerate): most modes %d (revolute unsensed), %d (with a prismatic one)\n",
              designs, degenerate, max_modes[0], max_modes[1]);
  EXPECT_LE(degenerate, designs / 10);
}

}  // namespace
}  // namespace parakin
