// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Non-blocking UDP to a fixed set of IPv4 destinations (unicast or multicast). Open and
/// add destinations before the loop (may throw); send() is real-time safe: one sendto()
/// with MSG_DONTWAIT per destination, errors counted, never fatal (an ICMP port unreachable
/// from a closed receiver must not stop the loop).

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace parakin::hcd {

class UdpSender {
 public:
  static constexpr int max_destinations = 8;

  UdpSender() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(std::string("cannot open a UDP socket: ") + std::strerror(errno));
    const unsigned char ttl = 1, loop = 1;
    ::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
    ::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
  }
  ~UdpSender() { ::close(fd_); }
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  /// Adds HOST:PORT (a name or dotted quad; port 1..65535). Throws std::invalid_argument
  /// with the reason.
  void add(const std::string& host_port) {
    sockaddr_in a = resolve(host_port);
    if (count_ == max_destinations)
      throw std::invalid_argument("at most " + std::to_string(max_destinations) + " destinations");
    destinations_[count_++] = a;
  }

  /// HOST:PORT as an IPv4 address. Throws std::invalid_argument.
  static sockaddr_in resolve(const std::string& host_port) {
    const auto colon = host_port.rfind(':');
    if (colon == std::string::npos || colon == 0) throw std::invalid_argument("not HOST:PORT");
    const std::string host = host_port.substr(0, colon), port = host_port.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > 65535)
      throw std::invalid_argument("port \"" + port + "\" not in 1..65535");
    addrinfo hints{}, *res = nullptr;
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &res);
    if (rc != 0 || !res) throw std::invalid_argument("cannot resolve \"" + host + "\": " + ::gai_strerror(rc));
    sockaddr_in a;
    std::memcpy(&a, res->ai_addr, sizeof a);
    ::freeaddrinfo(res);
    a.sin_port = htons(std::uint16_t(p));
    return a;
  }

  /// Sends one datagram to every destination. Real-time safe.
  void send(const void* data, std::size_t size) noexcept {
    for (int k = 0; k < count_; ++k) {
      const ssize_t n = ::sendto(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL,
                                 reinterpret_cast<const sockaddr*>(&destinations_[k]), sizeof(sockaddr_in));
      if (n != ssize_t(size)) {
        errors_.fetch_add(1, std::memory_order_relaxed);
        last_errno_.store(errno, std::memory_order_relaxed);
      } else {
        sent_.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }

  int size() const noexcept { return count_; }
  std::uint64_t sent() const noexcept { return sent_.load(std::memory_order_relaxed); }
  std::uint64_t errors() const noexcept { return errors_.load(std::memory_order_relaxed); }
  /// errno of the latest failed send (0: none yet).
  int last_errno() const noexcept { return last_errno_.load(std::memory_order_relaxed); }

 private:
  int fd_ = -1;
  std::array<sockaddr_in, max_destinations> destinations_{};
  int count_ = 0;
  std::atomic<std::uint64_t> sent_{0}, errors_{0};
  std::atomic<int> last_errno_{0};
};

}  // namespace parakin::hcd
