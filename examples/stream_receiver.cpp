// SPDX-License-Identifier: BSD-3-Clause
// Receives hcd's pose stream (docs/protocol.md) for DURATION seconds on PORT and prints the
// newest pose (with its position sigma) ten times a second, then the packet counts.
//   stream_receiver [PORT [DURATION]]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "parakin/stream/client.hpp"

int main(int argc, char** argv) {
  const int port = argc > 1 ? std::atoi(argv[1]) : parakin::stream::default_port;
  const double duration = argc > 2 ? std::atof(argv[2]) : 5;
  parakin::stream::Client client;
  if (!client.open(std::uint16_t(port))) {
    std::fprintf(stderr, "stream_receiver: cannot listen on UDP port %d: %s\n", port, std::strerror(errno));
    return 1;
  }
  for (int tick = 0; tick < int(duration * 10); ++tick) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    client.poll();
    const parakin::stream::Status& s = client.status();
    const parakin::stream::PosePacket& p = client.pose();
    if (s.received == 0) continue;
    // sqrt of the position covariance's trace (0: a version 1 stream, no covariance)
    const double sigma = std::sqrt(p.covariance[0] + p.covariance[7] + p.covariance[14]);
    std::printf("seq %llu %s p %.4f %.4f %.4f m sigma %.3f mm  q %.3f %.3f %.3f %.3f\n", (unsigned long long)p.seq,
                s.valid ? "valid" : "invalid", p.position[0], p.position[1], p.position[2], 1e3 * sigma,
                p.quaternion[0], p.quaternion[1], p.quaternion[2], p.quaternion[3]);
  }
  const parakin::stream::Status& s = client.status();
  std::printf("received %llu lost %llu\n", (unsigned long long)s.received, (unsigned long long)s.lost);
  return client.status().received > 0 ? 0 : 1;
}
