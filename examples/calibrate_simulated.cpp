// SPDX-License-Identifier: BSD-3-Clause
// Fixture-free calibration (thesis chapter 5) of a simulated unit whose sensor offsets and
// link lengths differ from the nominal model: 60 poses read through the electronics (20
// samples averaged per pose, 0.7-count noise), the `improved` level solved from the nine
// readings alone, then the branch-end distance errors before and after (inches).
#include <cstdio>
#include <random>

#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/model/builtin.hpp"

int main() {
  using namespace parakin;
  using namespace parakin::calibration;
  const Model<double> nominal = rsi_nominal_model();

  // The unit on the bench: every offset off by up to 0.02 rad, every link off by up to 0.02 in.
  Model<double> truth = nominal;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> off(-0.02, 0.02);
  for (int i = 0; i < parameter_count; ++i)
    if (is_offset(kind_of(i)) || is_length(kind_of(i))) parameter(truth, i) += off(rng);

  sim::SensorOptions electronics;
  electronics.samples_averaged = 20;
  const std::vector<PoseSample> poses = pose_samples(nominal, simulate_random_poses(truth, 60, electronics, 11));

  Options options;
  options.free = free_parameters(nominal, Level::improved);
  try {
    const Result r = calibrate(nominal, poses, options);
    std::printf("converged %s after %d iterations; rank %d, condition number %.0f\n", r.converged ? "yes" : "no",
                r.iterations, r.identifiability.rank, r.identifiability.condition_number);
    const char* edge[3] = {"AB", "BC", "AC"};
    for (int e = 0; e < 3; ++e)
      std::printf("%s distance error: mean %+.5f std %.5f in before, mean %+.5f std %.5f in after\n", edge[e],
                  r.before[e].mean, r.before[e].std, r.after[e].mean, r.after[e].std);
    return r.converged ? 0 : 1;
  } catch (const CalibrationError& e) {
    std::fprintf(stderr, "calibrate: %s\n", e.what());
    return 2;
  }
}
