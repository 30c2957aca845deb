// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Chi-square tail probabilities and quantiles for the small degrees of freedom the
/// monitor's tests use (1, 2, 3: the parity dimensions of nine readings for six degrees of
/// freedom, with up to two readings set aside). Closed forms; no allocation, no exceptions.

#include <cmath>

namespace parakin::fault {

/// P(X > x) for X ~ chi-square with `dof` = 1, 2 or 3 degrees of freedom (other values: NaN).
inline double chi_square_tail(double x, int dof) {
  if (!(x > 0)) return 1.0;
  const double pi = 3.14159265358979323846;
  switch (dof) {
    case 1:
      return std::erfc(std::sqrt(x / 2));
    case 2:
      return std::exp(-x / 2);
    case 3:
      return std::erfc(std::sqrt(x / 2)) + std::sqrt(2 * x / pi) * std::exp(-x / 2);
    default:
      return std::nan("");
  }
}

/// The x with P(X > x) = p (0 < p < 1), X ~ chi-square with `dof` = 1, 2 or 3: the test
/// threshold for a false-alarm probability p. Bisection on log x to relative 1e-12.
inline double chi_square_threshold(double p, int dof) {
  if (dof == 2) return -2 * std::log(p);
  double lo = 1e-12, hi = 1e4;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = std::sqrt(lo * hi);
    if (chi_square_tail(mid, dof) > p)
      lo = mid;
    else
      hi = mid;
  }
  return std::sqrt(lo * hi);
}

/// The chi-square(dof) quantile at the standard normal quantile z, for any dof
/// (Wilson-Hilferty; the episode sums of the isolation test, many cycles of 1 to 3 each).
/// In Real: the isolation runs it every cycle, in float on a single-precision FPU.
template <class Real>
Real chi_square_quantile_wh(Real z, Real dof) {
  using std::sqrt;
  const Real c = 2 / (9 * dof);
  const Real root = 1 - c + z * sqrt(c);
  return dof * root * root * root;
}

}  // namespace parakin::fault
