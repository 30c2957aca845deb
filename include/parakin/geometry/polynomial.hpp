// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Real roots of polynomials of degree at most four: closed form (Ferrari, Cardano) in the
/// scalar's plain value type (double for double and ceres::Jet, float for float: no double
/// arithmetic on a single-precision FPU), Newton-polished on the polynomial, the last step
/// in the caller's Scalar so that ceres::Jet derivatives follow (implicit function
/// theorem). Bounded time, no allocation.

#include <algorithm>

#include "parakin/core/static_vector.hpp"

namespace parakin {

/// Sine of the angle below which two directions count as parallel (or perpendicular, for
/// a cosine): what the scalar's round-off can still resolve.
template <class Scalar>
RealOf<Scalar> parallel_tolerance() {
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
  RealOf<Scalar> scale() const {
    using std::abs;
    RealOf<Scalar> m(0);
    for (const Scalar& x : c) m = std::max(m, RealOf<Scalar>(abs(value_of(x))));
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

/// RealOf<Scalar>, kept out of template argument deduction.
template <class Scalar>
struct NonDeducedReal {
  using type = RealOf<Scalar>;
};

/// Effective degree after dropping leading coefficients negligible against the others
/// (1e-13 relative in double, 5e-5 in float: some 450 units of round-off).
template <class Scalar, int N>
int effective_degree(const Poly<Scalar, N>& f) {
  using Real = RealOf<Scalar>;
  using std::abs;
  const Real s = f.scale();
  int n = N;
  while (n > 0 && abs(value_of(f.c[n])) <= by_precision<Real>(1e-13, 5e-5f) * s) --n;
  return n;
}

/// A root in the plain value type: real, or one of a complex-conjugate pair (im > 0).
template <class Real>
struct RawRoot {
  Real re{0}, im{0};
};
template <class Real>
using RawRoots = StaticVector<RawRoot<Real>, 4>;

/// Roots of x^2 + b x + c.
template <class Real>
void monic_quadratic(Real b, Real c, RawRoots<Real>& out) {
  using std::sqrt;
  const Real half(0.5);
  const Real disc = Real(0.25) * b * b - c;
  if (disc >= 0) {
    const Real r = sqrt(disc);
    const Real q = b >= 0 ? -half * b - r : -half * b + r;  // no cancellation
    out.push_back({q, Real(0)});
    out.push_back({q != 0 ? c / q : Real(0), Real(0)});
  } else {
    out.push_back({-half * b, sqrt(-disc)});
  }
}

/// Largest real root of x^3 + a x^2 + b x + c (Cardano, trigonometric form for three real
/// roots), and all roots.
template <class Real>
Real monic_cubic(Real a, Real b, Real c, RawRoots<Real>* all) {
  using std::abs;
  using std::acos;
  using std::cbrt;
  using std::cos;
  using std::sqrt;
  const Real a3 = a / Real(3);
  const Real p = b - a * a3, q = Real(2) * a3 * a3 * a3 - a3 * b + c;  // t^3 + p t + q, x = t - a/3
  const Real disc = Real(0.25) * q * q + p * p * p / Real(27);
  Real largest;
  if (disc <= 0 && p < 0) {
    const Real m = Real(2) * sqrt(-p / Real(3));
    const Real arg = std::max(Real(-1), std::min(Real(1), Real(3) * q / (p * m)));
    const Real th = acos(arg) / Real(3);
    const Real t0 = m * cos(th), t1 = m * cos(th - Real(2.0943951023931957)),
               t2 = m * cos(th - Real(4.1887902047863905));
    largest = std::max(t0, std::max(t1, t2)) - a3;
    if (all) {
      all->push_back({t0 - a3, Real(0)});
      all->push_back({t1 - a3, Real(0)});
      all->push_back({t2 - a3, Real(0)});
    }
  } else {
    const Real sq = sqrt(std::max(Real(0), disc));
    const Real u = cbrt(Real(-0.5) * q + sq), v = cbrt(Real(-0.5) * q - sq);
    largest = u + v - a3;
    if (all) {
      all->push_back({largest, Real(0)});
      all->push_back({Real(-0.5) * (u + v) - a3, Real(0.8660254037844386) * abs(u - v)});
    }
  }
  return largest;
}

/// Roots of x^4 + a x^3 + b x^2 + c x + d (Ferrari: the depressed quartic split into two
/// quadratics by a positive root of its resolvent cubic).
template <class Real>
void monic_quartic(Real a, Real b, Real c, Real d, RawRoots<Real>& out) {
  using std::abs;
  using std::hypot;
  using std::sqrt;
  // A positive floor far below any coefficient's scale (a guard against dividing by zero).
  const Real floor = by_precision<Real>(1e-300, 1e-30f);
  const Real a4 = Real(0.25) * a;
  const Real p = b - Real(6) * a4 * a4, q = c - Real(2) * b * a4 + Real(8) * a4 * a4 * a4,
             r = d - c * a4 + b * a4 * a4 - Real(3) * a4 * a4 * a4 * a4;
  RawRoots<Real> y;
  if (abs(q) <=
      by_precision<Real>(1e-14, 5e-6f) * (abs(p) * sqrt(abs(p)) + sqrt(abs(r)) * sqrt(sqrt(abs(r))) + floor)) {
    RawRoots<Real> z;  // biquadratic: y^2 = z
    monic_quadratic(p, r, z);
    for (const RawRoot<Real>& zr : z) {
      if (zr.im == 0) {
        if (zr.re >= 0) {
          y.push_back({sqrt(zr.re), Real(0)});
          y.push_back({-sqrt(zr.re), Real(0)});
        } else {
          y.push_back({Real(0), sqrt(-zr.re)});
        }
      } else {  // complex z: both square roots, one of each conjugate pair
        const Real mod = hypot(zr.re, zr.im);
        const Real re = sqrt(Real(0.5) * (mod + zr.re)), im = sqrt(Real(0.5) * (mod - zr.re));
        y.push_back({re, im});
        y.push_back({-re, im});
      }
    }
  } else {
    // Resolvent m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0 has a positive root.
    Real m = monic_cubic<Real>(p, Real(0.25) * p * p - r, Real(-0.125) * q * q, nullptr);
    for (int it = 0; it < 3; ++it) {  // polish
      const Real f = ((m + p) * m + Real(0.25) * p * p - r) * m - Real(0.125) * q * q;
      const Real df = (Real(3) * m + Real(2) * p) * m + Real(0.25) * p * p - r;
      if (df == 0) break;
      m -= f / df;
    }
    m = std::max(m, floor);
    const Real s = sqrt(Real(2) * m), t = q / (Real(2) * s);
    monic_quadratic(s, Real(0.5) * p + m - t, y);
    monic_quadratic(-s, Real(0.5) * p + m + t, y);
  }
  for (const RawRoot<Real>& v : y) out.push_back({v.re - a4, v.im});
}

/// Newton polish of a real root in the plain value type, then one step in Scalar
/// arithmetic, which carries derivatives (implicit function theorem).
template <class Scalar>
Scalar polish(const Poly4<Scalar>& f, const Poly4<Scalar>& df, RealOf<Scalar> x) {
  using Real = RealOf<Scalar>;
  using std::abs;
  Real c[5], d[4];
  for (int k = 0; k < 5; ++k) c[k] = value_of(f.c[k]);
  for (int k = 0; k < 4; ++k) d[k] = value_of(df.c[k]);
  for (int it = 0; it < 3; ++it) {
    const Real fx = (((c[4] * x + c[3]) * x + c[2]) * x + c[1]) * x + c[0];
    const Real dx = ((d[3] * x + d[2]) * x + d[1]) * x + d[0];
    if (dx == 0 || fx == 0) break;
    const Real step = fx / dx;
    x -= step;
    if (abs(step) <= by_precision<Real>(1e-15, 5e-7f) * (1 + abs(x))) break;
  }
  Scalar u(x);
  const Scalar du = df(u);
  if (value_of(du) != 0) u = u - f(u) / du;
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
/// form (Ferrari, Cardano) in the plain value type, each root polished by Newton on f.
/// Real-time safe.
template <class Scalar, int N>
void real_roots(const Poly<Scalar, N>& f_in, PolyRoots<Scalar>& roots,
                typename detail::NonDeducedReal<Scalar>::type band = 0) {
  static_assert(N >= 1 && N <= 4, "degree 1..4");
  using Real = RealOf<Scalar>;
  using std::sqrt;
  roots.clear();
  const Poly4<Scalar> f = widen<4>(f_in);
  const int n = detail::effective_degree(f);
  if (n == 0) return;  // constant: no roots (identically zero is the caller's degenerate case)
  const Real lead = value_of(f.c[n]);
  Real k[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) k[i] = value_of(f.c[i]) / lead;
  detail::RawRoots<Real> raw;
  switch (n) {
    case 1:
      raw.push_back({-k[0], Real(0)});
      break;
    case 2:
      detail::monic_quadratic(k[1], k[0], raw);
      break;
    case 3:
      detail::monic_cubic(k[2], k[1], k[0], &raw);
      break;
    default:
      detail::monic_quartic(k[3], k[2], k[1], k[0], raw);
      break;
  }
  const Poly4<Scalar> df = detail::derivative4(f);
  Real reals[4];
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
      if (r.im > 0 && r.im <= sqrt(band)) roots.push_back({Scalar(r.re), true});
}

}  // namespace parakin
