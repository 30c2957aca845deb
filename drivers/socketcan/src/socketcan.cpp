// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/socketcan.hpp"

namespace parakin::drivers {
namespace {

/// One kernel filter per part ID, remote frames excluded.
std::vector<can_filter> part_filters(const CanLayout& layout) {
  layout.validate();
  std::vector<can_filter> filters(std::size_t(layout.parts()));
  for (int k = 0; k < layout.parts(); ++k)
    filters[std::size_t(k)] = {layout.can_id(k),
                               (layout.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG};
  return filters;
}

}  // namespace

SocketCanSource::SocketCanSource(const SocketCanOptions& options)
    : decoder_(options.layout),
      pacing_(options.pacing),
      name_("socketcan " + options.interface),
      socket_("socketcan", options.interface, options.layout.fd, part_filters(options.layout)) {}

bool SocketCanSource::receive() noexcept {
  const int batch = 4096;  // more than a socket queue holds: a bound, not a limit
  for (int i = 0; i < batch; ++i) {
    if (pacing_ == device::Pacing::source && decoder_.ready() > 0) return true;
    ReceivedCanFrame r;
    const CanSocket::Receive got = socket_.receive(r);
    if (got == CanSocket::Receive::empty) return !down_;
    if (got == CanSocket::Receive::error) {
      down_ = true;  // until the module is heard again
      return false;
    }
    down_ = false;
    decoder_.push(r.frame, r.fd, r.t_mono_ns);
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
    const std::int64_t now = can_monotonic_ns();
    decoder_.expire(now);
    if (take(out)) return device::ReadStatus::frame;
    if (decoder_.bus_off()) return device::ReadStatus::failed;
    if (now >= deadline_ns) return device::ReadStatus::timeout;
    const std::int64_t expiry = decoder_.next_expiry_ns();
    if (!socket_.wait(expiry < deadline_ns ? expiry : deadline_ns)) return device::ReadStatus::failed;
  }
}

SocketCanCounters SocketCanSource::can_counters() const noexcept {
  SocketCanCounters c;
  c.codec = decoder_.counters();
  c.superseded = superseded_;
  c.socket_dropped = socket_.dropped();
  c.socket_errors = socket_.errors();
  return c;
}

}  // namespace parakin::drivers
