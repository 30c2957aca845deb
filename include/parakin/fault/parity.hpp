// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The loop-closure consistency of nine joint readings, linearised (the mathematics of GNSS
/// receiver autonomous integrity monitoring, applied to thesis chapter 6):
///
///   e(q) = (|p_1 - p_2| - e_0, |p_0 - p_2| - e_1, |p_0 - p_1| - e_2)   (edge k opposite branch k)
///
/// is zero for any assembly. Readings z = q + n with n ~ N(0, Sigma) (Sigma diagonal, from the
/// potentiometer noise in counts times the gains) give e(z) ~ N(0, S) to first order, with
///   S = J_e_q Sigma J_e_q^T + sigma_edge^2 I,
/// J_e_q the 3x9 Jacobian whose columns are the joint screws projected on the edge
/// directions. T = e^T S^-1 e is chi-square with 3 degrees of freedom: the parity test.
/// Joints set aside ("free": a failed sensor, or one under test) are nuisance parameters and
/// are eliminated; each removes one degree of freedom. The reduction of T when reading i is
/// freed is Baarda's w-test squared, the generalised likelihood ratio of a bias on reading i.
///
/// The same linear algebra gives the maximum-likelihood correction of the readings onto the
/// constraint manifold (a constrained Gauss-Newton step) and, through the branch Jacobians,
/// the Cramer-Rao bound of the platform pose.
///
/// Joint index k = 3 * branch + joint (the model's branch order). Real-time safe: fixed-size
/// Eigen only, no allocation, no exceptions, fixed work.

#include <array>
#include <cstdint>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/newton.hpp"

namespace parakin::fault {

inline constexpr int joint_count = 9;  ///< sensed joints: joint index k = 0..8

/// A set of joints, bit k = joint index k.
using JointMask = std::uint16_t;
/// Joint k is in m.
inline bool has(JointMask m, int k) { return (m >> k) & 1u; }
/// The set of joint k alone.
inline JointMask bit(int k) { return JointMask(1u << k); }
/// The number of joints in m.
inline int count(JointMask m) {
  int n = 0;
  for (int k = 0; k < joint_count; ++k) n += has(m, k);
  return n;
}

/// Nine joint values (or variances) by joint index.
template <class Scalar>
using Vector9 = Eigen::Matrix<Scalar, 9, 1>;
/// A covariance of (dt, dw): position (model unit) then small rotation (rad).
template <class Scalar>
using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;
/// A pose error (dt, dw), as Matrix6.
template <class Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;

/// q by joint index: q[i][j] is entry 3 * i + j.
template <class Scalar>
Vector9<Scalar> stack(const Joints<Scalar>& q) {
  Vector9<Scalar> v;
  for (int i = 0; i < 3; ++i) v.template segment<3>(3 * i) = q[i];
  return v;
}
/// The inverse of stack().
template <class Scalar>
Joints<Scalar> unstack(const Vector9<Scalar>& v) {
  return {Vector3<Scalar>(v.template segment<3>(0)), Vector3<Scalar>(v.template segment<3>(3)),
          Vector3<Scalar>(v.template segment<3>(6))};
}

/// The loop closures at joints q: branch ends p (F0), edge errors e (model unit), J_e_q
/// (3x9, model unit per rad or per unit), and the branch Jacobians J_p_q[i] = dp_i/dq_i
/// (3x3; revolute column z x (p - o), prismatic column z, of the joint's frame).
template <class Scalar>
struct Closure {
  std::array<Vector3<Scalar>, 3> p;                                         ///< branch ends in F0
  Vector3<Scalar> e = Vector3<Scalar>::Zero();                              ///< edge errors, edge k opposite branch k
  Eigen::Matrix<Scalar, 3, 9> J_e_q = Eigen::Matrix<Scalar, 3, 9>::Zero();  ///< de/dq
  std::array<Matrix3<Scalar>, 3> J_p_q;                                     ///< J_p_q[i] = dp_i/dq_i, in F0
};

/// The closures from the branches' evaluation at q (evaluate(model, data, q, branches)).
template <class Scalar>
void evaluate_closure(const Model<Scalar>& model, const Data<Scalar>& data, const Evaluation<Scalar>& branches,
                      Closure<Scalar>& c) {
  for (int i = 0; i < 3; ++i) {
    const std::array<Transform<Scalar>, 4>& F = branches.frames[i];
    c.p[i] = branches.p[i];
    for (int j = 0; j < 3; ++j) {
      const Vector3<Scalar> z = F[j].R.col(2);
      c.J_p_q[i].col(j) =
          model.branches[i].joints[j].type == JointType::revolute ? Vector3<Scalar>(z.cross(c.p[i] - F[j].p)) : z;
    }
  }
  c.J_e_q.setZero();
  for (int k = 0; k < 3; ++k) {
    const int a = detail::edge_a(k), b = detail::edge_b(k);
    const Vector3<Scalar> d = c.p[a] - c.p[b];
    const Scalar len = d.norm();
    c.e[k] = len - data.edge[k];
    if (!(value_of(len) > 0)) continue;
    const Vector3<Scalar> u = d / len;
    c.J_e_q.template block<1, 3>(k, 3 * a) = u.transpose() * c.J_p_q[a];
    c.J_e_q.template block<1, 3>(k, 3 * b) = -(u.transpose() * c.J_p_q[b]);
  }
}

/// The closures at joints q (rad or model unit).
template <class Scalar>
void evaluate_closure(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                      Closure<Scalar>& c) {
  Evaluation<Scalar> branches;
  evaluate(model, data, q, branches);
  evaluate_closure(model, data, branches, c);
}

/// The parity test at one linearisation point.
template <class Scalar>
struct Parity {
  Scalar statistic{0};  ///< T: chi-square with `dof` degrees of freedom when the readings agree
  int dof = 0;          ///< 3 minus the number of free joints
  /// Maximum-likelihood step from the linearisation point: measured joints corrected,
  /// free joints solved (rad or model unit). Add it to the linearisation point.
  Vector9<Scalar> step = Vector9<Scalar>::Zero();
  /// Per measured joint: numerator a_i = J_i^T M e and information c_i = J_i^T M J_i of its
  /// w-test, w_i^2 = a_i^2 / c_i (the GLR of a bias on reading i; 0 when c_i is zero).
  ///@{
  Vector9<Scalar> w_numerator = Vector9<Scalar>::Zero(), w_information = Vector9<Scalar>::Zero();
  ///@}
  Matrix3<Scalar> M = Matrix3<Scalar>::Zero();  ///< S^-1 with the free directions projected out
  bool valid = false;                           ///< S invertible (false: statistic 0)
  /// w_k^2 (dimensionless; 0 for a free joint or zero information).
  Scalar w2(int k) const {
    return value_of(w_information[k]) > 0 ? Scalar(square(w_numerator[k]) / w_information[k]) : Scalar(0);
  }
};

/// Parity at closure c for readings offset from its joints by `offset` (z - q at the
/// linearisation point; zero for free joints), joint variances `variance` (rad^2 or unit^2),
/// extra edge variance `edge_variance` (model unit^2: model error), and free joints `free`
/// (at most two).
template <class Scalar>
void parity(const Closure<Scalar>& c, const typename parakin::detail::NonDeduced<Vector9<Scalar>>::type& offset,
            const typename parakin::detail::NonDeduced<Vector9<Scalar>>::type& variance,
            const typename parakin::detail::NonDeduced<Scalar>::type& edge_variance, JointMask free,
            Parity<Scalar>& out) {
  PARAKIN_ASSERT(count(free) <= 2, "parity: at most two free joints");
  Matrix3<Scalar> S = Matrix3<Scalar>::Identity() * edge_variance;
  Vector3<Scalar> e = c.e;
  Eigen::Matrix<Scalar, 3, 2> J_u = Eigen::Matrix<Scalar, 3, 2>::Zero();
  int idx[2] = {-1, -1}, n_free = 0;
  for (int k = 0; k < joint_count; ++k) {
    if (has(free, k)) {
      J_u.col(n_free) = c.J_e_q.col(k);
      idx[n_free++] = k;
      continue;
    }
    S.noalias() += variance[k] * c.J_e_q.col(k) * c.J_e_q.col(k).transpose();
    e.noalias() += c.J_e_q.col(k) * offset[k];
  }
  out = Parity<Scalar>{};
  out.dof = 3 - n_free;
  Matrix3<Scalar> S_inv;
  Scalar det;
  bool ok = false;
  S.computeInverseAndDetWithCheck(S_inv, det, ok, Scalar(0));
  if (!ok || !(value_of(det) > 0)) return;
  Matrix3<Scalar> M = S_inv;
  Vector3<Scalar> e_free = e;  // e with the free joints solved
  Vector9<Scalar> step = offset;
  if (n_free > 0) {
    const Eigen::Matrix<Scalar, 2, 3> JtS = J_u.transpose() * S_inv;
    const Eigen::Matrix<Scalar, 2, 2> G = JtS * J_u;
    Eigen::Matrix<Scalar, 2, 2> G_inv = Eigen::Matrix<Scalar, 2, 2>::Zero();
    if (n_free == 1) {
      if (!(value_of(G(0, 0)) > 0)) return;
      G_inv(0, 0) = Scalar(1) / G(0, 0);
    } else {
      Scalar det_g;
      bool ok_g = false;
      G.computeInverseAndDetWithCheck(G_inv, det_g, ok_g, Scalar(0));
      if (!ok_g || !(value_of(det_g) > 0)) return;
    }
    const Eigen::Matrix<Scalar, 2, 1> du = -(G_inv * (JtS * e));
    e_free = e + J_u * du;
    M = S_inv - JtS.transpose() * G_inv * JtS;
    for (int m = 0; m < n_free; ++m) step[idx[m]] = du[m];
  }
  const Vector3<Scalar> Se = S_inv * e_free;  // = M e
  for (int k = 0; k < joint_count; ++k) {
    if (has(free, k)) continue;
    step[k] -= variance[k] * c.J_e_q.col(k).dot(Se);
    const Vector3<Scalar> MJ = M * c.J_e_q.col(k);
    out.w_numerator[k] = MJ.dot(e);
    out.w_information[k] = MJ.dot(c.J_e_q.col(k));
  }
  out.statistic = e_free.dot(Se);
  out.step = step;
  out.M = M;
  out.valid = true;
}

/// The inverse of a symmetric positive definite 6 x 6 matrix by Cholesky, one column at a
/// time (a matrix right-hand side would take Eigen's blocked triangular solver, several
/// times the code and the cache lines); false when A is not positive definite.
template <class Scalar>
bool inverse_spd(const Matrix6<Scalar>& A, Matrix6<Scalar>& A_inv) {
  const Eigen::LLT<Matrix6<Scalar>> llt(A);
  if (llt.info() != Eigen::Success) return false;
  for (int c = 0; c < 6; ++c) A_inv.col(c) = llt.solve(Vector6<Scalar>::Unit(c));
  return true;
}

/// Covariance of the platform pose from the measured joints (not `free`), the Cramer-Rao
/// bound (H^T Sigma^-1 H)^-1 with H = dq/dx: dq_i = J_p_q[i]^-1 (dt + dw x (p_i - t)).
/// The pose error is x = (dt, dw) in F0: dt the displacement of the origin of F_P (model
/// unit), dw the small rotation (rad) with R = exp([dw]x) R_true. False when a branch
/// Jacobian or the information matrix is singular (covariance left unchanged).
template <class Scalar>
bool pose_covariance(const Closure<Scalar>& c, const Vector3<Scalar>& t_0P, const Vector9<Scalar>& variance,
                     JointMask free, Matrix6<Scalar>& covariance) {
  Matrix6<Scalar> info = Matrix6<Scalar>::Zero();
  for (int i = 0; i < 3; ++i) {
    Matrix3<Scalar> B_inv;
    Scalar det;
    bool ok = false;
    c.J_p_q[i].computeInverseAndDetWithCheck(B_inv, det, ok, Scalar(1e-12));
    if (!ok) return false;
    const Vector3<Scalar> r = c.p[i] - t_0P;
    Matrix3<Scalar> r_cross;
    r_cross << Scalar(0), -r.z(), r.y(), r.z(), Scalar(0), -r.x(), -r.y(), r.x(), Scalar(0);
    Eigen::Matrix<Scalar, 3, 6> H;
    H.template leftCols<3>() = B_inv;
    H.template rightCols<3>() = -(B_inv * r_cross);
    for (int j = 0; j < 3; ++j) {
      const int k = 3 * i + j;
      if (has(free, k) || !(value_of(variance[k]) > 0)) continue;
      info.noalias() += H.row(j).transpose() * H.row(j) / variance[k];
    }
  }
  return inverse_spd(info, covariance);
}

/// Adds to `covariance` (of (dt, dw), as pose_covariance) the pose error that independent
/// isotropic branch-end errors of `point_variance` per axis (model unit^2: model error) give
/// through the rigid fit of the platform to the three ends: point_variance (A^T A)^-1,
/// A = [I, -[p_i - t]x] stacked. An edge closure then carries 2 point_variance of model
/// error, so point_variance = edge_sigma^2 / 2. False (unchanged) for collinear ends.
template <class Scalar>
bool add_branch_end_covariance(const std::array<Vector3<Scalar>, 3>& p, const Vector3<Scalar>& t_0P,
                               const typename parakin::detail::NonDeduced<Scalar>::type& point_variance,
                               Matrix6<Scalar>& covariance) {
  Matrix6<Scalar> AtA = Matrix6<Scalar>::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vector3<Scalar> r = p[i] - t_0P;
    Matrix3<Scalar> r_cross;
    r_cross << Scalar(0), -r.z(), r.y(), r.z(), Scalar(0), -r.x(), -r.y(), r.x(), Scalar(0);
    Eigen::Matrix<Scalar, 3, 6> A;
    A.template leftCols<3>().setIdentity();
    A.template rightCols<3>() = -r_cross;
    AtA.noalias() += A.transpose() * A;
  }
  Matrix6<Scalar> AtA_inv;
  if (!inverse_spd(AtA, AtA_inv)) return false;
  covariance += point_variance * AtA_inv;
  return true;
}

}  // namespace parakin::fault
