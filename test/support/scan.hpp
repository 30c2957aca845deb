// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// An independent, brute-force FDP for the tests: finds the assembly modes of any sensing
/// case with a fully sensed branch (3-3-3, 3-3-2, 3-3-1, 3-2-2, 3-2-1) from forward
/// kinematics alone, by dense sampling of the unsensed joints, sign changes and Newton.
///
///   3-3-2  one unsensed joint u of branch k: roots of |p_k(u) - p_i|^2 - e_ik^2, kept if
///          |p_k(u) - p_j| = e_jk too.
///   3-3-1  two unsensed joints (u, v): a dense grid over both ranges, cells where both
///          edge conditions change sign (and small local minima of their squared norm),
///          refined by damped 2-D Newton.
///   3-2-x  roots of |p_j(u) - p_i| = e_ij for the one unsensed joint of the 2-sensed branch
///          j, then the 3-3-x problem of branch k for each root.
///
/// Ranges: a revolute joint without limits is scanned over [-pi, pi) periodically; a joint
/// with limits over its limits; a prismatic joint without limits over +- prismatic_range.
///
/// Limitations (why `well_separated` exists): a tangential (double) root has no sign change
/// and may be missed; two roots closer than a grid cell may merge. `well_separated` is false
/// when some root is ill-conditioned (small normalised derivative / determinant), two modes
/// are close, a root is near a joint limit, or a near-miss local minimum was seen. Compare
/// mode counts only when it is true. Not real-time code.

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/SVD>

#include "designs.hpp"

namespace parakin {
namespace test {

struct ScanOptions {
  int grid = 720;                    ///< cells per unsensed joint in the 2-D scan
  int samples = 7200;                ///< samples in a 1-D scan
  double prismatic_range = 3.0;      ///< half range of an unlimited prismatic joint
  double min_conditioning = 0.02;    ///< normalised |derivative| / |det| below which a root is "tangential"
  double min_separation = 0.02;      ///< modes closer than this (branch-end distance) are "not separated"
  double limit_margin = 1e-3;        ///< a root this close to a joint limit is "not separated"
  double accept = 1e-9;              ///< 2-D Newton: edge-length error (length) accepted as a root
  double accept_second_edge = 1e-5;  ///< 3-3-2: miss of the edge not scanned accepted as a mode
  double near_miss = 2e-3;           ///< a local minimum of the edge error below this is a near-tangency
};

struct ScanMode {
  Points p{};
  Joints<double> q{};
  Pose<double> pose;
  double conditioning = 1;  ///< smallest normalised derivative/determinant along the solution
};

struct ScanResult {
  std::vector<ScanMode> modes;
  bool well_separated = true;
  std::string note;  ///< why not well separated
};

namespace detail {

struct Range {
  double lo = -kPi, hi = kPi;
  bool periodic = true;
  bool revolute = true;  ///< whole turns may bring a value into [lo, hi]
};

inline Range joint_range(const Joint<double>& jt, const ScanOptions& opt) {
  const bool revolute = jt.type == JointType::revolute;
  const bool limited = std::isfinite(jt.lower) && std::isfinite(jt.upper);
  if (limited && !(revolute && jt.upper - jt.lower >= 2 * kPi)) return {jt.lower, jt.upper, false, revolute};
  if (!revolute) return {-opt.prismatic_range, opt.prismatic_range, false, false};
  return {-kPi, kPi, true, true};
}

inline double edge_length(const Model<double>& m, int a, int b) {
  return (m.branches[a].attachment_P - m.branches[b].attachment_P).norm();
}

/// Normalises a root value into its range and tells whether it lies inside (and how far
/// from the nearest limit).
inline bool normalise_root(const Range& r, double& x, double& limit_distance) {
  if (r.periodic) {
    x = wrap_angle(x);
    limit_distance = 1e9;
    return true;
  }
  // A revolute joint with limits: try whole turns.
  if (r.revolute) {
    x = wrap_angle(x);
    for (double k : {0.0, 2 * kPi, -2 * kPi})
      if (x + k >= r.lo - 1e-12 && x + k <= r.hi + 1e-12) {
        x += k;
        break;
      }
  }
  limit_distance = std::min(std::abs(x - r.lo), std::abs(x - r.hi));
  return x >= r.lo - 1e-12 && x <= r.hi + 1e-12;
}

/// The solver's state for one FDP.
class Scanner {
 public:
  Scanner(const Model<double>& m, const Data<double>& d, const Joints<double>& q, const Sensed& s,
          const ScanOptions& opt)
      : m_(m), d_(d), q_(q), s_(s), opt_(opt) {}

  ScanResult run() {
    int full[3], nfull = 0, partial[3], npartial = 0;
    for (int i = 0; i < 3; ++i) {
      if (sensed_count(s_, i) == 3)
        full[nfull++] = i;
      else
        partial[npartial++] = i;
    }
    const SensingCase c = sensing_case(s_);
    if (c == SensingCase::invalid || c == SensingCase::s222) {
      result_.well_separated = false;
      result_.note = "no closed-form case";
      return result_;
    }
    Joints<double> q = q_;
    Points p{};
    for (int n = 0; n < nfull; ++n) p[full[n]] = branch_end(m_, d_, full[n], q[full[n]]);
    if (nfull == 3) {
      add_mode(p, q, 1.0);
    } else if (nfull == 2) {
      solve_third(full[0], full[1], partial[0], p, q, 1.0);
    } else {
      // 3-2-x: j is the branch with two sensed joints (the first one if both have two).
      const int i = full[0];
      int j = partial[0], k = partial[1];
      if (sensed_count(s_, j) < sensed_count(s_, k)) std::swap(j, k);
      const int u = unsensed_joints(s_, j)[0];
      std::vector<double> roots, conds;
      const double e_ij = edge_length(m_, i, j);
      root_1d(j, u, q[j], Sphere{p[i], e_ij}, roots, conds);
      for (std::size_t r = 0; r < roots.size(); ++r) {
        Joints<double> qr = q;
        qr[j][u] = roots[r];
        Points pr = p;
        pr[j] = branch_end(m_, d_, j, qr[j]);
        solve_third(i, j, k, pr, qr, conds[r]);
      }
    }
    check_separation();
    return result_;
  }

 private:
  void flag(const std::string& why) {
    if (result_.well_separated) result_.note = why;
    result_.well_separated = false;
  }

  void add_mode(const Points& p, const Joints<double>& q, double cond) {
    // Self-check: a mode is a rigid assembly of the branch ends of q.
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3;
      if ((branch_end(m_, d_, a, q[a]) - p[a]).norm() > 1e-9 ||
          std::abs((p[a] - p[b]).norm() - edge_length(m_, a, b)) > 1e-5) {
        flag("scan self-check failed");
        return;
      }
    }
    ScanMode md;
    md.p = p;
    md.q = q;
    md.pose = platform_from_points(d_, p);
    md.conditioning = cond;
    for (const ScanMode& o : result_.modes) {
      double dist = 0;
      for (int b = 0; b < 3; ++b) dist = std::max(dist, (o.p[b] - p[b]).norm());
      if (dist < 1e-7) return;  // duplicate
    }
    if (cond < opt_.min_conditioning) flag("ill-conditioned root");
    result_.modes.push_back(md);
  }

  void check_separation() {
    for (std::size_t a = 0; a < result_.modes.size(); ++a)
      for (std::size_t b = a + 1; b < result_.modes.size(); ++b) {
        double dist = 0;
        for (int i = 0; i < 3; ++i) dist = std::max(dist, (result_.modes[a].p[i] - result_.modes[b].p[i]).norm());
        if (dist < opt_.min_separation) flag("two modes close together");
      }
  }

  /// Roots of |p_branch(x) - c|^2 - r^2 over the unsensed joint u of `branch` (bisection
  /// on sign changes), with the normalised derivative |d|p - c|/du| / |dp/du| of each.
  /// A local minimum of the edge error below near_miss without a sign change is a
  /// near-tangency and clears well_separated; with `other` (3-3-2), only if the other
  /// edge condition is also nearly met there.
  struct Sphere {
    Vec3 c;
    double r;
    double miss(const Vec3& x) const { return (x - c).norm() - r; }
  };
  void root_1d(int branch, int u, const Vec3& q0, const Sphere& sp, std::vector<double>& roots,
               std::vector<double>& conds, const Sphere* other = nullptr) {
    const Range r = joint_range(m_.branches[branch].joints[u], opt_);
    const int n = opt_.samples;
    const int count = r.periodic ? n : n + 1;
    std::vector<double> xs(count), fs(count), ms(count);
    Vec3 q = q0;
    auto eval = [&](double x) {
      Vec3 qq = q0;
      qq[u] = x;
      const Vec3 p = branch_end(m_, d_, branch, qq);
      return (p - sp.c).squaredNorm() - sp.r * sp.r;
    };
    for (int s = 0; s < count; ++s) {
      xs[s] = r.lo + (r.hi - r.lo) * s / n;
      q[u] = xs[s];
      const Vec3 p = branch_end(m_, d_, branch, q);
      fs[s] = (p - sp.c).squaredNorm() - sp.r * sp.r;
      ms[s] = std::abs(sp.miss(p));
      if (other) ms[s] = std::max(ms[s], std::abs(other->miss(p)));
    }
    for (int s = 0; s < n; ++s) {
      const int t = (s + 1) % count;
      double a = xs[s], b = r.periodic && t == 0 ? r.hi : xs[t];
      double fa = fs[s];
      const double fb = fs[t];
      if (fa == 0) {
        push_root(branch, u, q0, a, sp, r, roots, conds);
        continue;
      }
      if ((fa < 0) != (fb < 0) && fb != 0) {
        for (int it = 0; it < 200 && b - a > 1e-15 * std::max(1.0, std::abs(a)); ++it) {
          const double c = 0.5 * (a + b), fc = eval(c);
          if (fc == 0) {
            a = b = c;
            break;
          }
          if ((fc < 0) == (fa < 0)) {
            a = c;
            fa = fc;
          } else {
            b = c;
          }
        }
        push_root(branch, u, q0, 0.5 * (a + b), sp, r, roots, conds);
      } else {
        // A local minimum of |f| without a sign change: a near-tangency if it nearly touches.
        const int prev = r.periodic ? (s - 1 + count) % count : s - 1;
        if (prev >= 0 && (r.periodic || t != 0) && (fs[prev] < 0) == (fa < 0) && (fb < 0) == (fa < 0) &&
            std::abs(fa) <= std::abs(fs[prev]) && std::abs(fa) <= std::abs(fb) && ms[s] < opt_.near_miss)
          flag("near-tangent 1-D minimum");
      }
    }
  }

  void push_root(int branch, int u, const Vec3& q0, double x, const Sphere& sp, const Range& r,
                 std::vector<double>& roots, std::vector<double>& conds) {
    double lim = 0;
    if (!normalise_root(r, x, lim)) return;
    if (lim < opt_.limit_margin) flag("root near a joint limit");
    for (double y : roots)
      if (std::abs(r.periodic ? wrap_angle(y - x) : y - x) < 1e-9) return;
    Vec3 q = q0;
    q[u] = x;
    Vec3 p;
    const Mat3 J = branch_jacobian(m_, d_, branch, q, &p);
    const double dp = J.col(u).norm();
    roots.push_back(x);
    conds.push_back(dp > 1e-12 ? std::abs(J.col(u).dot((p - sp.c).normalized())) / dp : 0.0);
  }

  /// p_i, p_j known; the modes of branch k (one or two unsensed joints).
  void solve_third(int i, int j, int k, const Points& p, const Joints<double>& q, double cond_in) {
    const std::vector<int> u = unsensed_joints(s_, k);
    const double e_ik = edge_length(m_, i, k), e_jk = edge_length(m_, j, k);
    // Rigidity of the known pair.
    if (std::abs((p[i] - p[j]).norm() - edge_length(m_, i, j)) > 1e-6) return;
    if (u.empty()) {
      Points pk = p;
      pk[k] = branch_end(m_, d_, k, q[k]);
      if (std::abs((pk[k] - p[i]).norm() - e_ik) < 1e-7 && std::abs((pk[k] - p[j]).norm() - e_jk) < 1e-7)
        add_mode(pk, q, cond_in);
      return;
    }
    if (u.size() == 1) {
      // Roots of either edge condition, kept where the other holds too (so that a root
      // tangential to one sphere is still found from the other).
      const Sphere si{p[i], e_ik}, sj{p[j], e_jk};
      std::vector<double> roots, conds;
      root_1d(k, u[0], q[k], si, roots, conds, &sj);
      root_1d(k, u[0], q[k], sj, roots, conds, &si);
      std::vector<double> kept;
      const Range r = joint_range(m_.branches[k].joints[u[0]], opt_);
      for (std::size_t n = 0; n < roots.size(); ++n) {
        bool dup = false;
        for (double y : kept) dup = dup || std::abs(r.periodic ? wrap_angle(y - roots[n]) : y - roots[n]) < 1e-6;
        if (dup) continue;
        Joints<double> qr = q;
        qr[k][u[0]] = roots[n];
        Points pr = p;
        pr[k] = branch_end(m_, d_, k, qr[k]);
        const double miss = std::max(std::abs(si.miss(pr[k])), std::abs(sj.miss(pr[k])));
        if (miss < opt_.accept_second_edge) {
          kept.push_back(roots[n]);
          // Transversality of the locus to C_ij: the tangent must not lie in both spheres'
          // tangent planes.
          const Mat3 J = branch_jacobian(m_, d_, k, qr[k]);
          const Vec3 t = J.col(u[0]).normalized();
          const double c =
              std::max(std::abs(t.dot((pr[k] - p[i]).normalized())), std::abs(t.dot((pr[k] - p[j]).normalized())));
          add_mode(pr, qr, std::min(cond_in, c));
        } else if (miss < opt_.near_miss) {
          flag("near miss of the second edge");
        }
      }
      return;
    }
    solve_2d(i, j, k, u[0], u[1], p, q, e_ik, e_jk, cond_in);
  }

  /// Two unsensed joints a < b of branch k.
  void solve_2d(int i, int j, int k, int a, int b, const Points& p, const Joints<double>& q, double e_ik, double e_jk,
                double cond_in) {
    const Range ra = joint_range(m_.branches[k].joints[a], opt_);
    const Range rb = joint_range(m_.branches[k].joints[b], opt_);
    const int n = opt_.grid;
    const int na = ra.periodic ? n : n + 1, nb = rb.periodic ? n : n + 1;
    std::vector<double> xa(na), xb(nb);
    for (int s = 0; s < na; ++s) xa[s] = ra.lo + (ra.hi - ra.lo) * s / n;
    for (int s = 0; s < nb; ++s) xb[s] = rb.lo + (rb.hi - rb.lo) * s / n;

    // p(x_a, x_b) = A(x_a) * W(x_b): A the frame after joint a, W the end in that frame.
    Vec3 qk = q[k];
    std::vector<Transform<double>> A(na);
    std::vector<Vec3> W(nb);
    for (int s = 0; s < na; ++s) {
      qk[a] = xa[s];
      Transform<double> T = d_.T_0B[k];
      for (int jj = 0; jj <= a; ++jj) T = T * joint_transform(m_, d_, k, jj, qk[jj]);
      A[s] = T;
    }
    for (int s = 0; s < nb; ++s) {
      qk[b] = xb[s];
      Transform<double> T;
      for (int jj = a + 1; jj < 3; ++jj) T = T * joint_transform(m_, d_, k, jj, qk[jj]);
      W[s] = T * m_.branches[k].centre_3;
    }
    const Vec3 pi = p[i], pj = p[j];
    const double ei2 = e_ik * e_ik, ej2 = e_jk * e_jk;
    std::vector<float> F1(std::size_t(na) * nb), F2(std::size_t(na) * nb);
    double fmax = 0;
    for (int s = 0; s < na; ++s)
      for (int t = 0; t < nb; ++t) {
        const Vec3 x = A[s] * W[t];
        const double f1 = (x - pi).squaredNorm() - ei2, f2 = (x - pj).squaredNorm() - ej2;
        F1[std::size_t(s) * nb + t] = float(f1);
        F2[std::size_t(s) * nb + t] = float(f2);
        fmax = std::max(fmax, std::max(std::abs(f1), std::abs(f2)));
      }
    auto at = [&](const std::vector<float>& F, int s, int t) {
      return F[std::size_t(s % na) * nb + std::size_t(t % nb)];
    };
    const int ca = ra.periodic ? na : na - 1, cb = rb.periodic ? nb : nb - 1;
    std::vector<std::array<double, 2>> starts;
    for (int s = 0; s < ca; ++s)
      for (int t = 0; t < cb; ++t) {
        float lo1 = at(F1, s, t), hi1 = lo1, lo2 = at(F2, s, t), hi2 = lo2;
        for (int ds = 0; ds < 2; ++ds)
          for (int dt = 0; dt < 2; ++dt) {
            const float v1 = at(F1, s + ds, t + dt), v2 = at(F2, s + ds, t + dt);
            lo1 = std::min(lo1, v1);
            hi1 = std::max(hi1, v1);
            lo2 = std::min(lo2, v2);
            hi2 = std::max(hi2, v2);
          }
        bool candidate = lo1 <= 0 && hi1 >= 0 && lo2 <= 0 && hi2 >= 0;
        if (!candidate) {
          // A small local minimum of F1^2 + F2^2 over the 3x3 neighbourhood: a near-tangency
          // (or a root that the sign test missed).
          const double m0 = std::hypot(at(F1, s, t), at(F2, s, t));
          if (m0 < 2e-2 * fmax) {
            bool is_min = true;
            for (int ds = -1; ds <= 1 && is_min; ++ds)
              for (int dt = -1; dt <= 1 && is_min; ++dt) {
                const int ss = s + ds, tt = t + dt;
                if ((!ra.periodic && (ss < 0 || ss >= na)) || (!rb.periodic && (tt < 0 || tt >= nb))) continue;
                if (std::hypot(at(F1, ss + na, tt + nb), at(F2, ss + na, tt + nb)) < m0) is_min = false;
              }
            candidate = is_min;
          }
        }
        if (candidate) starts.push_back({xa[s] + 0.5 * (ra.hi - ra.lo) / n, xb[t] + 0.5 * (rb.hi - rb.lo) / n});
      }

    std::vector<std::array<double, 2>> found;
    for (const auto& st : starts) {
      Vec3 qq = q[k];
      qq[a] = st[0];
      qq[b] = st[1];
      double res = 0, cond = 0;
      newton_2d(k, a, b, pi, pj, ei2, ej2, qq, res, cond);
      if (res > opt_.near_miss) continue;
      if (res > opt_.accept) {
        flag("near-tangent 2-D minimum");
        continue;
      }
      double la = 0, lb = 0;
      double x0 = qq[a], x1 = qq[b];
      if (!normalise_root(ra, x0, la) || !normalise_root(rb, x1, lb)) {
        if (std::min(la, lb) < opt_.limit_margin) flag("root near a joint limit");
        continue;
      }
      if (std::min(la, lb) < opt_.limit_margin) flag("root near a joint limit");
      qq[a] = x0;
      qq[b] = x1;
      bool dup = false;
      for (const auto& f : found)
        dup = dup || (std::abs(ra.periodic ? wrap_angle(f[0] - x0) : f[0] - x0) < 1e-7 &&
                      std::abs(rb.periodic ? wrap_angle(f[1] - x1) : f[1] - x1) < 1e-7);
      if (dup) continue;
      found.push_back({x0, x1});
      Joints<double> qr = q;
      qr[k] = qq;
      Points pr = p;
      pr[k] = branch_end(m_, d_, k, qq);
      add_mode(pr, qr, std::min(cond_in, cond));
    }
  }

  /// Damped Newton on (|p - p_i|^2 - e_i^2, |p - p_j|^2 - e_j^2) = 0 over joints a, b.
  /// res: the larger edge-length error at the end; cond: the normalised determinant.
  void newton_2d(int k, int a, int b, const Vec3& pi, const Vec3& pj, double ei2, double ej2, Vec3& q, double& res,
                 double& cond) {
    auto eval = [&](const Vec3& qq, Eigen::Vector2d& F, Eigen::Matrix2d& J) {
      Vec3 p;
      const Mat3 Jp = branch_jacobian(m_, d_, k, qq, &p);
      F << (p - pi).squaredNorm() - ei2, (p - pj).squaredNorm() - ej2;
      J.row(0) << 2 * (p - pi).dot(Jp.col(a)), 2 * (p - pi).dot(Jp.col(b));
      J.row(1) << 2 * (p - pj).dot(Jp.col(a)), 2 * (p - pj).dot(Jp.col(b));
    };
    Eigen::Vector2d F;
    Eigen::Matrix2d J;
    eval(q, F, J);
    double lambda = 1e-6;
    for (int it = 0; it < 60 && F.norm() > 1e-15; ++it) {
      const Eigen::Matrix2d H = J.transpose() * J;
      const Eigen::Vector2d step =
          -(H + lambda * (H.diagonal().asDiagonal().toDenseMatrix() + 1e-12 * Eigen::Matrix2d::Identity()))
               .ldlt()
               .solve(J.transpose() * F);
      Vec3 qn = q;
      qn[a] += std::max(-0.3, std::min(0.3, step[0]));
      qn[b] += std::max(-0.3, std::min(0.3, step[1]));
      Eigen::Vector2d Fn;
      Eigen::Matrix2d Jn;
      eval(qn, Fn, Jn);
      if (Fn.norm() < F.norm()) {
        q = qn;
        F = Fn;
        J = Jn;
        lambda = std::max(1e-12, lambda * 0.1);
      } else {
        lambda *= 10;
        if (lambda > 1e10) break;
      }
    }
    Vec3 p = branch_end(m_, d_, k, q);
    res = std::max(std::abs((p - pi).norm() - std::sqrt(ei2)), std::abs((p - pj).norm() - std::sqrt(ej2)));
    const double n0 = J.row(0).norm(), n1 = J.row(1).norm();
    cond = n0 > 1e-12 && n1 > 1e-12 ? std::abs(J.determinant()) / (n0 * n1) : 0.0;
    // Also singular if the branch's own motion in the two joints is degenerate.
    const Mat3 Jp = branch_jacobian(m_, d_, k, q);
    const double na = Jp.col(a).norm(), nb = Jp.col(b).norm();
    const double branch_cond = na > 1e-12 && nb > 1e-12 ? Jp.col(a).cross(Jp.col(b)).norm() / (na * nb) : 0.0;
    cond = std::min(cond, branch_cond);
  }

  const Model<double>& m_;
  const Data<double>& d_;
  const Joints<double>& q_;
  const Sensed& s_;
  ScanOptions opt_;
  ScanResult result_;
};

}  // namespace detail

/// All assembly modes of the sensing case by dense scan (see the file comment). Only the
/// sensed entries of q are read.
inline ScanResult scan_fdp(const Model<double>& m, const Data<double>& d, const Joints<double>& q, const Sensed& s,
                           const ScanOptions& opt = {}) {
  return detail::Scanner(m, d, q, s, opt).run();
}

/// Conditioning of the true assembly of an exact configuration: the smallest singular value
/// of the Jacobian of the three platform edge lengths with respect to the unsensed joints,
/// each column divided by the speed |dp/du| of its branch end (unit-free, <= sqrt(2)).
/// Small: the mode is (nearly) tangential, so noise moves it far or makes it vanish.
/// 1 for 3-3-3.
inline double assembly_conditioning(const Model<double>& m, const Data<double>& d, const Joints<double>& q,
                                    const Sensed& s) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 0);
  Points p;
  std::array<Mat3, 3> Jb;
  for (int i = 0; i < 3; ++i) Jb[i] = branch_jacobian(m, d, i, q[i], &p[i]);
  const int ea[3] = {1, 0, 0}, eb[3] = {2, 2, 1};  // edge k joins ea[k], eb[k]
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (s[i][j]) continue;
      const double speed = Jb[i].col(j).norm();
      Vec3 col = Vec3::Zero();
      for (int k = 0; k < 3; ++k) {
        const int a = ea[k], b = eb[k];
        if (a != i && b != i) continue;
        const Vec3 u = (p[a] - p[b]).normalized();
        col[k] = (a == i ? 1.0 : -1.0) * u.dot(Jb[i].col(j));
      }
      J.conservativeResize(3, J.cols() + 1);
      J.col(J.cols() - 1) = speed > 1e-12 ? Vec3(col / speed) : Vec3::Zero();
    }
  if (J.cols() == 0) return 1.0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

}  // namespace test
}  // namespace parakin
