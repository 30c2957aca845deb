// SPDX-License-Identifier: BSD-3-Clause
// Round trip of the closed-form FDP (kinematics/fdp.hpp, fdp_four.hpp) for every sensing
// case: a random design with an assembled configuration (test/support/designs.hpp: random
// joints, pose and base placement), its sensed joints under a random pattern of the case
// (any permutation of branches and joints), fdp() without joint limits; the true mode
// must be among the answers within `tol` (position in model unit, rotation in rad; the
// branch ends for the 3-4 form). A true mode within `tol` of a double root may come back
// once: it counts as found when an answer is within sqrt(tol) of it and the result is
// flagged degenerate ("excused"). Cases: 3-3-3 .. 2-2-2 with revolute-only designs and with
// prismatic joints among the unsensed ones, and the 3-4 form's 2-2-2-2 and 3-3-1-1.
// Writes a Markdown table to stdout.
//
//   eval_fdp_round_trip [--poses N] [--seed K] [--tol T] [--case NAME] [--print-misses]
//                       [--check [--max-misses M]]
//
// --poses: poses per case (default 10^4; the evaluation in docs/limits.md used 10^6).
// --case: only the rows of that case (e.g. 2-2-2), with the same seeds as in the full run.
// --print-misses: each three-branch miss's design, readings and pattern to stderr, as C++
// for a regression test.
// --check: exit 1 if a case missed more than M true modes (default 0, as in ctest).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "support/designs.hpp"
#include "support/four_branch_designs.hpp"

using namespace parakin;
using namespace parakin::test;

namespace {

struct Tally {
  long poses = 0, found = 0, excused = 0, missed = 0, degenerate = 0;
  double seconds = 0;
  std::string first_miss;
};

/// Rotation angle between two rotations (rad), accurate for small angles.
double rotation_angle(const Mat3& a, const Mat3& b) {
  const double chord = (a - b).norm() / std::sqrt(8.0);  // = sin(angle / 2)
  return 2 * std::asin(std::min(1.0, chord));
}

double pose_error(const Pose<double>& a, const Pose<double>& b) {
  return std::max((a.p - b.p).norm(), rotation_angle(a.R, b.R));
}

/// A random pattern with the given sensed counts, in random branch order, each branch's
/// sensed joints chosen at random.
Sensed random_pattern(std::mt19937& rng, std::array<int, 3> counts) {
  std::shuffle(counts.begin(), counts.end(), rng);
  Sensed s{};
  for (int i = 0; i < 3; ++i) {
    std::array<int, 3> joints{0, 1, 2};
    std::shuffle(joints.begin(), joints.end(), rng);
    for (int k = 0; k < counts[i]; ++k) s[i][joints[k]] = true;
  }
  return s;
}

/// The layouts of one branch: revolute only, or with a prismatic joint.
const char* random_layout(std::mt19937& rng, bool prismatic) {
  static const char* const with_p[] = {"RPR", "PRR", "RRP", "PRP", "RPP", "PPR"};
  return prismatic ? with_p[std::uniform_int_distribution<int>(0, 5)(rng)] : "RRR";
}

/// The joints with the unsensed entries overwritten: fdp must not use them.
template <class AllJoints, class AllSensed>
AllJoints hide_unsensed(AllJoints q, const AllSensed& s) {
  for (std::size_t i = 0; i < q.size(); ++i)
    for (int j = 0; j < 3; ++j)
      if (!s[i][j]) q[i][j] = 1234.5;
  return q;
}

/// A number as C++ source that reads back exactly.
std::string literal(double x) {
  if (std::isinf(x)) return x > 0 ? "kInf" : "-kInf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

/// A miss as the initializer of a regression case (test/unit/test_fdp_222.cpp's Recorded):
/// per branch its joints {type, theta, d, a, alpha, beta, lower, upper}, base {phi, r_b, z_b,
/// alpha_b}, centre_3, attachment_P and joint values; then the unsensed pattern.
void print_miss(const DesignSample& ds, const Sensed& s, const std::string& what) {
  std::string out = "// " + what + "\n{{";
  for (int i = 0; i < 3; ++i) {
    const Branch<double>& b = ds.model.branches[i];
    out += "{{";
    for (int j = 0; j < 3; ++j) {
      const Joint<double>& jt = b.joints[j];
      out += "{" + std::to_string(int(jt.type));
      for (const double x : {jt.theta, jt.d, jt.a, jt.alpha, jt.beta, jt.lower, jt.upper}) out += ", " + literal(x);
      out += j < 2 ? "}, " : "}}, ";
    }
    const auto vec = [&](std::initializer_list<double> v) {
      std::string r = "{";
      for (const double x : v) r += (r.size() > 1 ? ", " : "") + literal(x);
      return r + "}";
    };
    out += vec({b.base.phi, b.base.r_b, b.base.z_b, b.base.alpha_b}) + ", ";
    out += vec({b.centre_3.x(), b.centre_3.y(), b.centre_3.z()}) + ", ";
    out += vec({b.attachment_P.x(), b.attachment_P.y(), b.attachment_P.z()}) + ", ";
    out += vec({ds.config.q[i][0], ds.config.q[i][1], ds.config.q[i][2]});
    out += i < 2 ? "},\n " : "}}, ";
  }
  out += "\"" + unsensed_name(s) + "\"},\n";
  std::fputs(out.c_str(), stderr);
}

void count(Tally& t, double best, bool degenerate, double tol, const std::string& what) {
  ++t.poses;
  t.degenerate += degenerate;
  if (best <= tol) {
    ++t.found;
  } else if (degenerate && best <= std::sqrt(tol)) {
    ++t.excused;
  } else {
    ++t.missed;
    if (t.first_miss.empty()) t.first_miss = what + " (nearest answer " + std::to_string(best) + ")";
  }
}

Tally three_branch_case(std::array<int, 3> counts, bool prismatic, long poses, unsigned seed, double tol,
                        bool print_misses) {
  Tally t;
  std::mt19937 rng(seed);
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  FdpResult<double> r;
  const auto start = std::chrono::steady_clock::now();
  for (long n = 0; n < poses; ++n) {
    DesignOptions design;
    for (auto& b : design.types) b = random_layout(rng, prismatic);
    const DesignSample ds = random_design_sample(rng, design);
    const Data<double> d(ds.model);
    const Sensed s = random_pattern(rng, counts);
    fdp(ds.model, d, hide_unsensed(ds.config.q, s), s, r, opt);
    double best = std::numeric_limits<double>::infinity();
    for (const FdpSolution<double>& sol : r.solutions) best = std::min(best, pose_error(sol.pose, ds.config.T_0P));
    const std::string what = "seed " + std::to_string(seed) + " pose " + std::to_string(n) + " " + unsensed_name(s);
    const long missed = t.missed;
    count(t, best, r.degenerate, tol, what);
    if (print_misses && t.missed > missed) print_miss(ds, s, what + " (nearest answer " + std::to_string(best) + ")");
  }
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

Tally four_branch_case(bool concurrent, long poses, unsigned seed, double tol) {
  Tally t;
  std::mt19937 rng(seed);
  FdpOptions<double> opt;
  opt.apply_joint_limits = false;
  FourBranchFdpResult<double> r;
  const auto start = std::chrono::steady_clock::now();
  for (long n = 0; n < poses; ++n) {
    const FourSample fs = random_four(rng);
    const FourBranchData<double> fd(fs.model);
    FourSensed s{};
    for (int i = 0; i < 4; ++i) {
      const int pick = std::uniform_int_distribution<int>(0, 2)(rng);
      // 2-2-2-2: one joint of each branch unsensed; 3-3-1-1: one joint of each concurrent branch sensed.
      for (int j = 0; j < 3; ++j) s[i][j] = concurrent ? j != pick : (i >= 2 || j == pick);
    }
    fdp_four(fs.model, fd, hide_unsensed(fs.q, s), s, r, opt);
    double best = std::numeric_limits<double>::infinity();
    for (const FourBranchSolution<double>& sol : r.solutions) best = std::min(best, distance4(sol.points, fs.p));
    count(t, best, r.degenerate, tol, "pose " + std::to_string(n));
  }
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  long poses = 10000;
  unsigned seed = 1;
  double tol = 1e-6;
  bool check = false;
  long max_misses = 0;
  std::string only;
  bool print_misses = false;
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (!std::strcmp(argv[a], "--poses") && has_value) {
      poses = std::atol(argv[++a]);
    } else if (!std::strcmp(argv[a], "--seed") && has_value) {
      seed = unsigned(std::atol(argv[++a]));
    } else if (!std::strcmp(argv[a], "--tol") && has_value) {
      tol = std::atof(argv[++a]);
    } else if (!std::strcmp(argv[a], "--max-misses") && has_value) {
      max_misses = std::atol(argv[++a]);
    } else if (!std::strcmp(argv[a], "--case") && has_value) {
      only = argv[++a];
    } else if (!std::strcmp(argv[a], "--print-misses")) {
      print_misses = true;
    } else if (!std::strcmp(argv[a], "--check")) {
      check = true;
    } else {
      std::fprintf(stderr, "eval_fdp_round_trip: unknown argument %s\n", argv[a]);
      return 2;
    }
  }
  struct Case {
    const char* name;
    std::array<int, 3> counts;
  };
  const Case cases[] = {{"3-3-3", {3, 3, 3}}, {"3-3-2", {3, 3, 2}}, {"3-3-1", {3, 3, 1}},
                        {"3-2-2", {3, 2, 2}}, {"3-2-1", {3, 2, 1}}, {"2-2-2", {2, 2, 2}}};
  std::printf(
      "| case | design | poses | found | excused (degenerate, answered once) | missed | flagged degenerate | us per "
      "pose |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  long worst = 0;
  const auto row = [&](const std::string& name, const char* design, const Tally& t) {
    std::printf("| %s | %s | %ld | %ld | %ld | %ld | %ld | %.1f |\n", name.c_str(), design, t.poses, t.found, t.excused,
                t.missed, t.degenerate, 1e6 * t.seconds / std::max(1L, t.poses));
    if (!t.first_miss.empty())
      std::fprintf(stderr, "%s %s: first miss: %s\n", name.c_str(), design, t.first_miss.c_str());
    worst = std::max(worst, t.missed);
  };
  const auto selected = [&](const char* name) { return only.empty() || only == name; };
  unsigned k = 0;
  for (const Case& c : cases)
    for (const bool prismatic : {false, true}) {
      const unsigned case_seed = seed * 100 + k++;
      if (selected(c.name))
        row(c.name, prismatic ? "with prismatic" : "revolute",
            three_branch_case(c.counts, prismatic, poses, case_seed, tol, print_misses));
    }
  if (selected("2-2-2-2")) row("2-2-2-2", "3-4 form", four_branch_case(true, poses, seed * 100 + k, tol));
  ++k;
  if (selected("3-3-1-1")) row("3-3-1-1", "3-4 form", four_branch_case(false, poses, seed * 100 + k, tol));
  return check && worst > max_misses ? 1 : 0;
}
