// Line-dependency cases (include/parakin/screw/cases.hpp) on constructed line sets of the
// 2-2-2 form (two lines through each branch end), the example of 3.3.2 (Case 2b), and a
// short version of the Table 3.1 survey for the example manipulator (survey.hpp).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <set>
#include <string>

#include "parakin/model/builtin.hpp"
#include "parakin/screw/survey.hpp"
#include "parakin/sim/workspace.hpp"

namespace parakin {
namespace {

using Vec3 = Vector3<double>;
constexpr double kPi = 3.14159265358979323846;

Actuated layout(const char* s) {
  Actuated a{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = s[4 * i + j] == '1';
  return a;
}

/// Branch ends of a platform in z = 0 with circumradius 1.
const std::array<Vec3, 3> kEnds = {Vec3(1, 0, 0), Vec3(-0.5, std::sqrt(3.0) / 2, 0), Vec3(-0.5, -std::sqrt(3.0) / 2, 0)};

/// A wrench system of lines through the branch ends: dirs[i] are the directions at end i.
WrenchSystem<double> lines(const std::array<std::vector<Vec3>, 3>& dirs) {
  WrenchSystem<double> ws;
  ws.centre.setZero();
  ws.length = 1;
  for (int i = 0; i < 3; ++i) {
    ws.branches[i].p = kEnds[i];
    for (const Vec3& d : dirs[i]) {
      ws.lines.col(ws.count) = line_screw(kEnds[i], Vec3(d.normalized()));
      ws.labels[ws.count] = {std::int8_t(i), -1, WrenchKind::actuated};
      ++ws.count;
    }
  }
  return ws;
}

std::set<std::string> cases_of(const WrenchSystem<double>& ws, double tol = 1e-9) {
  StaticVector<CaseReport, 16> out;
  classify_uncertainty(ws, out, tol);
  std::set<std::string> names;
  for (const CaseReport& c : out) names.insert(to_string(c.kind));
  return names;
}

const Vec3 kGeneric1(0.3, 0.5, 1.0), kGeneric2(-0.7, 0.2, 0.6), kGeneric3(0.1, -0.9, 0.4);

TEST(LineCases, GenericSixLinesAreIndependent) {
  EXPECT_TRUE(cases_of(lines({{{kGeneric1, kGeneric2}, {kGeneric3, kGeneric1}, {kGeneric2, Vec3(1, 1, 1)}}})).empty());
}

TEST(LineCases, Case1CollinearAlongAnEdge) {
  const Vec3 e = kEnds[1] - kEnds[0];
  EXPECT_EQ(cases_of(lines({{{e, kGeneric1}, {-e, kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}}})), std::set<std::string>{"1"});
}

TEST(LineCases, Case2bOneLinePerBranchThroughTheCentre) {
  EXPECT_EQ(cases_of(lines({{{-kEnds[0], kGeneric1}, {-kEnds[1], kGeneric2}, {-kEnds[2], kGeneric3}}})),
            std::set<std::string>{"2b"});
}

TEST(LineCases, Case3cBundleAtABranchEnd) {
  EXPECT_EQ(cases_of(lines({{{kEnds[2] - kEnds[0], kGeneric1}, {kEnds[2] - kEnds[1], kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}}})),
            std::set<std::string>{"3c"});
}

TEST(LineCases, Case3dFourCoplanarLines) {
  // A plane through p1 p2 but not p3 (the platform plane would also put branch 3's lines
  // through a point of it: Case 4d).
  const Vec3 e = kEnds[1] - kEnds[0], t(0.3, 0.2, 1.0);
  EXPECT_EQ(cases_of(lines({{{t, e + t}, {t + 0.3 * e, -e + 2.0 * t}, {kGeneric1, kGeneric2}}})),
            std::set<std::string>{"3d"});
}

TEST(LineCases, Case3bTwoPencilsSharingTheEdge) {
  const Vec3 e = kEnds[1] - kEnds[0], u(0, 0, 1), v(0.6, 0.8, 0.5);
  EXPECT_EQ(cases_of(lines({{{e + u, e - 0.5 * u}, {-e + v, -e - 2.0 * v}, {kGeneric1, kGeneric2}}})),
            std::set<std::string>{"3b"});
}

TEST(LineCases, Case4bFiveLinesMeetTwoSkewLines) {
  // d1 = the edge p1 p2, d2 = a line skew to it; lines of branches 1, 2 to points of d2; one
  // line of branch 3 meeting both.
  const Vec3 a(0.2, -0.3, 1.5), u(0.4, 1.0, 0.2);  // d2 = a + t u
  const Vec3 p3 = kEnds[2], n1 = (kEnds[0] - p3).cross(kEnds[1] - p3), n2 = (a - p3).cross(u);
  EXPECT_EQ(cases_of(lines({{{a - kEnds[0], a + u - kEnds[0]}, {a - 2.0 * u - kEnds[1], a + 0.7 * u - kEnds[1]},
                             {n1.cross(n2), kGeneric1}}})),
            std::set<std::string>{"4b"});
}

TEST(LineCases, Case4dLinesInAPlaneOrThroughAPointOfIt) {
  // Plane z = 0, point p1: branch 1 through p1 out of the plane; branch 2's lines in the plane
  // (one through p1); branch 3 one line in the plane.
  EXPECT_EQ(cases_of(lines({{{Vec3(0, 0, 1), Vec3(0, 1, 1)}, {Vec3(0, 1, 0), kEnds[0] - kEnds[1]}, {Vec3(1, 0.4, 0), kGeneric1}}})),
            std::set<std::string>{"4d"});
}

TEST(LineCases, Case5bBranchKLinesInThePlatformPlane) {
  // 3.2.1 Case 5b sub-case (1): both lines of branch 3 in the platform plane; p1 p2 meets all six.
  EXPECT_EQ(cases_of(lines({{{kGeneric1, kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}, {Vec3(1, 0.2, 0), Vec3(0.3, 1, 0)}}})),
            std::set<std::string>{"5b"});
}

const Model<double>& example() {
  static const Model<double> m = example_model();
  return m;
}

// 3.3.2 Case 2b on the example: platform parallel to the base turned by pi/2, third joints
// actuated (with either other joint).
TEST(LineCases, ExampleCase2bOf332) {
  const Data<double> d(example());
  Pose<double> T;
  T.R = rot_z(kPi / 2);
  T.p = Vec3(0, 0, 1.0);
  Joints<double> q;
  ASSERT_TRUE(sim::joints_at_pose(example(), d, T, q));
  for (const char* lay : {"101/101/101", "011/011/011", "011/101/011"}) {
    WrenchSystem<double> ws;
    wrench_system(example(), d, q, layout(lay), ws);
    EXPECT_EQ(cases_of(ws, 1e-7), std::set<std::string>{"2b"}) << lay;
  }
}

// Cases 3b and 5a do occur on the example with 2-2-2 actuation (joints 1 and 2 actuated),
// contrary to 3.3.2: configurations found by `parakin survey` (docs/screw-theory.md). The
// other singular values stay large, so the names do not depend on the tolerance.
TEST(LineCases, Example222ReachesCases3bAnd5a) {
  const Data<double> d(example());
  const struct {
    const char* name;
    Joints<double> q;
  } witnesses[] = {{"3b", {Vec3(-0.69094859466303293, -2.9382804515178527, -1.580862946154473), Vec3(0.74093680458966005, 1.2734062625638125, -1.3577536691149059), Vec3(-0.19466332987573856, 2.6821001832396005, -2.1543335345128489)}}, {"5a", {Vec3(-0.10230100240745935, -1.6178695559825078, -0.88690685581639483), Vec3(1.6181810559198067, 2.193493870595943, -2.1091796698715508), Vec3(0.21643627193455953, -2.2906597899636183, -1.5445289725934948)}}};
  for (const auto& w : witnesses) {
    WrenchSystem<double> ws;
    wrench_system(example(), d, w.q, layout("110/110/110"), ws);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-6);
    EXPECT_EQ(a.rank, 5) << w.name;
    EXPECT_GT(a.singular_values[4], 0.3) << w.name;
    EXPECT_EQ(cases_of(ws, 1e-6), std::set<std::string>{w.name});
    EXPECT_EQ(cases_of(ws, 1e-3), std::set<std::string>{w.name});
  }
}

/// Short Table 3.1 survey for the example (the full one: `parakin survey`, docs/screw-theory.md).
std::set<std::string> surveyed(const char* lay, int starts, double* min_index = nullptr) {
  const Data<double> d(example());
  SurveyOptions o;
  o.starts = starts;
  o.seed = 7;
  const SurveyResult r = survey_layout(example(), d, layout(lay), o);
  std::set<std::string> names;
  for (const SurveyFinding& f : r.findings) {
    names.insert(to_string(f.kind));
    // The witness is a real uncertainty configuration of that case.
    WrenchSystem<double> ws;
    wrench_system(example(), d, f.q, layout(lay), ws);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-6);
    EXPECT_LT(a.rank, 6) << lay << " case " << to_string(f.kind);
    EXPECT_EQ(cases_of(ws, 1e-6).count(to_string(f.kind)), 1u);
  }
  if (min_index) *min_index = r.min_index;
  return names;
}

bool contains(const std::set<std::string>& s, std::initializer_list<const char*> want) {
  return std::all_of(want.begin(), want.end(), [&](const char* w) { return s.count(w) > 0; });
}

// First and third joints actuated in every branch (2-2-2): 3.3.2 shows Cases 1, 2b, 3c, 3d,
// 4b and 5b with this layout; Table 3.1 rules out 3a, 4a and 4c.
TEST(SurveyShort, Example222FirstAndThirdJoints) {
  const std::set<std::string> s = surveyed("101/101/101", 2);
  EXPECT_TRUE(contains(s, {"1", "2b", "3c", "3d", "4b", "5b"}));
  for (const char* impossible : {"3a", "4a", "4c"}) EXPECT_EQ(s.count(impossible), 0u) << impossible;
}

// 3-2-1 of the Case 4d example: Table 3.1 rules out 3a, 4a, 4c and 5a.
TEST(SurveyShort, Example321Case4d) {
  const std::set<std::string> s = surveyed("111/110/010", 2);
  EXPECT_TRUE(contains(s, {"4d"}));
  for (const char* impossible : {"3a", "4a", "4c", "5a"}) EXPECT_EQ(s.count(impossible), 0u) << impossible;
}

// 3-3-2: Case 5b (7.1.4: its only case), and no case that needs fewer lines; 3-3-3 never
// loses rank. (A 4d set of seven lines, three through p_i and four in the platform plane,
// can occur with 5b: docs/screw-theory.md.)
TEST(SurveyShort, Example332OnlySpecialComplexAnd333Never) {
  const std::set<std::string> s = surveyed("111/111/101", 1);
  EXPECT_EQ(s.count("5b"), 1u);
  for (const char* impossible : {"1", "2b", "3a", "3b", "3c", "3d", "4a", "4b", "4c", "5a"}) EXPECT_EQ(s.count(impossible), 0u) << impossible;
  double min_index = 0;
  EXPECT_TRUE(surveyed("111/111/111", 2, &min_index).empty());
  EXPECT_GT(min_index, 1e-2);
}

}  // namespace
}  // namespace parakin
