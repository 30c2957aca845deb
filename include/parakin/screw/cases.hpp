#pragma once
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
/// Not real-time code (bounded, allocation-free, about 1 ms for three branches).

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "parakin/screw/wrench_system.hpp"

namespace parakin {

enum class LineCase : std::uint8_t { c1, c2b, c3a, c3b, c3c, c3d, c4a, c4b, c4c, c4d, c5a, c5b };

inline const char* to_string(LineCase c) {
  static const char* const names[] = {"1", "2b", "3a", "3b", "3c", "3d", "4a", "4b", "4c", "4d", "5a", "5b"};
  return names[int(c)];
}

/// One dependent set of lines that causes the uncertainty.
struct CaseReport {
  LineCase kind = LineCase::c5b;
  std::uint16_t lines = 0;  ///< bit l: column l of WrenchSystem::lines
  int rank = 0;             ///< rank of the set (its variety)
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

/// The lines of `mask` (compacted), the directions of each branch's lines made orthonormal:
/// lines through one point span the same screws as any basis of their directions, so rank
/// and variety are unchanged, but two lines of a branch that nearly merge (near a branch
/// degeneracy) no longer look dependent.
inline LineSet subset(const LineSet& s, unsigned mask) {
  LineSet out;
  out.centre = s.centre;
  out.scaled.setZero();
  out.point.setZero();
  out.dir.setZero();
  for (int i = 0; i < 4; ++i) {
    const int first = out.n;
    for (int l = 0; l < s.n; ++l) {
      if (!(mask >> l & 1u) || s.branch[l] != i) continue;
      Eigen::Vector3d d = s.dir.col(l);
      for (int k = first; k < out.n; ++k) d -= out.dir.col(k).dot(d) * out.dir.col(k);
      if (!(d.norm() > 1e-300)) continue;
      out.dir.col(out.n) = d.normalized();
      out.point.col(out.n) = s.point.col(l);
      out.branch[out.n] = i;
      out.scaled.col(out.n).head<3>() = out.dir.col(out.n);
      out.scaled.col(out.n).tail<3>() = (s.point.col(l) - s.centre).cross(out.dir.col(out.n));
      ++out.n;
    }
  }
  return out;
}

inline int popcount(unsigned m) {
  int k = 0;
  for (; m; m &= m - 1) ++k;
  return k;
}

inline Lines columns(const LineSet& s, unsigned mask) { return subset(s, mask).scaled; }

inline int rank_of(const LineSet& s, unsigned mask, double tol) {
  const Eigen::JacobiSVD<Lines> svd(columns(s, mask));
  int r = 0;
  for (int k = 0; k < 6; ++k) r += svd.singularValues()[k] > tol ? 1 : 0;
  return r;
}

/// Largest distance (over L) of the lines of `mask` from their least-squares common point;
/// 0 for parallel lines (a point at infinity).
inline double concurrency_residual(const LineSet& all, unsigned mask) {
  const LineSet s = subset(all, mask);
  mask = (1u << s.n) - 1;
  int first = -1;
  double parallel = 0;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int l = 0; l < s.n; ++l) {
    if (!(mask >> l & 1u)) continue;
    if (first < 0) first = l;
    parallel = std::max(parallel, s.dir.col(l).cross(s.dir.col(first)).norm());
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - s.dir.col(l) * s.dir.col(l).transpose();
    M += P;
    rhs += P * s.point.col(l);
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(1e-12);
  const Eigen::Vector3d c = svd.solve(rhs);
  double worst = 0;
  for (int l = 0; l < s.n; ++l)
    if (mask >> l & 1u) worst = std::max(worst, (s.dir.col(l).cross(c - s.point.col(l))).norm());
  return std::min(worst, parallel);
}

inline bool concurrent(const LineSet& s, unsigned mask, double tol) { return concurrency_residual(s, mask) < tol; }

/// Largest distance (over L, and sine) of the lines of `mask` from their best common plane:
/// 0 when every line lies in one plane.
inline double coplanarity_residual(const LineSet& all, unsigned mask) {
  const LineSet s = subset(all, mask);
  mask = (1u << s.n) - 1;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // sum of r r^T over the rows r
  int first = -1;
  for (int l = 0; l < s.n; ++l) {
    if (!(mask >> l & 1u)) continue;
    if (first < 0) first = l;
    const Eigen::Vector3d d = s.point.col(l) - s.point.col(first);
    M += s.dir.col(l) * s.dir.col(l).transpose() + d * d.transpose();
  }
  // The normal: the eigenvector of the smallest eigenvalue; the residual measured with it
  // directly (the eigenvalue itself is only accurate to round-off of |M|).
  const Eigen::Vector3d normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvectors().col(0);
  double worst = 0;
  for (int l = 0; l < s.n; ++l)
    worst = std::max({worst, std::abs(normal.dot(s.dir.col(l))), std::abs(normal.dot(s.point.col(l) - s.point.col(first)))});
  return worst;
}

inline bool coplanar(const LineSet& s, unsigned mask, double tol) { return coplanarity_residual(s, mask) < tol; }

/// `mask` splits into two flat pencils (each at least two lines, concurrent and coplanar).
inline bool two_pencils(const LineSet& s, unsigned mask, double tol) {
  int idx[12], k = 0;
  for (int l = 0; l < s.n; ++l)
    if (mask >> l & 1u) idx[k++] = l;
  for (unsigned colour = 1; colour < (1u << (k - 1)); ++colour) {
    unsigned a = 0, b = 0;
    for (int t = 0; t < k; ++t) (colour >> t & 1u ? a : b) |= 1u << idx[t];
    if (popcount(a) < 2 || popcount(b) < 2) continue;
    if (concurrent(s, a, tol) && coplanar(s, a, tol) && concurrent(s, b, tol) && coplanar(s, b, tol)) return true;
  }
  return false;
}

/// Zero-pitch form of a scaled twist {v_c; L omega}: proportional to omega . v_c.
inline double pitch_form(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y) {
  return 0.5 * (x.head<3>().dot(y.tail<3>()) + y.head<3>().dot(x.tail<3>()));
}

/// The zero-pitch form on the 2-system spanned by scaled twists x, y.
inline Eigen::Matrix2d pitch_matrix(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y) {
  Eigen::Matrix2d Q;
  Q << pitch_form(x, x), pitch_form(x, y), pitch_form(x, y), pitch_form(y, y);
  return Q;
}

inline LineCase name_set(const LineSet& s, unsigned mask, int rank, double tol) {
  switch (rank) {
    case 1: return LineCase::c1;
    case 2: return LineCase::c2b;
    case 3:
      if (concurrent(s, mask, tol)) return LineCase::c3c;
      if (coplanar(s, mask, tol)) return LineCase::c3d;
      return two_pencils(s, mask, tol) ? LineCase::c3b : LineCase::c3a;
    default: break;
  }
  // Twists reciprocal to the set, in scaled coordinates {v_c; L omega}: the left singular
  // vectors of {f; m/L} with zero singular value (u . W = u_f . f + u_m . m / L = 0).
  const Eigen::JacobiSVD<Lines> svd(columns(s, mask), Eigen::ComputeFullU);
  const Eigen::Matrix<double, 6, 6> U = svd.matrixU();
  if (rank == 4) {
    const Eigen::Vector2d e =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(pitch_matrix(U.col(4), U.col(5)), Eigen::EigenvaluesOnly)
            .eigenvalues();
    const bool z0 = std::abs(e[0]) < tol, z1 = std::abs(e[1]) < tol;
    if (z0 && z1) return LineCase::c4d;
    if (z0 || z1) return LineCase::c4c;
    return e[0] * e[1] < 0 ? LineCase::c4b : LineCase::c4a;
  }
  const Eigen::Matrix<double, 6, 1> x = U.col(5);
  const double w = x.tail<3>().norm();
  if (w < tol) return LineCase::c5b;                                      // a translation
  return std::abs(x.head<3>().dot(x.tail<3>())) / (w * w) < tol ? LineCase::c5b : LineCase::c5a;
}

/// The minimal sets S with |S| - rank(S) >= n - 5 (cases.hpp file comment), in order of size.
inline void cause_sets(const LineSet& s, double tol, StaticVector<CaseReport, 16>& out) {
  out.clear();
  const unsigned all = (1u << s.n) - 1;
  const int need = s.n - 5;  // the deficiency that takes the system below order six
  for (int size = need + 1; size <= s.n; ++size) {
    for (unsigned mask = 1; mask <= all; ++mask) {
      if (popcount(mask) != size) continue;
      bool super = false;
      for (const CaseReport& f : out) super = super || (mask & f.lines) == f.lines;
      if (super) continue;
      const int r = rank_of(s, mask, tol);
      if (size - r < need) continue;
      if (!out.push_back({name_set(s, mask, r, tol), std::uint16_t(mask), r})) return;
    }
  }
}

/// True if set `mask` (of rank `rank`) contains a dependent subset of smaller rank: it
/// combines dependencies of a smaller variety (a 2b triple in a 3b set, two 3b sets making
/// a 4b one, a bundle of four in a 4d set) rather than being one dependency of its own.
inline bool combines_smaller(const LineSet& s, unsigned mask, int rank, double tol) {
  for (unsigned sub = (mask - 1) & mask; sub; sub = (sub - 1) & mask) {
    const int k = popcount(sub);
    if (k < 2 || k > rank) continue;  // a dependent subset of rank < rank has at most rank lines
    if (rank_of(s, sub, tol) < std::min(k, rank)) return true;
  }
  return false;
}

template <class Scalar, int B>
bool fill_if_uncertain(const WrenchSystem<Scalar, B>& ws, LineSet& s, double tol) {
  fill_line_set(ws, s);
  return s.n > 0 && rank_of(s, (1u << s.n) - 1, tol) < 6;
}

inline void add_kind(StaticVector<CaseReport, 16>& out, const CaseReport& c) {
  bool known = false;
  for (const CaseReport& x : out) known = known || x.kind == c.kind;
  if (!known) out.push_back(c);
}

}  // namespace detail

/// The dependency cases of the wrench system at an uncertainty configuration (empty if the
/// system has order six); `tolerance` is relative (singular values of the scaled lines,
/// distances over the platform radius L, dimensionless pitch). Three or four branches.
template <class Scalar, int B>
void classify_uncertainty(const WrenchSystem<Scalar, B>& ws, StaticVector<CaseReport, 16>& out,
                          double tolerance = 1e-7) {
  out.clear();
  detail::LineSet s;
  if (!detail::fill_if_uncertain(ws, s, tolerance)) return;
  detail::cause_sets(s, tolerance, out);
  // The complex of the whole system (the thesis names a redundant layout's uncertainty by
  // it, e.g. 3-3-2's Case 5b, even where a smaller set, here a 4d one, already causes it).
  const unsigned all = (1u << s.n) - 1;
  const int r = detail::rank_of(s, all, tolerance);
  if (r == 5 && s.n > 6) detail::add_kind(out, {detail::name_set(s, all, r, tolerance), std::uint16_t(all), r});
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
  if (B != 3) return classify_uncertainty(ws, out, tolerance);
  out.clear();
  detail::LineSet s;
  if (!detail::fill_if_uncertain(ws, s, tolerance)) return;
  StaticVector<CaseReport, 16> sets;
  detail::cause_sets(s, tolerance, sets);
  const unsigned all = (1u << s.n) - 1;
  const int r = detail::rank_of(s, all, tolerance);
  const CaseReport whole{detail::name_set(s, all, r, tolerance), std::uint16_t(all), r};
  if (s.n >= 8) {
    out.push_back(whole);
    return;
  }
  for (const CaseReport& c : sets)
    detail::add_kind(out, s.n == 7 && detail::combines_smaller(s, c.lines, c.rank, tolerance) ? whole : c);
}

}  // namespace parakin
