// SPDX-License-Identifier: BSD-3-Clause
// Fault monitor cycle times (fault/monitor.hpp) on the simulated RSI hand controller: 1000
// frames at 1 kHz along a seeded trajectory over the workspace, 0.7-count noise.
//   AllAgree      - no fault: hardware checks, parity test, windowed bias test, one
//                   Gauss-Newton step, covariance and the sensitivity flags (the daemon's
//                   usual cycle; the CUSUM is off by default)
//   Latched       - a reading latched as failed: closed-form 3-3-2 (all modes), continuity
//                   choice, polish, 8-reading parity and covariance
//   Isolating     - a 40-count bias never allowed to latch: every cycle runs the isolation
//                   (linearised w-tests of the nine hypotheses, least-squares eight-reading
//                   solves of those not clearly rejected, at least three), plus the pose
//   IsolatingNine - the same with all nine eight-reading solves every cycle
//                   (MonitorOptions::isolation_solves = 9)
#include <benchmark/benchmark.h>

#include <climits>
#include <vector>

#include "parakin/fault/monitor.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/device.hpp"

namespace {

using namespace parakin;

std::vector<device::Frame> frames(const Model<double>& model, const sim::Fault* fault) {
  sim::DeviceSimulator device(model, sim::Trajectory(sim::rsi_workspace(), 3), sim::SensorOptions{}, 4);
  if (fault) device.sensors().add_fault(*fault);
  std::vector<device::Frame> out(1000);
  for (std::size_t i = 0; i < out.size(); ++i) device.sample(1.0 + double(i) * 1e-3, i, out[i]);
  return out;
}

void run(benchmark::State& state, const fault::MonitorOptions& options, const sim::Fault* fault, bool expect_latch) {
  const Model<double> model = rsi_nominal_model();
  const std::vector<device::Frame> f = frames(model, fault);
  fault::Monitor<double> monitor(model, options);
  std::size_t i = 0;
  long detected = 0, latched = 0, cycles = 0;
  for (auto _ : state) {
    const auto& s = monitor.update(f[i], double(f[i].t_mono_ns) * 1e-9);
    benchmark::DoNotOptimize(s.T_0P.p.data());
    detected += s.detected;
    latched += s.latched != 0;
    ++cycles;
    if (++i == f.size()) {
      i = 0;
      monitor.reset();
    }
  }
  state.counters["detected"] = double(detected) / double(cycles);
  state.counters["latched"] = double(latched) / double(cycles);
  if (expect_latch != (latched > 0)) state.SkipWithError("unexpected latch state");
}

void AllAgree(benchmark::State& state) { run(state, fault::MonitorOptions{}, nullptr, false); }

void Latched(benchmark::State& state) {
  const sim::Fault fault{21, sim::FaultKind::open, 0, 0.0};
  run(state, fault::MonitorOptions{}, &fault, true);
}

void isolating(benchmark::State& state, int solves) {
  fault::MonitorOptions options;
  options.confirm_samples = INT_MAX;
  options.checks.max_counts_per_s = 1e9;
  options.isolation_solves = solves;
  const sim::Fault fault{22, sim::FaultKind::bias, 40, 0.0};
  run(state, options, &fault, false);
}
void Isolating(benchmark::State& state) { isolating(state, fault::MonitorOptions{}.isolation_solves); }
void IsolatingNine(benchmark::State& state) { isolating(state, 9); }

BENCHMARK(AllAgree);
BENCHMARK(Latched);
BENCHMARK(Isolating);
BENCHMARK(IsolatingNine);

}  // namespace

BENCHMARK_MAIN();
