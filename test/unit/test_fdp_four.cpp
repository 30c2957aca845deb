// SPDX-License-Identifier: BSD-3-Clause
// Forward displacement of the 3-4 form (thesis 4.2, 7.2.1; kinematics/fdp_four.hpp) on
// random four-branch designs with revolute and prismatic unsensed joints:
//   2-2-2-2: every mode closes all four branches and meets at p_01; at most 8, at most 4
//            with both concurrent unsensed joints prismatic (4.2); the same set as the
//            modes common to the two views' 2-2-2 solutions (the degree-16 eliminant, an
//            independent method).
//   3-3-1-1: the same checks; the set equals the modes common to the two views' dense-scan
//            solutions (test/support/scan.hpp, independent of fdp()).
//   mirror designs: every locus symmetric about the plane y = 0 (circle axes in it, lines
//            normal to it), so each mode's mirror image is a mode too: exactly two (four
//            when branches 2 and 3 are parallel lines: a second symmetry).
// And fdp_four is real-time safe (no allocation).

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <random>

#include "parakin/kinematics/fdp_four.hpp"
#include "support/allocation_counter.hpp"
#include "support/designs.hpp"
#include "support/four_branch_designs.hpp"
#include "support/scan.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

/// Every mode is an assembly of all four branches with the sensed joints kept; the truth is
/// among them. Returns the number of modes.
int check_modes(const FourSample& s, const FourBranchData<double>& fd, const FourSensed& sensed,
                const FourBranchFdpResult<double>& r, const std::string& what) {
  const double scale = fd.length_scale;
  bool truth = false;
  for (const FourBranchSolution<double>& m : r.solutions) {
    truth = truth || distance4(m.points, s.p) < 1e-7 * scale;
    EXPECT_LT(m.residual, 1e-9 * scale) << what;
    EXPECT_LT(distance4(branch_ends(s.model, fd, m.joints), m.points), 1e-9 * scale) << what;
    EXPECT_LT((m.points[0] - m.points[1]).norm(), 1e-9 * scale) << what;
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((m.pose * s.model.branches[i].attachment_P - m.points[i]).norm(), 1e-8 * scale) << what;
      for (int j = 0; j < 3; ++j)
        if (sensed[i][j]) {
          EXPECT_EQ(m.joints[i][j], s.q[i][j]) << what;
        }
    }
  }
  EXPECT_TRUE(truth) << what << ": the true assembly is not among " << r.solutions.size() << " modes";
  return int(r.solutions.size());
}

/// The modes common to two three-branch mode lists (branch ends of view 0 and view 1).
template <class A, class B>
int common_modes(const A& view0, const B& view1, const std::vector<std::array<Vec3, 4>>& expected, double tol,
                 const std::string& what) {
  int n = 0;
  std::vector<std::array<Vec3, 4>> seen;
  for (const auto& a : view0)
    for (const auto& b : view1) {
      double d = 0;
      for (int i = 0; i < 3; ++i) d = std::max(d, (a.p_[i] - b.p_[i]).norm());
      if (d > tol) continue;
      const std::array<Vec3, 4> p{a.p_[0], b.p_[0], a.p_[1], a.p_[2]};
      bool dup = false;
      for (const auto& q : seen) dup = dup || distance4(p, q) < tol;
      if (dup) continue;
      seen.push_back(p);
      ++n;
      bool found = false;
      for (const auto& e : expected) found = found || distance4(e, p) < tol;
      EXPECT_TRUE(found) << what << ": a common mode of the two views that fdp_four missed";
    }
  return n;
}

struct Pts {
  Points p_;
};

/// The modes the two views' closed forms (fdp) have in common, each checked to be one of r's.
int modes_common_to_views(const FourSample& s, const FourBranchData<double>& fd, const FourSensed& sensed,
                          const FourBranchFdpResult<double>& r, const std::string& what,
                          const FdpOptions<double>& options = {}) {
  std::vector<Pts> v[2];
  for (int c = 0; c < 2; ++c) {
    FdpResult<double> rv;
    fdp(fd.views[c], fd.data[c], view_joints(s.q, c), view_sensed(sensed, c), rv, options);
    for (const auto& m : rv.solutions) v[c].push_back({m.points});
  }
  std::vector<std::array<Vec3, 4>> expected;
  for (const auto& m : r.solutions) expected.push_back(m.points);
  return common_modes(v[0], v[1], expected, 1e-6 * fd.length_scale, what);
}

TEST(FdpFour, Sensing2222RandomDesigns) {
  std::mt19937 rng(3434);
  int max_modes[2] = {0, 0}, designs = 0, degenerate = 0;
  for (int n = 0; n < 150; ++n) {
    const FourSample s = random_four(rng);
    const FourBranchData<double> fd(s.model);
    FourSensed sensed;
    for (int i = 0; i < 4; ++i) {
      sensed[i] = {true, true, true};
      sensed[i][std::uniform_int_distribution<int>(0, 2)(rng)] = false;
    }
    const std::string what = "design " + std::to_string(n);
    ASSERT_EQ(four_branch_method(sensed), FourBranchMethod::concurrent);
    FdpOptions<double> opt;
    opt.apply_joint_limits = false;
    FourBranchFdpResult<double> r;
    fdp_four(s.model, fd, s.q, sensed, r, opt);
    if (r.degenerate) {
      ++degenerate;
      continue;
    }
    ++designs;
    const int modes = check_modes(s, fd, sensed, r, what);
    bool both_prismatic = true;
    for (int c = 0; c < 2; ++c)
      for (int j = 0; j < 3; ++j)
        if (!sensed[c][j])
          both_prismatic = both_prismatic && s.model.branches[c].joints[j].type == JointType::prismatic;
    EXPECT_LE(modes, both_prismatic ? 4 : 8) << what;
    max_modes[both_prismatic] = std::max(max_modes[both_prismatic], modes);

    // Independent: the two views' 2-2-2 mode sets (eliminant), intersected.
    EXPECT_EQ(modes_common_to_views(s, fd, sensed, r, what, opt), modes) << what;
  }
  std::printf(
      "2-2-2-2: %d designs (%d degenerate): most modes %d (a revolute concurrent unsensed joint), %d (both "
      "prismatic)\n",
      designs, degenerate, max_modes[0], max_modes[1]);
  EXPECT_GE(designs, 120);
}

TEST(FdpFour, Sensing3311RandomDesignsAgainstDenseScan) {
  std::mt19937 rng(3311);
  int max_modes = 0, designs = 0;
  for (int n = 0; n < 40; ++n) {
    const FourSample s = random_four(rng);
    const FourBranchData<double> fd(s.model);
    FourSensed sensed{};
    for (int i = 0; i < 4; ++i) sensed[i] = {true, true, true};
    for (int c = 0; c < 2; ++c) {
      sensed[c] = {false, false, false};
      sensed[c][std::uniform_int_distribution<int>(0, 2)(rng)] = true;
    }
    const std::string what = "design " + std::to_string(n);
    ASSERT_EQ(four_branch_method(sensed), FourBranchMethod::two_views);
    // Joint limits on both sides: the scan covers exactly the limits' ranges.
    FourBranchFdpResult<double> r;
    fdp_four(s.model, fd, s.q, sensed, r);
    if (r.degenerate) continue;
    const int modes = check_modes(s, fd, sensed, r, what);
    max_modes = std::max(max_modes, modes);
    std::vector<Pts> v[2];
    bool separated = true;
    for (int c = 0; c < 2; ++c) {
      const ScanResult sr = scan_fdp(fd.views[c], fd.data[c], view_joints(s.q, c), view_sensed(sensed, c));
      separated = separated && sr.well_separated;
      for (const ScanMode& sm : sr.modes) v[c].push_back({sm.p});
    }
    if (!separated) continue;  // the scan may miss tangential roots there
    ++designs;
    std::vector<std::array<Vec3, 4>> expected;
    for (const auto& m : r.solutions) expected.push_back(m.points);
    EXPECT_EQ(common_modes(v[0], v[1], expected, 1e-4 * fd.length_scale, what), modes)
        << what << " (scan modes " << v[0].size() << ", " << v[1].size() << ")";
  }
  std::printf("3-3-1-1: %d designs checked against the scan; most modes %d\n", designs, max_modes);
  EXPECT_GE(designs, 10);
}

/// fdp_four with joint 1 of every branch unsensed finds `n` modes, each closing, and they
/// are the modes the two views' closed forms have in common.
void expect_design_modes(const FourSample& s, const char* label, int n) {
  const FourBranchData<double> fd(s.model);
  FourSensed sensed;
  for (int i = 0; i < 4; ++i) sensed[i] = {false, true, true};
  FourBranchFdpResult<double> r;
  fdp_four(s.model, fd, s.q, sensed, r);
  EXPECT_EQ(check_modes(s, fd, sensed, r, label), n);
  EXPECT_EQ(modes_common_to_views(s, fd, sensed, r, label), n);
}

TEST(FdpFour, RevoluteConcurrentDesignReachesEight) { expect_design_modes(revolute_eight_design(), "revolute 8", 8); }

TEST(FdpFour, PrismaticDesignReachesFour) { expect_design_modes(prismatic_four_design(), "prismatic 4", 4); }

/// fdp_four with 3-3-1-1 sensing finds `n` modes, each closing, and they are the modes the
/// two views' dense scans (test/support/scan.hpp, independent of fdp()) have in common.
void expect_3311_modes(const FourSample& s, const char* label, int n) {
  const FourBranchData<double> fd(s.model);
  const FourSensed sensed = sensing_3311();
  FourBranchFdpResult<double> r;
  fdp_four(s.model, fd, s.q, sensed, r);
  EXPECT_EQ(r.method, FourBranchMethod::two_views);
  EXPECT_FALSE(r.degenerate);
  EXPECT_EQ(check_modes(s, fd, sensed, r, label), n);
  std::vector<Pts> v[2];
  for (int c = 0; c < 2; ++c) {
    const ScanResult sr = scan_fdp(fd.views[c], fd.data[c], view_joints(s.q, c), view_sensed(sensed, c));
    EXPECT_TRUE(sr.well_separated) << label << ": " << sr.note;
    for (const ScanMode& sm : sr.modes) v[c].push_back({sm.p});
  }
  std::vector<std::array<Vec3, 4>> expected;
  for (const auto& m : r.solutions) expected.push_back(m.points);
  EXPECT_EQ(common_modes(v[0], v[1], expected, 1e-4 * fd.length_scale, label), n)
      << label << " (scan modes " << v[0].size() << ", " << v[1].size() << ")";
}

// The 3-3-1-1 bound of 7.2.1 (2), reached by symmetry; random designs have one mode.
TEST(FdpFour, Sensing3311MirrorDesignReachesTwo) { expect_3311_modes(mirror_3311_design(), "3-3-1-1 mirror", 2); }

// ... and exceeded: coaxial concurrent joint-1 axes give four 3-3-1-1 modes, on one sphere.
TEST(FdpFour, Sensing3311CoaxialDesignHasFour) {
  Vec3 O, u;
  const FourSample s = coaxial_3311_design(&O, &u);
  expect_3311_modes(s, "3-3-1-1 coaxial", 4);
  const FourBranchData<double> fd(s.model);
  FourBranchFdpResult<double> r;
  fdp_four(s.model, fd, s.q, sensing_3311(), r);
  double separation = 1e9;
  for (const FourBranchSolution<double>& m : r.solutions) {
    EXPECT_NEAR((m.points[0] - O).norm(), (s.p[0] - O).norm(), 1e-9);
    EXPECT_LT((m.points[2] - s.p[2]).norm() + (m.points[3] - s.p[3]).norm(), 1e-9);
    for (const FourBranchSolution<double>& k : r.solutions)
      if (&k != &m) separation = std::min(separation, (k.points[0] - m.points[0]).norm());
  }
  std::printf("3-3-1-1 coaxial: sphere radius %.4f in about O, smallest p_01 separation %.4f in\n", (s.p[0] - O).norm(),
              separation);
}

// The counting bound: a concurrent branch that repeats the other (same axes, links and sensed
// value) adds no information, and every mode of view 0 (3-3-1: circle against surface, up
// to 8) is a 3-3-1-1 mode. Degenerate as a design, it shows that only the views' own
// counts bound 3-3-1-1.
TEST(FdpFour, Sensing3311RepeatedBranchHasEveryModeOfTheView) {
  FourSample s = coaxial_3311_design();
  s.model.branches[1] = s.model.branches[0];
  s.model.branches[1].name = "D";
  s.q[1] = s.q[0];
  const FourBranchData<double> fd(s.model);
  FourBranchFdpResult<double> r;
  fdp_four(s.model, fd, s.q, sensing_3311(), r);
  FdpResult<double> view;
  fdp(fd.views[0], fd.data[0], view_joints(s.q, 0), view_sensed(sensing_3311(), 0), view);
  EXPECT_GE(view.solutions.size(), 4u);
  EXPECT_EQ(check_modes(s, fd, sensing_3311(), r, "repeated branch"), int(view.solutions.size()));
  std::printf("3-3-1-1 with a repeated concurrent branch: %d modes (view 0 alone: %d)\n", int(r.solutions.size()),
              int(view.solutions.size()));
}

TEST(FdpFour, MirrorDesignsHaveEachModesMirror) {
  for (bool prismatic : {false, true}) {
    const FourSample s = mirror_design(prismatic);
    const FourBranchData<double> fd(s.model);
    ASSERT_LT(distance4(s.p, {Vec3(0.4, 0.9, 0.2), Vec3(0.4, 0.9, 0.2), Vec3(2.3, 0.7, -0.3), Vec3(1.1, 1.1, 1.9)}),
              1e-12);
    FourSensed sensed;
    for (int i = 0; i < 4; ++i) sensed[i] = {false, true, true};
    FourBranchFdpResult<double> r;
    fdp_four(s.model, fd, s.q, sensed, r);
    const std::string what = prismatic ? "mirror, prismatic 2 and 3" : "mirror, revolute";
    // Prismatic: the lines of branches 2 and 3 are also symmetric about y = 0.9, the plane
    // through p_01 normal to them, which fixes p_01: that doubles the modes again.
    const int expected_modes = prismatic ? 4 : 2;
    EXPECT_EQ(check_modes(s, fd, sensed, r, what), expected_modes) << what;
    const Eigen::Vector3d flip(1, -1, 1);
    for (const FourBranchSolution<double>& m : r.solutions) {
      std::array<Vec3, 4> mirrored;
      for (int i = 0; i < 4; ++i) mirrored[i] = m.points[i].cwiseProduct(flip);
      bool found = false;
      for (const FourBranchSolution<double>& n : r.solutions) found = found || distance4(n.points, mirrored) < 1e-9;
      EXPECT_TRUE(found) << what << ": a mode's mirror image is missing";
    }
    EXPECT_EQ(modes_common_to_views(s, fd, sensed, r, what), expected_modes) << what;
  }
}

TEST(FdpFour, NoAllocationAndInvalidSensing) {
  std::mt19937 rng(44);
  const FourSample s = random_four(rng);
  const FourBranchData<double> fd(s.model);
  FourSensed sensed;
  for (int i = 0; i < 4; ++i) sensed[i] = {true, false, true};
  FourBranchFdpResult<double> r;
  const long n = allocations_in([&] {
    for (int k = 0; k < 5; ++k) fdp_four(s.model, fd, s.q, sensed, r);
  });
  EXPECT_EQ(n, 0);
  FourSensed bad = sensed;
  bad[2] = {false, false, false};
  fdp_four(s.model, fd, s.q, bad, r);
  EXPECT_EQ(r.status, FdpStatus::invalid_sensing);
  FourJoints<double> q = s.q;
  q[3][0] = std::nan("");
  fdp_four(s.model, fd, q, sensed, r);
  EXPECT_EQ(r.status, FdpStatus::invalid_input);
  char name[8];
  four_sensing_name(sensed, name);
  EXPECT_STREQ(name, "2-2-2-2");
}

}  // namespace
}  // namespace parakin
