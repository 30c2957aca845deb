// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Kinematic calibration of a three-branch manipulator from potentiometer readings (thesis
/// chapter 5): branch-end distance errors without a fixture (eqs. 5.9-5.11), pose
/// errors against fixture poses (eq. 5.6), or both; Levenberg-Marquardt (Ceres) with
/// automatic derivatives through the forward kinematics; the identifiability of every
/// free parameter from the data itself (SVD of the column-scaled Jacobian).
///
/// Gauge: directions the data cannot determine (the null space of the Jacobian, e.g. a
/// rigid motion of the whole base on distance-only data) are found at the start and the
/// solution is kept at the starting values along them: the step is confined to the
/// identifiable subspace. They are named in `Result::identifiability.not_identifiable`.
///
/// Compiled (parakin::calibration, Ceres). Setup-time code: allocates, throws
/// CalibrationError (bad input, one line naming what is wrong).

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/calibration/parameters.hpp"
#include "parakin/calibration/residuals.hpp"

namespace parakin::calibration {

/// Input calibrate() or assess() cannot use; what() is one line naming what is wrong.
class CalibrationError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// One recorded pose: averaged counts of the nine pots, and the fixture pose if known.
struct PoseSample {
  PoseCounts counts{};       ///< counts[i][j]: the pot of joint j of branch i
  bool has_fixture = false;  ///< `fixture` holds a pose
  /// x y z thx thy thz (model unit, rad): T_FP, the platform in the fixture's frame
  /// (residuals.hpp's fixture_pose).
  std::array<double, 6> fixture{};
  int line = 0;     ///< where it came from (log line), for messages
  int samples = 1;  ///< frames averaged into `counts` (still_poses)
  /// Their scatter: the standard deviation of one frame's counts about the mean, pooled
  /// over the nine pots (still_poses; 0 for a single frame).
  double spread_counts = 0;
};

/// What the residuals compare: branch-end distances with the platform's edges (eqs.
/// 5.9-5.11; every pose), platform poses with the fixture poses (eq. 5.6; the poses that
/// have one), or both.
enum class Objective : int { distances, fixture, both };

/// What calibrate() and assess() solve for and how.
struct Options {
  std::array<bool, parameter_count> free{};    ///< see free_parameters()
  Objective objective = Objective::distances;  ///< which residuals
  bool fixture_mount = false;                  ///< estimate the fixture's mounting pose T_0F (6 nuisance parameters)
  double orientation_weight = 1.0;             ///< w of eq. 5.6 (model unit per radian)
  bool has_edges = false;                      ///< use `edges` (e.g. measured on a CMM, D.3) instead of the model's
  Vector3<double> edges{0, 0, 0};              ///< AB, BC, AC (model unit)
  double pivot_counts = 2048;                  ///< mid-span reading (gains move about it)
  int max_iterations = 200;                    ///< Levenberg-Marquardt iterations per solve
  /// Starts tried when the first does not reach the noise floor's neighbourhood: the start,
  /// then staged solves (sensor mid-angles, then sensors, then all) from gain scalings.
  int max_starts = 8;
  double rank_tolerance = 1e-7;  ///< singular values below this times the largest are null
  bool huber = false;            ///< robust (Huber) loss with scale `loss_scale`
  double loss_scale = 0.05;      ///< model unit
};

/// Statistics of one edge's distance errors over the poses (model unit; all 0 for no poses).
struct EdgeStats {
  /// min, max, mean, and the sample standard deviation (0 for one pose).
  ///@{
  double min = 0, max = 0, mean = 0, std = 0;
  ///@}
};

/// How well the poses determine the free parameters (and the mounting pose, if estimated):
/// the SVD of the residuals' Jacobian with each column scaled to unit norm.
struct Identifiability {
  int rank = 0;                         ///< numerical rank of the column-scaled Jacobian
  std::vector<double> singular_values;  ///< of the column-scaled Jacobian of the free parameters, descending
  double condition_number = std::numeric_limits<double>::infinity();  ///< over the identifiable part
  /// Observability indices over the identifiable part (Nahvi and Hollerbach 1996):
  /// O1 = (s_1 ... s_r)^(1/r) / sqrt(poses), O2 = s_r / s_1, O3 = s_r, O4 = s_r^2 / s_1
  /// (the noise amplification index).
  ///@{
  double O1 = 0, O2 = 0, O3 = 0, O4 = 0;
  ///@}
  /// The undetermined directions, one string each: "n_A - 0.0045 h_A + 1.2 offset_A3" is
  /// the direction of unit change in n_A with those changes in the others (model units).
  std::vector<std::string> not_identifiable;
  /// Per parameter index: true if it is free and has a component in the null space.
  std::array<bool, parameter_count> undetermined{};
};

/// What calibrate() found. Error and cost figures are in the model unit (squared for costs).
struct Result {
  Model<double> model;     ///< the calibrated model
  bool converged = false;  ///< solver converged, the result is physical (gains kept their sign and size)
  std::string message;     ///< how it ended (solver report, or why not converged)
  int iterations = 0;      ///< LM iterations of the accepted run
  int starts = 0;          ///< starts tried
  /// 1/2 sum of squared residuals at the start and at the solution.
  ///@{
  double initial_cost = 0, final_cost = 0;
  ///@}
  std::array<bool, parameter_count> free{};          ///< Options::free
  std::array<double, parameter_count> values{};      ///< every parameter of `model`
  std::array<double, parameter_count> std_errors{};  ///< free ones (NaN for fixed)
  std::array<double, mount_size> mount{};            ///< fixture mounting pose (rx ry rz x y z), if estimated
  Identifiability identifiability;                   ///< at the solution
  /// Distance errors AB, BC, AC at the start and at the solution, whatever the objective.
  ///@{
  std::array<EdgeStats, 3> before, after;
  ///@}
  /// The same per pose, in the order of the poses.
  ///@{
  std::vector<std::array<double, 3>> errors_before, errors_after;
  ///@}
  int free_count = 0;  ///< free coordinates solved for: free parameters, plus 6 with the mount
};

/// Branch-end distance errors (AB, BC, AC) of each pose for `model` (no solving).
std::vector<std::array<double, 3>> distance_errors(const Model<double>& model, const std::vector<PoseSample>& poses,
                                                   const Vector3<double>& edges);
/// Their statistics per edge.
std::array<EdgeStats, 3> edge_stats(const std::vector<std::array<double, 3>>& errors);

/// The identifiability of the free parameters on `poses` at `start`, without solving: is
/// this pose set good enough (rank, condition number)? Same input checks as calibrate().
Identifiability assess(const Model<double>& start, const std::vector<PoseSample>& poses, const Options& options);

/// Calibrates `start` on `poses`. Throws CalibrationError for input it cannot use: no
/// poses, non-finite counts, fewer residuals than free parameters, fixture objective
/// without fixture poses, nothing free.
Result calibrate(const Model<double>& start, const std::vector<PoseSample>& poses, const Options& options);

}  // namespace parakin::calibration
