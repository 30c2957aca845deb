// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Inverse displacement of a branch: every joint solution that places its spherical centre
/// at a given point (thesis eqs. 2.8-2.10, 5.16-5.18, 5.23-5.25 for the example; here for
/// any design). The points that joint 1 can carry onto p form a circle about its axis (a
/// line along it, for a prismatic joint 1); they meet the locus of joints 2 and 3 with
/// joint 1 at zero. Real-time safe.

#include "parakin/kinematics/locus.hpp"

namespace parakin {

/// Wraps a revolute joint angle (rad) into (-pi, pi], then by +-2 pi into the joint's
/// [lower, upper] when that is possible.
template <class Scalar>
Scalar wrap_angle(const Scalar& q, const Joint<Scalar>& joint) {
  using Real = RealOf<Scalar>;
  using std::round;
  const Real two_pi = 2 * Constants<Real>::pi();
  Scalar w = q - Scalar(two_pi * round(value_of(q) / two_pi));
  if (value_of(w) < value_of(joint.lower)) w = w + Scalar(two_pi);
  if (value_of(w) > value_of(joint.upper)) w = w - Scalar(two_pi);
  if (value_of(w) < value_of(joint.lower) && value_of(w) + two_pi <= value_of(joint.upper)) w = w + Scalar(two_pi);
  return w;
}

/// Every joint solution of branch i reaching p (in F0), at most eight, as joint values (rad
/// or model unit; revolute angles wrapped by wrap_angle); with `apply_limits` only those
/// inside the joint limits. `miss` (model unit): a p up to this far outside the branch's
/// reach, or at a tangency where round-off splits a double root, is answered with the
/// joints whose branch end comes closest (within `miss` of p); 0: exact meetings only. A
/// design whose joint-1 axis passes through p has a continuum of solutions and none is
/// listed.
template <class Scalar>
void branch_inverse(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& p,
                    StaticVector<Vector3<Scalar>, 8>& solutions, bool apply_limits = true, double miss = 0) {
  solutions.clear();
  using Real = RealOf<Scalar>;
  const Real zero = value_of(Constants<Scalar>::tiny()) * Real(1e-1) * data.length_scale;
  Locus<Scalar> L;
  branch_locus(model, data, i, Vector3<Scalar>(Vector3<Scalar>::Zero()), std::array<bool, 3>{true, false, false}, L,
               zero);
  const Transform<Scalar>& F0 = data.T_0B[i];
  const Vector3<Scalar> o = F0.p, e = F0.R.col(2);
  const auto& joints = model.branches[i].joints;
  const bool revolute = joints[0].type == JointType::revolute;
  Intersection<Scalar> hits;
  ToleranceOf<Scalar> tol;
  tol.zero = zero;
  tol.miss = miss;
  if (revolute) {
    const Circle<Scalar> c = Circle<Scalar>::about_axis(o, e, p);
    if (value_of(c.radius) <= zero) return;
    intersect(Curve<Scalar>(c), L, hits, tol);
  } else {
    intersect(Curve<Scalar>(Line<Scalar>{p, -e}), L, hits, tol);
  }
  const Real accept = Real(1e4) * zero + Real(miss);
  for (const Hit<Scalar>& h : hits.hits) {
    Vector3<Scalar> q = L.joints(h, false);
    q[0] = revolute ? detail::revolve_angle(o, e, h.point, p) : e.dot(p - h.point);
    bool ok = true;
    for (int j = 0; j < 3; ++j) {
      if (joints[j].type == JointType::revolute) q[j] = wrap_angle(q[j], joints[j]);
      if (apply_limits && !joints[j].within_limits(q[j], Scalar(1e-9))) ok = false;
    }
    if (!ok || value_of((branch_end(model, data, i, q) - p).norm()) > accept) continue;
    bool duplicate = false;
    for (const auto& s : solutions) duplicate = duplicate || value_of((s - q).norm()) <= Real(1e-7);
    if (!duplicate) solutions.push_back(q);
  }
}

}  // namespace parakin
