// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/socketcan.hpp"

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
#include <vector>

namespace parakin::drivers {
namespace {

std::int64_t ns_of(const timespec& ts) noexcept { return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec; }

std::int64_t now_ns(clockid_t clock) noexcept {
  timespec ts;
  clock_gettime(clock, &ts);
  return ns_of(ts);
}

}  // namespace

SocketCanSource::SocketCanSource(const SocketCanOptions& options)
    : decoder_(options.layout), pacing_(options.pacing), name_("socketcan " + options.interface) {
  const std::string& ifname = options.interface;
  const std::string where = "socketcan: interface " + ifname + ": ";
  auto fail = [&](const std::string& reason) {
    if (socket_ >= 0) ::close(socket_);
    throw std::runtime_error(where + reason);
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
  const bool fd_capable = ifr.ifr_mtu == int(CANFD_MTU);
  if (options.layout.fd && !fd_capable)
    fail("not CAN FD capable (MTU " + std::to_string(ifr.ifr_mtu) + ", CAN FD needs " + std::to_string(CANFD_MTU) +
         ") but the layout is CAN FD");

  // FD frames are received whenever the interface carries them, so a module sending the
  // other frame type shows up as malformed rather than as silence.
  const int on = 1;
  if (fd_capable && ::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0)
    fail_errno("setsockopt(CAN_RAW_FD_FRAMES)");
  const CanLayout& layout = decoder_.layout();
  std::vector<can_filter> filters(std::size_t(layout.parts()));
  for (int k = 0; k < layout.parts(); ++k)
    filters[std::size_t(k)] = {layout.can_id(k), (layout.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG |
                                                     CAN_RTR_FLAG};
  if (::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(), socklen_t(filters.size() * sizeof(can_filter))) <
      0)
    fail_errno("setsockopt(CAN_RAW_FILTER)");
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

SocketCanSource::~SocketCanSource() {
  if (socket_ >= 0) ::close(socket_);
}

bool SocketCanSource::receive() noexcept {
  // Kernel receive stamps are CLOCK_REALTIME; the offset to CLOCK_MONOTONIC is taken once
  // per batch.
  const std::int64_t realtime_minus_monotonic = now_ns(CLOCK_REALTIME) - now_ns(CLOCK_MONOTONIC);
  const int batch = 4096;  // more than a socket queue holds: a bound, not a limit
  for (int i = 0; i < batch; ++i) {
    if (pacing_ == device::Pacing::source && decoder_.ready() > 0) return true;
    canfd_frame frame;
    iovec io{&frame, sizeof frame};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(socket_, &message, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        ++socket_errors_;
        down_ = true;  // ENETDOWN, ENODEV: until the module is heard again
      }
      return !down_;
    }
    down_ = false;
    if (n != ssize_t(CAN_MTU) && n != ssize_t(CANFD_MTU)) continue;
    std::int64_t t_ns = now_ns(CLOCK_MONOTONIC);
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        t_ns = ns_of(ts) - realtime_minus_monotonic;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        socket_dropped_ = dropped;
      }
    }
    decoder_.push(frame, n == ssize_t(CANFD_MTU), t_ns);
    if (pacing_ == device::Pacing::loop) keep_newest();
  }
  return true;
}

void SocketCanSource::keep_newest() noexcept {
  while (decoder_.pop(newest_)) {
    if (have_newest_) ++superseded_;
    have_newest_ = true;
  }
}

bool SocketCanSource::take(device::Frame& out) noexcept {
  if (pacing_ == device::Pacing::source) return decoder_.pop(out);
  keep_newest();
  if (!have_newest_) return false;
  out = newest_;
  have_newest_ = false;
  return true;
}

device::ReadStatus SocketCanSource::read(std::int64_t deadline_ns, device::Frame& out) noexcept {
  for (;;) {
    if (!receive()) return device::ReadStatus::failed;
    const std::int64_t now = now_ns(CLOCK_MONOTONIC);
    decoder_.expire(now);
    if (take(out)) return device::ReadStatus::frame;
    if (decoder_.bus_off()) return device::ReadStatus::failed;
    if (now >= deadline_ns) return device::ReadStatus::timeout;
    const std::int64_t expiry = decoder_.next_expiry_ns();
    const std::int64_t until = expiry < deadline_ns ? expiry : deadline_ns;
    const std::int64_t wait_ns = until > now ? until - now : 0;
    const timespec wait{time_t(wait_ns / 1'000'000'000), long(wait_ns % 1'000'000'000)};
    pollfd p{socket_, POLLIN, 0};
    if (::ppoll(&p, 1, &wait, nullptr) < 0 && errno != EINTR) {
      ++socket_errors_;
      return device::ReadStatus::failed;
    }
  }
}

SocketCanCounters SocketCanSource::can_counters() const noexcept {
  SocketCanCounters c;
  c.codec = decoder_.counters();
  c.superseded = superseded_;
  c.socket_dropped = socket_dropped_;
  c.socket_errors = socket_errors_;
  return c;
}

}  // namespace parakin::drivers
