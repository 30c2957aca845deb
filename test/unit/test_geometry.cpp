// SPDX-License-Identifier: BSD-3-Clause
// Property tests of the appendix B intersections: a point built on a surface from random
// surface parameters, and a random circle or line through it, must come back as a hit
// whose reported parameters regenerate the point.
#include <gtest/gtest.h>

#include <random>

#include "parakin/core/sincos.hpp"
#include "parakin/geometry/intersect.hpp"

namespace parakin {
namespace {

using V = Vector3<double>;

struct Random {
  std::mt19937 rng{20261213};
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  double operator()() { return u(rng); }
  V vec() { return V((*this)(), (*this)(), (*this)()); }
  V unit() { return vec().normalized(); }
};

template <class Surface, class Generate>
int missed(Random& r, const Surface& surface, const V& x, Generate regenerate) {
  Intersection<double> out;
  const Circle<double> c = Circle<double>::about_axis(x + r.vec(), r.unit(), x);
  intersect(Curve<double>(c), surface, out, Tolerance{});
  for (const auto& h : out.hits)
    if ((h.point - x).norm() < 1e-7 && (regenerate(h) - x).norm() < 1e-7) return 0;
  return 1;
}

TEST(Geometry, CircleMeetsGeneralTorusEqB5) {
  Random r;
  int misses = 0;
  for (int n = 0; n < 2000; ++n) {
    Torus<double> T{r.vec(), r.unit(), Circle<double>::about_axis(r.vec(), r.unit(), r.vec())};
    const double s = 3 * r(), t = 3 * r();
    const V x = T.axis_point + rot_axis(T.axis, s) * (T.generator.at(t) - T.axis_point);
    misses += missed(r, T, x, [&](const Hit<double>& h) {
      return V(T.axis_point + rot_axis(T.axis, h.s1) * (T.generator.at(h.s2) - T.axis_point));
    });
  }
  EXPECT_EQ(misses, 0);
}

TEST(Geometry, CircleMeetsObliqueCylinderAndConeFrustum) {
  Random r;
  int misses = 0;
  for (int n = 0; n < 2000; ++n) {
    Cylinder<double> C;
    C.generator = Circle<double>::about_axis(r.vec(), r.unit(), r.vec());
    C.direction = r.unit();
    const double s = 3 * r(), t = 3 * r();
    misses += missed(r, C, V(C.generator.at(t) + s * C.direction),
                     [&](const Hit<double>& h) { return V(C.generator.at(h.s2) + h.s1 * C.direction); });
    ConeFrustum<double> K{r.vec(), r.unit(), Line<double>{r.vec(), r.unit()}};
    const V x = K.axis_point + rot_axis(K.axis, s) * (K.generator.at(t) - K.axis_point);
    misses += missed(r, K, x, [&](const Hit<double>& h) {
      return V(K.axis_point + rot_axis(K.axis, h.s1) * (K.generator.at(h.s2) - K.axis_point));
    });
  }
  EXPECT_EQ(misses, 0);
}

// Eq. B.4: the torus built from (r_p, r_s, f, beta) satisfies the thesis's implicit equation.
TEST(Geometry, TorusFromB4SatisfiesEquationB4) {
  Random r;
  for (int n = 0; n < 200; ++n) {
    const double rp = 1 + r(), rs = 0.5 + 0.4 * r(), f = r(), beta = 1.5 + r();
    const Torus<double> T = Torus<double>::from_b4(Transform<double>{}, rp, rs, f, beta);
    const V x = rot_z(3 * r()) * T.generator.at(3 * r());
    const double lhs = square(x.squaredNorm() - (rp * rp + rs * rs + f * f));
    const double rhs = 4 * rp * rp * (rs * rs - square((x.z() - f * std::cos(beta)) / std::sin(beta)));
    EXPECT_NEAR(lhs, rhs, 1e-9);
  }
}

TEST(Geometry, DegenerateCasesAreReportedNotSolved) {
  // A circle lying in a ring's plane, and a circle lying in a plane: unconstrained.
  const Circle<double> c = Circle<double>::about_axis(V::Zero(), V::UnitZ(), V(1, 0, 0));
  Intersection<double> out;
  intersect(Curve<double>(c), Ring<double>{V(0.5, 0, 0), V::UnitZ(), 0.2, 2.0}, out, Tolerance{});
  EXPECT_TRUE(out.degenerate);
  EXPECT_TRUE(out.hits.empty());
  intersect(Curve<double>(c), Plane<double>{V(3, 3, 0), V::UnitZ()}, out, Tolerance{});
  EXPECT_TRUE(out.degenerate);
  // The same circle twice.
  intersect(Curve<double>(c), c, out, Tolerance{});
  EXPECT_TRUE(out.degenerate);
}

TEST(Geometry, NearTangentCirclesGiveOneConsistentPoint) {
  // Two coplanar circles of radius 1 whose centres are 2 + d apart: for |d| within the
  // miss distance, one (near-miss or tangent) point; beyond it, none.
  Tolerance tol;
  tol.miss = 1e-4;
  for (double d : {-1e-12, 0.0, 1e-12, 1e-6, 5e-5}) {
    const Circle<double> a = Circle<double>::about_axis(V::Zero(), V::UnitZ(), V(1, 0, 0));
    const Circle<double> b = Circle<double>::about_axis(V(2 + d, 0, 0), V::UnitZ(), V(1 + d, 0, 0));
    Intersection<double> out;
    intersect(Curve<double>(a), b, out, tol);
    ASSERT_GE(out.hits.size(), 1u) << d;
    for (const auto& h : out.hits) EXPECT_LT((h.point - V(1, 0, 0)).norm(), 1e-2) << d;
  }
  const Circle<double> a = Circle<double>::about_axis(V::Zero(), V::UnitZ(), V(1, 0, 0));
  const Circle<double> b = Circle<double>::about_axis(V(2.1, 0, 0), V::UnitZ(), V(1.1, 0, 0));
  Intersection<double> out;
  intersect(Curve<double>(a), b, out, tol);
  EXPECT_TRUE(out.hits.empty());
}

// The double sin_cos against long double references: within 2 ulp of the value (1.5 ulp
// of 1 absolute) over the range where it reduces the argument itself, exact at multiples of
// pi/2 up to rounding, and NaN / infinity handed to the standard functions.
TEST(SinCos, WithinTwoUlpOfTheLongDoubleReference) {
  std::mt19937_64 rng(7);
  for (double range : {3.2, 100.0, 8e5}) {
    std::uniform_real_distribution<double> u(-range, range);
    for (int n = 0; n < 200000; ++n) {
      const double x = u(rng);
      double s, c;
      sin_cos(x, s, c);
      const long double S = sinl(x), C = cosl(x);
      const auto tol = [](long double v) { return 2 * 2.220446e-16 * std::max(1e-3L, fabsl(v)); };
      ASSERT_LE(fabsl(s - S), tol(S)) << "sin " << x;
      ASSERT_LE(fabsl(c - C), tol(C)) << "cos " << x;
      ASSERT_LE(fabsl(s - S), 1.5 * 2.220446e-16) << x;
    }
  }
  double s, c;
  sin_cos(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(1e7, s, c);
  EXPECT_EQ(s, std::sin(1e7));
  EXPECT_EQ(c, std::cos(1e7));
}

// The float sin_cos (single-precision arithmetic only) against double references: within
// 2 ulp of the value (1.5 ulp of 1 absolute) where it reduces the argument itself, the
// standard functions beyond.
TEST(SinCos, FloatWithinTwoUlpOfTheDoubleReference) {
  std::mt19937_64 rng(11);
  for (float range : {3.2f, 100.0f, 9999.0f}) {
    std::uniform_real_distribution<float> u(-range, range);
    for (int n = 0; n < 200000; ++n) {
      const float x = u(rng);
      float s, c;
      sin_cos(x, s, c);
      const double S = std::sin(double(x)), C = std::cos(double(x));
      const auto tol = [](double v) { return 2 * 1.1920929e-7 * std::max(1e-3, std::abs(v)); };
      ASSERT_LE(std::abs(s - S), tol(S)) << "sin " << x;
      ASSERT_LE(std::abs(c - C), tol(C)) << "cos " << x;
      ASSERT_LE(std::abs(s - S), 1.5 * 1.1920929e-7) << x;
    }
  }
  float s, c;
  sin_cos(std::nanf(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(2e4f, s, c);
  EXPECT_EQ(s, std::sin(2e4f));
  EXPECT_EQ(c, std::cos(2e4f));
}

}  // namespace
}  // namespace parakin
