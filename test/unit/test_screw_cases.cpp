// SPDX-License-Identifier: BSD-3-Clause
// Line-dependency cases (include/parakin/screw/cases.hpp) on constructed line sets of the
// 2-2-2 form (two lines through each branch end), the example of 3.3.2 (Case 2b), Cases 3b
// and 5a on the example (against 3.3.2, checked from the lines by code independent of the
// library's), and a short version of the Table 3.1 survey for the example (survey.hpp).

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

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
const std::array<Vec3, 3> kEnds = {Vec3(1, 0, 0), Vec3(-0.5, std::sqrt(3.0) / 2, 0),
                                   Vec3(-0.5, -std::sqrt(3.0) / 2, 0)};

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

std::set<std::string> names_of(const StaticVector<CaseReport, 16>& out) {
  std::set<std::string> names;
  for (const CaseReport& c : out) names.insert(to_string(c.kind));
  return names;
}

std::set<std::string> cases_of(const WrenchSystem<double>& ws, double tol = 1e-9) {
  StaticVector<CaseReport, 16> out;
  classify_uncertainty(ws, out, tol);
  return names_of(out);
}

/// The cases as the thesis names them (classify_thesis).
std::set<std::string> thesis_of(const WrenchSystem<double>& ws, double tol = 1e-9) {
  StaticVector<CaseReport, 16> out;
  classify_thesis(ws, out, tol);
  return names_of(out);
}

const Vec3 kGeneric1(0.3, 0.5, 1.0), kGeneric2(-0.7, 0.2, 0.6), kGeneric3(0.1, -0.9, 0.4);

TEST(LineCases, GenericSixLinesAreIndependent) {
  EXPECT_TRUE(cases_of(lines({{{kGeneric1, kGeneric2}, {kGeneric3, kGeneric1}, {kGeneric2, Vec3(1, 1, 1)}}})).empty());
}

TEST(LineCases, Case1CollinearAlongAnEdge) {
  const Vec3 e = kEnds[1] - kEnds[0];
  EXPECT_EQ(cases_of(lines({{{e, kGeneric1}, {-e, kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}}})),
            std::set<std::string>{"1"});
}

TEST(LineCases, Case2bOneLinePerBranchThroughTheCentre) {
  EXPECT_EQ(cases_of(lines({{{-kEnds[0], kGeneric1}, {-kEnds[1], kGeneric2}, {-kEnds[2], kGeneric3}}})),
            std::set<std::string>{"2b"});
}

TEST(LineCases, Case3cBundleAtABranchEnd) {
  EXPECT_EQ(cases_of(lines(
                {{{kEnds[2] - kEnds[0], kGeneric1}, {kEnds[2] - kEnds[1], kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}}})),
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
  EXPECT_EQ(cases_of(lines({{{a - kEnds[0], a + u - kEnds[0]},
                             {a - 2.0 * u - kEnds[1], a + 0.7 * u - kEnds[1]},
                             {n1.cross(n2), kGeneric1}}})),
            std::set<std::string>{"4b"});
}

TEST(LineCases, Case4dLinesInAPlaneOrThroughAPointOfIt) {
  // Plane z = 0, point p1: branch 1 through p1 out of the plane; branch 2's lines in the plane
  // (one through p1); branch 3 one line in the plane.
  EXPECT_EQ(
      cases_of(lines(
          {{{Vec3(0, 0, 1), Vec3(0, 1, 1)}, {Vec3(0, 1, 0), kEnds[0] - kEnds[1]}, {Vec3(1, 0.4, 0), kGeneric1}}})),
      std::set<std::string>{"4d"});
}

TEST(LineCases, Case5bBranchKLinesInThePlatformPlane) {
  // 3.2.1 Case 5b sub-case (1): both lines of branch 3 in the platform plane; p1 p2 meets all six.
  EXPECT_EQ(cases_of(lines({{{kGeneric1, kGeneric2}, {kGeneric3, Vec3(1, 1, 1)}, {Vec3(1, 0.2, 0), Vec3(0.3, 1, 0)}}})),
            std::set<std::string>{"5b"});
}

/// Two lines through kEnds[i] in the plane through kEnds[i] containing the line (a, u):
/// generic combinations of the directions to a and along u.
std::vector<Vec3> pencil_toward(int i, const Vec3& a, const Vec3& u, double t1, double t2) {
  const Vec3 r = a - kEnds[i];
  return {r + t1 * u, r + t2 * u};
}

TEST(LineCases, Case5aPencilPlanesMeetThePlatformPlaneInOnePoint) {
  // 3.2.1 Case 5a: each branch's plane meets the platform plane (z = 0) in a line through O,
  // O away from the centre; the three planes share no line. Generic lines in each plane.
  const Vec3 O(0.4, -2.0, 0);
  const Vec3 t[3] = {Vec3(0.2, 0.5, 1), Vec3(-0.6, 0.1, 1), Vec3(0.3, -0.4, 1)};
  std::array<std::vector<Vec3>, 3> dirs;
  for (int i = 0; i < 3; ++i) dirs[i] = {O - kEnds[i] + 0.7 * t[i], O - kEnds[i] - 1.3 * t[i]};
  EXPECT_EQ(cases_of(lines(dirs)), std::set<std::string>{"5a"});
}

TEST(LineCases, Case5bPencilPlanesShareALine) {
  // 3.2.1 Case 5b sub-case (3): the three planes contain one line (a, u), which meets all six.
  const Vec3 a(0.1, 0.2, 1.5), u(0.3, -0.2, 1.0);
  EXPECT_EQ(cases_of(lines({{pencil_toward(0, a, u, 0.4, -1.1), pencil_toward(1, a, u, 0.9, -0.3),
                             pencil_toward(2, a, u, 1.7, -0.6)}})),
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
    EXPECT_EQ(thesis_of(ws, 1e-7), std::set<std::string>{"2b"}) << lay;
  }
}

// --- Cases 3b and 5a on the example (3.3.2 says it reaches neither; docs/screw-theory.md,
// "Erratum") --------------------------------------------------------------------------------

/// The example's 2-2-2 lines by the thesis's own definitions (3.3.1), computed here without
/// reciprocal_wrench: the line of actuated joint j passes through p_i and meets the other two
/// joint axes, so it is the common line of the planes through p_i and each of those axes. With
/// joint m_i passive, both lines of branch i lie in the plane through p_i and axis m_i: branch
/// i is the flat pencil (p_i, n_i).
struct Pencils {
  std::array<Vec3, 3> p, n;              ///< branch ends, unit normals of the pencil planes
  std::array<std::array<Vec3, 2>, 3> d;  ///< unit directions, actuated joints in order
  Vec3 c = Vec3::Zero();                 ///< centroid of the branch ends
  double L = 1;                          ///< RMS distance of the ends from c
  Eigen::Matrix<double, 6, 6> A;         ///< lines {d; (p - c) x d / L}
};

Pencils pencils(const Model<double>& m, const Data<double>& data, const Joints<double>& q,
                const std::array<int, 3>& passive) {
  Pencils g;
  for (int i = 0; i < 3; ++i) {
    std::array<Transform<double>, 4> F;
    branch_frames(m, data, i, q[i], F);
    g.p[i] = F[3] * m.branches[i].centre_3;
    std::array<Vec3, 3> nj;  // normal of the plane through p_i and joint axis j
    for (int j = 0; j < 3; ++j) nj[j] = F[j].R.col(2).cross(g.p[i] - F[j].p).normalized();
    g.n[i] = nj[passive[i]];
    for (int j = 0, k = 0; j < 3; ++j)
      if (j != passive[i]) g.d[i][k++] = nj[passive[i]].cross(nj[3 - passive[i] - j]).normalized();
  }
  g.c = (g.p[0] + g.p[1] + g.p[2]) / 3;
  g.L = std::sqrt(((g.p[0] - g.c).squaredNorm() + (g.p[1] - g.c).squaredNorm() + (g.p[2] - g.c).squaredNorm()) / 3);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k) g.A.col(2 * i + k) << g.d[i][k], ((g.p[i] - g.c) / g.L).cross(g.d[i][k]);
  return g;
}

/// What the six lines say directly: their singular values, the coefficients of their one
/// dependency (the null vector: its support is the dependent set) and the pitch (over L) of
/// the twist reciprocal to all six. A line meeting all six lines is a zero-pitch screw
/// reciprocal to them; at rank 5 the reciprocal twist is unique, so a common transversal
/// (Case 5b) exists exactly when this pitch is 0 (or the twist is a translation).
struct Dependency {
  Eigen::Matrix<double, 6, 1> sigma, coefficients;
  double pitch = 0;
};

Dependency dependency(const Pencils& g) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(g.A), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Dependency d;
  d.sigma = svd.singularValues();
  d.coefficients = svd.matrixV().col(5).cwiseAbs();
  // t x W = 0 for every line W = {d; m}: (t_s . m + t_m . d) = 0, so {t_m; t_s} is the left
  // null vector u (u . {d; m} = 0): t_s = u.tail, t_m = u.head.
  const Eigen::Matrix<double, 6, 1> u = svd.matrixU().col(5);
  d.pitch = u.tail<3>().norm() > 1e-6 ? u.tail<3>().dot(u.head<3>()) / u.tail<3>().squaredNorm() : 0.0;
  return d;
}

std::array<int, 3> passive_joints(const char* lay) {
  std::array<int, 3> m{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (lay[4 * i + j] == '0') m[i] = j;
  return m;
}

/// The library's lines are the ones defined above (same lines, same order, up to sign).
void expect_same_lines(const WrenchSystem<double>& ws, const Pencils& g) {
  ASSERT_EQ(ws.count, 6);
  for (int l = 0; l < 6; ++l) {
    const Vec3 d = ws.lines.col(l).head<3>();
    EXPECT_LT(d.cross(g.d[l / 2][l % 2]).norm(), 1e-9) << "line " << l;
    EXPECT_LT((ws.branches[l / 2].p - g.p[l / 2]).norm(), 1e-12);
  }
}

// Witnesses found by `parakin survey` (joints 1 and 2 actuated), checked here from the lines
// alone. 5a: one dependency of all six lines (no dependent subset: not Case 1-4), a reciprocal
// twist of pitch 0.24 L (no line meets all six: not 5b), and the three pencil planes meet the
// platform plane in one point O (the thesis's own condition for 5a) that is 2.27 L from the
// platform centre, the only point 3.3.2's argument considers. 3b: the plane of branch 1
// contains p_2 and the plane of branch 2 contains p_1, the planes cross at 66 degrees (not
// coplanar: not 3d), and the dependency involves only the four lines of branches 1 and 2
// (3.2.1's definition of 3b; 3.3.2 says only the coplanar case 3d can do this).
TEST(LineCases, Example222ReachesCases3bAnd5a) {
  const Data<double> d(example());
  const struct {
    const char* name;
    Joints<double> q;
  } witnesses[] = {{"3b",
                    {Vec3(-0.69094859466303293, -2.9382804515178527, -1.580862946154473),
                     Vec3(0.74093680458966005, 1.2734062625638125, -1.3577536691149059),
                     Vec3(-0.19466332987573856, 2.6821001832396005, -2.1543335345128489)}},
                   {"5a",
                    {Vec3(-0.10230100240745935, -1.6178695559825078, -0.88690685581639483),
                     Vec3(1.6181810559198067, 2.193493870595943, -2.1091796698715508),
                     Vec3(0.21643627193455953, -2.2906597899636183, -1.5445289725934948)}}};
  for (const auto& w : witnesses) {
    SCOPED_TRACE(w.name);
    WrenchSystem<double> ws;
    wrench_system(example(), d, w.q, layout("110/110/110"), ws);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-6);
    EXPECT_EQ(a.rank, 5);
    EXPECT_GT(a.singular_values[4], 0.3);
    EXPECT_EQ(cases_of(ws, 1e-6), std::set<std::string>{w.name});
    EXPECT_EQ(cases_of(ws, 1e-3), std::set<std::string>{w.name});

    const Pencils g = pencils(example(), d, w.q, passive_joints("110/110/110"));
    expect_same_lines(ws, g);
    const Dependency dep = dependency(g);
    EXPECT_LT(dep.sigma[5], 1e-9);
    EXPECT_GT(dep.sigma[4], 0.1);
    // The library's unconstrained twist has the same pitch.
    ASSERT_EQ(a.twists.size(), 1u);
    EXPECT_NEAR(screw_axis(a.twists[0]).pitch / g.L, dep.pitch, 1e-7);
    const Vec3 normal_P = (g.p[1] - g.p[0]).cross(g.p[2] - g.p[0]).normalized();
    if (std::string(w.name) == "5a") {
      EXPECT_GT(dep.coefficients.minCoeff(), 0.05);
      EXPECT_NEAR(dep.pitch, 0.238, 1e-3);
      Eigen::Matrix3d N;
      Vec3 rhs;
      for (int i = 0; i < 3; ++i) N.row(i) = g.n[i].transpose(), rhs[i] = g.n[i].dot(g.p[i]);
      EXPECT_GT(Eigen::JacobiSVD<Eigen::Matrix3d>(N).singularValues()[2], 0.2);  // no common line
      const Vec3 O = N.fullPivLu().solve(rhs);
      EXPECT_LT(std::abs(normal_P.dot(O - g.p[0])) / g.L, 1e-8);
      EXPECT_NEAR((O - g.c).norm() / g.L, 2.27, 0.01);
    } else {
      EXPECT_LT(std::abs(g.n[0].dot(g.p[1] - g.p[0])) / g.L, 1e-8);
      EXPECT_LT(std::abs(g.n[1].dot(g.p[0] - g.p[1])) / g.L, 1e-8);
      EXPECT_NEAR(g.n[0].cross(g.n[1]).norm(), 0.915, 1e-3);
      EXPECT_GT(dep.coefficients.head<4>().minCoeff(), 0.05);
      EXPECT_LT(dep.coefficients.tail<2>().maxCoeff(), 1e-8);
      EXPECT_GT(std::abs(dep.pitch), 5e-3);
    }
  }
}

/// Random start on the example: a random pose in the survey's box with random working modes.
bool random_configuration(sim::Random& rng, Pose<double>& T, Joints<double>& q) {
  const Data<double> d(example());
  Eigen::Quaterniond r(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  T.R = r.normalized().toRotationMatrix();
  T.p = Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-4, 4));
  for (int i = 0; i < 3; ++i) {
    StaticVector<Vec3, 8> s;
    branch_inverse(example(), d, i, Vec3(T * example().branches[i].attachment_P), s, false);
    if (s.empty()) return false;
    q[i] = s[std::min<std::size_t>(s.size() - 1, std::size_t(rng.uniform() * double(s.size())))];
  }
  return true;
}

/// Joint values at pose T in the working modes of `near` (false if a branch cannot reach or
/// jumps to another mode).
bool track(const Pose<double>& T, const Joints<double>& near, Joints<double>& q) {
  const Data<double> d(example());
  if (!sim::joints_at_pose(example(), d, T, q, &near)) return false;
  for (int i = 0; i < 3; ++i)
    if ((q[i] - near[i]).norm() > 0.2) return false;
  return true;
}

Pose<double> displaced(const Pose<double>& T0, const Eigen::Matrix<double, 6, 1>& x) {
  Pose<double> T;
  T.R = rotation_from_rpy(Vec3(x.tail<3>())) * T0.R;
  T.p = T0.p + x.head<3>();
  return T;
}

// The generic uncertainty of 2-2-2 on the example is a general complex. With joint m_i
// passive, branch i is a flat pencil (p_i, plane through p_i and axis m_i), and six lines of
// three pencils are dependent exactly when the three planes and the platform plane share a
// point (the 6-3 singularity; 3.2.1's 5a condition). That is one condition on the pose; a
// common transversal (5b) needs another. So the roots of det[W] along random lines in pose
// space are 5a, and the classifier must name them so; the pitch is checked independently.
TEST(LineCases, Example222GenericUncertaintyIsAGeneralComplex) {
  const Data<double> d(example());
  sim::Random rng(31);
  for (const char* lay : {"110/110/110", "101/101/101", "011/011/011", "110/101/011"}) {
    SCOPED_TRACE(lay);
    const std::array<int, 3> passive = passive_joints(lay);
    auto det = [&](const Joints<double>& q) { return pencils(example(), d, q, passive).A.determinant(); };
    int roots = 0;
    for (int segment = 0; segment < 40; ++segment) {
      Pose<double> T0;
      Joints<double> qa;
      if (!random_configuration(rng, T0, qa)) continue;
      Eigen::Matrix<double, 6, 1> dir;
      for (int k = 0; k < 6; ++k) dir[k] = rng.normal();
      dir.normalize();
      double ta = 0, da = det(qa);
      for (int step = 1; step <= 200; ++step) {
        const double tb = 0.01 * step;
        Joints<double> qb;
        if (!track(displaced(T0, tb * dir), qa, qb)) break;
        const double db = det(qb);
        if ((da < 0) != (db < 0)) {  // bisect the sign change
          double lo = ta, hi = tb, dlo = da;
          Joints<double> qlo = qa, qm;
          bool tracked = true;
          for (int it = 0; it < 60 && tracked; ++it) {
            const double mid = 0.5 * (lo + hi);
            tracked = track(displaced(T0, mid * dir), qlo, qm);
            const double dm = tracked ? det(qm) : 0;
            if (tracked && (dm < 0) == (dlo < 0))
              lo = mid, dlo = dm, qlo = qm;
            else
              hi = mid;
          }
          const Pencils g = pencils(example(), d, qlo, passive);
          const Dependency dep = dependency(g);
          if (tracked && dep.sigma[5] < 1e-9 && dep.sigma[4] > 1e-2 && std::abs(dep.pitch) > 1e-4) {
            ++roots;
            EXPECT_GT(dep.coefficients.minCoeff(), 1e-6);  // all six lines are involved
            WrenchSystem<double> ws;
            wrench_system(example(), d, qlo, layout(lay), ws);
            expect_same_lines(ws, g);
            EXPECT_EQ(cases_of(ws, 1e-6), std::set<std::string>{"5a"});
          }
        }
        qa = qb, ta = tb, da = db;
      }
    }
    EXPECT_GE(roots, 3);
  }
}

/// Points of branch i of the example at q_i: base point b (on S1), q (S2 meets S3), spherical
/// centre p, unit direction of S1 (= S2).
struct ArmPoints {
  Vec3 b, q, p, s1;
};

std::array<ArmPoints, 3> arm_points(const Joints<double>& q) {
  const Data<double> d(example());
  std::array<ArmPoints, 3> out;
  for (int i = 0; i < 3; ++i) {
    std::array<Transform<double>, 4> F;
    branch_frames(example(), d, i, q[i], F);
    out[i] = {F[0].p, F[2].p, F[3] * example().branches[i].centre_3, F[0].R.col(2)};
  }
  return out;
}

using Residual = std::function<Eigen::VectorXd(const Joints<double>&)>;

/// Newton steps (least norm, over the platform pose, each branch kept in its working mode,
/// halved until the residual falls) on residual(q) = 0 from pose T0 with joints q; returns
/// the final residual norm.
double newton_on_example(const Pose<double>& T0, Joints<double>& q, const Residual& residual) {
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  double r = residual(q).norm();
  for (int it = 0; it < 60 && r > 1e-12; ++it) {
    const Eigen::VectorXd f = residual(q);
    Eigen::MatrixXd J(f.size(), 6);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> y = x;
      y[k] += 1e-7;
      Joints<double> qy;
      if (!track(displaced(T0, y), q, qy)) return r;
      J.col(k) = (residual(qy) - f) / 1e-7;
    }
    Eigen::Matrix<double, 6, 1> dx = -J.completeOrthogonalDecomposition().solve(f);
    if (dx.norm() > 0.3) dx *= 0.3 / dx.norm();
    bool fell = false;
    for (int half = 0; half < 12 && !fell; ++half, dx *= 0.5) {
      Joints<double> qn;
      if (!track(displaced(T0, x + dx), q, qn) || !(residual(qn).norm() < r)) continue;
      fell = true, x += dx, q = qn, r = residual(q).norm();
    }
    if (!fell) break;
  }
  return r;
}

/// Rank and sigma_5 of the wrench system of `lay` at q.
WrenchAnalysis<double> analysis(const char* lay, const Joints<double>& q) {
  const Data<double> d(example());
  WrenchSystem<double> ws;
  wrench_system(example(), d, q, layout(lay), ws);
  WrenchAnalysis<double> a;
  analyse(ws, a, 1e-6);
  return a;
}

/// residual(q) = 0 solved from random starts; true with the first solution where the lines
/// of `lay` lose exactly one order (sigma_5 > 0.01: no further coincidence), or, with
/// `uncertain` false, any solution.
bool solve_on_example(sim::Random& rng, const char* lay, const Residual& residual, Joints<double>& q, int starts = 60,
                      bool uncertain = true) {
  for (int start = 0; start < starts; ++start) {
    Pose<double> T0;
    if (!random_configuration(rng, T0, q) || newton_on_example(T0, q, residual) > 1e-10) continue;
    const WrenchAnalysis<double> a = analysis(lay, q);
    if (!uncertain || (a.rank == 5 && a.singular_values[4] > 1e-2)) return true;
  }
  return false;
}

/// The minimal-set names of the example's configuration q in layout `lay`; for these
/// six-line layouts the thesis names them the same (classify_thesis).
std::set<std::string> example_cases(const char* lay, const Joints<double>& q) {
  const Data<double> d(example());
  WrenchSystem<double> ws;
  wrench_system(example(), d, q, layout(lay), ws);
  const std::set<std::string> names = cases_of(ws, 1e-6);
  EXPECT_EQ(thesis_of(ws, 1e-6), names) << lay;
  return names;
}

/// Unit direction from a to b.
Vec3 towards(const Vec3& a, const Vec3& b) { return (b - a).normalized(); }

Eigen::VectorXd stack(std::initializer_list<Vec3> v, std::initializer_list<double> s = {}) {
  Eigen::VectorXd out(3 * v.size() + s.size());
  int k = 0;
  for (const Vec3& x : v) out.segment<3>(k) = x, k += 3;
  for (double x : s) out[k++] = x;
  return out;
}

// Case 3b on the example in 2-2-2 layouts of branches 1 and 2: the two conditions "p_2 in
// the plane of branch 1, p_1 in the plane of branch 2" solved from random starts give
// configurations where the planes are distinct (not 3d), the dependency involves only the
// lines of branches 1 and 2, and the classifier names 3b.
TEST(LineCases, Example222ReachesCase3bInEveryLayout) {
  const Data<double> d(example());
  sim::Random rng(17);
  for (const char* lay : {"110/110/110", "101/101/101", "011/011/011", "110/101/011", "011/110/101"}) {
    SCOPED_TRACE(lay);
    const std::array<int, 3> passive = passive_joints(lay);
    const Residual residual = [&](const Joints<double>& q) {
      const Pencils g = pencils(example(), d, q, passive);
      return stack({}, {g.n[0].dot(g.p[1] - g.p[0]) / g.L, g.n[1].dot(g.p[0] - g.p[1]) / g.L});
    };
    Joints<double> q;
    bool found = false;
    for (int attempt = 0; attempt < 5 && !found; ++attempt) {
      if (!solve_on_example(rng, lay, residual, q)) continue;
      const Pencils g = pencils(example(), d, q, passive);
      if (g.n[0].cross(g.n[1]).norm() < 0.1) continue;
      found = true;
      const Dependency dep = dependency(g);
      EXPECT_LT(dep.sigma[5], 1e-8);
      EXPECT_LT(dep.coefficients.tail<2>().maxCoeff(), 1e-6);  // branch 3 is not involved
      EXPECT_EQ(example_cases(lay, q), std::set<std::string>{"3b"});
    }
    EXPECT_TRUE(found);
  }
}

// The example configurations of 3.3.2, built from the thesis's own descriptions (solved for
// the pose) and named by the classifier. i, j, k = branches 1, 2, 3.
TEST(LineCases, ExampleCase1Of332) {
  // W_1i, W_1j coaxial: q_i, p_i, p_j, q_j collinear (first joints actuated). Random starts
  // rarely get there (four conditions), so start from the survey's witness pose in each
  // combination of working modes.
  const Data<double> d(example());
  const Residual collinear = [](const Joints<double>& q) {
    const auto a = arm_points(q);
    return stack({towards(a[0].q, a[0].p).cross(towards(a[0].p, a[1].p)),
                  towards(a[1].q, a[1].p).cross(towards(a[0].p, a[1].p))});
  };
  Pose<double> T0;
  T0.R = rotation_from_rpy(Vec3(0.5161, 0.2495, 0.9527));
  T0.p = Vec3(-1.1349, 2.1296, -0.6443);
  std::array<StaticVector<Vec3, 8>, 3> modes;
  for (int i = 0; i < 3; ++i)
    branch_inverse(example(), d, i, Vec3(T0 * example().branches[i].attachment_P), modes[i], false);
  int found = 0;
  for (const Vec3& a : modes[0])
    for (const Vec3& b : modes[1])
      for (const Vec3& c : modes[2]) {
        Joints<double> q{a, b, c};
        if (newton_on_example(T0, q, collinear) > 1e-10) continue;
        const WrenchAnalysis<double> an = analysis("101/101/101", q);
        if (an.rank != 5 || an.singular_values[4] < 1e-2) continue;
        ++found;
        EXPECT_EQ(example_cases("101/101/101", q), std::set<std::string>{"1"});
      }
  EXPECT_GE(found, 1);
}

TEST(LineCases, ExampleCase3cOf332) {
  // W_1i, W_1j through p_k: q_i, p_i, p_k collinear and q_j, p_j, p_k collinear.
  sim::Random rng(43);
  Joints<double> q;
  ASSERT_TRUE(solve_on_example(
      rng, "101/101/101",
      [](const Joints<double>& q) {
        const auto a = arm_points(q);
        return stack({towards(a[0].q, a[0].p).cross(towards(a[0].p, a[2].p)),
                      towards(a[1].q, a[1].p).cross(towards(a[1].p, a[2].p))});
      },
      q));
  EXPECT_EQ(example_cases("101/101/101", q), std::set<std::string>{"3c"});
}

TEST(LineCases, ExampleCase3dOf332) {
  // First and third joints actuated: p_i p_j and both upper arms q_i p_i, q_j p_j parallel to
  // the base: W_1i, W_3i, W_1j, W_3j in one horizontal plane.
  sim::Random rng(47);
  Joints<double> q;
  ASSERT_TRUE(solve_on_example(
      rng, "101/101/101",
      [](const Joints<double>& q) {
        const auto a = arm_points(q);
        return stack({}, {a[1].p.z() - a[0].p.z(), towards(a[0].q, a[0].p).z(), towards(a[1].q, a[1].p).z()});
      },
      q));
  EXPECT_EQ(example_cases("101/101/101", q), std::set<std::string>{"3d"});
}

/// Reciprocal product (over L) of the common line of the pencil planes of branches 1 and 2
/// with the line through p_3 along w: 0 when they meet.
double common_line_meets(const Pencils& g, const Vec3& w) {
  const Vec3 u = g.n[0].cross(g.n[1]).normalized();
  Eigen::Matrix<double, 2, 3> M;
  M << g.n[0].transpose(), g.n[1].transpose();
  const Vec3 x0 = M.completeOrthogonalDecomposition().solve(Eigen::Vector2d(g.n[0].dot(g.p[0]), g.n[1].dot(g.p[1])));
  return (u.dot(g.p[2].cross(w)) + x0.cross(u).dot(w)) / g.L;
}

TEST(LineCases, ExampleCase4bOf332) {
  // 3.3.2: with q_k p_k in the platform plane, p_i p_j meets W_1i, W_3i, W_1j, W_3j and
  // W_1k; the second skew line is the common line of the planes of branches i and j, when it
  // meets W_1k. Both conditions solved for the pose.
  const Data<double> d(example());
  const char* lay = "101/101/101";
  sim::Random rng(53);
  Joints<double> q;
  ASSERT_TRUE(solve_on_example(
      rng, lay,
      [&](const Joints<double>& q) {
        const auto a = arm_points(q);
        const Vec3 n_P = (a[1].p - a[0].p).cross(a[2].p - a[0].p).normalized();
        return stack({}, {n_P.dot(towards(a[2].q, a[2].p)),
                          common_line_meets(pencils(example(), d, q, passive_joints(lay)), towards(a[2].q, a[2].p))});
      },
      q));
  EXPECT_EQ(example_cases(lay, q), std::set<std::string>{"4b"});
  // Erratum: the thesis's sufficient condition (p_i p_j horizontal, the plane b_k q_k p_k
  // vertical, q_k p_k in the platform plane) does not make the common line meet W_1k: such
  // configurations are generally not uncertain at all.
  ASSERT_TRUE(solve_on_example(
      rng, lay,
      [](const Joints<double>& q) {
        const auto a = arm_points(q);
        const Vec3 n_k = (a[2].q - a[2].b).cross(a[2].p - a[2].b).normalized();
        const Vec3 n_P = (a[1].p - a[0].p).cross(a[2].p - a[0].p).normalized();
        return stack({}, {a[1].p.z() - a[0].p.z(), n_k.z(), n_P.dot(towards(a[2].q, a[2].p))});
      },
      q, 60, false));
  const WrenchAnalysis<double> an = analysis(lay, q);
  EXPECT_EQ(an.rank, 6);
  EXPECT_GT(an.index, 1e-3);
}

TEST(LineCases, ExampleCase4dOf332) {
  // 3-2-1: branch i all three joints, branch j joints 1 and 2, branch k joint 2. 3.3.2's
  // configuration: p_i p_k a horizontal line in the base plane (W_2i, W_3i, W_2k coplanar)
  // and q_j p_j through p_i. Erratum: its four wrenches concurrent at p_i (W_1i, W_2i, W_3i,
  // W_1j) are dependent by themselves, so the uncertainty is Case 3c (as 3.2.1's Case 3c
  // says for 3-2-1); the five wrenches do lie in a 4d variety (rank 4).
  const char* lay = "111/110/010";
  sim::Random rng(59);
  Joints<double> q;
  ASSERT_TRUE(solve_on_example(
      rng, lay,
      [](const Joints<double>& q) {
        const auto a = arm_points(q);
        return stack({towards(a[1].q, a[1].p).cross(towards(a[1].p, a[0].p))}, {a[0].p.z(), a[2].p.z()});
      },
      q));
  EXPECT_EQ(example_cases(lay, q), std::set<std::string>{"3c"});
  {
    const Data<double> d(example());
    WrenchSystem<double> ws;
    wrench_system(example(), d, q, layout(lay), ws);
    detail::LineSet s;
    detail::fill_line_set(ws, s);
    EXPECT_EQ(detail::rank_of(s, 0b101111u, 1e-6), 4);  // W_1i W_2i W_3i W_1j W_2k
  }
  // Case 4d itself, 3.2.1 sub-case (2): the plane of branch j's wrenches passes through p_i
  // (three lines through p_i, two in a plane through it).
  const Data<double> d(example());
  ASSERT_TRUE(solve_on_example(
      rng, lay,
      [&](const Joints<double>& q) {
        const Pencils g = pencils(example(), d, q, {0, 2, 0});  // branch j: joint 3 passive
        return stack({}, {g.n[1].dot(g.p[0] - g.p[1]) / g.L});
      },
      q));
  EXPECT_EQ(example_cases(lay, q), std::set<std::string>{"4d"});
}

TEST(LineCases, ExampleCase5bOf332) {
  // First and third joints of branch k actuated, q_k p_k in the platform plane and the
  // platform parallel to S_1k: both lines of branch k lie in the platform plane, p_i p_j
  // meets all six.
  sim::Random rng(61);
  Joints<double> q;
  ASSERT_TRUE(solve_on_example(
      rng, "101/101/101",
      [](const Joints<double>& q) {
        const auto a = arm_points(q);
        const Vec3 n_P = (a[1].p - a[0].p).cross(a[2].p - a[0].p).normalized();
        return stack({}, {n_P.dot(towards(a[2].q, a[2].p)), n_P.dot(a[2].s1)});
      },
      q));
  EXPECT_EQ(example_cases("101/101/101", q), std::set<std::string>{"5b"});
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
  for (const char* impossible : {"1", "2b", "3a", "3b", "3c", "3d", "4a", "4b", "4c", "5a"})
    EXPECT_EQ(s.count(impossible), 0u) << impossible;
  double min_index = 0;
  EXPECT_TRUE(surveyed("111/111/111", 2, &min_index).empty());
  EXPECT_GT(min_index, 1e-2);
}

// Thesis naming of the redundant layouts (docs/screw-theory.md, "Thesis naming"): a short
// seeded survey of one 3-2-2 and one 3-3-1 layout, and the 3-3-2 of the test above. Named as
// the thesis names them, no case Table 3.1 marks impossible; named by minimal sets, the
// disputed cells (3b, 4b for 3-2-2; 3b for 3-3-1; 4d for 3-3-2) are found, and their witnesses
// are real uncertainty configurations (rank 5) that the thesis names by the whole system's
// complex, Case 5b: checked independently, the one unconstrained twist has zero pitch (a line
// meets every wrench).
TEST(SurveyShort, RedundantLayoutsNamedAsTheThesisDoes) {
  const Data<double> d(example());
  const struct {
    const char* lay;
    std::set<std::string> allowed, disputed;  // Table 3.1's column; found with minimal sets
  } runs[] = {{"111/110/110", {"2b", "3c", "3d", "4d", "5b"}, {"3b", "4b"}},
              {"111/111/100", {"2b", "3c", "3d", "4d", "5b"}, {"3b"}},
              {"111/111/101", {"5b"}, {"4d"}}};
  for (const auto& run : runs) {
    SCOPED_TRACE(run.lay);
    SurveyOptions o;
    o.starts = 1;
    o.seed = 3;
    const SurveyResult r = survey_layout(example(), d, layout(run.lay), o);
    std::set<std::string> thesis, minimal;
    for (const SurveyFinding& f : r.thesis_findings) thesis.insert(to_string(f.kind));
    for (const SurveyFinding& f : r.findings) minimal.insert(to_string(f.kind));
    EXPECT_TRUE(thesis.count("5b"));
    for (const std::string& c : thesis) EXPECT_TRUE(run.allowed.count(c)) << "thesis-named case " << c;
    for (const std::string& c : run.disputed) EXPECT_TRUE(minimal.count(c)) << "minimal-set case " << c;
    for (const SurveyFinding& f : r.findings) {
      if (run.allowed.count(to_string(f.kind))) continue;
      SCOPED_TRACE(to_string(f.kind));
      WrenchSystem<double> ws;
      wrench_system(example(), d, f.q, layout(run.lay), ws);
      WrenchAnalysis<double> a;
      analyse(ws, a, 1e-6);
      EXPECT_EQ(a.rank, 5);
      ASSERT_EQ(a.twists.size(), 1u);
      EXPECT_LT(std::abs(screw_axis(a.twists[0]).pitch) / value_of(ws.length), 1e-5);
      EXPECT_EQ(thesis_of(ws, 1e-6), std::set<std::string>{"5b"});
      EXPECT_EQ(cases_of(ws, 1e-6).count(to_string(f.kind)), 1u);
    }
  }
}

}  // namespace
}  // namespace parakin
