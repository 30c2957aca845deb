// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// A constant-velocity Kalman filter over poses with their covariance: the estimator's
/// streamed pose, velocity and covariance (docs/estimation.md). State: position p, velocity
/// v, orientation R and angular velocity w, all in one frame; the error state is
/// (dp, dθ, dv, dw) with R_true = exp([dθ]x) R, the order of the pose covariance on the
/// wire. Motion between samples is constant velocity driven by white linear and angular
/// acceleration of the given spectral densities. Each measurement is a pose with its 6x6
/// covariance (the fault monitor's per-sample maximum-likelihood pose); one whose innovation
/// lies beyond `gate` (chi-square 6) restarts the pose there, so a jump the motion model
/// cannot explain (a fault before its isolation, another assembly mode) costs no lag. A
/// restart of the pose keeps the velocity and its covariance; reset() forgets both.
/// Allocation-free, exception-free, fixed time.

#include <Eigen/Cholesky>
#include <cmath>

#include <cstdint>

#include "parakin/geometry/transform.hpp"

namespace parakin::estimation {

/// The filter (see the file comment). Lengths are in the unit of the poses it is given and
/// everything is in their frame (the estimator's: T_0E, model unit). set_options() before
/// the first update().
template <class Scalar>
class PoseFilter {
 public:
  using Matrix12 = Eigen::Matrix<Scalar, 12, 12>;  ///< a covariance of the error state (dp, dθ, dv, dw)
  using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;     ///< a pose covariance, of (dp, dθ)
  using Vector6 = Eigen::Matrix<Scalar, 6, 1>;     ///< a pose error (dp, dθ)
  using Pose = Transform<Scalar>;                  ///< a pose in the filter's frame

  /// `acceleration_psd`: linear acceleration noise (unit² / s³); `angular_psd`: angular
  /// (rad² / s³); `gate`: innovation statistic beyond which the filter restarts.
  void set_options(double acceleration_psd, double angular_psd, double gate) noexcept {
    q_linear_ = Scalar(acceleration_psd);
    q_angular_ = Scalar(angular_psd);
    gate_ = Scalar(gate);
  }

  /// Forgets the state: the next update() starts the filter afresh.
  void reset() noexcept { initialised_ = false; }
  /// The next update takes its pose as it is (the velocity kept): what the filter averaged
  /// may hold a fault.
  void restart_pose() noexcept { restart_pose_ = true; }
  /// An update() started the filter since construction or reset().
  bool initialised() const noexcept { return initialised_; }

  /// Takes the measured pose `T` (covariance `C`, positive definite) at time `t_ns`; false
  /// when the filter (re)started there. Real-time safe.
  bool update(const Pose& T, const Matrix6& C, std::int64_t t_ns) noexcept {
    const Scalar dt(seconds_between<RealOf<Scalar>>(t_ns_, t_ns));
    if (!initialised_ || !(dt > Scalar(0)) || dt > Scalar(max_gap_s)) return restart(T, C, t_ns, false);
    predict(dt);
    if (restart_pose_) return restart(T, C, t_ns, true);
    Vector6 z;
    z.template head<3>() = T.p - T_.p;
    z.template tail<3>() = rotation_log(T.R * T_.R.transpose());
    const Matrix6 S = P_.template topLeftCorner<6, 6>() + C;
    const Eigen::LLT<Matrix6> llt(S);
    if (llt.info() != Eigen::Success) return restart(T, C, t_ns, false);
    // With S = L L^T: u = L^-1 z and W = L^-1 P(pose, :) by forward substitution; then the
    // statistic z^T S^-1 z = |u|^2, the update K z = W^T u and K P(pose, :) = W^T W, with
    // K = P(:, pose) S^-1 the gain (P is symmetric).
    const Matrix6 L = llt.matrixL();
    Vector6 inv_diag, u = z;
    Eigen::Matrix<Scalar, 6, 12> W = P_.template topRows<6>();
    for (int i = 0; i < 6; ++i) {
      inv_diag[i] = Scalar(1) / L(i, i);
      for (int k = 0; k < i; ++k) u[i] -= L(i, k) * u[k];
      u[i] *= inv_diag[i];
    }
    for (int c = 0; c < 12; ++c)
      for (int i = 0; i < 6; ++i) {
        Scalar w = W(i, c);
        for (int k = 0; k < i; ++k) w -= L(i, k) * W(k, c);
        W(i, c) = w * inv_diag[i];
      }
    statistic_ = u.squaredNorm();
    if (!(statistic_ <= gate_)) return restart(T, C, t_ns, true);
    const Eigen::Matrix<Scalar, 12, 1> dx = W.transpose() * u;
    T_.p += dx.template segment<3>(0);
    T_.R = rotation_exp(Vector3<Scalar>(dx.template segment<3>(3))) * T_.R;
    v_ += dx.template segment<3>(6);
    w_ += dx.template segment<3>(9);
    // P - W^T W, symmetric by construction: its upper triangle, mirrored.
    for (int col = 0; col < 12; ++col)
      for (int row = 0; row <= col; ++row) {
        const Scalar v = P_(row, col) - W.col(row).dot(W.col(col));
        P_(row, col) = v;
        P_(col, row) = v;
      }
    t_ns_ = t_ns;
    return true;
  }

  /// The state at the latest update(): pose, velocity (unit / s) and angular velocity
  /// (rad / s).
  ///@{
  const Pose& pose() const noexcept { return T_; }
  const Vector3<Scalar>& velocity() const noexcept { return v_; }
  const Vector3<Scalar>& angular_velocity() const noexcept { return w_; }
  ///@}
  /// Covariance of (dp, dθ).
  Matrix6 pose_covariance() const noexcept { return P_.template topLeftCorner<6, 6>(); }
  /// The latest update's innovation statistic (chi-square 6 when the model holds).
  Scalar statistic() const noexcept { return statistic_; }
  /// Updates that (re)started the filter, since construction.
  std::uint64_t restarts() const noexcept { return restarts_; }

 private:
  /// exp([θ]x) and its inverse for |θ| < pi.
  static Matrix3<Scalar> rotation_exp(const Vector3<Scalar>& theta) noexcept {
    const Scalar angle = theta.norm();
    if (!(angle > Scalar(0))) return Matrix3<Scalar>::Identity();
    return rot_axis<Scalar>(Vector3<Scalar>(theta / angle), angle);
  }
  static Vector3<Scalar> rotation_log(const Matrix3<Scalar>& R) noexcept {
    const Eigen::AngleAxis<Scalar> aa(R);
    return aa.angle() * aa.axis();
  }

  /// A gap between samples longer than this restarts the filter (seconds).
  static constexpr double max_gap_s = 0.1;

  /// The filter at pose T, covariance C; `keep_velocity`: with the velocity (predicted to
  /// t_ns) and its covariance, else an unknown one.
  bool restart(const Pose& T, const Matrix6& C, std::int64_t t_ns, bool keep_velocity) noexcept {
    T_ = T;
    const Matrix6 rates = P_.template bottomRightCorner<6, 6>();
    P_.setZero();
    P_.template topLeftCorner<6, 6>() = C;
    if (keep_velocity) {
      P_.template bottomRightCorner<6, 6>() = rates;
    } else {
      // Unknown: a hand's speed lies within 1 unit / s and 1 rad / s per axis; the samples
      // settle it.
      v_.setZero();
      w_.setZero();
      P_.template bottomRightCorner<6, 6>() = Matrix6::Identity();
    }
    restart_pose_ = false;
    t_ns_ = t_ns;
    statistic_ = Scalar(0);
    initialised_ = true;
    ++restarts_;
    return false;
  }

  /// Constant velocity over dt: p += v dt, R = exp([w dt]x) R; the covariance through the
  /// same map, plus the white-acceleration noise.
  void predict(Scalar dt) noexcept {
    T_.p += v_ * dt;
    T_.R = rotation_exp(Vector3<Scalar>(w_ * dt)) * T_.R;
    // P = F P F^T with F = [I dt I; 0 I] over (pose, rate).
    P_.template topRows<6>() += dt * P_.template bottomRows<6>();
    P_.template leftCols<6>() += dt * P_.template rightCols<6>();
    const Scalar dt2 = dt * dt / Scalar(2), dt3 = dt * dt * dt / Scalar(3);
    for (int k = 0; k < 6; ++k) {
      const Scalar q = k < 3 ? q_linear_ : q_angular_;
      P_(k, k) += q * dt3;
      P_(k, k + 6) += q * dt2;
      P_(k + 6, k) += q * dt2;
      P_(k + 6, k + 6) += q * dt;
    }
  }

  Pose T_;
  Vector3<Scalar> v_ = Vector3<Scalar>::Zero(), w_ = Vector3<Scalar>::Zero();
  Matrix12 P_ = Matrix12::Zero();
  std::int64_t t_ns_ = 0;
  Scalar q_linear_{0}, q_angular_{0}, gate_{0}, statistic_{0};
  std::uint64_t restarts_ = 0;
  bool initialised_ = false, restart_pose_ = false;
};

}  // namespace parakin::estimation
