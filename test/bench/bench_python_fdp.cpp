// SPDX-License-Identifier: BSD-3-Clause
// The C++ side of bench_python.py: fdp on the example manipulator (thesis 2.4), the joint
// values read from a file of float64 (N x 3 x 3, branch-major) and one sensing pattern.
//   bench_python_fdp FILE PATTERN REPEATS
// Prints one JSON line: single_ns (one call on sample 0, best of REPEATS runs of 20000
// calls), loop_ns (per sample of one pass over all N samples, best of REPEATS), modes (the
// pass's total). CPU time of the process (CLOCK_PROCESS_CPUTIME_ID), as bench_python.py's.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <vector>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"

int main(int argc, char** argv) {
  using namespace parakin;
  if (argc != 4) {
    std::fprintf(stderr, "usage: bench_python_fdp FILE PATTERN REPEATS\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  std::vector<double> values;
  double v;
  while (in.read(reinterpret_cast<char*>(&v), sizeof v)) values.push_back(v);
  Sensed sensed;
  if (values.empty() || values.size() % 9 != 0 || !parse_sensed_pattern(argv[2], sensed)) {
    std::fprintf(stderr, "bench_python_fdp: %s: expected N x 9 float64 and a pattern like 111/110/001\n", argv[1]);
    return 2;
  }
  const int repeats = std::atoi(argv[3]);
  const std::size_t N = values.size() / 9;
  std::vector<Joints<double>> q(N);
  for (std::size_t n = 0; n < N; ++n)
    for (int i = 0; i < 3; ++i) q[n][i] = Vector3<double>(&values[9 * n + 3 * i]);
  const Model<double> model = example_model();
  const Data<double> data(model);
  FdpResult<double> r;
  const auto now = [] {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
  };
  double single = 1e9, loop = 1e9;
  std::size_t modes = 0;
  for (int k = 0; k < repeats; ++k) {
    constexpr int calls = 20000;
    const double t0 = now();
    for (int c = 0; c < calls; ++c) fdp(model, data, q[0], sensed, r);
    single = std::min(single, (now() - t0) / calls);
    modes = 0;
    const double t1 = now();
    for (std::size_t n = 0; n < N; ++n) {
      fdp(model, data, q[n], sensed, r);
      modes += r.solutions.size();
    }
    loop = std::min(loop, (now() - t1) / double(N));
  }
  std::printf("{\"single_ns\": %.1f, \"loop_ns\": %.1f, \"modes\": %zu}\n", single * 1e9, loop * 1e9, modes);
}
