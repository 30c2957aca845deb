// SPDX-License-Identifier: BSD-3-Clause
// The line-dependency case classifier (include/parakin/screw/cases.hpp): its double code,
// compiled once (SVDs and eigen-solvers of up to twelve lines).
#include "parakin/screw/cases.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "screw/line_geometry.hpp"

namespace parakin::detail {

namespace {

/// The lines of `mask` (compacted), the directions of each branch's lines made orthonormal:
/// lines through one point span the same screws as any basis of their directions, so rank
/// and variety are unchanged, but two lines of a branch that nearly merge (near a branch
/// degeneracy) no longer look dependent.
LineSet subset(const LineSet& s, unsigned mask) {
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

bool concurrent(const LineSet& s, unsigned mask, double tol) { return concurrency_residual(s, mask) < tol; }

bool coplanar(const LineSet& s, unsigned mask, double tol) { return coplanarity_residual(s, mask) < tol; }

/// `mask` splits into two flat pencils (each at least two lines, concurrent and coplanar).
bool two_pencils(const LineSet& s, unsigned mask, double tol) {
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

LineCase name_set(const LineSet& s, unsigned mask, int rank, double tol) {
  switch (rank) {
    case 1:
      return LineCase::c1;
    case 2:
      return LineCase::c2b;
    case 3:
      if (concurrent(s, mask, tol)) return LineCase::c3c;
      if (coplanar(s, mask, tol)) return LineCase::c3d;
      return two_pencils(s, mask, tol) ? LineCase::c3b : LineCase::c3a;
    default:
      break;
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
  if (w < tol) return LineCase::c5b;  // a translation
  return std::abs(x.head<3>().dot(x.tail<3>())) / (w * w) < tol ? LineCase::c5b : LineCase::c5a;
}

/// The minimal sets S with |S| - rank(S) >= n - 5 (cases.hpp file comment), in order of size.
void cause_sets(const LineSet& s, double tol, StaticVector<CaseReport, 16>& out) {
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
bool combines_smaller(const LineSet& s, unsigned mask, int rank, double tol) {
  for (unsigned sub = (mask - 1) & mask; sub; sub = (sub - 1) & mask) {
    const int k = popcount(sub);
    if (k < 2 || k > rank) continue;  // a dependent subset of rank < rank has at most rank lines
    if (rank_of(s, sub, tol) < std::min(k, rank)) return true;
  }
  return false;
}

void add_kind(StaticVector<CaseReport, 16>& out, const CaseReport& c) {
  bool known = false;
  for (const CaseReport& x : out) known = known || x.kind == c.kind;
  if (!known) out.push_back(c);
}

}  // namespace

int popcount(unsigned m) {
  int k = 0;
  for (; m; m &= m - 1) ++k;
  return k;
}

Lines columns(const LineSet& s, unsigned mask) { return subset(s, mask).scaled; }

int rank_of(const LineSet& s, unsigned mask, double tol) {
  const Eigen::JacobiSVD<Lines> svd(columns(s, mask));
  int r = 0;
  for (int k = 0; k < 6; ++k) r += svd.singularValues()[k] > tol ? 1 : 0;
  return r;
}

double concurrency_residual(const LineSet& all, unsigned mask) {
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

double coplanarity_residual(const LineSet& all, unsigned mask) {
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
    worst = std::max(
        {worst, std::abs(normal.dot(s.dir.col(l))), std::abs(normal.dot(s.point.col(l) - s.point.col(first)))});
  return worst;
}

double pitch_form(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y) {
  return 0.5 * (x.head<3>().dot(y.tail<3>()) + y.head<3>().dot(x.tail<3>()));
}

Eigen::Matrix2d pitch_matrix(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y) {
  Eigen::Matrix2d Q;
  Q << pitch_form(x, x), pitch_form(x, y), pitch_form(x, y), pitch_form(y, y);
  return Q;
}

void classify_lines(const LineSet& s, bool thesis, double tolerance, StaticVector<CaseReport, 16>& out) {
  out.clear();
  if (s.n == 0) return;
  const unsigned all = (1u << s.n) - 1;
  const int r = rank_of(s, all, tolerance);
  if (r == 6) return;
  StaticVector<CaseReport, 16> sets;
  cause_sets(s, tolerance, sets);
  const CaseReport whole{name_set(s, all, r, tolerance), std::uint16_t(all), r};
  if (!thesis) {
    // The complex of the whole system (the thesis names a redundant layout's uncertainty by
    // it, e.g. 3-3-2's Case 5b, even where a smaller set, here a 4d one, already causes it).
    out = sets;
    if (r == 5 && s.n > 6) add_kind(out, whole);
    return;
  }
  if (s.n >= 8) {
    out.push_back(whole);
    return;
  }
  for (const CaseReport& c : sets)
    add_kind(out, s.n == 7 && combines_smaller(s, c.lines, c.rank, tolerance) ? whole : c);
}

}  // namespace parakin::detail
