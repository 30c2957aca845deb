// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/socketcan: the A/D module on a Linux raw CAN / CAN FD socket as a
/// device::Source (frame layout: can_codec.hpp, docs/can-frame-layout.md).
///
/// Pacing: the module free-runs at its own rate and the loop samples it (Pacing::loop):
/// read() takes in every frame that has arrived and returns the newest sample not returned
/// before; older ones it skips are counted in `superseded`. When no new sample is there it
/// waits for one until the deadline (a deadline in the past never blocks). The frame's
/// t_mono_ns is the kernel's receive time of the sample's first frame (CLOCK_MONOTONIC),
/// so the loop's `now - t_mono_ns` is the sample's age. With Pacing::source, read()
/// returns every sample in order instead (the caller keeps up with the module).
///
/// The constructor opens and configures the socket and may throw std::runtime_error with
/// one line ("socketcan: interface can0: No such device"); read() is noexcept,
/// allocation-free and blocks at most until its deadline: real-time safe.

#include <string>

#include "parakin/device/source.hpp"
#include "parakin/drivers/can_codec.hpp"
#include "parakin/drivers/can_socket.hpp"

namespace parakin::drivers {

/// The socketcan backend's configuration (hcd's `socketcan` keys, docs/hcd.md).
struct SocketCanOptions {
  std::string interface = "can0";                ///< the network interface, e.g. "can0", "vcan0"
  CanLayout layout;                              ///< the module's frames (docs/can-frame-layout.md)
  device::Pacing pacing = device::Pacing::loop;  ///< loop: the newest sample; source: every sample in order
};

/// Counters of the backend beyond the decoder's.
struct SocketCanCounters {
  CanCounters codec;             ///< the decoder's counters
  std::uint64_t superseded = 0;  ///< samples skipped for a newer one (Pacing::loop)
  /// Frames the kernel dropped on a full socket queue (SO_RXQ_OVFL: known with the first
  /// frame queued after the drops).
  std::uint64_t socket_dropped = 0;
  std::uint64_t socket_errors = 0;  ///< failed receives (interface down or removed)
};

/// The A/D module on a CAN bus as a Source (socketcan.hpp). Owns the socket; not copyable.
class SocketCanSource final : public device::Source {
 public:
  /// Opens a non-blocking raw CAN socket bound to options.interface, filtered to the
  /// layout's IDs and error frames (CAN FD frames too when the interface carries them).
  /// Throws std::runtime_error with one line if the interface is missing, down, not CAN, or
  /// not CAN FD capable for an FD layout; std::invalid_argument for an invalid layout.
  explicit SocketCanSource(const SocketCanOptions& options);

  device::Pacing pacing() const noexcept override { return pacing_; }
  /// `failed` while the bus is off (until the controller restarts) or the interface is
  /// down or gone (until a frame arrives again).
  device::ReadStatus read(std::int64_t deadline_ns, device::Frame& out) noexcept override;
  device::SourceCounters counters() const noexcept override { return decoder_.counters().source; }
  /// The bus's state from its error frames, their counters and the socket's drops.
  device::BusCounters bus() const noexcept override { return socket_.bus(decoder_.counters().bus); }
  const char* name() const noexcept override { return name_.c_str(); }

  /// The decoder's and the socket's counters. Real-time safe.
  SocketCanCounters can_counters() const noexcept;
  /// The layout the module is decoded with.
  const CanLayout& layout() const noexcept { return decoder_.layout(); }
  /// The socket's file descriptor (owned by this source; for poll()).
  int fd() const noexcept { return socket_.fd(); }

 private:
  /// Feeds the decoder what has arrived (at most a bounded batch); false on a socket error.
  bool receive() noexcept;
  bool take(device::Frame& out) noexcept;
  /// Pacing::loop: moves decoded samples into newest_, counting the ones it replaces.
  void keep_newest() noexcept;

  CanDecoder decoder_;
  device::Pacing pacing_;
  std::string name_;
  CanSocket socket_;
  bool down_ = false;
  device::Frame newest_{};
  bool have_newest_ = false;
  std::uint64_t superseded_ = 0;
};

}  // namespace parakin::drivers
