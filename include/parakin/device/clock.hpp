// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The clocks the loop and the backends stamp frames and packets with. Real-time safe.

#include <time.h>

#include <cstdint>

namespace parakin::device {

/// CLOCK_MONOTONIC, ns.
inline std::int64_t monotonic_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

/// CLOCK_REALTIME (Unix time), ns.
inline std::int64_t realtime_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace parakin::device
