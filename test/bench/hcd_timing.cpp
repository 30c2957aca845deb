// SPDX-License-Identifier: BSD-3-Clause
// hcd's loop timing on this machine (results: HCD_RESULTS.md). Not a test: it asserts
// nothing. Runs the real loop (Loop::run: absolute CLOCK_MONOTONIC deadlines, SCHED_FIFO and
// mlockall when permitted) on the sim backend, sends to a loopback receiver and reports,
// over the whole run: per-cycle compute time p50/p99/max (from every pose packet's compute
// ns), period jitter p99 (upper edge of the summed histogram bucket) and max, overruns.
//   hcd_timing [RATE_HZ [SECONDS [spin|sleep [CPU [warm|cold]]]]]   (spin: busy-wait to the
//   deadlines, hcd's `spin`; CPU: pin the loop thread there, hcd's `cpu`, -1 none; cold:
//   without hcd's `warm_up`)

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "backends.hpp"
#include "loop.hpp"

using namespace parakin;
using namespace parakin::hcd;

int main(int argc, char** argv) {
  const double rate = argc > 1 ? std::atof(argv[1]) : 1000;
  const double seconds = argc > 2 ? std::atof(argv[2]) : 60;
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int size = 8 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
  timeval tv{0, 100000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);

  Config c;
  c.rate = rate;
  c.duration = seconds;
  c.spin = argc > 3 && std::string(argv[3]) == "spin";
  c.cpu = argc > 4 ? std::atoi(argv[4]) : -1;
  c.warm_up = !(argc > 5 && std::string(argv[5]) == "cold");
  c.dest = {"127.0.0.1:" + std::to_string(ntohs(a.sin_port))};
  const std::unique_ptr<ModelState> model = load_model_state(c);
  std::string log;
  double loop_rate = 0;
  const std::unique_ptr<device::Source> source = make_source(c, *model, loop_rate, log);
  UdpSender sender;
  sender.add(c.dest[0]);
  Loop loop(*source, *model, estimation_settings(c), loop_options(c, loop_rate), sender);
  lock_memory(log);
  std::fputs(log.c_str(), stderr);

  std::vector<std::uint32_t> compute;
  compute.reserve(std::size_t(rate * seconds) + 16);
  std::vector<stream::StatsPacket> stats;
  std::atomic<bool> done{false};
  std::thread rx([&] {
    std::uint8_t b[512];
    while (!done) {
      const ssize_t n = ::recv(fd, b, sizeof b, 0);
      stream::PosePacket p;
      stream::StatsPacket s;
      if (n > 0 && stream::decode(b, std::size_t(n), p)) compute.push_back(p.compute_ns);
      else if (n > 0 && stream::decode(b, std::size_t(n), s)) stats.push_back(s);
    }
  });
  std::thread rt([&] { loop.run(); });
  rt.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  done = true;
  rx.join();

  std::sort(compute.begin(), compute.end());
  const auto at = [&](double q) { return compute.empty() ? 0.0 : compute[std::size_t(q * double(compute.size() - 1))] / 1e3; };
  std::array<std::uint64_t, stream::jitter_buckets> hist{};
  std::uint32_t jitter_max = 0;
  for (const stream::StatsPacket& s : stats) {
    for (int k = 0; k < stream::jitter_buckets; ++k) hist[std::size_t(k)] += s.jitter_histogram[std::size_t(k)];
    jitter_max = std::max(jitter_max, s.jitter_max_ns);
  }
  std::uint64_t total = 0, seen = 0;
  for (std::uint64_t h : hist) total += h;
  int p99_bucket = 0;
  for (int k = 0; k < stream::jitter_buckets; ++k) {
    seen += hist[std::size_t(k)];
    if (double(seen) >= 0.99 * double(total)) {
      p99_bucket = k;
      break;
    }
  }
  std::printf("| %.0f Hz | %.0f s | %zu / %llu | %.1f | %.1f | %.1f | < %d | %.1f | %llu |\n", rate, seconds,
              compute.size(), static_cast<unsigned long long>(loop.cycles()), at(0.5), at(0.99),
              compute.empty() ? 0.0 : compute.back() / 1e3, 1 << p99_bucket, jitter_max / 1e3,
              static_cast<unsigned long long>(loop.overruns()));
  std::printf("jitter histogram (bucket 0: < 1 us, k: 2^(k-1)..2^k us):");
  for (std::uint64_t h : hist) std::printf(" %llu", static_cast<unsigned long long>(h));
  std::printf("\n");
  return 0;
}
