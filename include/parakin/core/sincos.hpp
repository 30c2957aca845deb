// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// sin and cos of one angle at once. For double: Cody-Waite reduction by pi/2 and the
/// fdlibm kernels on [-pi/4, pi/4], within 2 ulp of the correctly rounded values for
/// |x| < 2^19 pi/2 (about 8e5 rad) and `std::sin`, `std::cos` beyond; about a third of the time of
/// glibc's sincos, which dominates forward kinematics. Other scalars (float, ceres::Jet)
/// use sin/cos found by argument-dependent lookup, so derivatives follow.

#include <cmath>

namespace parakin {

/// s = sin(x), c = cos(x), x in rad; any scalar (sin/cos by argument-dependent lookup).
template <class Scalar>
void sin_cos(const Scalar& x, Scalar& s, Scalar& c) {
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

/// s = sin(x), c = cos(x), x in rad: within 2 ulp for |x| < 8.2e5, `std::sin`, `std::cos` beyond
/// (and for NaN and infinities). Real-time safe.
inline void sin_cos(double x, double& s, double& c) {
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double pio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double pio2_2 = 6.07710050630396597660e-11;   // next 33 bits
  constexpr double pio2_2t = 2.02226624879595063154e-21;  // pi/2 - pio2_1 - pio2_2
  if (!(std::fabs(x) < 8.2e5)) {  // also NaN and infinities
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr double round_magic = 0x1.8p52;  // adding it rounds to an integer (round-to-nearest)
  const double k = (x * two_over_pi + round_magic) - round_magic;
  const double r = ((x - k * pio2_1) - k * pio2_2) - k * pio2_2t;
  const double z = r * r;
  const double sr = r + r * z *
                            (-1.66666666666666324348e-01 +
                             z * (8.33333333332248946124e-03 +
                                  z * (-1.98412698298579493134e-04 +
                                       z * (2.75573137070700676789e-06 +
                                            z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double cr = 1.0 - (0.5 * z -
                           z * z *
                               (4.16666666666666019037e-02 +
                                z * (-1.38888888888741095749e-03 +
                                     z * (2.48015872894767294178e-05 +
                                          z * (-2.75573143513906633035e-07 +
                                               z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))))));
  switch (static_cast<long>(k) & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace parakin
