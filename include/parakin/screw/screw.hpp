// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Screws in Plücker (ray) coordinates, the reciprocal product and the screw transform
/// (thesis appendix C.4, eq. C.12-C.13). A twist {omega; v0} is an angular velocity and the
/// velocity of the body point at the frame origin; a wrench {f; m0} a force and its moment
/// about the origin; a line (zero-pitch screw) through point p along u is {u; p x u}.
/// Real-time safe: no allocation, no exceptions.

#include <Eigen/Core>

#include "parakin/geometry/transform.hpp"

namespace parakin {

/// Ray coordinates {s; s0}: s = head<3>() (direction, angular velocity or force), s0 =
/// tail<3>() (moment about the frame origin, or the origin's velocity).
template <class Scalar>
using Screw = Eigen::Matrix<Scalar, 6, 1>;
/// A 6 x 6 matrix acting on screws (e.g. a screw transform).
template <class Scalar>
using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;

/// The cross-product matrix: skew(v) * w = v x w.
template <class Scalar>
Matrix3<Scalar> skew(const Vector3<Scalar>& v) {
  Matrix3<Scalar> K;
  K << Scalar(0), -v.z(), v.y(), v.z(), Scalar(0), -v.x(), -v.y(), v.x(), Scalar(0);
  return K;
}

/// The screw on the line through `point` along `direction` (not normalised) with `pitch`
/// (length unit): {u; p x u + h u}.
template <class Scalar>
Screw<Scalar> line_screw(const Vector3<Scalar>& point, const Vector3<Scalar>& direction,
                         const Scalar& pitch = Scalar(0)) {
  Screw<Scalar> s;
  s.template head<3>() = direction;
  s.template tail<3>() = point.cross(direction) + pitch * direction;
  return s;
}

/// An infinite-pitch screw {0; u}: a prismatic joint, a translation, a couple.
template <class Scalar>
Screw<Scalar> free_screw(const Vector3<Scalar>& direction) {
  Screw<Scalar> s;
  s.template head<3>().setZero();
  s.template tail<3>() = direction;
  return s;
}

/// Reciprocal product a x b = a.s . b.s0 + a.s0 . b.s (eq. C.12): the rate of work of wrench
/// a on twist b; zero when they are reciprocal. Frame independent (both in one frame).
template <class DA, class DB>
typename DA::Scalar reciprocal_product(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) {
  return a.template head<3>().dot(b.template tail<3>()) + a.template tail<3>().dot(b.template head<3>());
}

/// Velocity of the body point at `p` under twist t (or the moment of wrench t about p):
/// s0 + s x p.
template <class Scalar>
Vector3<Scalar> moment_at(const Screw<Scalar>& t, const Vector3<Scalar>& p) {
  return t.template tail<3>() + t.template head<3>().cross(p);
}

/// Screw transform T_lm of eq. C.13, [R 0; r~ R R]: ray coordinates in frame m to frame l,
/// for frame m at T_lm = {R_lm, r_lm} in frame l.
template <class Scalar>
Matrix6<Scalar> screw_transform(const Transform<Scalar>& T_lm) {
  Matrix6<Scalar> X;
  X.template topLeftCorner<3, 3>() = T_lm.R;
  X.template topRightCorner<3, 3>().setZero();
  X.template bottomLeftCorner<3, 3>() = skew(T_lm.p) * T_lm.R;
  X.template bottomRightCorner<3, 3>() = T_lm.R;
  return X;
}

/// The axis of a screw: unit direction, the point of the axis nearest the origin, and the
/// pitch (length unit). A screw with |s| <= zero |s0| has infinite pitch: its direction is
/// s0's and `point` is the origin.
template <class Scalar>
struct ScrewAxis {
  Vector3<Scalar> direction = Vector3<Scalar>::UnitZ();  ///< unit, in the screw's frame; z for the zero screw
  Vector3<Scalar> point = Vector3<Scalar>::Zero();       ///< the axis point nearest the origin (length unit)
  Scalar pitch{0};              ///< s . s0 / |s|^2 (length unit); +infinity with infinite_pitch
  bool infinite_pitch = false;  ///< |s| <= zero |s0|: a pure translation or couple
};

/// The axis of screw t; `zero` is the relative threshold on |s| / |s0| below which the pitch
/// is infinite. Real-time safe.
template <class Scalar>
ScrewAxis<Scalar> screw_axis(const Screw<Scalar>& t, const Scalar& zero = Constants<Scalar>::tiny()) {
  using std::sqrt;
  ScrewAxis<Scalar> a;
  const Vector3<Scalar> s = t.template head<3>(), s0 = t.template tail<3>();
  const Scalar n2 = s.squaredNorm();
  if (value_of(n2) > 0 && value_of(n2) > value_of(zero * zero) * value_of(s0.squaredNorm())) {
    a.direction = s / sqrt(n2);
    a.pitch = s.dot(s0) / n2;
    a.point = s.cross(s0) / n2;
  } else {
    a.infinite_pitch = true;
    a.pitch = Constants<Scalar>::infinity();
    if (value_of(s0.squaredNorm()) > 0) a.direction = s0.normalized();
  }
  return a;
}

}  // namespace parakin
