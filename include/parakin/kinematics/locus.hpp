// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The locus of a branch's spherical centre when some of its joints are unsensed (thesis
/// 2.2, Tables 2.1-2.3), derived from the branch's own joint axes: a point (all sensed); a
/// circle or a line (one unsensed); for two unsensed joints a and b (a before b) the curve
/// that joint b traces, swept by joint a: revolved (R-R: torus, sphere, ring; R-P: cone
/// frustum, ring, right cylinder) or translated (P-R: right or oblique cylinder, planar
/// region PC; P-P: parallelogram), or the degenerate line of 2.2.3. Real-time safe.

#include "parakin/geometry/intersect.hpp"
#include "parakin/kinematics/forward.hpp"

namespace parakin {

/// The shape of a branch-end locus, as named in thesis Tables 2.1-2.3.
enum class LocusKind : std::uint8_t {
  point,
  circle,
  line,
  sphere,
  torus,
  ring,
  parallelogram,
  planar_region,
  right_cylinder,
  oblique_cylinder,
  cone_frustum,
  degenerate_line
};

/// The shape's name in words, e.g. "cone frustum" (a static string).
inline const char* to_string(LocusKind k) {
  switch (k) {
    case LocusKind::point:
      return "point";
    case LocusKind::circle:
      return "circle";
    case LocusKind::line:
      return "line";
    case LocusKind::sphere:
      return "sphere";
    case LocusKind::torus:
      return "torus";
    case LocusKind::ring:
      return "ring";
    case LocusKind::parallelogram:
      return "parallelogram";
    case LocusKind::planar_region:
      return "planar region";
    case LocusKind::right_cylinder:
      return "right cylinder";
    case LocusKind::oblique_cylinder:
      return "oblique cylinder";
    case LocusKind::cone_frustum:
      return "cone frustum";
    case LocusKind::degenerate_line:
      return "degenerate line";
  }
  return "?";
}

/// How a two-unsensed-joint locus is generated: the curve of joint b (circle for R, line
/// for P) moved by joint a (revolved for R, translated for P).
enum class Sweep : std::uint8_t { none, revolved_circle, translated_circle, revolved_line, translated_line };

/// The locus of a branch end in F0 (model unit), filled by branch_locus(). Of the shapes
/// (`circle` to `parallelogram`) only the one for `free_count` and `sweep` holds a value.
template <class Scalar>
struct Locus {
  LocusKind kind = LocusKind::point;                ///< the shape, degenerate cases resolved
  Sweep sweep = Sweep::none;                        ///< how a two-unsensed-joint locus is generated; `none` otherwise
  int free_count = 0;                               ///< unsensed joints taken into the locus: 0, 1 or 2
  int free[2] = {-1, -1};                           ///< the unsensed joints, ascending
  Vector3<Scalar> q_ref = Vector3<Scalar>::Zero();  ///< sensed values; unsensed at 0
  Vector3<Scalar> point = Vector3<Scalar>::Zero();  ///< the branch end at q_ref
  Circle<Scalar> circle;                            ///< one unsensed revolute joint
  Line<Scalar> line;                                ///< one unsensed prismatic joint
  Torus<Scalar> torus;                              ///< R-R
  Cylinder<Scalar> cylinder;                        ///< P-R
  ConeFrustum<Scalar> cone;                         ///< R-P
  Parallelogram<Scalar> parallelogram;              ///< P-P

  /// The locus as a query curve (one unsensed joint).
  Curve<Scalar> curve() const {
    return free_count == 1 && kind == LocusKind::line ? Curve<Scalar>(line) : Curve<Scalar>(circle);
  }

  /// Branch joint values of a hit on this locus: for one unsensed joint the hit's parameter
  /// on the locus (`on_curve`: the locus was the query curve, so its parameter at the point;
  /// else s1); for two, joint a = s1 and joint b = s2.
  Vector3<Scalar> joints(const Hit<Scalar>& h, bool on_curve) const {
    Vector3<Scalar> q = q_ref;
    if (free_count == 1) q[free[0]] = on_curve ? curve().parameter_of(h.point) : h.s1;
    if (free_count == 2) {
      q[free[0]] = h.s1;
      q[free[1]] = h.s2;
    }
    return q;
  }
};

/// The locus of branch i's end for joint values q (only the sensed entries are read), in
/// F0. `zero` (model unit) is the length below which a radius or offset counts as zero when
/// the degenerate shapes are told apart. At least one joint must be sensed (asserted).
template <class Scalar>
void branch_locus(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& q,
                  const std::array<bool, 3>& sensed, Locus<Scalar>& L, RealOf<Scalar> zero) {
  L = Locus<Scalar>{};
  for (int j = 0; j < 3; ++j) {
    L.q_ref[j] = sensed[j] ? q[j] : Scalar(0);
    if (!sensed[j] && L.free_count < 2) L.free[L.free_count++] = j;
  }
  PARAKIN_ASSERT(sensed[0] || sensed[1] || sensed[2], "branch_locus: a branch needs a sensed joint");
  std::array<Transform<Scalar>, 4> F;
  branch_frames(model, data, i, L.q_ref, F);
  const auto& joints = model.branches[i].joints;
  L.point = F[3] * model.branches[i].centre_3;
  const auto axis = [&](int j) -> Vector3<Scalar> { return F[j].R.col(2); };
  const auto origin = [&](int j) -> Vector3<Scalar> { return F[j].p; };
  const auto revolute = [&](int j) { return joints[j].type == JointType::revolute; };
  if (L.free_count == 0) return;
  if (L.free_count == 1) {
    const int j = L.free[0];
    if (revolute(j)) {
      L.kind = LocusKind::circle;
      L.circle = Circle<Scalar>::about_axis(origin(j), axis(j), L.point);
    } else {
      L.kind = LocusKind::line;
      L.line = Line<Scalar>{L.point, axis(j)};
    }
    return;
  }
  const int a = L.free[0], b = L.free[1];
  if (revolute(a) && revolute(b)) {
    L.sweep = Sweep::revolved_circle;
    L.torus = Torus<Scalar>{origin(a), axis(a), Circle<Scalar>::about_axis(origin(b), axis(b), L.point)};
    switch (L.torus.kind(zero)) {
      case TorusKind::torus:
        L.kind = LocusKind::torus;
        break;
      case TorusKind::sphere:
        L.kind = LocusKind::sphere;
        break;
      case TorusKind::ring:
        L.kind = LocusKind::ring;
        break;
      case TorusKind::circle:
        L.kind = LocusKind::circle;
        break;
    }
  } else if (!revolute(a) && revolute(b)) {
    L.sweep = Sweep::translated_circle;
    L.cylinder = Cylinder<Scalar>{Circle<Scalar>::about_axis(origin(b), axis(b), L.point), axis(a)};
    switch (L.cylinder.kind(zero)) {
      case CylinderKind::right:
        L.kind = LocusKind::right_cylinder;
        break;
      case CylinderKind::oblique:
        L.kind = LocusKind::oblique_cylinder;
        break;
      case CylinderKind::planar:
        L.kind = LocusKind::planar_region;
        break;
      case CylinderKind::line:
        L.kind = LocusKind::degenerate_line;
        break;
    }
  } else if (revolute(a)) {
    L.sweep = Sweep::revolved_line;
    L.cone = ConeFrustum<Scalar>{origin(a), axis(a), Line<Scalar>{L.point, axis(b)}};
    switch (L.cone.kind(zero)) {
      case ConeKind::frustum:
        L.kind = LocusKind::cone_frustum;
        break;
      case ConeKind::ring:
        L.kind = LocusKind::ring;
        break;
      case ConeKind::cylinder:
        L.kind = LocusKind::right_cylinder;
        break;
      case ConeKind::line:
        L.kind = LocusKind::degenerate_line;
        break;
    }
  } else {
    L.sweep = Sweep::translated_line;
    L.kind = LocusKind::parallelogram;
    L.parallelogram = Parallelogram<Scalar>{};
    L.parallelogram.point = L.point;
    L.parallelogram.d1 = axis(a);
    L.parallelogram.d2 = axis(b);
  }
}

/// Intersection of a query curve with a branch locus of one or two unsensed joints.
template <class Scalar>
void intersect(const Curve<Scalar>& curve, const Locus<Scalar>& L, Intersection<Scalar>& out,
               const ToleranceOf<Scalar>& tol) {
  out.clear();
  if (L.free_count == 1) {
    if (L.kind == LocusKind::line)
      intersect(curve, L.line, out, tol);
    else
      intersect(curve, L.circle, out, tol);
    return;
  }
  switch (L.sweep) {
    case Sweep::revolved_circle:
      intersect(curve, L.torus, out, tol);
      break;
    case Sweep::translated_circle:
      intersect(curve, L.cylinder, out, tol);
      break;
    case Sweep::revolved_line:
      intersect(curve, L.cone, out, tol);
      break;
    case Sweep::translated_line:
      intersect(curve, L.parallelogram, out, tol);
      break;
    case Sweep::none:
      break;
  }
}

}  // namespace parakin
