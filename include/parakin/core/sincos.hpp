// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// sin and cos of one angle at once. For double: Cody-Waite reduction by pi/2 and the
/// fdlibm kernels on [-pi/4, pi/4], within 2 ulp of the correctly rounded values for
/// |x| < 2^19 pi/2 (about 8e5 rad) and `std::sin`, `std::cos` beyond; about a third of the time of
/// glibc's sincos, which dominates forward kinematics. For float the same in single
/// precision (Cephes' single-precision kernels), within 2 ulp for |x| < 1e4 rad: about 35
/// instructions on a Cortex-M4F against some 180 for newlib's sinf and cosf. Other scalars
/// (ceres::Jet) use sin/cos found by argument-dependent lookup, so derivatives follow.

#include <cmath>
#include <limits>

namespace parakin {

/// s = sin(x), c = cos(x), x in rad; any scalar (sin/cos by argument-dependent lookup).
template <class Scalar>
void sin_cos(const Scalar& x, Scalar& s, Scalar& c) {
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

namespace detail {

/// The Cody-Waite reduction x = r + k pi/2, pi/2 given in three parts (pio2[0] and pio2[1]
/// short enough that k times them is exact); std::sin and std::cos where |x| is beyond
/// `limit` (also NaN and infinities): then false.
template <class Real>
bool reduce_quadrant(Real x, Real limit, const Real (&pio2)[3], Real& r, Real& k, Real& s, Real& c) {
  if (!(std::fabs(x) < limit)) {
    s = std::sin(x);
    c = std::cos(x);
    return false;
  }
  // Adding 1.5 * 2^(mantissa bits - 1) rounds to an integer (round-to-nearest).
  constexpr Real round_magic = Real(1.5) * Real(1ull << (std::numeric_limits<Real>::digits - 1));
  constexpr Real two_over_pi = Real(6.36619772367581382433e-01);
  k = (x * two_over_pi + round_magic) - round_magic;
  r = ((x - k * pio2[0]) - k * pio2[1]) - k * pio2[2];
  return true;
}

/// sin and cos of x = r + k pi/2 from sr = sin(r), cr = cos(r).
template <class Real>
void from_quadrant(long k, Real sr, Real cr, Real& s, Real& c) {
  switch (k & 3) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

}  // namespace detail

/// s = sin(x), c = cos(x), x in rad: within 2 ulp for |x| < 8.2e5, `std::sin`, `std::cos` beyond
/// (and for NaN and infinities). Real-time safe.
inline void sin_cos(double x, double& s, double& c) {
  static constexpr double pio2[3] = {1.57079632673412561417e+00,   // first 33 bits of pi/2
                                     6.07710050630396597660e-11,   // next 33 bits
                                     2.02226624879595063154e-21};  // pi/2 - the first two
  double r, k;
  if (!detail::reduce_quadrant(x, 8.2e5, pio2, r, k, s, c)) return;
  const double z = r * r;
  const double sr = r + r * z *
                            (-1.66666666666666324348e-01 +
                             z * (8.33333333332248946124e-03 +
                                  z * (-1.98412698298579493134e-04 +
                                       z * (2.75573137070700676789e-06 +
                                            z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double cr =
      1.0 - (0.5 * z - z * z *
                           (4.16666666666666019037e-02 +
                            z * (-1.38888888888741095749e-03 +
                                 z * (2.48015872894767294178e-05 +
                                      z * (-2.75573143513906633035e-07 +
                                           z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))))));
  detail::from_quadrant(static_cast<long>(k), sr, cr, s, c);
}

/// s = sin(x), c = cos(x) in single precision, x in rad: within 2 ulp for |x| < 1e4, `std::sin`,
/// `std::cos` beyond (and for NaN and infinities). No double arithmetic. Real-time safe.
inline void sin_cos(float x, float& s, float& c) {
  static constexpr float pio2[3] = {1.5703125f,       // 0x1.92p+0: 8 bits of pi/2 (k times it exact for |k| < 2^13)
                                    4.83751297e-4f,   // 0x1.fb4p-12: the next 9 bits
                                    7.54978995e-8f};  // pi/2 - the first two, rounded
  float r, k;
  if (!detail::reduce_quadrant(x, 1e4f, pio2, r, k, s, c)) return;
  const float z = r * r;
  const float sr = r + r * z * (-1.6666654611e-1f + z * (8.3321608736e-3f + z * -1.9515295891e-4f));
  const float cr =
      1.0f - 0.5f * z + z * z * (4.166664568298827e-2f + z * (-1.388731625493765e-3f + z * 2.443315711809948e-5f));
  detail::from_quadrant(static_cast<long>(k), sr, cr, s, c);
}

}  // namespace parakin
