// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Circles and lines, and the rational quadratic form x(u) = X(u) / w(u) in which every
/// intersection with a curve reduces to one polynomial of degree at most four (appendix B).
/// A circle is parameterised by the tangent of the half angle, u = tan((sigma - sigma0)/2),
/// w = 1 + u^2; a line by its own parameter, w = 1. On either, (a.x + b) w and |x - o|^2 w
/// are polynomials of degree two in u, so products of two of them are quartics.
/// Points and vectors in any one frame (F0 where the kinematics use them), lengths in the
/// model's unit, angles in radians. Real-time safe: value types, no allocation.

#include <tuple>

#include "parakin/geometry/polynomial.hpp"
#include "parakin/geometry/transform.hpp"

namespace parakin {

/// A circle: x(sigma) = centre + radius (cos(sigma) u + sin(sigma) v); normal = u x v.
template <class Scalar>
struct Circle {
  Vector3<Scalar> centre = Vector3<Scalar>::Zero();  ///< the point sigma revolves about
  /// Orthonormal directions in the circle's plane: sigma = 0 along u, pi/2 along v.
  ///@{
  Vector3<Scalar> u = Vector3<Scalar>::UnitX(), v = Vector3<Scalar>::UnitY();
  ///@}
  Scalar radius{0};  ///< >= 0; 0: a point

  /// The unit normal u x v: sigma increases anticlockwise about it.
  Vector3<Scalar> normal() const { return u.cross(v); }
  /// The point at angle `sigma` (rad) from u.
  Vector3<Scalar> at(const Scalar& sigma) const {
    using std::cos;
    using std::sin;
    return centre + radius * (cos(sigma) * u + sin(sigma) * v);
  }
  /// The angle of the projection of x onto the circle's plane.
  Scalar angle_of(const Vector3<Scalar>& x) const {
    using std::atan2;
    const Vector3<Scalar> d = x - centre;
    return atan2(v.dot(d), u.dot(d));
  }
  /// The circle about the axis through `axis_point` along unit `axis` that passes through x
  /// (angle 0 at x). Radius 0 if x is on the axis.
  static Circle about_axis(const Vector3<Scalar>& axis_point, const Vector3<Scalar>& axis, const Vector3<Scalar>& x) {
    Circle c;
    c.centre = axis_point + axis * axis.dot(x - axis_point);
    const Vector3<Scalar> r = x - c.centre;
    c.radius = r.norm();
    c.u = value_of(c.radius) > 0 ? Vector3<Scalar>(r / c.radius) : any_orthogonal(axis);
    c.v = axis.cross(c.u);
    return c;
  }
  /// A unit vector orthogonal to unit n.
  static Vector3<Scalar> any_orthogonal(const Vector3<Scalar>& n) {
    using std::abs;
    const Vector3<Scalar> t =
        abs(value_of(n.x())) < RealOf<Scalar>(0.6) ? Vector3<Scalar>::UnitX() : Vector3<Scalar>::UnitY();
    return (t - n * n.dot(t)).normalized();
  }
};

/// A line x(s) = point + s direction, |direction| = 1, s in [lower, upper].
template <class Scalar>
struct Line {
  Vector3<Scalar> point = Vector3<Scalar>::Zero();       ///< x(0)
  Vector3<Scalar> direction = Vector3<Scalar>::UnitX();  ///< unit
  /// The parameter range (model unit); infinite by default: the whole line.
  ///@{
  Scalar lower = -Constants<Scalar>::infinity(), upper = Constants<Scalar>::infinity();
  ///@}

  /// x(s); `s` is not clamped to [lower, upper].
  Vector3<Scalar> at(const Scalar& s) const { return point + s * direction; }
};

/// A circle or a line in rational form, the query side of every intersection: x(u) for the
/// rational parameter u (half-angle tangent from sigma0 on a circle, s on a line).
template <class Scalar>
class Curve {
 public:
  using Real = RealOf<Scalar>;  ///< tolerances and bands (float for float)

  /// Circle `c` with its half-angle origin at angle `sigma0` (rad): u = tan((sigma - sigma0)/2).
  explicit Curve(const Circle<Scalar>& c, const Scalar& sigma0 = Scalar(0))
      : circle_(true), sigma0_(sigma0), as_circle_(c) {
    using std::cos;
    using std::sin;
    c_ = c.centre;
    if (value_of(sigma0) == 0) {
      e1_ = c.radius * c.u;
      e2_ = c.radius * c.v;
    } else {
      e1_ = c.radius * (cos(sigma0) * c.u + sin(sigma0) * c.v);
      e2_ = c.radius * (-sin(sigma0) * c.u + cos(sigma0) * c.v);
    }
    scale_ = value_of(c.radius);
  }
  /// Line `l`, u = s (its range is kept in line()).
  explicit Curve(const Line<Scalar>& l) : circle_(false), as_line_(l) {
    c_ = l.point;
    e1_ = l.direction;
    e2_.setZero();
    scale_ = Real(1);
  }

  /// Which curve this is, and the curve as given (only the one of its kind is set).
  ///@{
  bool is_circle() const { return circle_; }
  const Circle<Scalar>& circle() const { return as_circle_; }
  const Line<Scalar>& line() const { return as_line_; }
  ///@}
  /// The curve's own parameter at a point on it: the circle angle, or the line parameter.
  Scalar parameter_of(const Vector3<Scalar>& x) const {
    return circle_ ? as_circle_.angle_of(x) : as_line_.direction.dot(x - as_line_.point);
  }
  /// Whether the whole curve lies in the plane through p with unit normal n (to `zero`).
  bool lies_in_plane(const Vector3<Scalar>& p, const Vector3<Scalar>& n, Real zero) const {
    using std::abs;
    if (abs(value_of(n.dot(c_ - p))) > zero) return false;
    if (circle_) return value_of(n.cross(as_circle_.normal()).norm() * as_circle_.radius) <= zero;
    return abs(value_of(n.dot(e1_))) <= parallel_tolerance<Scalar>();
  }
  /// The same circle with its half-angle origin moved by `delta`.
  Curve rotated(const Scalar& delta) const {
    Curve r = *this;
    using std::cos;
    using std::sin;
    const Scalar c = cos(delta), s = sin(delta);
    r.e1_ = c * e1_ + s * e2_;
    r.e2_ = -s * e1_ + c * e2_;
    r.sigma0_ = sigma0_ + delta;
    return r;
  }

  /// w(u): 1 + u^2 for a circle, 1 for a line.
  Poly2<Scalar> w() const {
    return circle_ ? Poly2<Scalar>{{Scalar(1), Scalar(0), Scalar(1)}}
                   : Poly2<Scalar>{{Scalar(1), Scalar(0), Scalar(0)}};
  }
  /// Numerator of (a.x(u) + b) w(u).
  Poly2<Scalar> linear(const Vector3<Scalar>& a, const Scalar& b) const {
    const Scalar k = a.dot(c_) + b;
    if (circle_) {
      const Scalar p = a.dot(e1_), q = a.dot(e2_);
      return {{k + p, Scalar(2) * q, k - p}};
    }
    return {{k, a.dot(e1_), Scalar(0)}};
  }
  /// Numerator of |x(u) - o|^2 w(u).
  Poly2<Scalar> squared_distance(const Vector3<Scalar>& o) const {
    const Vector3<Scalar> d = c_ - o;
    if (circle_) {
      const Scalar k = d.squaredNorm() + e1_.squaredNorm();
      const Scalar p = Scalar(2) * d.dot(e1_), q = Scalar(2) * d.dot(e2_);
      return {{k + p, Scalar(2) * q, k - p}};
    }
    return {{d.squaredNorm(), Scalar(2) * d.dot(e1_), Scalar(1)}};
  }
  /// x(u); on a circle u = infinity (sigma0 + pi) is not reachable.
  Vector3<Scalar> point(const Scalar& u) const {
    if (circle_) return c_ + ((Scalar(1) - u * u) * e1_ + Scalar(2) * u * e2_) / (Scalar(1) + u * u);
    return c_ + u * e1_;
  }
  /// The curve's own parameter at u: the circle angle sigma, or the line parameter s.
  Scalar parameter(const Scalar& u) const {
    using std::atan;
    return circle_ ? sigma0_ + Scalar(2) * atan(u) : u;
  }
  /// Converts a distance along the curve into parameter units (for near-miss bands).
  Real band(Real distance) const { return distance / scale_; }

 private:
  bool circle_;
  Scalar sigma0_{0};
  Vector3<Scalar> c_, e1_, e2_;
  Real scale_{1};
  Circle<Scalar> as_circle_;
  Line<Scalar> as_line_;
};

/// Roots on `curve` of the quartic built by `equation(curve)`. For a circle, when the
/// quartic's leading coefficient is small (a root near u = infinity, i.e. sigma0 + pi),
/// the half-angle origin is turned a quarter and the better-conditioned form is used.
/// Returns the curve the roots refer to. `band`: the near-miss band of real_roots().
template <class Scalar, class Equation>
Curve<Scalar> roots_on_curve(const Curve<Scalar>& curve, Equation&& equation, PolyRoots<Scalar>& roots,
                             RealOf<Scalar> band) {
  using Real = RealOf<Scalar>;
  using std::abs;
  auto poly = equation(curve);
  constexpr int N = int(std::tuple_size<decltype(poly.c)>::value) - 1;  // the formal degree
  Curve<Scalar> used = curve;
  if (curve.is_circle()) {
    const Real lead = abs(value_of(poly.c[N]));
    if (lead < Real(1e-3) * poly.scale()) {
      const Curve<Scalar> turned = curve.rotated(Scalar(Constants<Real>::pi() / 2));
      const auto poly2 = equation(turned);
      if (abs(value_of(poly2.c[N])) * poly.scale() > lead * poly2.scale()) {
        poly = poly2;
        used = turned;
      }
    }
  }
  real_roots(poly, roots, band);
  return used;
}

}  // namespace parakin
