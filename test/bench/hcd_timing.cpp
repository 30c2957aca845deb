// SPDX-License-Identifier: BSD-3-Clause
// hcd's loop timing on this machine (results: HCD_RESULTS.md). Not a test: it asserts
// nothing. Runs the real loop (Loop::run: absolute CLOCK_MONOTONIC deadlines, SCHED_FIFO and
// mlockall when permitted) on the sim backend, sends to a loopback receiver and reports,
// over the whole run: per-cycle compute time p50/p99/max (from every pose packet's compute
// ns), period jitter p99 (upper edge of the summed histogram bucket) and max, overruns.
//   hcd_timing [RATE_HZ [SECONDS [spin|sleep [CPU [warm|cold]]]]]   (spin: busy-wait to the
//   deadlines, hcd's `spin`; CPU: pin the loop thread there, hcd's `cpu`, -1 none; cold:
//   without hcd's `warm_up`)
// Where hcd is built with its ROS 2 topics, the run is made twice, one after the other: ROS 2
// off, then on (the publisher thread at the loop rate, and a DDS subscriber in this process
// taking every pose: docs/ros2.md), one table row each.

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
#ifdef PARAKIN_HAVE_ROS2
#include <dds/dds.h>

#include "publisher.hpp"
#include "ros2_msgs.h"
#endif

using namespace parakin;
using namespace parakin::hcd;

namespace {

void measure(const Config& base, bool ros2) {
  const double rate = base.rate, seconds = base.duration;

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

  Config c = base;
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
      if (n > 0 && stream::decode(b, std::size_t(n), p))
        compute.push_back(p.compute_ns);
      else if (n > 0 && stream::decode(b, std::size_t(n), s))
        stats.push_back(s);
    }
  });
#ifdef PARAKIN_HAVE_ROS2
  // A subscriber that takes every pose, on a domain of this process's own.
  std::unique_ptr<ros2::Publisher> publisher;
  dds_entity_t participant = 0;
  std::atomic<std::uint64_t> taken{0};
  std::thread subscriber;
  if (ros2) {
    ros2::Options o = ros2::options_from(c, model->name());
    o.domain_id = int(::getpid() % 200) + 1;
    publisher = std::make_unique<ros2::Publisher>(o, loop);
    participant = dds_create_participant(dds_domainid_t(o.domain_id), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
    const dds_entity_t topic = dds_create_topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                                ("rt/" + o.ns + "/pose").c_str(), nullptr, nullptr);
    const dds_entity_t reader = dds_create_reader(participant, topic, q, nullptr);
    dds_delete_qos(q);
    subscriber = std::thread([&, reader] {
      void* samples[16] = {};
      dds_sample_info_t info[16];
      while (!done) {
        const int n = dds_take(reader, samples, info, 16, 16);
        if (n > 0) taken += std::uint64_t(n);
        if (n > 0) dds_return_loan(reader, samples, n);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    publisher->start();
  }
#else
  if (ros2) return;
#endif
  std::thread rt([&] { loop.run(); });
  rt.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  done = true;
  rx.join();
#ifdef PARAKIN_HAVE_ROS2
  if (publisher) {
    publisher->stop();
    subscriber.join();
    dds_delete(participant);
    std::fprintf(stderr, "ros2: %llu poses published, %llu taken by the subscriber\n",
                 static_cast<unsigned long long>(publisher->published()),
                 static_cast<unsigned long long>(taken.load()));
  }
#endif

  std::sort(compute.begin(), compute.end());
  const auto at = [&](double q) {
    return compute.empty() ? 0.0 : compute[std::size_t(q * double(compute.size() - 1))] / 1e3;
  };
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
  std::printf("| %s | %.0f Hz | %.0f s | %zu / %llu | %.1f | %.1f | %.1f | < %d | %.1f | %llu |\n", ros2 ? "on" : "off",
              rate, seconds, compute.size(), static_cast<unsigned long long>(loop.cycles()), at(0.5), at(0.99),
              compute.empty() ? 0.0 : compute.back() / 1e3, 1 << p99_bucket, jitter_max / 1e3,
              static_cast<unsigned long long>(loop.overruns()));
  std::printf("jitter histogram (bucket 0: < 1 us, k: 2^(k-1)..2^k us):");
  for (std::uint64_t h : hist) std::printf(" %llu", static_cast<unsigned long long>(h));
  std::printf("\n");
  ::close(fd);
}

}  // namespace

int main(int argc, char** argv) {
  Config c;
  c.rate = argc > 1 ? std::atof(argv[1]) : 1000;
  c.duration = argc > 2 ? std::atof(argv[2]) : 60;
  c.spin = argc > 3 && std::string(argv[3]) == "spin";
  c.cpu = argc > 4 ? std::atoi(argv[4]) : -1;
  c.warm_up = !(argc > 5 && std::string(argv[5]) == "cold");
  std::printf(
      "| ROS 2 | rate | run | packets / cycles | compute p50 (us) | p99 | max | jitter p99 (us) | max | overruns |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  measure(c, false);
#ifdef PARAKIN_HAVE_ROS2
  measure(c, true);
#endif
  return 0;
}
