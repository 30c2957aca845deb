// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Poses a simulated device visits: random reachable poses in a box about a centre pose
/// (calibration experiments), and a smooth random trajectory that stays reachable (the
/// daemon's sim backend, fault evaluation). "Reachable" means every branch has an inverse
/// solution inside its joint limits.

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/model/four_branch.hpp"
#include "parakin/sim/random.hpp"

namespace parakin::sim {

/// A box of poses: position centre.p +- half_position (model unit), orientation
/// centre.R * R(rpy) with |rpy_k| <= half_rpy_k (rad, R = Rz Ry Rx).
struct Workspace {
  Pose<double> centre;                           ///< the platform pose T_0P at the box's centre
  Vector3<double> half_position{1.5, 1.5, 1.5};  ///< model unit, along the axes of F0
  Vector3<double> half_rpy{0.6, 0.6, 0.6};       ///< rad: (about z, y, x) as rotation_from_rpy

  /// The pose at offsets dp (F0, model unit) and rpy (rad) from the centre; not clamped to
  /// the box.
  Pose<double> at(const Vector3<double>& dp, const Vector3<double>& rpy) const {
    Pose<double> T;
    T.R = centre.R * rotation_from_rpy(rpy);
    T.p = centre.p + dp;
    return T;
  }
};

/// The RSI hand controller's rest pose (hand-controller.md 2): (0, 0, -2.666), identity.
inline Pose<double> rsi_rest_pose() {
  Pose<double> T;
  T.p = {0, 0, -2.666};
  return T;
}

/// The workspace the simulator uses by default: +-1.5 in and +-0.6 rad about the rest pose
/// (the RSI device reaches about +-3 in and +-pi/2 at the extremes, not all at once).
inline Workspace rsi_workspace() { return {rsi_rest_pose(), {1.5, 1.5, 1.5}, {0.6, 0.6, 0.6}}; }

/// Joint values of every branch at platform pose T_0P, inside the joint limits; of several
/// solutions, the one nearest `near` (when given). False if some branch cannot reach.
/// Real-time safe.
inline bool joints_at_pose(const Model<double>& model, const Data<double>& data, const Pose<double>& T_0P,
                           Joints<double>& q, const Joints<double>* near = nullptr) noexcept {
  for (int i = 0; i < 3; ++i) {
    StaticVector<Vector3<double>, 8> solutions;
    branch_inverse(model, data, i, Vector3<double>(T_0P * model.branches[i].attachment_P), solutions, true);
    if (solutions.empty()) return false;
    int best = 0;
    if (near)
      for (int k = 1; k < int(solutions.size()); ++k)
        if ((solutions[k] - (*near)[i]).squaredNorm() < (solutions[best] - (*near)[i]).squaredNorm()) best = k;
    q[i] = solutions[best];
  }
  return true;
}

/// The same for the 3-4 form: branches 0, 2, 3 by view 0, branch 1 by view 1.
inline bool joints_at_pose(const FourBranchModel<double>& model, const FourBranchData<double>& data,
                           const Pose<double>& T_0P, FourJoints<double>& q,
                           const FourJoints<double>* near = nullptr) noexcept {
  (void)model;
  Joints<double> q0, q1, near0, near1;
  if (near) {
    near0 = view_joints(*near, 0);
    near1 = view_joints(*near, 1);
  }
  if (!joints_at_pose(data.views[0], data.data[0], T_0P, q0, near ? &near0 : nullptr) ||
      !joints_at_pose(data.views[1], data.data[1], T_0P, q1, near ? &near1 : nullptr))
    return false;
  q = {q0[0], q1[0], q0[1], q0[2]};
  return true;
}

/// A uniformly random reachable pose of the workspace (rejection sampling, at most
/// `tries` draws). False if none was found.
inline bool random_reachable_pose(const Model<double>& model, const Data<double>& data, const Workspace& ws,
                                  Random& rng, Pose<double>& T_0P, Joints<double>& q, int tries = 1000) {
  for (int n = 0; n < tries; ++n) {
    Vector3<double> dp, rpy;
    for (int k = 0; k < 3; ++k) {
      dp[k] = rng.uniform(-ws.half_position[k], ws.half_position[k]);
      rpy[k] = rng.uniform(-ws.half_rpy[k], ws.half_rpy[k]);
    }
    T_0P = ws.at(dp, rpy);
    if (joints_at_pose(model, data, T_0P, q)) return true;
  }
  return false;
}

/// A smooth random trajectory through the workspace: each of the six coordinates is a sum
/// of three sinusoids (0.05-0.4 Hz by default, random phases) scaled to its half range.
/// Where the pose would leave the reachable set it is pulled back toward the centre along
/// the same ray (bisection), so every sample is reachable and the path stays continuous.
class Trajectory {
 public:
  /// A scripted point: at t seconds, offsets from the centre: dp (model unit) and the
  /// rotation rpy (rad, in rotation_from_rpy's order: about z, y, x).
  struct Waypoint {
    double t = 0;  ///< s
    /// The offsets at t, as Workspace::at takes them.
    ///@{
    Vector3<double> dp = Vector3<double>::Zero(), rpy = Vector3<double>::Zero();
    ///@}
  };

  /// Scripted instead: straight lines (in dp and rpy) between the waypoints, in time order,
  /// held before the first and after the last; none: held still at the centre.
  Trajectory(const Workspace& ws, std::vector<Waypoint> script)
      : ws_(ws), script_(std::move(script)), scripted_(true) {}

  /// Random: per coordinate, three sinusoids with frequencies uniform in [min_hz, max_hz]
  /// (Hz) drawn from `seed`; the same seed gives the same path.
  Trajectory(const Workspace& ws, std::uint64_t seed, double min_hz = 0.05, double max_hz = 0.4) : ws_(ws) {
    Random rng(seed);
    for (int c = 0; c < 6; ++c) {
      double total = 0;
      for (int k = 0; k < 3; ++k) {
        terms_[c][k] = {rng.uniform(0.5, 1.0), 2 * Constants<double>::pi() * rng.uniform(min_hz, max_hz),
                        rng.uniform(0, 2 * Constants<double>::pi())};
        total += terms_[c][k].amplitude;
      }
      for (int k = 0; k < 3; ++k) terms_[c][k].amplitude /= total;
    }
  }

  /// The unclamped pose at t seconds (may be unreachable).
  Pose<double> nominal(double t) const noexcept {
    Vector3<double> dp, rpy;
    offsets(t, dp, rpy);
    return ws_.at(dp, rpy);
  }

  /// The reachable pose at t and its joint values (nearest `near` when given), for any
  /// model joints_at_pose takes (three branches or the 3-4 form). False only if even the
  /// centre is unreachable. Real-time safe.
  template <class DeviceModel, class DeviceData, class JointValues>
  bool sample(const DeviceModel& model, const DeviceData& data, double t, Pose<double>& T_0P, JointValues& q,
              const JointValues* near = nullptr) const noexcept {
    Vector3<double> dp, rpy;
    offsets(t, dp, rpy);
    T_0P = ws_.at(dp, rpy);
    if (joints_at_pose(model, data, T_0P, q, near)) return true;
    double lo = 0, hi = 1;
    for (int n = 0; n < 20; ++n) {
      const double mid = 0.5 * (lo + hi);
      JointValues qm;
      if (joints_at_pose(model, data, ws_.at(mid * dp, mid * rpy), qm, near))
        lo = mid;
      else
        hi = mid;
    }
    T_0P = ws_.at(lo * dp, lo * rpy);
    return joints_at_pose(model, data, T_0P, q, near);
  }

  /// The box the trajectory moves in.
  const Workspace& workspace() const noexcept { return ws_; }

 private:
  struct Term {
    double amplitude, omega, phase;
  };
  void offsets(double t, Vector3<double>& dp, Vector3<double>& rpy) const noexcept {
    if (scripted_) {
      scripted_offsets(t, dp, rpy);
      return;
    }
    for (int c = 0; c < 6; ++c) {
      double x = 0;
      for (const Term& term : terms_[c]) x += term.amplitude * std::sin(term.omega * t + term.phase);
      if (c < 3)
        dp[c] = ws_.half_position[c] * x;
      else
        rpy[c - 3] = ws_.half_rpy[c - 3] * x;
    }
  }
  void scripted_offsets(double t, Vector3<double>& dp, Vector3<double>& rpy) const noexcept {
    dp.setZero();
    rpy.setZero();
    if (script_.empty()) return;
    std::size_t k = 0;
    while (k + 1 < script_.size() && script_[k + 1].t <= t) ++k;
    const Waypoint& a = script_[k];
    const Waypoint& b = k + 1 < script_.size() ? script_[k + 1] : a;
    const double s = b.t > a.t ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
    dp = a.dp + s * (b.dp - a.dp);
    rpy = a.rpy + s * (b.rpy - a.rpy);
  }

  Workspace ws_;
  std::array<std::array<Term, 3>, 6> terms_{};
  std::vector<Waypoint> script_;
  bool scripted_ = false;
};

}  // namespace parakin::sim
