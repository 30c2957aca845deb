// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Forward kinematics of a branch (its spherical centre from its joint values) and the
/// platform pose from the three branch-end points (thesis eqs. 2.1-2.7, 5.13-5.29).
/// Real-time safe: no allocation, no exceptions.

#include <algorithm>

#include "parakin/core/sincos.hpp"
#include "parakin/model/model.hpp"

namespace parakin {

/// Platform pose: T_0P (rotation R_0P and the origin of F_P in F0).
template <class Scalar>
using Pose = Transform<Scalar>;

/// T_{j-1,j} of joint j of branch i at joint value q.
template <class Scalar>
Transform<Scalar> joint_transform(const Model<Scalar>& model, const Data<Scalar>& data, int i, int j, const Scalar& q) {
  const Joint<Scalar>& jt = model.branches[i].joints[j];
  const auto& jd = data.joints[i][j];
  Transform<Scalar> T;
  if (jt.type == JointType::revolute) {
    T.R = rot_z(jt.theta + q);
  } else {
    T.R = jd.pre;
    T.p = jd.pre.col(2) * (jt.d + q);
  }
  return T * jd.post;
}

/// F T_{j-1,j}(q): frame F followed by joint j of branch i (the rotation about F's z axis
/// applied to F's columns, without a full matrix product).
template <class Scalar>
Transform<Scalar> append_joint(const Model<Scalar>& model, const Data<Scalar>& data, int i, int j,
                               const Transform<Scalar>& F, const Scalar& q) {
  const Joint<Scalar>& jt = model.branches[i].joints[j];
  const auto& jd = data.joints[i][j];
  Transform<Scalar> G;
  if (jt.type == JointType::revolute) {
    Scalar s, c;
    sin_cos(Scalar(jt.theta + q), s, c);
    G.R.col(0) = c * F.R.col(0) + s * F.R.col(1);
    G.R.col(1) = c * F.R.col(1) - s * F.R.col(0);
    G.R.col(2) = F.R.col(2);
    G.p = F.p;
  } else {
    G.R = F.R * jd.pre;
    G.p = F.p + G.R.col(2) * (jt.d + q);
  }
  return G * jd.post;
}

/// Frames of branch i in F0: frames[0] = T_0B, frames[j] = T_0B T_01 ... T_{j-1,j}.
/// The axis of joint j (0-based) is the z axis of frames[j].
template <class Scalar>
void branch_frames(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& q,
                   std::array<Transform<Scalar>, 4>& frames) {
  frames[0] = data.T_0B[i];
  for (int j = 0; j < 3; ++j) frames[j + 1] = append_joint(model, data, i, j, frames[j], q[j]);
}

/// Spherical centre p_i of branch i in F0 for joint values q (the joint transforms applied
/// to the point from the distal end, which needs no frame products).
template <class Scalar>
Vector3<Scalar> branch_end(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& q) {
  Vector3<Scalar> x = model.branches[i].centre_3;
  for (int j = 2; j >= 0; --j) {
    const Joint<Scalar>& jt = model.branches[i].joints[j];
    const auto& jd = data.joints[i][j];
    const Vector3<Scalar> y = jd.post * x;
    if (jt.type == JointType::revolute) {
      Scalar s, c;
      sin_cos(Scalar(jt.theta + q[j]), s, c);
      x = Vector3<Scalar>(c * y.x() - s * y.y(), s * y.x() + c * y.y(), y.z());
    } else {
      x = jd.pre * y + jd.pre.col(2) * (jt.d + q[j]);
    }
  }
  return data.T_0B[i] * x;
}

/// Canonical frame of three points (eqs. 2.1-2.4): origin at the centroid, x along p1->p2,
/// z = x cross (p0 - p1) normalised, y = z cross x (toward p0).
template <class Scalar>
Transform<Scalar> canonical_frame(const Vector3<Scalar>& p0, const Vector3<Scalar>& p1, const Vector3<Scalar>& p2) {
  Transform<Scalar> T;
  const Vector3<Scalar> x = (p2 - p1).normalized();
  const Vector3<Scalar> z = x.cross(p0 - p1).normalized();
  T.R.col(0) = x;
  T.R.col(1) = z.cross(x);
  T.R.col(2) = z;
  T.p = (p0 + p1 + p2) / Scalar(3);
  return T;
}

/// The platform pose that carries the attachment points onto the branch-end points p (in
/// F0, branch order). Exact for consistent points; for points whose distances disagree
/// with the platform (noise) it is the thesis's construction, eqs. 2.1-2.4.
template <class Scalar>
Pose<Scalar> platform_from_points(const Data<Scalar>& data, const std::array<Vector3<Scalar>, 3>& p) {
  return canonical_frame(p[0], p[1], p[2]) * data.T_canonical_P;
}

template <class Scalar>
Data<Scalar>::Data(const Model<Scalar>& model) {
  for (int i = 0; i < 3; ++i) {
    const Branch<Scalar>& b = model.branches[i];
    T_0B[i] = b.base.transform();
    for (int j = 0; j < 3; ++j) {
      const Joint<Scalar>& jt = b.joints[j];
      JointData& jd = joints[i][j];
      Transform<Scalar> Tx;
      Tx.p = Vector3<Scalar>(jt.a, Scalar(0), Scalar(0));
      Tx.R = rot_x(jt.alpha) * rot_y(jt.beta);
      if (jt.type == JointType::revolute) {
        Transform<Scalar> Tz;
        Tz.p = Vector3<Scalar>(Scalar(0), Scalar(0), jt.d);
        jd.post = Tz * Tx;
      } else {
        jd.pre = rot_z(jt.theta);
        jd.post = Tx;
      }
    }
  }
  const auto& a = model.branches;
  edge = {(a[1].attachment_P - a[2].attachment_P).norm(), (a[0].attachment_P - a[2].attachment_P).norm(),
          (a[0].attachment_P - a[1].attachment_P).norm()};
  T_canonical_P = canonical_frame(a[0].attachment_P, a[1].attachment_P, a[2].attachment_P).inverse();
  using Real = RealOf<Scalar>;
  using std::abs;
  length_scale = Real(0);
  for (const Branch<Scalar>& b : a) {
    Real reach = abs(value_of(b.base.r_b)) + abs(value_of(b.base.z_b)) + value_of(b.centre_3.norm()) +
                 value_of(b.attachment_P.norm());
    for (const Joint<Scalar>& jt : b.joints) reach += abs(value_of(jt.a)) + abs(value_of(jt.d));
    length_scale = std::max(length_scale, reach);
  }
  if (!(length_scale > 0)) length_scale = Real(1);
}

}  // namespace parakin
