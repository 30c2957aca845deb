// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/can_codec.hpp"

#include <linux/can/error.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

namespace parakin::drivers {
namespace {

using device::ChannelStatus;

constexpr std::int64_t int64_max = std::numeric_limits<std::int64_t>::max();

/// The smallest CAN FD payload length (0..8, 12, 16, 20, 24, 32, 48, 64) holding `n` bytes.
int fd_length(int n) noexcept {
  if (n <= 8) return n;
  if (n <= 24) return (n + 3) / 4 * 4;
  if (n <= 32) return 32;
  return n <= 48 ? 48 : 64;
}

int first_channel_of(const CanLayout& layout, int part) noexcept {
  return layout.first_channel + (layout.fd ? 0 : part * can_channels_per_part);
}

[[noreturn]] void invalid(const char* format, long long a, long long b = 0, long long c = 0) {
  char line[160];
  std::snprintf(line, sizeof line, format, a, b, c);
  throw std::invalid_argument(std::string("socketcan: ") + line);
}

}  // namespace

int CanLayout::payload_bytes(int part) const noexcept {
  const int n = 1 + 2 * channels_in(part);
  return fd ? fd_length(n) : n;
}

void CanLayout::validate() const {
  const int max_count = fd ? can_fd_max_channels : device::max_channels;
  if (channel_count < 1 || channel_count > max_count)
    invalid(fd ? "channel_count %lld: must be 1..%lld for CAN FD" : "channel_count %lld: must be 1..%lld",
            channel_count, max_count);
  if (first_channel < 0 || first_channel + channel_count > device::max_channels)
    invalid("first_channel %lld + channel_count %lld: beyond the %lld A/D channels", first_channel, channel_count,
            device::max_channels);
  const std::uint32_t id_max = extended_id ? CAN_EFF_MASK : CAN_SFF_MASK;
  if (base_id > id_max || id_max - base_id < std::uint32_t(parts() - 1))
    invalid("base_id 0x%llx: its %lld frame IDs exceed the %lld-bit range", base_id, parts(), extended_id ? 29 : 11);
  if (sample_period_ns < 10'000 || sample_period_ns > 10'000'000'000)
    invalid("sample_period_ns %lld: must be 10 us to 10 s", sample_period_ns);
}

RawCounts raw_counts_from_frame(const device::Frame& f) noexcept {
  RawCounts raw;
  for (int ch = 0; ch < device::max_channels; ++ch) {
    const double c = f.counts[ch];
    raw[ch] = f.status[ch] != ChannelStatus::ok || !(c == c) ? std::uint16_t(0xFFFF)
              : c <= 0                                       ? std::uint16_t(0)
              : c >= 0xFFFE                                  ? std::uint16_t(0xFFFE)
                                                             : std::uint16_t(std::lround(c));
  }
  return raw;
}

void encode_part(const CanLayout& layout, int part, std::uint64_t seq, const RawCounts& counts,
                 canfd_frame& out) noexcept {
  out = canfd_frame{};
  out.can_id = layout.can_id(part);
  out.len = std::uint8_t(layout.payload_bytes(part));
  out.flags = layout.fd ? CANFD_BRS : 0;
  out.data[0] = std::uint8_t(seq);
  const int first = first_channel_of(layout, part);
  for (int j = 0; j < layout.channels_in(part); ++j) {
    const std::uint16_t v = counts[first + j];
    out.data[1 + 2 * j] = std::uint8_t(v);
    out.data[2 + 2 * j] = std::uint8_t(v >> 8);
  }
}

CanDecoder::CanDecoder(const CanLayout& layout) : layout_(layout) {
  layout_.validate();
  all_parts_ = (1u << layout_.parts()) - 1;
}

void CanDecoder::push(const canfd_frame& f, bool fd, std::int64_t t_ns) noexcept {
  expire(t_ns);
  if (f.can_id & CAN_ERR_FLAG) return push_error(f);
  const bool extended = (f.can_id & CAN_EFF_FLAG) != 0;
  const std::uint32_t id = f.can_id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if ((f.can_id & CAN_RTR_FLAG) || extended != layout_.extended_id || id < layout_.base_id ||
      id - layout_.base_id >= std::uint32_t(layout_.parts())) {
    ++counters_.source.foreign;
    return;
  }
  const int part = int(id - layout_.base_id);
  if (fd != layout_.fd || f.len != layout_.payload_bytes(part)) {
    ++counters_.malformed;
    ++counters_.source.error_frames;
    return;
  }
  push_part(part, f, t_ns);
}

bool apply_error_frame(const canfd_frame& f, device::BusCounters& bus) noexcept {
  using device::BusState;
  const BusState before = bus.state;
  const auto enter = [&](BusState s) {
    if (s > bus.state) {
      if (s == BusState::error_warning) ++bus.warnings;
      if (s == BusState::error_passive) ++bus.passives;
      if (s == BusState::bus_off) ++bus.bus_offs;
    }
    bus.state = s;
  };
  ++bus.error_frames;
  if ((f.can_id & CAN_ERR_CRTL) && f.len >= 2) {
    const std::uint8_t d = f.data[1];
    if (d & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) ++bus.controller_overflows;
    if (d & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
      enter(BusState::error_passive);
    else if (d & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
      enter(BusState::error_warning);
    else if (d & CAN_ERR_CRTL_ACTIVE)
      enter(BusState::error_active);
  }
  if (f.can_id & CAN_ERR_BUSOFF) enter(BusState::bus_off);
  if (f.can_id & CAN_ERR_RESTARTED) {
    ++bus.restarts;
    bus.state = BusState::error_active;
  }
  return bus.state != before;
}

void CanDecoder::push_error(const canfd_frame& f) noexcept {
  apply_error_frame(f, counters_.bus);
  ++counters_.source.error_frames;
  counters_.source.bus_off = counters_.bus.bus_offs;
}

void CanDecoder::push_part(int part, const canfd_frame& f, std::int64_t t_ns) noexcept {
  bus_heard(counters_.bus);  // a good frame from the module: the bus works
  const std::uint8_t seq8 = f.data[0];
  std::uint64_t seq;
  if (!have_head_) {
    seq = seq8;
    advance(seq, t_ns);
  } else {
    const std::uint64_t elapsed = t_ns > last_t_ ? std::uint64_t(t_ns) - std::uint64_t(last_t_) : 0;
    const std::uint64_t period = std::uint64_t(layout_.sample_period_ns);
    const int ahead = std::int8_t(std::uint8_t(seq8 - std::uint8_t(head_)));
    if (elapsed > 64 * period) {
      // After a long silence the 8-bit counter may have wrapped: take the step nearest the
      // elapsed time that matches it modulo 256.
      ++counters_.resyncs;
      const std::uint64_t m = std::uint8_t(seq8 - std::uint8_t(head_)), periods = elapsed / period;
      std::uint64_t step = periods <= m ? m : m + (periods - m + 128) / 256 * 256;
      if (step == 0) step = 256;
      seq = head_ + step;
      advance(seq, t_ns);
    } else if (ahead > 0) {
      seq = head_ + std::uint64_t(ahead);
      advance(seq, t_ns);
    } else if (std::uint64_t(-ahead) > head_) {
      ++counters_.source.out_of_order;
      return;
    } else {
      seq = head_ - std::uint64_t(-ahead);
    }
  }
  Slot& slot = slots_[seq & 1];
  if (slot.state == SlotState::empty || slot.seq != seq) {
    ++counters_.source.out_of_order;  // older than the two samples kept
    return;
  }
  const std::uint32_t bit = 1u << part;
  if (slot.received & bit) {
    ++counters_.duplicates;
    return;
  }
  if (slot.state == SlotState::closed) {
    ++counters_.source.late;
    return;
  }
  if (seq < head_) ++counters_.source.out_of_order;  // overtaken by the next sample, still used
  if (t_ns > last_t_) last_t_ = t_ns;
  slot.received |= bit;
  const int first = first_channel_of(layout_, part);
  for (int j = 0; j < layout_.channels_in(part); ++j)
    slot.raw[first + j] = std::uint16_t(f.data[1 + 2 * j] | f.data[2 + 2 * j] << 8);
  if (slot.received == all_parts_) {
    close_older_than(seq);
    close(slot);
  }
}

void CanDecoder::advance(std::uint64_t seq, std::int64_t t_ns) noexcept {
  if (have_head_) {
    counters_.source.lost += seq - head_ - 1;
    close_older_than(seq - 1);
  }
  Slot& slot = slots_[seq & 1];
  slot = Slot{};
  slot.state = SlotState::open;
  slot.seq = seq;
  slot.first_t = t_ns;
  have_head_ = true;
  head_ = seq;
  if (t_ns > last_t_) last_t_ = t_ns;
}

void CanDecoder::close_older_than(std::uint64_t seq) noexcept {
  Slot* older = &slots_[0];
  Slot* newer = &slots_[1];
  if (newer->seq < older->seq) std::swap(older, newer);
  for (Slot* s : {older, newer})
    if (s->state == SlotState::open && s->seq < seq) close(*s);
}

std::int64_t CanDecoder::expiry(const Slot& s) const noexcept {
  const std::int64_t allowance = layout_.sample_period_ns + layout_.sample_period_ns / 2;
  return s.first_t > int64_max - allowance ? int64_max : s.first_t + allowance;
}

void CanDecoder::expire(std::int64_t now_ns) noexcept {
  Slot* older = &slots_[0];
  Slot* newer = &slots_[1];
  if (newer->seq < older->seq) std::swap(older, newer);
  for (Slot* s : {older, newer})
    if (s->state == SlotState::open && expiry(*s) <= now_ns) {
      close_older_than(s->seq);
      close(*s);
    }
}

std::int64_t CanDecoder::next_expiry_ns() const noexcept {
  std::int64_t t = int64_max;
  for (const Slot& s : slots_)
    if (s.state == SlotState::open && expiry(s) < t) t = expiry(s);
  return t;
}

void CanDecoder::close(Slot& s) noexcept {
  s.state = SlotState::closed;
  if (queue_size_ == queue_capacity) {
    queue_head_ = (queue_head_ + 1) % queue_capacity;
    --queue_size_;
    ++counters_.overwritten;
  }
  device::Frame& out = queue_[(queue_head_ + queue_size_++) % queue_capacity];
  out = device::Frame{};
  out.seq = s.seq;
  out.t_mono_ns = s.first_t;
  for (int i = 0; i < layout_.channel_count; ++i) {
    const int ch = layout_.first_channel + i;
    const int part = layout_.fd ? 0 : i / can_channels_per_part;
    Last& last = last_[ch];
    if (s.received & (1u << part)) {
      last.value = s.raw[ch];
      last.status = last.value > layout_.max_count ? ChannelStatus::out_of_range : ChannelStatus::ok;
    } else if (last.status == ChannelStatus::ok) {
      last.status = ChannelStatus::stale;
    }
    out.counts[ch] = last.value;
    out.status[ch] = last.status;
  }
  ++counters_.source.frames;
  if (s.received != all_parts_) ++counters_.partial;
}

bool CanDecoder::pop(device::Frame& out) noexcept {
  if (queue_size_ == 0) return false;
  out = queue_[queue_head_];
  queue_head_ = (queue_head_ + 1) % queue_capacity;
  --queue_size_;
  return true;
}

}  // namespace parakin::drivers
