// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Rigid transforms, elementary rotations and the roll-pitch-yaw convention of the thesis
/// (eq. 5.5: R = Rz(phi_z) Ry(theta_y) Rx(psi_x)). Angles in radians. Real-time safe.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "parakin/core/scalar.hpp"

namespace parakin {

/// Fixed-size Eigen column vector and matrix of three (no allocation).
///@{
template <class Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
template <class Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
///@}

/// A rigid transform T_AB: maps coordinates in frame B to frame A (x_A = R x_B + p).
template <class Scalar>
struct Transform {
  Matrix3<Scalar> R;  ///< R_AB: B's axes as columns in A
  Vector3<Scalar> p;  ///< B's origin in A

  /// The identity. A constructor of its own rather than member initializers: arrays of
  /// transforms are then set element by element, not cleared with memset first (GCC -Os).
  Transform() {
    R.setIdentity();
    p.setZero();
  }
  /// T_AB from its rotation and translation.
  Transform(const Matrix3<Scalar>& R_AB, const Vector3<Scalar>& p_AB) : R(R_AB), p(p_AB) {}

  /// T_AA (also what a default-constructed Transform is).
  static Transform identity() { return {}; }
  /// x_A = T_AB x_B: the point `x`, given in B, in A.
  Vector3<Scalar> operator*(const Vector3<Scalar>& x) const { return R * x + p; }
  /// T_AC = T_AB T_BC.
  Transform operator*(const Transform& o) const { return {R * o.R, R * o.p + p}; }
  /// T_BA (R is taken to be orthonormal).
  Transform inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
  /// The transform in another scalar type (e.g. double to ceres::Jet).
  template <class NewScalar>
  Transform<NewScalar> cast() const {
    return {R.template cast<NewScalar>(), p.template cast<NewScalar>()};
  }
};

/// Rotation by angle `a` (rad) about the x, y or z axis.
///@{
template <class Scalar>
Matrix3<Scalar> rot_x(const Scalar& a) {
  using std::cos;
  using std::sin;
  const Scalar c = cos(a), s = sin(a);
  Matrix3<Scalar> R;
  R << Scalar(1), Scalar(0), Scalar(0), Scalar(0), c, -s, Scalar(0), s, c;
  return R;
}
template <class Scalar>
Matrix3<Scalar> rot_y(const Scalar& a) {
  using std::cos;
  using std::sin;
  const Scalar c = cos(a), s = sin(a);
  Matrix3<Scalar> R;
  R << c, Scalar(0), s, Scalar(0), Scalar(1), Scalar(0), -s, Scalar(0), c;
  return R;
}
template <class Scalar>
Matrix3<Scalar> rot_z(const Scalar& a) {
  using std::cos;
  using std::sin;
  const Scalar c = cos(a), s = sin(a);
  Matrix3<Scalar> R;
  R << c, -s, Scalar(0), s, c, Scalar(0), Scalar(0), Scalar(0), Scalar(1);
  return R;
}
///@}

/// Rotation by angle `a` about the unit axis `u` (Rodrigues).
template <class Scalar>
Matrix3<Scalar> rot_axis(const Vector3<Scalar>& u, const Scalar& a) {
  using std::cos;
  using std::sin;
  const Scalar c = cos(a), s = sin(a);
  Matrix3<Scalar> K;
  K << Scalar(0), -u.z(), u.y(), u.z(), Scalar(0), -u.x(), -u.y(), u.x(), Scalar(0);
  return Matrix3<Scalar>::Identity() + s * K + (Scalar(1) - c) * (K * K);
}

/// Roll-pitch-yaw (phi_z, theta_y, psi_x) to R = Rz(phi_z) Ry(theta_y) Rx(psi_x).
template <class Scalar>
Matrix3<Scalar> rotation_from_rpy(const Vector3<Scalar>& rpy) {
  return rot_z(rpy[0]) * rot_y(rpy[1]) * rot_x(rpy[2]);
}

/// Inverse of rotation_from_rpy, with theta_y in [-pi/2, pi/2]. At theta_y = +-pi/2 (gimbal
/// lock) psi_x is set to 0 and phi_z carries the whole rotation about the vertical.
template <class Scalar>
Vector3<Scalar> rpy_from_rotation(const Matrix3<Scalar>& R) {
  using std::atan2;
  using std::sqrt;
  const Scalar cy = sqrt(R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0));
  if (value_of(cy) > RealOf<Scalar>(1e-12)) {
    return {atan2(R(1, 0), R(0, 0)), atan2(-R(2, 0), cy), atan2(R(2, 1), R(2, 2))};
  }
  return {atan2(-R(0, 1), R(1, 1)), atan2(-R(2, 0), cy), Scalar(0)};
}

/// Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0.
template <class Scalar>
Eigen::Matrix<Scalar, 4, 1> quaternion_from_rotation(const Matrix3<Scalar>& R) {
  const Eigen::Quaternion<Scalar> q(R);
  Eigen::Matrix<Scalar, 4, 1> wxyz(q.w(), q.x(), q.y(), q.z());
  if (value_of(wxyz[0]) < 0) wxyz = -wxyz;
  return wxyz / wxyz.norm();
}

}  // namespace parakin
