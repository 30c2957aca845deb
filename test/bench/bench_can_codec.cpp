// SPDX-License-Identifier: BSD-3-Clause
// The CAN codec's cost per sample (drivers/socketcan, docs/can-frame-layout.md): decoding
// the RSI device's 14 channels from five classic frames or one CAN FD frame into a
// device::Frame, and encoding them. Figures: docs/can-frame-layout.md.
#include <benchmark/benchmark.h>

#include <vector>

#include "parakin/drivers/can_codec.hpp"
#include "parakin/sim/random.hpp"

namespace {

using namespace parakin;

constexpr int samples = 1024;

std::vector<canfd_frame> stream(const drivers::CanLayout& l) {
  sim::Random rng(1);
  std::vector<canfd_frame> frames;
  for (int s = 0; s < samples; ++s) {
    drivers::RawCounts c{};
    for (auto& v : c) v = std::uint16_t(1024 + rng.next() % 2049);
    for (int k = 0; k < l.parts(); ++k) {
      canfd_frame f;
      drivers::encode_part(l, k, std::uint64_t(s), c, f);
      frames.push_back(f);
    }
  }
  return frames;
}

/// One sample per iteration: its frames pushed, the assembled device::Frame popped.
void decode(benchmark::State& state, bool fd) {
  drivers::CanLayout l;
  l.fd = fd;
  const std::vector<canfd_frame> frames = stream(l);
  drivers::CanDecoder decoder(l);
  device::Frame out;
  std::size_t i = 0;
  std::int64_t t = 0;
  for (auto _ : state) {
    for (int k = 0; k < l.parts(); ++k, i = (i + 1) % frames.size()) decoder.push(frames[i], fd, t += 200'000);
    benchmark::DoNotOptimize(decoder.pop(out));
    benchmark::DoNotOptimize(out);
  }
  state.counters["frames_per_sample"] = l.parts();
}

void encode(benchmark::State& state, bool fd) {
  drivers::CanLayout l;
  l.fd = fd;
  drivers::RawCounts c{};
  c.fill(2048);
  canfd_frame f;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    for (int k = 0; k < l.parts(); ++k) {
      drivers::encode_part(l, k, seq, c, f);
      benchmark::DoNotOptimize(f);
    }
    ++seq;
  }
}

BENCHMARK_CAPTURE(decode, classic, false);
BENCHMARK_CAPTURE(decode, fd, true);
BENCHMARK_CAPTURE(encode, classic, false);
BENCHMARK_CAPTURE(encode, fd, true);

}  // namespace

BENCHMARK_MAIN();
