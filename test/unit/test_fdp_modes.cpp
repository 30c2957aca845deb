// SPDX-License-Identifier: BSD-3-Clause
// Constructed 2-2-2 designs that reach the bounds of Table 2.4 (thesis 2.2.6): 16 real
// assembly modes with revolute unsensed joints (and with two revolute and one prismatic),
// 12 with one revolute and two prismatic, 8 with prismatic ones, and, with two circles in
// parallel planes, 16 too (the thesis's footnote 4 says at most 12). For each, fdp() returns exactly
// that many distinct modes, each closes every branch to 1e-9 by forward kinematics, and
// neither a dense scan of the first branch's unsensed joint (solved independently of
// three_curves.hpp: sphere-circle by atan2, sphere-line by the quadratic formula) nor
// multi-start Levenberg-Marquardt finds another.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/newton.hpp"
#include "support/constructed_designs.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

struct Fixture {
  Model<double> model;
  Data<double> data;
  Joints<double> q;
  Sensed sensed;
};

Fixture build(const CurveGeometry& g) {
  const std::array<Vector3<double>, 3> q_sensed{Vector3<double>(0, 0.7, -1.1), Vector3<double>(0, -0.4, 0.9),
                                                Vector3<double>(0, 1.3, 0.2)};
  const std::array<std::array<double, 4>, 3> links{
      {{1.2, 0.9, 0.6, -0.4}, {0.8, 1.1, -0.9, 0.3}, {1.0, 0.7, 1.2, 0.5}}};
  Fixture f;
  f.model = model_from_curves(g, q_sensed, links, f.q);
  f.data = Data<double>(f.model);
  f.sensed = sensed_from_name("1-1-1");
  return f;
}

double point_distance(const Points& a, const Points& b) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

/// The points of locus k (a CurveSpec, independent of locus.hpp) at distance d from x.
int at_distance(const CurveSpec& s, const Vec3& x, double d, Vec3 out[2]) {
  const Vec3 n = s.axis.normalized();
  if (!s.revolute) {
    const Vec3 w = s.point - x;
    const double b = n.dot(w), disc = b * b - w.squaredNorm() + d * d;
    if (disc < 0) return 0;
    out[0] = s.point + (-b - std::sqrt(disc)) * n;
    out[1] = s.point + (-b + std::sqrt(disc)) * n;
    return 2;
  }
  const Vec3 u = Circle<double>::any_orthogonal(n), v = n.cross(u), w = s.point - x;
  const double A = 2 * s.radius * u.dot(w), B = 2 * s.radius * v.dot(w),
               C = d * d - w.squaredNorm() - s.radius * s.radius, R = std::hypot(A, B);
  if (!(std::abs(C) <= R)) return 0;
  const double base = std::atan2(B, A), half = std::acos(C / R);
  for (int k = 0; k < 2; ++k) {
    const double t = base + (k == 0 ? -half : half);
    out[k] = s.point + s.radius * (std::cos(t) * u + std::sin(t) * v);
  }
  return 2;
}

/// Every placement by a dense scan of the parameter of locus 0: on each of the four
/// branches (the two points of loci 1 and 2 at the right distances from x_0), the sign
/// changes of |x_1 - x_2|^2 - edge_0^2, refined by bisection.
std::vector<Points> scan_placements(const CurveGeometry& g, int samples) {
  const CurveSpec& s0 = g.curves[0];
  const Vec3 n = s0.axis.normalized(), u = Circle<double>::any_orthogonal(n), v = n.cross(u);
  const double lo = s0.revolute ? 0 : -40, hi = s0.revolute ? 2 * kPi : 40;
  const auto x0_at = [&](double t) {
    return s0.revolute ? Vec3(s0.point + s0.radius * (std::cos(t) * u + std::sin(t) * v)) : Vec3(s0.point + t * n);
  };
  // Closure error on branch (a, b) at t; false where that branch does not exist.
  const auto closure = [&](double t, int a, int b, double& f, Points& p) {
    p[0] = x0_at(t);
    Vec3 x1[2], x2[2];
    if (at_distance(g.curves[1], p[0], g.edge[2], x1) == 0 || at_distance(g.curves[2], p[0], g.edge[1], x2) == 0)
      return false;
    p[1] = x1[a];
    p[2] = x2[b];
    f = (p[1] - p[2]).squaredNorm() - g.edge[0] * g.edge[0];
    return true;
  };
  std::vector<Points> found;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      double f_prev = 0;
      bool have_prev = false;
      Points p;
      for (int k = 0; k <= samples; ++k) {
        const double t = lo + (hi - lo) * k / samples;
        double f;
        if (!closure(t, a, b, f, p)) {
          have_prev = false;
          continue;
        }
        if (have_prev && (f < 0) != (f_prev < 0)) {
          double t0 = lo + (hi - lo) * (k - 1) / samples, t1 = t, f0 = f_prev;
          for (int it = 0; it < 80; ++it) {
            const double tm = 0.5 * (t0 + t1);
            double fm;
            if (!closure(tm, a, b, fm, p)) break;
            if ((fm < 0) == (f0 < 0))
              t0 = tm, f0 = fm;
            else
              t1 = tm;
          }
          double fm;
          closure(0.5 * (t0 + t1), a, b, fm, p);
          bool seen = false;
          for (const Points& q : found) seen = seen || point_distance(q, p) < 1e-6;
          if (!seen) found.push_back(p);
        }
        f_prev = f;
        have_prev = true;
      }
    }
  return found;
}

struct Expected {
  const char* name;
  CurveGeometry (*geometry)();
  int modes;
};

class ConstructedDesign : public ::testing::TestWithParam<Expected> {};

TEST_P(ConstructedDesign, FdpReturnsEveryModeAndNoOther) {
  const Expected& e = GetParam();
  const CurveGeometry g = e.geometry();
  const Fixture f = build(g);
  const double scale = f.data.length_scale;

  // The model realises the geometry: each branch end moves on its locus.
  std::mt19937 rng(7);
  for (int i = 0; i < 3; ++i)
    for (int n = 0; n < 5; ++n) {
      Vec3 q = f.q[i];
      q[0] = uniform(rng, -3, 3);
      const Vec3 x = branch_end(f.model, f.data, i, q);
      const CurveSpec& s = g.curves[i];
      const Vec3 axis = s.axis.normalized(), r = x - s.point;
      const double off_axis = (r - axis * axis.dot(r)).norm();
      if (s.revolute) {
        EXPECT_NEAR(axis.dot(r), 0, 1e-12) << e.name;
        EXPECT_NEAR(off_axis, s.radius, 1e-12) << e.name;
      } else {
        EXPECT_NEAR(off_axis, 0, 1e-12) << e.name;
      }
    }
  EXPECT_NEAR((f.data.edge - g.edge).norm(), 0, 1e-12);
  const bool parallel = std::string(e.name).rfind("Parallel", 0) == 0;
  if (parallel) {  // the unsensed axes of branches 0 and 1 (the base z axes) are parallel
    EXPECT_LT(f.data.T_0B[0].R.col(2).cross(f.data.T_0B[1].R.col(2)).norm(), 1e-14);
  }

  FdpResult<double> r;
  fdp(f.model, f.data, f.q, f.sensed, r);
  ASSERT_EQ(r.status, FdpStatus::ok) << e.name;
  EXPECT_EQ(r.sensing_case, SensingCase::s222);
  EXPECT_FALSE(r.degenerate) << e.name;
  EXPECT_EQ(int(r.solutions.size()), e.modes) << e.name;
  double separation = 1e9;
  for (std::size_t a = 0; a < r.solutions.size(); ++a) {
    const FdpSolution<double>& s = r.solutions[a];
    EXPECT_FALSE(s.approximate) << e.name;
    for (int i = 0; i < 3; ++i) {
      for (int j = 1; j < 3; ++j) EXPECT_EQ(s.joints[i][j], f.q[i][j]);
      EXPECT_LT((branch_end(f.model, f.data, i, s.joints[i]) - s.points[i]).norm(), 1e-9 * scale) << e.name;
      // The platform pose carries each attachment point onto its branch end.
      EXPECT_LT((s.pose * f.model.branches[i].attachment_P - s.points[i]).norm(), 1e-9 * scale) << e.name;
    }
    for (int k = 0; k < 3; ++k) {
      const int i = k == 0 ? 1 : 0, j = k == 2 ? 1 : 2;
      EXPECT_NEAR((s.points[i] - s.points[j]).norm(), f.data.edge[k], 1e-9 * scale) << e.name;
    }
    for (std::size_t b = 0; b < a; ++b)
      separation = std::min(separation, point_distance(s.points, r.solutions[b].points));
  }
  EXPECT_GT(separation, 1e-2 * scale) << e.name << ": modes must be well apart";

  const auto in_fdp = [&](const Points& p) {
    for (const FdpSolution<double>& s : r.solutions)
      if (point_distance(s.points, p) < 1e-6 * scale) return true;
    return false;
  };
  // Dense one-parameter scan: the same count, the same placements.
  const std::vector<Points> scanned = scan_placements(g, 200000);
  EXPECT_EQ(int(scanned.size()), e.modes) << e.name;
  for (const Points& p : scanned) EXPECT_TRUE(in_fdp(p)) << e.name << ": the scan found a mode fdp() missed";

  // Multi-start Levenberg-Marquardt: nothing outside fdp()'s set.
  NewtonOptions opt;
  opt.apply_limits = false;
  opt.max_iterations = 80;
  int converged = 0;
  std::vector<Points> found;
  for (int n = 0; n < 3000; ++n) {
    Joints<double> q0 = f.q;
    for (int i = 0; i < 3; ++i) q0[i][0] = g.curves[i].revolute ? uniform(rng, -kPi, kPi) : uniform(rng, -12.0, 12.0);
    FdpSolution<double> s;
    if (!newton_fdp(f.model, f.data, q0, f.sensed, s, opt) || s.residual > 1e-10 * scale) continue;
    ++converged;
    EXPECT_TRUE(in_fdp(s.points)) << e.name << ": Newton found a mode fdp() missed";
    bool seen = false;
    for (const Points& p : found) seen = seen || point_distance(p, s.points) < 1e-6 * scale;
    if (!seen) found.push_back(s.points);
  }
  EXPECT_GT(converged, 100) << e.name;
  std::printf("%s: fdp %d modes (separation %.3g in), scan %d, multi-start LM %d distinct of %d converged\n", e.name,
              int(r.solutions.size()), separation, int(scanned.size()), int(found.size()), converged);
}

INSTANTIATE_TEST_SUITE_P(Table2_4, ConstructedDesign,
                         ::testing::Values(Expected{"RRR_16", rrr_16, 16}, Expected{"RRP_16", rrp_16, 16},
                                           Expected{"RPP_12", rpp_12, 12}, Expected{"PPP_8", ppp_8, 8},
                                           Expected{"ParallelPlanes_16", parallel_planes_16, 16}),
                         [](const ::testing::TestParamInfo<Expected>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace parakin
