// SPDX-License-Identifier: BSD-3-Clause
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
  std::printf(
      "3-4 form, 2-2-2-2 actuation: %d of 100 configurations full rank; the fourth branch raised the index of "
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

/// The minimal-set names (the thesis names the 3-4 form the same way: classify_thesis agrees).
std::set<std::string> cases4(const WrenchSystem<double, 4>& ws) {
  StaticVector<CaseReport, 16> out, thesis;
  classify_uncertainty(ws, out, 1e-9);
  classify_thesis(ws, thesis, 1e-9);
  std::set<std::string> names, thesis_names;
  for (const CaseReport& c : out) names.insert(to_string(c.kind));
  for (const CaseReport& c : thesis) thesis_names.insert(to_string(c.kind));
  EXPECT_EQ(names, thesis_names);
  return names;
}

int rank4(const WrenchSystem<double, 4>& ws) {
  parakin::detail::LineSet s;
  parakin::detail::fill_line_set(ws, s);
  return parakin::detail::rank_of(s, (1u << s.n) - 1, 1e-9);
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
  // The six concurrent lines, and the whole system's complex: the remaining two lines meet the
  // line through p_01 reciprocal to them (5b).
  EXPECT_EQ(cases4(ws), (std::set<std::string>{"3c", "5b"}));
}

TEST(FourBranchCases, Case3dSixCoplanarLines) {
  // 4.3 Case 3d: six coplanar wrenches (the four of the concurrent branches and both of
  // branch 2 in a plane through p_01 and p_2, not p_3); branch 3's lines meet the plane in two
  // points, and the line through them is the unconstrained twist (5b).
  const Vec3 e = kEnds4[2] - kEnds4[0], t(0.3, 0.2, 1.0);
  const WrenchSystem<double, 4> ws =
      lines4({{{t, e + t}, {e - 0.4 * t, e + 2.0 * t}, {t - 0.2 * e, t + 0.6 * e}, {kG1, kG2}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), (std::set<std::string>{"3d", "5b"}));
}

TEST(FourBranchCases, Case4dPlaneOfBranch2ThroughTheConcurrentEnd) {
  // 4.3 Case 4d: the plane of branch 2's wrenches passes through p_01, one wrench of branch
  // 3 passes through p_01: seven lines in a plane or through a point of it.
  const Vec3 e = kEnds4[0] - kEnds4[2], t(0.3, 0.2, 1.0);
  const WrenchSystem<double, 4> ws =
      lines4({{{kG1, kG2}, {kG3, kG4}, {e + t, e - 2.0 * t}, {kEnds4[0] - kEnds4[3], kG5}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), (std::set<std::string>{"4d", "5b"}));
}

TEST(FourBranchCases, Case4bSevenLinesMeetTwoSkewLines) {
  // 4.3 Case 4b sub-case (2): the concurrent branches' wrenches coplanar; d1 = p_01 p_2,
  // d2 a line skew to it in the plane of those wrenches; branch 2's lines meet d2, one line of
  // branch 3 meets d1 and d2.
  const Vec3 a(0.2, -0.3, 1.5), u(0.4, 1.0, 0.2);  // d2 = a + t u
  const Vec3 p0 = kEnds4[0], p2 = kEnds4[2], p3 = kEnds4[3];
  const Vec3 n1 = (p0 - p3).cross(p2 - p3), n2 = (a - p3).cross(u);
  const WrenchSystem<double, 4> ws = lines4({{{a - p0, a + u - p0},
                                              {a - 0.6 * u - p0, a + 1.7 * u - p0},
                                              {a - 2.0 * u - p2, a + 0.7 * u - p2},
                                              {n1.cross(n2), kG1}}});
  EXPECT_EQ(rank4(ws), 5);
  EXPECT_EQ(cases4(ws), (std::set<std::string>{"4b", "5a"}));
}

TEST(FourBranchCases, Case5aFourPencilsMeetThePlatformPlaneInOnePoint) {
  // 4.3 Case 5a: the pencil of each branch has a line in the platform plane (z = 0), the four
  // through one point O; the planes share no line. A general complex holds one pencil per
  // point, so the concurrent pair's pencils must be one (4.3 does not say so): otherwise their
  // four lines span the bundle at p_01 and the complex is special (5b).
  const Vec3 O(0.4, -2.0, 0);
  const Vec3 t[4] = {Vec3(0.2, 0.5, 1), Vec3(0.2, 0.5, 1), Vec3(-0.6, 0.1, 1), Vec3(0.3, -0.4, 1)};
  const double s[4][2] = {{0.7, -1.3}, {1.9, -0.4}, {0.7, -1.3}, {0.7, -1.3}};
  std::array<std::vector<Vec3>, 4> dirs;
  for (int i = 0; i < 4; ++i) dirs[i] = {O - kEnds4[i] + s[i][0] * t[i], O - kEnds4[i] + s[i][1] * t[i]};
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

// --- The 3-4 form built from the thesis example (Table 4.1's 3-4 column) -------------------

/// The example with a fourth branch sharing branch 1's spherical joint, its base turned by pi.
const FourBranchModel<double>& example34() {
  static const FourBranchModel<double> m = concurrent_fourth_branch(example_model(), kPi);
  return m;
}

/// The 3-4 example's lines by the thesis's own definition (3.3.1), not reciprocal_wrench: the
/// line of actuated joint j through p_i meets the other two joint axes, so it is the common
/// line of the planes through p_i and each of them. Joint `passive` of every branch passive.
struct Lines34 {
  std::array<Vec3, 4> p;
  std::array<std::array<Vec3, 2>, 4> d;  ///< unit directions, actuated joints in order
  Eigen::Matrix<double, 6, 8> A;         ///< {d; (p - c) x d / L}
  double L = 1;
};

Lines34 lines34(const FourJoints<double>& q, int passive) {
  const FourBranchData<double> fd(example34());
  constexpr int view[4] = {0, 1, 0, 0}, slot[4] = {0, 0, 1, 2};
  Lines34 g;
  for (int i = 0; i < 4; ++i) {
    std::array<Transform<double>, 4> F;
    branch_frames(fd.views[view[i]], fd.data[view[i]], slot[i], q[i], F);
    g.p[i] = F[3] * fd.views[view[i]].branches[slot[i]].centre_3;
    std::array<Vec3, 3> n;
    for (int j = 0; j < 3; ++j) n[j] = F[j].R.col(2).cross(g.p[i] - F[j].p).normalized();
    for (int j = 0, k = 0; j < 3; ++j)
      if (j != passive) g.d[i][k++] = n[passive].cross(n[3 - passive - j]).normalized();
  }
  const Vec3 c = (g.p[0] + g.p[1] + g.p[2] + g.p[3]) / 4;
  double ss = 0;
  for (const Vec3& x : g.p) ss += (x - c).squaredNorm();
  g.L = std::sqrt(ss / 4);
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 2; ++k) g.A.col(2 * i + k) << g.d[i][k], ((g.p[i] - c) / g.L).cross(g.d[i][k]);
  return g;
}

Eigen::VectorXd singular_values(const Lines34& g, std::initializer_list<int> cols) {
  Eigen::MatrixXd M(6, cols.size());
  int k = 0;
  for (int c : cols) M.col(k++) = g.A.col(c);
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues();
}

/// Distance (over L) of point x from the line through p along unit d.
double off_line(const Vec3& x, const Vec3& p, const Vec3& d, double L) { return d.cross(x - p).norm() / L; }

// Erratum to Table 4.1 (docs/screw-theory.md): the 3-4 example reaches Cases 2b and 3b, which
// 4.3 says cannot cause an uncertainty. Witnesses found by `parakin survey --form 3-4`
// (second joints passive), checked here from lines built without the library's screws.
// 2b: five wrenches in one flat pencil at p_01 (both of branch 1', W_3 of branch 1, W_1 of
// branches 2 and 3: the upper arms of 2 and 3 aim at p_01), rank 2, so eight lines of order
// 5. 3b: the four wrenches of the concurrent pair in one plane Pi_1 through p_01 and p_2, the
// plane Pi_2 of branch 2's wrenches through p_01 (two flat pencils sharing the line p_01 p_2),
// rank 3: 4.3's own 3b condition, with the concurrent pair's pencils made one.
TEST(FourBranchCases, Example34ReachesCases2bAnd3b) {
  const FourBranchData<double> fd(example34());
  FourActuated act;
  for (auto& b : act) b = {true, false, true};
  const FourJoints<double> q2b{Vec3(-0.21649393585415044, 1.1468324391610862, 1.5707963241445055),
                               Vec3(-0.46374743413534036, 1.8783027564104144, 1.5707963294452876),
                               Vec3(-1.3532728113941828, 2.3948057480234826, 1.4371029933053348),
                               Vec3(-1.3532728064730926, 2.3948057419092548, 1.7044896624982147)};
  const FourJoints<double> q3b{Vec3(1.9279381401164957, 0.74074329734556266, -1.3634904242283832),
                               Vec3(-0.17836340600813022, -2.4903180326844323, -1.7781022293614102),
                               Vec3(0.57398487631987904, 2.3310415266779181, -1.6571794856842945),
                               Vec3(0.39920027715323969, -1.1715564157361826, 1.0550610151440105)};
  for (const auto& [name, q] : {std::pair<const char*, FourJoints<double>>{"2b", q2b}, {"3b", q3b}}) {
    SCOPED_TRACE(name);
    const Lines34 g = lines34(q, 1);
    EXPECT_LT((g.p[0] - g.p[1]).norm() / g.L, 1e-12);  // one spherical joint
    const Eigen::VectorXd all = singular_values(g, {0, 1, 2, 3, 4, 5, 6, 7});
    std::printf("%s: sigma_5 %.3g, sigma_6 %.2g\n", name, all[4], all[5]);
    EXPECT_LT(all[5], 1e-8);
    EXPECT_GT(all[4], 0.5);
    WrenchSystem<double, 4> ws;
    wrench_system(example34(), fd, q, act, ws);
    for (int l = 0; l < 8; ++l) EXPECT_LT(Vec3(ws.lines.col(l).head<3>()).cross(g.d[l / 2][l % 2]).norm(), 1e-9);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-6);
    EXPECT_EQ(a.rank, 5);
    StaticVector<CaseReport, 16> cases;
    classify_uncertainty(ws, cases, 1e-6);
    bool named = false;
    for (const CaseReport& c : cases) named = named || std::string(to_string(c.kind)) == name;
    EXPECT_TRUE(named);
    const Vec3 n1 = g.d[1][0].cross(g.d[1][1]).normalized();  // the plane of branch 1'
    if (std::string(name) == "2b") {
      // W_3 of branch 1 lies in that plane; W_1 of branches 2 and 3 pass through p_01 in it.
      EXPECT_LT(std::abs(n1.dot(g.d[0][1])), 1e-7);
      for (int k : {2, 3}) {
        EXPECT_LT(off_line(g.p[0], g.p[k], g.d[k][0], g.L), 1e-7);
        EXPECT_LT(std::abs(n1.dot(g.d[k][0])), 1e-7);
      }
      EXPECT_LT(singular_values(g, {1, 2, 3, 4, 6})[2], 1e-7);  // rank 2
    } else {
      EXPECT_LT(std::abs(n1.dot(g.d[0][0])), 1e-7);  // four coplanar wrenches at p_01
      EXPECT_LT(std::abs(n1.dot(g.d[0][1])), 1e-7);
      const Vec3 n2 = g.d[2][0].cross(g.d[2][1]).normalized();   // the plane of branch 2
      EXPECT_LT(std::abs(n1.dot(g.p[2] - g.p[0])) / g.L, 1e-7);  // Pi_1 contains p_2
      EXPECT_LT(std::abs(n2.dot(g.p[0] - g.p[2])) / g.L, 1e-7);  // Pi_2 contains p_01
      std::printf("3b: planes Pi_1, Pi_2 at sine %.3g\n", n1.cross(n2).norm());
      EXPECT_GT(n1.cross(n2).norm(), 0.1);                         // two planes: not coplanar (3d)
      EXPECT_LT(singular_values(g, {0, 1, 2, 3, 4, 5})[3], 1e-7);  // rank 3
    }
  }
}

// Short survey of the 3-4 example (second joints passive; the full one: `parakin survey
// --form 3-4`, docs/screw-theory.md): the cases Table 4.1 marks possible are found, and of
// those it rules out only 2b and 3b (the erratum above); 1, 3a, 4a, 4c never.
TEST(SurveyShort, Example34SecondJointsPassive) {
  const FourBranchData<double> fd(example34());
  FourActuated act;
  for (auto& b : act) b = {true, false, true};
  SurveyOptions o;
  o.starts = 1;
  o.seed = 1;
  const SurveyResultOf<4> r = survey_four_layout(example34(), fd, act, o);
  std::set<std::string> names;
  for (const SurveyFindingOf<4>& f : r.findings) {
    names.insert(to_string(f.kind));
    WrenchSystem<double, 4> ws;
    wrench_system(example34(), fd, f.q, act, ws);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-6);
    EXPECT_LT(a.rank, 6) << to_string(f.kind);
  }
  for (const char* c : {"3c", "3d", "4b", "4d", "5b"}) EXPECT_TRUE(names.count(c)) << c;
  for (const char* c : {"1", "3a", "4a", "4c"}) EXPECT_FALSE(names.count(c)) << c;
  EXPECT_GT(r.min_index, 0);
}

}  // namespace
}  // namespace parakin
