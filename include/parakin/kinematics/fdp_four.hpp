// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Forward displacement of the 3-4 form (thesis 4.2, 7.2.1): every real assembly mode of a
/// four-branch manipulator whose branches 0 and 1 meet at one platform point
/// (model/four_branch.hpp), for the sensings where both concurrent branches have one
/// unsensed joint (2-2-2-2 and more) and for those where each view is a closed-form
/// three-branch case (3-3-1-1 and more).
///
/// concurrent: each concurrent branch end traces a circle (revolute unsensed joint) or a
///   line (prismatic); p_01 is where they meet (at most two points; one for two lines).
///   With p_01 known, branches 2 and 3 with branch 0 are a three-branch problem with one
///   fully "sensed" branch (2-2-2-2: 3-2-2, at most four modes per p_01: sphere-curve,
///   then circle-curve), solved by fdp(): at most 8 modes, 4 with both concurrent
///   unsensed joints prismatic (4.2.1-4.2.3).
/// two_views: otherwise, if both views (branches c, 2, 3) are closed-form cases, the modes
///   of view 0 that are also modes of view 1 (3-3-1-1: p_01 on the circle about p_2 p_3
///   and on both concurrent loci, 7.2.1).
/// Noise: the concurrent loci miss each other by up to the miss tolerance; the meeting
/// point is then on branch 0's locus, branch 1's end the closest point of its own, and
/// the gap is part of the residual. Real-time safe: no allocation, no exceptions.

#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/four_branch.hpp"

namespace parakin {

/// How fdp_four() solves a sensing (the two methods of the file's description).
enum class FourBranchMethod : std::uint8_t { concurrent, two_views, invalid };

/// A readable name, e.g. "two views" (a static string).
inline const char* to_string(FourBranchMethod m) {
  switch (m) {
    case FourBranchMethod::concurrent:
      return "concurrent";
    case FourBranchMethod::two_views:
      return "two views";
    case FourBranchMethod::invalid:
      return "invalid";
  }
  return "invalid";
}

/// The sensing's thesis name, sensed counts in branch order ("2-2-2-2", "1-1-3-3").
inline void four_sensing_name(const FourSensed& s, char (&out)[8]) {
  for (int i = 0; i < 4; ++i) {
    out[2 * i] = char('0' + sensed_count(s, i));
    out[2 * i + 1] = i < 3 ? '-' : '\0';
  }
}

/// How fdp_four solves a sensing; `invalid` if neither method applies (a branch with no
/// sensed joint, or too few sensors for either view).
inline FourBranchMethod four_branch_method(const FourSensed& s) {
  for (int i = 0; i < 4; ++i)
    if (sensed_count(s, i) == 0) return FourBranchMethod::invalid;
  if (sensed_count(s, 0) == 2 && sensed_count(s, 1) == 2) {
    Sensed v = view_sensed(s, 0);
    v[0] = {true, true, true};
    if (sensing_case(v) != SensingCase::invalid) return FourBranchMethod::concurrent;
  }
  for (int c = 0; c < 2; ++c) {
    const SensingCase k = sensing_case(view_sensed(s, c));
    if (k == SensingCase::invalid || k == SensingCase::s222) return FourBranchMethod::invalid;
  }
  return FourBranchMethod::two_views;
}

/// One assembly mode of the 3-4 form.
template <class Scalar>
struct FourBranchSolution {
  Pose<Scalar> pose;                      ///< T_0P (model unit)
  std::array<Vector3<Scalar>, 4> points;  ///< branch ends in F0 (0 and 1 meet, up to the residual)
  FourJoints<Scalar> joints;              ///< all joints; unsensed ones solved
  /// Largest of the view's RMS edge error and the concurrent ends' gap |p_0 - p_1| (model unit).
  Scalar residual{0};
  bool approximate = false;  ///< the loci missed each other (noise); closest points returned
};

/// What fdp_four() found: up to 16 assembly modes; filled in place, without allocating.
template <class Scalar>
struct FourBranchFdpResult {
  FourBranchMethod method = FourBranchMethod::invalid;  ///< the method used for the sensing given
  FdpStatus status = FdpStatus::no_solution;            ///< `ok` exactly when `solutions` is not empty
  bool degenerate = false;  ///< a locus coincided with another: the modes listed are not all
  /// The assembly modes, in no promised order; two closer than the miss tolerance are one.
  StaticVector<FourBranchSolution<Scalar>, 16> solutions;
};

namespace detail {

template <class Scalar>
void add_four_mode(FourBranchFdpResult<Scalar>& result, const FourBranchSolution<Scalar>& s, RealOf<Scalar> merge) {
  for (const FourBranchSolution<Scalar>& t : result.solutions) {
    RealOf<Scalar> d(0);
    for (int i = 0; i < 4; ++i) d = std::max(d, RealOf<Scalar>(value_of((s.points[i] - t.points[i]).norm())));
    if (d <= merge) return;
  }
  result.solutions.push_back(s);
}

}  // namespace detail

/// Every assembly mode of the 3-4 form for joint values q (unsensed entries ignored).
/// `options` as for fdp() (the miss tolerance also bounds the concurrent ends' gap).
/// Real-time safe.
template <class Scalar>
void fdp_four(const FourBranchModel<Scalar>& model, const FourBranchData<Scalar>& data, const FourJoints<Scalar>& q,
              const FourSensed& sensed, FourBranchFdpResult<Scalar>& result, const FdpOptions<Scalar>& options = {}) {
  (void)model;
  result.solutions.clear();
  result.degenerate = false;
  result.status = FdpStatus::no_solution;
  result.method = four_branch_method(sensed);
  if (result.method == FourBranchMethod::invalid) {
    result.status = FdpStatus::invalid_sensing;
    return;
  }
  FourJoints<Scalar> q0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      if (sensed[i][j] && !std::isfinite(value_of(q[i][j]))) {
        result.status = FdpStatus::invalid_input;
        return;
      }
      q0[i][j] = sensed[i][j] ? q[i][j] : Scalar(0);
    }
  using Real = RealOf<Scalar>;
  const Real exact = Constants<Scalar>::agreement() * data.length_scale;
  ToleranceOf<Scalar> tol;
  tol.zero = Real(1e-1) * value_of(Constants<Scalar>::tiny()) * data.length_scale;
  tol.miss = value_of(options.miss_tolerance) < 0 ? exact : value_of(options.miss_tolerance);
  const Real merge = tol.miss + exact;
  FdpResult<Scalar> view;

  if (result.method == FourBranchMethod::concurrent) {
    Locus<Scalar> L0, L1;
    branch_locus(data.views[0], data.data[0], 0, q0[0], sensed[0], L0, tol.zero);
    branch_locus(data.views[1], data.data[1], 0, q0[1], sensed[1], L1, tol.zero);
    Intersection<Scalar> hits;
    intersect(L0.curve(), L1, hits, tol);
    result.degenerate = hits.degenerate;
    for (const Hit<Scalar>& h : hits.hits) {
      Joints<Scalar> qv = view_joints(q0, 0);
      qv[0] = L0.joints(h, true);
      Hit<Scalar> h1;
      h1.point = h.point;
      Vector3<Scalar> q1 = L1.joints(h1, true);
      const Joint<Scalar>& j1 = data.views[1].branches[0].joints[L1.free[0]];
      if (j1.type == JointType::revolute) q1[L1.free[0]] = wrap_angle(q1[L1.free[0]], j1);
      if (options.apply_joint_limits && !j1.within_limits(q1[L1.free[0]], Scalar(1e-9))) continue;
      const Joint<Scalar>& j0 = data.views[0].branches[0].joints[L0.free[0]];
      if (j0.type == JointType::revolute) qv[0][L0.free[0]] = wrap_angle(qv[0][L0.free[0]], j0);
      if (options.apply_joint_limits && !j0.within_limits(qv[0][L0.free[0]], Scalar(1e-9))) continue;
      const Vector3<Scalar> p1 = branch_end(data.views[1], data.data[1], 0, q1);
      const Scalar gap = (p1 - h.point).norm();
      if (!(value_of(gap) <= merge)) continue;
      Sensed sv = view_sensed(sensed, 0);
      sv[0] = {true, true, true};
      fdp(data.views[0], data.data[0], qv, sv, view, options);
      result.degenerate = result.degenerate || view.degenerate;
      for (const FdpSolution<Scalar>& s : view.solutions) {
        FourBranchSolution<Scalar> m;
        m.pose = s.pose;
        m.points = {s.points[0], p1, s.points[1], s.points[2]};
        m.joints = {s.joints[0], q1, s.joints[1], s.joints[2]};
        m.residual = value_of(gap) > value_of(s.residual) ? gap : s.residual;
        m.approximate = s.approximate || h.near_miss || value_of(gap) > exact;
        detail::add_four_mode(result, m, merge);
      }
    }
  } else {
    FdpResult<Scalar> other;
    fdp(data.views[0], data.data[0], view_joints(q0, 0), view_sensed(sensed, 0), view, options);
    fdp(data.views[1], data.data[1], view_joints(q0, 1), view_sensed(sensed, 1), other, options);
    result.degenerate = view.degenerate || other.degenerate;
    // The same mode seen by both views: the noise moves each by up to the miss tolerance.
    const Real match = std::max(2 * tol.miss, Real(1e3) * exact);
    for (const FdpSolution<Scalar>& a : view.solutions)
      for (const FdpSolution<Scalar>& b : other.solutions) {
        Real d(0);
        for (int i = 0; i < 3; ++i) d = std::max(d, Real(value_of((a.points[i] - b.points[i]).norm())));
        if (!(d <= match)) continue;
        FourBranchSolution<Scalar> m;
        m.pose = a.pose;
        m.points = {a.points[0], b.points[0], a.points[1], a.points[2]};
        m.joints = {a.joints[0], b.joints[0], a.joints[1], a.joints[2]};
        Scalar r = a.residual;
        if (value_of(b.residual) > value_of(r)) r = b.residual;
        const Scalar gap = (a.points[0] - b.points[0]).norm();
        if (value_of(gap) > value_of(r)) r = gap;
        m.residual = r;
        m.approximate = a.approximate || b.approximate || value_of(gap) > exact;
        detail::add_four_mode(result, m, merge);
      }
  }
  if (!result.solutions.empty()) result.status = FdpStatus::ok;
}

}  // namespace parakin
