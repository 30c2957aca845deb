// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The wrench system of the 3-4 form (thesis 4.3, Table 4.1's 3-4 column): the reciprocal
/// screws of the actuated joints of all four branches (2-2-2-2 actuation: eight wrenches,
/// four of them through the common point p_01), in the same two matrices as the
/// three-branch system (wrench_system.hpp); analyse() gives its order, index and
/// unconstrained twists. The centre c and radius L of the scaled matrix are over the four
/// branch ends (p_01 counted twice). Real-time safe.

#include "parakin/model/four_branch.hpp"
#include "parakin/screw/wrench_system.hpp"

namespace parakin {

/// Which main-arm joints of the four branches are actuated.
using FourActuated = FourSensed;

namespace detail {

/// The screws of the four branches at q (each from its view, model/four_branch.hpp).
template <class Scalar>
void four_branch_screws(const FourBranchData<Scalar>& data, const FourJoints<Scalar>& q, WrenchSystem<Scalar, 4>& ws) {
  for (int i = 0; i < 4; ++i) {
    const int v = view_of_branch[i];
    branch_screws(data.views[v], data.data[v], slot_in_view[i], q[i], ws.branches[i]);
  }
}

}  // namespace detail

/// The wrench system of the 3-4 form at joint values q (all twelve, branch-major), as the
/// three-branch wrench_system(). Real-time safe.
template <class Scalar>
void wrench_system(const FourBranchModel<Scalar>& model, const FourBranchData<Scalar>& data,
                   const FourJoints<Scalar>& q, const FourActuated& actuated, WrenchSystem<Scalar, 4>& ws,
                   const Scalar& tolerance = Constants<Scalar>::tiny(), bool with_lines = true) {
  (void)model;
  detail::four_branch_screws(data, q, ws);
  detail::assemble(ws, actuated, tolerance, with_lines);
}

/// sigma_6 / sigma_1 of the scaled 6 x 12 matrix (0 at an uncertainty configuration), from
/// the Gram matrix's eigenvalues as the three-branch index. Real-time safe; `ws` is
/// caller-owned scratch.
template <class Scalar>
Scalar conditioning_index(const FourBranchModel<Scalar>& model, const FourBranchData<Scalar>& data,
                          const FourJoints<Scalar>& q, const FourActuated& actuated, WrenchSystem<Scalar, 4>& ws,
                          const Scalar& tolerance = Constants<Scalar>::tiny()) {
  (void)model;
  detail::four_branch_screws(data, q, ws);
  return detail::gram_index(ws, actuated, tolerance);
}

}  // namespace parakin
