// SPDX-License-Identifier: BSD-3-Clause
// parakin screws / survey (docs/cli.md, docs/screw-theory.md).
//
//   parakin screws (--model NAME | --model-file FILE) (--actuated 3-3-2 | --actuated-joints 111/110/011)
//                  [--tolerance X]
//   parakin survey (--model NAME | --model-file FILE) [--quick] [--symmetric] [--form 3-4] [--starts N] [--seed S]
//
// screws reads one JSON object per line, {"rpy": [phi_z, theta_y, psi_x], "position": [x, y, z]}
// (the platform pose; each branch takes its first inverse solution inside the joint limits)
// or {"joints": 3x3}, and writes {"rank", "singular_values", "index", "cases", "thesis_cases", "twists",
// "degenerate"}. survey searches the workspace for the dependency cases of every actuation
// layout and prints the result beside the thesis's Table 3.1, named as the thesis does and
// by the minimal sets; --form 3-4 surveys the 3-4 form built from the model (a fourth branch
// concurrent with the first) beside Table 4.1's 3-4 column.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "json_lines.hpp"
#include "parakin/estimation/options.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/screw/survey.hpp"

namespace parakin::cli {
namespace {

/// What a line-dependency case means, in words (screw/cases.hpp, docs/screw-theory.md).
const char* case_meaning(LineCase c) {
  switch (c) {
    case LineCase::c1:
      return "Case 1: lines of the dependent set are collinear";
    case LineCase::c2b:
      return "Case 2b: lines of the dependent set lie in one plane through one point (a flat pencil)";
    case LineCase::c3a:
      return "Case 3a: lines of the dependent set lie on one ruling of a hyperboloid (a regulus)";
    case LineCase::c3b:
      return "Case 3b: lines of the dependent set form two flat pencils sharing a line";
    case LineCase::c3c:
      return "Case 3c: lines of the dependent set pass through one point (a bundle)";
    case LineCase::c3d:
      return "Case 3d: lines of the dependent set lie in one plane (a planar field)";
    case LineCase::c4a:
      return "Case 4a: lines of the dependent set form a general congruence (they meet no two real lines)";
    case LineCase::c4b:
      return "Case 4b: lines of the dependent set all meet two skew lines";
    case LineCase::c4c:
      return "Case 4c: lines of the dependent set form a parabolic congruence (two met lines coincide)";
    case LineCase::c4d:
      return "Case 4d: lines of the dependent set lie in one plane or pass through one point of it";
    case LineCase::c5a:
      return "Case 5a: the lines are reciprocal to one screw of non-zero pitch (a general complex)";
    case LineCase::c5b:
      return "Case 5b: the lines all meet one line, or are parallel to one plane (a special complex)";
  }
  return "";
}

/// Where the conditioning index stands against hcd's near-uncertainty flag (estimation::Settings).
std::string index_against_hcd(double index) {
  const estimation::Settings hcd;
  char b[240];
  if (index < hcd.near_uncertainty)
    std::snprintf(b, sizeof b, "index %.3g below hcd's near_uncertainty %.3g: hcd flags this pose near an uncertainty",
                  index, hcd.near_uncertainty);
  else if (index <= hcd.near_uncertainty_clear)
    std::snprintf(b, sizeof b,
                  "index %.3g between hcd's near_uncertainty %.3g and near_uncertainty_clear %.3g: a flag raised "
                  "nearer the uncertainty stays up here",
                  index, hcd.near_uncertainty, hcd.near_uncertainty_clear);
  else
    std::snprintf(b, sizeof b, "index %.3g above hcd's near_uncertainty_clear %.3g: not near an uncertainty", index,
                  hcd.near_uncertainty_clear);
  return b;
}

Actuated parse_joints_layout(const std::string& s) {
  Actuated a{};
  if (!parse_sensed_pattern(s, a))
    throw UsageError(
        "--actuated-joints: expected three groups of three 0/1 separated by '/', e.g. 111/110/011, got \"" + s + "\"");
  return a;
}

std::string layout_name(const Actuated& a) { return sensed_pattern(a); }

std::string counts_name(const Actuated& a) {
  return std::to_string(sensed_count(a, 0)) + "-" + std::to_string(sensed_count(a, 1)) + "-" +
         std::to_string(sensed_count(a, 2));
}

/// The layout from --actuated (counts, the first n_i joints of each branch by default) and/or
/// --actuated-joints (explicit; its counts must then agree).
Actuated resolve_layout(const std::string& counts, const std::string& joints) {
  Actuated a{};
  if (!joints.empty()) {
    a = parse_joints_layout(joints);
  } else if (!counts.empty()) {
    if (counts.size() != 5 || counts[1] != '-' || counts[3] != '-')
      throw UsageError("--actuated: expected n1-n2-n3 with each n in 1..3, e.g. 3-3-2, got \"" + counts + "\"");
    for (int i = 0; i < 3; ++i) {
      const char c = counts[2 * i];
      if (c < '1' || c > '3')
        throw UsageError("--actuated: branch count '" + std::string(1, c) + "' is not 1, 2 or 3 in \"" + counts + "\"");
      for (int j = 0; j < c - '0'; ++j) a[i][j] = true;
    }
  } else {
    throw UsageError("screws: give --actuated n1-n2-n3 or --actuated-joints 111/110/011");
  }
  if (!joints.empty() && !counts.empty() && counts_name(a) != counts)
    throw UsageError("--actuated " + counts + " disagrees with --actuated-joints " + joints + " (" + counts_name(a) +
                     ")");
  for (int i = 0; i < 3; ++i)
    if (sensed_count(a, i) == 0)
      throw UsageError("actuation " + layout_name(a) + ": branch " + std::to_string(i) +
                       " has no actuated joint (3.1.2: every branch needs one)");
  if (sensed_count(a, 0) + sensed_count(a, 1) + sensed_count(a, 2) < 6)
    throw UsageError("actuation " + layout_name(a) + ": fewer than six actuated joints");
  return a;
}

Json screws_line(const Model<double>& model, const Data<double>& data, const Actuated& layout, double tolerance,
                 const Json& in) {
  Joints<double> q;
  if (in.is_object() && in.contains("joints")) {
    check_keys(in, {"joints", "id"});
    const Json& jq = in["joints"];
    check_array(jq, 3, "joints");
    for (int i = 0; i < 3; ++i) q[i] = vector3(jq[i], "joints[" + std::to_string(i) + "]");
  } else {
    check_keys(in, {"rpy", "position", "id"});
    Pose<double> T_0P;
    T_0P.R = rotation_from_rpy(vector3(require(in, "rpy"), "rpy"));
    T_0P.p = vector3(require(in, "position"), "position");
    for (int i = 0; i < 3; ++i) {
      StaticVector<Vector3<double>, 8> s;
      branch_inverse(model, data, i, Vector3<double>(T_0P * model.branches[i].attachment_P), s, true);
      if (s.empty())
        throw LineError("branch " + model.branches[i].name + " cannot reach the pose within its joint limits");
      q[i] = s[0];
    }
  }
  WrenchSystem<double> ws;
  wrench_system(model, data, q, layout, ws, tolerance);
  WrenchAnalysis<double> a;
  analyse(ws, a, tolerance);
  StaticVector<CaseReport, 16> cases, thesis_cases;
  classify_uncertainty(ws, cases, tolerance);
  classify_thesis(ws, thesis_cases, tolerance);
  const auto case_names = [](const StaticVector<CaseReport, 16>& found) {
    Json names = Json::array();
    for (const CaseReport& c : found) {
      const Json name = to_string(c.kind);
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    return names;
  };
  Json out;
  out["rank"] = a.rank;
  Json sv = Json::array();
  for (int k = 0; k < 6; ++k) sv.push_back(a.singular_values[k]);
  out["singular_values"] = std::move(sv);
  out["index"] = a.index;
  out["cases"] = case_names(cases);
  out["thesis_cases"] = case_names(thesis_cases);
  Json meaning = Json::array();
  for (const Json& name : out["cases"])
    for (const CaseReport& c : cases)
      if (name == to_string(c.kind)) {
        meaning.push_back(std::string(case_meaning(c.kind)) +
                          ": with the actuators locked the platform can still move along the twists listed");
        break;
      }
  out["meaning"] = std::move(meaning);
  out["index_against_hcd"] = index_against_hcd(a.index);
  Json tw = Json::array();
  for (const Screw<double>& t : a.twists) {
    const ScrewAxis<double> ax = screw_axis(t, tolerance);
    Json j;
    j["axis"] = to_json(ax.direction);
    j["point"] = to_json(ax.point);
    j["pitch"] = ax.infinite_pitch ? Json(nullptr) : Json(ax.pitch);  // null: a pure translation
    tw.push_back(std::move(j));
  }
  out["twists"] = std::move(tw);
  out["degenerate"] = Json::array({ws.degenerate[0], ws.degenerate[1], ws.degenerate[2]});
  return out;
}

// --- survey -------------------------------------------------------------------------

constexpr int kCases = 12;
constexpr int kColumns = 6;
const char* const kColumnNames[kColumns] = {"2-2-2", "3-2-1", "3-2-2", "3-3-1", "3-3-2", "3-3-3"};
/// Table 3.1: rows 1, 2b, 3a, 3b, 3c, 3d, 4a, 4b, 4c, 4d, 5a, 5b; columns as kColumnNames.
const char* const kThesisTable[kCases] = {"xx----", "xxxx--", "------", "xx----", "xxxx--", "xxxx--",
                                          "------", "xx----", "------", "xxxx--", "x-----", "xxxxx-"};

int column_of(const Actuated& a) {
  std::array<int, 3> n{sensed_count(a, 0), sensed_count(a, 1), sensed_count(a, 2)};
  std::sort(n.begin(), n.end());
  const int key = 100 * n[2] + 10 * n[1] + n[0];
  switch (key) {
    case 222:
      return 0;
    case 321:
      return 1;
    case 322:
      return 2;
    case 331:
      return 3;
    case 332:
      return 4;
    case 333:
      return 5;
    default:
      return -1;
  }
}

struct SurveySettings {
  bool quick = false;
  bool symmetric = false;
  std::string form = "3";
  int starts = 2;
  unsigned long long seed = 1;
};

/// One table of found cases: rows the cases, columns the layout classes; each cell "found
/// here / thesis". Returns the cells found where the thesis says impossible.
int print_table(const char* title, const std::vector<std::string>& columns, const std::vector<std::string>& thesis,
                const std::vector<std::array<bool, kCases>>& found, const std::vector<bool>& surveyed) {
  std::printf("%s\n%-8s", title, "Case");
  for (const std::string& c : columns) std::printf(" | %-7s", c.c_str());
  std::printf("\n");
  int contradictions = 0;
  for (int r = 0; r < kCases; ++r) {
    std::printf("%-8s", (std::string("Case ") + to_string(LineCase(r))).c_str());
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const char t = thesis[r][c];
      const char here = !surveyed[c] ? '.' : found[c][r] ? 'x' : '-';
      contradictions += here == 'x' && t == '-';
      std::printf(" | %c / %c  ", here, t == 'x' ? 'x' : '-');
    }
    std::printf("\n");
  }
  return contradictions;
}

struct Tally {
  std::vector<std::array<bool, kCases>> found, thesis_found;
  std::vector<std::vector<std::string>> witnesses;  // per column, thesis names then minimal
  std::vector<double> min_index;
  std::vector<bool> surveyed;
  int ambiguous = 0;
  explicit Tally(std::size_t columns)
      : found(columns), thesis_found(columns), witnesses(columns), min_index(columns, 1.0), surveyed(columns, false) {}

  template <int B>
  void add(std::size_t col, const std::string& layout, const SurveyResultOf<B>& r) {
    surveyed[col] = true;
    ambiguous += r.ambiguous;
    min_index[col] = std::min(min_index[col], r.min_index);
    for (const bool thesis : {true, false})
      for (const SurveyFindingOf<B>& f : thesis ? r.thesis_findings : r.findings) {
        (thesis ? thesis_found : found)[col][int(f.kind)] = true;
        const Vector3<double> rpy = rpy_from_rotation(f.T_0P.R);
        char buf[200];
        std::snprintf(buf, sizeof buf, "%-7s Case %-3s %s at rpy (%.4f, %.4f, %.4f) position (%.4f, %.4f, %.4f)",
                      thesis ? "thesis" : "minimal", to_string(f.kind), layout.c_str(), rpy[0], rpy[1], rpy[2],
                      f.T_0P.p[0], f.T_0P.p[1], f.T_0P.p[2]);
        witnesses[col].push_back(buf);
      }
  }

  void print(const std::vector<std::string>& columns, const std::vector<std::string>& thesis, const char* table) {
    const std::string a = std::string("Named as the thesis names them; each cell: found here / ") + table;
    const std::string b = std::string("Named by the minimal dependent sets; each cell: found here / ") + table;
    const int ct = print_table(a.c_str(), columns, thesis, thesis_found, surveyed);
    std::printf("%-8s", "min idx");
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (surveyed[c])
        std::printf(" | %-7.1e", min_index[c]);
      else
        std::printf(" | %-7s", "");
    }
    std::printf("\n\n");
    const int cm = print_table(b.c_str(), columns, thesis, found, surveyed);
    std::printf(
        "\nFound where %s says impossible: %d cell(s) named as the thesis does, %d by minimal sets. "
        "Dependencies reached but named differently at tolerances 1e-6 and 1e-3 (not counted): %d.\n\n"
        "Witnesses (first per layout):\n",
        table, ct, cm, ambiguous);
    for (std::size_t c = 0; c < columns.size(); ++c)
      for (const std::string& w : witnesses[c]) std::printf("  %s: %s\n", columns[c].c_str(), w.c_str());
    std::fflush(stdout);
  }
};

/// Table 4.1's 3-4 column, rows as kThesisTable.
const char* const kThesisTable34[kCases] = {"-", "-", "-", "-", "x", "x", "-", "x", "-", "x", "x", "x"};

int run_survey_34(const Model<double>& model, const SurveySettings& settings) {
  const FourBranchModel<double> four = concurrent_fourth_branch(model, Constants<double>::pi());
  const FourBranchData<double> data(four);
  SurveyOptions opt;
  opt.starts = settings.starts;
  opt.seed = settings.seed;
  Tally tally(1);
  std::vector<FourActuated> layouts;
  for (int bits = 0; bits < 81; ++bits) {
    FourActuated a;
    for (int i = 0, b = bits; i < 4; ++i, b /= 3) {
      a[i] = {true, true, true};
      a[i][b % 3] = false;
    }
    // --quick: the second joints passive everywhere (bits 40) or the third (bits 80).
    if (!settings.quick || bits == 40 || bits == 80) layouts.push_back(a);
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (const FourActuated& a : layouts) {
    std::string name;
    for (int i = 0; i < 4; ++i) {
      if (i) name += '/';
      for (int j = 0; j < 3; ++j) name += a[i][j] ? '1' : '0';
    }
    tally.add(0, name, survey_four_layout(four, data, a, opt));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "Survey of the 3-4 form of model \"%s\" (a fourth branch concurrent with branch %s, its base turned by "
      "pi): %zu layouts of 2-2-2-2 actuation, %d starts per search, seed %llu, %.0f s\n\n",
      model.name.c_str(), model.branches[0].name.c_str(), layouts.size(), settings.starts, settings.seed, seconds);
  tally.print({"3-4"}, {kThesisTable34, kThesisTable34 + kCases}, "Table 4.1");
  flush_stdout();
  return 0;
}

int run_survey(const Model<double>& model, const SurveySettings& settings) {
  if (settings.form == "3-4") return run_survey_34(model, settings);
  const Data<double> data(model);
  std::vector<Actuated> layouts;
  if (settings.quick) {
    // The layouts of the examples of 3.3.2: first and third joints everywhere (Cases 1,
    // 2b, 3c, 3d, 4b, 5b), the 3-2-1 of Case 4d, and one each of 3-3-2 and 3-3-3.
    for (const char* s : {"101/101/101", "111/110/010", "111/111/101", "111/111/111"})
      layouts.push_back(parse_joints_layout(s));
  } else {
    for (int bits = 0; bits < 512; ++bits) {
      Actuated a{};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a[i][j] = (bits >> (3 * i + j)) & 1;
      // With three-fold symmetry a layout and its cyclic rotations (branch i -> i+1) are the
      // same mechanism: keep the one with the smallest bit pattern.
      const int rot1 = ((bits & 0x3f) << 3) | (bits >> 6), rot2 = ((bits & 0x7) << 6) | (bits >> 3);
      if (settings.symmetric && (rot1 < bits || rot2 < bits)) continue;
      if (column_of(a) >= 0) layouts.push_back(a);
    }
  }
  SurveyOptions opt;
  opt.starts = settings.starts;
  opt.seed = settings.seed;
  Tally tally(kColumns);
  const auto t0 = std::chrono::steady_clock::now();
  for (const Actuated& a : layouts)
    tally.add(std::size_t(column_of(a)), layout_name(a), survey_layout(model, data, a, opt));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "Survey of model \"%s\": %zu actuation layouts, %d starts per search, seed %llu, %.0f s\n"
      "(x possible, - impossible, . not surveyed)\n\n",
      model.name.c_str(), layouts.size(), settings.starts, settings.seed, seconds);
  tally.print({kColumnNames, kColumnNames + kColumns}, {kThesisTable, kThesisTable + kCases}, "Table 3.1");
  flush_stdout();
  return 0;
}

}  // namespace

void add_screw_commands(CLI::App& app, Subcommands& out) {
  struct Options {
    ModelChoice screws_model, survey_model;
    std::string actuated, actuated_joints;
    double tolerance = 1e-6;
    SurveySettings survey;
  };
  auto o = std::make_shared<Options>();

  CLI::App* cmd = app.add_subcommand(
      "screws",
      "Uncertainty analysis of an actuation layout (rank, singular values, index, cases, unconstrained "
      "twists). In: {\"rpy\": [...], \"position\": [...]} or {\"joints\": 3x3}");
  add_model_options(cmd, o->screws_model);
  cmd->add_option("--actuated", o->actuated, "Actuated joints per branch n1-n2-n3 (the first n_i joints), e.g. 3-3-2")
      ->type_name("N-N-N");
  cmd->add_option("--actuated-joints", o->actuated_joints, "Actuated joints, 1 per joint, branches separated by '/'")
      ->type_name("111/110/011");
  cmd->add_option("--tolerance", o->tolerance,
                  "Relative tolerance of rank and case decisions (singular values over the largest, distances over "
                  "the platform radius); default 1e-6")
      ->type_name("X")
      ->check(finite_non_negative);
  out.push_back({cmd, [o] {
                   const Actuated layout = resolve_layout(o->actuated, o->actuated_joints);
                   const Model<double> model = load_model(o->screws_model, "screws");
                   const Data<double> data(model);
                   return run_lines(std::cin,
                                    [&](const Json& in) { return screws_line(model, data, layout, o->tolerance, in); });
                 }});

  CLI::App* survey = app.add_subcommand(
      "survey", "Search the workspace for the line-dependency cases of every actuation layout (thesis Table 3.1)");
  add_model_options(survey, o->survey_model);
  survey->add_flag("--quick", o->survey.quick,
                   "Only the layouts of the examples of thesis 3.3.2 (with --form 3-4: two layouts)");
  survey
      ->add_option("--form", o->survey.form,
                   "3 (default): the three-branch layouts, Table 3.1; 3-4: the 3-4 form built from the model "
                   "(a fourth branch sharing branch 1's spherical joint, its base turned by pi), 2-2-2-2 actuation, "
                   "Table 4.1")
      ->type_name("FORM")
      ->check(CLI::IsMember({"3", "3-4"}));
  survey->add_flag("--symmetric", o->survey.symmetric,
                   "The model is three-fold symmetric (the example): one layout of each cyclic class of branch "
                   "rotations");
  survey->add_option("--starts", o->survey.starts, "Random starts per search (default 2)")
      ->type_name("N")
      ->check(integer_in(1, 1000));
  survey->add_option("--seed", o->survey.seed, "Random seed (default 1)")
      ->type_name("S")
      ->check(integer_in(0, LLONG_MAX));
  out.push_back({survey, [o] { return run_survey(load_model(o->survey_model, "survey"), o->survey); }});
}

}  // namespace parakin::cli
