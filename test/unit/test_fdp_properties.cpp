// SPDX-License-Identifier: BSD-3-Clause
// Property suite of the closed-form FDP (kinematics/fdp.hpp), thesis chapter 2 and
// appendix B: Table 2.7, soundness (every returned mode is a valid assembly and the true
// pose is among them), completeness against an independent dense scan (test/support/
// scan.hpp, forward kinematics only), the degenerate ring case of 6.3.1, noise, and the
// float / ceres::Jet instantiations. Fixed seeds throughout.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"
#include "support/checks.hpp"
#include "support/designs.hpp"
#include "support/scan.hpp"

#ifdef PARAKIN_TEST_HAVE_CERES
#include <ceres/jet.h>
#endif

namespace parakin {
namespace {

using namespace parakin::test;

/// Collects failures of a property over many samples; prints the first few in full.
class Failures {
 public:
  /// Prints the first `print` failures in full (PARAKIN_TEST_PRINT_FAILURES overrides).
  explicit Failures(const char* what, int print = 5) : what_(what), print_(print) {
    if (const char* env = std::getenv("PARAKIN_TEST_PRINT_FAILURES")) print_ = std::atoi(env);
  }
  void add(const std::string& msg) {
    if (count_ < print_) ADD_FAILURE() << what_ << ":\n" << msg;
    ++count_;
  }
  int count() const { return count_; }
  ~Failures() { EXPECT_EQ(count_, 0) << what_ << ": " << count_ << " failing samples in all"; }

 private:
  const char* what_;
  int print_;
  int count_ = 0;
};

/// Unsensed entries of q are overwritten with garbage so that fdp cannot peek at them.
Joints<double> hide_unsensed(Joints<double> q, const Sensed& s) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!s[i][j]) q[i][j] = 1234.5;
  return q;
}

bool has_limits(const Model<double>& m) {
  for (const auto& b : m.branches)
    for (const auto& j : b.joints)
      if (std::isfinite(j.lower) || std::isfinite(j.upper)) return true;
  return false;
}

/// Soundness of one fdp call on an exact configuration: status ok, the true pose among the
/// solutions, every solution a valid assembly. Returns an error text (empty if fine).
///
/// Near-miss modes: fdp returns a tangency that misses by less than the miss tolerance as an
/// approximate mode (fdp.hpp), and exact input can come that close to a tangency. So an
/// approximate mode is allowed here if it reports its RMS edge error as residual (<= 1e-4);
/// `near_misses` counts them, and the callers require them to be rare.
std::string check_sound(const Model<double>& m, const Data<double>& d, const Configuration& c, const Sensed& s,
                        const FdpResult<double>& r, int* near_misses = nullptr, double true_pose_tol = 1e-6) {
  SolutionTolerances tol;
  tol.allow_approximate = near_misses != nullptr;
  std::string err;
  if (r.status != FdpStatus::ok) err += std::string(" status ") + to_string(r.status) + ";";
  if (r.sensing_case != sensing_case(s)) err += " wrong sensing_case;";
  double best = 1e9;
  for (const auto& sol : r.solutions) best = std::min(best, pose_distance(sol.pose, c.T_0P));
  if (!(best <= true_pose_tol)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " true pose not among %zu solutions (closest %.3g);", r.solutions.size(), best);
    err += buf;
  }
  for (std::size_t n = 0; n < r.solutions.size(); ++n) {
    const std::string e = check_solution(m, d, c.q, s, r.solutions[n], has_limits(m), tol);
    if (!e.empty()) err += " solution " + std::to_string(n) + ":" + e;
    if (near_misses && r.solutions[n].approximate) ++*near_misses;
  }
  return err;
}

/// Near-miss modes on exact input are allowed, but at most one per thousand fdp calls.
void expect_rare_near_misses(int near_misses, int calls, const char* label) {
  EXPECT_LE(near_misses * 1000, calls) << label << ": " << near_misses << " approximate modes on exact input in "
                                       << calls << " calls";
}

std::string solutions_text(const FdpResult<double>& r) {
  std::string o;
  for (const auto& s : r.solutions) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " residual %.3g", s.residual);
    o += "\n    got " + format_pose(s.pose) + (s.approximate ? " (approximate)" : "") + buf;
  }
  return o;
}

// ---------------------------------------------------------------------------------------
// Thesis Table 2.7 (example model, test vector of hand-controller.md section 1)

struct TableRow {
  const char* unsensed;
  std::vector<std::array<double, 6>> modes;  // rpy (phi_z, theta_y, psi_x), position
};

// Table 2.7, 3-3-1 rows: every real assembly mode (the true pose is the "All Combinations"
// row, listed here in each sub-case).
const std::vector<TableRow>& table_27_331() {
  static const std::vector<TableRow> rows = {
      {"1&2-0-0", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {-0.300, 0.100, 0.424, 0.500, -0.154, 0.459}}},
      {"1&3-0-0",
       {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300},
        {-0.300, 0.100, 1.874, 0.271, -1.033, 0.864},
        {-0.300, 0.100, -2.008, 0.110, -1.081, -0.524},
        {-0.300, 0.100, -0.314, 0.457, -0.109, -0.079}}},
      {"2&3-0-0", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {-0.300, 0.100, 0.892, 0.463, -0.365, 0.732}}},
      {"0-1&2-0", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {-0.916, -0.743, 1.070, 0.935, 0.151, -0.372}}},
      {"0-1&3-0",
       {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300},
        {-1.683, 1.251, -1.941, 1.354, -0.084, 1.036},
        {-1.551, -0.809, 1.791, 1.312, 0.243, -0.413},
        {-0.299, 0.104, 0.198, 0.500, -0.101, 0.304}}},
      {"0-2&3-0", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {-0.468, 1.045, -0.508, 0.935, -0.159, 0.963}}},
      {"0-0-1&2", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {-0.197, -0.813, -0.419, 0.260, 0.038, 1.016}}},
      {"0-0-1&3",
       {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300},
        {1.725, -0.654, -2.873, -0.429, 0.834, 0.913},
        {1.680, 0.343, 2.779, -0.412, 0.965, 0.095},
        {-0.320, -0.019, 0.129, 0.499, -0.118, 0.403}}},
      {"0-0-2&3", {{-0.300, 0.100, 0.200, 0.500, -0.100, 0.300}, {0.126, -1.070, -0.868, 0.089, 0.207, 1.146}}},
  };
  return rows;
}

std::array<double, 6> pose_row(const Pose<double>& T) {
  const Vec3 rpy = rpy_from_rotation(T.R);
  return {rpy[0], rpy[1], rpy[2], T.p[0], T.p[1], T.p[2]};
}

bool rows_match(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  for (int k = 0; k < 6; ++k) {
    const double d = k < 3 ? wrap_angle(a[k] - b[k]) : a[k] - b[k];
    if (std::abs(d) > 5.01e-4 + 1e-9) return false;  // the table's three decimals
  }
  return true;
}

// Table 2.7, 3-3-1 rows: the set of assembly modes equals the table's to three decimals.
TEST(FdpThesis, Table27Rows331) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  for (const TableRow& row : table_27_331()) {
    const Sensed s = sensed_from_name(row.unsensed);
    ASSERT_EQ(sensing_case(s), SensingCase::s331) << row.unsensed;
    FdpResult<double> r;
    fdp(m, d, hide_unsensed(q, s), s, r);
    EXPECT_EQ(r.status, FdpStatus::ok) << row.unsensed;
    EXPECT_EQ(r.solutions.size(), row.modes.size()) << row.unsensed << solutions_text(r);
    for (const auto& want : row.modes) {
      bool found = false;
      for (const auto& sol : r.solutions) found = found || rows_match(pose_row(sol.pose), want);
      EXPECT_TRUE(found) << row.unsensed << ": mode (" << want[0] << ", " << want[1] << ", " << want[2] << ", "
                         << want[3] << ", " << want[4] << ", " << want[5] << ") missing" << solutions_text(r);
    }
    for (const auto& sol : r.solutions) {
      bool listed = false;
      for (const auto& want : row.modes) listed = listed || rows_match(pose_row(sol.pose), want);
      EXPECT_TRUE(listed) << row.unsensed << ": extra mode " << format_pose(sol.pose);
      // The test vector is given to 9 decimals: its edges agree to ~3e-9.
      SolutionTolerances tol;
      tol.allow_approximate = true;
      tol.residual = 1e-6;
      tol.rigid = 1e-6;
      EXPECT_EQ(check_solution(m, d, q, s, sol, false, tol), "") << row.unsensed;
    }
  }
}

// The reference solver itself (support/scan.hpp) reproduces Table 2.7's 3-3-1 rows, so a
// disagreement in the completeness tests below points at fdp, not at the scan.
TEST(FdpThesis, Table27Rows331ByDenseScan) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  for (const TableRow& row : table_27_331()) {
    const ScanResult scan = scan_fdp(m, d, q, sensed_from_name(row.unsensed));
    EXPECT_EQ(scan.modes.size(), row.modes.size()) << row.unsensed;
    for (const auto& want : row.modes) {
      bool found = false;
      for (const ScanMode& md : scan.modes) found = found || rows_match(pose_row(md.pose), want);
      EXPECT_TRUE(found) << row.unsensed << ": scan misses a Table 2.7 mode";
    }
  }
}

// Table 2.7, 3-3-3 and 3-3-2 rows ("All Combinations"): the single mode is the test pose.
TEST(FdpThesis, Table27Rows333And332) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  for (const Sensed& s : closed_form_patterns()) {
    const SensingCase c = sensing_case(s);
    if (c != SensingCase::s333 && c != SensingCase::s332) continue;
    FdpResult<double> r;
    fdp(m, d, hide_unsensed(q, s), s, r);
    EXPECT_EQ(r.status, FdpStatus::ok) << unsensed_name(s);
    ASSERT_EQ(r.solutions.size(), 1u) << unsensed_name(s) << solutions_text(r);
    EXPECT_LT(pose_distance(r.solutions[0].pose, thesis_test_pose()), 1e-7) << unsensed_name(s);
    EXPECT_LT((rpy_from_rotation(r.solutions[0].pose.R) - Vec3(-0.3, 0.1, 0.2)).norm(), 1e-7);
  }
}

// Table 2.7, 3-2-2 and 3-2-1 rows: the test pose is among the modes. The test vector is
// rounded to 9 decimals (edges agree to ~3e-9), and some sub-cases pass near a tangency
// that amplifies that: for 3-1&3-0 the nearest exact mode is 7.7e-5 from the test pose
// (the dense scan of support/scan.hpp finds the same), hence the tolerance.
TEST(FdpThesis, Table27Rows322And321ContainTestPose) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  FdpOptions<double> opt;
  opt.miss_tolerance = 1e-5;
  for (const Sensed& s : closed_form_patterns()) {
    const SensingCase c = sensing_case(s);
    if (c != SensingCase::s322 && c != SensingCase::s321) continue;
    FdpResult<double> r;
    fdp(m, d, hide_unsensed(q, s), s, r, opt);
    EXPECT_EQ(r.status, FdpStatus::ok) << unsensed_name(s);
    double best = 1e9;
    for (const auto& sol : r.solutions) best = std::min(best, pose_distance(sol.pose, thesis_test_pose()));
    EXPECT_LT(best, 2e-4) << unsensed_name(s) << solutions_text(r);
  }
}

// ---------------------------------------------------------------------------------------
// Soundness on the built-in models

void soundness_on_model(const Model<double>& m, const PoseBox& box, unsigned seed, int poses_all_patterns,
                        int poses_random_patterns, int patterns_per_pose, const char* label) {
  const Data<double> d(m);
  const std::vector<Sensed> patterns = closed_form_patterns();
  std::mt19937 rng(seed);
  Failures failures(label);
  FdpResult<double> r;
  int near_misses = 0, calls = 0;
  for (int n = 0; n < poses_all_patterns + poses_random_patterns; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, box, rng, c)) << label;
    const bool all = n < poses_all_patterns;
    const int count = all ? int(patterns.size()) : patterns_per_pose;
    for (int k = 0; k < count; ++k) {
      const Sensed& s =
          all ? patterns[k] : patterns[std::uniform_int_distribution<std::size_t>(0, patterns.size() - 1)(rng)];
      fdp(m, d, hide_unsensed(c.q, s), s, r);
      ++calls;
      const std::string err = check_sound(m, d, c, s, r, &near_misses);
      if (!err.empty())
        failures.add(reproducer(std::string(label) + " sample " + std::to_string(n), c.q, s, c.T_0P) + "\n " + err +
                     solutions_text(r));
    }
  }
  ::testing::Test::RecordProperty("near_misses", near_misses);
  expect_rare_near_misses(near_misses, calls, label);
}

TEST(FdpSoundness, ExampleModelRandomPoses) {
  soundness_on_model(example_model(), example_box(), 11, 100, 3000, 6, "example model");
}

// RSI nominal model with its joint limits: configurations inside the limits only, and every
// solution's unsensed joints inside them.
TEST(FdpSoundness, RsiModelRandomPosesWithinLimits) {
  soundness_on_model(rsi_nominal_model(), rsi_box(), 12, 100, 3000, 6, "rsi-nominal model");
}

// apply_joint_limits = false on the RSI model: the modes inside the limits are still all
// there, and the extra ones are valid assemblies with some unsensed joint outside them.
TEST(FdpSoundness, RsiModelWithoutJointLimitsIsSuperset) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  const std::vector<Sensed> patterns = closed_form_patterns();
  std::mt19937 rng(13);
  Failures failures("rsi-nominal model, limits off");
  FdpOptions<double> off;
  off.apply_joint_limits = false;
  FdpResult<double> limited, all;
  int extra = 0;
  for (int n = 0; n < 200; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, rsi_box(), rng, c));
    for (int k = 0; k < 10; ++k) {
      const Sensed& s = patterns[std::uniform_int_distribution<std::size_t>(0, patterns.size() - 1)(rng)];
      fdp(m, d, hide_unsensed(c.q, s), s, limited);
      fdp(m, d, hide_unsensed(c.q, s), s, all, off);
      std::string err;
      for (const auto& sol : limited.solutions) {
        double best = 1e9;
        for (const auto& x : all.solutions) best = std::min(best, points_distance(x.points, sol.points));
        if (!(best < 1e-9)) err += " a mode inside the limits is missing without limits;";
      }
      for (const auto& sol : all.solutions) {
        const std::string e = check_solution(m, d, c.q, s, sol, false);
        if (!e.empty()) err += " solution:" + e;
        bool inside = true;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            if (!s[i][j]) inside = inside && m.branches[i].joints[j].within_limits(sol.joints[i][j], 1e-9);
        if (!inside) ++extra;
      }
      if (!err.empty())
        failures.add(reproducer("rsi-nominal model", c.q, s, c.T_0P) + "\n " + err + solutions_text(all));
    }
  }
  EXPECT_GT(extra, 100);  // the limits do remove modes
}

// ---------------------------------------------------------------------------------------
// Soundness on random designs (prismatic joints, Hayati beta, special axes)

void soundness_on_designs(const DesignOptions& opt, unsigned seed, int designs, const char* label) {
  const std::vector<Sensed> patterns = closed_form_patterns();
  std::mt19937 rng(seed);
  Failures failures(label);
  FdpResult<double> r;
  int near_misses = 0, calls = 0;
  for (int n = 0; n < designs; ++n) {
    const DesignSample ds = random_design_sample(rng, opt);
    const Data<double> d(ds.model);
    for (const Sensed& s : patterns) {
      fdp(ds.model, d, hide_unsensed(ds.config.q, s), s, r);
      ++calls;
      const std::string err = check_sound(ds.model, d, ds.config, s, r, &near_misses);
      if (!err.empty())
        failures.add(
            reproducer(std::string(label) + " design " + std::to_string(n) + " (seed " + std::to_string(seed) + ")",
                       ds.config.q, s, ds.config.T_0P) +
            "\n " + err + solutions_text(r) + "\n" + dump_model(ds.model));
    }
  }
  ::testing::Test::RecordProperty("near_misses", near_misses);
  expect_rare_near_misses(near_misses, calls, label);
}

TEST(FdpSoundness, RandomDesignsMixedLayouts) { soundness_on_designs({}, 21, 300, "random designs"); }

TEST(FdpSoundness, RandomDesignsPrismaticLayouts) {
  const char* layouts[] = {"RPR", "PRR", "RRP", "PRP", "RPP", "PPR"};
  unsigned seed = 31;
  for (const char* l : layouts) {
    DesignOptions opt;
    opt.types = {l, l, l};
    soundness_on_designs(opt, seed++, 40, l);
  }
}

TEST(FdpSoundness, RandomDesignsGenericAxes) {
  // No special (intersecting / parallel / perpendicular) axes and no Hayati: the general
  // torus, oblique cylinder and cone-frustum loci.
  DesignOptions opt;
  opt.special_probability = 0;
  opt.hayati_probability = 0;
  soundness_on_designs(opt, 41, 150, "generic random designs");
}

TEST(FdpSoundness, RandomDesignsSpecialAxes) {
  // Nearly every consecutive pair of axes intersecting, parallel or perpendicular: the
  // sphere, ring, plane, parallelogram, right-cylinder and degenerate-line loci.
  DesignOptions opt;
  opt.special_probability = 0.9;
  opt.hayati_probability = 0;
  soundness_on_designs(opt, 42, 200, "special-axes random designs");
}

TEST(FdpSoundness, RandomDesignsRevoluteLimits) {
  // Revolute limits anywhere, some windows straddling +-pi (e.g. [2, 4]): the unsensed
  // joints must be reported by their value inside the window.
  DesignOptions opt;
  opt.revolute_limits = true;
  soundness_on_designs(opt, 43, 200, "random designs with revolute limits");
}

// ---------------------------------------------------------------------------------------
// Completeness against the dense scan

struct CompletenessStats {
  int compared = 0, skipped = 0;
};

/// The closed form's modes vs the scan's: the counts agree when the scan calls the case well
/// separated, and every well-conditioned scan mode is among the closed-form modes.
void compare_with_scan(const Model<double>& m, const Data<double>& d, const Configuration& c, const Sensed& s,
                       const ScanOptions& so, const std::string& label, Failures& failures, CompletenessStats& stats) {
  FdpResult<double> r;
  fdp(m, d, hide_unsensed(c.q, s), s, r);
  const ScanResult scan = scan_fdp(m, d, c.q, s, so);
  std::string err;
  for (const ScanMode& md : scan.modes) {
    if (md.conditioning < so.min_conditioning) continue;
    double best = 1e9;
    for (const auto& sol : r.solutions) best = std::min(best, points_distance(sol.points, md.p));
    if (!(best < 1e-6))
      err += "\n  scan mode " + format_pose(md.pose) + " missing (closest " + std::to_string(best) + ")";
  }
  if (scan.well_separated) {
    ++stats.compared;
    if (r.solutions.size() != scan.modes.size())
      err += "\n  closed form has " + std::to_string(r.solutions.size()) + " modes, scan " +
             std::to_string(scan.modes.size());
  } else {
    ++stats.skipped;
  }
  if (!err.empty()) {
    std::string modes;
    for (const ScanMode& md : scan.modes)
      modes += "\n    scan " + format_pose(md.pose) + " conditioning " + std::to_string(md.conditioning);
    failures.add(reproducer(label, c.q, s, c.T_0P) + err + solutions_text(r) + modes);
  }
}

// The scan finds the true configuration of every random design and sensing pattern.
TEST(FdpCompleteness, ScanFindsTrueConfiguration) {
  std::mt19937 rng(62);
  Failures failures("scan vs true configuration");
  ScanOptions so;
  so.samples = 2400;
  so.grid = 360;
  const std::vector<Sensed> patterns = closed_form_patterns();
  for (int n = 0; n < 30; ++n) {
    const DesignSample ds = random_design_sample(rng);
    const Data<double> d(ds.model);
    for (int k = 0; k < 5; ++k) {
      const Sensed& s = patterns[std::uniform_int_distribution<std::size_t>(0, patterns.size() - 1)(rng)];
      const ScanResult scan = scan_fdp(ds.model, d, ds.config.q, s, so);
      double best = 1e9;
      for (const ScanMode& md : scan.modes) best = std::min(best, points_distance(md.p, ds.config.p));
      if (!(best < 1e-6))
        failures.add(reproducer("random design " + std::to_string(n), ds.config.q, s, ds.config.T_0P));
    }
  }
}

TEST(FdpCompleteness, ThesisTestVectorAllPatterns) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  Configuration c;
  c.q = thesis_test_joints();
  c.T_0P = thesis_test_pose();
  c.p = branch_ends(m, d, c.q);
  Failures failures("thesis test vector vs scan");
  CompletenessStats stats;
  ScanOptions so;
  so.samples = 3600;
  so.grid = 540;
  for (const Sensed& s : closed_form_patterns())
    compare_with_scan(m, d, c, s, so, "example model, thesis test vector", failures, stats);
  RecordProperty("compared", stats.compared);
  EXPECT_GT(stats.compared, 60);
}

// Random poses of a built-in model, a random sample of the sensing patterns at each,
// compared with the dense scan.
template <class Box>
void completeness_on_model(const Model<double>& m, const Box& box, unsigned seed, int poses, const std::string& label) {
  const Data<double> d(m);
  std::mt19937 rng(seed);
  const std::string what = label + " vs scan";
  Failures failures(what.c_str());
  CompletenessStats stats;
  ScanOptions so;
  so.samples = 2400;
  so.grid = 360;
  const std::vector<Sensed> patterns = closed_form_patterns();
  for (int n = 0; n < poses; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, box, rng, c));
    for (int k = 0; k < 12; ++k) {
      const Sensed& s = patterns[std::uniform_int_distribution<std::size_t>(0, patterns.size() - 1)(rng)];
      compare_with_scan(m, d, c, s, so, label + " sample " + std::to_string(n), failures, stats);
    }
  }
  ::testing::Test::RecordProperty("compared", stats.compared);
  ::testing::Test::RecordProperty("skipped_not_separated", stats.skipped);
  EXPECT_GT(stats.compared, stats.skipped);
}

TEST(FdpCompleteness, ExampleModelRandomPoses) {
  completeness_on_model(example_model(), example_box(), 51, 25, "example model");
}

TEST(FdpCompleteness, RsiModelRandomPosesWithinLimits) {
  completeness_on_model(rsi_nominal_model(), rsi_box(), 52, 15, "rsi-nominal model");
}

// Random designs, a random sample of the sensing patterns on each, compared with the scan.
void completeness_on_designs(unsigned seed, const DesignOptions& opt, int designs, const std::string& label) {
  std::mt19937 rng(seed);
  const std::string what = label + "s vs scan";
  Failures failures(what.c_str());
  CompletenessStats stats;
  ScanOptions so;
  so.samples = 2400;
  so.grid = 360;
  const std::vector<Sensed> patterns = closed_form_patterns();
  for (int n = 0; n < designs; ++n) {
    const DesignSample ds = random_design_sample(rng, opt);
    const Data<double> d(ds.model);
    for (int k = 0; k < 10; ++k) {
      const Sensed& s = patterns[std::uniform_int_distribution<std::size_t>(0, patterns.size() - 1)(rng)];
      compare_with_scan(
          ds.model, d, ds.config, s, so,
          label + " " + std::to_string(n) + " (seed " + std::to_string(seed) + ")\n" + dump_model(ds.model), failures,
          stats);
    }
  }
  ::testing::Test::RecordProperty("compared", stats.compared);
  ::testing::Test::RecordProperty("skipped_not_separated", stats.skipped);
  EXPECT_GT(stats.compared, stats.skipped);
}

TEST(FdpCompleteness, RandomDesigns) { completeness_on_designs(61, DesignOptions{}, 80, "random design"); }

TEST(FdpCompleteness, RandomDesignsSpecialAxes) {
  DesignOptions opt;
  opt.special_probability = 0.9;
  opt.hayati_probability = 0;
  completeness_on_designs(63, opt, 30, "special-axes random design");
}

TEST(FdpCompleteness, RandomDesignsRevoluteLimits) {
  DesignOptions opt;
  opt.revolute_limits = true;
  completeness_on_designs(64, opt, 30, "revolute-limits random design");
}

// ---------------------------------------------------------------------------------------
// Degenerate configuration (thesis 6.3.1)

// Zero platform orientation on the example model: edge p_i p_j is parallel to joint 1 (and
// 2) of the opposite branch k, so with joints 1&2 of k unsensed the circle C_ij lies in the
// plane of the ring RG_k: infinitely many assemblies. fdp must say so (degenerate), and
// whatever it lists must still be valid assemblies.
TEST(FdpDegenerate, Thesis631ZeroOrientationRing) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  std::mt19937 rng(71);
  const Vec3 positions[] = {Vec3(0, 0, -2.6), Vec3(0.3, -0.2, -2.0), Vec3(-0.5, 0.4, -3.0)};
  for (const Vec3& pos : positions) {
    PoseBox box{pos, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, box, rng, c));
    for (int k = 0; k < 3; ++k) {
      // The edge between the two fully sensed ends is parallel to branch k's joint-1 axis.
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      const Vec3 axis = d.T_0B[k].R.col(2);
      ASSERT_LT((c.p[i] - c.p[j]).normalized().cross(axis).norm(), 1e-9);
      Sensed s = all_sensed();
      s[k][0] = s[k][1] = false;
      FdpResult<double> r;
      fdp(m, d, hide_unsensed(c.q, s), s, r);
      EXPECT_TRUE(r.degenerate) << reproducer("example model", c.q, s, c.T_0P) << solutions_text(r);
      SolutionTolerances tol;
      for (std::size_t n = 0; n < r.solutions.size(); ++n)
        EXPECT_EQ(check_solution(m, d, c.q, s, r.solutions[n], false, tol), "")
            << reproducer("example model", c.q, s, c.T_0P) << " solution " << n;
    }
  }
}

// The same zero orientation with only joint 1 (or 2) of branch k unsensed (3-3-2): C_ij and
// C_k are coplanar circles about parallel axes, which meet in two points (thesis 2.2.2):
// both modes, not degenerate.
TEST(FdpDegenerate, ZeroOrientationCoplanarCircles332) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  std::mt19937 rng(72);
  PoseBox box{Vec3(0.2, -0.1, -2.4), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  Configuration c;
  ASSERT_TRUE(random_configuration(m, d, box, rng, c));
  for (int k = 0; k < 3; ++k)
    for (int u = 0; u < 2; ++u) {
      Sensed s = all_sensed();
      s[k][u] = false;
      FdpResult<double> r;
      fdp(m, d, hide_unsensed(c.q, s), s, r);
      const ScanResult scan = scan_fdp(m, d, c.q, s);
      EXPECT_FALSE(r.degenerate) << unsensed_name(s);
      EXPECT_EQ(r.solutions.size(), scan.modes.size())
          << reproducer("example model", c.q, s, c.T_0P) << solutions_text(r);
      EXPECT_EQ(check_sound(m, d, c, s, r), "") << reproducer("example model", c.q, s, c.T_0P);
    }
}

// ---------------------------------------------------------------------------------------
// Noise

// Sensed joints perturbed by up to 1e-4 rad: solutions are still returned (approximate
// allowed, residual reported), one of them near the true pose. Configurations whose true
// mode is nearly tangential (assembly_conditioning < 0.1) are left out: there noise may
// legitimately move the mode far or make it vanish. Elsewhere an assembly within the miss
// tolerance surely exists: the true unsensed joints with the noisy sensed ones.
TEST(FdpNoise, SmallPerturbationStillSolves) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const std::vector<Sensed> patterns = closed_form_patterns();
  std::mt19937 rng(81);
  Failures failures("noisy joints");
  FdpOptions<double> opt;
  opt.miss_tolerance = 0.01;
  FdpResult<double> r;
  int tested = 0;
  for (int n = 0; n < 200; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, example_box(), rng, c));
    for (const Sensed& s : patterns) {
      Joints<double> noisy = c.q;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) noisy[i][j] += uniform(rng, -1e-4, 1e-4);
      if (assembly_conditioning(m, d, c.q, s) < 0.1) continue;
      ++tested;
      // The witness: noisy sensed joints, true unsensed ones.
      Joints<double> witness = c.q;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (s[i][j]) witness[i][j] = noisy[i][j];
      const double witness_rms = rms_edge_error(m, branch_ends(m, d, witness));
      if (witness_rms > 0.5 * opt.miss_tolerance) continue;
      fdp(m, d, hide_unsensed(noisy, s), s, r, opt);
      std::string err;
      if (r.status != FdpStatus::ok) err += std::string(" status ") + to_string(r.status);
      double best = 1e9;
      for (const auto& sol : r.solutions) {
        best = std::min(best, pose_distance(sol.pose, c.T_0P));
        SolutionTolerances tol;
        tol.allow_approximate = true;
        tol.max_residual = opt.miss_tolerance;
        const std::string e = check_solution(m, d, noisy, s, sol, false, tol);
        if (!e.empty()) err += " solution:" + e;
      }
      if (!(best < 0.05)) err += " no solution near the true pose (closest " + std::to_string(best) + ")";
      if (!err.empty())
        failures.add(reproducer("example model, noisy", noisy, s, c.T_0P) + "\n " + err + "\n  conditioning " +
                     std::to_string(assembly_conditioning(m, d, c.q, s)) +
                     ", RMS edge error at the true unsensed joints " + std::to_string(witness_rms) + solutions_text(r));
    }
  }
  EXPECT_GT(tested, 15000);
}

// A perturbation that makes the fully sensed ends disagree with the platform by far more
// than the miss tolerance: no solution, status no_solution, never garbage.
TEST(FdpNoise, LargeMissGivesNoSolution) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const std::vector<Sensed> patterns = closed_form_patterns();
  std::mt19937 rng(82);
  Failures failures("large miss");
  FdpOptions<double> opt;
  opt.miss_tolerance = 0.01;
  FdpResult<double> r;
  int tested = 0;
  for (int n = 0; n < 40; ++n) {
    Configuration c;
    ASSERT_TRUE(random_configuration(m, d, example_box(), rng, c));
    for (const Sensed& s : patterns) {
      Joints<double> bad = c.q;
      const int full = sensed_count(s, 0) == 3 ? 0 : sensed_count(s, 1) == 3 ? 1 : 2;
      bad[full][std::uniform_int_distribution<int>(0, 2)(rng)] += 0.4;
      // Keep only inputs that surely have no assembly: for 3-3-x, the two fully sensed ends
      // break the edge by >= 0.2; for 3-2-x, the 2-sensed branch's locus misses the sphere
      // about the fully sensed end by >= 0.2 everywhere.
      const Points p = branch_ends(m, d, bad);
      int partner = -1;
      for (int b = 0; b < 3; ++b)
        if (b != full && sensed_count(s, b) == 3) partner = b;
      double miss = 1e9;
      const auto edge = [&](int a, int b) { return (m.branches[a].attachment_P - m.branches[b].attachment_P).norm(); };
      if (partner >= 0) {
        miss = std::abs((p[full] - p[partner]).norm() - edge(full, partner));
      } else {
        for (int b = 0; b < 3; ++b) {
          if (b == full || sensed_count(s, b) != 2) continue;
          const int u = unsensed_joints(s, b)[0];
          double mb = 1e9;
          Vec3 qb = bad[b];
          for (int t = 0; t < 1440; ++t) {
            qb[u] = -kPi + 2 * kPi * t / 1440;
            mb = std::min(mb, std::abs((branch_end(m, d, b, qb) - p[full]).norm() - edge(full, b)));
          }
          miss = std::min(miss, mb);
        }
      }
      if (miss < 0.2) continue;
      ++tested;
      fdp(m, d, hide_unsensed(bad, s), s, r, opt);
      if (r.status != FdpStatus::no_solution || !r.solutions.empty())
        failures.add(reproducer("example model, perturbed", bad, s, c.T_0P) + "\n status " + to_string(r.status) +
                     solutions_text(r));
    }
  }
  EXPECT_GT(tested, 400);
}

// ---------------------------------------------------------------------------------------
// Invalid input

TEST(FdpInput, InvalidSensingCases) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  FdpResult<double> r;
  for (const Sensed& s : all_patterns()) {
    if (sensing_case(s) != SensingCase::invalid) continue;
    fdp(m, d, q, s, r);
    EXPECT_EQ(r.status, FdpStatus::invalid_sensing) << unsensed_name(s);
    EXPECT_TRUE(r.solutions.empty()) << unsensed_name(s);
  }
}

TEST(FdpInput, NonFiniteSensedJoint) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Sensed s = sensed_from_name("1&3-0-0");
  Joints<double> q = thesis_test_joints();
  q[1][2] = std::numeric_limits<double>::quiet_NaN();
  FdpResult<double> r;
  fdp(m, d, q, s, r);
  EXPECT_EQ(r.status, FdpStatus::invalid_input);
  EXPECT_TRUE(r.solutions.empty());
  // A NaN in an unsensed entry is ignored.
  q = thesis_test_joints();
  q[0][0] = std::numeric_limits<double>::quiet_NaN();
  fdp(m, d, q, s, r);
  EXPECT_EQ(r.status, FdpStatus::ok);
  EXPECT_EQ(r.solutions.size(), 4u);
}

// A result object reused across calls carries nothing over.
TEST(FdpInput, ResultIsResetEachCall) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q = thesis_test_joints();
  FdpResult<double> r;
  fdp(m, d, q, sensed_from_name("1&3-0-0"), r);
  EXPECT_EQ(r.solutions.size(), 4u);
  fdp(m, d, q, all_sensed(), r);
  EXPECT_EQ(r.solutions.size(), 1u);
  EXPECT_EQ(r.sensing_case, SensingCase::s333);
  EXPECT_FALSE(r.degenerate);
}

// ---------------------------------------------------------------------------------------
// Scalar types (PARAKIN_TEST_DOUBLE_ONLY leaves them out, to bisect a build failure)

#ifndef PARAKIN_TEST_DOUBLE_ONLY

// The thesis test vector in float: the true pose among the solutions within 1e-3 for every
// closed-form sensing pattern whose true mode is not nearly tangential (assembly
// conditioning >= 0.01 in double); within 1e-2 for the nearly tangential ones (e.g.
// 0-1&3-0, where a second mode lies 0.004 from the true one and float cannot part them).
TEST(FdpTyped, FloatThesisTestVector) {
  const Model<double> md = example_model();
  const Data<double> dd(md);
  const Model<float> m = md.cast<float>();
  const Data<float> d(m);
  const Joints<double> qd = thesis_test_joints();
  Joints<float> q;
  for (int i = 0; i < 3; ++i) q[i] = qd[i].cast<float>();
  const Pose<double> truth = thesis_test_pose();
  FdpResult<float> r;
  for (const Sensed& s : closed_form_patterns()) {
    fdp(m, d, q, s, r);
    EXPECT_EQ(r.status, FdpStatus::ok) << unsensed_name(s);
    double best = 1e9;
    for (const auto& sol : r.solutions) best = std::min(best, pose_distance(sol.pose.cast<double>(), truth));
    const double conditioning = assembly_conditioning(md, dd, qd, s);
    EXPECT_LT(best, conditioning >= 0.01 ? 1e-3 : 1e-2)
        << unsensed_name(s) << " (" << r.solutions.size() << " solutions, conditioning " << conditioning << ")";
  }
}

#endif  // PARAKIN_TEST_DOUBLE_ONLY

#if defined(PARAKIN_TEST_HAVE_CERES) && !defined(PARAKIN_TEST_DOUBLE_ONLY)
// fdp instantiated for ceres::Jet: values equal the double solution, and the derivatives of
// the pose with respect to four sensed joints equal central differences of the double fdp.
TEST(FdpTyped, JetDerivativesMatchFiniteDifferences) {
  using Jet = ceres::Jet<double, 4>;
  const Model<double> md = example_model();
  const Data<double> dd(md);
  const Model<Jet> mj = md.cast<Jet>();
  const Data<Jet> dj(mj);
  const Joints<double> q = thesis_test_joints();
  int compared = 0;
  for (const char* name : {"0-0-0", "1-0-0", "0-3-0", "0-0-2", "1&3-0-0", "2&3-0-0", "0-0-1&3"}) {
    const Sensed s = sensed_from_name(name);
    // The first four sensed joints are the Jet's variables.
    Joints<Jet> qj;
    int var = 0;
    std::array<std::array<int, 2>, 4> vars{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        qj[i][j] = Jet(q[i][j]);
        if (s[i][j] && var < 4) {
          qj[i][j].v[var] = 1;
          vars[var++] = {i, j};
        }
      }
    FdpResult<Jet> rj;
    fdp(mj, dj, qj, s, rj);
    FdpResult<double> r0;
    fdp(md, dd, q, s, r0);
    ASSERT_EQ(rj.solutions.size(), r0.solutions.size()) << name;
    for (const auto& sj : rj.solutions) {
      Pose<double> v;
      for (int a = 0; a < 3; ++a) {
        v.p[a] = sj.pose.p[a].a;
        for (int b = 0; b < 3; ++b) v.R(a, b) = sj.pose.R(a, b).a;
      }
      double best = 1e9;
      for (const auto& s0 : r0.solutions) best = std::min(best, pose_distance(s0.pose, v));
      EXPECT_LT(best, 1e-9) << name;
      for (int k = 0; k < 4; ++k) {
        const double h = 1e-6;
        Joints<double> qp = q, qm = q;
        qp[vars[k][0]][vars[k][1]] += h;
        qm[vars[k][0]][vars[k][1]] -= h;
        FdpResult<double> rp, rm;
        FdpOptions<double> opt;
        opt.miss_tolerance = 1e-5;
        fdp(md, dd, qp, s, rp, opt);
        fdp(md, dd, qm, s, rm, opt);
        // The modes that continue this one.
        const auto nearest = [&](const FdpResult<double>& rr) {
          const FdpSolution<double>* best_s = nullptr;
          double bd = 1e9;
          for (const auto& x : rr.solutions)
            if (pose_distance(x.pose, v) < bd) {
              bd = pose_distance(x.pose, v);
              best_s = &x;
            }
          return best_s;
        };
        const FdpSolution<double>* sp = nearest(rp);
        const FdpSolution<double>* sm = nearest(rm);
        ASSERT_TRUE(sp && sm) << name;
        ++compared;
        for (int a = 0; a < 3; ++a) {
          const double fd = (sp->pose.p[a] - sm->pose.p[a]) / (2 * h);
          EXPECT_NEAR(sj.pose.p[a].v[k], fd, 1e-5 * (1 + std::abs(fd))) << name << " d p[" << a << "]/d q" << k;
          for (int b = 0; b < 3; ++b) {
            const double fr = (sp->pose.R(a, b) - sm->pose.R(a, b)) / (2 * h);
            EXPECT_NEAR(sj.pose.R(a, b).v[k], fr, 1e-5 * (1 + std::abs(fr))) << name << " d R/d q" << k;
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 4 * (1 + 1 + 1 + 1 + 4 + 2 + 4));  // modes of the seven patterns, four variables each
}
#endif

}  // namespace
}  // namespace parakin
