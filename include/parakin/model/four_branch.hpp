// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The 3-4 form of the four-branch manipulator (thesis chapter 4): a redundant fourth
/// branch whose end meets another branch's end at one platform point. Branches 0 and 1 are
/// the concurrent pair (one passive spherical joint, attachment_P equal); branches 2 and 3
/// are the others. The platform is the triangle p_01 p_2 p_3.
///
/// Each concurrent branch with the two others is a three-branch model of the class (a
/// view): view c = branches (c, 2, 3). Every three-branch algorithm (branch_end, loci, the
/// closed-form FDP, wrench systems) applies to a view unchanged, which is how the
/// four-branch algorithms are built.

#include <array>
#include <string>

#include "parakin/kinematics/forward.hpp"

namespace parakin {

/// Joint values of the four branches, branch-major (q[i][j]: joint j of branch i).
template <class Scalar>
using FourJoints = std::array<Vector3<Scalar>, 4>;
/// Which joints of the four branches are sensed.
using FourSensed = std::array<std::array<bool, 3>, 4>;

/// How many joints of `branch` (0..3) are sensed: 0..3.
inline int sensed_count(const FourSensed& s, int branch) {
  return int(s[branch][0]) + int(s[branch][1]) + int(s[branch][2]);
}

/// A four-branch manipulator in the 3-4 form: Model with a fourth branch. Lengths in `unit`.
template <class Scalar>
struct FourBranchModel {
  std::string name;                    ///< the model's name
  LengthUnit unit = LengthUnit::inch;  ///< the unit of every length here and in every result
  /// 0 and 1: the concurrent branches (their ends meet: attachment_P equal).
  std::array<Branch<Scalar>, 4> branches;
  Transform<Scalar> T_PE;  ///< end-effector frame in the platform frame F_P

  /// The three-branch model of branches (c, 2, 3), c = 0 or 1.
  Model<Scalar> view(int c) const {
    Model<Scalar> m;
    m.name = name;
    m.unit = unit;
    m.branches = {branches[c], branches[2], branches[3]};
    m.T_PE = T_PE;
    return m;
  }
  /// |a_0 - a_1| (model unit): zero for a 3-4 form.
  Scalar concurrency_error() const { return (branches[0].attachment_P - branches[1].attachment_P).norm(); }

  /// A copy with every parameter converted to scalar type S.
  template <class S>
  FourBranchModel<S> cast() const {
    FourBranchModel<S> m;
    m.name = name;
    m.unit = unit;
    for (int i = 0; i < 4; ++i) m.branches[i] = branches[i].template cast<S>();
    m.T_PE = T_PE.template cast<S>();
    return m;
  }
};

/// The two views and their Data, built once per model (not real-time).
template <class Scalar>
struct FourBranchData {
  std::array<Model<Scalar>, 2> views;  ///< views[c]: branches (c, 2, 3), FourBranchModel::view(c)
  std::array<Data<Scalar>, 2> data;    ///< data[c]: the Data of views[c]
  RealOf<Scalar> length_scale{1};      ///< the larger of the views' length scales

  FourBranchData() = default;
  /// Builds both views and their Data from `model` (allocates).
  explicit FourBranchData(const FourBranchModel<Scalar>& model)
      : views{model.view(0), model.view(1)}, data{Data<Scalar>(views[0]), Data<Scalar>(views[1])} {
    length_scale = std::max(data[0].length_scale, data[1].length_scale);
  }
};

/// Branch i of the 3-4 form is branch `slot_in_view[i]` of view `view_of_branch[i]`.
///@{
inline constexpr int view_of_branch[4] = {0, 1, 0, 0}, slot_in_view[4] = {0, 0, 1, 2};
///@}

/// The joints of view c (branches c, 2, 3) from the four branches' joints.
template <class Scalar>
Joints<Scalar> view_joints(const FourJoints<Scalar>& q, int c) {
  return {q[c], q[2], q[3]};
}
/// Which joints of view c (branches c, 2, 3) are sensed.
inline Sensed view_sensed(const FourSensed& s, int c) { return {s[c], s[2], s[3]}; }

/// Branch ends of the four branches (F0, model unit) at joints q. Real-time safe.
template <class Scalar>
std::array<Vector3<Scalar>, 4> branch_ends(const FourBranchModel<Scalar>& model, const FourBranchData<Scalar>& data,
                                           const FourJoints<Scalar>& q) {
  (void)model;
  std::array<Vector3<Scalar>, 4> p;
  for (int i = 0; i < 4; ++i) {
    const int v = view_of_branch[i];
    p[i] = branch_end(data.views[v], data.data[v], slot_in_view[i], q[i]);
  }
  return p;
}

}  // namespace parakin
