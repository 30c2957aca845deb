// SPDX-License-Identifier: BSD-3-Clause
// Screw-theory costs per control cycle on the example manipulator (thesis 2.4), over a fixed
// seeded set of 1000 reachable configurations about the Table 2.6/2.7 pose (rpy within
// +-0.3 rad, position within +-0.5 in):
//   ConditioningIndex - conditioning_index() for a layout (what the daemon's near-uncertainty
//                       flag needs each cycle; target < 5 us)
//   WrenchAnalysis    - wrench_system() + analyse() (rank, singular values, twists)
//   ForwardVelocity   - forward_velocity() from the layout's joint rates
//   InverseStatics    - inverse_statics() (least-norm torques) for a platform wrench
// Results: RESULTS.md beside this file.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "parakin/model/builtin.hpp"
#include "parakin/screw/velocity.hpp"
#include "parakin/sim/workspace.hpp"

namespace {

using namespace parakin;

struct Workload {
  Model<double> model = example_model();
  Data<double> data{model};
  std::vector<Joints<double>> q;
};

const Workload& workload() {
  static const Workload w = [] {
    Workload w;
    std::mt19937 rng(20240611);
    std::uniform_real_distribution<double> u(-1, 1);
    Joints<double> near{Vector3<double>(1.473550925, -2.203317106, 1.813900369),
                        Vector3<double>(1.365411446, -2.159415481, 1.601548489),
                        Vector3<double>(1.512361271, -2.431260684, 1.638358332)};
    while (w.q.size() < 1000) {
      Pose<double> T;
      T.R = rotation_from_rpy(Vector3<double>(-0.3 + 0.3 * u(rng), 0.1 + 0.3 * u(rng), 0.2 + 0.3 * u(rng)));
      T.p = Vector3<double>(0.5 + 0.5 * u(rng), -0.1 + 0.5 * u(rng), 0.3 + 0.5 * u(rng));
      Joints<double> q;
      if (sim::joints_at_pose(w.model, w.data, T, q, &near)) w.q.push_back(q);
    }
    return w;
  }();
  return w;
}

Actuated layout_of(int k) {
  switch (k) {
    case 0:
      return {{{true, false, true}, {true, false, true}, {true, false, true}}};  // 2-2-2
    case 1:
      return {{{true, true, true}, {true, true, false}, {false, true, false}}};  // 3-2-1
    case 2:
      return {{{true, true, true}, {true, true, true}, {true, true, false}}};  // 3-3-2
    default:
      return all_sensed();  // 3-3-3
  }
}
const char* const kNames[] = {"2-2-2", "3-2-1", "3-3-2", "3-3-3"};

void ConditioningIndex(benchmark::State& state) {
  const Workload& w = workload();
  const Actuated a = layout_of(int(state.range(0)));
  WrenchSystem<double> ws;
  std::size_t n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(conditioning_index(w.model, w.data, w.q[n], a, ws));
    n = (n + 1) % w.q.size();
  }
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(ConditioningIndex)->DenseRange(0, 3);

void WrenchAnalysisFull(benchmark::State& state) {
  const Workload& w = workload();
  const Actuated a = layout_of(int(state.range(0)));
  WrenchSystem<double> ws;
  WrenchAnalysis<double> an;
  std::size_t n = 0;
  for (auto _ : state) {
    wrench_system(w.model, w.data, w.q[n], a, ws);
    analyse(ws, an);
    benchmark::DoNotOptimize(an.index);
    n = (n + 1) % w.q.size();
  }
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(WrenchAnalysisFull)->DenseRange(0, 3);

void ForwardVelocity(benchmark::State& state) {
  const Workload& w = workload();
  const Actuated a = layout_of(int(state.range(0)));
  WrenchSystem<double> ws;
  Joints<double> qdot{Vector3<double>(0.1, -0.2, 0.3), Vector3<double>(0.2, 0.1, -0.1),
                      Vector3<double>(-0.3, 0.2, 0.1)};
  Screw<double> V;
  std::size_t n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(forward_velocity(w.model, w.data, w.q[n], qdot, a, V, ws));
    n = (n + 1) % w.q.size();
  }
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(ForwardVelocity)->DenseRange(0, 3);

void InverseStatics(benchmark::State& state) {
  const Workload& w = workload();
  const Actuated a = layout_of(int(state.range(0)));
  WrenchSystem<double> ws;
  const Screw<double> F = (Screw<double>() << 0.1, -0.2, 1.0, 0.3, 0.2, -0.1).finished();
  Joints<double> tau;
  std::size_t n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(inverse_statics(w.model, w.data, w.q[n], a, F, tau, ws));
    n = (n + 1) % w.q.size();
  }
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(InverseStatics)->DenseRange(0, 3);

}  // namespace

BENCHMARK_MAIN();
