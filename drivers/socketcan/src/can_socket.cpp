// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/can_socket.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace parakin::drivers {
namespace {

std::int64_t ns_of(const timespec& ts) noexcept { return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec; }

std::int64_t now_ns(clockid_t clock) noexcept {
  timespec ts;
  clock_gettime(clock, &ts);
  return ns_of(ts);
}

}  // namespace

std::int64_t can_monotonic_ns() noexcept { return now_ns(CLOCK_MONOTONIC); }

CanSocket::CanSocket(const std::string& who, const std::string& ifname, bool need_fd,
                     const std::vector<can_filter>& filters)
    : where_(who + ": interface " + ifname + ": ") {
  auto fail = [&](const std::string& reason) {
    if (socket_ >= 0) ::close(socket_);
    throw std::runtime_error(where_ + reason);
  };
  auto fail_errno = [&](const char* call) { fail(std::string(call) + ": " + std::strerror(errno)); };
  if (ifname.empty() || ifname.size() >= IFNAMSIZ)
    fail("an interface name has 1 to " + std::to_string(IFNAMSIZ - 1) + " characters");

  socket_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (socket_ < 0)
    fail(std::string("socket(PF_CAN, SOCK_RAW, CAN_RAW): ") + std::strerror(errno) +
         " (a kernel without CAN, or the can-raw module not loaded)");

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname.c_str(), ifname.size() + 1);
  if (::ioctl(socket_, SIOCGIFINDEX, &ifr) < 0) fail(std::strerror(errno));
  const int index = ifr.ifr_ifindex;
  if (::ioctl(socket_, SIOCGIFHWADDR, &ifr) < 0) fail_errno("SIOCGIFHWADDR");
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) fail("not a CAN interface");
  if (::ioctl(socket_, SIOCGIFFLAGS, &ifr) < 0) fail_errno("SIOCGIFFLAGS");
  if (!(ifr.ifr_flags & IFF_UP)) fail("is down (ip link set " + ifname + " up)");
  if (::ioctl(socket_, SIOCGIFMTU, &ifr) < 0) fail_errno("SIOCGIFMTU");
  fd_capable_ = ifr.ifr_mtu == int(CANFD_MTU);
  if (need_fd && !fd_capable_)
    fail("not CAN FD capable (MTU " + std::to_string(ifr.ifr_mtu) + ", CAN FD needs " + std::to_string(CANFD_MTU) +
         ") but the layout is CAN FD");

  const int on = 1;
  if (fd_capable_ && ::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0)
    fail_errno("setsockopt(CAN_RAW_FD_FRAMES)");
  try {
    set_filters(filters);
  } catch (const std::runtime_error&) {
    ::close(socket_);
    throw;
  }
  const can_err_mask_t errors = CAN_ERR_MASK;
  if (::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors) < 0)
    fail_errno("setsockopt(CAN_RAW_ERR_FILTER)");
  if (::setsockopt(socket_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) fail_errno("setsockopt(SO_TIMESTAMPNS)");
  if (::setsockopt(socket_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) fail_errno("setsockopt(SO_RXQ_OVFL)");

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = index;
  if (::bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof address) < 0) fail_errno("bind");
}

CanSocket::~CanSocket() {
  if (socket_ >= 0) ::close(socket_);
}

void CanSocket::set_filters(const std::vector<can_filter>& filters) {
  if (::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   socklen_t(filters.size() * sizeof(can_filter))) < 0)
    throw std::runtime_error(where_ + "setsockopt(CAN_RAW_FILTER): " + std::strerror(errno));
}

CanSocket::Receive CanSocket::receive(ReceivedCanFrame& out) noexcept {
  for (;;) {
    iovec io{&out.frame, sizeof out.frame};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(socket_, &message, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return Receive::empty;
      ++errors_;  // ENETDOWN, ENODEV
      return Receive::error;
    }
    if (n != ssize_t(CAN_MTU) && n != ssize_t(CANFD_MTU)) continue;
    out.fd = n == ssize_t(CANFD_MTU);
    out.t_mono_ns = now_ns(CLOCK_MONOTONIC);
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        // Kernel receive stamps are CLOCK_REALTIME.
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        out.t_mono_ns = ns_of(ts) - (now_ns(CLOCK_REALTIME) - out.t_mono_ns);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        dropped_.store(dropped, std::memory_order_relaxed);
      }
    }
    return Receive::frame;
  }
}

bool CanSocket::send(const canfd_frame& frame, bool fd) noexcept {
  const std::size_t size = fd ? CANFD_MTU : CAN_MTU;
  for (;;) {
    const ssize_t n = ::write(socket_, &frame, size);
    if (n == ssize_t(size)) return true;
    if (n < 0 && errno == EINTR) continue;
    return false;
  }
}

bool CanSocket::wait(std::int64_t until_ns) noexcept {
  const std::int64_t now = now_ns(CLOCK_MONOTONIC);
  const std::int64_t wait_ns = until_ns > now ? until_ns - now : 0;
  const timespec wait{time_t(wait_ns / 1'000'000'000), long(wait_ns % 1'000'000'000)};
  pollfd p{socket_, POLLIN, 0};
  if (::ppoll(&p, 1, &wait, nullptr) < 0 && errno != EINTR) {
    ++errors_;
    return false;
  }
  return true;
}

}  // namespace parakin::drivers
