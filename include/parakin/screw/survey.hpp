// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// An empirical Table 3.1: for an actuation layout, which line-dependency cases occur in the
/// workspace of a model. For each set S of the layout's lines whose dependency could take
/// the system below order six (|S| - rank(S) >= n - 5 is not excluded by the bound that
/// lines through one or two branch ends impose), the singular values of S that must vanish
/// are driven to zero by Nelder-Mead over the platform pose from random reachable starts
/// (random working modes; each branch keeps the inverse solution nearest its start). Where
/// they reach zero, the configuration is classified (cases.hpp). A case not found may still
/// exist (the search is local); a case found is exhibited by the configuration returned.
/// Each configuration reached is named twice: by the minimal sets (classify_uncertainty)
/// and as the thesis names it (classify_thesis). survey_four_layout does the same for the
/// 3-4 form of chapter 4 (Table 4.1's 3-4 column).
/// Not real-time code: it allocates. Compiled in parakin::analysis (src/screw/survey.cpp):
/// link it to call these.

#include <array>
#include <cstdint>
#include <vector>

#include "parakin/screw/cases.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"

namespace parakin {

/// How hard survey_layout() and survey_four_layout() search, and where.
struct SurveyOptions {
  int starts = 6;           ///< random starting poses per line set
  int evaluations = 1500;   ///< Nelder-Mead budget per start
  double reached = 1e-8;    ///< vanishing singular values below this: dependency reached
  double tolerance = 1e-6;  ///< rank and classification tolerance at the end
  /// A finding counts only if classifying with `margin` as the tolerance names the same
  /// cases: a set only nearly dependent (the search approaching it without reaching it) or
  /// a pitch only nearly zero would change the name.
  double margin = 1e-3;
  /// Platform positions are sampled in the box centre +- half (F0, model unit).
  ///@{
  Vector3<double> centre{0, 0, 0};
  Vector3<double> half{3, 3, 4};
  ///@}
  std::uint64_t seed = 1;  ///< of the random starts: one seed, one result
};

/// A case found, with the configuration that shows it (B branches: 3, or 4 for the 3-4 form).
template <int B>
struct SurveyFindingOf {
  LineCase kind = LineCase::c5b;                    ///< the case found
  Pose<double> T_0P;                                ///< the platform pose, F_P in F0 (model unit)
  std::array<Vector3<double>, std::size_t(B)> q{};  ///< the joint values there, branch-major
  double smallest = 0;                              ///< the vanishing singular values reached (RMS)
};
/// A finding of a three-branch survey.
using SurveyFinding = SurveyFindingOf<3>;

/// What a survey found (B branches: 3, or 4 for the 3-4 form).
template <int B>
struct SurveyResultOf {
  std::vector<SurveyFindingOf<B>> findings;         ///< minimal-set names: one per case found (the first)
  std::vector<SurveyFindingOf<B>> thesis_findings;  ///< the same configurations named as the thesis does
  double min_index = 1;                             ///< smallest index seen over the whole search
  int ambiguous = 0;                                ///< dependencies reached whose name depends on the tolerance
  /// Searches (line set, target) and local minimisations run.
  ///@{
  int sets = 0, minimisations = 0;
  ///@}
};
/// The result of a three-branch survey.
using SurveyResult = SurveyResultOf<3>;

/// The survey of one layout of a three-branch model (survey.hpp).
SurveyResult survey_layout(const Model<double>& model, const Data<double>& data, const Actuated& actuated,
                           const SurveyOptions& opt = {});

/// A 3-4 form built from a three-branch model (the thesis example for Table 4.1's 3-4
/// column): a copy of branch 0 with its base turned by `dphi` about the base normal (its base
/// angle phi + dphi) and sharing branch 0's spherical joint; branches 1 and 2 of the model
/// are branches 2 and 3 of the 3-4 form.
FourBranchModel<double> concurrent_fourth_branch(const Model<double>& model, double dphi);

/// The survey of one layout of the 3-4 form (thesis 4.3, Table 4.1): branches 0 and 1 are the
/// concurrent pair.
SurveyResultOf<4> survey_four_layout(const FourBranchModel<double>& model, const FourBranchData<double>& data,
                                     const FourActuated& actuated, const SurveyOptions& opt = {});

}  // namespace parakin
