// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The iterative FDP's test configurations (test_newton.cpp, test_newton_scalars.cpp): the
// thesis test vector as an exact assembly of the example and RSI models, the sensing
// patterns, and starts about the truth.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/newton.hpp"
#include "parakin/model/builtin.hpp"

namespace parakin::test {

inline constexpr double kPi = 3.14159265358979323846;

// hand-controller.md section 1: the exact joints of the Table 2.6/2.7 test vector.
inline Joints<double> thesis_joints() {
  return {Vector3<double>(1.473550925, -2.203317106, 1.813900369),
          Vector3<double>(1.365411446, -2.159415481, 1.601548489),
          Vector3<double>(1.512361271, -2.431260684, 1.638358332)};
}

inline Pose<double> thesis_pose() {
  Pose<double> T;
  T.R = rotation_from_rpy(Vector3<double>(-0.3, 0.1, 0.2));
  T.p = Vector3<double>(0.5, -0.1, 0.3);
  return T;
}

// Numeric branch inverse (Gauss-Newton on branch_end), only to build test configurations.
inline bool local_branch_inverse(const Model<double>& m, const Data<double>& d, int i, const Vector3<double>& target,
                                 Vector3<double>& q) {
  for (int it = 0; it < 50; ++it) {
    std::array<Transform<double>, 4> F;
    branch_frames(m, d, i, q, F);
    const Vector3<double> p = F[3] * m.branches[i].centre_3;
    const Vector3<double> r = target - p;
    if (r.norm() < 1e-14) return true;
    Matrix3<double> J;
    for (int j = 0; j < 3; ++j) J.col(j) = F[j].R.col(2).cross(p - F[j].p);
    q += J.fullPivLu().solve(r);
  }
  return false;
}

struct Truth {
  Model<double> model;
  Data<double> data;
  Joints<double> q;
  Pose<double> pose;
};

// The thesis joints are given to 9 decimals (branch-end distances off by ~3e-9): polish
// them at the thesis pose so the truth is an exact assembly, and check they are the same.
inline Truth example_truth() {
  Truth t{example_model(), Data<double>(example_model()), thesis_joints(), thesis_pose()};
  for (int i = 0; i < 3; ++i) {
    const Vector3<double> q0 = t.q[i];
    EXPECT_TRUE(local_branch_inverse(t.model, t.data, i, t.pose * t.model.branches[i].attachment_P, t.q[i]));
    EXPECT_LT((t.q[i] - q0).norm(), 1e-8) << "branch " << i;
  }
  return t;
}

// The RSI model at the thesis pose: h = 3.971 and branches A, B, C at -pi/2, 5pi/6, pi/6,
// so its joints are solved from the pose, starting from the example's (B is branch 3 there).
inline Truth rsi_truth() {
  Truth t{rsi_nominal_model(), Data<double>(rsi_nominal_model()), {}, thesis_pose()};
  const Joints<double> q0 = thesis_joints();
  const int from[3] = {0, 2, 1};
  for (int i = 0; i < 3; ++i) {
    t.q[i] = q0[from[i]];
    const bool ok = local_branch_inverse(t.model, t.data, i, t.pose * t.model.branches[i].attachment_P, t.q[i]);
    EXPECT_TRUE(ok);
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(t.model.branches[i].joints[j].within_limits(t.q[i][j], 0.0));
  }
  return t;
}

inline Sensed sensed_from_mask(int unsensed_mask) {
  Sensed s{};
  for (int k = 0; k < 9; ++k) s[k / 3][k % 3] = !(unsensed_mask & (1 << k));
  return s;
}

// Every pattern with at least six sensed joints and every branch sensed (127 patterns).
inline std::vector<Sensed> valid_patterns() {
  std::vector<Sensed> out;
  for (int mask = 0; mask < 512; ++mask) {
    const Sensed s = sensed_from_mask(mask);
    if (sensing_case(s) != SensingCase::invalid) out.push_back(s);
  }
  return out;
}

inline std::string describe(const Sensed& s) {
  std::string r;
  for (int i = 0; i < 3; ++i) {
    std::string b;
    for (int j = 0; j < 3; ++j) {
      if (!s[i][j]) b += (b.empty() ? "" : "&") + std::to_string(j + 1);
    }
    r += (i ? "-" : "") + (b.empty() ? std::string("0") : b);
  }
  return r + " (" + to_string(sensing_case(s)) + ")";
}

inline double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }

// Unsensed joints of the truth moved by +-0.05 rad (seeded signs).
inline Joints<double> perturbed_start(const Joints<double>& q, const Sensed& s, std::mt19937& rng, double delta) {
  Joints<double> out = q;
  std::bernoulli_distribution coin(0.5);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!s[i][j]) out[i][j] += coin(rng) ? delta : -delta;
    }
  }
  return out;
}

// Smallest singular value of J_e_u at q (in per rad): how far the assembly is from a
// tangency of the loci for this sensing pattern (0 at an uncertainty configuration).
inline double sigma_min(const Truth& t, const Sensed& s) {
  Vector3<double> e;
  Matrix3<double> J;
  const int n = edge_errors(t.model, t.data, s, t.q, e, J);
  if (n == 0) return 1e9;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(J.leftCols(n))).singularValues()(n - 1);
}

// Start: the truth with every unsensed joint moved by +-delta, the signs given by the bits.
inline Joints<double> signed_start(const Joints<double>& q, const Sensed& s, int signs, double delta) {
  Joints<double> out = q;
  int bit = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!s[i][j]) out[i][j] += (signs >> bit++) & 1 ? delta : -delta;
    }
  }
  return out;
}

inline int unknown_count(const Sensed& s) { return 9 - sensed_count(s, 0) - sensed_count(s, 1) - sensed_count(s, 2); }

}  // namespace parakin::test
