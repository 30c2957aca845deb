// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Designs built from the 2-2-2 geometry itself: three curves (the circle or line each
/// branch end traces about its one unsensed joint) and a platform triangle. Any such
/// geometry is a three-branch design of the class (thesis 1.5): the unsensed joint is the
/// first of each branch, its axis placed by the base frame (eq. 5.22), and the two sensed
/// joints hold the branch end at the curve's radius and height. Used to keep the designs
/// that reach the bounds of Table 2.4 (test/eval/search_modes.cpp finds them) as fixtures.
/// Not real-time code.

#include <array>
#include <cmath>

#include "parakin/geometry/curve.hpp"
#include "parakin/kinematics/forward.hpp"

namespace parakin {
namespace test {

/// One branch's locus: a circle (revolute unsensed joint) about the axis through `point`
/// along `axis`, of radius `radius`, at axial offset 0 from `point`; or (prismatic) the line
/// through `point` along `axis`.
struct CurveSpec {
  bool revolute = true;
  Vector3<double> point = Vector3<double>::Zero();
  Vector3<double> axis = Vector3<double>::UnitZ();
  double radius = 1;
};

/// The 2-2-2 geometry: three loci and the platform edges (edge[k] opposite branch k, as
/// Data::edge).
struct CurveGeometry {
  std::array<CurveSpec, 3> curves;
  Vector3<double> edge = Vector3<double>::Ones();
};

/// The query curve of a spec (parakin::Curve).
inline Curve<double> curve_of(const CurveSpec& s) {
  const Vector3<double> n = s.axis.normalized();
  if (!s.revolute) return Curve<double>(Line<double>{s.point, n});
  Circle<double> c;
  c.centre = s.point;
  c.radius = s.radius;
  c.u = Circle<double>::any_orthogonal(n);
  c.v = n.cross(c.u);
  return Curve<double>(c);
}

/// Base frame (eq. 5.22) whose z axis is the line through `point` along unit `axis` (not
/// vertical); returns the distance along the axis from the base origin to `point`.
inline double base_on_line(const Vector3<double>& point, const Vector3<double>& axis, BaseFrame<double>& base) {
  const double s = std::sqrt(std::max(0.0, 1 - axis.z() * axis.z()));
  base.phi = std::atan2(axis.x(), -axis.y());
  base.alpha_b = std::atan2(s, axis.z());
  const Vector3<double> o = rot_z(-base.phi) * point, n = rot_z(-base.phi) * axis;
  const double t = -o.y() / n.y();  // n.y() = -s
  const Vector3<double> origin = o + t * n;
  base.r_b = -origin.x();
  base.z_b = origin.z();
  return -t;
}

/// A design realising `g`: branch i is R-R-R or P-R-R with joint 1 unsensed (its axis the
/// curve's axis), joints 2 and 3 sensed at `q_sensed[i]`, and a platform triangle with the
/// edges of g in the plane z = 0 of F_P. The joint-2/3 link lengths come from `links`
/// (a2, a3, alpha2, alpha3 per branch); the platform attachment points and q are returned
/// through the model and `q` (q[i][0] = 0: the unsensed joint's value is what FDP solves).
/// Sensed pattern: every branch's joint 1 unsensed ("1-1-1").
inline Model<double> model_from_curves(const CurveGeometry& g, const std::array<Vector3<double>, 3>& q_sensed,
                                       const std::array<std::array<double, 4>, 3>& links, Joints<double>& q) {
  Model<double> m;
  m.name = "constructed 2-2-2";
  m.unit = LengthUnit::inch;
  // Platform: a0 at the origin, a1 along x, a2 in the xy plane (edge[k] opposite k).
  const double c = g.edge[2], b = g.edge[1], a = g.edge[0];
  const double x2 = (b * b + c * c - a * a) / (2 * c);
  const std::array<Vector3<double>, 3> att{Vector3<double>(0, 0, 0), Vector3<double>(c, 0, 0),
                                           Vector3<double>(x2, std::sqrt(std::max(0.0, b * b - x2 * x2)), 0)};
  for (int i = 0; i < 3; ++i) {
    const CurveSpec& s = g.curves[i];
    Branch<double>& br = m.branches[i];
    br.name = std::string(1, char('A' + i));
    br.attachment_P = att[i];
    Joint<double>& j1 = br.joints[0];
    j1.type = s.revolute ? JointType::revolute : JointType::prismatic;
    for (int j = 1; j < 3; ++j) {
      br.joints[j].type = JointType::revolute;
      br.joints[j].a = links[i][j - 1];
      br.joints[j].alpha = links[i][j + 1];
    }
    // The end in frame 1's origin frame (after Rz(q1) Tz(d1) Tx(a1) Rx(alpha1)): e.
    Model<double> tmp = m;
    tmp.branches[i].joints[0] = Joint<double>{};
    const Data<double> d(tmp);
    std::array<Transform<double>, 4> F;
    branch_frames(tmp, d, i, Vector3<double>(0, q_sensed[i][1], q_sensed[i][2]), F);
    const Vector3<double> e = F[1].inverse() * (F[3] * br.centre_3);
    // Rx(alpha1) e has no y component; then Tx(a1) sets its distance from the axis and
    // Tz(d1) its height.
    j1.alpha = std::atan2(e.y(), e.z());
    const Vector3<double> w = rot_x(j1.alpha) * e;
    const double h = base_on_line(s.point, s.axis.normalized(), br.base);
    j1.a = (s.revolute ? s.radius : 0.0) - w.x();
    j1.d = h - w.z();
    q[i] = Vector3<double>(0, q_sensed[i][1], q_sensed[i][2]);
  }
  return m;
}

}  // namespace test
}  // namespace parakin
