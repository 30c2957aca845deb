// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The fault monitor's options (monitor.hpp), shared by its parts: detection statistics
/// (detection.hpp), isolation (isolation.hpp) and pose (pose.hpp).

#include <array>
#include <limits>

#include "parakin/fault/checks.hpp"
#include "parakin/fault/parity.hpp"

namespace parakin::fault {

/// Configuration of a Monitor: the sensors' noise, the tests' probabilities and the cost
/// of a cycle. Joint index order k = 3 * branch + joint (parity.hpp).
struct MonitorOptions {
  /// Standard deviation of one reading of each potentiometer (joint index order), counts.
  std::array<double, joint_count> noise_counts{{0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7}};
  bool quantised = true;      ///< readings are whole counts: adds 1/12 count^2 of variance
  double false_alarm = 1e-7;  ///< per-sample false-alarm probability of each test
  /// Probability that the true single-fault explanation fails its eight-reading test.
  double isolation_miss = 1e-3;
  /// Model error: standard deviation of each platform edge closure, model length unit (e.g.
  /// from a calibration's residuals). Enters the tests and, as independent branch-end errors
  /// of edge_sigma / sqrt(2) per axis, the pose covariance.
  double edge_sigma = 0;
  /// Windowed bias test (window.hpp): the generalised likelihood ratio of a constant bias on
  /// each reading from the evidence of the last `window_cycles` cycles summed coherently,
  /// the largest of the nine tested at false_alarm / 9 per sample (chi-square 1). Detects a
  /// bias within ten cycles with 99.9% probability from a noncentrality of 7.75 per cycle
  /// (held still), against 16.7 for the single-sample test; the model error
  /// (window_edge_sigma) counts as the same in every cycle of the window. Off: the
  /// single-sample test alone (and the flag without it).
  bool windowed = true;
  /// Cycles of the windowed bias test (1..window_capacity; 10: 10 ms at 1 kHz).
  int window_cycles = 10;
  /// Model error the windowed test allows for, as the standard deviation of each edge
  /// closure (model unit), counted as the same in every cycle of the window; negative: use
  /// edge_sigma. A coherent sum is hurt by the model error's largest values, not its RMS.
  double window_edge_sigma = -1;
  int confirm_samples = 3;  ///< agreeing isolations before a consistency finding latches
  /// A reading latched because its signal was gone (missing, out of span) is taken back
  /// after passing every hardware check this many samples in a row (100 ms at 1 kHz); the
  /// parity test then judges it again. 0: such latches stay until clear(). Latches on a
  /// wrong value (consistency, frozen, jump) always stay until clear().
  int reinstate_samples = 100;
  /// Eight-reading least-squares solves per isolating cycle at least (the hypotheses the
  /// linearised w-tests rank best; every hypothesis the linear test does not reject clearly
  /// is solved too). 9: all.
  int isolation_solves = 3;
  /// Bias (counts) for which the geometric sensitivity of each reading is judged: a reading
  /// is flagged insensitive where a bias this large could be missed or confused.
  double insensitive_bias_counts = 20;
  /// Cycles of evidence the confusion flag allows for: a reading is flagged where the
  /// platform's motion over about this many cycles (the separation each cycle gives,
  /// averaged with exponential weights over the window) would not separate its fault from
  /// another reading's (500 ms at 1 kHz). A platform held still is judged by its pose alone.
  int insensitive_window = 500;
  /// Cycles between closed-form refreshes of the assembly modes while a reading is set
  /// aside (in between, the tracked mode is continued by least squares).
  int mode_refresh_cycles = 20;
  /// Spreads the heavy work of a faulty episode over cycles, for a small target's worst
  /// cycle (firmware; docs/fault-monitor.md, "Cycle schedule"): a cycle that isolates (the
  /// eight-reading hypotheses solved) runs no closed form, the pose of the reading it names
  /// being that hypothesis's least-squares solution; the closed-form choice of the modes for
  /// the readings set aside runs on the cycle after the latch; and a cycle that isolates or
  /// runs the closed form polishes with ml_iterations steps. Off: each cycle does all of its
  /// work.
  bool bounded_cycle = false;
  /// Gauss-Newton steps of the maximum-likelihood polish (one reaches the Cramer-Rao bound
  /// from the closed form: the second changes the pose by noise squared).
  int ml_iterations = 1;
  /// The same with readings latched: the closed form of fewer readings starts farther from
  /// the maximum-likelihood pose (one step: FT NEES 4.3 after a stuck pot; three: 3.05).
  /// Isolating cycles keep ml_iterations, within their time budget.
  int degraded_ml_iterations = 3;
  /// Largest sqrt(trace) of the position covariance (model unit) of a pose still reported;
  /// beyond it the mode is lost. None by default: near a singularity of the readings in use
  /// the pose comes with the large covariance that says so.
  double max_position_sigma = std::numeric_limits<double>::infinity();
  /// Another assembly mode closer than this (model unit) may be the true one (near a
  /// tangency continuity cannot tell): its offset is added to the position covariance.
  double mode_ambiguity = 0.5;
  /// Tolerance on the joint limits of solved joints (rad or model unit).
  double limit_tolerance = 0.05;
  ChannelCheckOptions checks;  ///< the hardware checks (checks.hpp)
  /// Start-up choice among assembly modes with no tracked pose: with has_rest, the mode
  /// nearest `rest` (T_0P, model unit) when it is nearer than `rest_ratio` times the next
  /// one; otherwise the pose is unknown.
  ///@{
  bool has_rest = false;
  Pose<double> rest;
  double rest_ratio = 0.5;
  ///@}
};

/// Variance of one reading of potentiometer k (joint index order), counts^2: its noise and,
/// for whole-count readings, the quantisation's 1/12.
inline double reading_variance(const MonitorOptions& o, int k) {
  return o.noise_counts[k] * o.noise_counts[k] + (o.quantised ? 1.0 / 12.0 : 0.0);
}

}  // namespace parakin::fault
