// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The calibration verdict (what `parakin calibrate` prints, docs/calibration.md "The verdict")
// and the report: one self-contained HTML page (inline SVG, no scripts, no external files)
// that leads with the verdict and the next step, then the branch-end distance errors per
// pose before and after (thesis Figs. 5.10-5.26), their histograms, the parameter table with
// standard errors and identifiability, and the Jacobian's singular values.

#include <array>
#include <string>
#include <vector>

#include "parakin/calibration/calibrate.hpp"

namespace parakin::cli {

/// The condition number above which a pose set is not trusted to determine its parameters
/// (capture's `good`, calibrate's over-fitting check; docs/calibration.md).
constexpr double condition_number_bar = 1000;

/// The least share of a pot's span a pose set should cover (capture's `good`, calibrate's advice).
constexpr double min_coverage = 0.1;

/// x with three significant digits, for what a person reads.
std::string three_digits(double x);

/// A calibrated model scored on poses: RMS branch-end distance error against the noise
/// floor, the RMS the sensor noise alone gives a perfect model on the same poses.
struct Score {
  std::string source;  ///< the log, or "k-fold (K folds)"
  std::size_t poses = 0;
  double rms = 0, floor = 0;
  double ratio() const { return floor > 0 ? rms / floor : 0; }
};

struct Verdict {
  std::string model, level, unit;
  std::size_t poses = 0;
  int free = 0, rank = 0;
  Score fit;                    ///< floor: after fitting `rank` parameters (fewer degrees of freedom)
  std::vector<Score> held_out;  ///< --validate, --folds
  double condition_number = 0;
  /// Per parameter: fixed by convention (null on any pose set: the data type cannot see
  /// it), or not determined by these poses (more or other poses would).
  std::array<bool, calibration::parameter_count> gauge{}, undetermined{};
  int gauge_count = 0, undetermined_count = 0;
  double noise_counts = 0, edge_sigma_m = 0;
  int samples_per_pose = 0;
  std::vector<std::string> warnings;  ///< over-fitting: nothing written without --force
  std::vector<std::string> next;      ///< what to do next
  std::string text() const;           ///< the lines calibrate prints
};

std::string calibration_report_html(const Model<double>& start, const calibration::Result& r, const Verdict& v,
                                    const std::string& log);

}  // namespace parakin::cli
