// SPDX-License-Identifier: BSD-3-Clause
// Screws (include/parakin/screw): the joint and reciprocal screws of appendix C, reciprocity
// and frame invariance on random designs, structural wrenches at branch degeneracies (C.3),
// the wrench system's rank / index / twists, and that the real-time index allocates nothing.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "parakin/model/builtin.hpp"
#include "parakin/screw/wrench_system.hpp"
#include "parakin/sim/workspace.hpp"
#include "support/allocation_counter.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using test::Vec3;
constexpr double kPi = test::kPi;

const Model<double>& example() {
  static const Model<double> m = example_model();
  return m;
}

Actuated layout(const char* s) {  // "111/101/011"
  Actuated a{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = s[4 * i + j] == '1';
  return a;
}

/// F_sph of branch i (appendix C.1): at p_i, oriented like the branch base frame F_B.
Transform<double> sph_frame(const Data<double>& d, int i, const Vec3& p) { return {d.T_0B[i].R, p}; }

Screw<double> in_sph(const Data<double>& d, int i, const Vec3& p, const Screw<double>& s_0) {
  return screw_transform(sph_frame(d, i, p).inverse()) * s_0;
}

void expect_parallel(const Vec3& a, const Vec3& b, double tol, const char* what) {
  EXPECT_LT(a.normalized().cross(b.normalized()).norm(), tol)
      << what << ": " << a.transpose() << " vs " << b.transpose();
}

// Eq. C.1-C.3 (joint screws), C.7-C.9 (reciprocal screws, with the erratum of C.8: S3 for
// S4) and C.24 (S_j x W_j) at the joints of Tables 2.6/2.7.
TEST(ScrewThesis, JointAndReciprocalScrewsOfAppendixC) {
  const Data<double> d(example());
  const Joints<double> q = test::thesis_test_joints();
  const double g = 3.2, h = 4.0;
  for (int i = 0; i < 3; ++i) {
    BranchScrews<double> b;
    branch_screws(example(), d, i, q[i], b);
    const double S1 = std::sin(q[i][0]), C1 = std::cos(q[i][0]), S2 = std::sin(q[i][1]), C2 = std::cos(q[i][1]);
    const double S3 = std::sin(q[i][2]), C3 = std::cos(q[i][2]);
    const double S12 = std::sin(q[i][0] + q[i][1]), C12 = std::cos(q[i][0] + q[i][1]);
    Screw<double> c1, c2, c3;
    c1 << 0, 0, 1, -(h * S12 * S3 + g * S1), h * C12 * S3 + g * C1, 0;
    c2 << 0, 0, 1, -h * S12 * S3, h * C12 * S3, 0;
    c3 << -S12, C12, 0, h * C12 * C3, h * S12 * C3, -h * S3;
    EXPECT_LT((in_sph(d, i, b.p, b.joint[0]) - c1).norm(), 1e-12);
    EXPECT_LT((in_sph(d, i, b.p, b.joint[1]) - c2).norm(), 1e-12);
    EXPECT_LT((in_sph(d, i, b.p, b.joint[2]) - c3).norm(), 1e-12);
    const Vec3 w_thesis[3] = {Vec3(C12 * S3, S12 * S3, C3),
                              Vec3((h * C12 * S3 + g * C1) * S3, (h * S12 * S3 + g * S1) * S3, (h * S3 + g * C2) * C3),
                              Vec3(0, 0, 1)};
    const double sw_thesis[3] = {g * S2 * S3, -g * h * S2 * S3 * S3, -h * S3};
    for (int j = 0; j < 3; ++j) {
      Screw<double> W;
      double S_x_W;
      ASSERT_TRUE(reciprocal_wrench(b, j, W, S_x_W));
      const Screw<double> W_sph = in_sph(d, i, b.p, W);
      expect_parallel(W_sph.head<3>(), w_thesis[j], 1e-12, "direction");
      EXPECT_LT(W_sph.tail<3>().norm(), 1e-12);  // through p_i
      // S_j x W_j scales with W: the thesis's W_j has length |w_thesis|.
      EXPECT_NEAR(std::abs(S_x_W) * w_thesis[j].norm(), std::abs(sw_thesis[j]), 1e-9) << "C.24, joint " << j + 1;
    }
  }
}

// Reciprocity (C.2's definition): W_j x S_k = 0 for every joint k != j of the branch
// (spherical included), != 0 for k = j; on random designs with prismatic joints.
TEST(ScrewProperties, ReciprocalScrewIsReciprocalToTheOtherJoints) {
  std::mt19937 rng(61);
  int checked = 0;
  for (int n = 0; n < 200; ++n) {
    const test::DesignSample s = test::random_design_sample(rng);
    const Data<double> d(s.model);
    for (int i = 0; i < 3; ++i) {
      BranchScrews<double> b;
      branch_screws(s.model, d, i, s.config.q[i], b);
      EXPECT_LT((b.p - s.config.p[i]).norm(), 1e-9);
      const double scale = d.length_scale;
      for (int j = 0; j < 3; ++j) {
        Screw<double> W;
        double S_x_W;
        if (!reciprocal_wrench(b, j, W, S_x_W, 1e-6)) continue;
        ++checked;
        for (int k = 0; k < 6; ++k) {
          const double r = reciprocal_product(W, b.joint[k]);
          if (k == j) {
            EXPECT_NEAR(r, S_x_W, 1e-9 * scale);
          } else {
            EXPECT_NEAR(r, 0.0, 1e-9 * scale) << "design " << n << " branch " << i << " W" << j + 1 << " S" << k + 1;
          }
        }
        // S_j x W_j = det J / |v_a x v_b| in unit-column form: nonzero away from degeneracy.
        EXPECT_NE(S_x_W, 0.0);
      }
    }
  }
  EXPECT_GT(checked, 1500);
}

// The reciprocal product is invariant under the screw transform of eq. C.13.
TEST(ScrewProperties, ReciprocalProductIsFrameInvariant) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 100; ++k) {
    Transform<double> T;
    T.R = test::random_rotation(rng);
    T.p = Vec3(n(rng), n(rng), n(rng)) * 3;
    Screw<double> a, b;
    for (int c = 0; c < 6; ++c) {
      a[c] = n(rng);
      b[c] = n(rng);
    }
    const Matrix6<double> X = screw_transform(T);
    EXPECT_NEAR(reciprocal_product(X * a, X * b), reciprocal_product(a, b), 1e-10);
    // A line through p along u maps to the line through T p along R u.
    const Vec3 p(n(rng), n(rng), n(rng)), u = Vec3(n(rng), n(rng), n(rng)).normalized();
    EXPECT_LT((X * line_screw(p, u) - line_screw(Vec3(T * p), Vec3(T.R * u))).norm(), 1e-10);
    const ScrewAxis<double> ax = screw_axis(line_screw(p, u, 0.7));
    EXPECT_NEAR(ax.pitch, 0.7, 1e-12);
    EXPECT_LT(ax.direction.cross(u).norm(), 1e-12);
    EXPECT_LT((ax.point - p).cross(u).norm(), 1e-12);
  }
  EXPECT_TRUE(screw_axis(free_screw(Vec3(0, 1, 0))).infinite_pitch);
}

// C.3: fully extended branch (theta2 = 0, theta3 = pi/2) has the structural wrench
// {C1, S1, 0} (eq. C.10); theta3 = 0 has {0, 0, 1} (eq. C.11). Both reciprocal to all six joints.
TEST(ScrewThesis, StructuralWrenchesOfC3) {
  const Data<double> d(example());
  struct Case {
    Vec3 q;
    Vec3 expected;
  };
  const double t1 = 0.4;
  const Case cases[] = {{Vec3(t1, 0, kPi / 2), Vec3(std::cos(t1), std::sin(t1), 0)},
                        {Vec3(t1, kPi, -kPi / 2), Vec3(std::cos(t1), std::sin(t1), 0)},
                        {Vec3(t1, -1.1, 0), Vec3(0, 0, 1)}};
  for (const Case& c : cases) {
    BranchScrews<double> b;
    branch_screws(example(), d, 0, c.q, b);
    StaticVector<Screw<double>, 2> ws;
    structural_wrenches(b, ws, 1e-9);
    ASSERT_EQ(ws.size(), 1u) << c.q.transpose();
    expect_parallel(in_sph(d, 0, b.p, ws[0]).head<3>(), c.expected, 1e-9, "structural");
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(reciprocal_product(ws[0], b.joint[k]), 0.0, 1e-9);
  }
  BranchScrews<double> b;
  branch_screws(example(), d, 0, Vec3(t1, -1.1, 0.9), b);
  StaticVector<Screw<double>, 2> none;
  structural_wrenches(b, none, 1e-9);
  EXPECT_TRUE(none.empty());
}

// 3.4: at a branch degeneracy the branch still resists n_i forces (more where the passive
// joints are dependent), so the index does not drop because two reciprocal screws merge.
TEST(ScrewThesis, DegenerateBranchKeepsItsConstraint) {
  const Data<double> d(example());
  BranchScrews<double> b;
  branch_screws(example(), d, 0, Vec3(0.4, 0, kPi / 2), b);  // v1 || v2
  Matrix3<double> basis;
  int dim = 0;
  constraint_directions(b, {true, true, false}, basis, dim, 1e-9);
  EXPECT_EQ(dim, 2);  // joint 3 passive: forces normal to v3
  constraint_directions(b, {false, false, true}, basis, dim, 1e-9);
  EXPECT_EQ(dim, 2);  // joints 1, 2 passive but parallel: one structural wrench more
  constraint_directions(b, {true, false, false}, basis, dim, 1e-9);
  EXPECT_EQ(dim, 1);
}

// The closed-form projector of the real-time index equals basis * basis^T of
// constraint_directions for every actuation pattern of a branch, on random designs with
// prismatic joints and at the branch degeneracies of C.3 (the same rank decisions).
TEST(ScrewProperties, ConstraintProjectorMatchesConstraintDirections) {
  std::mt19937 rng(23);
  std::vector<std::pair<Model<double>, Joints<double>>> cases;
  for (int n = 0; n < 40; ++n) {
    const test::DesignSample s = test::random_design_sample(rng);
    cases.push_back({s.model, s.config.q});
  }
  const double t1 = 0.4;
  cases.push_back({example(), {Vec3(t1, 0, kPi / 2), Vec3(t1, kPi, -kPi / 2), Vec3(t1, -1.1, 0)}});
  for (const auto& [model, q] : cases) {
    const Data<double> d(model);
    for (int i = 0; i < 3; ++i) {
      BranchScrews<double> b;
      branch_screws(model, d, i, q[i], b);
      for (int bits = 0; bits < 8; ++bits) {
        const std::array<bool, 3> act{bool(bits & 1), bool(bits & 2), bool(bits & 4)};
        Matrix3<double> basis;
        int dim = 0;
        constraint_directions(b, act, basis, dim, 1e-9);
        const Matrix3<double> P = basis.leftCols(dim) * basis.leftCols(dim).transpose();
        EXPECT_LT((constraint_projector(b, act, 1e-9) - P).norm(), 1e-9) << "branch " << i << " pattern " << bits;
      }
    }
  }
}

Joints<double> joints_at(const Vec3& rpy, const Vec3& position) {
  const Data<double> d(example());
  Pose<double> T;
  T.R = rotation_from_rpy(rpy);
  T.p = position;
  Joints<double> q;
  EXPECT_TRUE(sim::joints_at_pose(example(), d, T, q));
  return q;
}

// 3-3-3 actuation: rank 6 everywhere (3.5), on random reachable configurations.
TEST(WrenchSystem, FullActuationHasFullRank) {
  const Data<double> d(example());
  std::mt19937 rng(5);
  double worst = 1;
  for (int n = 0; n < 300; ++n) {
    test::Configuration c;
    ASSERT_TRUE(test::random_configuration(example(), d, test::example_box(), rng, c));
    WrenchSystem<double> ws;
    wrench_system(example(), d, c.q, all_sensed(), ws);
    WrenchAnalysis<double> a;
    analyse(ws, a);
    EXPECT_EQ(a.rank, 6);
    EXPECT_TRUE(a.twists.empty());
    worst = std::min(worst, a.index);
  }
  EXPECT_GT(worst, 0.05);
}

// The index does not depend on the length unit or on where the base frame is.
TEST(WrenchSystem, IndexIsScaleAndFrameInvariant) {
  std::mt19937 rng(11);
  for (int n = 0; n < 50; ++n) {
    const test::DesignSample s = test::random_design_sample(rng);
    Model<double> mm = s.model;  // the same design in millimetres, base turned and moved
    const double k = 25.4;
    const double turn = test::uniform(rng, -kPi, kPi);
    for (Branch<double>& b : mm.branches) {
      b.base.r_b *= k;
      b.base.z_b = b.base.z_b * k + 7.0;
      b.base.phi += turn;
      b.centre_3 *= k;
      b.attachment_P *= k;
      for (Joint<double>& j : b.joints) {
        j.d *= k;
        j.a *= k;
      }
    }
    const Data<double> d(s.model), dm(mm);
    Joints<double> qm = s.config.q;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (mm.branches[i].joints[j].type == JointType::prismatic) qm[i][j] *= k;
    const Actuated lay = layout(n % 2 ? "110/011/101" : "111/100/011");
    WrenchSystem<double> ws, wsm;
    wrench_system(s.model, d, s.config.q, lay, ws);
    wrench_system(mm, dm, qm, lay, wsm);
    WrenchAnalysis<double> a, am;
    analyse(ws, a);
    analyse(wsm, am);
    EXPECT_NEAR(a.index, am.index, 1e-9);
    EXPECT_LT((a.singular_values - am.singular_values).norm(), 1e-9);
    EXPECT_NEAR(conditioning_index(s.model, d, s.config.q, lay, ws), a.index, 1e-7);
  }
}

// Case 2b of 3.3.2: platform parallel to the base, turned pi/2 about its normal, third
// joints actuated: W_3i meet at the platform centre, order 2 for three lines, rank 5.
TEST(WrenchSystem, Case2bExampleLosesOneRankAndTwistsAreReciprocal) {
  const Data<double> d(example());
  for (const double z : {-1.0, 0.5, 2.0}) {
    const Joints<double> q = joints_at(Vec3(kPi / 2, 0, 0), Vec3(0, 0, z));
    for (const char* lay : {"101/101/101", "011/011/011", "101/011/101"}) {
      WrenchSystem<double> ws;
      wrench_system(example(), d, q, layout(lay), ws);
      WrenchAnalysis<double> a;
      analyse(ws, a, 1e-9);
      EXPECT_EQ(a.rank, 5) << lay << " z " << z;
      EXPECT_LT(a.index, 1e-12);
      ASSERT_EQ(a.twists.size(), 1u);
      for (int l = 0; l < ws.count; ++l) EXPECT_NEAR(reciprocal_product(ws.lines.col(l), a.twists[0]), 0.0, 1e-12);
      EXPECT_LT(conditioning_index(example(), d, q, layout(lay), ws), 1e-7);
    }
    // Turned by pi/2 - 0.2: no longer concurrent.
    const Joints<double> q2 = joints_at(Vec3(kPi / 2 - 0.2, 0, 0), Vec3(0, 0, z));
    WrenchSystem<double> ws;
    wrench_system(example(), d, q2, layout("101/101/101"), ws);
    WrenchAnalysis<double> a;
    analyse(ws, a, 1e-9);
    EXPECT_EQ(a.rank, 6);
  }
}

TEST(WrenchSystem, ConditioningIndexAllocatesNothing) {
  const Data<double> d(example());
  const Joints<double> q = test::thesis_test_joints();
  WrenchSystem<double> ws;
  double index = 0;
  const long n = test::allocations_in([&] { index = conditioning_index(example(), d, q, layout("111/110/011"), ws); });
  EXPECT_EQ(n, 0);
  EXPECT_GT(index, 0.0);
  WrenchAnalysis<double> a;
  EXPECT_EQ(test::allocations_in([&] {
              wrench_system(example(), d, q, layout("111/110/011"), ws);
              analyse(ws, a);
            }),
            0);
}

TEST(WrenchSystem, FloatInstantiation) {
  const Model<float> m = example().cast<float>();
  const Data<float> d(m);
  const Joints<double> qd = test::thesis_test_joints();
  Joints<float> q;
  for (int i = 0; i < 3; ++i) q[i] = qd[i].cast<float>();
  WrenchSystem<float> ws;
  const float index = conditioning_index(m, d, q, all_sensed(), ws);
  WrenchSystem<double> wsd;
  const Data<double> dd(example());
  EXPECT_NEAR(index, conditioning_index(example(), dd, qd, all_sensed(), wsd), 1e-4);
}

}  // namespace
}  // namespace parakin
