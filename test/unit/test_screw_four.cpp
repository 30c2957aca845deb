// The wrench system of the 3-4 form (thesis 4.3, Table 4.1; screw/four_branch_wrenches.hpp)
// on random four-branch designs: with 2-2-2-2 actuation, eight zero-pitch wrenches, each
// through its branch end and reciprocal to its branch's unactuated joint screws; it
// contains the three-branch system of view 0 (so its order is at least that one's); the
// unconstrained twists of analyse() are reciprocal to every wrench; no allocation. The case
// classifier on constructed eight-line systems of the 3-4 form (thesis 4.3: Cases 3c, 3d,
// 4b, 4d, 5a, 5b) and a short survey of the 3-4 form built from the thesis example.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "parakin/model/builtin.hpp"
#include "parakin/screw/cases.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/screw.hpp"
#include "parakin/screw/survey.hpp"
#include "support/allocation_counter.hpp"
#include "support/four_branch_designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

TEST(FourBranchWrenches, Actuation2222RandomDesigns) {
  std::mt19937 rng(4141);
  int full_rank = 0, lifted = 0;
  for (int n = 0; n < 100; ++n) {
    const FourSample s = random_four(rng);
    const FourBranchData<double> fd(s.model);
    FourActuated act;
    for (int i = 0; i < 4; ++i) {
      act[i] = {true, true, true};
      act[i][std::uniform_int_distribution<int>(0, 2)(rng)] = false;
    }
    WrenchSystem<double, 4> ws;
    wrench_system(s.model, fd, s.q, act, ws);
    WrenchAnalysis<double> a;
    analyse(ws, a);
    int actuated_lines = 0;
    for (int c = 0; c < ws.count; ++c) {
      const WrenchLabel& l = ws.labels[c];
      ASSERT_GE(l.branch, 0);
      const Screw<double> W = ws.lines.col(c);
      const BranchScrews<double>& b = ws.branches[l.branch];
      EXPECT_LT((W.tail<3>() - b.p.cross(W.head<3>())).norm(), 1e-9);  // through the branch end
      if (l.kind != WrenchKind::actuated) continue;
      ++actuated_lines;
      for (int j = 0; j < 3; ++j)
        if (!act[l.branch][j]) EXPECT_NEAR(reciprocal_product(W, b.joint[j]), 0, 1e-9);
      for (int j = 3; j < 6; ++j) EXPECT_NEAR(reciprocal_product(W, b.joint[j]), 0, 1e-9);  // spherical joint
    }
    EXPECT_EQ(ws.count, 8) << "design " << n;
    EXPECT_LE(actuated_lines, 8);
    for (const Screw<double>& t : a.twists)
      for (int c = 0; c < ws.count; ++c) EXPECT_NEAR(reciprocal_product(Screw<double>(ws.lines.col(c)), t), 0, 1e-6);
    // View 0 (branches 0, 2, 3) alone: the three-branch 2-2-2 system is part of this one.
    WrenchSystem<double> v;
    wrench_system(fd.views[0], fd.data[0], view_joints(s.q, 0), view_sensed(act, 0), v);
    WrenchAnalysis<double> va;
    analyse(v, va);
    EXPECT_GE(a.rank, va.rank);
    for (int c = 0; c < v.count; ++c) {
      bool found = false;
      for (int k = 0; k < ws.count; ++k) found = found || (v.lines.col(c) - ws.lines.col(k)).norm() < 1e-12;
      EXPECT_TRUE(found);
    }
    full_rank += a.rank == 6;
    lifted += a.index > va.index;
  }
  std::printf("3-4 form, 2-2-2-2 actuation: %d of 100 configurations full rank; the fourth branch raised the index of "
              "view 0 in %d\n",
              full_rank, lifted);
  EXPECT_GE(full_rank, 95);
}

TEST(FourBranchWrenches, NoAllocation) {
  std::mt19937 rng(5);
  const FourSample s = random_four(rng);
  const FourBranchData<double> fd(s.model);
  FourActuated act;
  for (int i = 0; i < 4; ++i) act[i] = {true, false, true};
  WrenchSystem<double, 4> ws;
  double index = 0;
  const long n = allocations_in([&] { index = conditioning_index(s.model, fd, s.q, act, ws); });
  EXPECT_EQ(n, 0);
  EXPECT_GT(index, 0);
  EXPECT_LE(index, 1);
}

/// Ends of a 3-4 platform in z = 0: branches 0 and 1 at p_01, branches 2 and 3 at p_2, p_3.
const std::array<Vec3, 4> kEnds4 = {Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(-0.5, std::sqrt(3.0) / 2, 0),
                                    Vec3(-0.5, -std::sqrt(3.0) / 2, 0)};

/// A 3-4 wrench system of lines through the branch ends: dirs[i] are the directions at end i.
WrenchSystem<double, 4> lines4(const std::array<std::vector<Vec3>, 4>& dirs) {
  WrenchSystem<double, 4> ws;
  ws.centre = (kEnds4[0] + kEnds4[1] + kEnds4[2] + kEnds4[3]) / 4;
  ws.length = 1;
  for (int i = 0; i < 4; ++i) {
    ws.branches[i].p = kEnds4[i];
    for (const Vec3& d : dirs[i]) {
      ws.lines.col(ws.count) = line_screw(kEnds4[i], Vec3(d.normalized()));
      ws.labels[ws.count] = {std::int8_t(i), -1, WrenchKind::actuated};
      ++ws.count;
    }
  }
  return ws;
}

std::set<std::string> cases4(const WrenchSystem<double, 4>& ws, bool thesis = false) {
  StaticVector<CaseReport, 16> out;
  (thesis ? classify_thesis<double, 4> : classify_uncertainty<double, 4>)(ws, out, 1e-9);
  std::set<std::string> names;
  for (const CaseReport& c : out) names.insert(to_string(c.kind));
  return names;
}

int rank4(const WrenchSystem<double, 4>& ws) {
  detail::LineSet s;
  detail::fill_line_set(ws, s);
  return detail::rank_of(s, (1u << s.n) - 1, 1e-9);
}

const Vec3 kG1(0.3, 0.5, 1.0), kG2(-0.7, 0.2, 0.6), kG3(0.1, -0.9, 0.4), kG4(0.8, 0.3, -0.5), kG5(-0.2, 0.6, 0.9);

TEST(FourBranchCases, GenericEightLinesHaveOrderSix) {
  const WrenchSystem<double, 4> ws = lines4({{{kG1, kG2}, {kG3, kG4}, {kG5, Vec3(1, 1, 1)}, {kG2, kG3}}});
  EXPECT_EQ(rank4(ws), 6);
  EXPECT_TRUE(cases4(ws).empty());
}

TEST(FourBranchCases, Case3cSixLinesThroughTheConcurrentEnd) {
  // 4.3 Case 3c: one wrench of each of branches 2 and 3 through the bundle centre p_01.
  const WrenchSystem<double, 4> ws =
      lines4({{{kG1, kG2}, {kG3, kG4}, {kEnds4[0] - kEnds4[2], kG5}, {kEnds4[0] - kEnds4[3], kG2}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), (std::set<std::string>{"3c", "5b"}));
  EXPECT_EQ(cases4(ws, true), std::set<std::string>{"3c"});
}

TEST(FourBranchCases, Case3dSixCoplanarLines) {
  // 4.3 Case 3d: six coplanar wrenches (the four of the concurrent branches and both of
  // branch 2 in a plane through p_01 and p_2, not p_3); branch 3's lines meet the plane in two
  // points, and the line through them is the unconstrained twist (5b).
  const Vec3 e = kEnds4[2] - kEnds4[0], t(0.3, 0.2, 1.0);
  const WrenchSystem<double, 4> ws =
      lines4({{{t, e + t}, {e - 0.4 * t, e + 2.0 * t}, {t - 0.2 * e, t + 0.6 * e}, {kG1, kG2}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws, true), std::set<std::string>{"3d"});
}

TEST(FourBranchCases, Case4dPlaneOfBranch2ThroughTheConcurrentEnd) {
  // 4.3 Case 4d: the plane of branch 2's wrenches passes through p_01, one wrench of branch
  // 3 passes through p_01: seven lines in a plane or through a point of it.
  const Vec3 e = kEnds4[0] - kEnds4[2], t(0.3, 0.2, 1.0);
  const WrenchSystem<double, 4> ws =
      lines4({{{kG1, kG2}, {kG3, kG4}, {e + t, e - 2.0 * t}, {kEnds4[0] - kEnds4[3], kG5}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws, true), std::set<std::string>{"4d"});
}

TEST(FourBranchCases, Case4bSevenLinesMeetTwoSkewLines) {
  // 4.3 Case 4b sub-case (2): the concurrent branches' wrenches coplanar; d1 = p_01 p_2,
  // d2 a line skew to it in the plane of those wrenches; branch 2's lines meet d2, one line of
  // branch 3 meets d1 and d2.
  const Vec3 a(0.2, -0.3, 1.5), u(0.4, 1.0, 0.2);  // d2 = a + t u
  const Vec3 p0 = kEnds4[0], p2 = kEnds4[2], p3 = kEnds4[3];
  const Vec3 n1 = (p0 - p3).cross(p2 - p3), n2 = (a - p3).cross(u);
  const WrenchSystem<double, 4> ws =
      lines4({{{a - p0, a + u - p0}, {a - 0.6 * u - p0, a + 1.7 * u - p0}, {a - 2.0 * u - p2, a + 0.7 * u - p2},
               {n1.cross(n2), kG1}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws, true), std::set<std::string>{"4b"});
}

TEST(FourBranchCases, Case5aFourPencilsMeetThePlatformPlaneInOnePoint) {
  // 4.3 Case 5a: the pencil of each branch has a line in the platform plane (z = 0), the four
  // through one point O; the planes share no line.
  const Vec3 O(0.4, -2.0, 0);
  const Vec3 t[4] = {Vec3(0.2, 0.5, 1), Vec3(-0.4, 0.3, 1), Vec3(-0.6, 0.1, 1), Vec3(0.3, -0.4, 1)};
  std::array<std::vector<Vec3>, 4> dirs;
  for (int i = 0; i < 4; ++i) dirs[i] = {O - kEnds4[i] + 0.7 * t[i], O - kEnds4[i] - 1.3 * t[i]};
  const WrenchSystem<double, 4> ws = lines4(dirs);
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), std::set<std::string>{"5a"});
}

TEST(FourBranchCases, Case5bBranch3InThePlatformPlane) {
  // 4.3 Case 5b: both wrenches of branch 3 in the platform plane: p_01 p_2 meets all eight.
  const WrenchSystem<double, 4> ws =
      lines4({{{kG1, kG2}, {kG3, kG4}, {kG5, Vec3(1, 1, 1)}, {Vec3(1, 0.2, 0), Vec3(0.3, 1, 0)}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), std::set<std::string>{"5b"});
}

TEST(FourBranchCases, ClassifiersAllocateNothing) {
  const WrenchSystem<double, 4> ws4 =
      lines4({{{kG1, kG2}, {kG3, kG4}, {kEnds4[0] - kEnds4[2], kG5}, {kEnds4[0] - kEnds4[3], kG2}}});
  // Three branches: the example's 3-3-2 at a random configuration with branch 3 turned so
  // that the classifier runs its whole enumeration.
  const Model<double> m = example_model();
  const Data<double> d(m);
  WrenchSystem<double> ws3;
  wrench_system(m, d, Joints<double>{Vec3(0.1, -1.2, 0.4), Vec3(-0.3, 1.1, -0.8), Vec3(0.5, 2.0, -1.4)},
                Actuated{{{true, true, true}, {true, true, true}, {true, false, true}}}, ws3);
  StaticVector<CaseReport, 16> out4, thesis4, out3, thesis3;
  EXPECT_EQ(allocations_in([&] {
              classify_uncertainty(ws4, out4, 1e-9);
              classify_thesis(ws4, thesis4, 1e-9);
              classify_uncertainty(ws3, out3, 1e-9);
              classify_thesis(ws3, thesis3, 1e-9);
            }),
            0);
  EXPECT_FALSE(out4.empty());
  EXPECT_FALSE(thesis4.empty());
}

}  // namespace
}  // namespace parakin
