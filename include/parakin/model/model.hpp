// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The manipulator model (constant parameters) and its per-sample Data (precomputed
/// transforms and scratch), following the Model/Data split: algorithms take
/// `(const Model&, Data&, inputs)` and never change the model.
///
/// A branch (thesis 1.5): a base frame F_B (eq. 5.21/5.22), three main-arm joints, each
/// revolute or prismatic, and the centre of the passive spherical joint that attaches it to
/// the platform. Joint j is modelled as
///   T_{j-1,j} = Rz(theta + q) Tz(d) Tx(a) Rx(alpha) Ry(beta)        (revolute)
///   T_{j-1,j} = Rz(theta) Tz(d + q) Tx(a) Rx(alpha) Ry(beta)        (prismatic)
/// i.e. Denavit-Hartenberg (eq. 5.27) when beta = 0 and Hayati's parameters for near-parallel
/// axes (eq. 5.28/5.29) when d = 0; the joint axis is z of frame j-1.

#include <array>
#include <cstdint>
#include <string>

#include "parakin/geometry/transform.hpp"

namespace parakin {

/// A main-arm joint: revolute (q an angle, rad) or prismatic (q a length, model unit).
enum class JointType : std::uint8_t { revolute, prismatic };

/// Length unit of a model; every length in the model (and every result) is in this unit.
enum class LengthUnit : std::uint8_t { inch, millimetre, metre };

/// Metres in one `u`: 0.0254, 0.001 or 1.
inline double metres_per(LengthUnit u) {
  switch (u) {
    case LengthUnit::inch:
      return 0.0254;
    case LengthUnit::millimetre:
      return 0.001;
    case LengthUnit::metre:
      return 1.0;
  }
  return 1.0;
}

/// The unit's name in model files: "inch", "millimetre", "metre".
inline const char* to_string(LengthUnit u) {
  switch (u) {
    case LengthUnit::inch:
      return "inch";
    case LengthUnit::millimetre:
      return "millimetre";
    case LengthUnit::metre:
      return "metre";
  }
  return "inch";
}

/// One main-arm joint: its type and the constant parameters of T_{j-1,j} (model.hpp).
template <class Scalar>
struct Joint {
  JointType type = JointType::revolute;  ///< which of theta and d q adds to
  /// theta (rad), d (model unit), a (model unit), alpha (rad), beta (rad): with beta = 0
  /// the Denavit-Hartenberg parameters (eq. 5.27), with d = 0 Hayati's (eq. 5.28/5.29).
  ///@{
  Scalar theta{0}, d{0}, a{0}, alpha{0}, beta{0};
  ///@}
  /// Joint limits on q (rad or model unit); infinite when the joint is unlimited.
  ///@{
  Scalar lower = -Constants<Scalar>::infinity();
  Scalar upper = Constants<Scalar>::infinity();
  ///@}

  /// lower - tol <= q <= upper + tol (tol in q's unit); a NaN q passes.
  bool within_limits(const Scalar& q, const Scalar& tol) const { return !(q < lower - tol) && !(q > upper + tol); }
  /// A copy with every parameter converted to scalar type S.
  template <class S>
  Joint<S> cast() const {
    return {type, S(theta), S(d), S(a), S(alpha), S(beta), S(lower), S(upper)};
  }
};

/// Base frame of a branch, eq. 5.22: T_0B = Rot(Z0, phi) Trans(Z0, z_b) Trans(x, -r_b) Rot(x, alpha_b).
/// With z_b = 0 and alpha_b = pi/2 this is eq. 2.6.
template <class Scalar>
struct BaseFrame {
  /// phi: angle of the branch about Z0 (rad); r_b: base radius and z_b: height along Z0
  /// (model unit); alpha_b: tilt of the branch's first joint axis about x (rad, pi/2 by default).
  ///@{
  Scalar phi{0}, r_b{0}, z_b{0}, alpha_b{Constants<Scalar>::pi() / Scalar(2)};
  ///@}

  /// T_0B: the branch base frame F_B in F0.
  Transform<Scalar> transform() const {
    Transform<Scalar> T;
    T.R = rot_z(phi) * rot_x(alpha_b);
    T.p = rot_z(phi) * Vector3<Scalar>(-r_b, Scalar(0), z_b);
    return T;
  }
  /// A copy with every parameter converted to scalar type S.
  template <class S>
  BaseFrame<S> cast() const {
    return {S(phi), S(r_b), S(z_b), S(alpha_b)};
  }
};

/// A potentiometer: joint value q = gain * counts + offset (eq. D.1).
template <class Scalar>
struct Sensor {
  int channel = -1;  ///< A/D channel number, -1 if none
  /// gain: joint units (rad or model unit) per count; offset: the joint value at zero counts.
  ///@{
  Scalar gain{0}, offset{0};
  ///@}
  /// A copy with gain and offset converted to scalar type S.
  template <class S>
  Sensor<S> cast() const {
    return {channel, S(gain), S(offset)};
  }
};

/// One branch (thesis 1.5): base frame, three main-arm joints, the spherical joint's centre
/// and its potentiometers.
template <class Scalar>
struct Branch {
  std::string name;                                        ///< e.g. "A"
  BaseFrame<Scalar> base;                                  ///< F_B in F0
  std::array<Joint<Scalar>, 3> joints;                     ///< from the base out; joint j's axis is z of frame j-1
  Vector3<Scalar> centre_3 = Vector3<Scalar>::Zero();      ///< spherical centre in frame 3
  Vector3<Scalar> attachment_P = Vector3<Scalar>::Zero();  ///< the same point in F_P
  std::array<Sensor<Scalar>, 3> sensors;                   ///< sensors[j] reads joints[j]

  /// A copy with every parameter converted to scalar type S.
  template <class S>
  Branch<S> cast() const {
    Branch<S> b;
    b.name = name;
    b.base = base.template cast<S>();
    for (int j = 0; j < 3; ++j) {
      b.joints[j] = joints[j].template cast<S>();
      b.sensors[j] = sensors[j].template cast<S>();
    }
    b.centre_3 = centre_3.template cast<S>();
    b.attachment_P = attachment_P.template cast<S>();
    return b;
  }
};

/// Joint values, branch-major: q[i][j] is joint j of branch i (in the model's branch order).
template <class Scalar>
using Joints = std::array<Vector3<Scalar>, 3>;

/// Which joints are sensed, branch-major like Joints.
using Sensed = std::array<std::array<bool, 3>, 3>;

/// How many joints of `branch` (0..2) are sensed: 0..3.
inline int sensed_count(const Sensed& s, int branch) {
  return int(s[branch][0]) + int(s[branch][1]) + int(s[branch][2]);
}
/// Every joint sensed: the 3-3-3 case.
inline Sensed all_sensed() { return {{{true, true, true}, {true, true, true}, {true, true, true}}}; }

/// "111/110/011": per branch, 1 for each sensed (or actuated) joint.
inline std::string sensed_pattern(const Sensed& s) {
  std::string out;
  for (int i = 0; i < 3; ++i) {
    if (i) out += '/';
    for (int j = 0; j < 3; ++j) out += s[i][j] ? '1' : '0';
  }
  return out;
}
/// Reads sensed_pattern's form; false if `text` is not three groups of three 0/1.
inline bool parse_sensed_pattern(const std::string& text, Sensed& out) {
  if (text.size() != 11 || text[3] != '/' || text[7] != '/') return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const char c = text[4 * i + j];
      if (c != '0' && c != '1') return false;
      out[i][j] = c == '1';
    }
  return true;
}

/// A three-branch manipulator: the constant parameters every algorithm reads. Lengths in
/// `unit`, angles in radians. Copying allocates (the names); algorithms take it by reference.
template <class Scalar>
struct Model {
  std::string name;                        ///< e.g. "example", "rsi-nominal"; the model file's `name`
  LengthUnit unit = LengthUnit::inch;      ///< the unit of every length here and in every result
  std::array<Branch<Scalar>, 3> branches;  ///< in the order of the joint and sensor arrays
  Transform<Scalar> T_PE;                  ///< end-effector frame in the platform frame F_P

  /// A copy with every parameter converted to scalar type S.
  template <class S>
  Model<S> cast() const {
    Model<S> m;
    m.name = name;
    m.unit = unit;
    for (int i = 0; i < 3; ++i) m.branches[i] = branches[i].template cast<S>();
    m.T_PE = T_PE.template cast<S>();
    return m;
  }
};

/// What a model implies and every sample reuses: base transforms, the constant part of
/// each joint transform, and the platform geometry. Build once per model (not real-time).
template <class Scalar>
struct Data {
  /// The constant factors of one joint's transform.
  struct JointData {
    Matrix3<Scalar> pre = Matrix3<Scalar>::Identity();  ///< Rz(theta) for a prismatic joint
    Transform<Scalar> post;  ///< Tz(d) Tx(a) Rx(alpha) Ry(beta) (revolute) / Tx Rx Ry (prismatic)
  };
  std::array<Transform<Scalar>, 3> T_0B;           ///< branch i's base frame F_B in F0
  std::array<std::array<JointData, 3>, 3> joints;  ///< joints[i][j]: joint j of branch i
  /// Platform edge lengths |a_i - a_j| indexed by the branch opposite the edge:
  /// edge[0] = |a1 a2|, edge[1] = |a0 a2|, edge[2] = |a0 a1|.
  Vector3<Scalar> edge;
  /// The inverse of the canonical frame of the attachment points in F_P (see
  /// platform_from_points).
  Transform<Scalar> T_canonical_P;
  /// A characteristic length of the device (model unit): the longest branch reach plus the
  /// platform size. Tolerances that must be scale-free are relative to it.
  RealOf<Scalar> length_scale{1};

  Data() = default;
  /// Derives everything above from `model` (not real-time; the model may then be destroyed).
  explicit Data(const Model<Scalar>& model);
};

}  // namespace parakin
