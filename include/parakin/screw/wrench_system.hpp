// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The wrench system of an actuation layout and its uncertainty analysis (thesis 3.1-3.4):
/// the reciprocal screws of the actuated joints (and the structural wrenches of degenerate
/// branches), the rank and singular values of the system, a scale-aware conditioning index
/// and the unconstrained twists of an uncertainty configuration.
///
/// Two matrices describe one system. `lines` holds the thesis's lines: per branch, the
/// reciprocal screw W_j of each actuated joint j, completed at a degeneracy by structural
/// wrenches up to what the branch resists; the case classifier (cases.hpp) and the velocity
/// and statics (velocity.hpp) use them. `scaled` holds, per branch, an orthonormal basis of
/// the same forces with moments taken about the centroid c of the branch ends and divided by
/// the platform radius L: its singular values do not depend on the basis chosen in a branch,
/// on the base frame, or on the length unit, and they do not fall when two reciprocal screws
/// of one branch merge at a branch degeneracy (the branch still resists the same forces).
/// Real-time safe: no allocation, no exceptions, bounded time.

#include <Eigen/Eigenvalues>

#include "parakin/screw/branch_screws.hpp"

namespace parakin {

/// Which main-arm joints are actuated, branch-major like Sensed (the nomenclature n1-n2-n3
/// of 3.1.2 counts them per branch).
using Actuated = Sensed;

/// Where a wrench of the line matrix comes from.
enum class WrenchKind : std::uint8_t {
  actuated,    ///< the reciprocal screw of actuated joint `joint`
  structural,  ///< reciprocal to every joint of a degenerate branch (3.4)
  combined,    ///< at a degeneracy: a force the branch's actuators resist only together
};

/// The origin of one column of WrenchSystem::lines.
struct WrenchLabel {
  std::int8_t branch = -1;                 ///< 0-based branch the wrench acts on
  std::int8_t joint = -1;                  ///< 0-based actuated joint, -1 unless kind == actuated
  WrenchKind kind = WrenchKind::actuated;  ///< actuated, structural or combined
};

/// The wrenches the actuators and the branches apply to the platform, at one configuration
/// (wrench_system.hpp). Fixed size; filled by wrench_system() (three or four branches).
/// Branches: 3, or 4 for the 3-4 form (screw/four_branch_wrenches.hpp).
template <class Scalar, int Branches = 3>
struct WrenchSystem {
  static constexpr int branch_count = Branches;       ///< 3 or 4
  static constexpr int capacity = 3 * Branches;       ///< the most wrenches: three per branch
  using Matrix = Eigen::Matrix<Scalar, 6, capacity>;  ///< one wrench per column
  /// Unit zero-pitch wrenches {f; p x f} in F0, columns [0, count), branch by branch.
  Matrix lines = Matrix::Zero();
  std::array<WrenchLabel, capacity> labels{};  ///< labels[k]: the origin of lines.col(k)
  int count = 0;                               ///< columns of `lines` in use
  /// The same system, orthonormal per branch, {f; (p - c) x f / L}; columns [0, scaled_count).
  Matrix scaled = Matrix::Zero();
  int scaled_count = 0;                                 ///< columns of `scaled` in use: the sum of branch_dim
  std::array<BranchScrews<Scalar>, Branches> branches;  ///< each branch's joint screws (F0)
  std::array<int, Branches> branch_dim{};               ///< forces each branch resists (3.4: may exceed n_i)
  std::array<bool, Branches> degenerate{};              ///< J_p_q rank deficient (3.4); set only with lines
  Vector3<Scalar> centre = Vector3<Scalar>::Zero();     ///< c: centroid of the branch ends (F0)
  Scalar length{1};                                     ///< L: RMS distance of the ends from c
};

/// The scaled wrench {f; (p - c) x f / L} of force f (F0) through point p (F0, model unit),
/// with c and L of `ws`.
template <class Scalar, int B>
Screw<Scalar> scaled_wrench(const WrenchSystem<Scalar, B>& ws, const Vector3<Scalar>& p, const Vector3<Scalar>& f) {
  Screw<Scalar> s;
  s.template head<3>() = f;
  s.template tail<3>() = (p - ws.centre).cross(f) / ws.length;
  return s;
}

namespace detail {

/// Appends unit direction f to the accepted directions of one branch (Gram-Schmidt in
/// `ortho`) if it is independent of them; true if appended.
template <class Scalar>
bool accept_direction(Matrix3<Scalar>& ortho, int& n, const Vector3<Scalar>& f, const Scalar& tolerance) {
  Vector3<Scalar> r = f;
  for (int k = 0; k < n; ++k) r -= ortho.col(k).dot(r) * ortho.col(k);
  const Scalar len = r.norm();
  if (!(value_of(len) > value_of(tolerance))) return false;
  ortho.col(n++) = r / len;
  return true;
}

template <class Scalar, int B>
void add_line(WrenchSystem<Scalar, B>& ws, int i, const Vector3<Scalar>& f, WrenchKind kind, int joint) {
  ws.lines.col(ws.count) = line_screw(ws.branches[i].p, f);
  ws.labels[ws.count] = {std::int8_t(i), std::int8_t(joint), kind};
  ++ws.count;
}

/// The centroid c of the branch ends (ws.branches, already filled) and their RMS distance L.
template <class Scalar, int B>
void centre_and_scale(WrenchSystem<Scalar, B>& ws) {
  using std::sqrt;
  ws.centre.setZero();
  for (int i = 0; i < B; ++i) ws.centre += ws.branches[i].p / Scalar(B);
  Scalar ss(0);
  for (int i = 0; i < B; ++i) ss += (ws.branches[i].p - ws.centre).squaredNorm();
  ws.length = sqrt(ss / Scalar(B));
  if (!(value_of(ws.length) > 0)) ws.length = Scalar(1);
}

/// The scaled and line matrices from ws.branches (already filled): c and L, then each
/// branch's wrenches.
template <class Scalar, int B>
void assemble(WrenchSystem<Scalar, B>& ws, const std::array<std::array<bool, 3>, std::size_t(B)>& actuated,
              const Scalar& tolerance, bool with_lines) {
  centre_and_scale(ws);
  ws.count = ws.scaled_count = 0;
  ws.lines.setZero();
  ws.scaled.setZero();
  for (int i = 0; i < B; ++i) {
    const BranchScrews<Scalar>& b = ws.branches[i];
    Matrix3<Scalar> basis;
    int dim = 0;
    constraint_directions(b, actuated[i], basis, dim, tolerance);
    ws.branch_dim[i] = dim;
    for (int k = 0; k < dim; ++k)
      ws.scaled.col(ws.scaled_count++) = scaled_wrench(ws, b.p, Vector3<Scalar>(basis.col(k)));
    if (!with_lines) continue;
    StaticVector<Screw<Scalar>, 2> structural;
    structural_wrenches(b, structural, tolerance);
    ws.degenerate[i] = !structural.empty();
    Matrix3<Scalar> ortho;
    int n = 0;
    for (int j = 0; j < 3 && n < dim; ++j) {
      Screw<Scalar> W;
      Scalar S_x_W;
      if (actuated[i][j] && reciprocal_wrench(b, j, W, S_x_W, tolerance) &&
          accept_direction(ortho, n, Vector3<Scalar>(W.template head<3>()), tolerance))
        add_line(ws, i, Vector3<Scalar>(W.template head<3>()), WrenchKind::actuated, j);
    }
    for (const Screw<Scalar>& S : structural)
      if (n < dim && accept_direction(ortho, n, Vector3<Scalar>(S.template head<3>()), tolerance))
        add_line(ws, i, Vector3<Scalar>(S.template head<3>()), WrenchKind::structural, -1);
    for (int k = 0; k < dim && n < dim; ++k)
      if (accept_direction(ortho, n, Vector3<Scalar>(basis.col(k)), tolerance))
        add_line(ws, i, Vector3<Scalar>(ortho.col(n - 1)), WrenchKind::combined, -1);
  }
}

}  // namespace detail

/// The wrench system of layout `actuated` at joint values q (all nine, branch-major).
/// `tolerance` is relative (sines of angles, singular values of unit-column Jacobians);
/// with `with_lines` false only the scaled matrix is built (what the index needs).
template <class Scalar>
void wrench_system(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                   const Actuated& actuated, WrenchSystem<Scalar>& ws,
                   const Scalar& tolerance = Constants<Scalar>::tiny(), bool with_lines = true) {
  for (int i = 0; i < 3; ++i) branch_screws(model, data, i, q[i], ws.branches[i]);
  detail::assemble(ws, actuated, tolerance, with_lines);
}

/// The wrench system's order, singular values and unconstrained twists.
template <class Scalar>
struct WrenchAnalysis {
  int rank = 0;  ///< order of the wrench system (6: no uncertainty)
  /// Singular values of the scaled matrix, descending (dimensionless; zeros where the
  /// system has fewer than six wrenches).
  Eigen::Matrix<Scalar, 6, 1> singular_values = Eigen::Matrix<Scalar, 6, 1>::Zero();
  /// sigma_6 / sigma_1 in [0, 1]: 0 at an uncertainty configuration.
  Scalar index{0};
  /// Twists {omega; v0} in F0 reciprocal to every wrench (6 - rank of them, orthonormal in the
  /// scaled metric {L omega; v_c}): the platform's unconstrained instantaneous motions.
  StaticVector<Screw<Scalar>, 6> twists;
};

/// Rank (singular values at most `tolerance` times the largest count as zero), singular
/// values, index and unconstrained twists of a wrench system (JacobiSVD of the 6 x 9
/// scaled matrix; 6 x 12 for four branches).
template <class Scalar, int B>
void analyse(const WrenchSystem<Scalar, B>& ws, WrenchAnalysis<Scalar>& out,
             const Scalar& tolerance = Constants<Scalar>::tiny()) {
  const Eigen::JacobiSVD<typename WrenchSystem<Scalar, B>::Matrix> svd(ws.scaled, Eigen::ComputeFullU);
  out.singular_values = svd.singularValues().template head<6>();
  const Scalar top = out.singular_values[0];
  out.index = value_of(top) > 0 ? Scalar(out.singular_values[5] / top) : Scalar(0);
  out.rank = 0;
  for (int k = 0; k < 6; ++k)
    if (value_of(out.singular_values[k]) > value_of(tolerance * top)) ++out.rank;
  out.twists.clear();
  for (int k = out.rank; k < 6; ++k) {
    const Vector3<Scalar> v_c = svd.matrixU().col(k).template head<3>();
    const Vector3<Scalar> omega = svd.matrixU().col(k).template tail<3>() / ws.length;
    Screw<Scalar> t;
    t.template head<3>() = omega;
    t.template tail<3>() = v_c + ws.centre.cross(omega);
    out.twists.push_back(t);
  }
}

namespace detail {

/// sigma_6 / sigma_1 of the scaled matrix from the eigenvalues of its 6 x 6 Gram matrix,
/// built branch by branch from c, L and the branch screws (ws.branches, already filled):
/// branch i adds sum_k {f_k; R f_k} {f_k; R f_k}^T = [P, -P R; R P, -R P R], with R the skew
/// matrix of (p_i - c) / L and P the projector onto the forces the branch resists.
template <class Scalar, int B>
Scalar gram_index(WrenchSystem<Scalar, B>& ws, const std::array<std::array<bool, 3>, std::size_t(B)>& actuated,
                  const Scalar& tolerance) {
  using std::sqrt;
  centre_and_scale(ws);
  Matrix6<Scalar> G = Matrix6<Scalar>::Zero();
  for (int i = 0; i < B; ++i) {
    const Matrix3<Scalar> P = constraint_projector(ws.branches[i], actuated[i], tolerance);
    const Matrix3<Scalar> R = skew(Vector3<Scalar>((ws.branches[i].p - ws.centre) / ws.length));
    const Matrix3<Scalar> RP = R * P;
    G.template topLeftCorner<3, 3>() += P;
    G.template bottomLeftCorner<3, 3>() += RP;
    G.template bottomRightCorner<3, 3>() -= RP * R;
  }
  G.template topRightCorner<3, 3>() = G.template bottomLeftCorner<3, 3>().transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix6<Scalar>> eig(G, Eigen::EigenvaluesOnly);
  const Scalar lo = eig.eigenvalues()[0], hi = eig.eigenvalues()[5];
  if (!(value_of(hi) > 0) || !(value_of(lo) > 0)) return Scalar(0);
  return sqrt(lo / hi);
}

}  // namespace detail

/// The conditioning index of layout `actuated` at joint values q: sigma_6 / sigma_1 of the
/// scaled wrench matrix (1 for a perfectly conditioned system, 0 at an uncertainty
/// configuration; dimensionless, independent of the length unit and the base frame).
/// Computed from the eigenvalues of the 6 x 6 Gram matrix, accurate to about 1e-8 for
/// double: use analyse() to decide rank at exact singularities. Real-time safe; `ws` is
/// caller-owned scratch.
template <class Scalar>
Scalar conditioning_index(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q,
                          const Actuated& actuated, WrenchSystem<Scalar>& ws,
                          const Scalar& tolerance = Constants<Scalar>::tiny()) {
  for (int i = 0; i < 3; ++i) branch_screws(model, data, i, q[i], ws.branches[i]);
  return detail::gram_index(ws, actuated, tolerance);
}

}  // namespace parakin
