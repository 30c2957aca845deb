// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Every placement of three points, one on each of three curves (circles or lines), at
/// given mutual distances: the 2-2-2 forward displacement (thesis 2.2.6, Table 2.4), where
/// each branch end is on the circle (or line) of its one unsensed joint and the platform
/// fixes the three distances.
///
/// On curve i, x_i = X_i(u_i) / w_i(u_i) (curve.hpp: quadratic numerators); each distance
/// condition |x_i - x_j|^2 = d_ij^2 times w_i w_j is biquadratic, F_ij(u_i, u_j) = 0.
/// Eliminating u_1 and u_2 leaves one polynomial of degree 16 in u_0 (lower when lines take
/// part; see eliminant()). With u_0 = tan(sigma/2) it is, times cos^16(sigma/2), a
/// trigonometric polynomial T of degree 8 in sigma: sampled at 32 angles around the whole
/// curve (homogeneous in sin and cos of sigma/2, so sigma = pi is an ordinary point), its 17
/// coefficients come from one DFT. Its real roots are the real eigenvalues of a companion
/// matrix, so none can be skipped the way a scan or an iteration skips one; each is then
/// polished by Newton on the series itself (companion eigenvalues lose accuracy where
/// roots bunch), and a near-real pair, which two nearly coincident roots can become, gives
/// seeds about its angle. Each root is carried back to u_1 and u_2; callers refine the
/// candidates on the original equations. The eliminant is computed in double for every
/// scalar (its roots crowd below single precision near a branch singularity); only the
/// 2-2-2 sensing, three readings missing, comes here.
/// Real-time safe: fixed-size matrices, no allocation.

#include <complex>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "parakin/geometry/curve.hpp"

namespace parakin {

/// A candidate placement: the three points, and how well they satisfy the distance
/// conditions before any polishing (largest |d_ij^2 - |x_i - x_j|^2| / scale^2).
template <class Scalar>
struct ThreeCurvesCandidate {
  std::array<Vector3<Scalar>, 3> x;  ///< x[i] on curve i (the curves' frame and length unit)
  double residual = 0;               ///< dimensionless (squared lengths per scale^2)
  bool near_double = false;          ///< from a complex pair close to the real axis (a near tangency)
};

/// What three_curves() found.
template <class Scalar>
struct ThreeCurvesResult {
  /// Not yet polished; more than fit here set `degenerate`.
  StaticVector<ThreeCurvesCandidate<Scalar>, 128> candidates;
  int degree = 0;  ///< degree of the eliminant that was solved
  /// Largest estimated error (rad) of a real root: the round-off of the eliminant's samples
  /// over its slope there. Where roots crowd, or the first point passes near another
  /// circle's axis (that circle's points at the right distance then barely depend on it),
  /// the roots are rough to this much and the pairs found from them may lie outside the
  /// refinement's reach of their modes.
  double root_error = 0;
  int real_roots = 0;  ///< real eigenvalues (a line's point at infinity left out)
  /// The eliminant vanished identically (a continuum or a degenerate design), or more
  /// candidates than fit in `candidates` (modes may be missing).
  bool degenerate = false;
};

namespace detail {

/// Biquadratic F[k][l]: coefficient of u_i^k u_j^l.
using Biquadratic = std::array<std::array<double, 3>, 3>;

/// Quadratic numerators of one curve about origin o, lengths in units of `scale`: X(v)
/// (vector), w(v), and S(v) = |x - o|^2 w(v). A circle keeps its half-angle parameter
/// (v = u); a line is re-parameterised about its point nearest o, in steps of `reach`
/// (the distance within which its solutions lie), so that its roots spread over the circle
/// of the sampling instead of bunching near one angle.
template <class Scalar>
struct QuadraticCurve {
  std::array<Eigen::Vector3d, 3> X;
  std::array<double, 3> w, S;
  Vector3<Scalar> line_origin, line_step;

  Vector3<Scalar> point(const Curve<Scalar>& curve, double v) const {
    return curve.is_circle() ? curve.point(Scalar(v)) : Vector3<Scalar>(line_origin + Scalar(v) * line_step);
  }
};

template <class Scalar>
QuadraticCurve<Scalar> quadratic_curve(const Curve<Scalar>& curve, const Eigen::Vector3d& o, double scale,
                                       double reach) {
  QuadraticCurve<Scalar> q;
  if (curve.is_circle()) {
    const Poly2<Scalar> w = curve.w(), S = curve.squared_distance(o.cast<Scalar>());
    for (int k = 0; k < 3; ++k) {
      q.w[k] = value_of(w.c[k]);
      q.S[k] = double(value_of(S.c[k])) / (scale * scale);
      for (int axis = 0; axis < 3; ++axis)
        q.X[k][axis] = double(value_of(curve.linear(Vector3<Scalar>::Unit(axis), Scalar(-o[axis])).c[k])) / scale;
    }
    return q;
  }
  const Line<Scalar>& l = curve.line();
  const Vector3<Scalar> o_s = o.cast<Scalar>();
  q.line_origin = l.point + l.direction * l.direction.dot(o_s - l.point);
  q.line_step = l.direction * Scalar(reach);
  Eigen::Vector3d x0, x1;
  for (int axis = 0; axis < 3; ++axis) {
    x0[axis] = double(value_of(q.line_origin[axis] - o_s[axis])) / scale;
    x1[axis] = double(value_of(q.line_step[axis])) / scale;
  }
  q.X = {x0, x1, Eigen::Vector3d::Zero()};
  q.w = {1, 0, 0};
  q.S = {x0.squaredNorm(), 2 * x0.dot(x1), x1.squaredNorm()};
  return q;
}

/// (|x_i|^2 + |x_j|^2 - 2 x_i.x_j - d^2) w_i w_j, biquadratic in (u_i, u_j).
template <class Scalar>
Biquadratic distance_condition(const QuadraticCurve<Scalar>& a, const QuadraticCurve<Scalar>& b, double d2) {
  Biquadratic F;
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l)
      F[k][l] = a.S[k] * b.w[l] + b.S[l] * a.w[k] - 2 * a.X[k].dot(b.X[l]) - d2 * a.w[k] * b.w[l];
  return F;
}

/// F at u_i = s/c, times c^2, as a quadratic in u_j.
inline std::array<double, 3> restrict_first(const Biquadratic& F, double s, double c) {
  std::array<double, 3> r{};
  const double h[3] = {c * c, s * c, s * s};
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l) r[l] += F[k][l] * h[k];
  return r;
}

/// The roots of c[2] u^2 + c[1] u + c[0] as homogeneous pairs (alpha_i : beta_i), with the
/// factor k such that the quadratic is k (beta_1 u - alpha_1)(beta_2 u - alpha_2): u = alpha
/// / beta, beta = 0 for a root at infinity. Stable: the larger end coefficient leads.
struct HomogeneousRoots {
  std::complex<double> alpha[2], beta[2], k;
};

inline HomogeneousRoots homogeneous_roots(const std::array<double, 3>& c) {
  using Cplx = std::complex<double>;
  HomogeneousRoots r;
  const bool forward = std::abs(c[2]) >= std::abs(c[0]);
  // Monic in the leading variable: x^2 + b x + e, x = u (forward) or 1/u.
  const double lead = forward ? c[2] : c[0];
  if (lead == 0) {  // c[0] = c[2] = 0: c[1] u, roots 0 and infinity
    r.alpha[0] = 0, r.beta[0] = 1, r.alpha[1] = -1, r.beta[1] = 0;
    r.k = c[1];
    return r;
  }
  const double b = c[1] / lead, e = (forward ? c[0] : c[2]) / lead;
  const Cplx disc = std::sqrt(Cplx(0.25 * b * b - e));
  const Cplx big = -0.5 * b + (b > 0 ? -disc : disc);
  const Cplx x[2] = {big, big != 0.0 ? Cplx(e) / big : Cplx(0)};
  r.k = lead;
  for (int i = 0; i < 2; ++i) {
    if (forward) {
      r.alpha[i] = x[i], r.beta[i] = 1;  // c2 (u - x1)(u - x2)
    } else {
      r.alpha[i] = -1, r.beta[i] = -x[i];  // c0 (1 - x1 u)(1 - x2 u)
    }
  }
  return r;
}

/// F(alpha/beta, gamma/delta) beta^2 delta^2.
inline std::complex<double> evaluate_homogeneous(const Biquadratic& F, std::complex<double> alpha,
                                                 std::complex<double> beta, std::complex<double> gamma,
                                                 std::complex<double> delta) {
  const std::complex<double> x[3] = {beta * beta, alpha * beta, alpha * alpha},
                             y[3] = {delta * delta, gamma * delta, gamma * gamma};
  std::complex<double> r = 0;
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l) r += F[k][l] * x[k] * y[l];
  return r;
}

/// The eliminant at u_0 = s/c, times c^16 (homogeneous in s, c):
/// Res_{u1}(F01(u0, u1), Res_{u2}(F02(u0, u2), F12(u1, u2))). With the roots of the first
/// two (the points of curves 1 and 2 at the right distances from x_0, complex when there are
/// none) it is k_1^4 k_2^4 times the product of F12 over the four pairs: the closure error
/// of the third edge, evaluated without the cancellation of a determinant.
inline double eliminant(const Biquadratic& F01, const Biquadratic& F02, const Biquadratic& F12, double s, double c) {
  const HomogeneousRoots r1 = homogeneous_roots(restrict_first(F01, s, c));
  const HomogeneousRoots r2 = homogeneous_roots(restrict_first(F02, s, c));
  std::complex<double> product = std::pow(r1.k, 4) * std::pow(r2.k, 4);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) product *= evaluate_homogeneous(F12, r1.alpha[i], r1.beta[i], r2.alpha[j], r2.beta[j]);
  return product.real();
}

/// Real roots of c[2] u^2 + c[1] u + c[0] (also of degree 1); a complex pair whose
/// imaginary part is within `band` (relative) gives its real part.
inline int quadratic_roots(const std::array<double, 3>& c, double band, double out[2]) {
  const double s = std::max({std::abs(c[0]), std::abs(c[1]), std::abs(c[2])});
  if (s == 0) return 0;
  if (std::abs(c[2]) <= 1e-12 * s) {
    if (std::abs(c[1]) <= 1e-12 * s) return 0;
    out[0] = -c[0] / c[1];
    return 1;
  }
  const double b = c[1] / c[2], k = c[0] / c[2], disc = 0.25 * b * b - k;
  if (disc < 0) {
    if (std::sqrt(-disc) > band * (1 + std::abs(b))) return 0;
    out[0] = -0.5 * b;
    return 1;
  }
  const double r = std::sqrt(disc), big = -0.5 * b - std::copysign(r, b);
  out[0] = big;
  out[1] = big != 0 ? k / big : 0.0;
  return 2;
}

inline double evaluate(const Biquadratic& F, double u, double v) {
  double r = 0;
  for (int k = 2; k >= 0; --k) r = r * u + ((F[k][2] * v + F[k][1]) * v + F[k][0]);
  return r;
}

}  // namespace detail

/// All candidate placements of points on curves c[0], c[1], c[2] with |x_1 - x_2| = d[0],
/// |x_0 - x_2| = d[1], |x_0 - x_1| = d[2] (d indexed by the curve opposite the edge).
/// `scale` is a characteristic length (for conditioning); candidates whose residual exceeds
/// `accept` are dropped.
template <class Scalar>
void three_curves(const std::array<Curve<Scalar>, 3>& c, const Vector3<Scalar>& d, double scale,
                  ThreeCurvesResult<Scalar>& out, double accept = 1e-3) {
  using Cplx = std::complex<double>;
  const double pi = Constants<double>::pi();
  out = ThreeCurvesResult<Scalar>{};
  // Origin: the centroid of the circles' centres (of the lines' points, for lines).
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vector3<Scalar> x = c[i].is_circle() ? c[i].circle().centre : c[i].line().point;
    for (int k = 0; k < 3; ++k) o[k] += double(value_of(x[k])) / 3.0;
  }
  double reach = double(std::max({value_of(d[0]), value_of(d[1]), value_of(d[2])}));
  for (int i = 0; i < 3; ++i)
    if (c[i].is_circle()) {
      const Vector3<Scalar> x = c[i].circle().centre;
      double dist = 0;
      for (int k = 0; k < 3; ++k) dist += square(double(value_of(x[k])) - o[k]);
      reach = std::max(reach, std::sqrt(dist) + double(value_of(c[i].circle().radius)));
    }
  detail::QuadraticCurve<Scalar> q[3];
  for (int i = 0; i < 3; ++i) q[i] = detail::quadratic_curve(c[i], o, scale, reach);
  const auto d2 = [&](int k) { return square(double(value_of(d[k])) / scale); };
  const detail::Biquadratic F01 = detail::distance_condition(q[0], q[1], d2(2));
  const detail::Biquadratic F02 = detail::distance_condition(q[0], q[2], d2(1));
  const detail::Biquadratic F12 = detail::distance_condition(q[1], q[2], d2(0));

  // T(sigma) = eliminant(sin(sigma/2), cos(sigma/2)) = sum_{n=-8..8} t_n e^(i n sigma).
  constexpr int N = 32;  // > 17 coefficients: no aliasing
  std::array<double, N> T;
  for (int m = 0; m < N; ++m) {
    const double half = pi * m / N;
    T[m] = detail::eliminant(F01, F02, F12, std::sin(half), std::cos(half));
  }
  // P(z) = z^8 T: coefficient j is t_(j-8).
  std::array<Cplx, 17> P;
  double biggest = 0;
  for (int j = 0; j <= 16; ++j) {
    Cplx sum = 0;
    for (int m = 0; m < N; ++m) sum += T[m] * std::polar(1.0, -2 * pi * m * (j - 8) / N);
    P[j] = sum / double(N);
    biggest = std::max(biggest, std::abs(P[j]));
  }
  if (!(biggest > 0)) {
    out.degenerate = true;
    return;
  }
  // The real roots as eigenvalues: with u = tan((sigma - delta)/2), (1 + u^2)^8 T is a real
  // polynomial of degree 16 in u, sum_n t_n e^(i n delta) (1 + iu)^(8+n) (1 - iu)^(8-n). Its
  // leading coefficient is T(pi + delta); of eight turns delta, the one that makes it
  // largest keeps every root finite.
  const auto T_at = [&](double sigma) {
    Cplx value = 0;
    for (int n = 1; n <= 8; ++n) value += P[8 + n] * std::polar(1.0, n * sigma);
    return P[8].real() + 2 * value.real();
  };
  double delta = 0;
  for (int k = 1; k < 8; ++k)
    if (std::abs(T_at(pi + k * pi / 4)) > std::abs(T_at(pi + delta))) delta = k * pi / 4;
  std::array<double, 17> Q{};
  {
    std::array<std::array<Cplx, 17>, 17> plus{}, minus{};  // (1 + iu)^k, (1 - iu)^k
    plus[0][0] = minus[0][0] = 1;
    for (int k = 1; k <= 16; ++k)
      for (int j = 0; j <= k; ++j) {
        const Cplx lower = j > 0 ? plus[k - 1][j - 1] : Cplx(0), lower_m = j > 0 ? minus[k - 1][j - 1] : Cplx(0);
        plus[k][j] = plus[k - 1][j] + Cplx(0, 1) * lower;
        minus[k][j] = minus[k - 1][j] - Cplx(0, 1) * lower_m;
      }
    for (int n = -8; n <= 8; ++n) {
      const Cplx t = P[8 + n] * std::polar(1.0, n * delta);
      for (int i = 0; i <= 8 + n; ++i)
        for (int j = 0; j <= 8 - n; ++j) Q[i + j] += (t * plus[8 + n][i] * minus[8 - n][j]).real();
    }
  }
  out.degree = 16;
  while (out.degree > 0 && std::abs(Q[out.degree]) <= 1e-13 * biggest) --out.degree;
  if (out.degree == 0) return;
  using Companion = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 16, 16>;
  Companion M = Companion::Zero(out.degree, out.degree);
  for (int k = 0; k < out.degree; ++k) M(0, k) = -Q[out.degree - 1 - k] / Q[out.degree];
  for (int k = 1; k < out.degree; ++k) M(k, k - 1) = 1;
  Eigen::EigenSolver<Companion> eig(M, false);
  if (eig.info() != Eigen::Success) {
    out.degenerate = true;
    return;
  }

  double noise = 0;  // the round-off of T, relative to its largest sample
  for (int m = 0; m < N; ++m) noise = std::max(noise, std::abs(T[m]));
  noise *= 1e-15;
  // T and dT/dsigma from the series.
  const auto series = [&](double sigma, double& f, double& df) {
    Cplx value = 0, slope = 0;
    for (int n = 1; n <= 8; ++n) {
      const Cplx term = P[8 + n] * std::polar(1.0, n * sigma);
      value += term;
      slope += double(n) * term;
    }
    f = P[8].real() + 2 * value.real();
    df = -2 * slope.imag();
  };
  // Newton on the series: the eigenvalues of a companion matrix lose accuracy where roots
  // bunch together; the series itself does not.
  const auto polish = [&](double sigma) {
    for (int it = 0; it < 8; ++it) {
      double f, df;
      series(sigma, f, df);
      const double step = df != 0 ? f / df : 0.0;
      if (!(std::abs(step) < 0.05)) break;  // not converging here: keep the estimate
      sigma -= step;
      if (std::abs(step) < 1e-15) break;
    }
    return sigma;
  };
  /// exact: a polished real eigenvalue; estimate: a real eigenvalue that polishing moved
  /// far (possibly onto a neighbour); seed: about a near-real pair. Tried in that order.
  enum class AngleKind { exact, estimate, seed };
  struct Angle {
    double sigma;
    AngleKind kind;
  };
  StaticVector<Angle, 16 * 9> angles;
  const auto add_angle = [&](double sigma, AngleKind kind) {
    for (const Angle& a : angles)
      if (std::abs(std::remainder(a.sigma - sigma, 2 * pi)) < 1e-9) return;
    angles.push_back({sigma, kind});
  };
  // A real root stays on the unit circle; two close real roots (a near tangency) can come
  // out as a pair z, 1/conj(z) at one angle just off it, and the series is then too coarse
  // to show their sign changes reliably. Such a pair gives its angle and seeds on either
  // side of it, spread over its distance from the circle: the caller's refinement on the
  // original equations takes each seed to the root on its side (or both to the one root).
  const double band = 0.1;
  for (int r = 0; r < out.degree; ++r) {
    const Cplx u = eig.eigenvalues()[r], z = (Cplx(1) + Cplx(0, 1) * u) / (Cplx(1) - Cplx(0, 1) * u);
    const double off = std::abs(std::abs(z) - 1), sigma = std::arg(z) + delta;
    if (off > band) continue;
    if (off < 1e-7) {
      // A line's point at infinity (sigma = pi) is a multiple root of no consequence.
      if (c[0].is_circle() || std::abs(std::cos(0.5 * sigma)) > 0.1) {
        double f, df;
        series(sigma, f, df);
        out.root_error = std::max(out.root_error, df != 0 ? noise / std::abs(df) : pi);
        ++out.real_roots;
      }
      // Polishing may carry one of two close roots onto the other: then the estimate
      // stays too, for the caller's refinement.
      const double polished = polish(sigma);
      add_angle(polished, AngleKind::exact);
      if (std::abs(polished - sigma) > 1e-6) add_angle(sigma, AngleKind::estimate);
      continue;
    }
    add_angle(sigma, AngleKind::seed);
    for (const double spread : {0.25, 0.5, 1.0, 2.0}) {
      add_angle(sigma - spread * off, AngleKind::seed);
      add_angle(sigma + spread * off, AngleKind::seed);
    }
  }
  for (std::size_t a = 1; a < angles.size(); ++a)  // stable insertion sort by kind (no allocation)
    for (std::size_t b = a; b > 0 && angles[b].kind < angles[b - 1].kind; --b) std::swap(angles[b], angles[b - 1]);

  const auto w = [&](int i, double u) { return (q[i].w[2] * u + q[i].w[1]) * u + q[i].w[0]; };
  for (const Angle& angle : angles) {
    const double s = std::sin(0.5 * angle.sigma), co = std::cos(0.5 * angle.sigma);
    if (!c[0].is_circle() && std::abs(co) < 1e-9) continue;  // the line's point at infinity
    const std::array<double, 3> p1 = detail::restrict_first(F01, s, co), p2 = detail::restrict_first(F02, s, co);
    double u1[2], u2[2];
    const int n1 = detail::quadratic_roots(p1, band, u1), n2 = detail::quadratic_roots(p2, band, u2);
    // Of the (u1, u2) pairs, those closing the third edge within `accept`; if none does,
    // the closest within 30 accept (where the eliminant is ill-conditioned its roots are
    // rough), marked for refinement.
    double res[2][2];
    int best_a = -1, best_b = -1, accepted = 0;
    for (int a = 0; a < n1; ++a)
      for (int b = 0; b < n2; ++b) {
        // The edges to x_0 by construction (up to a near-double u1 or u2), the third edge:
        // each divided by its weights, so in units of scale^2.
        res[a][b] = std::max({std::abs((p1[2] * u1[a] + p1[1]) * u1[a] + p1[0]) / w(1, u1[a]),
                              std::abs((p2[2] * u2[b] + p2[1]) * u2[b] + p2[0]) / w(2, u2[b]),
                              std::abs(detail::evaluate(F12, u1[a], u2[b])) / (w(1, u1[a]) * w(2, u2[b]))});
        accepted += res[a][b] <= accept;
        if (best_a < 0 || res[a][b] < res[best_a][best_b]) best_a = a, best_b = b;
      }
    for (int a = 0; a < n1; ++a)
      for (int b = 0; b < n2; ++b) {
        const bool rough = accepted == 0 && a == best_a && b == best_b && res[a][b] <= 30 * accept;
        if (!(res[a][b] <= accept) && !rough) continue;
        ThreeCurvesCandidate<Scalar> cand;
        cand.x = {c[0].is_circle() ? c[0].rotated(Scalar(angle.sigma)).point(Scalar(0)) : q[0].point(c[0], s / co),
                  q[1].point(c[1], u1[a]), q[2].point(c[2], u2[b])};
        cand.residual = res[a][b];
        cand.near_double = rough || angle.kind != AngleKind::exact;
        if (!out.candidates.push_back(cand)) {
          out.degenerate = true;  // more candidates than room: modes may be missing
          return;
        }
      }
  }
}

}  // namespace parakin
