// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The line-dependency case of an uncertainty configuration (thesis 3.2, Figure 3.1), named
/// from the geometry of the wrench system's lines.
///
/// A set S of the n lines is the cause of an uncertainty when its own dependency is deep
/// enough to take the whole system below order six: |S| - rank(S) >= n - 5 (any dependent S
/// for six lines; with redundant actuation, deeper ones). The minimal such sets are found by
/// enumeration (at most 2^9 subsets) and each is named by the variety of its rank:
///   rank 1: Case 1 (collinear);  rank 2: Case 2b (flat pencil);
///   rank 3: 3c (bundle: concurrent), 3d (planar field: coplanar), 3b (two flat pencils with
///           a common line), otherwise 3a (regulus);
///   rank 4: from the 2-system of twists reciprocal to S: every member of zero pitch (a flat
///           pencil: lines in a plane or through a point of it) 4d; two real zero-pitch
///           members (lines meeting two skew lines) 4b; one double 4c; none 4a;
///   rank 5: the twist reciprocal to S of zero pitch (or a pure translation, a line at
///           infinity): special complex 5b; otherwise general complex 5a.
/// With redundant actuation, when the whole system has order 5, its complex (5a or 5b) is
/// reported as well.
///
/// classify_thesis() names the same configuration as the thesis does for redundantly
/// actuated three-branch layouts (docs/screw-theory.md, "Thesis naming"): a minimal set that
/// combines dependencies of a smaller variety, and any uncertainty of 3-3-2, is named by the
/// whole system's complex. The four-branch 3-4 form (WrenchSystem<Scalar, 4>) is named by the
/// minimal sets, which is how thesis 4.3 names its eight lines.
/// Not real-time code (bounded, allocation-free, about 1 ms for three branches). The double
/// code is compiled in parakin::analysis (src/screw/cases.cpp): link it to call these.

#include <array>
#include <cstdint>

#include "parakin/screw/wrench_system.hpp"

namespace parakin {

/// A line-dependency case of thesis Figure 3.1: `c3a` is Case 3a (each defined in cases.hpp).
enum class LineCase : std::uint8_t { c1, c2b, c3a, c3b, c3c, c3d, c4a, c4b, c4c, c4d, c5a, c5b };

/// The thesis's name without "Case": "1", "2b", ... "5b" (a static string).
inline const char* to_string(LineCase c) {
  static const char* const names[] = {"1", "2b", "3a", "3b", "3c", "3d", "4a", "4b", "4c", "4d", "5a", "5b"};
  return names[int(c)];
}

/// One dependent set of lines that causes the uncertainty.
struct CaseReport {
  LineCase kind = LineCase::c5b;  ///< the case its geometry names
  std::uint16_t lines = 0;        ///< bit l: column l of WrenchSystem::lines
  int rank = 0;                   ///< rank of the set (its variety)
};

namespace detail {

/// Up to twelve lines: three per branch, three or four branches.
using Lines = Eigen::Matrix<double, 6, 12>;

struct LineSet {
  Eigen::Matrix<double, 3, 12> point, dir;  ///< point (divided by L) and unit direction
  Lines scaled;                             ///< {f; (p - c) x f / L}
  std::array<int, 12> branch{};
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< c / L
  int n = 0;
};

/// The lines of a wrench system in units of L, moments about the centre.
template <class Scalar, int B>
void fill_line_set(const WrenchSystem<Scalar, B>& ws, LineSet& s) {
  s.n = ws.count;
  s.scaled.setZero();
  s.point.setZero();
  s.dir.setZero();
  const double L = value_of(ws.length);
  const Eigen::Vector3d c(value_of(ws.centre[0]) / L, value_of(ws.centre[1]) / L, value_of(ws.centre[2]) / L);
  s.centre = c;
  for (int l = 0; l < ws.count; ++l) {
    const int i = ws.labels[l].branch;
    s.branch[l] = i;
    for (int k = 0; k < 3; ++k) {
      s.dir(k, l) = value_of(ws.lines(k, l));
      s.point(k, l) = value_of(ws.branches[i].p[k]) / L;
    }
    s.scaled.col(l).head<3>() = s.dir.col(l);
    s.scaled.col(l).tail<3>() = (s.point.col(l) - c).cross(s.dir.col(l));
  }
}

/// The cases of the lines of `s` (classify_uncertainty, or classify_thesis's three-branch
/// naming when `thesis`); empty if they have rank six. Compiled in parakin::analysis.
void classify_lines(const LineSet& s, bool thesis, double tolerance, StaticVector<CaseReport, 16>& out);

/// Rank of the lines of `mask`, each branch's directions made orthonormal first.
int rank_of(const LineSet& s, unsigned mask, double tol);

}  // namespace detail

/// The dependency cases of the wrench system at an uncertainty configuration (empty if the
/// system has order six); `tolerance` is relative (singular values of the scaled lines,
/// distances over the platform radius L, dimensionless pitch). Three or four branches.
template <class Scalar, int B>
void classify_uncertainty(const WrenchSystem<Scalar, B>& ws, StaticVector<CaseReport, 16>& out,
                          double tolerance = 1e-7) {
  detail::LineSet s;
  detail::fill_line_set(ws, s);
  detail::classify_lines(s, false, tolerance, out);
}

/// The cases as the thesis names them (3.2.1, 7.1.3-7.1.4, Table 3.1; docs/screw-theory.md,
/// "Thesis naming"): six lines (2-2-2, 3-2-1) by the minimal sets, as classify_uncertainty;
/// seven lines (3-2-2, 3-3-1) by each minimal set that is one dependency of its variety,
/// and by the whole system's complex where a minimal set combines dependencies of a smaller
/// variety; eight lines of three branches (3-3-2) by the whole system's complex only. The
/// 3-4 form (four branches) as classify_uncertainty: thesis 4.3 names its eight lines by the
/// minimal sets (six coplanar lines Case 3d, six concurrent 3c) and by their complex (5a, 5b).
template <class Scalar, int B>
void classify_thesis(const WrenchSystem<Scalar, B>& ws, StaticVector<CaseReport, 16>& out, double tolerance = 1e-7) {
  detail::LineSet s;
  detail::fill_line_set(ws, s);
  detail::classify_lines(s, B == 3, tolerance, out);
}

}  // namespace parakin
