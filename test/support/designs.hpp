// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Seeded generators for the FDP property tests: random designs with a configuration that is
/// assembled by construction, random configurations of a fixed model (example, RSI) by a
/// local numeric inverse, and every sensing pattern that has a closed-form FDP.
///
/// Independent of kinematics/fdp.hpp and kinematics/inverse.hpp on purpose: only forward
/// kinematics (branch_frames, branch_end, platform_from_points) is used, so that these
/// generators can check those solvers. Not real-time code: it allocates freely.

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/solution.hpp"

namespace parakin {
namespace test {

using Vec3 = Vector3<double>;
using Mat3 = Matrix3<double>;
using Points = std::array<Vec3, 3>;

constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle to [-pi, pi).
inline double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

/// An assembled configuration: the platform pose, every joint value and the branch ends.
struct Configuration {
  Pose<double> T_0P;
  Joints<double> q{};
  Points p{};
};

inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// A uniformly distributed rotation (normalised Gaussian quaternion).
inline Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix();
}

/// Branch ends of all three branches at joint values q.
inline Points branch_ends(const Model<double>& m, const Data<double>& d, const Joints<double>& q) {
  return {branch_end(m, d, 0, q[0]), branch_end(m, d, 1, q[1]), branch_end(m, d, 2, q[2])};
}

/// d p_i / d q of branch i (columns = joints), from the joint axes: z_j x (p - o_j) for a
/// revolute joint, z_j for a prismatic one.
inline Mat3 branch_jacobian(const Model<double>& m, const Data<double>& d, int i, const Vec3& q,
                            Vec3* p_out = nullptr) {
  std::array<Transform<double>, 4> f;
  branch_frames(m, d, i, q, f);
  const Vec3 p = f[3] * m.branches[i].centre_3;
  Mat3 J;
  for (int j = 0; j < 3; ++j) {
    const Vec3 z = f[j].R.col(2);
    J.col(j) = m.branches[i].joints[j].type == JointType::revolute ? Vec3(z.cross(p - f[j].p)) : z;
  }
  if (p_out) *p_out = p;
  return J;
}

// ---------------------------------------------------------------------------------------
// Sensing patterns

/// `1&3-0-0` notation of the thesis (Table 2.7): the unsensed joints of each branch,
/// 1-based, '0' for a fully sensed branch.
inline std::string unsensed_name(const Sensed& s) {
  std::string out;
  for (int i = 0; i < 3; ++i) {
    if (i) out += '-';
    std::string b;
    for (int j = 0; j < 3; ++j) {
      if (s[i][j]) continue;
      if (!b.empty()) b += '&';
      b += char('1' + j);
    }
    out += b.empty() ? "0" : b;
  }
  return out;
}

/// Inverse of unsensed_name: "1&3-0-0" -> branch 0 with joints 0 and 2 unsensed.
inline Sensed sensed_from_name(const std::string& name) {
  Sensed s = all_sensed();
  int i = 0;
  for (char c : name) {
    if (c == '-') {
      ++i;
    } else if (c >= '1' && c <= '3') {
      s[i][c - '1'] = false;
    }
  }
  return s;
}

/// All 512 sensing patterns.
inline std::vector<Sensed> all_patterns() {
  std::vector<Sensed> out;
  for (int bits = 0; bits < 512; ++bits) {
    Sensed s{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s[i][j] = (bits >> (3 * i + j)) & 1;
    out.push_back(s);
  }
  return out;
}

/// Every pattern with a closed-form FDP: >= 6 sensed joints, every branch sensed at least
/// once, at least one fully sensed branch (so not 2-2-2). There are 100: 1 of 3-3-3, 9 of
/// 3-3-2, 9 of 3-3-1, 27 of 3-2-2 and 54 of 3-2-1.
inline std::vector<Sensed> closed_form_patterns() {
  std::vector<Sensed> out;
  for (const Sensed& s : all_patterns()) {
    const SensingCase c = sensing_case(s);
    if (c != SensingCase::invalid && c != SensingCase::s222) out.push_back(s);
  }
  return out;
}

/// The unsensed joints of a branch, in order.
inline std::vector<int> unsensed_joints(const Sensed& s, int branch) {
  std::vector<int> u;
  for (int j = 0; j < 3; ++j)
    if (!s[branch][j]) u.push_back(j);
  return u;
}

// ---------------------------------------------------------------------------------------
// Random designs

/// Options of random_design_sample.
struct DesignOptions {
  /// Joint types per branch, e.g. "RPR"; empty = random among the allowed layouts.
  std::array<std::string, 3> types{};
  /// Per joint: chance that the next axis is made special (intersecting, parallel or
  /// perpendicular), so that the sphere / ring / plane / right-cylinder loci are exercised.
  double special_probability = 0.3;
  /// Per joint: chance of Hayati parameters (d = 0, near-parallel alpha, beta != 0).
  double hayati_probability = 0.25;
  /// Give revolute joints limits too: a random window of 2 to 5 rad anywhere in
  /// [-pi - 2.5, pi + 2.5] (so some windows straddle +-pi).
  bool revolute_limits = false;
};

/// A random design and an assembled configuration of it.
struct DesignSample {
  Model<double> model;
  Configuration config;
};

namespace detail {

inline std::string random_layout(std::mt19937& rng) {
  static const char* const layouts[] = {"RRR", "RRR", "RRR", "RPR", "PRR", "RRP", "RRP", "PRP", "RPP", "PPR"};
  return layouts[std::uniform_int_distribution<int>(0, 9)(rng)];
}

/// Smallest sine of the angle between two prismatic axes of branch i over a few joint values.
inline double min_prismatic_sine(const Model<double>& m, const Data<double>& d, int i, std::mt19937& rng) {
  const Branch<double>& b = m.branches[i];
  double worst = 1.0;
  for (int trial = 0; trial < 64; ++trial) {
    Vec3 q;
    for (int j = 0; j < 3; ++j) q[j] = uniform(rng, -kPi, kPi);
    std::array<Transform<double>, 4> f;
    branch_frames(m, d, i, q, f);
    for (int j = 0; j < 3; ++j)
      for (int k = j + 1; k < 3; ++k)
        if (b.joints[j].type == JointType::prismatic && b.joints[k].type == JointType::prismatic)
          worst = std::min(worst, f[j].R.col(2).cross(f[k].R.col(2)).norm());
  }
  return worst;
}

/// Places branch i's base so that its end at joint values q lands on target (F0): picks
/// alpha_b, then phi, r_b, z_b of T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b).
inline void place_base(Branch<double>& b, const Vec3& p_B, const Vec3& target, std::mt19937& rng) {
  const double rho = target.head<2>().norm();
  for (int attempt = 0; attempt < 200; ++attempt) {
    const double alpha_b = uniform(rng, -kPi, kPi);
    const Vec3 w = rot_x(alpha_b) * p_B;
    // The y component of Rz(-phi) target must equal w_y: rho sin(tau - phi) = w_y.
    if (rho < 1e-3 || std::abs(w.y()) > 0.95 * rho) continue;
    const double tau = std::atan2(target.y(), target.x());
    const double s = std::asin(w.y() / rho);
    const double phi = wrap_angle(std::bernoulli_distribution(0.5)(rng) ? tau - s : tau - kPi + s);
    const Vec3 t = rot_z(-phi) * target;
    b.base = {phi, w.x() - t.x(), t.z() - w.z(), alpha_b};
    return;
  }
  // Fallback: alpha_b so that w_y = 0 (always possible), phi along the target.
  const double alpha_b = std::atan2(p_B.y(), p_B.z());
  const Vec3 w = rot_x(alpha_b) * p_B;
  const double phi = std::atan2(target.y(), target.x());
  const Vec3 t = rot_z(-phi) * target;
  b.base = {phi, w.x() - t.x(), t.z() - w.z(), alpha_b};
}

}  // namespace detail

/// A random three-branch design with random joint types and DH/Hayati parameters, and an
/// assembled configuration: random joint values, a random platform pose, and each branch
/// base placed so that its end lands on T_0P * attachment_P. Revolute joints are unlimited
/// (unless opt.revolute_limits); prismatic joints get finite limits [lo, lo + w] with lo in
/// [-3, 0.5] and w in [1.5, 4]. Joint values lie in the middle 70% of their limits. Two
/// prismatic joints of a branch are kept at least 25 degrees from parallel.
inline DesignSample random_design_sample(std::mt19937& rng, const DesignOptions& opt = {}) {
  DesignSample out;
  Model<double>& m = out.model;
  m.name = "random";
  m.unit = LengthUnit::inch;

  // Platform: a well-shaped triangle (edges >= 1.5, angles >= 25 degrees).
  std::array<Vec3, 3> a;
  for (;;) {
    for (auto& x : a) x = Vec3(uniform(rng, -2, 2), uniform(rng, -2, 2), uniform(rng, -1, 1));
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const Vec3 u = a[(i + 1) % 3] - a[i], v = a[(i + 2) % 3] - a[i];
      if (u.norm() < 1.5 || v.norm() < 1.5)
        ok = false;
      else if (u.cross(v).norm() / (u.norm() * v.norm()) < std::sin(25 * kPi / 180))
        ok = false;
    }
    if (ok) break;
  }
  out.config.T_0P.R = random_rotation(rng);
  out.config.T_0P.p = Vec3(uniform(rng, -2, 2), uniform(rng, -2, 2), uniform(rng, -2, 2));

  for (int i = 0; i < 3; ++i) {
    for (int attempt = 0;; ++attempt) {
      const std::string layout = opt.types[i].empty() ? detail::random_layout(rng) : opt.types[i];
      Branch<double>& b = m.branches[i];
      b = Branch<double>{};
      b.name = std::string(1, char('A' + i));
      b.attachment_P = a[i];
      for (int j = 0; j < 3; ++j) {
        Joint<double>& jt = b.joints[j];
        jt.type = layout[j] == 'P' ? JointType::prismatic : JointType::revolute;
        jt.theta = uniform(rng, -kPi, kPi);
        jt.d = uniform(rng, -1, 1);
        jt.a = uniform(rng, 0.3, 2.5);
        jt.alpha = uniform(rng, -kPi, kPi);
        jt.beta = 0;
        if (std::bernoulli_distribution(opt.hayati_probability)(rng)) {
          jt.d = 0;
          jt.alpha = uniform(rng, -0.3, 0.3);
          jt.beta = uniform(rng, -0.3, 0.3);
        }
        const bool next_prismatic = j < 2 && layout[j + 1] == 'P';
        if (j < 2 && std::bernoulli_distribution(opt.special_probability)(rng)) {
          switch (std::uniform_int_distribution<int>(0, 2)(rng)) {
            case 0:
              jt.a = 0;
              break;  // axis j+1 meets axis j
            case 1:   // axis j+1 parallel to axis j (never two prismatic)
              if (!(jt.type == JointType::prismatic && next_prismatic)) jt.alpha = jt.beta = 0;
              break;
            default:
              jt.alpha = std::bernoulli_distribution(0.5)(rng) ? kPi / 2 : -kPi / 2;
              jt.beta = 0;
          }
        }
        if (jt.type == JointType::prismatic) {
          jt.lower = uniform(rng, -3.0, 0.5);
          jt.upper = jt.lower + uniform(rng, 1.5, 4.0);
        } else if (opt.revolute_limits) {
          const double c = uniform(rng, -kPi, kPi), h = uniform(rng, 1.0, 2.5);
          jt.lower = c - h;
          jt.upper = c + h;
        }
      }
      const Vec3 dir = random_rotation(rng).col(0);
      b.centre_3 = dir * uniform(rng, 0.8, 3.0);
      b.base = {0, 0, 0, 0};

      // Branch i alone, base at the origin (the other branches may not be built yet).
      Model<double> tmp = m;
      const Data<double> d(tmp);
      if (detail::min_prismatic_sine(tmp, d, i, rng) < std::sin(25 * kPi / 180)) continue;

      Vec3 q;
      for (int j = 0; j < 3; ++j) {
        const Joint<double>& jt = b.joints[j];
        const double w = jt.upper - jt.lower;
        q[j] = std::isfinite(w) ? uniform(rng, jt.lower + 0.15 * w, jt.upper - 0.15 * w) : uniform(rng, -kPi, kPi);
      }
      // Branch end in the base frame with zero base translation and rotation.
      const Vec3 p_B = branch_end(tmp, d, i, q);
      // Keep the branch away from a singular configuration (rank-deficient Jacobian).
      const Mat3 J = branch_jacobian(tmp, d, i, q);
      const double det =
          std::abs(J.determinant()) / std::max(1e-12, J.col(0).norm() * J.col(1).norm() * J.col(2).norm());
      if (det < 0.05 && attempt < 50) continue;
      detail::place_base(b, p_B, out.config.T_0P * a[i], rng);
      out.config.q[i] = q;
      break;
    }
  }
  const Data<double> d(m);
  out.config.p = branch_ends(m, d, out.config.q);
  return out;
}

// ---------------------------------------------------------------------------------------
// Numeric branch inverse (local, Levenberg-Marquardt on branch_end), for fixed models.

/// Distance between two joint vectors of branch i, revolute differences wrapped.
inline double joint_distance(const Branch<double>& b, const Vec3& x, const Vec3& y) {
  double s = 0;
  for (int j = 0; j < 3; ++j) {
    const double dq = b.joints[j].type == JointType::revolute ? wrap_angle(x[j] - y[j]) : x[j] - y[j];
    s += dq * dq;
  }
  return std::sqrt(s);
}

/// Brings q into the joint limits by whole turns of its revolute joints if possible; false
/// if some joint is outside its limits whatever the turn.
inline bool fit_limits(const Branch<double>& b, Vec3& q, double tol = 1e-9) {
  for (int j = 0; j < 3; ++j) {
    const Joint<double>& jt = b.joints[j];
    if (jt.type == JointType::revolute) {
      q[j] = wrap_angle(q[j]);
      for (double k : {0.0, 2 * kPi, -2 * kPi})
        if (jt.within_limits(q[j] + k, tol)) {
          q[j] += k;
          break;
        }
    }
    if (!jt.within_limits(q[j], tol)) return false;
  }
  return true;
}

/// All joint solutions of branch i reaching p_0 (F0) found by Levenberg-Marquardt from a
/// grid of starts; revolute values wrapped to [-pi, pi) (or moved into the limits).
inline std::vector<Vec3> numeric_branch_inverse(const Model<double>& m, const Data<double>& d, int i, const Vec3& p_0,
                                                bool apply_limits) {
  const Branch<double>& b = m.branches[i];
  std::vector<Vec3> sols;
  const double grid[3] = {-2.0, 0.0, 2.0};
  for (int s = 0; s < 27; ++s) {
    Vec3 q;
    const int idx[3] = {s % 3, (s / 3) % 3, s / 9};
    for (int j = 0; j < 3; ++j) {
      const Joint<double>& jt = b.joints[j];
      if (std::isfinite(jt.lower) && std::isfinite(jt.upper)) {
        q[j] = jt.lower + (jt.upper - jt.lower) * (idx[j] + 0.5) / 3.0;
      } else {
        q[j] = grid[idx[j]] + 0.1 * j;
      }
    }
    double lambda = 1e-3;
    Vec3 p;
    Mat3 J = branch_jacobian(m, d, i, q, &p);
    Vec3 r = p - p_0;
    for (int it = 0; it < 100 && r.norm() > 1e-13; ++it) {
      const Mat3 A = J.transpose() * J + lambda * Mat3::Identity();
      const Vec3 dq = -A.ldlt().solve(J.transpose() * r);
      const Vec3 q_new = q + dq;
      Vec3 p_new;
      const Mat3 J_new = branch_jacobian(m, d, i, q_new, &p_new);
      if ((p_new - p_0).norm() < r.norm()) {
        q = q_new;
        J = J_new;
        r = p_new - p_0;
        lambda = std::max(1e-12, lambda * 0.1);
      } else {
        lambda *= 10;
        if (lambda > 1e8) break;
      }
    }
    if (r.norm() > 1e-11) continue;
    for (int j = 0; j < 3; ++j)
      if (b.joints[j].type == JointType::revolute) q[j] = wrap_angle(q[j]);
    if (apply_limits && !fit_limits(b, q)) continue;
    bool dup = false;
    for (const Vec3& x : sols) dup = dup || joint_distance(b, x, q) < 1e-6;
    if (!dup) sols.push_back(q);
  }
  return sols;
}

/// A box of platform poses: position centre +- half width, rpy centre +- half width
/// (rpy = (phi_z, theta_y, psi_x), R = Rz Ry Rx).
struct PoseBox {
  Vec3 position{0, 0, 0};
  Vec3 position_half_width{1, 1, 1};
  Vec3 rpy{0, 0, 0};
  Vec3 rpy_half_width{0.5, 0.5, 0.5};
};

/// Pose boxes in the workspaces of the built-in models.
inline PoseBox example_box() { return {Vec3(0, 0, -1.5), Vec3(1.5, 1.5, 1.5), Vec3(0, 0, 0), Vec3(0.8, 0.8, 0.8)}; }
inline PoseBox rsi_box() { return {Vec3(0, 0, -2.666), Vec3(1.5, 1.5, 1.5), Vec3(0, 0, 0), Vec3(0.7, 0.7, 0.7)}; }

/// A random configuration of a fixed model: a pose drawn from the box, and for each branch
/// one of its inverse solutions (chosen at random; inside the joint limits if the model has
/// any). Redraws the pose until every branch reaches; false after max_tries.
inline bool random_configuration(const Model<double>& m, const Data<double>& d, const PoseBox& box, std::mt19937& rng,
                                 Configuration& out, int max_tries = 1000) {
  for (int t = 0; t < max_tries; ++t) {
    Vec3 rpy, pos;
    for (int k = 0; k < 3; ++k) {
      rpy[k] = box.rpy[k] + uniform(rng, -box.rpy_half_width[k], box.rpy_half_width[k]);
      pos[k] = box.position[k] + uniform(rng, -box.position_half_width[k], box.position_half_width[k]);
    }
    out.T_0P.R = rotation_from_rpy(rpy);
    out.T_0P.p = pos;
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      const Vec3 target = out.T_0P * m.branches[i].attachment_P;
      const std::vector<Vec3> sols = numeric_branch_inverse(m, d, i, target, true);
      if (sols.empty()) {
        ok = false;
      } else {
        out.q[i] = sols[std::uniform_int_distribution<std::size_t>(0, sols.size() - 1)(rng)];
      }
    }
    if (!ok) continue;
    out.p = branch_ends(m, d, out.q);
    return true;
  }
  return false;
}

/// The joints of the thesis test vector (hand-controller.md section 1) and its pose.
inline Joints<double> thesis_test_joints() {
  return {Vec3(1.473550925, -2.203317106, 1.813900369), Vec3(1.365411446, -2.159415481, 1.601548489),
          Vec3(1.512361271, -2.431260684, 1.638358332)};
}
inline Pose<double> thesis_test_pose() {
  Pose<double> T;
  T.R = rotation_from_rpy(Vec3(-0.3, 0.1, 0.2));
  T.p = Vec3(0.5, -0.1, 0.3);
  return T;
}

}  // namespace test
}  // namespace parakin
