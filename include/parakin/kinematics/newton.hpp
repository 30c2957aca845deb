// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Iterative forward displacement (thesis 1.3.1, 2.2.6): Gauss-Newton with Levenberg-Marquardt
/// damping over the unsensed main-arm joints, minimising the platform edge-length errors
///   e_k = |p_i - p_j| - data.edge[k]   (k the branch opposite the edge i-j),
/// from any sensing with at least six sensed joints and every branch sensed, 2-2-2 included.
/// It finds one assembly mode, the one the start leads to (a warm start from the previous
/// sample tracks the current mode); the closed forms of fdp.hpp find all of them. With one
/// unsensed joint (3-3-2) the same iteration runs on that joint alone, its branch end on
/// the joint's circle or line, without frame products.
///
/// Near a tangency of the loci (an uncertainty configuration for that sensing) two modes
/// lie close together and a start between them may reach either: the thesis's warning
/// about single-solution iteration. test/bench/RESULTS.md counts how often that happens.
///
/// Real-time safe: fixed-size Eigen only (no allocation), no exceptions, bounded work
/// (at most `max_iterations` 3x3 solves, each followed by one trial evaluation).
/// Templated on Scalar (double, float, ceres::Jet); decisions use value_of().

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/solution.hpp"

namespace parakin {

/// Options of newton_fdp. Lengths in the model's unit, joint steps in rad (revolute) or
/// the length unit (prismatic). Tolerances below the scalar's round-off floor (16 epsilon
/// times the largest platform edge for residuals, 4 epsilon (1 + |q|) for steps: ~9e-15 in
/// and ~1e-14 rad for double, ~5e-6 in and ~2e-6 rad for float) are raised to it.
struct NewtonOptions {
  int max_iterations = 20;        ///< 3x3 solves at most (accepted and rejected steps)
  double step_tolerance = 1e-12;  ///< converged when the full Gauss-Newton step max|dq| is below this
  /// Converged only if the RMS edge error is below this. Raise it to accept noisy redundant
  /// sensing (e.g. 3-3-3), whose least-squares fit keeps a residual.
  double residual_tolerance = 1e-6;
  double approximate_tolerance = 1e-9;  ///< FdpSolution::approximate when the residual is above this
  /// Stop, unconverged, once a step lowers e.e by less than a tenth while the RMS edge error
  /// stays above this: a least-squares fit that keeps a large residual converges slowly and
  /// will not come below it (a hypothesis the caller rejects anyway).
  double give_up_residual = std::numeric_limits<double>::infinity();
  /// Reject a solution whose solved joints are outside the joint limits (a revolute joint
  /// is first moved by +-2 pi into them when that suffices).
  bool apply_limits = true;
};

/// What an iteration did.
template <class Scalar>
struct NewtonSummary {
  Scalar residual{0};       ///< RMS edge error sqrt(sum e_k^2 / 3) at the returned joints
  RealOf<Scalar> step = 0;  ///< max |dq| of the last Gauss-Newton step computed (not applied)
  int iterations = 0;       ///< steps applied to q
  int unknowns = 0;         ///< unsensed joints solved for (0..3)
  /// The last full step was below the step tolerance, or no step could improve an
  /// assembly that is exact to round-off (near a tangency the step is round-off / sigma_min).
  bool step_converged = false;
};

namespace detail {

/// Keeps a parameter out of template argument deduction (std::type_identity, C++20).
template <class T>
struct NonDeduced {
  using type = T;
};

/// The unsensed joints, branch-major: unknown m is joint joint[m] of branch branch[m].
struct Unknowns {
  int n = 0;
  std::array<int, 9> branch{}, joint{};
  std::array<int, 3> per_branch{};
  std::array<int, 3> first{{3, 3, 3}};  ///< first unsensed joint of each branch (3: none)
};

inline Unknowns unknowns_of(const Sensed& sensed) {
  Unknowns u;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (sensed[i][j]) continue;
      u.branch[u.n] = i;
      u.joint[u.n] = j;
      if (u.first[i] == 3) u.first[i] = j;
      ++u.n;
      ++u.per_branch[i];
    }
  }
  return u;
}

/// Branch frames, branch-end points and edge errors at one joint vector.
template <class Scalar>
struct EdgeEval {
  std::array<std::array<Transform<Scalar>, 4>, 3> frames;
  std::array<Vector3<Scalar>, 3> p;
  Vector3<Scalar> e = Vector3<Scalar>::Zero();
  Scalar cost{0};  ///< e . e
};

/// The branches at the ends of edge k: (1, 2), (0, 2), (0, 1).
inline int edge_a(int k) { return k == 0 ? 1 : 0; }
inline int edge_b(int k) { return k == 2 ? 1 : 2; }

template <class Scalar>
void eval_branch(const Model<Scalar>& model, const Data<Scalar>& data, int i, const Vector3<Scalar>& q,
                 EdgeEval<Scalar>& ev) {
  branch_frames(model, data, i, q, ev.frames[i]);
  ev.p[i] = ev.frames[i][3] * model.branches[i].centre_3;
}

/// Re-evaluates branch i from joint `first` on: the frames before it hold only sensed joints.
template <class Scalar>
void eval_branch_from(const Model<Scalar>& model, const Data<Scalar>& data, int i, int first, const Vector3<Scalar>& q,
                      EdgeEval<Scalar>& ev) {
  auto& F = ev.frames[i];
  for (int j = first; j < 3; ++j) F[j + 1] = append_joint(model, data, i, j, F[j], q[j]);
  ev.p[i] = F[3] * model.branches[i].centre_3;
}

template <class Scalar>
void eval_edges(const Data<Scalar>& data, EdgeEval<Scalar>& ev) {
  for (int k = 0; k < 3; ++k) ev.e[k] = (ev.p[edge_a(k)] - ev.p[edge_b(k)]).norm() - data.edge[k];
  ev.cost = ev.e.squaredNorm();
}

/// J_e_u (3 x u.n, padded with zero columns): analytic, from the joint screws.
/// Revolute: dp_i/dq = z_j x (p_i - o_j); prismatic: dp_i/dq = z_j (z_j, o_j of frames[j]).
template <class Scalar>
void edge_jacobian(const Model<Scalar>& model, const Unknowns& u, const EdgeEval<Scalar>& ev, Matrix3<Scalar>& J_e_u) {
  J_e_u.setZero();
  std::array<Vector3<Scalar>, 3> dir;  // unit vectors p_a - p_b of the edges
  for (int k = 0; k < 3; ++k) {
    const Vector3<Scalar> d = ev.p[edge_a(k)] - ev.p[edge_b(k)];
    const Scalar len = d.norm();
    // Coincident ends (not a physical assembly): the length is not differentiable there.
    dir[k] = value_of(len) > 0 ? Vector3<Scalar>(d / len) : Vector3<Scalar>::Zero();
  }
  for (int m = 0; m < u.n; ++m) {
    const int i = u.branch[m], j = u.joint[m];
    const Transform<Scalar>& F = ev.frames[i][j];
    const Vector3<Scalar> z = F.R.col(2);
    const Vector3<Scalar> dp =
        model.branches[i].joints[j].type == JointType::revolute ? Vector3<Scalar>(z.cross(ev.p[i] - F.p)) : z;
    for (int k = 0; k < 3; ++k) {
      if (k == i) continue;  // edge k does not touch branch k
      const Scalar s = edge_a(k) == i ? Scalar(1) : Scalar(-1);
      J_e_u(k, m) = s * dir[k].dot(dp);
    }
  }
}

/// Solves (A) x = b for symmetric positive definite 3x3 A by LDL^T (no sqrt, Jet-safe).
/// Returns false if a pivot is not positive (x untouched).
template <class Scalar>
bool solve_spd3(const Matrix3<Scalar>& A, const Vector3<Scalar>& b, Vector3<Scalar>& x) {
  const Scalar D0 = A(0, 0);
  if (!(value_of(D0) > 0)) return false;
  const Scalar L10 = A(1, 0) / D0, L20 = A(2, 0) / D0;
  const Scalar D1 = A(1, 1) - L10 * L10 * D0;
  if (!(value_of(D1) > 0)) return false;
  const Scalar L21 = (A(2, 1) - L20 * L10 * D0) / D1;
  const Scalar D2 = A(2, 2) - L20 * L20 * D0 - L21 * L21 * D1;
  if (!(value_of(D2) > 0)) return false;
  const Scalar y0 = b[0], y1 = b[1] - L10 * y0, y2 = b[2] - L20 * y0 - L21 * y1;
  const Scalar z0 = y0 / D0, z1 = y1 / D1, z2 = y2 / D2;
  x[2] = z2;
  x[1] = z1 - L21 * x[2];
  x[0] = z0 - L10 * x[1] - L20 * x[2];
  return true;
}

/// sqrt(cost / 3), with a zero derivative (not NaN) at an exact zero.
template <class Scalar>
Scalar rms_of(const Scalar& cost) {
  using std::sqrt;
  return value_of(cost) > 0 ? Scalar(sqrt(cost / Scalar(3))) : cost;
}

/// Largest platform edge (at least 1): the length scale of the round-off floor.
template <class Scalar>
RealOf<Scalar> edge_scale(const Data<Scalar>& data) {
  return std::max({RealOf<Scalar>(1), value_of(data.edge[0]), value_of(data.edge[1]), value_of(data.edge[2])});
}

/// Round-off floors: an edge error (model unit) and a step (rad or length) below which a
/// scalar type cannot resolve more (about 9e-15 in and 4e-15 rad for double, 5e-6 in and
/// 2e-6 rad for float, at the example's scale).
template <class Scalar>
RealOf<Scalar> residual_floor(const Data<Scalar>& data) {
  return 16 * value_of(Constants<Scalar>::epsilon()) * edge_scale(data);
}
template <class Scalar>
RealOf<Scalar> step_floor(RealOf<Scalar> joint_magnitude) {
  return 4 * value_of(Constants<Scalar>::epsilon()) * (1 + joint_magnitude);
}

/// Initial 1 / (relative damping): the first step is nearly Gauss-Newton, which converges
/// fastest from a warm start and near tangencies; the gain ratio adds damping when needed.
constexpr double initial_radius = 1e8;

/// refine()'s damping: the radius (1 / relative damping) and Nielsen's factor nu.
template <class Real>
struct Damping {
  Real radius = Real(initial_radius);
  Real nu = 2;
  /// Marquardt's diagonal scaling of a normal-matrix diagonal entry, over the radius.
  template <class Scalar>
  Scalar of(const Scalar& h) const {
    const Scalar dmin(1e-6), dmax(1e32);
    const Scalar diag = value_of(h) < value_of(dmin) ? dmin : value_of(h) > value_of(dmax) ? dmax : h;
    return diag / Scalar(radius);
  }
  /// A step taken with gain ratio rho.
  void taken(Real rho) {
    radius /= std::max(Real(1.0 / 3.0), Real(1) - (2 * rho - 1) * (2 * rho - 1) * (2 * rho - 1));
    nu = 2;
  }
  /// No step taken.
  void refused() {
    radius /= nu;
    nu *= 2;
  }
};

/// refine() for one unsensed joint (3-3-2): rotating (or sliding) it moves its branch end
/// on a circle about (a line along) the joint's axis, so the iteration runs on that one
/// parameter, without the branch's frames. The same damping, gain ratio and stops as
/// refine(); `ev` holds the frames, ends and edge errors at q.
template <class Scalar>
NewtonSummary<Scalar> refine_one(const Model<Scalar>& model, const Data<Scalar>& data, const Unknowns& u,
                                 Joints<Scalar>& q, int max_iterations, RealOf<Scalar> step_tolerance,
                                 RealOf<Scalar> give_up_residual, std::array<Vector3<Scalar>, 3>* points,
                                 const EdgeEval<Scalar>& ev) {
  using std::abs;
  using Real = RealOf<Scalar>;
  NewtonSummary<Scalar> s;
  s.unknowns = 1;
  const int i = u.branch[0], j = u.joint[0];
  const bool revolute = model.branches[i].joints[j].type == JointType::revolute;
  const Transform<Scalar>& F = ev.frames[i][j];
  const Vector3<Scalar> z = F.R.col(2);
  // The end at offset t from q: centre + cos t w + sin t (z x w), or centre + t z.
  const Vector3<Scalar> centre = revolute ? Vector3<Scalar>(F.p + z * z.dot(ev.p[i] - F.p)) : ev.p[i];
  const Vector3<Scalar> w = revolute ? Vector3<Scalar>(ev.p[i] - centre) : z;
  const Vector3<Scalar> w_t = revolute ? Vector3<Scalar>(z.cross(w)) : Vector3<Scalar>::Zero();
  // The two edges at branch i (edge k joins the branches other than k) and their far ends.
  const int k0 = i == 0 ? 1 : 0, k1 = i == 2 ? 1 : 2;
  struct At {
    Vector3<Scalar> p, e;
    Scalar cost, J0, J1;  // J: d e_k0 / dt, d e_k1 / dt
  };
  const auto eval = [&](const Scalar& t, At& a) {
    Vector3<Scalar> dp;
    if (revolute) {
      Scalar sn, cs;
      sin_cos(t, sn, cs);
      a.p = centre + cs * w + sn * w_t;
      dp = cs * w_t - sn * w;
    } else {
      a.p = centre + t * w;
      dp = w;
    }
    a.e = ev.e;
    Scalar* J[2] = {&a.J0, &a.J1};
    const int ks[2] = {k0, k1};
    for (int m = 0; m < 2; ++m) {
      const int k = ks[m];
      const Vector3<Scalar> d = a.p - ev.p[3 - i - k];
      const Scalar len = d.norm();
      a.e[k] = len - data.edge[k];
      *J[m] = value_of(len) > 0 ? Scalar(d.dot(dp) / len) : Scalar(0);
    }
    a.cost = a.e.squaredNorm();
  };
  At cur, trial;
  eval(Scalar(0), cur);
  Scalar t(0);
  Damping<Real> damping;
  const Real floor_cost = square(residual_floor(data));
  for (int it = 0; it < max_iterations; ++it) {
    const Scalar JtJ = cur.J0 * cur.J0 + cur.J1 * cur.J1;
    const Scalar g = cur.J0 * cur.e[k0] + cur.J1 * cur.e[k1];
    const Scalar A = JtJ + damping.of(JtJ);
    if (!(value_of(A) > 0)) {
      damping.refused();
      continue;
    }
    const Scalar dq = -g / A;
    const Real step = Real(abs(value_of(dq)));
    s.step = step;
    if (step <= std::max(step_tolerance, step_floor<Scalar>(Real(abs(value_of(Scalar(q[i][j] + t))))))) {
      s.step_converged = true;
      break;
    }
    eval(t + dq, trial);
    const Real actual = value_of(cur.cost) - value_of(trial.cost);
    const Real predicted = -value_of(Scalar(Scalar(2) * g * dq + dq * JtJ * dq));
    const Real rho = predicted > 0 ? actual / predicted : Real(-1);
    if (rho > Real(1e-3)) {
      t += dq;
      const Real before = value_of(cur.cost);
      cur = trial;
      ++s.iterations;
      damping.taken(rho);
      if (actual < Real(0.1) * before && value_of(rms_of(cur.cost)) > give_up_residual) break;
    } else if (value_of(cur.cost) <= floor_cost) {
      s.step_converged = true;
      break;
    } else {
      damping.refused();
    }
  }
  q[i][j] += t;
  s.residual = rms_of(cur.cost);
  if (points != nullptr) {
    *points = ev.p;
    (*points)[i] = cur.p;
  }
  return s;
}

template <class Scalar>
NewtonSummary<Scalar> refine(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed,
                             Joints<Scalar>& q, int max_iterations, RealOf<Scalar> step_tolerance,
                             RealOf<Scalar> give_up_residual = std::numeric_limits<RealOf<Scalar>>::infinity(),
                             std::array<Vector3<Scalar>, 3>* points = nullptr, const EdgeEval<Scalar>* at_q = nullptr) {
  using std::abs;
  using Real = RealOf<Scalar>;  // the damping's arithmetic (no double on a single-precision FPU)
  const Unknowns u = unknowns_of(sensed);
  PARAKIN_ASSERT(u.n <= 3, "refine_unsensed: at most three unsensed joints (six sensed)");
  NewtonSummary<Scalar> s;
  s.unknowns = u.n;

  EdgeEval<Scalar> ev[2];
  int cur = 0;
  if (at_q != nullptr) {
    ev[0] = *at_q;
  } else {
    for (int i = 0; i < 3; ++i) eval_branch(model, data, i, q[i], ev[0]);
  }
  eval_edges(data, ev[0]);
  if (u.n == 0) {
    s.residual = rms_of(ev[0].cost);
    s.step_converged = true;
    if (points != nullptr) *points = ev[0].p;
    return s;
  }
  if (u.n == 1) return refine_one(model, data, u, q, max_iterations, step_tolerance, give_up_residual, points, ev[0]);
  ev[1] = ev[0];  // fixed branches are never re-evaluated

  // Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update
  // (as Ceres' TinySolver): near the solution it is Gauss-Newton; far from it, or where J
  // is nearly rank-deficient, the gain ratio rejects steps the linear model mispredicts
  // and adds damping, so the edge error never grows and the iterate stays local (fdp.hpp
  // relies on that when it polishes a near-miss candidate).
  Damping<Real> damping;
  // An edge error at round-off: the iterate is an assembly to working precision.
  const Real floor_cost = square(residual_floor(data));
  Matrix3<Scalar> J = Matrix3<Scalar>::Zero(), JtJ = Matrix3<Scalar>::Zero();
  Vector3<Scalar> g = Vector3<Scalar>::Zero();  // J^T e: half the gradient of the cost e.e
  bool fresh = false;
  for (int it = 0; it < max_iterations; ++it) {
    const EdgeEval<Scalar>& c = ev[cur];
    if (!fresh) {
      edge_jacobian(model, u, c, J);
      JtJ = J.transpose() * J;
      g = J.transpose() * c.e;
      fresh = true;
    }
    Matrix3<Scalar> A = JtJ;
    for (int m = 0; m < 3; ++m) {
      if (m < u.n) {
        A(m, m) += damping.of(JtJ(m, m));
      } else {
        A(m, m) = Scalar(1);  // padding of the unused unknowns
      }
    }
    Vector3<Scalar> dq;
    if (!solve_spd3(A, Vector3<Scalar>(-g), dq)) {
      damping.refused();
      continue;
    }
    Real step = 0, magnitude = 0;
    for (int m = 0; m < u.n; ++m) {
      step = std::max(step, Real(abs(value_of(dq[m]))));
      magnitude = std::max(magnitude, Real(abs(value_of(q[u.branch[m]][u.joint[m]]))));
    }
    s.step = step;
    if (step <= std::max(step_tolerance, step_floor<Scalar>(magnitude))) {
      s.step_converged = true;
      break;
    }

    EdgeEval<Scalar>& t = ev[1 - cur];
    Joints<Scalar> q_try = q;
    for (int m = 0; m < u.n; ++m) q_try[u.branch[m]][u.joint[m]] += dq[m];
    for (int i = 0; i < 3; ++i) {
      if (u.per_branch[i] > 0) eval_branch_from(model, data, i, u.first[i], q_try[i], t);
    }
    eval_edges(data, t);
    // Gain ratio: actual over predicted decrease of e.e (linear model |e + J dq|^2).
    const Real actual = value_of(c.cost) - value_of(t.cost);
    const Real predicted = -value_of(Scalar(Scalar(2) * g.dot(dq) + dq.dot(JtJ * dq)));
    const Real rho = predicted > 0 ? actual / predicted : Real(-1);
    if (rho > Real(1e-3)) {
      q = q_try;
      cur = 1 - cur;
      fresh = false;
      ++s.iterations;
      damping.taken(rho);
      if (actual < Real(0.1) * value_of(c.cost) && value_of(rms_of(t.cost)) > give_up_residual) break;
    } else if (value_of(c.cost) <= floor_cost) {
      // No step improves an assembly exact to round-off; near a tangency (a nearly singular
      // J) the step itself is round-off amplified by 1/sigma_min and need not get smaller.
      s.step_converged = true;
      break;
    } else {
      damping.refused();
    }
  }
  s.residual = rms_of(ev[cur].cost);
  if (points != nullptr) *points = ev[cur].p;
  return s;
}

template <class Scalar>
bool all_finite(const Joints<Scalar>& q) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(value_of(q[i][j]))) return false;
    }
  }
  return true;
}

/// Moves the solved revolute joints by +-2 pi into their limits where that suffices;
/// false if a solved joint stays outside them.
template <class Scalar>
bool fit_limits(const Model<Scalar>& model, const Sensed& sensed, Joints<Scalar>& q) {
  const Scalar tol = Constants<Scalar>::tiny(), two_pi = Scalar(2) * Constants<Scalar>::pi();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (sensed[i][j]) continue;
      const Joint<Scalar>& jt = model.branches[i].joints[j];
      if (jt.within_limits(q[i][j], tol)) continue;
      if (jt.type != JointType::revolute) return false;
      if (jt.within_limits(q[i][j] - two_pi, tol)) {
        q[i][j] -= two_pi;
      } else if (jt.within_limits(q[i][j] + two_pi, tol)) {
        q[i][j] += two_pi;
      } else {
        return false;
      }
    }
  }
  return true;
}

}  // namespace detail

/// Edge errors e (edge k opposite branch k, model length unit) at joints q, and their
/// Jacobian J_e_u with respect to the unsensed joints (3 x unknowns, columns in branch-major
/// order of the unsensed joints, remaining columns zero). Returns the number of unknowns;
/// at most three (asserted).
template <class Scalar>
int edge_errors(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed, const Joints<Scalar>& q,
                Vector3<Scalar>& e, Matrix3<Scalar>& J_e_u) {
  const detail::Unknowns u = detail::unknowns_of(sensed);
  PARAKIN_ASSERT(u.n <= 3, "edge_errors: at most three unsensed joints");
  detail::EdgeEval<Scalar> ev;
  for (int i = 0; i < 3; ++i) detail::eval_branch(model, data, i, q[i], ev);
  detail::eval_edges(data, ev);
  detail::edge_jacobian(model, u, ev, J_e_u);
  e = ev.e;
  return u.n;
}

/// Levenberg-Marquardt (the edge error never grows) over the unsensed joints of q; the
/// sensed entries are kept. At most `max_iterations` 3x3 solves; stops when the full step's
/// max|dq| is below `step_tolerance` (or the error is at round-off). Updates q in place and returns the RMS
/// edge error sqrt(sum e_k^2 / 3) at the returned q (with no unknowns, just that error).
/// Precondition: at most three unsensed joints. Real-time safe.
template <class Scalar>
Scalar refine_unsensed(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed, Joints<Scalar>& q,
                       int max_iterations, const typename detail::NonDeduced<Scalar>::type& step_tolerance) {
  return detail::refine(model, data, sensed, q, max_iterations, value_of(step_tolerance)).residual;
}

/// As above, reporting what the iteration did.
template <class Scalar>
NewtonSummary<Scalar> refine_unsensed(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed,
                                      Joints<Scalar>& q, const NewtonOptions& options) {
  return detail::refine(model, data, sensed, q, options.max_iterations, options.step_tolerance,
                        options.give_up_residual);
}

/// Branch frames and ends at joints q, for the refine_unsensed below.
template <class Scalar>
using Evaluation = detail::EdgeEval<Scalar>;

/// Fills out's branch frames and ends (F0) at joints q; its edge errors are left as they are.
template <class Scalar>
void evaluate(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q, Evaluation<Scalar>& out) {
  for (int i = 0; i < 3; ++i) detail::eval_branch(model, data, i, q[i], out);
}

/// As above from `at_q`, evaluate(model, data, q) done by the caller: several sensings
/// solved from the same q share it.
template <class Scalar>
NewtonSummary<Scalar> refine_unsensed(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed,
                                      Joints<Scalar>& q, const NewtonOptions& options, const Evaluation<Scalar>& at_q) {
  return detail::refine<Scalar>(model, data, sensed, q, options.max_iterations, options.step_tolerance,
                                options.give_up_residual, nullptr, &at_q);
}

/// Iterative FDP from any sensing with >= 6 sensed joints and every branch sensed (2-2-2
/// included), started from q_start: its sensed entries are the measurements, its unsensed
/// entries the starting guess (e.g. the previous sample's solution: a warm start).
/// Returns true only if it converged: the last Gauss-Newton step is below
/// options.step_tolerance and the RMS edge error below options.residual_tolerance (and,
/// with options.apply_limits, the solved joints are within their limits). Then `out` holds
/// the assembly (pose from platform_from_points, points, joints, residual, approximate).
/// Otherwise `out` is left unchanged: an unconverged iterate is never reported.
/// Real-time safe.
template <class Scalar>
bool newton_fdp(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q_start,
                const Sensed& sensed, FdpSolution<Scalar>& out, const NewtonOptions& options = {},
                NewtonSummary<Scalar>* summary = nullptr) {
  if (sensing_case(sensed) == SensingCase::invalid || !detail::all_finite(q_start)) return false;
  Joints<Scalar> q = q_start;
  std::array<Vector3<Scalar>, 3> p;
  const NewtonSummary<Scalar> s = detail::refine(model, data, sensed, q, std::max(options.max_iterations, 0),
                                                 options.step_tolerance, options.give_up_residual, &p);
  if (summary != nullptr) *summary = s;
  const double floor = detail::residual_floor(data);
  const double residual = double(value_of(s.residual));
  if (!s.step_converged || !(residual <= std::max(options.residual_tolerance, floor))) return false;
  if (options.apply_limits && !detail::fit_limits(model, sensed, q)) return false;
  out.points = p;  // a 2 pi shift by fit_limits does not move them
  out.pose = platform_from_points(data, out.points);
  out.joints = q;
  out.residual = s.residual;
  out.approximate = residual > std::max(options.approximate_tolerance, floor);
  return true;
}

/// Cold start: newton_fdp from the joints that put the branch ends at a start pose (e.g. the
/// rest pose), p_i = start * attachment_P. For each branch with unsensed joints, of its
/// inverse solutions (branch_inverse, within the limits when options.apply_limits) the one
/// nearest the branch's measured joints gives the starting unsensed joints; a branch whose
/// end the start pose cannot reach keeps q_measured's unsensed entries. Real-time safe.
template <class Scalar>
bool newton_fdp_from_pose(const Model<Scalar>& model, const Data<Scalar>& data, const Joints<Scalar>& q_measured,
                          const Sensed& sensed, const Pose<Scalar>& start, FdpSolution<Scalar>& out,
                          const NewtonOptions& options = {}, NewtonSummary<Scalar>* summary = nullptr) {
  Joints<Scalar> q = q_measured;
  const double two_pi = 2 * Constants<double>::pi();
  for (int i = 0; i < 3; ++i) {
    if (sensed_count(sensed, i) == 3) continue;
    StaticVector<Vector3<Scalar>, 8> solutions;
    branch_inverse(model, data, i, Vector3<Scalar>(start * model.branches[i].attachment_P), solutions,
                   options.apply_limits);
    int best = -1;
    double best_distance = 0;
    for (int k = 0; k < int(solutions.size()); ++k) {
      double distance = 0;
      for (int j = 0; j < 3; ++j) {
        if (!sensed[i][j]) continue;
        double d = double(value_of(solutions[k][j])) - double(value_of(q_measured[i][j]));
        if (model.branches[i].joints[j].type == JointType::revolute) d = std::remainder(d, two_pi);
        distance += d * d;
      }
      if (best < 0 || distance < best_distance) {
        best = k;
        best_distance = distance;
      }
    }
    if (best < 0) continue;
    for (int j = 0; j < 3; ++j) {
      if (!sensed[i][j]) q[i][j] = solutions[best][j];
    }
  }
  return newton_fdp(model, data, q, sensed, out, options, summary);
}

}  // namespace parakin
