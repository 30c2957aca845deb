// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The fault monitor's pose (monitor.hpp; docs/fault-monitor.md, "Pose"): the assembly with
/// a set of readings set aside, the assembly mode chosen by continuity (the tracked pose, and
/// the close mode remembered near a fold), and the maximum-likelihood pose with its
/// covariance. Real-time safe after construction: fixed-size state, no exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Geometry>

#include "parakin/fault/options.hpp"
#include "parakin/fault/parity.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"

namespace parakin::fault {

/// How an assembly with readings set aside is found (PoseSolver::solve).
enum class How : std::uint8_t {
  test,   ///< isolation: least squares from the readings (the nearest assembly), no mode choice
  exact,  ///< isolation, robust pass: every closed-form mode, the most consistent
  track,  ///< the pose: tracked mode continued, closed form refreshed every few cycles
};

/// One candidate solution with a set of readings set aside.
template <class Scalar>
struct Candidate {
  bool valid = false;       ///< an assembly was found and its parity is valid
  Joints<Scalar> q;         ///< linearisation point (closed-form assembly)
  Closure<Scalar> closure;  ///< the loop closures at q
  Parity<Scalar> parity;    ///< the parity test there of the readings kept
  int modes = 0;            ///< assembly modes of the closed form
  bool ambiguous = false;   ///< several modes and no way to choose
  /// Platform position of the nearest other assembly mode minus the chosen one's: near a
  /// tangency the choice by continuity may be wrong, and the covariance must say so.
  Vector3<Scalar> other_mode = Vector3<Scalar>::Zero();
  /// Its rotation from the chosen one's (small rotation about F0's axes).
  Vector3<Scalar> other_mode_rotation = Vector3<Scalar>::Zero();
  bool has_other_mode = false;  ///< `other_mode` holds one
};

/// A pose with its covariance and the branch ends and joints it rests on.
template <class Scalar>
struct PoseEstimate {
  Pose<Scalar> T_0P;  ///< platform pose in F0 (model unit)
  /// Covariance of (dt, dw): displacement of F_P's origin (model unit) and small rotation
  /// (rad), both in F0.
  Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
  std::array<Vector3<Scalar>, 3> p;  ///< branch ends in F0
  Joints<Scalar> q;                  ///< joints: the readings corrected, those set aside solved
  bool valid = false;  ///< covariance valid and sqrt(trace) of its position part within max_position_sigma
  /// The part of `covariance` for another assembly mode within mode_ambiguity (the outer
  /// product of its offset in position and rotation; zero when none): the error if the
  /// mode chosen by continuity is the wrong one, the same in every cycle it holds.
  Matrix6<Scalar> mode_covariance = Matrix6<Scalar>::Zero();
};

/// The Monitor's pose part: solves for assemblies with readings set aside, tracks the
/// assembly mode from cycle to cycle and estimates the pose. Copies the model.
template <class Scalar>
class PoseSolver {
 public:
  using Real = RealOf<Scalar>;  ///< as Monitor::Real

  /// For `model` (copied; not real-time) with `options`.
  PoseSolver(const Model<Scalar>& model, const MonitorOptions& options)
      : model_(model),
        data_(model),
        options_(options),
        mode_ambiguity_(Real(options.mode_ambiguity)),
        max_position_sigma_(Real(options.max_position_sigma)),
        limit_tolerance_(Scalar(options.limit_tolerance)),
        rest_ratio_(Real(options.rest_ratio)) {
    for (int k = 0; k < joint_count; ++k) {
      const double gain = double(Real(std::abs(double(value_of(model.branches[k / 3].sensors[k % 3].gain)))));
      variance_[k] = Scalar(reading_variance(options, k) * gain * gain);
      test_step_tolerance_[k] = Real(1e-3 * std::sqrt(double(value_of(variance_[k]))));
    }
    edge_variance_ = Scalar(square(options.edge_sigma));
    for (int i = 0; i < 3; ++i) rest_points_[i] = options.rest.template cast<Scalar>() * model.branches[i].attachment_P;
  }

  /// The model copied at construction, and its Data.
  ///@{
  const Model<Scalar>& model() const noexcept { return model_; }
  const Data<Scalar>& data() const noexcept { return data_; }
  ///@}
  /// Variance of each reading (rad^2 or unit^2).
  const Vector9<Scalar>& variance() const noexcept { return variance_; }

  /// A new cycle: the closure at the readings is evaluated afresh when next needed.
  void next_cycle() noexcept {
    nominal_valid_ = false;
    closed_form_ran_ = false;
  }

  /// This cycle ran the closed form to choose the tracked mode (a refresh, How::track).
  bool closed_form_ran() const noexcept { return closed_form_ran_; }

  /// Forgets the tracked pose (a restart).
  void forget() noexcept {
    tracked_ = false;
    has_close_mode_ = false;
  }

  /// The closure at this cycle's readings (once per cycle).
  const Closure<Scalar>& nominal_closure(const Joints<Scalar>& z) {
    if (!nominal_valid_) {
      evaluate(model_, data_, z, nominal_branches_);
      evaluate_closure(model_, data_, nominal_branches_, nominal_closure_);
      nominal_valid_ = true;
    }
    return nominal_closure_;
  }

  /// The assembly with the readings `free` set aside: for none, the nine readings
  /// themselves (3-3-3); else by `how`. Parity evaluated there.
  void solve(const Joints<Scalar>& z, JointMask free, Candidate<Scalar>& out, How how) {
    out = Candidate<Scalar>{};
    const bool choose = how == How::track;
    if (free == 0) {
      out.q = z;
      evaluate_closure(model_, data_, z, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, 0, out.parity);
      out.modes = 1;
      out.valid = out.parity.valid;
      return;
    }
    Sensed sensed = all_sensed();
    for (int k = 0; k < joint_count; ++k) sensed[k / 3][k % 3] = !has(free, k);
    if (count(free) > 2 || sensing_case(sensed) == SensingCase::invalid) return;
    const Scalar miss = miss_tolerance(nominal_closure(z));
    if (how == How::test) {
      // The parity at out.q tests the readings kept: an error d in the free ones moves it
      // by O(d^2), so a thousandth of their noise is converged. A fit that stays beyond
      // twice the miss tolerance is given up (the hypothesis fails).
      Real step_tolerance = std::numeric_limits<Real>::infinity();
      for (int k = 0; k < joint_count; ++k)
        if (has(free, k)) step_tolerance = std::min(step_tolerance, test_step_tolerance_[k]);
      out.q = z;
      const Scalar residual = detail::refine<Scalar>(model_, data_, sensed, out.q, 8, step_tolerance,
                                                     2 * value_of(miss), nullptr, &nominal_branches_)
                                  .residual;
      if (!(value_of(residual) <= value_of(miss))) return;
      evaluate_closure(model_, data_, out.q, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
      out.modes = 1;
      out.valid = out.parity.valid;
      return;
    }
    if (how == How::track && tracked_ && free == fdp_free_ && fdp_age_ < options_.mode_refresh_cycles) {
      // Between closed-form refreshes: the tracked mode continued by least squares.
      Joints<Scalar> q = tracked_q_;
      for (int k = 0; k < joint_count; ++k)
        if (!has(free, k)) q[k / 3][k % 3] = z[k / 3][k % 3];
      const Scalar residual = refine_unsensed(model_, data_, sensed, q, 10, Scalar(1e-12));
      if (value_of(residual) <= value_of(miss)) {
        ++fdp_age_;
        out.q = q;
        evaluate_closure(model_, data_, q, out.closure);
        parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
        out.modes = fdp_modes_;
        out.other_mode = fdp_other_mode_;
        out.other_mode_rotation = fdp_other_mode_rotation_;
        out.has_other_mode = fdp_has_other_mode_;
        out.valid = out.parity.valid;
        return;
      }
    }
    closed_form_ran_ = closed_form_ran_ || choose;
    FdpOptions<Scalar> fo;
    fo.miss_tolerance = miss;
    // Limits with a tolerance: a solved joint at its stop is beyond it half the time by noise.
    fo.apply_joint_limits = false;
    fdp(model_, data_, z, sensed, fdp_, fo);
    for (int m = int(fdp_.solutions.size()) - 1; m >= 0; --m) {
      bool inside = true;
      for (int k = 0; k < joint_count; ++k)
        inside = inside && (!has(free, k) || model_.branches[k / 3].joints[k % 3].within_limits(
                                                 fdp_.solutions[m].joints[k / 3][k % 3], limit_tolerance_));
      if (!inside) fdp_.solutions.erase(std::size_t(m));
    }
    // Near a tangency the closed form may return only one of two close modes, and not the
    // one the device is in: the tracked one continued by least squares.
    if (choose && tracked_) add_continued_mode(model_, data_, sensed, z, tracked_q_, miss, fdp_);
    out.modes = int(fdp_.solutions.size());
    if (choose && fdp_.degenerate) {
      // A locus coincides with another (thesis 6.3.1): the pose is not determined.
      out.ambiguous = true;
      return;
    }
    int best = -1;
    Real best_key = 0;
    std::array<Real, 16> distance{};
    for (int m = 0; m < out.modes; ++m) {
      const auto& sol = fdp_.solutions[m];
      if (choose) {
        distance[m] = tracked_ ? point_set_distance(sol.points, tracked_points_) : rest_distance(sol.points);
        if (best < 0 || distance[m] < best_key) {
          best = m;
          best_key = distance[m];
        }
      } else {
        Closure<Scalar> c;
        Parity<Scalar> p;
        evaluate_closure(model_, data_, sol.joints, c);
        parity(c, zero_, variance_, edge_variance_, free, p);
        if (!p.valid) continue;
        const Real T = value_of(p.statistic);
        if (best < 0 || T < best_key) {
          best = m;
          best_key = T;
          out.closure = c;
          out.parity = p;
        }
      }
    }
    if (best < 0) return;
    if (choose && !tracked_ && out.modes > 1) {
      // Start-up: the rest pose must single out one mode.
      Real second = std::numeric_limits<Real>::infinity();
      for (int m = 0; m < out.modes; ++m)
        if (m != best) second = std::min(second, distance[m]);
      if (!options_.has_rest || !(best_key < rest_ratio_ * second)) {
        out.ambiguous = true;
        return;
      }
    }
    out.q = fdp_.solutions[best].joints;
    if (choose) {
      for (int m = 0; m < out.modes; ++m) {
        if (m == best) continue;
        const Vector3<Scalar> d = fdp_.solutions[m].pose.p - fdp_.solutions[best].pose.p;
        if (!out.has_other_mode || value_of(d.norm()) < value_of(out.other_mode.norm())) {
          out.other_mode = d;
          const Eigen::AngleAxis<Scalar> aa(
              Matrix3<Scalar>(fdp_.solutions[m].pose.R * fdp_.solutions[best].pose.R.transpose()));
          out.other_mode_rotation = aa.angle() * aa.axis();
        }
        out.has_other_mode = true;
      }
      remember_close_mode(free, fdp_.solutions[best].pose.p, out);
      evaluate_closure(model_, data_, out.q, out.closure);
      parity(out.closure, zero_, variance_, edge_variance_, free, out.parity);
      fdp_free_ = free;
      fdp_age_ = 0;
      fdp_modes_ = out.modes;
      fdp_other_mode_ = out.other_mode;
      fdp_other_mode_rotation_ = out.other_mode_rotation;
      fdp_has_other_mode_ = out.has_other_mode;
    }
    out.valid = out.parity.valid;
  }

  /// Maximum-likelihood pose from candidate c (Gauss-Newton on the constraint manifold,
  /// readings `free` solved as unknowns, `iterations` steps) with its covariance; the
  /// tracked pose is left alone (track()).
  void estimate(const Joints<Scalar>& z, JointMask free, const Candidate<Scalar>& c, int iterations,
                PoseEstimate<Scalar>& out) {
    Vector9<Scalar> q = stack(c.q) + c.parity.step;
    const Vector9<Scalar> zs = stack(z);
    const Closure<Scalar>* lin = &c.closure;
    for (int it = 1; it < iterations; ++it) {
      evaluate_closure(model_, data_, unstack(q), work_closure_);
      Vector9<Scalar> offset = zs - q;
      for (int k = 0; k < joint_count; ++k)
        if (has(free, k)) offset[k] = Scalar(0);
      parity(work_closure_, offset, variance_, edge_variance_, free, work_parity_);
      if (!work_parity_.valid) break;
      q += work_parity_.step;
      lin = &work_closure_;
    }
    out.q = unstack(q);
    for (int i = 0; i < 3; ++i) out.p[i] = branch_end(model_, data_, i, out.q[i]);
    out.T_0P = platform_from_points(data_, out.p);
    out.valid = pose_covariance(*lin, out.T_0P.p, variance_, free, out.covariance);
    if (out.valid && value_of(edge_variance_) > 0)
      out.valid = add_branch_end_covariance(out.p, out.T_0P.p, Scalar(edge_variance_ / Scalar(2)), out.covariance);
    out.mode_covariance.setZero();
    if (out.valid && c.has_other_mode && value_of(c.other_mode.norm()) < mode_ambiguity_) {
      Eigen::Matrix<Scalar, 6, 1> d;
      d << c.other_mode, c.other_mode_rotation;
      out.mode_covariance = d * d.transpose();
      out.covariance += out.mode_covariance;
    }
    out.valid = out.valid && position_sigma_ok(out.covariance);
  }

  /// The pose the next cycle's mode choice continues from.
  void track(const PoseEstimate<Scalar>& e) {
    tracked_ = true;
    tracked_points_ = e.p;
    tracked_q_ = e.q;
  }

  /// Several single readings explain an alarm: the mixture of the eight-reading poses of the
  /// hypotheses `solved` (readings `base` and k set aside; `hypotheses[k]` their solutions,
  /// `T[k]` their statistics), each weighted by its likelihood in this cycle (exp(-T_k / 2),
  /// equal priors; weights below 1e-6 of the largest dropped), with the covariance of the
  /// mixture (theirs plus the spread of the means). The tracked pose follows the most
  /// probable hypothesis. False when no hypothesis gives a pose (out unchanged).
  bool mixture(const Joints<Scalar>& z, JointMask base, JointMask solved, const std::array<Real, joint_count>& T,
               const std::array<Candidate<Scalar>, joint_count>& hypotheses, int iterations,
               PoseEstimate<Scalar>& out) {
    Real best_sum = std::numeric_limits<Real>::infinity();
    for (int k = 0; k < joint_count; ++k)
      if (has(solved, k)) best_sum = std::min(best_sum, T[k]);
    Real total = 0;
    int best = -1, n = 0;
    std::array<Real, joint_count> weight{};
    for (int k = 0; k < joint_count; ++k) {
      if (!has(solved, k) || !(T[k] - best_sum < Real(27.6))) continue;  // exp(-27.6 / 2) = 1e-6
      estimate(z, JointMask(base | bit(k)), hypotheses[k], iterations, hypothesis_pose_[k]);
      if (!hypothesis_pose_[k].valid) continue;
      weight[k] = std::exp(Real(-0.5) * (T[k] - best_sum));
      total += weight[k];
      if (best < 0 || weight[k] > weight[best]) best = k;
      ++n;
    }
    if (n == 0 || !(total > 0)) return false;
    const PoseEstimate<Scalar>& ref = hypothesis_pose_[best];
    Vector6<Scalar> mean = Vector6<Scalar>::Zero();
    std::array<Vector6<Scalar>, joint_count> x;
    for (int k = 0; k < joint_count; ++k) {
      if (!(weight[k] > 0)) continue;
      const PoseEstimate<Scalar>& h = hypothesis_pose_[k];
      x[k].template head<3>() = h.T_0P.p - ref.T_0P.p;
      const Eigen::AngleAxis<Scalar> aa(Matrix3<Scalar>(h.T_0P.R * ref.T_0P.R.transpose()));
      x[k].template tail<3>() = aa.axis() * aa.angle();
      mean += Scalar(weight[k] / total) * x[k];
    }
    Matrix6<Scalar> covariance = Matrix6<Scalar>::Zero();
    for (int k = 0; k < joint_count; ++k) {
      if (!(weight[k] > 0)) continue;
      const Vector6<Scalar> d = x[k] - mean;
      covariance += Scalar(weight[k] / total) * (hypothesis_pose_[k].covariance + d * d.transpose());
    }
    if (!position_sigma_ok(covariance)) return false;
    out.T_0P.p = ref.T_0P.p + mean.template head<3>();
    const Scalar angle = mean.template tail<3>().norm();
    out.T_0P.R =
        value_of(angle) > 0
            ? Matrix3<Scalar>(
                  Eigen::AngleAxis<Scalar>(angle, Vector3<Scalar>(mean.template tail<3>() / angle)).toRotationMatrix() *
                  ref.T_0P.R)
            : ref.T_0P.R;
    out.covariance = covariance;
    out.valid = true;
    track(ref);
    return true;
  }

 private:
  /// Miss tolerance of the closed forms: five standard deviations of an edge closure (also
  /// the distance within which fdp merges two modes).
  Scalar miss_tolerance(const Closure<Scalar>& c) const {
    Real worst = 0;
    for (int e = 0; e < 3; ++e) {
      Real var = value_of(edge_variance_);
      for (int k = 0; k < joint_count; ++k) var += value_of(variance_[k] * square(c.J_e_q(e, k)));
      worst = std::max(worst, var);
    }
    return Scalar(5 * std::sqrt(worst));
  }

  /// At a fold of the loci two modes merge. Near it, noise moves them by more than their
  /// separation: the closed form finds both, one, or one near miss between them, the
  /// tracked mode may hop, and a single refresh's separation understates the spread (errors
  /// of 0.1 in at a sigma of 0.01 in were seen). So the largest close-mode offset found
  /// near here (within twice its length of where it was found, the same readings set
  /// aside) stays in the covariance.
  void remember_close_mode(JointMask free, const Vector3<Scalar>& p, Candidate<Scalar>& out) {
    const bool near = has_close_mode_ && free == close_mode_free_ &&
                      value_of((p - close_mode_at_).norm()) < 2 * value_of(close_mode_.norm());
    const bool close = out.has_other_mode && value_of(out.other_mode.norm()) < mode_ambiguity_;
    if (close && !(near && value_of(out.other_mode.norm()) <= value_of(close_mode_.norm()))) {
      close_mode_ = out.other_mode;
      close_mode_rotation_ = out.other_mode_rotation;
      close_mode_at_ = p;
      close_mode_free_ = free;
      has_close_mode_ = true;
    } else if (near) {
      out.other_mode = close_mode_;
      out.other_mode_rotation = close_mode_rotation_;
      out.has_other_mode = true;
    } else {
      has_close_mode_ = false;
    }
  }

  Real rest_distance(const std::array<Vector3<Scalar>, 3>& p) const {
    return options_.has_rest ? Real(point_set_distance(p, rest_points_)) : Real(0);
  }

  bool position_sigma_ok(const Matrix6<Scalar>& covariance) const {
    using std::sqrt;
    return value_of(sqrt(covariance.template topLeftCorner<3, 3>().trace())) <= max_position_sigma_;
  }

  Model<Scalar> model_;
  Data<Scalar> data_;
  MonitorOptions options_;
  Vector9<Scalar> variance_ = Vector9<Scalar>::Zero(), zero_ = Vector9<Scalar>::Zero();
  Scalar edge_variance_{0};
  Real mode_ambiguity_, max_position_sigma_;  ///< the options of these names
  Scalar limit_tolerance_;
  Real rest_ratio_;
  /// Convergence of an isolation hypothesis's fit with reading k free: a thousandth of its
  /// noise (How::test).
  std::array<Real, joint_count> test_step_tolerance_{};
  std::array<Vector3<Scalar>, 3> rest_points_{};  ///< branch ends at the rest pose

  bool tracked_ = false;
  std::array<Vector3<Scalar>, 3> tracked_points_{};
  Joints<Scalar> tracked_q_{};
  JointMask fdp_free_ = 0;  ///< readings set aside at the last closed-form refresh
  int fdp_age_ = 0, fdp_modes_ = 0;
  Vector3<Scalar> fdp_other_mode_ = Vector3<Scalar>::Zero(), fdp_other_mode_rotation_ = Vector3<Scalar>::Zero();
  bool fdp_has_other_mode_ = false;
  Vector3<Scalar> close_mode_ = Vector3<Scalar>::Zero(), close_mode_at_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> close_mode_rotation_ = Vector3<Scalar>::Zero();
  JointMask close_mode_free_ = 0;
  bool has_close_mode_ = false;  ///< a close mode remembered (remember_close_mode)

  FdpResult<Scalar> fdp_;
  std::array<PoseEstimate<Scalar>, joint_count> hypothesis_pose_;
  Closure<Scalar> nominal_closure_, work_closure_;
  Evaluation<Scalar> nominal_branches_;  ///< branch frames at this cycle's readings
  Parity<Scalar> work_parity_;
  bool nominal_valid_ = false;
  bool closed_form_ran_ = false;
};

}  // namespace parakin::fault
