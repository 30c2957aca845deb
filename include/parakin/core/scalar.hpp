// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Scalar conventions shared by every header: math through ADL (so ceres::Jet resolves),
/// tolerances in one place, and the precondition macro of the math layer.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <type_traits>
#include <utility>

/// Precondition check of the math headers: aborts with file and line (no exceptions, so it
/// also works in firmware built with -fno-exceptions). Define PARAKIN_NO_ASSERT to compile out.
#ifdef PARAKIN_NO_ASSERT
#define PARAKIN_ASSERT(cond, msg) ((void)0)
#else
#define PARAKIN_ASSERT(cond, msg) \
  ((cond) ? (void)0 : (std::fprintf(stderr, "parakin: %s:%d: %s (%s)\n", __FILE__, __LINE__, msg, #cond), std::abort()))
#endif

namespace parakin {

/// Tolerances for a scalar type. `epsilon` is the relative round-off scale; `tiny` a
/// relative threshold below which a quantity is treated as zero in a geometric test.
template <class Scalar>
struct Constants {
  /// Round-off scale: double's machine epsilon, also for Jets.
  static Scalar epsilon() { return Scalar(std::numeric_limits<double>::epsilon()); }
  /// Relative zero of geometric tests: 1e-9.
  static Scalar tiny() { return Scalar(1e-9); }
  /// Relative disagreement of lengths below which measured data count as exactly consistent.
  static double agreement() { return 1e-9; }
  /// pi (rad).
  static Scalar pi() { return Scalar(3.14159265358979323846); }
  /// +infinity: the limit of an unlimited joint.
  static Scalar infinity() { return Scalar(std::numeric_limits<double>::infinity()); }
};

/// Single precision (the firmware): tiny() is 1e-4, agreement() 1e-4.
template <>
struct Constants<float> {
  /// As in the primary template, with single-precision values.
  ///@{
  static float epsilon() { return std::numeric_limits<float>::epsilon(); }
  static float tiny() { return 1e-4f; }
  static float agreement() { return 1e-4f; }
  static float pi() { return 3.14159265358979f; }
  static float infinity() { return std::numeric_limits<float>::infinity(); }
  ///@}
};

/// The plain value of a scalar (the `.a` part of a ceres::Jet); used only for decisions
/// (branching, tolerances), never in the arithmetic that carries derivatives.
///@{
inline double value_of(double x) { return x; }
inline float value_of(float x) { return x; }
template <class Jet>
auto value_of(const Jet& x) -> decltype(value_of(x.a)) {
  return value_of(x.a);
}
///@}

/// The type of value_of(Scalar): float for float (no double arithmetic on a single-precision
/// FPU), double for double and for Jets of double.
template <class Scalar>
using RealOf = decltype(value_of(std::declval<Scalar>()));

/// A tolerance for the plain value type Real: `for_double` for double (and Jets of double),
/// `for_float` for float, where round-off is 2^29 times coarser. Constant-folded: no double
/// arithmetic in a float build.
template <class Real>
constexpr Real by_precision(double for_double, float for_float) {
  if constexpr (std::is_same_v<Real, float>) {
    return for_float;
  } else {
    return Real(for_double);
  }
}

/// Seconds from `from_ns` to `to_ns` in Real (negative if earlier). Within +-2.1 s the
/// difference converts from 32 bits, which a single-precision FPU does in hardware; for
/// double the result is 1e-9 * double(to_ns - from_ns).
template <class Real>
Real seconds_between(std::int64_t from_ns, std::int64_t to_ns) noexcept {
  const std::int64_t d = to_ns - from_ns;
  const bool narrow = d >= std::numeric_limits<std::int32_t>::min() && d <= std::numeric_limits<std::int32_t>::max();
  return (narrow ? Real(std::int32_t(d)) : Real(d)) * Real(1e-9);
}

/// x * x, keeping derivatives.
template <class Scalar>
Scalar square(const Scalar& x) {
  return x * x;
}

}  // namespace parakin
