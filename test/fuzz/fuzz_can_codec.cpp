// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the CAN codec (drivers/socketcan, docs/can-frame-layout.md) on arbitrary
// input. The first four bytes choose a layout; the rest is a stream of records: an encoded
// part (with arbitrary sequence and counts), an arbitrary frame, an error frame, or an
// expiry, each after a time step. After every step the decoder's output must keep its
// invariants: samples in rising sequence order, statuses valid and consistent with the
// counts (missing: never seen, 0; ok and stale within max_count; out_of_range above),
// channels outside the layout missing, counters consistent. (Exact values and counters for
// known streams: test/unit/test_can_codec.cpp.)
#include <linux/can/error.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "fuzz_support.hpp"
#include "parakin/drivers/can_codec.hpp"

namespace {

using namespace parakin;
using device::ChannelStatus;
using fuzz::Input;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  drivers::CanLayout l;
  const std::uint8_t flags = in.byte();
  l.fd = flags & 1;
  l.extended_id = flags & 2;
  const int max_count = l.fd ? drivers::can_fd_max_channels : device::max_channels;
  l.channel_count = 1 + in.byte() % max_count;
  l.first_channel = in.byte() % (device::max_channels - l.channel_count + 1);
  const std::uint32_t base = std::uint32_t(in.byte()) << 3, highest = std::uint32_t(CAN_SFF_MASK - (l.parts() - 1));
  l.base_id = l.extended_id || base <= highest ? base : highest;
  l.max_count = (flags & 4) ? 0xFFFF : 4095;
  l.sample_period_ns = 1'000'000;
  drivers::CanDecoder decoder(l);

  std::uint64_t popped = 0, previous_seq = 0;
  std::int64_t t = 0;
  device::Frame f;
  while (!in.empty()) {
    const std::uint8_t kind = in.byte();
    const std::uint8_t step = in.byte();
    t += (kind & 0x80) ? std::int64_t(step) * 100 * l.sample_period_ns : std::int64_t(step) * 20'000;
    canfd_frame frame{};
    bool fd = l.fd;
    switch (kind & 3) {
      case 0: {
        drivers::RawCounts counts{};
        const int part = in.byte() % l.parts();
        const std::uint8_t seq = in.byte();
        for (auto& c : counts) c = in.u16();
        drivers::encode_part(l, part, seq, counts, frame);
        break;
      }
      case 1: {
        frame.can_id = in.u32();
        const std::size_t len = in.byte() % (CANFD_MAX_DLEN + 1);
        frame.len = std::uint8_t(len);
        in.bytes(frame.data, len);
        fd = kind & 4;
        break;
      }
      case 2:
        frame.can_id = CAN_ERR_FLAG | (in.u16() & CAN_ERR_MASK);
        frame.len = CAN_ERR_DLC;
        in.bytes(frame.data, CAN_ERR_DLC);
        fd = false;
        break;
      case 3:
        decoder.expire(t);
        FUZZ_CHECK(decoder.next_expiry_ns() > t);
        break;
    }
    if ((kind & 3) != 3) decoder.push(frame, fd, t);
    while (decoder.pop(f)) {
      FUZZ_CHECK(popped == 0 || f.seq > previous_seq);
      previous_seq = f.seq;
      ++popped;
      for (int ch = 0; ch < device::max_channels; ++ch) {
        FUZZ_CHECK(std::uint8_t(f.status[ch]) <= std::uint8_t(ChannelStatus::out_of_range));
        const bool carried = ch >= l.first_channel && ch < l.first_channel + l.channel_count;
        if (!carried) FUZZ_CHECK(f.status[ch] == ChannelStatus::missing && f.counts[ch] == 0);
        switch (f.status[ch]) {
          case ChannelStatus::missing:
            FUZZ_CHECK(f.counts[ch] == 0);
            break;
          case ChannelStatus::ok:
          case ChannelStatus::stale:
            FUZZ_CHECK(f.counts[ch] <= l.max_count);
            break;
          case ChannelStatus::out_of_range:
            FUZZ_CHECK(f.counts[ch] > l.max_count);
            break;
        }
      }
    }
    const drivers::CanCounters& c = decoder.counters();
    FUZZ_CHECK(c.source.frames == popped);
    FUZZ_CHECK(c.overwritten == 0);
    FUZZ_CHECK(c.partial <= c.source.frames);
    FUZZ_CHECK(c.malformed <= c.source.error_frames);
    FUZZ_CHECK(c.source.bus_off <= c.source.error_frames);
    // The bus: every kernel error frame counted once, beside the malformed module frames;
    // at most three state events per error frame (CRTL, BUSOFF, RESTARTED); a state the
    // wire knows.
    FUZZ_CHECK(c.bus.error_frames + c.malformed == c.source.error_frames);
    FUZZ_CHECK(c.bus.bus_offs == c.source.bus_off);
    FUZZ_CHECK(c.bus.warnings + c.bus.passives + c.bus.bus_offs + c.bus.restarts <= 3 * c.bus.error_frames);
    FUZZ_CHECK(c.bus.controller_overflows <= c.bus.error_frames && c.bus.rx_queue_dropped == 0);
    FUZZ_CHECK(c.bus.state >= device::BusState::error_active && c.bus.state <= device::BusState::bus_off);
    FUZZ_CHECK(decoder.bus_off() == (c.bus.state == device::BusState::bus_off));
  }
  return 0;
}
