// SPDX-License-Identifier: BSD-3-Clause
// Forward displacement timings on the example manipulator (thesis 2.4): the closed forms of
// fdp.hpp against newton_fdp warm-started from the previous sample and cold-started from
// the nominal pose, for each sensing case of thesis 2.1.1. And fdp_four (the 3-4 form,
// thesis chapter 4) for 2-2-2-2 and 3-3-1-1 sensing on 200 seeded random designs at their
// assembled configuration (test/support/four_branch_designs.hpp) and on the constructed
// designs with 8 (2-2-2-2) and 4 (3-3-1-1) modes; counter `modes` as below.
//
// Workload: a fixed seeded closed trajectory of 1000 samples about the Table 2.6/2.7 pose,
// rpy within +-0.3 rad and position within +-0.5 in of it (sums of three seeded sinusoids per
// coordinate), so consecutive samples are 1 kHz-like small steps (at most ~0.01 rad,
// ~0.02 in). Joints from branch_inverse, the solution nearest the previous sample's.
// Besides the time per solve, counters from one untimed pass over the trajectory:
//   truth   - solves that returned the true pose (closed form: the truth among its modes)
//   other   - solves that converged to another assembly mode (Newton only); warm Newton
//             tracks its own previous solution, so after a switch it follows that mode
//   switches    - warm: times the tracked solution left the true mode
//   other_1step - warm: other modes when started from the true previous sample
//   gap_1step   - warm: largest joint distance (rad) of such a mode from the truth
//   failed  - solves that returned false / no solution
//   modes   - mean number of modes the closed form returns
//   iters   - mean Newton steps per solve
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/model/builtin.hpp"

#if __has_include("parakin/kinematics/fdp.hpp")
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "support/four_branch_designs.hpp"
#define PARAKIN_BENCH_HAS_FDP 1
#endif

namespace {

using namespace parakin;

constexpr int kSamples = 1000;
constexpr double kPi = 3.14159265358979323846;

struct Sample {
  Pose<double> pose;
  Joints<double> q;
};

struct Workload {
  Model<double> model = example_model();
  Data<double> data{model};
  Pose<double> nominal;
  std::vector<Sample> samples;
};

const Workload& workload() {
  static const Workload w = [] {
    Workload w;
    w.nominal.R = rotation_from_rpy(Vector3<double>(-0.3, 0.1, 0.2));
    w.nominal.p = Vector3<double>(0.5, -0.1, 0.3);
    const Vector3<double> rpy0(-0.3, 0.1, 0.2);
    // Per coordinate: three harmonics (1..4 cycles per loop) with seeded amplitudes and phases.
    std::mt19937 rng(20240611);
    std::uniform_real_distribution<double> unit(0, 1);
    std::uniform_int_distribution<int> cycles(1, 4);
    double amp[6][3], phase[6][3];
    int freq[6][3];
    for (int c = 0; c < 6; ++c) {
      double total = 0;
      for (int h = 0; h < 3; ++h) {
        amp[c][h] = unit(rng);
        total += amp[c][h];
        phase[c][h] = 2 * kPi * unit(rng);
        freq[c][h] = cycles(rng);
      }
      const double bound = c < 3 ? 0.3 : 0.5;
      for (int h = 0; h < 3; ++h) amp[c][h] *= bound / total;
    }
    Joints<double> previous{Vector3<double>(1.473550925, -2.203317106, 1.813900369),
                            Vector3<double>(1.365411446, -2.159415481, 1.601548489),
                            Vector3<double>(1.512361271, -2.431260684, 1.638358332)};
    for (int k = 0; k < kSamples; ++k) {
      double x[6];
      for (int c = 0; c < 6; ++c) {
        x[c] = 0;
        for (int h = 0; h < 3; ++h) x[c] += amp[c][h] * std::sin(2 * kPi * freq[c][h] * k / kSamples + phase[c][h]);
      }
      Sample s;
      s.pose.R = rotation_from_rpy(Vector3<double>(rpy0 + Vector3<double>(x[0], x[1], x[2])));
      s.pose.p = w.nominal.p + Vector3<double>(x[3], x[4], x[5]);
      bool reachable = true;
      for (int i = 0; i < 3; ++i) {
        StaticVector<Vector3<double>, 8> sol;
        branch_inverse(w.model, w.data, i, Vector3<double>(s.pose * w.model.branches[i].attachment_P), sol);
        if (sol.empty()) {
          reachable = false;
          break;
        }
        int best = 0;
        for (int m = 1; m < int(sol.size()); ++m)
          if ((sol[m] - previous[i]).norm() < (sol[best] - previous[i]).norm()) best = m;
        s.q[i] = sol[best];
      }
      if (!reachable) continue;
      previous = s.q;
      w.samples.push_back(s);
    }
    if (int(w.samples.size()) != kSamples)
      std::fprintf(stderr, "bench_fdp: %d of %d samples unreachable\n", kSamples - int(w.samples.size()), kSamples);
    return w;
  }();
  return w;
}

struct Case {
  const char* name;
  Sensed sensed;
};

// Unsensed joints (1-based): 3-3-2: branch 3 joint 3; 3-3-1: branch 3 joints 1&3; 3-2-2:
// joint 3 of branches 2, 3; 3-2-1: branch 2 joint 3, branch 3 joints 1&3; 2-2-2: joint 2 of
// every branch (the original RSI device had pots on joints 1 and 3 only, thesis 2.5).
const std::array<Case, 6> kCases{{
    {"3-3-3", {{{true, true, true}, {true, true, true}, {true, true, true}}}},
    {"3-3-2", {{{true, true, true}, {true, true, true}, {true, true, false}}}},
    {"3-3-1", {{{true, true, true}, {true, true, true}, {false, true, false}}}},
    {"3-2-2", {{{true, true, true}, {true, true, false}, {true, true, false}}}},
    {"3-2-1", {{{true, true, true}, {true, true, false}, {false, true, false}}}},
    {"2-2-2", {{{true, false, true}, {true, false, true}, {true, false, true}}}},
}};

bool same_pose(const Pose<double>& a, const Pose<double>& b) {
  return (a.R - b.R).norm() < 1e-6 && (a.p - b.p).norm() < 1e-6;
}

// The measured joints: the sensed entries of the truth, the unsensed ones given by `start`.
Joints<double> measured(const Sample& s, const Sensed& sensed, const Joints<double>& start) {
  Joints<double> q = start;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (sensed[i][j]) q[i][j] = s.q[i][j];
  return q;
}

struct Tally {
  int truth = 0, other = 0, failed = 0, switches = -1, other_1step = -1;
  long iterations = 0, modes = 0;
  double gap = -1;  // largest joint distance (rad) of a 1-step other mode from the truth
  void report(benchmark::State& state, int n) const {
    state.counters["truth"] = truth;
    state.counters["other"] = other;
    state.counters["failed"] = failed;
    if (switches >= 0) state.counters["switches"] = switches;
    if (other_1step >= 0) state.counters["other_1step"] = other_1step;
    if (gap >= 0) state.counters["gap_1step"] = gap;
    state.counters["iters"] = double(iterations) / n;
    if (modes > 0) state.counters["modes"] = double(modes) / n;
  }
};

#ifdef PARAKIN_BENCH_HAS_FDP
void BM_ClosedForm(benchmark::State& state, const Case* c) {
  const Workload& w = workload();
  const int n = int(w.samples.size());
  FdpResult<double> result;
  Tally tally;
  for (const Sample& s : w.samples) {
    fdp(w.model, w.data, s.q, c->sensed, result);
    tally.modes += long(result.solutions.size());
    bool found = false;
    for (const auto& sol : result.solutions) found = found || same_pose(sol.pose, s.pose);
    (found ? tally.truth : tally.failed) += 1;
  }
  int k = 0;
  for (auto _ : state) {
    fdp(w.model, w.data, w.samples[k].q, c->sensed, result);
    benchmark::DoNotOptimize(result);
    k = k + 1 == n ? 0 : k + 1;
  }
  tally.report(state, n);
}
#endif

// Warm start: the unsensed joints of the previous sample's solution (the true previous
// joints after a failure, as a tracker would re-seed from another source).
void BM_NewtonWarm(benchmark::State& state, const Case* c) {
  const Workload& w = workload();
  const int n = int(w.samples.size());
  FdpSolution<double> sol;
  NewtonSummary<double> summary;
  Tally tally;
  Joints<double> previous = w.samples[n - 1].q;
  bool on_truth = true;
  tally.switches = 0;
  for (const Sample& s : w.samples) {
    const bool ok = newton_fdp(w.model, w.data, measured(s, c->sensed, previous), c->sensed, sol, {}, &summary);
    tally.iterations += summary.iterations;
    if (!ok) {
      ++tally.failed;
      previous = s.q;
      on_truth = true;
      continue;
    }
    const bool truth = same_pose(sol.pose, s.pose);
    (truth ? tally.truth : tally.other) += 1;
    tally.switches += on_truth && !truth;
    on_truth = truth;
    previous = sol.joints;
  }
  // Timed: started from the truth's previous sample (what tracking gives while on the truth).
  std::vector<Joints<double>> inputs(n);
  tally.other_1step = 0;
  for (int k = 0; k < n; ++k) {
    inputs[k] = measured(w.samples[k], c->sensed, w.samples[k == 0 ? n - 1 : k - 1].q);
    if (newton_fdp(w.model, w.data, inputs[k], c->sensed, sol) && !same_pose(sol.pose, w.samples[k].pose)) {
      ++tally.other_1step;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          tally.gap = std::max(tally.gap, std::abs(std::remainder(sol.joints[i][j] - w.samples[k].q[i][j], 2 * kPi)));
    }
  }
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(newton_fdp(w.model, w.data, inputs[k], c->sensed, sol));
    k = k + 1 == n ? 0 : k + 1;
  }
  tally.report(state, n);
}

// Cold start from the nominal (centre) pose of the workload.
void BM_NewtonCold(benchmark::State& state, const Case* c) {
  const Workload& w = workload();
  const int n = int(w.samples.size());
  FdpSolution<double> sol;
  NewtonSummary<double> summary;
  Tally tally;
  for (const Sample& s : w.samples) {
    const bool ok = newton_fdp_from_pose(w.model, w.data, s.q, c->sensed, w.nominal, sol, {}, &summary);
    tally.iterations += summary.iterations;
    if (!ok) {
      ++tally.failed;
      continue;
    }
    (same_pose(sol.pose, s.pose) ? tally.truth : tally.other) += 1;
  }
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(newton_fdp_from_pose(w.model, w.data, w.samples[k].q, c->sensed, w.nominal, sol));
    k = k + 1 == n ? 0 : k + 1;
  }
  tally.report(state, n);
}

#ifdef PARAKIN_BENCH_HAS_FDP
struct FourInput {
  parakin::test::FourSample sample;
  FourBranchData<double> data;
  FourSensed sensed;
};

/// 2-2-2-2: one random unsensed joint per branch; 3-3-1-1: one random sensed joint on each
/// concurrent branch. Seeded.
std::vector<FourInput> random_four_inputs(bool s3311) {
  std::mt19937 rng(s3311 ? 3311 : 2222);
  std::vector<FourInput> out;
  for (int n = 0; n < 200; ++n) {
    FourInput in{parakin::test::random_four(rng), {}, {}};
    in.data = FourBranchData<double>(in.sample.model);
    for (int i = 0; i < 4; ++i) {
      const int j = std::uniform_int_distribution<int>(0, 2)(rng);
      in.sensed[i] = {true, true, true};
      if (!s3311) in.sensed[i][j] = false;
      if (s3311 && i < 2) in.sensed[i] = {j == 0, j == 1, j == 2};
    }
    out.push_back(std::move(in));
  }
  return out;
}

std::vector<FourInput> constructed_four_input(bool s3311) {
  FourInput in{s3311 ? parakin::test::coaxial_3311_design() : parakin::test::revolute_eight_design(), {}, {}};
  in.data = FourBranchData<double>(in.sample.model);
  if (s3311) {
    in.sensed = parakin::test::sensing_3311();
  } else {
    for (auto& b : in.sensed) b = {false, true, true};
  }
  return {in};
}

void BM_FdpFour(benchmark::State& state, const std::vector<FourInput>* inputs) {
  const int n = int(inputs->size());
  FourBranchFdpResult<double> result;
  FdpOptions<double> options;
  options.apply_joint_limits = false;
  long modes = 0;
  for (const FourInput& in : *inputs) {
    fdp_four(in.sample.model, in.data, in.sample.q, in.sensed, result, options);
    modes += long(result.solutions.size());
  }
  int k = 0;
  for (auto _ : state) {
    const FourInput& in = (*inputs)[k];
    fdp_four(in.sample.model, in.data, in.sample.q, in.sensed, result, options);
    benchmark::DoNotOptimize(result);
    k = k + 1 == n ? 0 : k + 1;
  }
  state.counters["modes"] = double(modes) / n;
}
#endif

const bool kRegistered = [] {
  for (const Case& c : kCases) {
#ifdef PARAKIN_BENCH_HAS_FDP
    benchmark::RegisterBenchmark((std::string("ClosedForm/") + c.name).c_str(), BM_ClosedForm, &c);
#endif
    benchmark::RegisterBenchmark((std::string("NewtonWarm/") + c.name).c_str(), BM_NewtonWarm, &c);
    benchmark::RegisterBenchmark((std::string("NewtonCold/") + c.name).c_str(), BM_NewtonCold, &c);
  }
#ifdef PARAKIN_BENCH_HAS_FDP
  static const std::vector<FourInput> random2222 = random_four_inputs(false), random3311 = random_four_inputs(true),
                                      eight = constructed_four_input(false), coaxial = constructed_four_input(true);
  benchmark::RegisterBenchmark("FdpFour/2-2-2-2/random", BM_FdpFour, &random2222);
  benchmark::RegisterBenchmark("FdpFour/2-2-2-2/eight-mode", BM_FdpFour, &eight);
  benchmark::RegisterBenchmark("FdpFour/3-3-1-1/random", BM_FdpFour, &random3311);
  benchmark::RegisterBenchmark("FdpFour/3-3-1-1/four-mode", BM_FdpFour, &coaxial);
#endif
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
