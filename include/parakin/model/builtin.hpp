// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Built-in models: the example manipulator of thesis 2.4 and the nominal RSI hand
/// controller (thesis 2.5, 5.2.1, 5.3.1; hand-controller.md section 2). Lengths in inches.

#include <cmath>
#include <string>

#include "parakin/model/model.hpp"

namespace parakin {

namespace detail {
/// The thesis's RRR branch (Table 2.5): joints 1, 2 parallel, joint 3 meets joint 2 at
/// right angles, g between joints 1 and 2, spherical centre h along joint 4.
inline Branch<double> thesis_branch(const std::string& name, double phi, double g, double h, double r_b,
                                    const Eigen::Vector3d& attachment) {
  const double pi = Constants<double>::pi();
  Branch<double> b;
  b.name = name;
  b.base = {phi, r_b, 0.0, pi / 2};
  b.joints[0].a = g;
  b.joints[1].alpha = -pi / 2;
  b.joints[2].alpha = pi / 2;
  b.centre_3 = {0.0, 0.0, h};
  b.attachment_P = attachment;
  return b;
}
}  // namespace detail

/// Thesis 2.4: g = 3.2, h = 4.0, r_b = 4.5, r_p = 1.5, branches at phi = -pi/2, pi/6, 5pi/6,
/// attachment points p1 = (0, r_p, 0), p2 = (-r_p cos30, -r_p/2, 0), p3 = (r_p cos30, -r_p/2, 0);
/// no joint limits.
inline Model<double> example_model() {
  const double pi = Constants<double>::pi(), rp = 1.5, c30 = std::sqrt(3.0) / 2;
  Model<double> m;
  m.name = "example";
  m.unit = LengthUnit::inch;
  m.branches[0] = detail::thesis_branch("1", -pi / 2, 3.2, 4.0, 4.5, {0, rp, 0});
  m.branches[1] = detail::thesis_branch("2", pi / 6, 3.2, 4.0, 4.5, {-rp * c30, -rp / 2, 0});
  m.branches[2] = detail::thesis_branch("3", 5 * pi / 6, 3.2, 4.0, 4.5, {rp * c30, -rp / 2, 0});
  return m;
}

/// The RSI hand controller with the manufacturer's geometry (g = 3.2, h = 3.971) and the
/// potentiometer gains and offsets of the joint-level regression (5.3.1). Branches A, B, C
/// in channel order (ch18-20, ch21-23, ch24-26) at phi = -pi/2, 5pi/6, pi/6; rest pose
/// (0, 0, -2.666) with identity orientation.
inline Model<double> rsi_nominal_model() {
  const double pi = Constants<double>::pi(), rp = 1.5, c30 = std::sqrt(3.0) / 2;
  Model<double> m;
  m.name = "rsi-nominal";
  m.unit = LengthUnit::inch;
  m.branches[0] = detail::thesis_branch("A", -pi / 2, 3.2, 3.971, 4.5, {0, rp, 0});
  m.branches[1] = detail::thesis_branch("B", 5 * pi / 6, 3.2, 3.971, 4.5, {rp * c30, -rp / 2, 0});
  m.branches[2] = detail::thesis_branch("C", pi / 6, 3.2, 3.971, 4.5, {-rp * c30, -rp / 2, 0});
  const double gains[3][3] = {
      {-0.002835, -0.002854, 0.002866}, {-0.002862, -0.002897, 0.002916}, {-0.002900, -0.002877, 0.002834}};
  const double offsets[3][3] = {
      {6.107738, 3.941238, -4.312349}, {6.137053, 3.938330, -4.426159}, {6.264743, 3.899044, -4.257495}};
  const double lower[3] = {-pi / 2, -pi, pi / 6}, upper[3] = {2 * pi / 3, 0.0, pi};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      m.branches[i].joints[j].lower = lower[j];
      m.branches[i].joints[j].upper = upper[j];
      m.branches[i].sensors[j] = {18 + 3 * i + j, gains[i][j], offsets[i][j]};
    }
  }
  return m;
}

/// A built-in model by name ("example", "rsi-nominal"); false if there is none.
inline bool builtin_model(const std::string& name, Model<double>& out) {
  if (name == "example") {
    out = example_model();
  } else if (name == "rsi-nominal") {
    out = rsi_nominal_model();
  } else {
    return false;
  }
  return true;
}

}  // namespace parakin
