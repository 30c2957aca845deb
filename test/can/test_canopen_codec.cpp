// SPDX-License-Identifier: BSD-3-Clause
// drivers/canopen codec (docs/canopen.md): NMT, SYNC, heartbeat, EMCY and SDO messages byte
// for byte (CiA 301), the mapping resolution and its errors, and seeded random streams of
// TPDOs from several nodes with lost TPDOs, overflow codes, EMCYs, silent and stopped nodes,
// checked against exact values, statuses and counters; the bus state from error frames; a
// TPDO from before its SYNC never mixed in; no allocation on the decode path.
#define EIGEN_RUNTIME_NO_MALLOC
#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <array>
#include <stdexcept>
#include <vector>

#include "can/rsi_two_nodes.hpp"
#include "parakin/drivers/canopen_codec.hpp"
#include "parakin/sim/random.hpp"
#include "support/allocation_counter.hpp"

namespace parakin::drivers::canopen {
namespace {

using device::ChannelStatus;

canfd_frame frame(std::uint32_t id, std::vector<std::uint8_t> data) {
  canfd_frame f{};
  f.can_id = id;
  f.len = std::uint8_t(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
  return f;
}

std::vector<std::uint8_t> bytes(const canfd_frame& f) { return {f.data, f.data + f.len}; }

TEST(CanOpenMessages, NmtAndSync) {
  canfd_frame f;
  encode_nmt(NmtCommand::start, 5, f);
  EXPECT_EQ(f.can_id, 0x000u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x01, 0x05}));
  encode_nmt(NmtCommand::enter_pre_operational, 0, f);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x80, 0x00}));
  encode_sync(f);
  EXPECT_EQ(f.can_id, 0x080u);
  EXPECT_EQ(f.len, 0);
}

TEST(CanOpenMessages, Heartbeat) {
  std::uint8_t node = 0;
  NmtState state;
  ASSERT_TRUE(decode_heartbeat(frame(0x703, {0x05}), node, state));
  EXPECT_EQ(node, 3);
  EXPECT_EQ(state, NmtState::operational);
  ASSERT_TRUE(decode_heartbeat(frame(0x77F, {0x7F}), node, state));
  EXPECT_EQ(node, 127);
  EXPECT_EQ(state, NmtState::pre_operational);
  ASSERT_TRUE(decode_heartbeat(frame(0x701, {0x84}), node, state));  // toggle bit set: stopped
  EXPECT_EQ(state, NmtState::stopped);
  ASSERT_TRUE(decode_heartbeat(frame(0x701, {0x00}), node, state));
  EXPECT_EQ(state, NmtState::boot_up);
  ASSERT_TRUE(decode_heartbeat(frame(0x701, {0x33}), node, state));
  EXPECT_EQ(state, NmtState::unknown);
  EXPECT_FALSE(decode_heartbeat(frame(0x700, {0x05}), node, state));
  EXPECT_FALSE(decode_heartbeat(frame(0x703, {0x05, 0x00}), node, state));
  EXPECT_FALSE(decode_heartbeat(frame(0x703 | CAN_RTR_FLAG, {0x05}), node, state));
  EXPECT_FALSE(decode_heartbeat(frame(0x703 | CAN_EFF_FLAG, {0x05}), node, state));
}

TEST(CanOpenMessages, Emcy) {
  Emcy e;
  ASSERT_TRUE(decode_emcy(frame(0x082, {0x10, 0x32, 0x05, 1, 2, 3, 4, 5}), e));
  EXPECT_EQ(e.node, 2);
  EXPECT_EQ(e.code, 0x3210);
  EXPECT_EQ(e.error_register, 0x05);
  EXPECT_EQ(e.vendor[4], 5);
  EXPECT_STREQ(emcy_class_name(e.code), "voltage");
  EXPECT_STREQ(emcy_class_name(0), "error reset");
  EXPECT_FALSE(decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), e));  // SYNC
  EXPECT_FALSE(decode_emcy(frame(0x082, {0x10, 0x32, 0x05}), e));
  CanOpenEvent ev;
  ev.kind = CanOpenEvent::Kind::emcy;
  ev.emcy = {2, 0x3210, 0x05, {1, 2, 3, 4, 5}};
  EXPECT_EQ(format_event(ev), "canopen: node 2: EMCY 0x3210 (voltage), error register 0x05, vendor 01 02 03 04 05");
}

TEST(CanOpenMessages, SdoRequests) {
  canfd_frame f;
  encode_sdo_upload(3, 0x1018, 1, f);
  EXPECT_EQ(f.can_id, 0x603u);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}));
  const std::uint8_t commands[] = {0x2F, 0x2B, 0x27, 0x23};  // 1, 2, 3, 4 bytes
  for (int size = 1; size <= 4; ++size) {
    encode_sdo_download(3, 0x1A01, 2, 0x64010210, size, f);
    EXPECT_EQ(f.data[0], commands[size - 1]) << size;
    EXPECT_EQ(f.data[1], 0x01);
    EXPECT_EQ(f.data[2], 0x1A);
    EXPECT_EQ(f.data[3], 2);
    EXPECT_EQ(f.data[4], 0x10);
    EXPECT_EQ(f.data[7], size == 4 ? 0x64 : 0);
  }
}

TEST(CanOpenMessages, SdoReplies) {
  SdoReply r;
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x43, 0x18, 0x10, 0x01, 0x78, 0x56, 0x34, 0x12}), 3, r));
  EXPECT_EQ(r.kind, SdoReply::Kind::upload);
  EXPECT_EQ(r.index, 0x1018);
  EXPECT_EQ(r.sub, 1);
  EXPECT_EQ(r.value, 0x12345678u);
  EXPECT_EQ(r.size, 4);
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x4B, 0x17, 0x10, 0x00, 0x64, 0x00, 0xEE, 0xEE}), 3, r));
  EXPECT_EQ(r.value, 100u);
  EXPECT_EQ(r.size, 2);
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x4F, 0x00, 0x1A, 0x00, 0x04, 0xEE, 0xEE, 0xEE}), 3, r));
  EXPECT_EQ(r.value, 4u);
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x42, 0x00, 0x1A, 0x01, 1, 2, 3, 4}), 3, r));  // size not indicated
  EXPECT_EQ(r.value, 0x04030201u);
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}), 3, r));
  EXPECT_EQ(r.kind, SdoReply::Kind::download);
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x80, 0x18, 0x10, 0x02, 0x00, 0x00, 0x02, 0x06}), 3, r));
  EXPECT_EQ(r.kind, SdoReply::Kind::abort);
  EXPECT_EQ(r.abort_code, 0x06020000u);
  EXPECT_STREQ(sdo_abort_text(r.abort_code), "object does not exist in the object dictionary");
  ASSERT_TRUE(decode_sdo_reply(frame(0x583, {0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0}), 3, r));
  EXPECT_EQ(r.kind, SdoReply::Kind::segmented);
  EXPECT_EQ(r.value, 20u);
  EXPECT_FALSE(decode_sdo_reply(frame(0x584, {0x60, 0, 0, 0, 0, 0, 0, 0}), 3, r));  // another node
  EXPECT_FALSE(decode_sdo_reply(frame(0x583, {0x60, 0, 0, 0}), 3, r));
}

TEST(CanOpenMapping, DefaultMappingResolves) {
  const TpdoMaps maps = cia401_default_mapping(2, 12, 1);
  EXPECT_EQ(maps[0].cob_id, 0x182u);
  EXPECT_EQ(maps[3].cob_id, 0x482u);
  ASSERT_EQ(maps[1].mapped.size(), 4u);
  EXPECT_EQ(mapping_value(maps[1].mapped[1]), 0x64010210u);
  for (int a = 1; a <= 12; ++a) {
    ChannelSpec s;
    s.channel = a;
    s.object = object_analog_inputs;
    s.sub = std::uint8_t(a);
    const ChannelMap m = resolve_channel(2, s, maps);
    EXPECT_EQ(m.cob_id, default_tpdo_cob_id(2 + (a - 1) / 4, 2));
    EXPECT_EQ(m.byte, 2 * ((a - 1) % 4));
    EXPECT_EQ(m.type, ValueType::i16);
  }
  ChannelSpec sw;
  sw.channel = 27;
  sw.object = object_digital_inputs;
  sw.sub = 1;
  sw.bit = 4;
  const ChannelMap m = resolve_channel(2, sw, maps);
  EXPECT_EQ(m.cob_id, 0x182u);
  EXPECT_EQ(m.type, ValueType::bit);
  EXPECT_EQ(m.bit, 4);
}

TEST(CanOpenMapping, ErrorsNameNodeChannelAndObject) {
  const TpdoMaps maps = cia401_default_mapping(2, 4, 0);
  ChannelSpec s;
  s.channel = 26;
  s.object = object_analog_inputs;
  s.sub = 5;
  try {
    resolve_channel(2, s, maps);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "canopen: node 2: channel 26: object 0x6401 sub 5 is not in a valid TPDO of the node (TPDO2 0x282: "
              "0x6401/1 0x6401/2 0x6401/3 0x6401/4)");
  }
  s.sub = 1;
  s.type_given = true;
  s.type = ValueType::u8;
  EXPECT_THROW(resolve_channel(2, s, maps), std::invalid_argument);  // 16 bits mapped, u8 asked
  ChannelSpec raw;
  raw.channel = 20;
  raw.pdo = 2;
  raw.byte = 7;
  raw.type = ValueType::u16;
  EXPECT_THROW(resolve_channel(2, raw, maps), std::invalid_argument);  // beyond 8 bytes
  raw.byte = 6;
  EXPECT_EQ(resolve_channel(2, raw, maps).cob_id, 0x282u);
  raw.pdo = 0;
  EXPECT_THROW(resolve_channel(2, raw, maps), std::invalid_argument);  // no place
}

TEST(CanOpenMapping, ValuesRoundTripAndOverflowCodes) {
  sim::Random rng(21);
  for (int trial = 0; trial < 2000; ++trial) {
    const ValueType type = ValueType(rng.next() % 7);
    std::uint8_t data[8] = {};
    const int size = type == ValueType::bit ? 1 : value_bits(type) / 8;
    const int byte = int(rng.next() % std::uint64_t(9 - size));
    const int bit = int(rng.next() % 8);
    const std::int64_t v = std::int64_t(rng.next());
    encode_value(data, byte, bit, type, v);
    bool overflow = false;
    const double got = decode_value(data, byte, bit, type, overflow);
    double want = 0;
    switch (type) {
      case ValueType::u8:
        want = std::uint8_t(v);
        break;
      case ValueType::i8:
        want = std::int8_t(v);
        break;
      case ValueType::u16:
        want = std::uint16_t(v);
        break;
      case ValueType::i16:
        want = std::int16_t(v);
        break;
      case ValueType::u32:
        want = std::uint32_t(v);
        break;
      case ValueType::i32:
        want = std::int32_t(v);
        break;
      case ValueType::bit:
        want = double(v & 1);
        break;
    }
    EXPECT_EQ(got, want);
  }
  std::uint8_t data[8] = {0xFF, 0x7F, 0x00, 0x80, 0xFF, 0xFF};
  bool overflow = false;
  decode_value(data, 0, -1, ValueType::i16, overflow);
  EXPECT_TRUE(overflow);
  decode_value(data, 2, -1, ValueType::i16, overflow);
  EXPECT_TRUE(overflow);
  decode_value(data, 4, -1, ValueType::u16, overflow);
  EXPECT_TRUE(overflow);
  decode_value(data, 1, -1, ValueType::i16, overflow);  // 0x007F
  EXPECT_FALSE(overflow);
}

DecoderConfig rsi_config(bool sync, std::int64_t heartbeat_ns) {
  return fixtures::rsi_two_nodes(sync, heartbeat_ns, heartbeat_ns);
}

struct Pdos {
  std::vector<canfd_frame> frames;  ///< TPDO2, TPDO3 of node 1; TPDO1, TPDO2 of node 2
};

/// The TPDOs of one sample with analog values `a` (ch18..26) and switch bits.
Pdos encode_sample(const std::array<std::int16_t, 9>& a, std::uint8_t switches) {
  Pdos p;
  for (int n = 0; n < 2; ++n) {
    canfd_frame f = frame(default_tpdo_cob_id(2 + n, 1), {0, 0, 0, 0, 0, 0, 0, 0});
    for (int k = 0; k < 4; ++k) encode_value(f.data, 2 * k, -1, ValueType::i16, a[std::size_t(4 * n + k)]);
    p.frames.push_back(f);
  }
  p.frames.push_back(frame(default_tpdo_cob_id(1, 2), {switches}));
  canfd_frame f = frame(default_tpdo_cob_id(2, 2), {0, 0});
  encode_value(f.data, 0, -1, ValueType::i16, a[8]);
  p.frames.push_back(f);
  return p;
}

TEST(CanOpenDecoder, SeededSyncStreamsMatchTheNodesValues) {
  for (bool sync : {true, false}) {
    sim::Random rng(401);
    const std::int64_t period = 10'000'000, heartbeat = 100'000'000;
    std::int64_t t = 0;
    CanOpenDecoder d(rsi_config(sync, heartbeat), t);
    for (std::uint8_t node : {1, 2}) d.push(frame(0x700u + node, {0x05}), false, t);
    ASSERT_TRUE(d.node_ok(1) && d.node_ok(2));
    std::array<double, device::max_channels> last{};
    std::array<bool, device::max_channels> seen{};
    std::uint64_t partial = 0, lost_pdos = 0;
    for (int cycle = 0; cycle < 3000; ++cycle) {
      t += period;
      if (cycle % 5 == 0)
        for (std::uint8_t node : {1, 2}) d.push(frame(0x700u + node, {0x05}), false, t);
      std::array<std::int16_t, 9> a;
      for (auto& v : a) v = std::int16_t(int(rng.next() % 60000) - 30000);
      if (rng.next() % 50 == 0) a[rng.next() % 9] = rng.next() % 2 ? INT16_MAX : INT16_MIN;
      const auto switches = std::uint8_t(rng.next() % 32);
      const Pdos p = encode_sample(a, switches);
      if (sync) d.begin_sample(t);
      std::array<bool, 4> sent{};
      for (std::size_t k = 0; k < p.frames.size(); ++k) {
        sent[k] = rng.next() % 40 != 0;
        if (sent[k])
          d.push(p.frames[k], false, t + 100'000 * std::int64_t(k + 1));
        else
          ++lost_pdos;
      }
      if (!d.any()) continue;
      if (!d.complete()) ++partial;
      device::Frame f;
      d.take(f);
      for (int ch = 18; ch <= 31; ++ch) {
        const std::size_t pdo = ch <= 21 ? 0 : ch <= 25 ? 1 : ch == 26 ? 3 : 2;
        // Event mode: a TPDO not sent this cycle is still ok if the last one is younger
        // than max_age (two periods).
        if (sent[pdo]) {
          const double want = ch <= 26 ? a[std::size_t(ch - 18)] / 16.0 + 2048 : 4095.0 * (switches >> (ch - 27) & 1);
          const bool overflow =
              ch <= 26 && (a[std::size_t(ch - 18)] == INT16_MAX || a[std::size_t(ch - 18)] == INT16_MIN);
          EXPECT_EQ(f.status[std::size_t(ch)], overflow ? ChannelStatus::out_of_range : ChannelStatus::ok) << ch;
          EXPECT_DOUBLE_EQ(f.counts[std::size_t(ch)], want) << ch;
          last[std::size_t(ch)] = want;
          seen[std::size_t(ch)] = true;
        } else if (sync) {
          EXPECT_NE(f.status[std::size_t(ch)], ChannelStatus::ok) << ch;
          if (seen[std::size_t(ch)] && f.status[std::size_t(ch)] == ChannelStatus::stale) {
            EXPECT_DOUBLE_EQ(f.counts[std::size_t(ch)], last[std::size_t(ch)]);
          }
        }
      }
    }
    EXPECT_EQ(d.counters().partial, partial);
    EXPECT_GT(lost_pdos, 0u);
    EXPECT_EQ(d.counters().heartbeat_lost, 0u);
  }
}

TEST(CanOpenDecoder, SyncTpdosAfterTheSampleAreLate) {
  CanOpenDecoder d(rsi_config(true, 0), 0);
  const Pdos p = encode_sample({}, 0);
  d.begin_sample(0);
  for (const canfd_frame& f : p.frames) d.push(f, false, 1000);
  ASSERT_TRUE(d.complete());
  device::Frame out;
  d.take(out);
  d.push(p.frames[0], false, 2000);
  EXPECT_EQ(d.counters().source.late, 1u);
  EXPECT_FALSE(d.any());
}

TEST(CanOpenDecoder, SilentStoppedAndBootingNodes) {
  const std::int64_t hb = 100'000'000;
  CanOpenDecoder d(rsi_config(true, hb), 0);
  EXPECT_FALSE(d.node_ok(1));  // no heartbeat yet
  d.push(frame(0x701, {0x05}), false, 0);
  d.push(frame(0x702, {0x05}), false, 0);
  CanOpenEvent e;
  EXPECT_FALSE(d.events().pop(e));  // becoming operational at start is not news
  const Pdos p = encode_sample({}, 0);
  auto sample = [&](std::int64_t t) {
    d.begin_sample(t);
    for (const canfd_frame& f : p.frames) d.push(f, false, t);
    device::Frame out;
    d.take(out);
    return out;
  };
  // Node 2 falls silent: at 1.5 heartbeat times its channels are missing, with one event.
  std::int64_t t = 0;
  for (; t <= 2 * hb; t += 10'000'000) {
    d.push(frame(0x701, {0x05}), false, t);
    d.supervise(t);
  }
  EXPECT_FALSE(d.node_ok(2));
  EXPECT_TRUE(d.node_ok(1));
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.kind, CanOpenEvent::Kind::heartbeat_lost);
  EXPECT_EQ(e.node, 2);
  EXPECT_GT(e.silent_ns, hb + hb / 2);
  EXPECT_LE(e.silent_ns, 2 * hb);
  EXPECT_EQ(format_event(e).rfind("canopen: node 2: no heartbeat for 1", 0), 0u) << format_event(e);
  EXPECT_FALSE(d.events().pop(e));
  device::Frame f = sample(t);
  EXPECT_EQ(f.status[26], ChannelStatus::missing);
  EXPECT_EQ(f.status[27], ChannelStatus::missing);
  EXPECT_EQ(f.status[18], ChannelStatus::ok);
  // It comes back; then node 1 reports NMT stopped.
  d.push(frame(0x702, {0x05}), false, t);
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(format_event(e), "canopen: node 2: operational: its channels are back");
  d.push(frame(0x701, {0x04}), false, t);
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(format_event(e), "canopen: node 1: NMT state stopped: its channels are missing");
  f = sample(t);
  EXPECT_EQ(f.status[18], ChannelStatus::missing);
  EXPECT_EQ(f.status[26], ChannelStatus::ok);
  d.push(frame(0x701, {0x7F}), false, t);
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.state, NmtState::pre_operational);
  d.push(frame(0x701, {0x00}), false, t);  // boot-up: the master starts it again
  EXPECT_EQ(d.take_booted(), 1u);
  EXPECT_EQ(d.take_booted(), 0u);
  EXPECT_EQ(d.counters().heartbeat_lost, 1u);
  EXPECT_EQ(d.counters().not_operational, 3u);
}

TEST(CanOpenDecoder, EmcyForeignMalformedAndErrorFrames) {
  CanOpenDecoder d(rsi_config(false, 0), 0);
  d.push(frame(0x081, {0x00, 0x50, 0x11, 0, 0, 0, 0, 0}), false, 5);
  CanOpenEvent e;
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.kind, CanOpenEvent::Kind::emcy);
  EXPECT_EQ(e.emcy.code, 0x5000);
  d.push(frame(0x085, {0x00, 0x50, 0x11, 0, 0, 0, 0, 0}), false, 5);  // a node not configured
  d.push(frame(0x123, {1, 2}), false, 5);
  d.push(frame(0x281, {1, 2, 3}), false, 5);                // shorter than its mapping
  d.push(frame(0x281, {1, 2, 3, 4, 5, 6, 7, 8}), true, 5);  // FD
  canfd_frame busoff = frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
  d.push(busoff, false, 6);
  EXPECT_TRUE(d.bus_off());
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(format_event(e), "canopen: bus-off (error frame): no samples until the controller restarts");
  d.push(frame(0x281, {1, 2, 3, 4, 5, 6, 7, 8}), false, 7);
  EXPECT_FALSE(d.bus_off());
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.kind, CanOpenEvent::Kind::bus_on);
  d.push(busoff, false, 8);
  d.push(frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0}), false, 9);
  EXPECT_FALSE(d.bus_off());
  EXPECT_EQ(d.counters().source.bus_off, 2u);
  EXPECT_EQ(d.counters().emcy, 1u);
  EXPECT_EQ(d.counters().source.foreign, 2u);
  EXPECT_EQ(d.counters().malformed, 2u);
  EXPECT_EQ(d.counters().source.error_frames, 5u);
  EXPECT_EQ(d.counters().bus.error_frames, 3u);  // the malformed TPDOs are not bus errors
  EXPECT_EQ(d.counters().bus.bus_offs, 2u);
  EXPECT_EQ(d.counters().bus.restarts, 1u);
}

// The bus's state from the error frames (the one reader both backends share,
// apply_error_frame): error-passive keeps the samples coming; bus-off is an event each way.
TEST(CanOpenDecoder, BusStateFromErrorFrames) {
  CanOpenDecoder d(rsi_config(true, 0), 0);
  const auto error = [](canid_t classes, std::uint8_t data1) {
    return frame(CAN_ERR_FLAG | classes, {0, data1, 0, 0, 0, 0, 0, 0});
  };
  d.push(error(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING), false, 1);
  d.push(error(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_OVERFLOW), false, 2);
  EXPECT_EQ(d.counters().bus.state, device::BusState::error_passive);
  EXPECT_FALSE(d.bus_off());
  CanOpenEvent e;
  EXPECT_FALSE(d.events().pop(e));
  const Pdos p = encode_sample({1, 2, 3, 4, 5, 6, 7, 8, 9}, 0);
  d.begin_sample(10);
  for (const canfd_frame& f : p.frames) d.push(f, false, 20);
  EXPECT_TRUE(d.complete());
  device::Frame out;
  d.take(out);
  EXPECT_EQ(out.status[18], ChannelStatus::ok);
  d.push(error(CAN_ERR_BUSOFF, 0), false, 30);
  EXPECT_TRUE(d.bus_off());
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.kind, CanOpenEvent::Kind::bus_off);
  d.push(error(CAN_ERR_RESTARTED, 0), false, 40);
  ASSERT_TRUE(d.events().pop(e));
  EXPECT_EQ(e.kind, CanOpenEvent::Kind::bus_on);
  const device::BusCounters& b = d.counters().bus;
  EXPECT_EQ(b.state, device::BusState::error_active);
  EXPECT_EQ(b.error_frames, 4u);
  EXPECT_EQ((std::array<std::uint64_t, 5>{b.warnings, b.passives, b.bus_offs, b.restarts, b.controller_overflows}),
            (std::array<std::uint64_t, 5>{1, 1, 1, 1, 1}));
  EXPECT_EQ(d.counters().source.bus_off, 1u);
}

// A TPDO received before this sample's SYNC answers an earlier SYNC (held up by bus errors,
// or queued in a node across a restart): late, never part of the sample. After bus-off the
// first sample is the new SYNC's TPDOs only; the rest stale.
TEST(CanOpenDecoder, SyncTpdoFromBeforeTheSyncIsNeverMixedIn) {
  CanOpenDecoder d(rsi_config(true, 0), 0);
  const Pdos before = encode_sample({1, 1, 1, 1, 1, 1, 1, 1, 1}, 0);
  const Pdos after = encode_sample({7, 7, 7, 7, 7, 7, 7, 7, 7}, 0);
  d.begin_sample(1000);
  for (const canfd_frame& f : before.frames) d.push(f, false, 1100);
  device::Frame out;
  d.take(out);
  d.push(frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}), false, 1200);
  d.push(frame(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0}), false, 1300);
  d.begin_sample(2000);
  d.push(before.frames[0], false, 1900);  // received before the SYNC went out
  d.push(after.frames[1], false, 2100);
  EXPECT_EQ(d.counters().source.late, 1u);
  EXPECT_FALSE(d.complete());
  d.take(out);
  for (int ch = 18; ch <= 21; ++ch) {  // node 1's TPDO2: not this SYNC's
    EXPECT_EQ(out.status[std::size_t(ch)], ChannelStatus::stale) << ch;
    EXPECT_EQ(out.counts[std::size_t(ch)], 1 / 16.0 + 2048) << ch;
  }
  for (int ch = 22; ch <= 25; ++ch) {  // node 1's TPDO3: this SYNC's
    EXPECT_EQ(out.status[std::size_t(ch)], ChannelStatus::ok) << ch;
    EXPECT_EQ(out.counts[std::size_t(ch)], 7 / 16.0 + 2048) << ch;
  }
  EXPECT_EQ(d.counters().partial, 1u);
}

TEST(CanOpenDecoder, ConfigurationErrors) {
  DecoderConfig c = rsi_config(true, 0);
  c.channels.push_back(c.channels.front());
  EXPECT_THROW(CanOpenDecoder(c, 0), std::invalid_argument);
  c = rsi_config(true, 0);
  c.nodes.pop_back();
  EXPECT_THROW(CanOpenDecoder(c, 0), std::invalid_argument);
  c = rsi_config(true, 0);
  c.channels.clear();
  EXPECT_THROW(CanOpenDecoder(c, 0), std::invalid_argument);
}

TEST(CanOpenDecoder, NoAllocationOnTheDecodePath) {
  CanOpenDecoder d(rsi_config(true, 100'000'000), 0);
  const Pdos p = encode_sample({1, 2, 3, 4, 5, 6, 7, 8, 9}, 0x15);
  const canfd_frame hb1 = frame(0x701, {0x05}), hb2 = frame(0x702, {0x05});
  const canfd_frame emcy = frame(0x081, {0x00, 0x50, 0x11, 0, 0, 0, 0, 0});
  device::Frame out;
  const long allocations = test::allocations_in([&] {
    for (int i = 0; i < 100; ++i) {
      const std::int64_t t = i * 1'000'000;
      d.push(hb1, false, t);
      d.push(hb2, false, t);
      d.begin_sample(t);
      for (const canfd_frame& f : p.frames) d.push(f, false, t);
      d.push(emcy, false, t);
      d.supervise(t + 1'000'000);
      d.take(out);
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(out.counts[27], 4095);
  EXPECT_EQ(out.counts[28], 0);
}

}  // namespace
}  // namespace parakin::drivers::canopen
