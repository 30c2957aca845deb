// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Seeded generators of 3-4 (four-branch) designs for the tests: random designs with an
/// assembled configuration, and designs built from given loci through given branch ends
/// (curve_designs.hpp). Not real-time code.

#include <random>
#include <stdexcept>

#include "curve_designs.hpp"
#include "designs.hpp"
#include "parakin/model/four_branch.hpp"

namespace parakin {
namespace test {

struct FourSample {
  FourBranchModel<double> model;
  FourJoints<double> q;
  std::array<Vec3, 4> p;
};

/// A random 3-4 design: a random three-branch design gives branches 0, 2, 3; branch 1 is
/// another random branch whose base is placed so that its end meets branch 0's.
inline FourSample random_four(std::mt19937& rng, const DesignOptions& opt0 = {}, const DesignOptions& opt1 = {}) {
  const DesignSample a = random_design_sample(rng, opt0);
  DesignSample b = random_design_sample(rng, opt1);
  FourSample s;
  s.model.name = "random 3-4";
  s.model.branches = {a.model.branches[0], b.model.branches[0], a.model.branches[1], a.model.branches[2]};
  Branch<double>& extra = s.model.branches[1];
  extra.name = "D";
  extra.attachment_P = a.model.branches[0].attachment_P;
  Model<double> tmp = b.model;
  tmp.branches[0].base = {0, 0, 0, 0};
  const Data<double> d(tmp);
  test::detail::place_base(extra, branch_end(tmp, d, 0, b.config.q[0]), a.config.p[0], rng);
  s.q = {a.config.q[0], b.config.q[0], a.config.q[1], a.config.q[2]};
  const FourBranchData<double> fd(s.model);
  s.p = branch_ends(s.model, fd, s.q);
  return s;
}

/// Largest distance between corresponding branch ends.
inline double distance4(const std::array<Vec3, 4>& a, const std::array<Vec3, 4>& b) {
  double d = 0;
  for (int i = 0; i < 4; ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

/// The locus through p about the axis through o along n (revolute), or the line through p
/// along n (prismatic).
inline CurveSpec locus_through(const Vec3& p, const Vec3& o, const Vec3& n, bool revolute) {
  const Vec3 u = n.normalized();
  if (!revolute) return {false, p, u, 0};
  const Vec3 c = o + u * u.dot(p - o);
  return {true, c, u, (p - c).norm()};
}

/// A 3-4 design whose branch ends trace `spec` (branch order) through the truth p_01, p_2,
/// p_3 (the unsensed joint is joint 1 of each branch, curve_designs.hpp).
/// Branch 1's joints 2 and 3 (links a2, a3, alpha2, alpha3 and values) default to branch 0's.
inline FourSample design_through(const std::array<CurveSpec, 4>& spec, const Vec3& p01, const Vec3& p2, const Vec3& p3,
                                 const std::array<double, 4>& links_1 = {1.2, 0.9, 0.6, -0.4},
                                 const Vec3& q_sensed_1 = Vec3(0, 0.7, -1.1)) {
  const Vec3 edge((p2 - p3).norm(), (p01 - p3).norm(), (p01 - p2).norm());
  const std::array<Vec3, 3> q_sensed{Vec3(0, 0.7, -1.1), Vec3(0, -0.4, 0.9), Vec3(0, 1.3, 0.2)};
  const std::array<std::array<double, 4>, 3> links{
      {{1.2, 0.9, 0.6, -0.4}, {0.8, 1.1, -0.9, 0.3}, {1.0, 0.7, 1.2, 0.5}}};
  Joints<double> q0, q1;
  const Model<double> m0 = model_from_curves({{{spec[0], spec[2], spec[3]}}, edge}, q_sensed, links, q0);
  const Model<double> m1 = model_from_curves({{{spec[1], spec[2], spec[3]}}, edge},
                                             {q_sensed_1, q_sensed[1], q_sensed[2]}, {links_1, links[1], links[2]}, q1);
  FourSample s;
  s.model.name = "constructed 3-4";
  s.model.branches = {m0.branches[0], m1.branches[0], m0.branches[1], m0.branches[2]};
  s.model.branches[1].name = "D";
  s.q = {q0[0], q1[0], q0[1], q0[2]};
  // The unsensed joint (joint 1) at the truth: the angle, or the offset, of the target.
  const FourBranchData<double> fd(s.model);
  const std::array<Vec3, 4> target{p01, p01, p2, p3};
  for (int i = 0; i < 4; ++i) {
    const auto end = [&](double x) {
      FourJoints<double> all = s.q;
      all[i][0] = x;
      return branch_ends(s.model, fd, all)[i];
    };
    if (spec[i].revolute) {
      const Vec3 u = end(0) - spec[i].point, v = end(kPi / 2) - spec[i].point, w = target[i] - spec[i].point;
      s.q[i][0] = std::atan2(w.dot(v), w.dot(u));
    } else {
      s.q[i][0] = spec[i].axis.dot(target[i] - end(0));
    }
  }
  s.p = branch_ends(s.model, fd, s.q);
  if (!(distance4(s.p, target) < 1e-12)) throw std::logic_error("design_through: a branch end misses its target");
  return s;
}

// Constructed designs (test_fdp_four.cpp checks their mode counts; joint 1 of each branch
// is the unsensed one, s.q the truth).

/// Symmetric about y = 0 (circle axes in the plane; lines of branches 2 and 3 normal to it
/// when `prismatic`).
inline FourSample mirror_design(bool prismatic) {
  const Vec3 p01(0.4, 0.9, 0.2), p2(2.3, 0.7, -0.3), p3(1.1, 1.1, 1.9);
  const Vec3 y = Vec3::UnitY();
  return design_through(
      {locus_through(p01, Vec3(0, 0, 0), Vec3(1, 0, 0.3), true),
       locus_through(p01, Vec3(0.5, 0, -1), Vec3(0.2, 0, 1), true),
       prismatic ? locus_through(p2, p2, y, false) : locus_through(p2, Vec3(2, 0, 0), Vec3(0.3, 0, 1), true),
       prismatic ? locus_through(p3, p3, y, false) : locus_through(p3, Vec3(1, 0, 2), Vec3(1, 0, -0.4), true)},
      p01, p2, p3);
}

/// Four modes with every unsensed joint prismatic, the bound of 4.2.2: the concurrent lines
/// meet once; p_2 on line L_2 has two places at its distance from p_01 (mirror images across
/// the plane through p_01 normal to L_2); p_3 lies in that plane, and L_3 along h x d_2 (h the
/// part of p_2 - p_01 normal to L_2) lies in the planes of both circles p_3 can trace about
/// the edge p_01 p_2, so it meets each twice.
inline FourSample prismatic_four_design() {
  const Vec3 p01(0.4, 0.9, 0.2), p2(2.3, 0.7, -0.3);
  const Vec3 d2 = Vec3(0.3, -0.2, 1).normalized();
  const Vec3 h = (p2 - p01) - d2 * d2.dot(p2 - p01);
  const Vec3 p3 = p01 + 1.7 * d2.cross(Vec3(1, 1, 0)).normalized();
  return design_through(
      {locus_through(p01, p01, Vec3(1, 0.2, 0.3), false), locus_through(p01, p01, Vec3(0.1, 1, -0.5), false),
       locus_through(p2, p2, d2, false), locus_through(p3, p3, h.cross(d2), false)},
      p01, p2, p3);
}

/// Eight modes, the bound of 4.2.1-4.2.3 for revolute concurrent unsensed joints: the
/// construction above with the symmetry plane y = 0 added. The concurrent circles (axes in
/// the plane) meet at p_01 and its mirror image; L_2 and L_3 lie in the plane, L_2 through
/// the foot f of p_01 and L_3 the plane's line through f normal to L_2, so both places of
/// p_01 see the four placements of prismatic_four_design.
inline FourSample revolute_eight_design() {
  const Vec3 p01(0.4, 0.9, 0.2), f(0.4, 0, 0.2);
  const Vec3 d2 = Vec3(1, 0, 0.4).normalized(), e = Vec3::UnitY().cross(d2);
  const Vec3 p2 = f + 2.0 * d2, p3 = f + 1.6 * e;
  return design_through({locus_through(p01, Vec3(0, 0, 0), Vec3(1, 0, 0.3), true),
                         locus_through(p01, Vec3(0.5, 0, -1), Vec3(0.2, 0, 1), true), locus_through(p2, p2, d2, false),
                         locus_through(p3, p3, e, false)},
                        p01, p2, p3);
}

// 3-3-1-1 sensing (7.2.1): branches 2 and 3 fully sensed fix p_2 and p_3, so p_01 is on the
// circle C about the line p_2 p_3; each concurrent branch, with only joint 3 sensed, puts
// its end on the surface S_c swept by its joint-2 circle turning about its joint-1 axis (a
// surface of revolution about that axis). The modes are the points of C on both surfaces.

/// 3-3-1-1 sensing: joint 3 of the concurrent branches, every joint of branches 2 and 3.
inline FourSensed sensing_3311() {
  return {{{false, false, true}, {false, false, true}, {true, true, true}, {true, true, true}}};
}

/// Two 3-3-1-1 modes: both joint-1 axes and p_2, p_3 in the plane y = 0, p_01 off it. A
/// surface of revolution is symmetric about every plane through its axis, and C about every
/// plane through p_2 p_3, so the mirror image of p_01 is on C, S_0 and S_1: a second mode.
inline FourSample mirror_3311_design() {
  const Vec3 p01(0.4, 0.9, 0.2), p2(2.3, 0, -0.3), p3(1.1, 0, 1.9);
  return design_through({locus_through(p01, Vec3(0, 0, 0), Vec3(1, 0, 0.3), true),
                         locus_through(p01, Vec3(0.5, 0, -1), Vec3(0.2, 0, 1), true),
                         locus_through(p2, Vec3(2, 1, 0), Vec3(0.3, 0.5, 1), true),
                         locus_through(p3, Vec3(1, -1, 2), Vec3(1, 0.2, -0.4), true)},
                        p01, p2, p3);
}

/// The profile (distance from the axis, height along it) of branch c's end about the joint-1
/// axis through `o` along unit `n`, with joint 2 at t (joint 3 as in s.q).
inline Eigen::Vector2d profile(const FourSample& s, const FourBranchData<double>& fd, int c, double t, const Vec3& o,
                               const Vec3& n) {
  FourJoints<double> q = s.q;
  q[c][1] = t;
  const Vec3 e = branch_ends(s.model, fd, q)[c] - o;
  const double h = n.dot(e);
  return {(e - h * n).norm(), h};
}

/// Four 3-3-1-1 modes, twice the bound of 7.2.1. The concurrent branches share their
/// joint-1 axis A (different links), so S_0 and S_1 are coaxial and meet in circles about A:
/// K_1 through p_01 and K_2 through another common point of their profiles. Both lie on one
/// sphere about the point O of A equidistant from the two profile points; p_2 and p_3 are
/// put on a line through O, which puts C on that sphere too, and its direction u is chosen
/// so that C cuts K_2 as well as K_1. C meets each K twice: four points on C, S_0 and S_1.
/// `u_out` (if given) receives u, `O_out` O.
inline FourSample coaxial_3311_design(Vec3* O_out = nullptr, Vec3* u_out = nullptr) {
  const Vec3 p01(0.4, 0.9, 0.2), o(0, 0, 0), n = Vec3(1, 0, 0.3).normalized();
  const std::array<CurveSpec, 4> spec0{locus_through(p01, o, n, true), locus_through(p01, o, n, true),
                                       locus_through(Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(0.3, 0.5, 1), true),
                                       locus_through(Vec3(1, 0, 2), Vec3(1, -1, 2), Vec3(1, 0.2, -0.4), true)};
  const std::array<double, 4> links_1{0.7, 1.4, -0.8, 0.9};
  const Vec3 q_sensed_1(0, -0.5, 1.3);
  // First with placeholder p_2, p_3 (the concurrent branches do not depend on them).
  FourSample s = design_through(spec0, p01, Vec3(2, 0, 0), Vec3(1, 0, 2), links_1, q_sensed_1);
  const FourBranchData<double> fd(s.model);
  // The other common point of the two profiles: polyline crossings, then Newton.
  const int N = 1440;
  std::vector<Eigen::Vector2d> a(N + 1), b(N + 1);
  for (int k = 0; k <= N; ++k) {
    a[k] = profile(s, fd, 0, 2 * kPi * k / N, o, n);
    b[k] = profile(s, fd, 1, 2 * kPi * k / N, o, n);
  }
  const Eigen::Vector2d truth = profile(s, fd, 0, s.q[0][1], o, n);
  Eigen::Vector2d other(0, 0);
  double best = 0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      Eigen::Matrix2d M;
      M << a[i + 1] - a[i], b[j] - b[j + 1];
      if (std::abs(M.determinant()) < 1e-14) continue;
      const Eigen::Vector2d st = M.inverse() * (b[j] - a[i]);
      if (st.minCoeff() < 0 || st.maxCoeff() > 1) continue;
      double t0 = 2 * kPi * (i + st[0]) / N, t1 = 2 * kPi * (j + st[1]) / N;
      for (int it = 0; it < 20; ++it) {
        const double dt = 1e-7;
        const Eigen::Vector2d F = profile(s, fd, 0, t0, o, n) - profile(s, fd, 1, t1, o, n);
        Eigen::Matrix2d J;
        J.col(0) = (profile(s, fd, 0, t0 + dt, o, n) - profile(s, fd, 0, t0 - dt, o, n)) / (2 * dt);
        J.col(1) = -(profile(s, fd, 1, t1 + dt, o, n) - profile(s, fd, 1, t1 - dt, o, n)) / (2 * dt);
        const Eigen::Vector2d step = J.fullPivLu().solve(F);
        t0 -= step[0];
        t1 -= step[1];
      }
      const Eigen::Vector2d x = profile(s, fd, 0, t0, o, n);
      const double d = (x - truth).norm(), dh = std::abs(x[1] - truth[1]);
      if (d > best && dh > 0.05 && (x - profile(s, fd, 1, t1, o, n)).norm() < 1e-12) best = d, other = x;
    }
  if (best == 0) throw std::logic_error("coaxial_3311_design: the profiles meet only at the truth");
  // O on A at equal distance from both circles.
  const double h_O = (other.squaredNorm() - truth.squaredNorm()) / (2 * (other[1] - truth[1]));
  const Vec3 O = o + h_O * n;
  const Vec3 w = (p01 - O).normalized();
  const double rho = (p01 - O).norm(), beta2 = std::acos((other[1] - h_O) / rho), beta1 = std::acos(w.dot(n));
  // u: C (angular radius alpha about u) cuts K_2 (beta2 about n) with the widest margin.
  Vec3 u_best = Vec3::UnitZ();
  double margin_best = -1;
  std::mt19937 rng(3311);
  for (int k = 0; k < 20000; ++k) {
    const Vec3 u = random_rotation(rng).col(0);
    const double alpha = std::acos(std::clamp(u.dot(w), -1.0, 1.0)), gamma = std::acos(std::clamp(u.dot(n), -1.0, 1.0));
    const double margin = std::min({gamma - std::abs(alpha - beta2), alpha + beta2 - gamma, alpha, kPi - alpha,
                                    2 * kPi - alpha - beta2 - gamma, gamma - std::abs(alpha - beta1),
                                    alpha + beta1 - gamma, 2 * kPi - alpha - beta1 - gamma});
    if (margin > margin_best) margin_best = margin, u_best = u;
  }
  const Vec3 p2 = O + 1.3 * u_best, p3 = O - 0.9 * u_best;
  std::array<CurveSpec, 4> spec = spec0;
  spec[2] = locus_through(p2, Vec3(2, 1, 0), Vec3(0.3, 0.5, 1), true);
  spec[3] = locus_through(p3, Vec3(1, -1, 2), Vec3(1, 0.2, -0.4), true);
  if (O_out) *O_out = O;
  if (u_out) *u_out = u_best;
  return design_through(spec, p01, p2, p3, links_1, q_sensed_1);
}

}  // namespace test
}  // namespace parakin
