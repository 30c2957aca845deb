// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the CANopen parsers (drivers/canopen, docs/canopen.md) and candump -l
// lines (drivers/replay) on arbitrary input. The first byte chooses:
//   even: a candump line (the rest as text); a parsed line must be a frame the kernel could
//         carry (classic length <= 8, CAN FD one of the FD lengths, an ID in its range);
//   odd:  a stream of frames (byte: the choice below, byte: length, data, byte: time step) fed
//         to a decoder of two CiA 401 nodes (SYNC or event mode by bit 1), with SYNCs,
//         samples and supervision between; every frame also through the EMCY, heartbeat and
//         SDO reply decoders. The decoder's samples must keep their invariants: channels
//         outside the mapping missing, missing ones 0, ok and stale ones scale * value +
//         offset of a 16-bit value or a switch's 0 / 4095, counters consistent.
// (Exact values for known streams: test/can/test_canopen_codec.cpp, test/can/test_candump.cpp.)
#include <linux/can/error.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "can/rsi_two_nodes.hpp"
#include "fuzz_support.hpp"
#include "parakin/drivers/candump.hpp"
#include "parakin/drivers/canopen_codec.hpp"

namespace {

using namespace parakin;
using namespace parakin::drivers::canopen;
using device::ChannelStatus;

void check_line(const std::uint8_t* data, std::size_t size) {
  drivers::CanLogFrame f;
  const char* reason = nullptr;
  if (!drivers::parse_candump_line(reinterpret_cast<const char*>(data), size, f, reason)) {
    FUZZ_CHECK(reason != nullptr);
    return;
  }
  if (f.fd) {
    const int n = f.frame.len;
    FUZZ_CHECK(n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64);
  } else {
    FUZZ_CHECK(f.frame.len <= CAN_MAX_DLEN);
  }
  if (f.frame.can_id & CAN_EFF_FLAG) FUZZ_CHECK((f.frame.can_id & ~(CAN_EFF_FLAG | CAN_RTR_FLAG)) <= CAN_EFF_MASK);
  FUZZ_CHECK(f.t_ns >= 0);
}

void check_sample(const device::Frame& f) {
  for (int ch = 0; ch < device::max_channels; ++ch) {
    const ChannelStatus s = f.status[std::size_t(ch)];
    const double c = f.counts[std::size_t(ch)];
    FUZZ_CHECK(s <= ChannelStatus::out_of_range);
    if (ch < 18 || s == ChannelStatus::missing) {
      FUZZ_CHECK(s == ChannelStatus::missing && c == 0);
      continue;
    }
    if (ch >= 27) {
      FUZZ_CHECK(c == 0 || c == 4095);
    } else {
      const double v = (c - 2048) * 16;
      FUZZ_CHECK(v == std::floor(v) && v >= -32768 && v <= 32767);
      if (s == ChannelStatus::ok) FUZZ_CHECK(v != 32767 && v != -32768);
    }
  }
}

void check_stream(const std::uint8_t* data, std::size_t size, bool sync) {
  static const std::uint32_t ids[] = {0x000, 0x080, 0x081, 0x082, 0x181, 0x182, 0x281, 0x282, 0x381,
                                      0x382, 0x481, 0x581, 0x582, 0x701, 0x702, 0x703, 0x7FF};
  CanOpenDecoder d(fixtures::rsi_two_nodes(sync, 100'000'000, 0), 0);
  std::int64_t t = 0;
  std::uint64_t samples = 0;
  std::size_t pos = 0;
  auto byte = [&]() -> std::uint8_t { return pos < size ? data[pos++] : 0; };
  while (pos < size) {
    canfd_frame f{};
    // choice: bits 0-4 the COB-ID's index in ids (30: an FD frame, 31: an error frame),
    // bit 5 a sample after the frame, bit 6 a remote frame, bit 7 an 11-bit ID from two bytes.
    const std::uint8_t choice = byte();
    const int index = choice & 0x1F;
    const bool fd = index == 30;
    f.can_id = choice & 0x80 ? (std::uint32_t(byte()) << 3 | byte()) & CAN_SFF_MASK
                             : ids[std::size_t(index) % (sizeof ids / sizeof ids[0])];
    if (choice & 0x40) f.can_id |= CAN_RTR_FLAG;
    if (index == 31) f.can_id = CAN_ERR_FLAG | byte();
    f.len = std::uint8_t(byte() % 9);
    for (int i = 0; i < f.len; ++i) f.data[i] = byte();
    t += byte() * 100'000;
    SdoReply r;
    if (decode_sdo_reply(f, std::uint8_t((f.can_id & 0x7F)), r)) {
      FUZZ_CHECK(r.size >= 0 && r.size <= 4);
      FUZZ_CHECK(r.kind <= SdoReply::Kind::other);
      FUZZ_CHECK(sdo_abort_text(r.abort_code) != nullptr);
    }
    Emcy e;
    if (decode_emcy(f, e)) FUZZ_CHECK(e.node >= 1 && e.node <= 127 && emcy_class_name(e.code) != nullptr);
    std::uint8_t node;
    NmtState state;
    if (decode_heartbeat(f, node, state)) FUZZ_CHECK(nmt_state_name(state) != nullptr);
    d.push(f, fd, t);
    d.supervise(t);
    CanOpenEvent ev;
    while (d.events().pop(ev)) FUZZ_CHECK(!format_event(ev).empty());
    if (choice & 0x20) {
      if (d.any()) {
        device::Frame out;
        d.take(out);
        FUZZ_CHECK(out.seq == samples);
        ++samples;
        check_sample(out);
      }
      if (sync) d.begin_sample(t);
    }
  }
  const CanOpenCounters& c = d.counters();
  FUZZ_CHECK(c.source.frames == samples);
  FUZZ_CHECK(c.partial <= samples);
  FUZZ_CHECK(c.malformed <= c.source.error_frames);
  FUZZ_CHECK(c.bus.error_frames + c.malformed == c.source.error_frames);
  FUZZ_CHECK(c.bus.bus_offs == c.source.bus_off);
  FUZZ_CHECK(c.bus.state >= device::BusState::error_active && c.bus.state <= device::BusState::bus_off);
  FUZZ_CHECK(d.bus_off() == (c.bus.state == device::BusState::bus_off));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  if (data[0] % 2 == 0)
    check_line(data + 1, size - 1);
  else
    check_stream(data + 1, size - 1, data[0] & 2);
  return 0;
}
