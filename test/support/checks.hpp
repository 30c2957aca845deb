// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Checks of FDP solutions from first principles (forward kinematics and the platform
/// geometry), and printing of reproducers. Independent of fdp.hpp's internals: only the
/// result types of solution.hpp are used.

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "designs.hpp"

namespace parakin {
namespace test {

/// Largest of the position difference and the rotation difference (Frobenius norm).
inline double pose_distance(const Pose<double>& a, const Pose<double>& b) {
  return std::max((a.p - b.p).norm(), (a.R - b.R).norm());
}

inline double points_distance(const Points& a, const Points& b) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

/// RMS platform edge-length error of three points (the FdpSolution::residual definition).
inline double rms_edge_error(const Model<double>& m, const Points& p) {
  double s = 0;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3;
    const double e = (m.branches[a].attachment_P - m.branches[b].attachment_P).norm();
    s += square((p[a] - p[b]).norm() - e);
  }
  return std::sqrt(s / 3);
}

/// Tolerances of check_solution. An exact solution (approximate == false) must be rigid
/// to `rigid`; an approximate one (if allowed) must report as residual its own RMS edge
/// error, at most `max_residual`, and is rigid and posed only to within that residual.
struct SolutionTolerances {
  double fk = 1e-8;        ///< forward kinematics of solution.joints vs solution.points
  double rigid = 1e-7;     ///< |p_i - p_j| vs the attachment distances
  double pose = 1e-7;      ///< pose * attachment_P vs points
  double residual = 1e-7;  ///< reported residual of an exact solution
  bool allow_approximate = false;
  double max_residual = 1e-4;  ///< largest residual of an approximate solution
  double limits = 1e-9;        ///< unsensed joints within their limits
};

/// Every property a returned assembly mode must have; empty string if it has them all,
/// otherwise what is wrong. `q_in` are the joint values given to fdp (sensed ones are
/// reproduced exactly).
template <class Scalar>
std::string check_solution(const Model<double>& m, const Data<double>& d, const Joints<double>& q_in, const Sensed& s,
                           const FdpSolution<Scalar>& sol_in, bool check_limits, const SolutionTolerances& tol = {}) {
  std::ostringstream err;
  err.precision(3);
  Joints<double> q;
  Points pts;
  for (int i = 0; i < 3; ++i) {
    q[i] = sol_in.joints[i].template cast<double>();
    pts[i] = sol_in.points[i].template cast<double>();
  }
  Pose<double> pose = sol_in.pose.template cast<double>();
  const double residual = double(sol_in.residual);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(q[i][j])) err << " joint " << i << "," << j << " not finite;";
      if (s[i][j] && !(Scalar(q_in[i][j]) == sol_in.joints[i][j]))
        err << " sensed joint " << i << "," << j << " changed (" << q_in[i][j] << " -> " << q[i][j] << ");";
      if (!s[i][j] && check_limits && !m.branches[i].joints[j].within_limits(q[i][j], tol.limits))
        err << " unsensed joint " << i << "," << j << " = " << q[i][j] << " outside limits;";
    }
  const Points fk = branch_ends(m, d, q);
  for (int i = 0; i < 3; ++i) {
    const double e = (fk[i] - pts[i]).norm();
    if (!(e <= tol.fk)) err << " FK(joints) of branch " << i << " misses points by " << e << ";";
  }
  const bool approx = sol_in.approximate && tol.allow_approximate;
  // An approximate solution's points are not rigid: each edge may be off by up to
  // sqrt(3) times the RMS, and the fitted pose misses them by about as much.
  const double slack = approx ? 2 * std::max(0.0, residual) : 0.0;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3;
    const double want = (m.branches[a].attachment_P - m.branches[b].attachment_P).norm();
    const double e = std::abs((pts[a] - pts[b]).norm() - want);
    if (!(e <= tol.rigid + slack)) err << " edge " << a << b << " off by " << e << ";";
  }
  const double ortho = (pose.R.transpose() * pose.R - Mat3::Identity()).norm();
  if (!(ortho <= 1e-6) || !(pose.R.determinant() > 0)) err << " pose rotation not proper (" << ortho << ");";
  for (int i = 0; i < 3; ++i) {
    const double e = (pose * m.branches[i].attachment_P - pts[i]).norm();
    if (!(e <= tol.pose + 2 * slack)) err << " pose * attachment " << i << " misses point by " << e << ";";
  }
  if (!std::isfinite(residual) || residual < 0) err << " residual " << residual << " invalid;";
  if (!tol.allow_approximate && sol_in.approximate) err << " approximate on exact input;";
  if (!sol_in.approximate && !(residual <= tol.residual)) err << " residual " << residual << " on exact solution;";
  if (approx) {
    const double rms = rms_edge_error(m, pts);
    if (!(std::abs(residual - rms) <= 1e-9 + 1e-3 * rms))
      err << " reported residual " << residual << " is not the RMS edge error " << rms << ";";
    if (!(residual <= tol.max_residual)) err << " residual " << residual << " above " << tol.max_residual << ";";
  }
  return err.str();
}

inline std::string format_vec(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.17g, %.17g, %.17g)", v[0], v[1], v[2]);
  return buf;
}

inline std::string format_pose(const Pose<double>& T) {
  const Vec3 rpy = rpy_from_rotation(T.R);
  char buf[200];
  std::snprintf(buf, sizeof buf, "rpy (%.6f, %.6f, %.6f) position (%.6f, %.6f, %.6f)", rpy[0], rpy[1], rpy[2], T.p[0],
                T.p[1], T.p[2]);
  return buf;
}

/// Every parameter of a model, with full precision: enough to rebuild it.
inline std::string dump_model(const Model<double>& m) {
  std::ostringstream o;
  o.precision(17);
  o << "model " << m.name << "\n";
  for (int i = 0; i < 3; ++i) {
    const Branch<double>& b = m.branches[i];
    o << "  branch " << i << " base {phi " << b.base.phi << ", r_b " << b.base.r_b << ", z_b " << b.base.z_b
      << ", alpha_b " << b.base.alpha_b << "} centre_3 " << format_vec(b.centre_3) << " attachment_P "
      << format_vec(b.attachment_P) << "\n";
    for (int j = 0; j < 3; ++j) {
      const Joint<double>& jt = b.joints[j];
      o << "    joint " << j << (jt.type == JointType::revolute ? " R" : " P") << " theta " << jt.theta << " d " << jt.d
        << " a " << jt.a << " alpha " << jt.alpha << " beta " << jt.beta << " limits [" << jt.lower << ", " << jt.upper
        << "]\n";
    }
  }
  return o.str();
}

/// A reproducer: the joints, the sensing pattern and the expected pose.
inline std::string reproducer(const std::string& model_label, const Joints<double>& q, const Sensed& s,
                              const Pose<double>& expected) {
  std::ostringstream o;
  o << model_label << ", sensing " << to_string(sensing_case(s)) << " unsensed " << unsensed_name(s) << "\n  q = {"
    << format_vec(q[0]) << ", " << format_vec(q[1]) << ", " << format_vec(q[2]) << "}"
    << "\n  expected pose " << format_pose(expected);
  return o.str();
}

}  // namespace test
}  // namespace parakin
