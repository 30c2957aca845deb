// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Joint screws of a branch, the reciprocal screw associated with each main-arm joint and
/// the structural wrenches of a branch degeneracy (thesis 3.1.1, 3.4, appendix C.1-C.3),
/// for any branch of the model (revolute or prismatic joints, from its own axes; eq.
/// C.1-C.11 are the example's special case). Everything in F0, model length unit.
///
/// Every wrench of interest passes through the spherical centre p (it is reciprocal to the
/// spherical joint), so it is a force f through p, and f . v_k = f x S_k with v_k the
/// velocity of p per unit rate of main-arm joint k (the columns of J_p_q). The reciprocal
/// screw of joint j is therefore the force along v_a x v_b (a, b the other two joints).
/// Real-time safe: no allocation, no exceptions.

#include <Eigen/SVD>
#include <array>

#include "parakin/core/static_vector.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/screw/screw.hpp"

namespace parakin {

/// The screws of one branch at one configuration, all in F0 (model unit): filled by
/// branch_screws().
template <class Scalar>
struct BranchScrews {
  /// Joint screws in F0: main-arm joints 1-3 (revolute {z; o x z}, prismatic {0; z}, z the
  /// axis of frames[j]), then the spherical joint as three zero-pitch screws through p along
  /// the axes z, x, y of frame 3 (any three independent axes span it).
  std::array<Screw<Scalar>, 6> joint;
  Vector3<Scalar> p = Vector3<Scalar>::Zero();  ///< spherical centre p_i in F0
  /// d p / d q in F0: column j is the velocity of p per unit rate of main-arm joint j
  /// (length/rad for a revolute joint, 1 for a prismatic one).
  Matrix3<Scalar> J_p_q = Matrix3<Scalar>::Zero();
};

/// Joint screws of branch i at joint values q_i.
template <class Scalar>
void branch_screws(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& q_i,
                   BranchScrews<Scalar>& out) {
  std::array<Transform<Scalar>, 4> frames;
  branch_frames(model, data, i, q_i, frames);
  out.p = frames[3] * model.branches[i].centre_3;
  for (int j = 0; j < 3; ++j) {
    const Vector3<Scalar> z = frames[j].R.col(2);
    out.joint[j] = model.branches[i].joints[j].type == JointType::revolute ? line_screw(frames[j].p, z) : free_screw(z);
    out.J_p_q.col(j) = moment_at(out.joint[j], out.p);
  }
  out.joint[3] = line_screw(out.p, Vector3<Scalar>(frames[3].R.col(2)));
  out.joint[4] = line_screw(out.p, Vector3<Scalar>(frames[3].R.col(0)));
  out.joint[5] = line_screw(out.p, Vector3<Scalar>(frames[3].R.col(1)));
}

/// Unit columns of J_p_q (zero where p does not move with the joint): dimensionless, so
/// that rank tests on them are scale- and unit-free.
template <class Scalar>
Matrix3<Scalar> unit_columns(const Matrix3<Scalar>& J) {
  Matrix3<Scalar> U = J;
  for (int j = 0; j < 3; ++j) {
    const Scalar n = J.col(j).norm();
    if (value_of(n) > 0) U.col(j) /= n;
  }
  return U;
}

/// The reciprocal screw associated with main-arm joint j (eq. C.7-C.9 for the example): the
/// unit force through p along v_a x v_b, reciprocal to every joint of the branch but j.
/// `S_x_W` receives S_j x W_j (eq. C.24 generalised; length for a revolute joint). False,
/// and W untouched, if v_a and v_b are parallel within `tolerance` (sine of their angle):
/// the branch is degenerate and the screw is not defined (see structural_wrenches).
template <class Scalar>
bool reciprocal_wrench(const BranchScrews<Scalar>& b, int j, Screw<Scalar>& W, Scalar& S_x_W,
                       const Scalar& tolerance = Constants<Scalar>::tiny()) {
  const Matrix3<Scalar> U = unit_columns(b.J_p_q);
  const Vector3<Scalar> w = U.col((j + 1) % 3).cross(U.col((j + 2) % 3));
  const Scalar n = w.norm();
  if (!(value_of(n) > value_of(tolerance))) return false;
  const Vector3<Scalar> f = w / n;
  W = line_screw(b.p, f);
  S_x_W = f.dot(b.J_p_q.col(j));
  return true;
}

/// Structural wrenches of a branch degeneracy (3.4, eq. C.10-C.11 for the example): unit
/// forces through p reciprocal to every joint of the branch, i.e. normal to every column of
/// J_p_q. One at a simple degeneracy, two at a double one, none otherwise (`tolerance`: the
/// smallest singular value of the unit-column J_p_q relative to the largest).
template <class Scalar>
void structural_wrenches(const BranchScrews<Scalar>& b, StaticVector<Screw<Scalar>, 2>& out,
                         const Scalar& tolerance = Constants<Scalar>::tiny()) {
  out.clear();
  const Eigen::JacobiSVD<Matrix3<Scalar>> svd(unit_columns(b.J_p_q), Eigen::ComputeFullU);
  const Scalar top = svd.singularValues()[0];
  for (int k = 1; k < 3; ++k)
    if (!(value_of(svd.singularValues()[k]) > value_of(tolerance * top)))
      out.push_back(line_screw(b.p, Vector3<Scalar>(svd.matrixU().col(k))));
}

/// Orthonormal basis (first `dim` columns of `basis`) of the forces through p that branch
/// b resists with the joints marked in `actuated` locked: the forces normal to the
/// velocities of p that the passive main-arm joints allow. n actuated joints give n
/// directions away from degeneracies, more where the passive velocities are dependent
/// (the structural wrenches of 3.4); 3 for a fully actuated branch.
template <class Scalar>
void constraint_directions(const BranchScrews<Scalar>& b, const std::array<bool, 3>& actuated, Matrix3<Scalar>& basis,
                           int& dim, const Scalar& tolerance = Constants<Scalar>::tiny()) {
  Matrix3<Scalar> P = unit_columns(b.J_p_q);
  for (int j = 0; j < 3; ++j)
    if (actuated[j]) P.col(j).setZero();
  const Eigen::JacobiSVD<Matrix3<Scalar>> svd(P, Eigen::ComputeFullU);
  dim = 0;
  for (int k = 0; k < 3; ++k)
    if (!(value_of(svd.singularValues()[k]) > value_of(tolerance))) ++dim;
  basis = svd.matrixU();
  for (int k = 0; k < dim; ++k) basis.col(k) = svd.matrixU().col(3 - dim + k);
}

/// The orthogonal projector (3 x 3, dimensionless) onto the forces through p that branch b
/// resists with the joints marked in `actuated` locked: basis * basis^T of
/// constraint_directions, in closed form (same rank decisions), for the real-time index.
template <class Scalar>
Matrix3<Scalar> constraint_projector(const BranchScrews<Scalar>& b, const std::array<bool, 3>& actuated,
                                     const Scalar& tolerance = Constants<Scalar>::tiny()) {
  using std::abs;
  using std::sqrt;
  const Matrix3<Scalar> U = unit_columns(b.J_p_q);
  std::array<Vector3<Scalar>, 3> u;
  int n = 0;
  for (int j = 0; j < 3; ++j)
    if (!actuated[j] && value_of(U.col(j).squaredNorm()) > 0) u[n++] = U.col(j);
  if (n == 0) return Matrix3<Scalar>::Identity();
  const Matrix3<Scalar> I = Matrix3<Scalar>::Identity();
  if (n == 1) return I - u[0] * u[0].transpose();
  if (n == 2) {
    // Singular values of [u_a u_b]: sqrt(1 +- |c|); the small one is |w| / sqrt(1 + |c|).
    const Vector3<Scalar> w = u[0].cross(u[1]);
    const Scalar c = u[0].dot(u[1]), w2 = w.squaredNorm();
    if (value_of(sqrt(w2) / sqrt(Scalar(1) + abs(c))) > value_of(tolerance)) return w * w.transpose() / w2;
    const Vector3<Scalar> e =
        (value_of(c) < 0 ? Vector3<Scalar>(u[0] - u[1]) : Vector3<Scalar>(u[0] + u[1])).normalized();
    return I - e * e.transpose();
  }
  Matrix3<Scalar> basis;
  int dim = 0;
  constraint_directions(b, actuated, basis, dim, tolerance);
  return basis.leftCols(dim) * basis.leftCols(dim).transpose();
}

}  // namespace parakin
