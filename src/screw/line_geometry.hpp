// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The line geometry that the case classifier (cases.cpp) and the survey (survey.cpp) share.
// Private to parakin::analysis: lines in units of L, moments about the centre (LineSet).

#include "parakin/screw/cases.hpp"

namespace parakin::detail {

int popcount(unsigned m);

/// The lines of `mask`, compacted, each branch's directions made orthonormal.
Lines columns(const LineSet& s, unsigned mask);

/// Largest distance (over L) of the lines of `mask` from their least-squares common point;
/// 0 for parallel lines (a point at infinity).
double concurrency_residual(const LineSet& all, unsigned mask);

/// Largest distance (over L, and sine) of the lines of `mask` from their best common plane.
double coplanarity_residual(const LineSet& all, unsigned mask);

/// Zero-pitch form of scaled twists {v_c; L omega}: proportional to omega . v_c for x = y.
double pitch_form(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y);

/// The zero-pitch form on the 2-system spanned by scaled twists x, y.
Eigen::Matrix2d pitch_matrix(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Matrix<double, 6, 1>& y);

}  // namespace parakin::detail
