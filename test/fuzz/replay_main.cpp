// SPDX-License-Identifier: BSD-3-Clause
// Stand-in for libFuzzer's driver where only GCC is available: runs the target on every file
// named (directories: every file in them) and, with -runs=N, on N inputs of a seeded random
// generator (-seed=S, default 1) built from the corpus files' bytes and random ones, stopping
// early after -max_total_time=T seconds. Other -flags are libFuzzer's and ignored.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "parakin/sim/random.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

std::vector<std::uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
  long runs = 0;
  double max_seconds = 0;
  std::uint64_t seed = 1;
  std::vector<std::vector<std::uint8_t>> corpus;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("-runs=", 0) == 0) {
      runs = std::strtol(arg.c_str() + 6, nullptr, 10);
    } else if (arg.rfind("-max_total_time=", 0) == 0) {
      max_seconds = std::strtod(arg.c_str() + 16, nullptr);
    } else if (arg.rfind("-seed=", 0) == 0) {
      seed = std::strtoull(arg.c_str() + 6, nullptr, 10);
    } else if (arg[0] == '-') {
      continue;
    } else if (std::filesystem::is_directory(arg)) {
      for (const auto& e : std::filesystem::directory_iterator(arg))
        if (e.is_regular_file()) corpus.push_back(read_file(e.path()));
    } else {
      corpus.push_back(read_file(arg));
    }
  }
  for (const auto& input : corpus) LLVMFuzzerTestOneInput(input.data(), input.size());
  std::printf("replayed %zu corpus inputs\n", corpus.size());
  // Mutations of the corpus: random byte flips, insertions and truncations.
  parakin::sim::Random rng(seed);
  std::vector<std::uint8_t> input;
  const auto start = std::chrono::steady_clock::now();
  long r = 0;
  for (; r < runs; ++r) {
    if (max_seconds > 0 && r % 256 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > max_seconds)
      break;
    if (!corpus.empty() && rng.uniform() < 0.8) {
      input = corpus[rng.next() % corpus.size()];
    } else {
      input.resize(rng.next() % 512);
      for (std::uint8_t& b : input) b = std::uint8_t(rng.next());
    }
    const int edits = 1 + int(rng.next() % 16);
    for (int e = 0; e < edits && !input.empty(); ++e) {
      const std::size_t at = rng.next() % input.size();
      switch (rng.next() % 3) {
        case 0:
          input[at] = std::uint8_t(rng.next());
          break;
        case 1:
          input.insert(input.begin() + std::ptrdiff_t(at), std::uint8_t(rng.next()));
          break;
        case 2:
          input.resize(at + 1);
          break;
      }
    }
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  std::printf("ran %ld generated inputs (seed %llu)\n", r, (unsigned long long)seed);
  return 0;
}
