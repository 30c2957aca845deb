// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Forward displacement (thesis chapter 2) for every sensing case: 3-3-3, 3-3-2, 3-3-1,
/// 3-2-2, 3-2-1 in closed form (section 2.3) and 2-2-2 by the eliminant of degree 16 of
/// three_curves.hpp (2.2.6); any permutation of branches and joints, revolute or prismatic
/// unsensed joints. Every real assembly mode is returned (at most 1, 2, 4, 4, 8 and 16).
///
/// With branch i fully sensed, its end p_i is known. A second branch j is fully sensed too
/// (3-3-x) or traces a circle or line, which meets the sphere about p_i of radius |p_i p_j|
/// in at most two points (3-2-x). For each p_j, branch k's end lies on the circle C_ij
/// about the edge p_i p_j, and on its own locus (locus.hpp): their intersection is one
/// polynomial of degree <= 4. Real readings are noisy and exact intersections then vanish
/// (6.3.2): a tangency pushed apart by less than the miss tolerance is still returned, at
/// the closest point (least-squares over the unsensed joints), marked approximate, with its
/// residual. Two modes closer than the miss tolerance are one mode (noise cannot separate
/// them). Real-time safe: no allocation, no exceptions, bounded time.

#include "parakin/geometry/three_curves.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/kinematics/solution.hpp"

/// The 2-2-2 closed form (three_curves.hpp) computes its eliminant of degree 16 in double
/// for every scalar. A float build for a target whose FPU has no double precision (__ARM_FP
/// without bit 3: a Cortex-M4F) leaves it out, so that the image carries no software double
/// routine: fdp<float> then returns no solution for 2-2-2 (three readings missing, one per
/// branch), with `degenerate` set, and a tracking caller continues the mode it had
/// (add_continued_mode). Define PARAKIN_FDP_222_IN_FLOAT to 1 or 0 to choose otherwise.
#ifndef PARAKIN_FDP_222_IN_FLOAT
#if defined(__ARM_FP) && !(__ARM_FP & 8)
#define PARAKIN_FDP_222_IN_FLOAT 0
#else
#define PARAKIN_FDP_222_IN_FLOAT 1
#endif
#endif

namespace parakin {

/// Options of fdp().
template <class Scalar>
struct FdpOptions {
  /// Largest RMS platform edge-length error (model unit) of an assembly that is accepted:
  /// set it from the sensor noise (see miss_tolerance_for_noise). Negative: automatic, the
  /// exact-agreement level Constants::agreement() times Data::length_scale (round-off only).
  Scalar miss_tolerance{-1};
  /// Drop modes whose solved joints are outside the joint limits.
  bool apply_joint_limits = true;
};

/// A miss tolerance for joint readings with standard deviation `joint_sigma` (rad for
/// revolute, model unit for prismatic): `k` sigmas of branch-end error, for a lever arm of
/// the model's length scale.
template <class Scalar>
Scalar miss_tolerance_for_noise(const Data<Scalar>& data, const Scalar& joint_sigma, const Scalar& k = Scalar(4)) {
  using std::sqrt;
  return k * joint_sigma * Scalar(data.length_scale) * sqrt(Scalar(3));
}

namespace detail {

/// The closed forms' state; tolerances in the plain value type (float for float: no double
/// arithmetic on a single-precision FPU).
template <class Scalar>
struct FdpContext {
  using Real = RealOf<Scalar>;
  const Model<Scalar>& model;
  const Data<Scalar>& data;
  const Sensed& sensed;
  const FdpOptions<Scalar>& options;
  FdpResult<Scalar>& result;
  ToleranceOf<Scalar> tol;
  Real exact;                                 ///< residual below which an assembly counts as exact (not approximate)
  Real polish;                                ///< residual above which a candidate is refined by least squares
  std::array<Vector3<Scalar>, 3> sensed_end;  ///< branch ends of the fully sensed branches
};

/// A candidate assembly: joints q, and the branch ends already known exactly (`known`
/// marks them; the others are computed from q).
template <class Scalar>
void add_candidate(FdpContext<Scalar>& c, Joints<Scalar> q, bool near_miss, std::array<Vector3<Scalar>, 3> p,
                   std::array<bool, 3> known) {
  using Real = RealOf<Scalar>;
  const auto& branches = c.model.branches;
  const auto wrap_unsensed = [&]() {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!c.sensed[i][j] && branches[i].joints[j].type == JointType::revolute)
          q[i][j] = wrap_angle(q[i][j], branches[i].joints[j]);
  };
  const auto rms_edge = [&]() {
    using std::sqrt;
    const Scalar e0 = (p[1] - p[2]).norm() - c.data.edge[0], e1 = (p[0] - p[2]).norm() - c.data.edge[1],
                 e2 = (p[0] - p[1]).norm() - c.data.edge[2];
    return sqrt((e0 * e0 + e1 * e1 + e2 * e2) / Scalar(3));
  };
  wrap_unsensed();
  // 3-3-3 has nothing to polish: its residual is the sensors' disagreement. A near miss is
  // polished whatever its residual.
  const bool polishable = c.result.sensing_case != SensingCase::s333;
  Scalar residual(0);
  if (!(polishable && near_miss)) {
    for (int i = 0; i < 3; ++i)
      if (!known[i] || near_miss)
        p[i] = sensed_count(c.sensed, i) == 3 ? c.sensed_end[i] : branch_end(c.model, c.data, i, q[i]);
    residual = rms_edge();
  }
  if (polishable && (near_miss || value_of(residual) > c.polish)) {
    // Least squares over the unsensed joints, from the branches that have some evaluated
    // here and the fully sensed ones' known ends; it returns the branch ends it reached.
    const Unknowns u = unknowns_of(c.sensed);
    EdgeEval<Scalar> at;
    for (int i = 0; i < 3; ++i) {
      if (u.per_branch[i] > 0)
        eval_branch(c.model, c.data, i, q[i], at);
      else
        at.p[i] = c.sensed_end[i];
    }
    refine(c.model, c.data, c.sensed, q, 12, Real(1e-13), std::numeric_limits<Real>::infinity(), &p, &at);
    wrap_unsensed();
    residual = rms_edge();
  }
  if (!(value_of(residual) <= c.tol.miss)) return;
  if (c.options.apply_joint_limits) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!c.sensed[i][j] && !branches[i].joints[j].within_limits(q[i][j], Scalar(1e-9))) return;
  }
  using Real = RealOf<Scalar>;
  const Real merge = c.tol.miss + c.exact;
  for (const auto& s : c.result.solutions) {
    Real d(0);
    for (int i = 0; i < 3; ++i) d = std::max(d, Real(value_of((s.points[i] - p[i]).norm())));
    if (d <= merge) return;
  }
  if (!c.result.solutions.grow()) return;
  FdpSolution<Scalar>& s = c.result.solutions.back();
  s.points = p;
  s.joints = q;
  s.pose = platform_from_points(c.data, p);
  s.approximate = value_of(residual) > c.exact;
  s.residual = residual;
}

/// Branch ends i and j known: branch k's end on the circle C_ij about the edge, and on
/// its locus L (unused when branch k is fully sensed).
template <class Scalar>
void solve_third(FdpContext<Scalar>& c, int i, int j, int k, const Joints<Scalar>& q, const Locus<Scalar>& L,
                 const Vector3<Scalar>& p_i, const Vector3<Scalar>& p_j, bool near_miss) {
  const auto& br = c.model.branches;
  std::array<Vector3<Scalar>, 3> p;
  std::array<bool, 3> known{};
  p[i] = p_i;
  p[j] = p_j;
  known[i] = known[j] = true;
  if (sensed_count(c.sensed, k) == 3) {
    p[k] = c.sensed_end[k];
    known[k] = true;
    add_candidate(c, q, near_miss, p, known);
    return;
  }
  // C_ij in platform coordinates: the foot of a_k on edge a_i a_j, and the distance to it.
  const Vector3<Scalar> a_ij = br[j].attachment_P - br[i].attachment_P, a_ik = br[k].attachment_P - br[i].attachment_P;
  const Scalar lambda = a_ik.dot(a_ij) / a_ij.squaredNorm();
  Circle<Scalar> C;
  C.centre = p_i + lambda * (p_j - p_i);
  const Vector3<Scalar> n = (p_j - p_i).normalized();
  C.radius = (a_ik - lambda * a_ij).norm();
  C.u = Circle<Scalar>::any_orthogonal(n);
  C.v = n.cross(C.u);
  Intersection<Scalar> hits;
  intersect(Curve<Scalar>(C), L, hits, c.tol);
  c.result.degenerate = c.result.degenerate || hits.degenerate;
  known[k] = true;
  for (const Hit<Scalar>& h : hits.hits) {
    Joints<Scalar> qq = q;
    qq[k] = L.joints(h, false);
    p[k] = h.point;
    add_candidate(c, qq, near_miss || h.near_miss, p, known);
  }
}

/// The cases with unsensed joints: branch i fully sensed, j before k by sensed count.
template <class Scalar>
void solve_unknown(FdpContext<Scalar>& c, int i, int j, int k, const Joints<Scalar>& q0) {
  const Model<Scalar>& model = c.model;
  const Data<Scalar>& data = c.data;
  const Sensed& sensed = c.sensed;
  const Vector3<Scalar>& p_i = c.sensed_end[i];
  Locus<Scalar> Lk;
  if (sensed_count(sensed, k) < 3) branch_locus(model, data, k, q0[k], sensed[k], Lk, c.tol.zero);
  if (sensed_count(sensed, j) == 3) {
    solve_third(c, i, j, k, q0, Lk, p_i, c.sensed_end[j], false);
  } else {
    Locus<Scalar> Lj;
    branch_locus(model, data, j, q0[j], sensed[j], Lj, c.tol.zero);
    const Scalar r_ij = (model.branches[j].attachment_P - model.branches[i].attachment_P).norm();
    Intersection<Scalar> hits;
    intersect(Lj.curve(), Sphere<Scalar>{p_i, r_ij}, hits, c.tol);
    c.result.degenerate = c.result.degenerate || hits.degenerate;
    for (const Hit<Scalar>& h : hits.hits) {
      Joints<Scalar> qq = q0;
      qq[j] = Lj.joints(h, true);
      solve_third(c, i, j, k, qq, Lk, p_i, h.point, h.near_miss);
    }
  }
}

/// The candidates of three_curves.hpp with branch `first`'s curve as the eliminant's
/// variable (the others in cyclic order), each refined on the loop equations by
/// add_candidate. Returns the eliminant's results (its root error, its real roots).
template <class Scalar>
const ThreeCurvesResult<Scalar>& solve_three_curves(FdpContext<Scalar>& c, const std::array<Locus<Scalar>, 3>& L,
                                                    const Joints<Scalar>& q0, int first,
                                                    ThreeCurvesResult<Scalar>& found) {
  const int b[3] = {first, (first + 1) % 3, (first + 2) % 3};
  three_curves<Scalar>({L[b[0]].curve(), L[b[1]].curve(), L[b[2]].curve()},
                       Vector3<Scalar>(c.data.edge[b[0]], c.data.edge[b[1]], c.data.edge[b[2]]),
                       double(c.data.length_scale), found);
  c.result.degenerate = c.result.degenerate || found.degenerate;
  for (const ThreeCurvesCandidate<Scalar>& cand : found.candidates) {
    Joints<Scalar> q = q0;
    std::array<Vector3<Scalar>, 3> x;
    for (int k = 0; k < 3; ++k) {
      Hit<Scalar> h;
      h.point = x[b[k]] = cand.x[k];
      q[b[k]] = L[b[k]].joints(h, true);
    }
    add_candidate(c, q, cand.near_double, x, std::array<bool, 3>{});
  }
  return found;
}

/// 2-2-2: each branch end on the circle or line of its one unsensed joint, at the
/// platform's edge lengths from the others (thesis 2.2.6): every mode from the eliminant
/// of three_curves.hpp in branch A's curve. Where its roots are rough (root_error above
/// 1e-6 rad), or real roots came out as complex pairs (the modes found are not as many as
/// its real roots, or odd in number: real roots of the eliminant come in pairs), modes
/// may be missing, so the eliminants in B's and C's curves, conditioned otherwise, add
/// theirs; duplicates merge.
template <class Scalar>
void solve_222(FdpContext<Scalar>& c, const Joints<Scalar>& q0) {
  std::array<Locus<Scalar>, 3> L;
  for (int b = 0; b < 3; ++b) {
    branch_locus(c.model, c.data, b, q0[b], c.sensed[b], L[b], c.tol.zero);
    if (L[b].kind == LocusKind::circle) {
      const RealOf<Scalar> r = value_of(L[b].circle.radius);
      if (!(r > c.tol.zero)) {
        c.result.degenerate = true;  // the branch end is on its unsensed axis: it does not move
        return;
      }
      // Near that branch singularity the eliminant's roots crowd below double precision:
      // modes a hair apart may come back as one.
      if (r < RealOf<Scalar>(1e-2) * c.data.length_scale) c.result.degenerate = true;
    }
  }
  ThreeCurvesResult<Scalar> found;
  const ThreeCurvesResult<Scalar>& in_a = solve_three_curves(c, L, q0, 0, found);
  const int modes = int(c.result.solutions.size());
  if (in_a.root_error > 1e-6 || modes != in_a.real_roots || modes % 2 != 0)
    for (int first = 1; first < 3; ++first) solve_three_curves(c, L, q0, first, found);
}

/// Singular values of the 3 x n matrix with columns `a` (n <= 3): one-sided Jacobi
/// rotations orthogonalise the columns, whose norms are then the singular values. Works on
/// the matrix itself, not on a^T a, so a small singular value keeps the accuracy of the
/// scalar's round-off relative to the largest (float resolves 1e-6 of it, not 3e-4).
template <class Real>
Real smallest_singular_value(std::array<Eigen::Matrix<Real, 3, 1>, 3> a, int n) {
  using std::abs;
  using std::sqrt;
  const Real eps = std::numeric_limits<Real>::epsilon();
  for (int sweep = 0; sweep < 8; ++sweep) {
    bool rotated = false;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        const Real alpha = a[p].squaredNorm(), beta = a[q].squaredNorm(), gamma = a[p].dot(a[q]);
        if (!(abs(gamma) > eps * sqrt(alpha * beta))) continue;
        const Real zeta = (beta - alpha) / (2 * gamma);
        const Real t = (zeta >= 0 ? Real(1) : Real(-1)) / (abs(zeta) + sqrt(1 + zeta * zeta));
        const Real cs = 1 / sqrt(1 + t * t), sn = cs * t;
        const Eigen::Matrix<Real, 3, 1> ap = a[p];
        a[p] = cs * ap - sn * a[q];
        a[q] = sn * ap + cs * a[q];
        rotated = true;
      }
    if (!rotated) break;
  }
  Real smallest = std::numeric_limits<Real>::infinity();
  for (int m = 0; m < n; ++m) smallest = std::min(smallest, a[m].norm());
  return smallest;
}

/// Smallest singular value of the loop equations' Jacobian with respect to the unsensed
/// joints at a mode (revolute columns per length scale, so dimensionless; at most 1, the
/// padding of fewer than three unknowns): zero at a double root, where two modes meet.
template <class Scalar>
RealOf<Scalar> mode_conditioning(const FdpContext<Scalar>& c, const FdpSolution<Scalar>& s) {
  using Real = RealOf<Scalar>;
  const Unknowns u = unknowns_of(c.sensed);
  const int n = u.n;
  if (n == 0) return 1;
  // The Jacobian at the mode's branch ends: the joint frames of the branches with unknowns.
  EdgeEval<Scalar> ev;
  ev.p = s.points;
  for (int i = 0; i < 3; ++i)
    if (u.per_branch[i] > 0) branch_frames(c.model, c.data, i, s.joints[i], ev.frames[i]);
  Matrix3<Scalar> J;
  edge_jacobian(c.model, u, ev, J);
  std::array<Eigen::Matrix<Real, 3, 1>, 3> columns;
  for (int m = 0; m < n; ++m) {
    const bool revolute = c.model.branches[u.branch[m]].joints[u.joint[m]].type == JointType::revolute;
    for (int r = 0; r < 3; ++r) columns[m][r] = Real(value_of(J(r, m))) / (revolute ? c.data.length_scale : Real(1));
  }
  const Real smallest = smallest_singular_value(columns, n);
  return n < 3 ? std::min(smallest, Real(1)) : smallest;
}

/// A mode at (or within round-off of) a double root whose twin is not listed beside it:
/// the two may be one, or the twin lost below the resolution of the solver, so the result
/// is flagged degenerate.
template <class Scalar>
void flag_lone_double_roots(FdpContext<Scalar>& c) {
  using Real = RealOf<Scalar>;
  const auto& list = c.result.solutions;
  const Real twin = Real(1e-3) * c.data.length_scale;
  for (std::size_t a = 0; a < list.size(); ++a) {
    if (mode_conditioning(c, list[a]) > Real(1e-5)) continue;
    bool paired = false;
    for (std::size_t b = 0; b < list.size(); ++b) {
      if (b == a) continue;
      Real d(0);
      for (int i = 0; i < 3; ++i) d = std::max(d, Real(value_of((list[a].points[i] - list[b].points[i]).norm())));
      paired = paired || d <= twin;
    }
    if (!paired) c.result.degenerate = true;
  }
}

}  // namespace detail

/// Every assembly mode for joint values q (branch-major; unsensed entries ignored) with
/// the joints marked in `sensed`. Real-time safe.
template <class Scalar>
void fdp(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q, const Sensed& sensed,
         FdpResult<Scalar>& result, const FdpOptions<Scalar>& options = {}) {
  result.solutions.clear();
  result.degenerate = false;
  result.sensing_case = sensing_case(sensed);
  result.status = FdpStatus::no_solution;
  if (result.sensing_case == SensingCase::invalid) {
    result.status = FdpStatus::invalid_sensing;
    return;
  }
  Joints<Scalar> q0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (sensed[i][j] && !std::isfinite(value_of(q[i][j]))) {
        result.status = FdpStatus::invalid_input;
        return;
      }
      q0[i][j] = sensed[i][j] ? q[i][j] : Scalar(0);
    }
  }
  // i: the first fully sensed branch; j before k by sensed count (then by index).
  int order[3] = {0, 1, 2};
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (sensed_count(sensed, order[b]) > sensed_count(sensed, order[a])) std::swap(order[a], order[b]);
  const int i = order[0], j = order[1], k = order[2];
  using Real = RealOf<Scalar>;
  detail::FdpContext<Scalar> c{model, data, sensed, options, result, ToleranceOf<Scalar>{}, Real(0), Real(0), {}};
  for (int b = 0; b < 3; ++b)
    if (sensed_count(sensed, b) == 3) c.sensed_end[b] = branch_end(model, data, b, q0[b]);
  c.tol.zero = Real(1e-1) * value_of(Constants<Scalar>::tiny()) * data.length_scale;
  c.exact = Constants<Scalar>::agreement() * data.length_scale;
  // Round-off level of an exact assembly's residual: 1e3 epsilon for double; 16 epsilon
  // for float (newton.hpp's residual floor), whose 1e3 epsilon, 2e-3 of the length scale,
  // would leave candidates unpolished at the sensors' noise.
  c.polish = by_precision<Real>(1e3, 16.0f) * value_of(Constants<Scalar>::epsilon()) * data.length_scale;
  c.tol.miss = value_of(options.miss_tolerance) < 0 ? c.exact : value_of(options.miss_tolerance);

  if (result.sensing_case == SensingCase::s333) {
    detail::add_candidate(c, q0, false, c.sensed_end, std::array<bool, 3>{true, true, true});
  } else if (result.sensing_case == SensingCase::s222) {
    if constexpr (PARAKIN_FDP_222_IN_FLOAT || !std::is_same_v<Real, float>) {
      detail::solve_222(c, q0);
    } else {
      result.degenerate = true;  // not solved in this build (see PARAKIN_FDP_222_IN_FLOAT)
    }
  } else {
    detail::solve_unknown(c, i, j, k, q0);
  }
  detail::flag_lone_double_roots(c);
  if (!result.solutions.empty()) result.status = FdpStatus::ok;
}

}  // namespace parakin
