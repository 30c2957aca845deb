// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The calibration report: one self-contained HTML page (inline SVG, no scripts, no external
// files) with the branch-end distance errors per pose before and after (thesis Figs.
// 5.10-5.26), their histograms, the parameter table with standard errors and
// identifiability flags, and the Jacobian's singular values.

#include <string>

#include "parakin/calibration/calibrate.hpp"

namespace parakin::cli {

std::string calibration_report_html(const Model<double>& start, const calibration::Result& r, const std::string& log);

}  // namespace parakin::cli
