// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// A receiving client of the hcd stream (docs/protocol.md), shaped like the haptic-device
/// APIs integrators know (Force Dimension DHD, CHAI3D cGenericHapticDevice): open a port,
/// poll() as often as the application's loop runs, then read position(), orientation(),
/// button(i), status(). It counts lost and reordered packets from `seq` and notices a
/// restarted hcd (its seq starts again at 0) the way the Python SequenceTracker does.
///
/// Status has three kinds of field. State: of the newest pose, with `valid` and `timed_out`
/// evaluated by status() at the time it is called (a pose read by poll() more than
/// timeout_ns() ago is timed out and not valid). Events, sticky: set by the pose packets read
/// since the previous poll() and cleared when poll() starts, so a loop polling slower than the
/// stream still sees a one-packet reload bit, an overrun, or a press shorter than its period
/// (flags from every pose packet, late ones too; button edges between consecutive accepted
/// poses; a lost packet's event is lost). Counters: totals since the client was constructed.
///
/// POSIX sockets; open() allocates nothing but may fail; poll() is non-blocking,
/// allocation-free and exception-free.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <cmath>

#include "parakin/stream/packet.hpp"

namespace parakin::stream {

/// 50 ms = 50 missed 1 kHz cycles: past a loaded host's scheduling stalls, below human reaction time.
inline constexpr std::int64_t default_timeout_ns = 50'000'000;
/// A seq this far below the newest is a restarted hcd whatever its sample time (as Python's).
inline constexpr std::uint64_t restart_window = 4096;

/// This host's CLOCK_MONOTONIC, ns: the clock of arrival times and of status().
inline std::int64_t monotonic_ns() noexcept {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

/// The stream's state, events since the previous poll() and counters (see the file comment).
struct Status {
  bool valid = false;      ///< the newest pose's pose-valid bit is set and it has not timed out
  bool timed_out = false;  ///< the newest pose arrived more than timeout_ns() ago (none: false)
  /// The newest pose's flag bits degraded, fault_detected, ambiguous_mode, near_uncertainty
  /// and stale_input.
  ///@{
  bool degraded = false, fault = false, ambiguous = false, near_uncertainty = false, stale = false;
  ///@}
  bool frozen = false;     ///< the deadman switch is released: the pose is held
  bool bus_fault = false;  ///< version 3: the CAN bus is passive or off, or dropped frames (flag::bus_fault)
  std::uint8_t isolated_channel = no_channel;  ///< the newest pose's (no_channel: none)

  bool overrun = false;                  ///< sticky: a pose packet had the overrun bit
  bool model_reloaded = false;           ///< sticky: a pose packet had the model-reloaded bit
  std::uint16_t flags_since_poll = 0;    ///< sticky: OR of the flags of every pose packet read
  std::uint8_t pressed_since_poll = 0;   ///< sticky: bit i, button i went down (none on the first pose)
  std::uint8_t released_since_poll = 0;  ///< sticky: bit i, button i went up

  std::uint64_t received = 0;      ///< pose packets accepted
  std::uint64_t lost = 0;          ///< gaps in seq within a run (packets never received)
  std::uint64_t out_of_order = 0;  ///< packets with a seq not above the newest, not a restart (dropped)
  std::uint64_t restarts = 0;      ///< new runs: a seq at or below the newest with a newer sample
                                   ///< time, restart_window or more below it, or that far ahead
                                   ///< with a sample time that does not fit the run (gap_fits)
};

/// The receiving end of the stream: one UDP socket (see the file comment). Before the first
/// pose packet the pose is at the origin with the identity orientation, and not valid.
/// One thread at a time.
class Client {
 public:
  Client() = default;
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  ~Client() { close(); }

  /// Listens on UDP `port` of `address` (IPv4 dotted quad; "0.0.0.0" for any; a multicast
  /// group is joined on any interface). False with errno set on failure.
  bool open(std::uint16_t port, const char* address = "0.0.0.0") {
    close();
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return false;
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    if (::inet_pton(AF_INET, address, &a.sin_addr) != 1) {
      close();
      errno = EINVAL;
      return false;
    }
    const bool multicast = (ntohl(a.sin_addr.s_addr) >> 28) == 14;
    if (multicast) {
      ip_mreq m{};
      m.imr_multiaddr = a.sin_addr;
      m.imr_interface.s_addr = htonl(INADDR_ANY);
      if (::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) != 0) return close_failed();
    }
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return close_failed();
    return true;
  }

  /// Closes the socket, if open; the newest pose, stats and status are kept.
  void close() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  /// A socket is open.
  bool is_open() const noexcept { return fd_ >= 0; }
  /// The socket (for select/poll/epoll in the application's own loop).
  int fd() const noexcept { return fd_; }

  /// Clears the sticky events, then reads every datagram waiting; returns the number of pose
  /// packets among them. Keeps the newest pose (by seq) and the newest stats packet; a pose's
  /// arrival time is monotonic_ns() at this call. Without a socket it only clears the events
  /// (for accept()). Real-time safe.
  int poll() noexcept {
    status_.flags_since_poll = 0;
    status_.pressed_since_poll = status_.released_since_poll = 0;
    int poses = 0;
    if (fd_ < 0) return poses;
    const std::int64_t now_ns = monotonic_ns();
    std::uint8_t buf[512];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n < 0) {
        if (errno == EINTR) continue;
        break;
      }
      PosePacket p;
      if (decode(buf, std::size_t(n), p)) {
        accept(p, now_ns);
        ++poses;
      } else if (decode(buf, std::size_t(n), stats_)) {
        have_stats_ = true;
      }
    }
    return poses;
  }

  /// Position of the end-effector in the world frame, metres.
  Eigen::Vector3d position() const noexcept { return {pose_.position[0], pose_.position[1], pose_.position[2]}; }
  /// Orientation: world from end-effector.
  Eigen::Quaterniond orientation() const noexcept {
    return {pose_.quaternion[0], pose_.quaternion[1], pose_.quaternion[2], pose_.quaternion[3]};
  }
  /// The same as a rotation matrix, R_WE.
  Eigen::Matrix3d rotation() const noexcept { return orientation().toRotationMatrix(); }
  /// Linear velocity (of the end-effector's origin), m/s, and angular velocity, rad/s, in
  /// the world frame.
  ///@{
  Eigen::Vector3d linear_velocity() const noexcept {
    return {pose_.linear_velocity[0], pose_.linear_velocity[1], pose_.linear_velocity[2]};
  }
  Eigen::Vector3d angular_velocity() const noexcept {
    return {pose_.angular_velocity[0], pose_.angular_velocity[1], pose_.angular_velocity[2]};
  }
  ///@}
  /// Switch i (0 trigger in, 1 trigger out, 2 thumb right, 3 thumb left, 4 grip) pressed.
  bool button(int i) const noexcept { return i >= 0 && i < 8 && ((pose_.buttons >> i) & 1u); }
  /// Every switch: bit i is button(i).
  std::uint8_t buttons() const noexcept { return pose_.buttons; }
  /// Switch i went down (up) on a pose read since the previous poll().
  ///@{
  bool pressed(int i) const noexcept { return i >= 0 && i < 8 && ((status_.pressed_since_poll >> i) & 1u); }
  bool released(int i) const noexcept { return i >= 0 && i < 8 && ((status_.released_since_poll >> i) & 1u); }
  ///@}
  /// The status at `now_ns` (this host's CLOCK_MONOTONIC): `valid` and `timed_out` depend on it.
  Status status(std::int64_t now_ns = monotonic_ns()) const noexcept {
    Status s = status_;
    s.timed_out = s.received > 0 && timeout_ns_ > 0 && now_ns - arrival_ns_ > timeout_ns_;
    s.valid = s.valid && !s.timed_out;
    s.overrun = s.flags_since_poll & flag::overrun;
    s.model_reloaded = s.flags_since_poll & flag::model_reloaded;
    return s;
  }
  /// The age (ns since its arrival) beyond which the newest pose is timed out; 0 never
  /// times out. default_timeout_ns until set.
  ///@{
  void set_timeout_ns(std::int64_t ns) noexcept { timeout_ns_ = ns; }
  std::int64_t timeout_ns() const noexcept { return timeout_ns_; }
  ///@}
  /// The newest pose packet, raw.
  const PosePacket& pose() const noexcept { return pose_; }
  /// The newest stats packet (of any version; the bus fields from version 3); false before
  /// the first.
  bool stats(StatsPacket& out) const noexcept {
    if (have_stats_) out = stats_;
    return have_stats_;
  }

  /// Takes a decoded pose packet as if poll() had read it at `arrival_ns` (this host's
  /// CLOCK_MONOTONIC), for tests and other transports.
  void accept(const PosePacket& p, std::int64_t arrival_ns = monotonic_ns()) noexcept {
    status_.flags_since_poll |= p.flags;
    if (status_.received > 0) {
      if (p.seq > pose_.seq && (p.seq - pose_.seq < restart_window || gap_fits(p))) {
        status_.lost += p.seq - pose_.seq - 1;
      } else if (p.seq > pose_.seq || p.t_mono_ns > pose_.t_mono_ns || pose_.seq - p.seq >= restart_window) {
        ++status_.restarts;
        run_start_ = p;
      } else {
        ++status_.out_of_order;
        return;
      }
      status_.pressed_since_poll |= p.buttons & ~pose_.buttons;
      status_.released_since_poll |= pose_.buttons & ~p.buttons;
    }
    if (status_.received == 0) run_start_ = p;
    ++status_.received;
    arrival_ns_ = arrival_ns;
    pose_ = p;
    status_.valid = p.flags & flag::pose_valid;
    status_.degraded = p.flags & flag::degraded;
    status_.fault = p.flags & flag::fault_detected;
    status_.ambiguous = p.flags & flag::ambiguous_mode;
    status_.near_uncertainty = p.flags & flag::near_uncertainty;
    status_.stale = p.flags & flag::stale_input;
    status_.frozen = p.flags & flag::pose_frozen;
    status_.bus_fault = p.flags & flag::bus_fault;
    status_.isolated_channel = p.isolated_channel;
  }

 private:
  bool close_failed() noexcept {
    const int e = errno;
    close();
    errno = e;
    return false;
  }

  int fd_ = -1;
  /// A jump ahead of restart_window or more is lost packets only if its sample time is about
  /// the run's sample spacing times the jump (within 25%); else (a forged or corrupt seq) it
  /// starts a new run, as Python's SequenceTracker does.
  bool gap_fits(const PosePacket& p) const noexcept {
    if (pose_.seq == run_start_.seq || p.t_mono_ns <= pose_.t_mono_ns) return false;
    const auto since = [](std::uint64_t a, std::uint64_t b) { return double(std::int64_t(a - b)); };
    const double spacing = since(pose_.t_mono_ns, run_start_.t_mono_ns) / double(pose_.seq - run_start_.seq);
    const double expected = spacing * double(p.seq - pose_.seq);
    return expected > 0 && std::abs(since(p.t_mono_ns, pose_.t_mono_ns) - expected) <= 0.25 * expected;
  }

  PosePacket pose_;
  PosePacket run_start_;  ///< the first pose of the current run
  StatsPacket stats_;
  bool have_stats_ = false;
  Status status_;  // overrun, model_reloaded, timed_out and valid's timeout: see status()
  std::int64_t arrival_ns_ = 0;
  std::int64_t timeout_ns_ = default_timeout_ns;
};

}  // namespace parakin::stream
