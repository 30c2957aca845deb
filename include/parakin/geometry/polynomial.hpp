#pragma once
/// Real roots of polynomials of degree at most four, by monotone bracketing: the critical
/// points (roots of the derivative, found the same way one degree down) split the line into
/// intervals on which the polynomial is monotone, so each holds at most one root, found by
/// safeguarded Newton iteration. Real arithmetic only (works for ceres::Jet: decisions use
/// the value part, the last Newton step carries the derivatives), bounded iterations, no
/// allocation. The critical points double as the "near misses" of a tangency that noise
/// has pushed apart: a local minimum of |f| close to zero.

#include <algorithm>

#include "parakin/core/static_vector.hpp"

namespace parakin {

/// Coefficients c[0] + c[1] u + ... + c[N] u^N.
template <class Scalar, int N>
struct Poly {
  std::array<Scalar, N + 1> c{};

  Scalar operator()(const Scalar& u) const {
    Scalar r = c[N];
    for (int k = N - 1; k >= 0; --k) r = r * u + c[k];
    return r;
  }
  Poly<Scalar, N - 1> derivative() const {
    Poly<Scalar, N - 1> d;
    for (int k = 1; k <= N; ++k) d.c[k - 1] = Scalar(k) * c[k];
    return d;
  }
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
  /// Largest coefficient magnitude (value part).
  double scale() const {
    double m = 0;
    for (const Scalar& x : c) m = std::max(m, std::abs(value_of(x)));
    return m;
  }
};

template <class Scalar>
using Poly2 = Poly<Scalar, 2>;
template <class Scalar>
using Poly4 = Poly<Scalar, 4>;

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
  Scalar u{0};
  bool near_miss = false;  ///< a local minimum of |f| within the miss band, not a crossing
};

template <class Scalar>
using PolyRoots = StaticVector<PolyRoot<Scalar>, 8>;

namespace detail {

/// Root of a polynomial that is monotone on [lo, hi] with a sign change there.
template <class Scalar>
Scalar monotone_root(const Poly4<Scalar>& f, const Poly4<Scalar>& df, double lo, double hi, double flo) {
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it) {
    const double fx = value_of(f(Scalar(x)));
    if (fx == 0.0) break;
    if ((fx < 0) == (flo < 0)) lo = x; else hi = x;
    const double d = value_of(df(Scalar(x)));
    double xn = d != 0.0 ? x - fx / d : 0.5 * (lo + hi);
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
    const bool done = std::abs(xn - x) <= 1e-15 * (1.0 + std::abs(x)) || hi - lo <= 1e-15 * (1.0 + std::abs(x));
    x = xn;
    if (done) break;
  }
  // One Newton step in full Scalar arithmetic carries derivatives (implicit function theorem).
  Scalar u(x);
  const Scalar d = df(u);
  if (value_of(d) != 0.0) u = u - f(u) / d;
  return u;
}

/// Effective degree after dropping leading coefficients negligible against the others.
template <class Scalar, int N>
int effective_degree(const Poly<Scalar, N>& f) {
  const double s = f.scale();
  int n = N;
  while (n > 0 && std::abs(value_of(f.c[n])) <= 1e-13 * s) --n;
  return n;
}

template <class Scalar, int N>
Poly<Scalar, N> truncated(const Poly<Scalar, N>& f, int degree) {
  Poly<Scalar, N> r = f;
  for (int k = degree + 1; k <= N; ++k) r.c[k] = Scalar(0);
  return r;
}

}  // namespace detail

namespace detail {

/// Derivative kept at formal degree four.
template <class Scalar>
Poly4<Scalar> derivative4(const Poly4<Scalar>& f) {
  Poly4<Scalar> d;
  for (int k = 1; k <= 4; ++k) d.c[k - 1] = Scalar(k) * f.c[k];
  return d;
}

template <class Scalar>
void roots_of_degree(const Poly4<Scalar>& f, int n, PolyRoots<Scalar>& roots, double band) {
  roots.clear();
  if (n == 0) return;  // constant: no roots (identically zero is the caller's degenerate case)
  const Poly4<Scalar> df = derivative4(f);
  if (n == 1) {
    roots.push_back({-f.c[0] / f.c[1], false});
    return;
  }
  if (n == 2) {
    // Stable quadratic formula; a non-crossing vertex within the band is a near miss.
    using std::sqrt;
    const Scalar a = f.c[2], b = f.c[1], c = f.c[0];
    const Scalar disc = b * b - Scalar(4) * a * c;
    if (value_of(disc) >= 0) {
      const Scalar sq = sqrt(disc);
      const Scalar q = value_of(b) >= 0 ? -(b + sq) / Scalar(2) : -(b - sq) / Scalar(2);
      Scalar r1 = q / a;
      Scalar r2 = value_of(q) != 0.0 ? c / q : r1;
      if (value_of(r1) > value_of(r2)) std::swap(r1, r2);
      roots.push_back({r1, false});
      roots.push_back({r2, false});
    } else {
      const Scalar v = -b / (Scalar(2) * a);
      if (std::abs(value_of(f(v))) <= std::abs(value_of(a)) * band * band) roots.push_back({v, true});
    }
    return;
  }
  // Degree 3 or 4: critical points from the derivative, then one root per monotone interval.
  PolyRoots<Scalar> crit;
  roots_of_degree(df, n - 1, crit, 0.0);
  StaticVector<double, 8> breaks;
  for (const auto& r : crit) breaks.push_back(value_of(r.u));
  std::sort(breaks.begin(), breaks.end());
  double bound = 0;  // Cauchy bound on the roots
  for (int k = 0; k < n; ++k) bound = std::max(bound, std::abs(value_of(f.c[k]) / value_of(f.c[n])));
  bound += 1.0;
  StaticVector<double, 8> pts;
  pts.push_back(-bound);
  for (double b : breaks)
    if (b > -bound && b < bound) pts.push_back(b);
  pts.push_back(bound);
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const double lo = pts[k], hi = pts[k + 1];
    const double flo = value_of(f(Scalar(lo))), fhi = value_of(f(Scalar(hi)));
    if (flo == 0.0) {
      if (k == 0) roots.push_back({Scalar(lo), false});
      continue;
    }
    if (fhi == 0.0) {
      roots.push_back({Scalar(hi), false});
      continue;
    }
    if ((flo < 0) != (fhi < 0)) roots.push_back({monotone_root(f, df, lo, hi, flo), false});
  }
  if (band > 0) {
    const Poly4<Scalar> d2 = derivative4(df);
    for (double b : breaks) {
      const double fb = value_of(f(Scalar(b))), f2 = value_of(d2(Scalar(b)));
      if (fb * f2 > 0 && std::abs(fb) <= 0.5 * std::abs(f2) * band * band) roots.push_back({Scalar(b), true});
    }
  }
}

}  // namespace detail

/// Real roots of f (formal degree N <= 4) in ascending order, then the near misses: each
/// critical point c where |f| has a local minimum that does not reach zero and
/// |f(c)| <= 0.5 |f''(c)| band^2 (band in units of u; 0 disables them).
template <class Scalar, int N>
void real_roots(const Poly<Scalar, N>& f, PolyRoots<Scalar>& roots, double band = 0.0) {
  static_assert(N >= 1 && N <= 4, "degree 1..4");
  const Poly4<Scalar> f4 = widen<4>(f);
  const int n = detail::effective_degree(f4);
  detail::roots_of_degree(detail::truncated(f4, n), n, roots, band);
}

}  // namespace parakin
