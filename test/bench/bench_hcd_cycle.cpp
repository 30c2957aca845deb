// SPDX-License-Identifier: BSD-3-Clause
// The compute of one hcd cycle without waiting (Google Benchmark; results in
// HCD_RESULTS.md): Estimator::step on recorded simulator frames (fault monitor, filter, eq.
// D.1, FDP 3-3-3 and 3-3-2 with mode tracking, conditioning, velocity, the pose filter;
// the pose filter's update alone; also without the
// monitor, with a fixed layout's conditioning index every cycle, and a four-branch model's
// 2-2-2-2), and a whole
// Loop::cycle on the sim backend (which includes the simulator's own inverse kinematics and
// the UDP send).

#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "backends.hpp"
#include "loop.hpp"
#include "parakin/drivers/sim.hpp"

namespace parakin::hcd {
namespace {

std::vector<device::Frame> frames(Config c, const ModelState& m, int n) {
  c.backend = "sim";
  c.sim_seed = 2;
  double rate = 0;
  std::string log;
  const std::unique_ptr<device::Source> sim = make_source(c, m, rate, log);
  std::vector<device::Frame> out(static_cast<std::size_t>(n), device::Frame{});
  for (device::Frame& f : out) sim->read(0, f);
  return out;
}

// Cold: as in the loop, where the ~1 ms between cycles lets other work evict the caches,
// each step is timed alone after 8 MiB (twice this machine's L2) have been streamed through.
void run_pipeline(benchmark::State& state, const Config& c, bool cold = false) {
  const std::unique_ptr<ModelState> model = load_model_state(c);
  const std::vector<device::Frame> f = frames(c, *model, 2000);
  estimation::Estimator<double> p(estimation_settings(c));
  p.set_model(model.get());
  std::vector<std::uint64_t> junk(cold ? std::size_t(1) << 20 : 0, 1);
  std::size_t k = 0;
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (std::uint64_t& x : junk) sum += x++;
    benchmark::DoNotOptimize(sum);
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(p.step(f[k]).flags);
    if (cold) state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    k = (k + 1) % f.size();
    if (k == 0) p.reset();  // the recording starts again: not a jump of every reading
  }
}

void BM_PipelineStep333(benchmark::State& state) { run_pipeline(state, Config{}); }
BENCHMARK(BM_PipelineStep333);

void BM_PipelineStep333Cold(benchmark::State& state) { run_pipeline(state, Config{}, true); }
BENCHMARK(BM_PipelineStep333Cold)->UseManualTime();

// The streamed pose's constant-velocity filter alone (estimation/pose_filter.hpp), one
// update per iteration on the monitor's poses and covariances of recorded frames: the part
// of BM_PipelineStep333 the covariance adds.
void BM_PoseFilterUpdate(benchmark::State& state) {
  const Config c;
  const std::unique_ptr<ModelState> model = load_model_state(c);
  const std::vector<device::Frame> f = frames(c, *model, 2000);
  struct Measured {
    Pose<double> T;
    Eigen::Matrix<double, 6, 6> C;
    std::int64_t t_ns;
  };
  std::vector<Measured> m;
  for (const device::Frame& frame : f) {
    const fault::MonitorStatus<double>& s = model->monitor->update(frame, 1e-9 * double(frame.t_mono_ns));
    if (s.pose_valid && s.covariance_valid) m.push_back({s.T_0P, s.covariance, frame.t_mono_ns});
  }
  const estimation::Settings settings = estimation_settings(c);
  estimation::PoseFilter<double> filter;
  filter.set_options(settings.acceleration_noise_m, settings.angular_acceleration_noise, settings.innovation_gate);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(filter.update(m[k].T, m[k].C, m[k].t_ns));
    if (++k == m.size()) {
      k = 0;
      filter.reset();
    }
  }
}
BENCHMARK(BM_PoseFilterUpdate);

void BM_PipelineStep333NoMonitorCold(benchmark::State& state) {
  Config c;
  c.monitor = false;
  run_pipeline(state, c, true);
}
BENCHMARK(BM_PipelineStep333NoMonitorCold)->UseManualTime();

void BM_PipelineStep333NoMonitor(benchmark::State& state) {
  Config c;
  c.monitor = false;
  run_pipeline(state, c);
}
BENCHMARK(BM_PipelineStep333NoMonitor);

void BM_PipelineStep333Layout332(benchmark::State& state) {
  Config c;
  c.uncertainty_layout = "111/111/110";
  run_pipeline(state, c);
}
BENCHMARK(BM_PipelineStep333Layout332);

void BM_PipelineStep332(benchmark::State& state) {
  Config c;
  c.sim_fault = {"20:open:1:0"};
  run_pipeline(state, c);
}
BENCHMARK(BM_PipelineStep332);

// The 3-4 form (models/rsi-four-branch.yaml, 2-2-2-2): fdp_four, tracking, the 3-4
// conditioning index and velocity over four branches; no monitor.
void BM_PipelineStepFour2222(benchmark::State& state) {
  Config c;
  c.model_file = PARAKIN_MODELS_DIR "/rsi-four-branch.yaml";
  run_pipeline(state, c);
}
BENCHMARK(BM_PipelineStepFour2222);

/// Arg 1: with the warm-up step (hcd's default), 0: without.
void BM_LoopCycleSim(benchmark::State& state) {
  Config c;
  c.dest = {"127.0.0.1:9"};
  c.warm_up = state.range(0) != 0;
  const std::unique_ptr<ModelState> model = load_model_state(c);
  double rate = 0;
  std::string log;
  const std::unique_ptr<device::Source> source = make_source(c, *model, rate, log);
  UdpSender sender;
  sender.add(c.dest[0]);
  Loop loop(*source, *model, estimation_settings(c), loop_options(c, rate), sender);
  for (auto _ : state) benchmark::DoNotOptimize(loop.cycle(0, 0));
}
BENCHMARK(BM_LoopCycleSim)->Arg(1)->Arg(0);

}  // namespace
}  // namespace parakin::hcd

BENCHMARK_MAIN();
