// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The A/D abstraction the daemon reads through. A backend is configured (may allocate and
/// throw) before the loop starts; in the loop only read() is called, which is noexcept,
/// allocation-free and returns a status. The daemon receives its Source by injection, so a
/// test can hand it any backend.

#include <cstdint>

#include "parakin/device/frame.hpp"

namespace parakin::device {

/// Who sets the pace. `source`: frames arrive at the A/D's own rate and read() waits for
/// the next one. `loop`: the loop samples; read() returns the newest complete frame at
/// once and the loop reports its age.
enum class Pacing : std::uint8_t { source, loop };

/// The outcome of Source::read().
enum class ReadStatus : std::uint8_t {
  frame,          ///< `out` holds a frame
  timeout,        ///< no new frame before the deadline (`out` untouched)
  end_of_stream,  ///< a finite source (replay) is exhausted
  failed,         ///< the device is gone or in error (bus-off, socket error); see counters()
};

/// What a backend has seen since it was opened. Monotonic counters.
struct SourceCounters {
  std::uint64_t frames = 0;          ///< complete frames delivered
  std::uint64_t lost = 0;            ///< samples known to be missing (sequence gaps)
  std::uint64_t late = 0;            ///< frames completed after their deadline
  std::uint64_t out_of_order = 0;    ///< frames or parts with a sequence number from the past
  std::uint64_t error_frames = 0;    ///< bus error frames, CRC or framing errors
  std::uint64_t bus_off = 0;         ///< bus-off events
  std::uint64_t foreign = 0;         ///< frames from an unexpected sender, ignored
};

/// An A/D backend (drivers/sim, drivers/socketcan, drivers/replay). Not thread-safe: one
/// thread (the loop) calls it. Opening it (the backend's constructor) may allocate and throw.
class Source {
 public:
  virtual ~Source() = default;
  /// Whether read() waits for the device's own rate or returns the newest frame at once.
  virtual Pacing pacing() const noexcept = 0;
  /// Waits at most until `deadline_ns` (CLOCK_MONOTONIC) for a frame. Real-time safe.
  virtual ReadStatus read(std::int64_t deadline_ns, Frame& out) noexcept = 0;
  /// The counters since the source was opened. Real-time safe.
  virtual SourceCounters counters() const noexcept = 0;
  /// A short name for logs ("sim", "socketcan can0", "replay FILE").
  virtual const char* name() const noexcept = 0;
};

}  // namespace parakin::device
