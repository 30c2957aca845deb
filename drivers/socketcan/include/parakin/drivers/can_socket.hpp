// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/socketcan: a Linux raw CAN / CAN FD socket, the one both CAN backends
/// (socketcan.hpp, canopen.hpp) open and read through. Opening checks the interface and
/// throws std::runtime_error with one line ("socketcan: interface can0: No such device");
/// receive(), send() and wait() are noexcept and allocation-free: real-time safe.

#include <linux/can.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "parakin/device/source.hpp"

namespace parakin::drivers {

/// CLOCK_MONOTONIC now, ns.
std::int64_t can_monotonic_ns() noexcept;

/// One frame as received: the kernel's receive time (SO_TIMESTAMPNS, converted to
/// CLOCK_MONOTONIC) and whether it came as a CAN FD frame.
struct ReceivedCanFrame {
  canfd_frame frame{};         ///< a classic frame in the canfd_frame layout when not `fd`
  bool fd = false;             ///< received as a CAN FD frame
  std::int64_t t_mono_ns = 0;  ///< receive time, ns (CLOCK_MONOTONIC)
};

/// One raw CAN socket bound to one interface (see the file comment). Not copyable.
class CanSocket {
 public:
  /// What receive() found: a frame, nothing queued, or a socket error.
  enum class Receive : std::uint8_t { frame, empty, error };

  /// `who` prefixes every error ("socketcan", "canopen"). `need_fd`: the interface must
  /// carry CAN FD. FD frames are received whenever the interface carries them, so a node
  /// sending the other frame type shows up as malformed rather than as silence. Error
  /// frames of every class, receive timestamps and drop counts (SO_RXQ_OVFL) are on.
  CanSocket(const std::string& who, const std::string& interface, bool need_fd, const std::vector<can_filter>& filters);
  ~CanSocket();
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  /// Replaces the kernel's receive filters (setup time; throws).
  void set_filters(const std::vector<can_filter>& filters);
  /// One queued frame, without waiting. `error`: the interface is down or gone (counted).
  Receive receive(ReceivedCanFrame& out) noexcept;
  /// Sends one frame (FD if `fd`); false if the kernel refused it (queue full, down).
  bool send(const canfd_frame& frame, bool fd = false) noexcept;
  /// Waits for a frame until `until_ns` (CLOCK_MONOTONIC); false on a poll error (counted).
  bool wait(std::int64_t until_ns) noexcept;

  /// The interface carries CAN FD (its MTU is CANFD_MTU).
  bool fd_capable() const noexcept { return fd_capable_; }
  /// Frames the kernel dropped on a full socket queue (known with the next frame queued).
  /// Any thread.
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// A decoder's view of the bus (its error frames) with this socket's drops as
  /// rx_queue_dropped: what a CAN backend's device::Source::bus() reports.
  device::BusCounters bus(device::BusCounters decoded) const noexcept {
    decoded.rx_queue_dropped = dropped();
    return decoded;
  }
  /// Failed receive() and wait() calls, since construction.
  std::uint64_t errors() const noexcept { return errors_; }
  /// The socket's file descriptor.
  int fd() const noexcept { return socket_; }

 private:
  std::string where_;
  int socket_ = -1;
  bool fd_capable_ = false;
  std::atomic<std::uint64_t> dropped_{0};
  std::uint64_t errors_ = 0;
};

}  // namespace parakin::drivers
