// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Result types of the forward displacement problem (FDP): fixed-capacity, allocation-free.

#include <cstdint>

#include "parakin/core/static_vector.hpp"
#include "parakin/kinematics/forward.hpp"

namespace parakin {

/// Sensing case, named by the sensed-joint counts of the branches in decreasing order
/// (thesis 2.1.1); the permutation of branches and joints is whatever the input says.
enum class SensingCase : std::uint8_t { s333, s332, s331, s322, s321, s222, invalid };

/// The thesis's name, e.g. "3-2-1", or "invalid" (a static string).
inline const char* to_string(SensingCase c) {
  switch (c) {
    case SensingCase::s333:
      return "3-3-3";
    case SensingCase::s332:
      return "3-3-2";
    case SensingCase::s331:
      return "3-3-1";
    case SensingCase::s322:
      return "3-2-2";
    case SensingCase::s321:
      return "3-2-1";
    case SensingCase::s222:
      return "2-2-2";
    case SensingCase::invalid:
      return "invalid";
  }
  return "invalid";
}

/// The case of a sensing pattern: `invalid` if fewer than six joints are sensed or a
/// branch has none (its platform rotation about the other two ends is unresolvable).
inline SensingCase sensing_case(const Sensed& s) {
  int n[3] = {sensed_count(s, 0), sensed_count(s, 1), sensed_count(s, 2)};
  if (n[0] == 0 || n[1] == 0 || n[2] == 0 || n[0] + n[1] + n[2] < 6) return SensingCase::invalid;
  // sort descending
  if (n[0] < n[1]) std::swap(n[0], n[1]);
  if (n[1] < n[2]) std::swap(n[1], n[2]);
  if (n[0] < n[1]) std::swap(n[0], n[1]);
  if (n[0] == 2) return SensingCase::s222;
  if (n[1] == 3) return n[2] == 3 ? SensingCase::s333 : n[2] == 2 ? SensingCase::s332 : SensingCase::s331;
  return n[2] == 2 ? SensingCase::s322 : SensingCase::s321;
}

/// One assembly mode.
template <class Scalar>
struct FdpSolution {
  Pose<Scalar> pose;                      ///< T_0P: platform frame in F0 (model length unit)
  std::array<Vector3<Scalar>, 3> points;  ///< branch-end (spherical centre) points in F0
  Joints<Scalar> joints;                  ///< all joint values; unsensed ones solved
  /// Root-mean-square platform edge-length error of this assembly (model length unit):
  /// round-off for an exact assembly, the closest-point miss for an approximate one.
  Scalar residual{0};
  bool approximate = false;  ///< the loci missed each other (noise); closest point returned
};

/// The outcome of fdp().
enum class FdpStatus : std::uint8_t {
  ok,               ///< at least one assembly mode
  no_solution,      ///< the loci do not meet within the miss tolerance
  invalid_sensing,  ///< fewer than six sensed joints, or a branch with none
  invalid_input,    ///< a sensed joint value is not finite
};

/// A readable name, e.g. "no solution" (a static string).
inline const char* to_string(FdpStatus s) {
  switch (s) {
    case FdpStatus::ok:
      return "ok";
    case FdpStatus::no_solution:
      return "no solution";
    case FdpStatus::invalid_sensing:
      return "invalid sensing";
    case FdpStatus::invalid_input:
      return "invalid input";
  }
  return "invalid";
}

/// What fdp() found: up to 16 assembly modes (the most any three-branch case of the class
/// has, 2-2-2). Filled in place, so one instance serves every sample without allocating.
template <class Scalar>
struct FdpResult {
  SensingCase sensing_case = SensingCase::invalid;  ///< the case of the sensing pattern given
  FdpStatus status = FdpStatus::no_solution;        ///< `ok` exactly when `solutions` is not empty
  /// A locus coincided with another over a curve or surface (e.g. a circle lying in a ring's
  /// plane): that branch end is unconstrained there, and the modes listed are not all of them.
  bool degenerate = false;
  /// The assembly modes, in no promised order; two closer than the miss tolerance are one.
  StaticVector<FdpSolution<Scalar>, 16> solutions;
};

}  // namespace parakin
