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
  std::uint64_t frames = 0;        ///< complete frames delivered
  std::uint64_t lost = 0;          ///< samples known to be missing (sequence gaps)
  std::uint64_t late = 0;          ///< frames completed after their deadline
  std::uint64_t out_of_order = 0;  ///< frames or parts with a sequence number from the past
  std::uint64_t error_frames = 0;  ///< bus error frames, CRC or framing errors
  std::uint64_t bus_off = 0;       ///< bus-off events
  std::uint64_t foreign = 0;       ///< frames from an unexpected sender, ignored
};

/// A CAN controller's fault-confinement state (ISO 11898-1) as its kernel error frames
/// report it; `none` for a backend without a bus (sim, replay). The values are the stats
/// packet's bus state byte (docs/protocol.md).
enum class BusState : std::uint8_t {
  none = 0,           ///< no bus
  error_active = 1,   ///< both error counters below 96: the controller takes part normally
  error_warning = 2,  ///< an error counter at 96 or more
  error_passive = 3,  ///< an error counter at 128 or more: it sends passive error flags only
  bus_off = 4,        ///< the transmit error counter passed 255: off the bus until restarted
};

/// The bus as a CAN backend sees it: the state now and monotonic counters since the
/// backend was opened. All zero (state none) for a backend without a bus.
struct BusCounters {
  BusState state = BusState::none;         ///< now
  std::uint64_t error_frames = 0;          ///< kernel error frames (CAN_ERR_FLAG), every class
  std::uint64_t warnings = 0;              ///< entries into error-warning (from error-active)
  std::uint64_t passives = 0;              ///< entries into error-passive (from active or warning)
  std::uint64_t bus_offs = 0;              ///< bus-off events
  std::uint64_t restarts = 0;              ///< controller restarts after bus-off (CAN_ERR_RESTARTED)
  std::uint64_t rx_queue_dropped = 0;      ///< frames the kernel dropped on the full socket queue (SO_RXQ_OVFL)
  std::uint64_t controller_overflows = 0;  ///< error frames reporting a controller RX/TX buffer overflow
};

/// An A/D backend (drivers/sim, drivers/socketcan, drivers/canopen, drivers/replay). Not
/// thread-safe: one thread (the loop) calls it. Opening it (the backend's constructor) may
/// allocate and throw.
class Source {
 public:
  virtual ~Source() = default;
  /// Whether read() waits for the device's own rate or returns the newest frame at once.
  virtual Pacing pacing() const noexcept = 0;
  /// Waits at most until `deadline_ns` (CLOCK_MONOTONIC) for a frame. Real-time safe.
  virtual ReadStatus read(std::int64_t deadline_ns, Frame& out) noexcept = 0;
  /// The counters since the source was opened. Real-time safe.
  virtual SourceCounters counters() const noexcept = 0;
  /// The bus's state and counters (a CAN backend); the default has no bus. Real-time safe.
  virtual BusCounters bus() const noexcept { return {}; }
  /// A short name for logs ("sim", "socketcan can0", "replay FILE").
  virtual const char* name() const noexcept = 0;
};

}  // namespace parakin::device
