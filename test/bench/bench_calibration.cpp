// SPDX-License-Identifier: BSD-3-Clause
// Calibration wall time (complete model, 100 poses, target under 2 s). Simulated
// from the thesis's complete-model device (Table 5.9/5.10), calibrated from nominal.

#include <benchmark/benchmark.h>

#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/model/builtin.hpp"

namespace {

using namespace parakin;
using namespace parakin::calibration;

void calibrate_level(benchmark::State& state, const char* level_name, Level level) {
  const Model<double> truth = load_model_file(std::string(PARAKIN_MODELS_DIR) + "/rsi-thesis-" + level_name + ".yaml");
  sim::SensorOptions so;
  so.samples_averaged = 20;
  const auto poses = pose_samples(truth, simulate_random_poses(truth, int(state.range(0)), so, 7));
  const Model<double> start = rsi_nominal_model();
  Options o;
  o.free = free_parameters(start, level);
  for (auto _ : state) {
    Result r = calibrate(start, poses, o);
    benchmark::DoNotOptimize(r.final_cost);
    state.counters["iterations"] = r.iterations;
    state.counters["starts"] = r.starts;
  }
}

void BM_CalibrateComplete(benchmark::State& s) { calibrate_level(s, "complete", Level::complete); }
void BM_CalibrateImproved(benchmark::State& s) { calibrate_level(s, "improved", Level::improved); }
void BM_CalibrateOriginal(benchmark::State& s) { calibrate_level(s, "original", Level::original); }

BENCHMARK(BM_CalibrateComplete)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CalibrateImproved)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CalibrateOriginal)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
