// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Calibration residuals, written once and templated on the scalar, through the same
/// forward kinematics the FDP uses (kinematics/forward.hpp), so ceres::Jet differentiates
/// them automatically. Header-only, no Ceres.
///
/// The solver's parameter vector y has `solver_size` entries: the 60 named parameters
/// (parameters.hpp, by index) with one change that keeps the problem well conditioned, then
/// the fixture's mounting pose:
///   - the offset slot of each sensor holds the joint value at the pivot reading instead
///     (theta_pivot = gain * pivot + offset, pivot = mid-span, 2048 counts), so a gain moves
///     about mid-span and keeps the angle there;
///   - y[60..65] = (rx, ry, rz, x, y, z): T_0F = Rz(rz) Ry(ry) Rx(rx) + (x, y, z), the pose of
///     the calibration fixture's frame in F0 (identity when the fixture is mounted as built).

#include <array>

#include "parakin/calibration/parameters.hpp"
#include "parakin/kinematics/forward.hpp"

namespace parakin::calibration {

/// Entries of the mounting pose in y, and of y in all.
///@{
inline constexpr int mount_size = 6;
inline constexpr int solver_size = parameter_count + mount_size;
///@}

/// Counts of the nine pots at one pose, branch-major: counts[i][j] is joint j of branch i.
using PoseCounts = std::array<std::array<double, 3>, 3>;

/// y of `model` (the mounting pose zero).
inline std::array<double, solver_size> to_solver(const Model<double>& model, double pivot) {
  std::array<double, solver_size> y{};
  for (int i = 0; i < parameter_count; ++i) y[i] = parameter(model, i);
  for (int i = 0; i < parameter_count; ++i)
    if (is_offset(kind_of(i))) y[i] += y[i - 1] * pivot;
  return y;
}

/// Writes the 60 parameters of y into `model` (the other fields are kept).
template <class T>
void apply_solver(const T* y, double pivot, Model<T>& model) {
  for (int i = 0; i < parameter_count; ++i)
    parameter(model, i) = is_offset(kind_of(i)) ? T(y[i] - y[i - 1] * T(pivot)) : y[i];
}

/// The three branch ends in F0 for the pose's counts (q = gain * counts + offset, eq. D.1).
template <class T>
std::array<Vector3<T>, 3> branch_ends(const Model<T>& model, const Data<T>& data, const PoseCounts& counts) {
  std::array<Vector3<T>, 3> p;
  for (int i = 0; i < 3; ++i) {
    Vector3<T> q;
    for (int j = 0; j < 3; ++j) {
      const Sensor<T>& s = model.branches[i].sensors[j];
      q[j] = s.gain * T(counts[i][j]) + s.offset;
    }
    p[i] = branch_end(model, data, i, q);
  }
  return p;
}

/// Edge order of every distance residual and report: AB, BC, AC (branches 0-1, 1-2, 0-2;
/// the thesis's p0p1, p1p2, p0p2).
inline constexpr int edge_pairs[3][2] = {{0, 1}, {1, 2}, {0, 2}};

/// The platform's edge lengths in that order, from its attachment points.
inline Vector3<double> platform_edges(const Model<double>& model) {
  Vector3<double> e;
  for (int k = 0; k < 3; ++k)
    e[k] = (model.branches[edge_pairs[k][0]].attachment_P - model.branches[edge_pairs[k][1]].attachment_P).norm();
  return e;
}

/// Branch-end distance errors of one pose (thesis eqs. 5.9-5.11): |p_i - p_j| - d_ij for
/// AB, BC, AC, in the model's unit. Eq. 5.9 is the same error in squared distances; the
/// plain distance error weighs every pose alike and is what Tables 5.5/5.8/5.11 report.
/// The residual is `weight` times the three errors: the calibration whitens each pose's
/// errors by the covariance the counts' noise gives them (AB and AC share branch A's
/// sensors), so that the least-squares estimate and its standard errors are honest.
struct DistanceResidual {
  Model<double> base;     ///< fields that are not calibration parameters (joint types, P points)
  PoseCounts counts;      ///< the pose's nine pot readings
  Vector3<double> edges;  ///< d_AB, d_BC, d_AC (model unit)
  double pivot = 2048;    ///< the reading (counts) at which y's offset slots hold the joint value
  /// Whitening of the three errors (identity: the plain errors, in model unit).
  Matrix3<double> weight = Matrix3<double>::Identity();

  /// The Ceres cost functor: r[0..2] from y (`solver_size` entries); always true. Copies
  /// the model (allocates): calibration code, not for the real-time path.
  template <class T>
  bool operator()(const T* y, T* r) const {
    Model<T> m = base.cast<T>();
    apply_solver(y, pivot, m);
    const Data<T> d(m);
    const std::array<Vector3<T>, 3> p = branch_ends(m, d, counts);
    Vector3<T> e;
    for (int k = 0; k < 3; ++k) e[k] = (p[edge_pairs[k][0]] - p[edge_pairs[k][1]]).norm() - T(edges[k]);
    const Vector3<T> w = weight.cast<T>() * e;
    for (int k = 0; k < 3; ++k) r[k] = w[k];
    return true;
  }
};

/// d(errors)/d(counts) of one pose at solver vector y (3 x 9, central differences).
inline Eigen::Matrix<double, 3, 9> distance_count_jacobian(const DistanceResidual& unweighted, const double* y) {
  Eigen::Matrix<double, 3, 9> G;
  DistanceResidual r = unweighted;
  r.weight.setIdentity();
  for (int c = 0; c < 9; ++c) {
    double plus[3], minus[3];
    const double h = 0.5, keep = r.counts[c / 3][c % 3];
    r.counts[c / 3][c % 3] = keep + h;
    r(y, plus);
    r.counts[c / 3][c % 3] = keep - h;
    r(y, minus);
    r.counts[c / 3][c % 3] = keep;
    for (int k = 0; k < 3; ++k) G(k, c) = (plus[k] - minus[k]) / (2 * h);
  }
  return G;
}

/// The fixture pose of a log row: (x, y, z, thx, thy, thz), R = Rz(thz) Ry(thy) Rx(thx).
inline Pose<double> fixture_pose(const std::array<double, 6>& f) {
  Pose<double> T;
  T.R = rotation_from_rpy(Vector3<double>(f[5], f[4], f[3]));
  T.p = {f[0], f[1], f[2]};
  return T;
}

/// End-effector pose error against a fixture pose (thesis eq. 5.6): the platform pose from
/// the three branch ends (eqs. 2.1-2.4) against T_0F * T_FP (fixture pose in the mounted
/// fixture frame); residuals (position error, model unit; w * rotation error, rad, the
/// small-angle vector of R_meas^T R of the eq. 5.6 footnote).
struct PoseResidual {
  Model<double> base;   ///< fields that are not calibration parameters (joint types, P points)
  PoseCounts counts;    ///< the pose's nine pot readings
  Pose<double> T_FP;    ///< the fixture pose (Table 5.2)
  double weight = 1.0;  ///< w of eq. 5.6, model unit per radian
  double pivot = 2048;  ///< the reading (counts) at which y's offset slots hold the joint value

  /// The Ceres cost functor: r[0..2] the position error in F0, r[3..5] the weighted
  /// rotation error, from y (`solver_size` entries, the mounting pose included); always
  /// true. Copies the model (allocates): calibration code, not for the real-time path.
  template <class T>
  bool operator()(const T* y, T* r) const {
    Model<T> m = base.cast<T>();
    apply_solver(y, pivot, m);
    const Data<T> d(m);
    const Pose<T> T_0P = platform_from_points(d, branch_ends(m, d, counts));
    const T* mount = y + parameter_count;
    Pose<T> T_0F;
    T_0F.R = rotation_from_rpy(Vector3<T>(mount[2], mount[1], mount[0]));
    T_0F.p = Vector3<T>(mount[3], mount[4], mount[5]);
    const Pose<T> T_meas = T_0F * T_FP.template cast<T>();
    const Matrix3<T> E = T_meas.R.transpose() * T_0P.R;
    const Vector3<T> dp = T_0P.p - T_meas.p;
    const T w(weight);
    r[0] = dp.x();
    r[1] = dp.y();
    r[2] = dp.z();
    r[3] = w * T(0.5) * (E(2, 1) - E(1, 2));
    r[4] = w * T(0.5) * (E(0, 2) - E(2, 0));
    r[5] = w * T(0.5) * (E(1, 0) - E(0, 1));
    return true;
  }
};

}  // namespace parakin::calibration
