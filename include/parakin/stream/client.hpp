#pragma once
/// A receiving client of the hcd stream (docs/protocol.md), shaped like the haptic-device
/// APIs integrators know (Force Dimension DHD, CHAI3D cGenericHapticDevice): open a port,
/// poll() as often as the application's loop runs, then read position(), orientation(),
/// button(i), status(). It counts lost and reordered packets from `seq`.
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

#include "parakin/stream/packet.hpp"

namespace parakin::stream {

/// The latest state, as the flags say.
struct Status {
  bool valid = false;        ///< a pose packet arrived and its pose-valid bit is set
  bool degraded = false, fault = false, ambiguous = false, near_uncertainty = false;
  bool overrun = false, stale = false, model_reloaded = false;
  std::uint8_t isolated_channel = no_channel;
  std::uint64_t received = 0;      ///< pose packets received
  std::uint64_t lost = 0;          ///< gaps in seq (packets never received)
  std::uint64_t out_of_order = 0;  ///< packets with a seq not above the latest (dropped)
};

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

  void close() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const noexcept { return fd_ >= 0; }
  /// The socket (for select/poll/epoll in the application's own loop).
  int fd() const noexcept { return fd_; }

  /// Reads every datagram waiting; returns the number of pose packets among them. Keeps the
  /// newest pose (by seq) and the newest stats packet. Real-time safe.
  int poll() noexcept {
    int poses = 0;
    std::uint8_t buf[512];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n < 0) {
        if (errno == EINTR) continue;
        break;
      }
      PosePacket p;
      if (decode(buf, std::size_t(n), p)) {
        accept(p);
        ++poses;
      } else if (decode(buf, std::size_t(n), stats_)) {
        have_stats_ = true;
      }
    }
    return poses;
  }

  /// Position of the end-effector in the world frame, metres.
  Eigen::Vector3d position() const noexcept {
    return {pose_.position[0], pose_.position[1], pose_.position[2]};
  }
  /// Orientation: world from end-effector.
  Eigen::Quaterniond orientation() const noexcept {
    return {pose_.quaternion[0], pose_.quaternion[1], pose_.quaternion[2], pose_.quaternion[3]};
  }
  Eigen::Matrix3d rotation() const noexcept { return orientation().toRotationMatrix(); }
  /// Linear velocity, m/s, and angular velocity, rad/s, in the world frame.
  Eigen::Vector3d linear_velocity() const noexcept {
    return {pose_.linear_velocity[0], pose_.linear_velocity[1], pose_.linear_velocity[2]};
  }
  Eigen::Vector3d angular_velocity() const noexcept {
    return {pose_.angular_velocity[0], pose_.angular_velocity[1], pose_.angular_velocity[2]};
  }
  /// Switch i (0 trigger in, 1 trigger out, 2 thumb right, 3 thumb left, 4 grip) pressed.
  bool button(int i) const noexcept { return i >= 0 && i < 8 && ((pose_.buttons >> i) & 1u); }
  std::uint8_t buttons() const noexcept { return pose_.buttons; }
  const Status& status() const noexcept { return status_; }
  /// The newest pose packet, raw.
  const PosePacket& pose() const noexcept { return pose_; }
  /// The newest stats packet; false before the first.
  bool stats(StatsPacket& out) const noexcept {
    if (have_stats_) out = stats_;
    return have_stats_;
  }

  /// Takes a decoded pose packet as if it had been received (for tests and other transports).
  void accept(const PosePacket& p) noexcept {
    if (status_.received > 0 && p.seq <= pose_.seq) {
      ++status_.out_of_order;
      return;
    }
    if (status_.received > 0) status_.lost += p.seq - pose_.seq - 1;
    ++status_.received;
    pose_ = p;
    status_.valid = p.flags & flag::pose_valid;
    status_.degraded = p.flags & flag::degraded;
    status_.fault = p.flags & flag::fault_detected;
    status_.ambiguous = p.flags & flag::ambiguous_mode;
    status_.near_uncertainty = p.flags & flag::near_uncertainty;
    status_.overrun = p.flags & flag::overrun;
    status_.stale = p.flags & flag::stale_input;
    status_.model_reloaded = p.flags & flag::model_reloaded;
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
  PosePacket pose_;
  StatsPacket stats_;
  bool have_stats_ = false;
  Status status_;
};

}  // namespace parakin::stream
