// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Surfaces of appendix B and Tables 2.1-2.3, and their intersections with a circle or a
/// line (the query Curve). Every intersection is one polynomial of degree <= 4 on the
/// curve (curve.hpp) solved by real_roots; noise-separated tangencies come back as near
/// misses within the caller's miss distance; a curve lying in a planar locus (or on a
/// sphere) is reported as `degenerate` (unconstrained), never as points.
///
/// The swept surfaces carry the parameters that generate them, and every hit reports
/// them: s1 = the motion (revolve angle or translation), s2 = the generator parameter
/// (circle angle or line parameter). The branch loci map these to joint values.
///
/// Points in one frame (F0 for the loci), lengths in the model's unit, angles in radians.
/// Every intersect() clears its output first. Real-time safe: no allocation, no exceptions.

#include "parakin/geometry/curve.hpp"

namespace parakin {

/// The plane through `point` with unit `normal`.
template <class Scalar>
struct Plane {
  Vector3<Scalar> point = Vector3<Scalar>::Zero();    ///< any point of the plane
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();  ///< unit
};

/// A sphere (eq. B.3's |x - centre| = radius).
template <class Scalar>
struct Sphere {
  /// Centre and radius (>= 0).
  ///@{
  Vector3<Scalar> centre = Vector3<Scalar>::Zero();
  Scalar radius{0};
  ///@}
};

/// Planar ring (annulus), eq. B.3: inner <= |x - centre| <= outer in the plane.
template <class Scalar>
struct Ring {
  Vector3<Scalar> centre = Vector3<Scalar>::Zero();   ///< the circles' common centre
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();  ///< unit normal of the plane
  /// Inner and outer radius, 0 <= inner <= outer.
  ///@{
  Scalar inner{0}, outer{0};
  ///@}
};

/// Planar parallelogram PG: point + s1 d1 + s2 d2, s1 in [lower1, upper1], s2 in [lower2, upper2].
template <class Scalar>
struct Parallelogram {
  Vector3<Scalar> point = Vector3<Scalar>::Zero();  ///< the point at s1 = s2 = 0
  /// The two unit, non-parallel edge directions.
  ///@{
  Vector3<Scalar> d1 = Vector3<Scalar>::UnitX(), d2 = Vector3<Scalar>::UnitY();
  ///@}
  /// The ranges of s1 and s2 (length unit); infinite by default: the whole plane.
  ///@{
  Scalar lower1 = -Constants<Scalar>::infinity(), upper1 = Constants<Scalar>::infinity();
  Scalar lower2 = -Constants<Scalar>::infinity(), upper2 = Constants<Scalar>::infinity();
  ///@}
};

/// What a Torus is, from the relative position of its axis and its generator (Torus::kind).
enum class TorusKind : std::uint8_t { torus, sphere, ring, circle };

/// General torus (eq. B.4): the surface swept by the circle `generator` revolving about the
/// axis through `axis_point` along unit `axis`. Skew axes give a torus (offset f,
/// inclination beta), intersecting axes a sphere (a zone of it, when the generator does not
/// reach the poles), parallel axes a planar ring, a generator centred on the axis a circle.
template <class Scalar>
struct Torus {
  Vector3<Scalar> axis_point = Vector3<Scalar>::Zero();  ///< a point of the revolution axis
  Vector3<Scalar> axis = Vector3<Scalar>::UnitZ();       ///< unit direction of the revolution axis
  Circle<Scalar> generator;                              ///< the circle revolved (at revolve angle 0)

  /// Eq. B.4 in the torus frame T (axis = z of T): primary radius r_p (common normal, along
  /// x), secondary radius r_s, offset f of the generator centre along its own axis, and
  /// inclination beta of that axis to z.
  static Torus from_b4(const Transform<Scalar>& T, const Scalar& r_p, const Scalar& r_s, const Scalar& f,
                       const Scalar& beta) {
    using std::cos;
    using std::sin;
    Torus t;
    t.axis_point = T.p;
    t.axis = T.R.col(2);
    const Vector3<Scalar> n = T.R * Vector3<Scalar>(Scalar(0), -sin(beta), cos(beta));
    t.generator.centre = T * Vector3<Scalar>(r_p, Scalar(0), Scalar(0)) + f * n;
    t.generator.radius = r_s;
    t.generator.u = T.R.col(0);
    t.generator.v = n.cross(t.generator.u);
    return t;
  }
  /// The point of the axis on the common normal with the generator's axis (for parallel
  /// axes: the projection of the generator centre).
  Vector3<Scalar> axis_foot() const {
    const Vector3<Scalar> n = generator.normal(), w0 = axis_point - generator.centre;
    const Scalar b = axis.dot(n), denom = Scalar(1) - b * b;
    if (value_of(denom) <= square(parallel_tolerance<Scalar>()))
      return axis_point + axis * axis.dot(generator.centre - axis_point);
    const Scalar lambda = (b * n.dot(w0) - axis.dot(w0)) / denom;
    return axis_point + lambda * axis;
  }
  /// Which of the four forms this is; `zero` (length unit) is the offset or radius below
  /// which a form degenerates, directions are compared to parallel_tolerance().
  TorusKind kind(RealOf<Scalar> zero) const {
    const Vector3<Scalar> n = generator.normal();
    const Vector3<Scalar> qo = generator.centre - axis_foot();
    const RealOf<Scalar> offaxis = value_of((qo - n * n.dot(qo)).norm());
    if (value_of(axis.cross(n).norm()) <= parallel_tolerance<Scalar>()) {
      return value_of((qo - axis * axis.dot(qo)).norm()) <= zero ? TorusKind::circle : TorusKind::ring;
    }
    if (value_of(generator.radius) <= zero) return TorusKind::circle;
    return offaxis <= zero ? TorusKind::sphere : TorusKind::torus;
  }
};

/// What a Cylinder is, from its direction and generator (Cylinder::kind).
enum class CylinderKind : std::uint8_t { right, oblique, planar, line };

/// The circle `generator` translated by s along unit `direction`, s in [lower, upper]:
/// a right circular cylinder RC (direction along the circle's axis), an oblique one OC, a
/// planar region PC (direction in the circle's plane), or a line (radius 0).
template <class Scalar>
struct Cylinder {
  Circle<Scalar> generator;                              ///< the circle translated (at s = 0)
  Vector3<Scalar> direction = Vector3<Scalar>::UnitZ();  ///< unit translation direction
  /// The range of s (length unit); infinite by default.
  ///@{
  Scalar lower = -Constants<Scalar>::infinity(), upper = Constants<Scalar>::infinity();
  ///@}

  /// Which of the four forms this is; `zero` (length unit) is the radius below which it is
  /// a line, directions are compared to parallel_tolerance().
  CylinderKind kind(RealOf<Scalar> zero) const {
    using std::abs;
    if (value_of(generator.radius) <= zero) return CylinderKind::line;
    const Vector3<Scalar> n = generator.normal();
    if (abs(value_of(n.dot(direction))) <= parallel_tolerance<Scalar>()) return CylinderKind::planar;
    return value_of(n.cross(direction).norm()) <= parallel_tolerance<Scalar>() ? CylinderKind::right
                                                                               : CylinderKind::oblique;
  }
};

/// What a ConeFrustum is, from its axis and generator (ConeFrustum::kind).
enum class ConeKind : std::uint8_t { frustum, ring, cylinder, line };

/// The segment `generator` revolved about the axis through `axis_point` along unit `axis`:
/// a frustum of a cone FC (a hyperboloid band when the two are skew), a planar ring (the
/// segment perpendicular to the axis), a right cylinder (parallel), or a line (on the axis).
template <class Scalar>
struct ConeFrustum {
  Vector3<Scalar> axis_point = Vector3<Scalar>::Zero();  ///< a point of the revolution axis
  Vector3<Scalar> axis = Vector3<Scalar>::UnitZ();       ///< unit direction of the revolution axis
  Line<Scalar> generator;                                ///< the segment revolved (at revolve angle 0)

  /// Which of the four forms this is; `zero` (length unit) is the distance from the axis
  /// below which a parallel generator is the axis line, directions are compared to
  /// parallel_tolerance().
  ConeKind kind(RealOf<Scalar> zero) const {
    using std::abs;
    const Vector3<Scalar> qo = generator.point - axis_point;
    const bool parallel = value_of(axis.cross(generator.direction).norm()) <= parallel_tolerance<Scalar>();
    if (parallel) return value_of((qo - axis * axis.dot(qo)).norm()) <= zero ? ConeKind::line : ConeKind::cylinder;
    return abs(value_of(axis.dot(generator.direction))) <= parallel_tolerance<Scalar>() ? ConeKind::ring
                                                                                        : ConeKind::frustum;
  }
};

/// One intersection point.
template <class Scalar>
struct Hit {
  Vector3<Scalar> point = Vector3<Scalar>::Zero();  ///< on the query curve (parameter_of gives its parameter)
  /// The parameters on the surface (see the file comment; 0 where a surface has none).
  ///@{
  Scalar s1{0}, s2{0};
  ///@}
  bool near_miss = false;  ///< closest approach within the miss distance, not a crossing
};

/// The result of intersect(): at most eight points, filled in place without allocating.
template <class Scalar>
struct Intersection {
  StaticVector<Hit<Scalar>, 8> hits;  ///< the points found, crossings and near misses
  bool degenerate = false;            ///< the curve lies in the locus: unconstrained, no points listed
  /// Empties `hits` and resets `degenerate`.
  void clear() {
    hits.clear();
    degenerate = false;
  }
};

/// Tolerances of an intersection: `miss`, the largest distance by which two loci may miss
/// each other and still count (noise); `zero`, the length treated as exactly zero. In the
/// curve scalar's plain value type (intersect() takes ToleranceOf<Scalar>):
/// `Tolerance` in double.
template <class Real>
struct BasicTolerance {
  Real miss{0};             ///< length unit; 0: exact meetings only
  Real zero = Real(1e-12);  ///< length unit
  /// Candidates of a circle-circle or circle-line near miss are taken up to this multiple
  /// of `miss`: the point found in the other's plane is not the closest approach, which the
  /// caller's least-squares polish then finds.
  Real gate = Real(10);
};
using Tolerance = BasicTolerance<double>;  ///< the tolerances of a double solve
/// The tolerances of a solve in `Scalar` (in its plain type: float for float, double for Jets).
template <class Scalar>
using ToleranceOf = BasicTolerance<RealOf<Scalar>>;

namespace detail {

template <class Scalar>
bool within(const Scalar& s, const Scalar& lo, const Scalar& hi, RealOf<Scalar> tol) {
  return !(value_of(s) < value_of(lo) - tol) && !(value_of(s) > value_of(hi) + tol);
}

template <class Scalar>
void add_hit(Intersection<Scalar>& out, const Vector3<Scalar>& x, const Scalar& s1, const Scalar& s2, bool near_miss) {
  out.hits.push_back({x, s1, s2, near_miss});
}

/// Angle of the rotation about unit axis e (through o) that carries g onto x.
template <class Scalar>
Scalar revolve_angle(const Vector3<Scalar>& o, const Vector3<Scalar>& e, const Vector3<Scalar>& g,
                     const Vector3<Scalar>& x) {
  using std::atan2;
  const Vector3<Scalar> gp = (g - o) - e * e.dot(g - o), xp = (x - o) - e * e.dot(x - o);
  return atan2(e.dot(gp.cross(xp)), gp.dot(xp));
}

/// Solutions of A cos t + B sin t = C: t = atan2(B, A) +- acos(C / rho). Writes 0, 1 or 2
/// angles; |C| may exceed rho by `slack` (a near miss, clamped).
template <class Scalar>
int solve_harmonic(const Scalar& A, const Scalar& B, const Scalar& C, RealOf<Scalar> slack, Scalar (&t)[2],
                   bool& near) {
  using std::abs;
  using std::acos;
  using std::atan2;
  using std::sqrt;
  const Scalar rho = sqrt(A * A + B * B);
  near = false;
  if (value_of(rho) == 0) return 0;
  Scalar c = C / rho;
  if (abs(value_of(c)) > 1) {
    if (abs(value_of(C)) - value_of(rho) > slack) return 0;
    c = value_of(c) > 0 ? Scalar(1) : Scalar(-1);
    near = true;
  }
  const Scalar phi = atan2(B, A), a = acos(c);
  t[0] = phi + a;
  t[1] = phi - a;
  return value_of(a) == 0 ? 1 : 2;
}

/// Solutions of s^2 - 2 b s + c = 0, allowing a discriminant short by `slack` (near miss).
template <class Scalar>
int solve_monic_quadratic(const Scalar& b, const Scalar& c, RealOf<Scalar> slack, Scalar (&s)[2], bool& near) {
  using std::sqrt;
  Scalar disc = b * b - c;
  near = false;
  if (value_of(disc) < 0) {
    if (-value_of(disc) > slack) return 0;
    disc = Scalar(0);
    near = true;
  }
  const Scalar r = sqrt(disc);
  s[0] = b - r;
  s[1] = b + r;
  return value_of(r) == 0 ? 1 : 2;
}

}  // namespace detail

/// Curve and plane: up to two points (one for a line). s1 = s2 = 0.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Plane<Scalar>& plane, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  if (curve.lies_in_plane(plane.point, plane.normal, tol.zero)) {
    out.degenerate = true;
    return;
  }
  PolyRoots<Scalar> roots;
  const auto eq = [&](const Curve<Scalar>& c) { return c.linear(plane.normal, -plane.normal.dot(plane.point)); };
  const Curve<Scalar> used = roots_on_curve(curve, eq, roots, curve.band(tol.miss));
  for (const auto& r : roots) detail::add_hit(out, used.point(r.u), Scalar(0), Scalar(0), r.near_miss);
}

/// Curve and sphere (B.3): up to two points. A circle lying on the sphere is degenerate.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Sphere<Scalar>& sphere, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  using std::abs;
  out.clear();
  if (curve.is_circle()) {
    const Circle<Scalar>& c = curve.circle();
    const Vector3<Scalar> d = c.centre - sphere.centre;
    if (value_of(d.cross(c.normal()).norm()) <= tol.zero &&
        abs(value_of(d.squaredNorm() + c.radius * c.radius - sphere.radius * sphere.radius)) <=
            tol.zero * value_of(sphere.radius)) {
      out.degenerate = true;
      return;
    }
  }
  PolyRoots<Scalar> roots;
  const auto eq = [&](const Curve<Scalar>& c) {
    return c.squared_distance(sphere.centre) - c.w() * (sphere.radius * sphere.radius);
  };
  const Curve<Scalar> used = roots_on_curve(curve, eq, roots, curve.band(tol.miss));
  for (const auto& r : roots) detail::add_hit(out, used.point(r.u), Scalar(0), Scalar(0), r.near_miss);
}

namespace detail {

/// Distance from x to a circle.
template <class Scalar>
RealOf<Scalar> distance_to_circle(const Vector3<Scalar>& x, const Circle<Scalar>& c) {
  using std::hypot;
  const Vector3<Scalar> d = x - c.centre, n = c.normal();
  const RealOf<Scalar> h = value_of(n.dot(d)), rho = value_of((d - n * n.dot(d)).norm());
  return hypot(h, rho - value_of(c.radius));
}

/// Points of `curve` on a circle given as plane and sphere. Every exact meeting lies on
/// the circle's plane, so the plane route finds them all unless the curve lies in that
/// plane. Near a noise-separated meeting with nearly parallel planes, though, the plane
/// route's points are far from the closest approach: when it finds no exact point the
/// sphere route's points are added. Candidates are kept within the gate of the circle.
template <class Scalar>
void on_circle(const Curve<Scalar>& curve, const Circle<Scalar>& circle, Intersection<Scalar>& cand,
               const ToleranceOf<Scalar>& tol) {
  cand.clear();
  using Real = RealOf<Scalar>;
  const Real gate = tol.gate * tol.miss + tol.zero, same = tol.miss + Real(1e3) * tol.zero;
  bool exact = false;
  const auto keep = [&](const Intersection<Scalar>& set) {
    if (set.degenerate) return;
    for (const Hit<Scalar>& h : set.hits) {
      const Real miss = distance_to_circle(h.point, circle);
      if (miss > gate) continue;
      bool duplicate = false;
      for (const Hit<Scalar>& o : cand.hits) duplicate = duplicate || value_of((o.point - h.point).norm()) <= same;
      if (duplicate) continue;
      Hit<Scalar> k = h;
      k.near_miss = h.near_miss || miss > tol.zero;
      exact = exact || !k.near_miss;
      cand.hits.push_back(k);
    }
  };
  Intersection<Scalar> set;
  intersect(curve, Plane<Scalar>{circle.centre, circle.normal()}, set, tol);
  const bool in_plane = set.degenerate;
  keep(set);
  if (exact) return;
  intersect(curve, Sphere<Scalar>{circle.centre, circle.radius}, set, tol);
  cand.degenerate = in_plane && set.degenerate;
  keep(set);
}

}  // namespace detail

/// Curve and circle (B.2): the curve's points on the circle's plane and sphere, each kept
/// within the gate (see on_circle); two equal circles are degenerate. s1 = angle on the circle.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Circle<Scalar>& circle, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  Intersection<Scalar> cand;
  detail::on_circle(curve, circle, cand, tol);
  out.clear();
  out.degenerate = cand.degenerate;
  for (const auto& h : cand.hits) detail::add_hit(out, h.point, circle.angle_of(h.point), Scalar(0), h.near_miss);
}

/// Circle and line (Table 2.1's C n L): the line's points on the circle's plane and sphere
/// (see on_circle). s1 = line parameter. A line query meets a line at its closest point.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Line<Scalar>& line, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  if (!curve.is_circle()) {  // line and line: the closest point, if within the miss distance
    const Line<Scalar>& a = curve.line();
    const Scalar b = a.direction.dot(line.direction), denom = Scalar(1) - b * b;
    if (value_of(denom) <= square(parallel_tolerance<Scalar>())) return;
    const Vector3<Scalar> w0 = a.point - line.point;
    const Scalar sa = (b * line.direction.dot(w0) - a.direction.dot(w0)) / denom;
    const Scalar sl = (line.direction.dot(w0) - b * a.direction.dot(w0)) / denom;
    const RealOf<Scalar> miss = value_of((a.at(sa) - line.at(sl)).norm());
    if (miss <= tol.miss + tol.zero && detail::within(sl, line.lower, line.upper, tol.miss + tol.zero))
      detail::add_hit(out, a.at(sa), sl, Scalar(0), miss > tol.zero);
    return;
  }
  Intersection<Scalar> cand;
  detail::on_circle(Curve<Scalar>(line), curve.circle(), cand, tol);
  for (const auto& h : cand.hits) {
    const Scalar s = line.direction.dot(h.point - line.point);
    if (!detail::within(s, line.lower, line.upper, tol.miss + tol.zero)) continue;
    detail::add_hit(out, h.point, s, Scalar(0), h.near_miss);
  }
}

/// Curve and ring (B.4). s1 = angle about the normal from an arbitrary origin, s2 = radius.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Ring<Scalar>& ring, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  Intersection<Scalar> cand;
  intersect(curve, Plane<Scalar>{ring.centre, ring.normal}, cand, tol);
  out.clear();
  out.degenerate = cand.degenerate;
  const Circle<Scalar> frame = Circle<Scalar>::about_axis(ring.centre, ring.normal, ring.centre);
  for (const auto& h : cand.hits) {
    const Scalar rho = (h.point - ring.centre).norm();
    if (!detail::within(rho, ring.inner, ring.outer, tol.miss + tol.zero)) continue;
    detail::add_hit(out, h.point, frame.angle_of(h.point), rho, h.near_miss);
  }
}

/// Curve and parallelogram PG. s1, s2 = the two translations.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Parallelogram<Scalar>& pg, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  const Vector3<Scalar> nc = pg.d1.cross(pg.d2);
  out.clear();
  if (value_of(nc.norm()) <=
      parallel_tolerance<Scalar>()) {  // parallel sides: not a region (thesis 2.2.3, P-pairs (ii))
    out.degenerate = true;
    return;
  }
  Intersection<Scalar> cand;
  intersect(curve, Plane<Scalar>{pg.point, nc.normalized()}, cand, tol);
  out.degenerate = cand.degenerate;
  const Scalar c = pg.d1.dot(pg.d2), det = Scalar(1) - c * c;
  const RealOf<Scalar> slack = tol.miss + tol.zero;
  for (const auto& h : cand.hits) {
    const Vector3<Scalar> y = h.point - pg.point;
    const Scalar r1 = pg.d1.dot(y), r2 = pg.d2.dot(y);
    const Scalar s1 = (r1 - c * r2) / det, s2 = (r2 - c * r1) / det;
    if (detail::within(s1, pg.lower1, pg.upper1, slack) && detail::within(s2, pg.lower2, pg.upper2, slack))
      detail::add_hit(out, h.point, s1, s2, h.near_miss);
  }
}

/// Curve and general torus (B.5), with its sphere, ring and circle forms. A point x is on
/// the surface when some generator point g(t) has the same height along the axis and the
/// same distance from the axis foot o: two equations linear in (cos t, sin t); eliminating t
/// leaves one quartic on the curve. s1 = revolve angle, s2 = generator angle t.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Torus<Scalar>& torus, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  const Circle<Scalar>& g = torus.generator;
  const Vector3<Scalar>& e = torus.axis;
  const Vector3<Scalar> o = torus.axis_foot();
  const Vector3<Scalar> r0 = g.radius * g.u, r1 = g.radius * g.v, qo = g.centre - o;
  const Scalar A1 = e.dot(r0), B1 = e.dot(r1), A2 = Scalar(2) * qo.dot(r0), B2 = Scalar(2) * qo.dot(r1);
  const Scalar K = qo.squaredNorm() + g.radius * g.radius;
  const RealOf<Scalar> slack_len = tol.miss + tol.zero;
  const auto emit = [&](const Vector3<Scalar>& x, const Scalar& t, bool near) {
    const Vector3<Scalar> gx = g.at(t);
    detail::add_hit(out, x, detail::revolve_angle(o, e, gx, x), t, near);
  };
  const TorusKind kind = torus.kind(tol.zero);
  if (kind == TorusKind::circle) {
    // The generator turns about the axis itself (or is a point): the locus is one circle,
    // and how the motion splits between the two parameters is undetermined.
    const Circle<Scalar> c = value_of(g.radius) <= tol.zero ? Circle<Scalar>::about_axis(o, e, g.centre) : g;
    Intersection<Scalar> cand;
    intersect(curve, c, cand, tol);
    for (const auto& h : cand.hits) {
      if (value_of(g.radius) <= tol.zero)
        emit(h.point, Scalar(0), h.near_miss);
      else
        detail::add_hit(out, h.point, Scalar(0), h.s1, h.near_miss);
    }
    out.degenerate = true;
    return;
  }
  Scalar ts[2];
  bool near = false;
  PolyRoots<Scalar> roots;
  if (kind == TorusKind::ring) {
    // Parallel axes: the plane e.(x - q) = 0, then A2 cos t + B2 sin t = |x-o|^2 - K.
    if (curve.lies_in_plane(g.centre, e, tol.zero)) {
      out.degenerate = true;
      return;
    }
    Intersection<Scalar> cand;
    intersect(curve, Plane<Scalar>{g.centre, e}, cand, tol);
    for (const auto& h : cand.hits) {
      const Scalar P = (h.point - o).squaredNorm() - K;
      const int n = detail::solve_harmonic(A2, B2, P, RealOf<Scalar>(4) * value_of(qo.norm()) * slack_len, ts, near);
      for (int k = 0; k < n; ++k) emit(h.point, ts[k], near || h.near_miss);
    }
    return;
  }
  if (kind == TorusKind::sphere) {
    // Intersecting axes: the sphere |x - o|^2 = K, then A1 cos t + B1 sin t = e.(x - q).
    Intersection<Scalar> cand;
    using std::sqrt;
    intersect(curve, Sphere<Scalar>{o, sqrt(K)}, cand, tol);
    out.degenerate = cand.degenerate;
    for (const auto& h : cand.hits) {
      const int n = detail::solve_harmonic(A1, B1, e.dot(h.point - g.centre), slack_len, ts, near);
      for (int k = 0; k < n; ++k) emit(h.point, ts[k], near || h.near_miss);
    }
    return;
  }
  const Scalar det = A1 * B2 - A2 * B1;
  const auto eq = [&](const Curve<Scalar>& c) {
    const Poly2<Scalar> Z = c.linear(e, -e.dot(g.centre));
    const Poly2<Scalar> P = c.squared_distance(o) - c.w() * K;
    const Poly2<Scalar> C = Z * B2 - P * B1, S = P * A1 - Z * A2, W = c.w() * det;
    return C * C + S * S - W * W;
  };
  const Curve<Scalar> used = roots_on_curve(curve, eq, roots, curve.band(tol.miss));
  using std::atan2;
  for (const auto& r : roots) {
    const Vector3<Scalar> x = used.point(r.u);
    const Scalar Z = e.dot(x - g.centre), P = (x - o).squaredNorm() - K;
    using std::sqrt;
    const Scalar c = (B2 * Z - B1 * P) / det, s = (A1 * P - A2 * Z) / det, norm = sqrt(c * c + s * s);
    const Vector3<Scalar> gx = g.centre + (c * r0 + s * r1) / norm;
    detail::add_hit(out, x, detail::revolve_angle(o, e, gx, x), atan2(s, c), r.near_miss);
  }
}

/// Curve and cylinder (right RC, oblique OC, planar PC, or a line). s1 = translation,
/// s2 = generator angle.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Cylinder<Scalar>& cyl, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  const Circle<Scalar>& g = cyl.generator;
  const Vector3<Scalar> n = g.normal(), &e = cyl.direction;
  const RealOf<Scalar> slack = tol.miss + tol.zero;
  const auto emit = [&](const Vector3<Scalar>& x, const Scalar& s, bool near) {
    if (detail::within(s, cyl.lower, cyl.upper, slack)) detail::add_hit(out, x, s, g.angle_of(x - s * e), near);
  };
  switch (cyl.kind(tol.zero)) {
    case CylinderKind::line: {
      Intersection<Scalar> cand;
      intersect(curve, Line<Scalar>{g.centre, e, cyl.lower, cyl.upper}, cand, tol);
      for (const auto& h : cand.hits) detail::add_hit(out, h.point, h.s1, Scalar(0), h.near_miss);
      out.degenerate = true;
      return;
    }
    case CylinderKind::planar: {
      if (curve.lies_in_plane(g.centre, n, tol.zero)) {
        out.degenerate = true;
        return;
      }
      Intersection<Scalar> cand;
      intersect(curve, Plane<Scalar>{g.centre, n}, cand, tol);
      Scalar s[2];
      bool near = false;
      for (const auto& h : cand.hits) {
        const Vector3<Scalar> y = h.point - g.centre;
        const int k = detail::solve_monic_quadratic(e.dot(y), y.squaredNorm() - g.radius * g.radius,
                                                    RealOf<Scalar>(2) * value_of(g.radius) * slack, s, near);
        for (int i = 0; i < k; ++i) emit(h.point, s[i], near || h.near_miss);
      }
      return;
    }
    default: {
      const Scalar ne = n.dot(e);
      const auto eq = [&](const Curve<Scalar>& c) {
        const Poly2<Scalar> S = c.linear(n, -n.dot(g.centre)) * (Scalar(1) / ne);
        const Poly2<Scalar> D = c.linear(e, -e.dot(g.centre));
        const Poly2<Scalar> W = c.w();
        return c.squared_distance(g.centre) * W - S * D * Scalar(2) + S * S - W * W * (g.radius * g.radius);
      };
      PolyRoots<Scalar> roots;
      const Curve<Scalar> used = roots_on_curve(curve, eq, roots, curve.band(tol.miss));
      for (const auto& r : roots) {
        const Vector3<Scalar> x = used.point(r.u);
        emit(x, n.dot(x - g.centre) / ne, r.near_miss);
      }
    }
  }
}

/// Curve and the surface of a revolved segment (cone frustum FC, hyperboloid band, ring,
/// right cylinder, or the axis line). s1 = revolve angle, s2 = generator parameter.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const ConeFrustum<Scalar>& cone, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  const Line<Scalar>& g = cone.generator;
  const Vector3<Scalar>& e = cone.axis;
  const Vector3<Scalar> o = cone.axis_point + e * e.dot(g.point - cone.axis_point);
  const Vector3<Scalar> qo = g.point - o;
  const Scalar b = g.direction.dot(qo);
  const RealOf<Scalar> slack = tol.miss + tol.zero;
  const auto emit = [&](const Vector3<Scalar>& x, const Scalar& t, bool near) {
    if (detail::within(t, g.lower, g.upper, slack))
      detail::add_hit(out, x, detail::revolve_angle(o, e, g.at(t), x), t, near);
  };
  const ConeKind kind = cone.kind(tol.zero);
  if (kind == ConeKind::line) {
    Intersection<Scalar> cand;
    intersect(curve, g, cand, tol);
    for (const auto& h : cand.hits) detail::add_hit(out, h.point, Scalar(0), h.s1, h.near_miss);
    out.degenerate = true;
    return;
  }
  if (kind == ConeKind::ring) {
    if (curve.lies_in_plane(g.point, e, tol.zero)) {
      out.degenerate = true;
      return;
    }
    Intersection<Scalar> cand;
    intersect(curve, Plane<Scalar>{g.point, e}, cand, tol);
    Scalar t[2];
    bool near = false;
    for (const auto& h : cand.hits) {
      // |q - o + t d|^2 = |x - o|^2  ->  t^2 + 2 b t + |q-o|^2 - |x-o|^2 = 0
      const int k = detail::solve_monic_quadratic(-b, qo.squaredNorm() - (h.point - o).squaredNorm(),
                                                  RealOf<Scalar>(2) * value_of((h.point - o).norm()) * slack, t, near);
      for (int i = 0; i < k; ++i) emit(h.point, t[i], near || h.near_miss);
    }
    return;
  }
  const Scalar ed = e.dot(g.direction);
  const auto eq = [&](const Curve<Scalar>& c) {
    const Poly2<Scalar> T = c.linear(e, -e.dot(g.point)) * (Scalar(1) / ed);
    const Poly2<Scalar> W = c.w();
    return W * W * qo.squaredNorm() + T * W * (Scalar(2) * b) + T * T - c.squared_distance(o) * W;
  };
  PolyRoots<Scalar> roots;
  const Curve<Scalar> used = roots_on_curve(curve, eq, roots, curve.band(tol.miss));
  for (const auto& r : roots) {
    const Vector3<Scalar> x = used.point(r.u);
    emit(x, e.dot(x - g.point) / ed, r.near_miss);
  }
}

}  // namespace parakin
