// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Real roots of polynomials of degree at most four: closed form (Ferrari, Cardano) in
/// double, Newton-polished on the polynomial, the last step in the caller's Scalar so that
/// ceres::Jet derivatives follow (implicit function theorem). Bounded time, no allocation.

#include <algorithm>

#include "parakin/core/static_vector.hpp"

namespace parakin {

/// Sine of the angle below which two directions count as parallel (or perpendicular, for
/// a cosine): what the scalar's round-off can still resolve.
template <class Scalar>
double parallel_tolerance() {
  return value_of(Constants<Scalar>::tiny());
}

/// A polynomial c[0] + c[1] u + ... + c[N] u^N of formal degree N (leading coefficients may
/// be zero), stored inline.
template <class Scalar, int N>
struct Poly {
  std::array<Scalar, N + 1> c{};  ///< coefficients, constant term first; zero by default

  /// The value at `u` (Horner).
  Scalar operator()(const Scalar& u) const {
    Scalar r = c[N];
    for (int k = N - 1; k >= 0; --k) r = r * u + c[k];
    return r;
  }
  /// Sum, difference and scaling, coefficient by coefficient.
  ///@{
  Poly operator+(const Poly& o) const {
    Poly r;
    for (int k = 0; k <= N; ++k) r.c[k] = c[k] + o.c[k];
    return r;
  }
  Poly operator-(const Poly& o) const {
    Poly r;
    for (int k = 0; k <= N; ++k) r.c[k] = c[k] - o.c[k];
    return r;
  }
  Poly operator*(const Scalar& s) const {
    Poly r;
    for (int k = 0; k <= N; ++k) r.c[k] = c[k] * s;
    return r;
  }
  ///@}
  /// Largest coefficient magnitude (value part).
  double scale() const {
    double m = 0;
    for (const Scalar& x : c) m = std::max(m, double(std::abs(value_of(x))));
    return m;
  }
};

/// Quadratic and quartic, the degrees the intersections produce.
///@{
template <class Scalar>
using Poly2 = Poly<Scalar, 2>;
template <class Scalar>
using Poly4 = Poly<Scalar, 4>;
///@}

/// The product, of formal degree N + M.
template <class Scalar, int N, int M>
Poly<Scalar, N + M> operator*(const Poly<Scalar, N>& a, const Poly<Scalar, M>& b) {
  Poly<Scalar, N + M> r;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; j <= M; ++j) r.c[i + j] += a.c[i] * b.c[j];
  return r;
}

/// Widen a polynomial to a higher formal degree (zero leading coefficients).
template <int M, class Scalar, int N>
Poly<Scalar, M> widen(const Poly<Scalar, N>& p) {
  static_assert(M >= N, "widen to a lower degree");
  Poly<Scalar, M> r;
  for (int k = 0; k <= N; ++k) r.c[k] = p.c[k];
  return r;
}

/// A real root (or near miss) of a polynomial.
template <class Scalar>
struct PolyRoot {
  Scalar u{0};             ///< the root (or the near miss's real part)
  bool near_miss = false;  ///< a local minimum of |f| within the miss band, not a crossing
};

/// The roots real_roots() gives: at most four, the real roots first, then the near misses.
template <class Scalar>
using PolyRoots = StaticVector<PolyRoot<Scalar>, 8>;

namespace detail {

/// Effective degree after dropping leading coefficients negligible against the others.
template <class Scalar, int N>
int effective_degree(const Poly<Scalar, N>& f) {
  const double s = f.scale();
  int n = N;
  while (n > 0 && std::abs(value_of(f.c[n])) <= 1e-13 * s) --n;
  return n;
}

/// A root in double precision: real, or one of a complex-conjugate pair (im > 0).
struct RawRoot {
  double re = 0, im = 0;
};
using RawRoots = StaticVector<RawRoot, 4>;

/// Roots of x^2 + b x + c.
inline void monic_quadratic(double b, double c, RawRoots& out) {
  const double disc = 0.25 * b * b - c;
  if (disc >= 0) {
    const double r = std::sqrt(disc);
    const double q = b >= 0 ? -0.5 * b - r : -0.5 * b + r;  // no cancellation
    out.push_back({q, 0});
    out.push_back({q != 0 ? c / q : 0.0, 0});
  } else {
    out.push_back({-0.5 * b, std::sqrt(-disc)});
  }
}

/// Largest real root of x^3 + a x^2 + b x + c (Cardano, trigonometric form for three real
/// roots), and all roots.
inline double monic_cubic(double a, double b, double c, RawRoots* all) {
  const double a3 = a / 3.0;
  const double p = b - a * a3, q = 2.0 * a3 * a3 * a3 - a3 * b + c;  // t^3 + p t + q, x = t - a/3
  const double disc = 0.25 * q * q + p * p * p / 27.0;
  double largest;
  if (disc <= 0 && p < 0) {
    const double m = 2.0 * std::sqrt(-p / 3.0);
    const double arg = std::max(-1.0, std::min(1.0, 3.0 * q / (p * m)));
    const double th = std::acos(arg) / 3.0;
    const double t0 = m * std::cos(th), t1 = m * std::cos(th - 2.0943951023931957), t2 = m * std::cos(th - 4.1887902047863905);
    largest = std::max(t0, std::max(t1, t2)) - a3;
    if (all) {
      all->push_back({t0 - a3, 0});
      all->push_back({t1 - a3, 0});
      all->push_back({t2 - a3, 0});
    }
  } else {
    const double sq = std::sqrt(std::max(0.0, disc));
    const double u = std::cbrt(-0.5 * q + sq), v = std::cbrt(-0.5 * q - sq);
    largest = u + v - a3;
    if (all) {
      all->push_back({largest, 0});
      all->push_back({-0.5 * (u + v) - a3, 0.8660254037844386 * std::abs(u - v)});
    }
  }
  return largest;
}

/// Roots of x^4 + a x^3 + b x^2 + c x + d (Ferrari: the depressed quartic split into two
/// quadratics by a positive root of its resolvent cubic).
inline void monic_quartic(double a, double b, double c, double d, RawRoots& out) {
  const double a4 = 0.25 * a;
  const double p = b - 6.0 * a4 * a4, q = c - 2.0 * b * a4 + 8.0 * a4 * a4 * a4,
               r = d - c * a4 + b * a4 * a4 - 3.0 * a4 * a4 * a4 * a4;
  RawRoots y;
  if (std::abs(q) <= 1e-14 * (std::abs(p) * std::sqrt(std::abs(p)) + std::sqrt(std::abs(r)) * std::sqrt(std::sqrt(std::abs(r))) + 1e-300)) {
    RawRoots z;  // biquadratic: y^2 = z
    monic_quadratic(p, r, z);
    for (const RawRoot& zr : z) {
      if (zr.im == 0) {
        if (zr.re >= 0) {
          y.push_back({std::sqrt(zr.re), 0});
          y.push_back({-std::sqrt(zr.re), 0});
        } else {
          y.push_back({0, std::sqrt(-zr.re)});
        }
      } else {  // complex z: both square roots, one of each conjugate pair
        const double mod = std::hypot(zr.re, zr.im);
        const double re = std::sqrt(0.5 * (mod + zr.re)), im = std::sqrt(0.5 * (mod - zr.re));
        y.push_back({re, im});
        y.push_back({-re, im});
      }
    }
  } else {
    // Resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0 has a positive root.
    double m = monic_cubic(p, 0.25 * p * p - r, -0.125 * q * q, nullptr);
    for (int it = 0; it < 3; ++it) {  // polish
      const double f = ((m + p) * m + 0.25 * p * p - r) * m - 0.125 * q * q;
      const double df = (3.0 * m + 2.0 * p) * m + 0.25 * p * p - r;
      if (df == 0) break;
      m -= f / df;
    }
    m = std::max(m, 1e-300);
    const double s = std::sqrt(2.0 * m), t = q / (2.0 * s);
    monic_quadratic(s, 0.5 * p + m - t, y);
    monic_quadratic(-s, 0.5 * p + m + t, y);
  }
  for (const RawRoot& v : y) out.push_back({v.re - a4, v.im});
}

/// Newton polish of a real root in double, then one step in Scalar arithmetic, which
/// carries derivatives (implicit function theorem).
template <class Scalar>
Scalar polish(const Poly4<Scalar>& f, const Poly4<Scalar>& df, double x) {
  double c[5], d[4];
  for (int k = 0; k < 5; ++k) c[k] = value_of(f.c[k]);
  for (int k = 0; k < 4; ++k) d[k] = value_of(df.c[k]);
  for (int it = 0; it < 3; ++it) {
    const double fx = (((c[4] * x + c[3]) * x + c[2]) * x + c[1]) * x + c[0];
    const double dx = ((d[3] * x + d[2]) * x + d[1]) * x + d[0];
    if (dx == 0 || fx == 0) break;
    const double step = fx / dx;
    x -= step;
    if (std::abs(step) <= 1e-15 * (1 + std::abs(x))) break;
  }
  Scalar u(x);
  const Scalar du = df(u);
  if (value_of(du) != 0.0) u = u - f(u) / du;
  return u;
}

/// Derivative kept at formal degree four.
template <class Scalar>
Poly4<Scalar> derivative4(const Poly4<Scalar>& f) {
  Poly4<Scalar> d;
  for (int k = 1; k <= 4; ++k) d.c[k - 1] = Scalar(k) * f.c[k];
  return d;
}

}  // namespace detail

/// Real roots of f (formal degree N <= 4, effective degree after dropping negligible
/// leading coefficients), ascending, then its near misses: complex-conjugate pairs whose
/// imaginary part is within sqrt(band) give their real part: a tangency that noise pushed
/// apart by a distance d splits into a pair with imaginary part of order sqrt(d), so `band`
/// is that distance in units of u (0 disables them; callers verify each candidate). Closed
/// form (Ferrari, Cardano) in double, each root polished by Newton on f. Real-time safe.
template <class Scalar, int N>
void real_roots(const Poly<Scalar, N>& f_in, PolyRoots<Scalar>& roots, double band = 0.0) {
  static_assert(N >= 1 && N <= 4, "degree 1..4");
  roots.clear();
  const Poly4<Scalar> f = widen<4>(f_in);
  const int n = detail::effective_degree(f);
  if (n == 0) return;  // constant: no roots (identically zero is the caller's degenerate case)
  const double lead = value_of(f.c[n]);
  double k[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) k[i] = value_of(f.c[i]) / lead;
  detail::RawRoots raw;
  switch (n) {
    case 1: raw.push_back({-k[0], 0}); break;
    case 2: detail::monic_quadratic(k[1], k[0], raw); break;
    case 3: detail::monic_cubic(k[2], k[1], k[0], &raw); break;
    default: detail::monic_quartic(k[3], k[2], k[1], k[0], raw); break;
  }
  const Poly4<Scalar> df = detail::derivative4(f);
  double reals[4];
  int m = 0;
  for (const auto& r : raw) {
    if (r.im != 0) continue;
    int k = m++;  // insertion sort: at most four
    for (; k > 0 && reals[k - 1] > r.re; --k) reals[k] = reals[k - 1];
    reals[k] = r.re;
  }
  for (int k = 0; k < m; ++k) roots.push_back({detail::polish(f, df, reals[k]), false});
  if (band > 0)
    for (const auto& r : raw)
      if (r.im > 0 && r.im <= std::sqrt(band)) roots.push_back({Scalar(r.re), true});
}

}  // namespace parakin
