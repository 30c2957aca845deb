// SPDX-License-Identifier: BSD-3-Clause
// Velocity and statics (include/parakin/screw/velocity.hpp, thesis C.4-C.5): inverse
// velocity against finite differences of the inverse displacement, forward velocity against
// finite differences of the FDP, round trips for every actuation layout, statics duality
// (tau . qdot = F x V), and no allocation.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/screw/velocity.hpp"
#include "parakin/sim/workspace.hpp"
#include "support/allocation_counter.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using test::Vec3;

const Model<double>& example() {
  static const Model<double> m = example_model();
  return m;
}

Screw<double> random_twist(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Screw<double> V;
  for (int k = 0; k < 6; ++k) V[k] = n(rng);
  return V;
}

/// Twist {omega; v0} of a pose path from central differences of T(-h), T(+h).
Screw<double> twist_from_poses(const Pose<double>& a, const Pose<double>& b, const Pose<double>& mid, double two_h) {
  const Matrix3<double> W = (b.R - a.R) / two_h * mid.R.transpose();
  const Vec3 omega(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
  const Vec3 pdot = (b.p - a.p) / two_h;
  Screw<double> V;
  V << omega, pdot - omega.cross(mid.p);
  return V;
}

/// The pose moved by twist V for time t (first order in the rotation's axis, exact screw).
Pose<double> moved(const Pose<double>& T, const Screw<double>& V, double t) {
  const Vec3 omega = V.head<3>();
  Pose<double> out;
  out.R = rot_axis(Vec3(omega.normalized()), omega.norm() * t) * T.R;
  // Points move with v(x) = v0 + omega x x: the origin of F_P follows to second order.
  out.p = T.p + t * point_velocity(V, T.p) + 0.5 * t * t * omega.cross(point_velocity(V, T.p));
  return out;
}

// Inverse velocity (C.25-C.27) equals d q / dt of the inverse displacement along the twist.
TEST(ScrewVelocity, InverseVelocityMatchesFiniteDifferencesOfInverseDisplacement) {
  const Data<double> d(example());
  std::mt19937 rng(3);
  int checked = 0;
  for (int n = 0; n < 100; ++n) {
    test::Configuration c;
    ASSERT_TRUE(test::random_configuration(example(), d, test::example_box(), rng, c));
    const Screw<double> V = random_twist(rng);
    Joints<double> qdot;
    if (inverse_velocity(example(), d, c.q, V, qdot, 1e-6) != ScrewStatus::ok) continue;
    const double h = 1e-6;
    Joints<double> qa, qb;
    ASSERT_TRUE(sim::joints_at_pose(example(), d, moved(c.T_0P, V, -h), qa, &c.q));
    ASSERT_TRUE(sim::joints_at_pose(example(), d, moved(c.T_0P, V, h), qb, &c.q));
    for (int i = 0; i < 3; ++i) {
      const Vec3 fd = (qb[i] - qa[i]) / (2 * h);
      EXPECT_LT((fd - qdot[i]).norm(), 1e-5 * std::max(1.0, qdot[i].norm())) << "config " << n << " branch " << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, 90);
}

// Forward velocity (C.14-C.15 with least squares) equals the derivative of the FDP solution
// along the sensed joint rates, for closed-form sensing layouts.
TEST(ScrewVelocity, ForwardVelocityMatchesFiniteDifferencesOfFdp) {
  const Data<double> d(example());
  std::mt19937 rng(17);
  const Sensed layouts[] = {all_sensed(),
                            {{{true, true, true}, {true, true, true}, {true, true, false}}},
                            {{{true, true, true}, {true, false, true}, {false, true, true}}},
                            {{{true, true, true}, {false, true, true}, {false, false, true}}},
                            {{{false, true, true}, {true, true, true}, {true, true, true}}}};
  int checked = 0;
  for (int n = 0; n < 40; ++n) {
    test::Configuration c;
    ASSERT_TRUE(test::random_configuration(example(), d, test::example_box(), rng, c));
    const Screw<double> V = random_twist(rng);
    Joints<double> qdot;
    if (inverse_velocity(example(), d, c.q, V, qdot, 1e-6) != ScrewStatus::ok) continue;
    for (const Sensed& s : layouts) {
      WrenchSystem<double> ws;
      Screw<double> V_fwd;
      if (forward_velocity(example(), d, c.q, qdot, s, V_fwd, ws, 1e-6) != ScrewStatus::ok) continue;
      const double h = 1e-6;
      Pose<double> ends[2];
      bool found = true;
      for (int side = 0; side < 2; ++side) {
        Joints<double> q = c.q;
        for (int i = 0; i < 3; ++i) q[i] += (side ? h : -h) * qdot[i];
        FdpResult<double> r;
        FdpOptions<double> o;
        o.miss_tolerance = 1e-9;
        fdp(example(), d, q, s, r, o);
        double best = 1e9;
        for (const FdpSolution<double>& sol : r.solutions) {
          const double dist = (sol.pose.p - c.T_0P.p).norm() + (sol.pose.R - c.T_0P.R).norm();
          if (dist < best) {
            best = dist;
            ends[side] = sol.pose;
          }
        }
        found = found && best < 1e-3;
      }
      if (!found) continue;
      const Screw<double> fd = twist_from_poses(ends[0], ends[1], c.T_0P, 2 * h);
      EXPECT_LT((fd - V_fwd).norm(), 1e-4 * std::max(1.0, V.norm())) << "config " << n << "\n"
                                                                     << fd.transpose() << "\n"
                                                                     << V_fwd.transpose();
      EXPECT_LT((V - V_fwd).norm(), 1e-8 * std::max(1.0, V.norm()));
      ++checked;
    }
  }
  EXPECT_GT(checked, 150);
}

/// Every layout with >= 6 actuated joints and every branch actuated (127 of them).
std::vector<Actuated> all_layouts() {
  std::vector<Actuated> out;
  for (int bits = 0; bits < 512; ++bits) {
    Actuated a{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[i][j] = (bits >> (3 * i + j)) & 1;
    if (detail::valid_layout(a)) out.push_back(a);
  }
  return out;
}

// Forward of inverse velocity is the identity, and statics is the dual of velocity:
// tau . qdot = F x V (C.28), F = forward_statics(inverse_statics(F)), for every layout on
// random designs with prismatic joints.
TEST(ScrewStatics, DualityAndRoundTripsForEveryLayout) {
  const std::vector<Actuated> layouts = all_layouts();
  ASSERT_EQ(layouts.size(), 127u);
  std::mt19937 rng(29);
  int checked = 0;
  for (int n = 0; n < 30; ++n) {
    const test::DesignSample s = test::random_design_sample(rng);
    const Data<double> d(s.model);
    const Joints<double>& q = s.config.q;
    const Screw<double> V = random_twist(rng), F = random_twist(rng);
    Joints<double> qdot;
    if (inverse_velocity(s.model, d, q, V, qdot, 1e-6) != ScrewStatus::ok) continue;
    for (const Actuated& a : layouts) {
      WrenchSystem<double> ws;
      WrenchAnalysis<double> an;
      wrench_system(s.model, d, q, a, ws, 1e-6);
      analyse(ws, an, 1e-6);
      if (an.index < 1e-3) continue;
      Screw<double> V_back, F_back;
      ASSERT_EQ(forward_velocity(s.model, d, q, qdot, a, V_back, ws, 1e-6), ScrewStatus::ok);
      EXPECT_LT((V_back - V).norm(), 1e-6 * V.norm() / an.index);
      Joints<double> tau;
      ASSERT_EQ(inverse_statics(s.model, d, q, a, F, tau, ws, 1e-6), ScrewStatus::ok);
      double power = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) power += a[i][j] ? tau[i][j] * qdot[i][j] : 0.0;
      const double scale = std::max(1.0, std::abs(reciprocal_product(F, V)));
      EXPECT_NEAR(power, reciprocal_product(F, V), 1e-6 * scale / an.index);
      ASSERT_EQ(forward_statics(s.model, d, q, a, tau, F_back, 1e-6), ScrewStatus::ok);
      EXPECT_LT((F_back - F).norm(), 1e-6 * F.norm() / an.index);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1500);
}

// With redundant actuation the torques are the least-norm ones: adding a torque vector that
// produces no wrench (a null-space load) never lowers |tau|.
TEST(ScrewStatics, RedundantActuationSharesLoadWithLeastNorm) {
  const Data<double> d(example());
  const Joints<double> q = test::thesis_test_joints();
  const Screw<double> F = (Screw<double>() << 0.1, -0.2, 1.0, 0.3, 0.2, -0.1).finished();
  WrenchSystem<double> ws;
  Joints<double> tau;
  ASSERT_EQ(inverse_statics(example(), d, q, all_sensed(), F, tau, ws), ScrewStatus::ok);
  std::mt19937 rng(2);
  std::normal_distribution<double> nd(0, 1);
  const double norm = std::sqrt(tau[0].squaredNorm() + tau[1].squaredNorm() + tau[2].squaredNorm());
  for (int k = 0; k < 20; ++k) {
    Joints<double> other = tau;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) other[i][j] += 0.3 * nd(rng);
    Screw<double> F_other;
    ASSERT_EQ(forward_statics(example(), d, q, all_sensed(), other, F_other), ScrewStatus::ok);
    // Remove the part of the perturbation that changes the wrench.
    Joints<double> fix;
    ASSERT_EQ(inverse_statics(example(), d, q, all_sensed(), Screw<double>(F_other - F), fix, ws), ScrewStatus::ok);
    for (int i = 0; i < 3; ++i) other[i] -= fix[i];
    Screw<double> F_check;
    ASSERT_EQ(forward_statics(example(), d, q, all_sensed(), other, F_check), ScrewStatus::ok);
    EXPECT_LT((F_check - F).norm(), 1e-9);
    EXPECT_GE(std::sqrt(other[0].squaredNorm() + other[1].squaredNorm() + other[2].squaredNorm()), norm - 1e-12);
  }
}

// At an uncertainty configuration (Case 2b of 3.3.2) the solvers report it.
TEST(ScrewStatics, UncertaintyIsReported) {
  const Data<double> d(example());
  Pose<double> T;
  T.R = rot_z(test::kPi / 2);
  T.p = Vec3(0, 0, 0.5);
  Joints<double> q, qdot{};
  ASSERT_TRUE(sim::joints_at_pose(example(), d, T, q));
  const Actuated third = {{{true, false, true}, {true, false, true}, {true, false, true}}};
  WrenchSystem<double> ws;
  Screw<double> V;
  EXPECT_EQ(forward_velocity(example(), d, q, qdot, third, V, ws, 1e-9), ScrewStatus::uncertain);
  Joints<double> tau;
  EXPECT_EQ(inverse_statics(example(), d, q, third, Screw<double>::UnitX().eval(), tau, ws, 1e-9),
            ScrewStatus::uncertain);
}

TEST(ScrewVelocity, AllocatesNothing) {
  const Data<double> d(example());
  const Joints<double> q = test::thesis_test_joints();
  const Screw<double> V = (Screw<double>() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).finished();
  const Sensed s332 = {{{true, true, true}, {true, true, true}, {true, true, false}}};
  WrenchSystem<double> ws;
  Joints<double> qdot, tau;
  Screw<double> out;
  EXPECT_EQ(test::allocations_in([&] {
              inverse_velocity(example(), d, q, V, qdot);
              forward_velocity(example(), d, q, qdot, s332, out, ws);
              forward_velocity(example(), d, q, qdot, all_sensed(), out, ws);
              inverse_statics(example(), d, q, s332, V, tau, ws);
              forward_statics(example(), d, q, s332, tau, out);
            }),
            0);
}

}  // namespace
}  // namespace parakin
