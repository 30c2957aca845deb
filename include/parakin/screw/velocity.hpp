// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Velocity and statics of the platform for any actuation (or sensing) layout (thesis
/// appendix C.4-C.5). The platform twist V = {omega; v0} is in F0 (v0: velocity of the
/// platform point at the origin of F0); a platform wrench F = {f; m0} is the force the
/// branches exert on the platform and its moment about the origin of F0; joint rates and
/// torques are branch-major like Joints (rad/s or length/s; torque or force).
///
/// Each line W (a force f through p_i) of the wrench system gives one equation,
///   W x V = f . v(p_i) = sum over the layout's joints k of branch i of (f . v_k) qdot_k,
/// which is eq. C.14 for the reciprocal screws (f . v_k = 0 for k != j) and stays valid for
/// the structural and combined lines of a degenerate branch. Real-time safe.

#include <Eigen/SVD>

#include "parakin/screw/wrench_system.hpp"

namespace parakin {

/// The outcome of a velocity or statics computation.
enum class ScrewStatus : std::uint8_t {
  ok,                 ///< the result is valid
  uncertain,          ///< the wrench system has order < 6 (uncertainty configuration)
  branch_degenerate,  ///< a branch Jacobian is singular where the computation needs it
  invalid_layout,     ///< fewer than six joints in the layout, or a branch with none
};

/// The enumerator's name, e.g. "branch_degenerate" (a static string).
inline const char* to_string(ScrewStatus s) {
  switch (s) {
    case ScrewStatus::ok:
      return "ok";
    case ScrewStatus::uncertain:
      return "uncertain";
    case ScrewStatus::branch_degenerate:
      return "branch_degenerate";
    case ScrewStatus::invalid_layout:
      return "invalid_layout";
  }
  return "invalid_layout";
}

/// Velocity of the platform point at p (F0, model unit) under twist V (F0).
template <class Scalar>
Vector3<Scalar> point_velocity(const Screw<Scalar>& V, const Vector3<Scalar>& p) {
  return moment_at(V, p);
}

/// Inverse velocity (eq. C.25-C.27 generalised): every main-arm joint rate for platform
/// twist V, qdot_j = (V x W_j) / (S_j x W_j) with the reciprocal screws of each branch.
/// branch_degenerate if a branch Jacobian is singular (relative `tolerance`).
template <class Scalar>
ScrewStatus inverse_velocity(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                             const Screw<Scalar>& V, Joints<Scalar>& qdot,
                             const Scalar& tolerance = Constants<Scalar>::tiny()) {
  for (int i = 0; i < 3; ++i) {
    BranchScrews<Scalar> b;
    branch_screws(model, data, i, q[i], b);
    for (int j = 0; j < 3; ++j) {
      Screw<Scalar> W;
      Scalar S_x_W;
      if (!reciprocal_wrench(b, j, W, S_x_W, tolerance) ||
          !(std::abs(value_of(S_x_W)) > value_of(tolerance * b.J_p_q.col(j).norm())))
        return ScrewStatus::branch_degenerate;
      qdot[i][j] = reciprocal_product(W, V) / S_x_W;
    }
  }
  return ScrewStatus::ok;
}

namespace detail {

inline bool valid_layout(const Actuated& a) {
  const int n0 = sensed_count(a, 0), n1 = sensed_count(a, 1), n2 = sensed_count(a, 2);
  return n0 > 0 && n1 > 0 && n2 > 0 && n0 + n1 + n2 >= 6;
}

/// f . v_k for line l of the system and joint k of its branch.
template <class Scalar>
Scalar line_rate(const WrenchSystem<Scalar>& ws, int l, int k) {
  const int i = ws.labels[l].branch;
  return Vector3<Scalar>(ws.lines.col(l).template head<3>()).dot(ws.branches[i].J_p_q.col(k));
}

/// The twist from the scaled unknowns {v_c; L omega} (the pairing of scaled_wrench rows).
template <class Scalar>
Screw<Scalar> twist_from_scaled(const WrenchSystem<Scalar>& ws, const Eigen::Matrix<Scalar, 6, 1>& x) {
  Screw<Scalar> V;
  V.template head<3>() = x.template tail<3>() / ws.length;
  V.template tail<3>() = x.template head<3>() + ws.centre.cross(Vector3<Scalar>(V.template head<3>()));
  return V;
}

}  // namespace detail

/// Forward velocity from the rates of the joints in `sensed` (eq. C.14-C.15 generalised; least
/// squares when more than six are sensed; unsensed entries of qdot are ignored). With all
/// nine sensed, from the branch-end velocities (eq. C.19-C.22), which needs no reciprocal
/// screws and holds at branch degeneracies. `ws` is caller-owned scratch.
template <class Scalar>
ScrewStatus forward_velocity(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                             const Joints<Scalar>& qdot, const Sensed& sensed, Screw<Scalar>& V,
                             WrenchSystem<Scalar>& ws, const Scalar& tolerance = Constants<Scalar>::tiny()) {
  if (!detail::valid_layout(sensed)) return ScrewStatus::invalid_layout;
  if (sensed_count(sensed, 0) + sensed_count(sensed, 1) + sensed_count(sensed, 2) == 9) {
    // C.19-C.22: branch-end velocities, the centroid's velocity their mean, omega from
    // v_i - v_c = omega x (p_i - c) in least squares.
    std::array<Vector3<Scalar>, 3> p, v;
    for (int i = 0; i < 3; ++i) {
      BranchScrews<Scalar> b;
      branch_screws(model, data, i, q[i], b);
      p[i] = b.p;
      v[i] = b.J_p_q * qdot[i];
    }
    const Vector3<Scalar> c = (p[0] + p[1] + p[2]) / Scalar(3), v_c = (v[0] + v[1] + v[2]) / Scalar(3);
    Matrix3<Scalar> A = Matrix3<Scalar>::Zero();
    Vector3<Scalar> rhs = Vector3<Scalar>::Zero();
    for (int i = 0; i < 3; ++i) {
      const Matrix3<Scalar> K = -skew(Vector3<Scalar>(p[i] - c));  // omega x r = -[r] omega
      A += K.transpose() * K;
      rhs += K.transpose() * (v[i] - v_c);
    }
    const Eigen::JacobiSVD<Matrix3<Scalar>> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (!(value_of(svd.singularValues()[2]) > value_of(tolerance * svd.singularValues()[0])))
      return ScrewStatus::uncertain;  // collinear branch ends
    const Vector3<Scalar> omega = svd.solve(rhs);
    V.template head<3>() = omega;
    V.template tail<3>() = v_c + c.cross(omega);
    return ScrewStatus::ok;
  }
  wrench_system(model, data, q, sensed, ws, tolerance);
  Eigen::Matrix<Scalar, WrenchSystem<Scalar>::capacity, 6> A;
  Eigen::Matrix<Scalar, WrenchSystem<Scalar>::capacity, 1> b;
  A.setZero();
  b.setZero();
  for (int l = 0; l < ws.count; ++l) {
    const int i = ws.labels[l].branch;
    A.row(l) = scaled_wrench(ws, ws.branches[i].p, Vector3<Scalar>(ws.lines.col(l).template head<3>())).transpose();
    for (int k = 0; k < 3; ++k)
      if (sensed[i][k]) b[l] += detail::line_rate(ws, l, k) * qdot[i][k];
  }
  // Least squares through the SVD of A^T = U S V^T (6 x 9, the shape inverse_statics
  // decomposes; for the 9 x 6 one GCC 12 reports a false -Wmaybe-uninitialized):
  // A = V S U^T, so x = U S^-1 V^T b, rank deficient when sigma_6 <= tolerance sigma_1.
  const Eigen::JacobiSVD<Eigen::Matrix<Scalar, 6, WrenchSystem<Scalar>::capacity>> svd(
      A.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix<Scalar, 6, 1>& sigma = svd.singularValues();
  if (!(value_of(sigma[5]) > value_of(tolerance * sigma[0]))) return ScrewStatus::uncertain;
  const Eigen::Matrix<Scalar, 6, 1> x =
      svd.matrixU() * (svd.matrixV().template leftCols<6>().transpose() * b).cwiseQuotient(sigma);
  V = detail::twist_from_scaled(ws, x);
  return ScrewStatus::ok;
}

/// Forward statics (eq. C.30-C.31): the platform wrench F of actuator torques tau (entries
/// outside `actuated` ignored), F = sum_j W_j tau_j / (S_j x W_j). branch_degenerate where an
/// actuated joint has no reciprocal screw or cannot load it (S_j x W_j = 0).
template <class Scalar>
ScrewStatus forward_statics(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                            const Actuated& actuated, const Joints<Scalar>& tau, Screw<Scalar>& F,
                            const Scalar& tolerance = Constants<Scalar>::tiny()) {
  if (!detail::valid_layout(actuated)) return ScrewStatus::invalid_layout;
  F.setZero();
  for (int i = 0; i < 3; ++i) {
    BranchScrews<Scalar> b;
    branch_screws(model, data, i, q[i], b);
    for (int j = 0; j < 3; ++j) {
      if (!actuated[i][j]) continue;
      Screw<Scalar> W;
      Scalar S_x_W;
      if (!reciprocal_wrench(b, j, W, S_x_W, tolerance) ||
          !(std::abs(value_of(S_x_W)) > value_of(tolerance * b.J_p_q.col(j).norm())))
        return ScrewStatus::branch_degenerate;
      F += W * (tau[i][j] / S_x_W);
    }
  }
  return ScrewStatus::ok;
}

/// Inverse statics (eq. C.32-C.33): actuator torques that make the branches exert wrench F
/// on the platform (tau_j = w_j (S_j x W_j), [W] w = F); with redundant actuation the
/// least-norm torques (the load shared, 7.1.3). Entries outside `actuated` are set to 0.
template <class Scalar>
ScrewStatus inverse_statics(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                            const Actuated& actuated, const Screw<Scalar>& F, Joints<Scalar>& tau,
                            WrenchSystem<Scalar>& ws, const Scalar& tolerance = Constants<Scalar>::tiny()) {
  if (!detail::valid_layout(actuated)) return ScrewStatus::invalid_layout;
  wrench_system(model, data, q, actuated, ws, tolerance);
  // Columns: the scaled wrench of each actuated joint per unit torque, W_j / (S_j x W_j).
  Eigen::Matrix<Scalar, 6, WrenchSystem<Scalar>::capacity> A;
  A.setZero();
  for (int l = 0; l < ws.count; ++l) {
    const WrenchLabel& lab = ws.labels[l];
    if (lab.kind != WrenchKind::actuated) return ScrewStatus::branch_degenerate;
    const Scalar c = detail::line_rate(ws, l, lab.joint);
    if (!(std::abs(value_of(c)) > value_of(tolerance * ws.branches[lab.branch].J_p_q.col(lab.joint).norm())))
      return ScrewStatus::branch_degenerate;
    A.col(l) = scaled_wrench(ws, ws.branches[lab.branch].p, Vector3<Scalar>(ws.lines.col(l).template head<3>())) / c;
  }
  Eigen::Matrix<Scalar, 6, 1> F_s;
  F_s.template head<3>() = F.template head<3>();
  F_s.template tail<3>() = (F.template tail<3>() - ws.centre.cross(Vector3<Scalar>(F.template head<3>()))) / ws.length;
  Eigen::JacobiSVD<decltype(A)> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(value_of(tolerance));
  if (svd.rank() < 6) return ScrewStatus::uncertain;
  const Eigen::Matrix<Scalar, WrenchSystem<Scalar>::capacity, 1> t = svd.solve(F_s);
  for (int i = 0; i < 3; ++i) tau[i].setZero();
  for (int l = 0; l < ws.count; ++l) tau[ws.labels[l].branch][ws.labels[l].joint] = t[l];
  return ScrewStatus::ok;
}

}  // namespace parakin
