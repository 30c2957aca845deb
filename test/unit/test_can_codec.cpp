// SPDX-License-Identifier: BSD-3-Clause
// drivers/socketcan codec (docs/can-frame-layout.md): layout, round trips, and seeded random
// streams with lost samples, missing parts, duplicates, reorders, foreign, malformed and error
// frames, checked against exact expected counters and values; the bus state from error frames;
// no sample from mixed samples whatever is dropped; no allocation on the decode path.
#define EIGEN_RUNTIME_NO_MALLOC
#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

#include "parakin/drivers/can_codec.hpp"
#include "parakin/drivers/socketcan.hpp"
#include "parakin/sim/random.hpp"
#include "support/allocation_counter.hpp"

namespace parakin::drivers {
namespace {

using device::ChannelStatus;

struct Wire {
  canfd_frame f{};
  bool fd = false;
  std::int64_t t_ns = 0;
};

RawCounts random_counts(sim::Random& rng, std::uint16_t max_value = 4095) {
  RawCounts c{};
  for (auto& v : c) v = std::uint16_t(rng.next() % (max_value + 1u));
  return c;
}

std::vector<Wire> encode_sample(const CanLayout& layout, std::uint64_t seq, const RawCounts& c, std::int64_t t0) {
  std::vector<Wire> wires;
  for (int k = 0; k < layout.parts(); ++k) {
    Wire w;
    encode_part(layout, k, seq, c, w.f);
    w.fd = layout.fd;
    w.t_ns = t0 + k * layout.sample_period_ns / (2 * layout.parts());
    wires.push_back(w);
  }
  return wires;
}

std::vector<device::Frame> decode(CanDecoder& decoder, const std::vector<Wire>& wires) {
  std::vector<device::Frame> out;
  device::Frame f;
  for (const Wire& w : wires) {
    decoder.push(w.f, w.fd, w.t_ns);
    while (decoder.pop(f)) out.push_back(f);
  }
  return out;
}

Wire error_frame(canid_t classes, std::uint8_t data1 = 0, std::int64_t t_ns = 0) {
  Wire w;
  w.f.can_id = CAN_ERR_FLAG | classes;
  w.f.len = CAN_ERR_DLC;
  w.f.data[1] = data1;
  w.t_ns = t_ns;
  return w;
}

CanLayout fd_layout() {
  CanLayout l;
  l.fd = true;
  return l;
}

TEST(CanLayout, RsiHandControllerFiveClassicPartsOrOneFdFrame) {
  const CanLayout classic;
  ASSERT_EQ(classic.parts(), 5);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(classic.payload_bytes(k), 7);
  EXPECT_EQ(classic.payload_bytes(4), 5);  // ch30, ch31
  EXPECT_EQ(classic.can_id(4), canid_t(0x184));
  const CanLayout fd = fd_layout();
  EXPECT_EQ(fd.parts(), 1);
  EXPECT_EQ(fd.payload_bytes(0), 32);  // 1 + 28 bytes padded to a valid FD length
  CanLayout extended;
  extended.extended_id = true;
  extended.base_id = 0x1ABCDE00;
  EXPECT_EQ(extended.can_id(2), canid_t(0x1ABCDE02) | CAN_EFF_FLAG);
}

// The example of docs/can-frame-layout.md.
TEST(CanCodec, DocumentedTestVector) {
  RawCounts c{};
  c[18] = 2048;
  c[19] = 1024;
  c[20] = 4095;
  canfd_frame f;
  encode_part(CanLayout{}, 0, 0x12A, c, f);
  EXPECT_EQ(f.can_id, canid_t(0x180));
  ASSERT_EQ(f.len, 7);
  const std::uint8_t expected[7] = {0x2A, 0x00, 0x08, 0x00, 0x04, 0xFF, 0x0F};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(f.data[i], expected[i]) << i;
  encode_part(fd_layout(), 0, 0x2A, c, f);
  ASSERT_EQ(f.len, 32);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(f.data[i], expected[i]) << i;
  for (int i = 29; i < 32; ++i) EXPECT_EQ(f.data[i], 0) << i;
}

TEST(CanLayout, ValidateNamesTheField) {
  auto message = [](CanLayout l) {
    try {
      l.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CanLayout l;
  l.channel_count = 0;
  EXPECT_EQ(message(l), "socketcan: channel_count 0: must be 1..32");
  l = fd_layout();
  l.first_channel = 0;
  l.channel_count = 32;
  EXPECT_EQ(message(l), "socketcan: channel_count 32: must be 1..31 for CAN FD");
  l = CanLayout{};
  l.first_channel = 20;
  EXPECT_EQ(message(l), "socketcan: first_channel 20 + channel_count 14: beyond the 32 A/D channels");
  l = CanLayout{};
  l.base_id = 0x7FD;
  EXPECT_EQ(message(l), "socketcan: base_id 0x7fd: its 5 frame IDs exceed the 11-bit range");
  l.extended_id = true;
  EXPECT_EQ(message(l), "");
  l = CanLayout{};
  l.sample_period_ns = 0;
  EXPECT_EQ(message(l), "socketcan: sample_period_ns 0: must be 10 us to 10 s");
  EXPECT_THROW(CanDecoder{l}, std::invalid_argument);
}

TEST(CanCodec, RoundTripOverRandomLayouts) {
  sim::Random rng(0xC0DEC);
  for (int trial = 0; trial < 200; ++trial) {
    CanLayout l;
    l.fd = rng.next() % 2;
    l.extended_id = rng.next() % 2;
    l.channel_count = 1 + int(rng.next() % (l.fd ? can_fd_max_channels : device::max_channels));
    l.first_channel = int(rng.next() % (device::max_channels - l.channel_count + 1));
    l.base_id = std::uint32_t(rng.next() % 0x700);
    l.validate();
    CanDecoder decoder(l);
    std::map<std::uint64_t, RawCounts> sent;
    std::vector<Wire> wires;
    const std::uint64_t seq0 = rng.next() % 256;
    for (std::uint64_t s = seq0; s < seq0 + 300; ++s) {
      sent[s] = random_counts(rng, 0xFFFF);
      for (const Wire& w : encode_sample(l, s, sent[s], std::int64_t(s) * l.sample_period_ns)) wires.push_back(w);
    }
    const std::vector<device::Frame> frames = decode(decoder, wires);
    ASSERT_EQ(frames.size(), 300u);
    for (const device::Frame& f : frames) {
      ASSERT_EQ(sent.count(f.seq), 1u) << f.seq;  // the 8-bit counter extended past 255
      EXPECT_EQ(f.t_mono_ns, std::int64_t(f.seq) * l.sample_period_ns);
      for (int ch = 0; ch < device::max_channels; ++ch) {
        const bool carried = ch >= l.first_channel && ch < l.first_channel + l.channel_count;
        if (!carried) {
          EXPECT_EQ(f.status[ch], ChannelStatus::missing);
          continue;
        }
        const std::uint16_t v = sent[f.seq][ch];
        EXPECT_EQ(f.counts[ch], v);
        EXPECT_EQ(f.status[ch], v > l.max_count ? ChannelStatus::out_of_range : ChannelStatus::ok);
      }
    }
    const CanCounters& c = decoder.counters();
    EXPECT_EQ(c.source.frames, 300u);
    EXPECT_EQ(c.source.lost + c.source.late + c.source.out_of_order + c.source.error_frames + c.source.foreign +
                  c.partial + c.duplicates,
              0u);
  }
}

// One perturbation per sample, chosen at random; the expected counters follow from the
// choices exactly.
enum class Fault { none, lose_sample, lose_part, duplicate, reorder, foreign, malformed, error_frame };

void random_stream_test(const CanLayout& l, std::uint64_t seed) {
  sim::Random rng(seed);
  const int samples = 3000;
  std::vector<Fault> faults(samples, Fault::none);
  for (Fault& f : faults)
    if (rng.uniform() < 0.4) f = Fault(1 + rng.next() % 7);
  faults.front() = faults.back() = Fault::none;
  std::vector<RawCounts> sent(samples);
  std::vector<int> dropped_part(samples, -1);
  std::vector<Wire> wires;
  CanCounters expected;
  std::uint64_t expected_frames = 0;
  for (int s = 0; s < samples; ++s) {
    sent[s] = random_counts(rng);
    std::vector<Wire> w = encode_sample(l, std::uint64_t(s), sent[s], std::int64_t(s) * l.sample_period_ns);
    Fault& fault = faults[s];
    if ((fault == Fault::lose_part || fault == Fault::reorder) && l.parts() < 2) fault = Fault::none;
    if (fault == Fault::reorder && faults[s + 1] != Fault::none) fault = Fault::none;
    switch (fault) {
      case Fault::none:
        break;
      case Fault::lose_sample:
        w.clear();
        ++expected.source.lost;
        break;
      case Fault::lose_part:
        dropped_part[s] = int(rng.next() % unsigned(l.parts()));
        w.erase(w.begin() + dropped_part[s]);
        ++expected.partial;
        break;
      case Fault::duplicate: {
        const std::size_t k = rng.next() % w.size();
        w.insert(w.begin() + std::ptrdiff_t(k) + 1, w[k]);
        ++expected.duplicates;
        break;
      }
      case Fault::reorder:
        ++expected.source.out_of_order;
        break;  // last part after the next sample's first
      case Fault::foreign: {
        Wire extra = w[0];
        extra.f.can_id =
            rng.next() % 2 ? canid_t(l.base_id + l.parts() + rng.next() % 16) : canid_t(l.base_id) | CAN_RTR_FLAG;
        w.insert(w.begin() + std::ptrdiff_t(rng.next() % w.size()), extra);
        ++expected.source.foreign;
        break;
      }
      case Fault::malformed: {
        Wire extra = w[0];
        if (rng.next() % 2)
          extra.f.len = std::uint8_t(extra.f.len - 1);
        else
          extra.fd = !extra.fd;
        w.insert(w.begin() + std::ptrdiff_t(rng.next() % w.size()), extra);
        ++expected.malformed;
        ++expected.source.error_frames;
        break;
      }
      case Fault::error_frame:
        w.insert(w.begin(), error_frame(CAN_ERR_PROT, 0, w[0].t_ns));
        ++expected.source.error_frames;
        break;
    }
    if (fault != Fault::lose_sample) ++expected_frames;
    if (s > 0 && faults[s - 1] == Fault::reorder) {  // the previous sample's last part after our first
      Wire late_part = wires.back();
      wires.pop_back();
      late_part.t_ns = w[0].t_ns;
      w.insert(w.begin() + 1, late_part);
    }
    wires.insert(wires.end(), w.begin(), w.end());
  }
  // Every kind of fault occurs many times in 3000 samples.
  for (std::uint64_t n : {expected.source.lost, expected.duplicates, expected.source.foreign, expected.malformed})
    EXPECT_GT(n, 50u);
  if (l.parts() > 1) {  // a single CAN FD frame is never partial nor overtaken
    EXPECT_GT(expected.partial, 50u);
    EXPECT_GT(expected.source.out_of_order, 50u);
  }
  CanDecoder decoder(l);
  const std::vector<device::Frame> frames = decode(decoder, wires);
  const CanCounters& c = decoder.counters();
  EXPECT_EQ(c.source.frames, expected_frames);
  EXPECT_EQ(frames.size(), expected_frames);
  EXPECT_EQ(c.source.lost, expected.source.lost);
  EXPECT_EQ(c.source.out_of_order, expected.source.out_of_order);
  EXPECT_EQ(c.source.late, 0u);
  EXPECT_EQ(c.source.foreign, expected.source.foreign);
  EXPECT_EQ(c.source.error_frames, expected.source.error_frames);
  EXPECT_EQ(c.malformed, expected.malformed);
  EXPECT_EQ(c.partial, expected.partial);
  EXPECT_EQ(c.duplicates, expected.duplicates);
  EXPECT_EQ(c.source.bus_off, 0u);

  // Values: ok channels carry this sample's reading, stale ones the last ok reading.
  std::array<double, device::max_channels> last_ok{};
  std::uint64_t previous = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const device::Frame& f = frames[i];
    if (i > 0) {
      ASSERT_GT(f.seq, previous);
    }
    previous = f.seq;
    ASSERT_LT(f.seq, std::uint64_t(samples));
    ASSERT_NE(faults[f.seq], Fault::lose_sample);
    for (int j = 0; j < l.channel_count; ++j) {
      const int ch = l.first_channel + j;
      const int part = l.fd ? 0 : j / can_channels_per_part;
      if (part == dropped_part[f.seq]) {
        EXPECT_TRUE(f.status[ch] == ChannelStatus::stale || f.status[ch] == ChannelStatus::missing) << f.seq;
        if (f.status[ch] == ChannelStatus::stale) {
          EXPECT_EQ(f.counts[ch], last_ok[ch]);
        }
      } else {
        ASSERT_EQ(f.status[ch], ChannelStatus::ok) << "seq " << f.seq << " ch " << ch;
        EXPECT_EQ(f.counts[ch], sent[f.seq][ch]);
        last_ok[ch] = f.counts[ch];
      }
    }
  }
}

TEST(CanCodec, SeededRandomStreamClassic) { random_stream_test(CanLayout{}, 1); }
TEST(CanCodec, SeededRandomStreamClassicExtendedIds) {
  CanLayout l;
  l.extended_id = true;
  l.base_id = 0x18FF0000;
  l.first_channel = 0;
  l.channel_count = 32;
  random_stream_test(l, 2);
}
TEST(CanCodec, SeededRandomStreamFd) { random_stream_test(fd_layout(), 3); }

TEST(CanCodec, GarbageNeverBreaksTheInvariants) {
  sim::Random rng(4);
  for (const CanLayout& l : {CanLayout{}, fd_layout()}) {
    CanDecoder decoder(l);
    device::Frame f;
    std::uint64_t previous = 0, delivered = 0;
    std::int64_t t = 0;
    for (int i = 0; i < 200000; ++i) {
      Wire w;
      if (rng.uniform() < 0.5) {
        encode_part(l, int(rng.next() % unsigned(l.parts())), rng.next() % 8, random_counts(rng, 0xFFFF), w.f);
        w.fd = l.fd;
      } else {
        w.f.can_id = canid_t(rng.next());
        w.f.len = std::uint8_t(rng.next() % 65);
        for (auto& b : w.f.data) b = std::uint8_t(rng.next());
        w.fd = rng.next() % 2;
      }
      t += std::int64_t(rng.next() % 400'000);
      decoder.push(w.f, w.fd, t);
      while (decoder.pop(f)) {
        if (delivered++ > 0) {
          ASSERT_GT(f.seq, previous);
        }
        previous = f.seq;
        for (int ch = 0; ch < device::max_channels; ++ch)
          ASSERT_LE(int(f.status[ch]), int(ChannelStatus::out_of_range));
      }
    }
    EXPECT_EQ(decoder.counters().source.frames, delivered);
    EXPECT_GT(delivered, 1000u);
  }
}

TEST(CanCodec, ExpiryClosesAPartialSampleAndAPartAfterItIsLate) {
  const CanLayout l;
  CanDecoder decoder(l);
  sim::Random rng(5);
  const RawCounts first = random_counts(rng), second = random_counts(rng);
  decode(decoder, encode_sample(l, 7, first, 0));
  std::vector<Wire> w = encode_sample(l, 8, second, l.sample_period_ns);
  const Wire last_part = w.back();
  w.pop_back();
  EXPECT_TRUE(decode(decoder, w).empty());
  const std::int64_t expiry = l.sample_period_ns + l.sample_period_ns * 3 / 2;
  EXPECT_EQ(decoder.next_expiry_ns(), expiry);
  decoder.expire(expiry - 1);
  device::Frame f;
  EXPECT_FALSE(decoder.pop(f));
  decoder.expire(expiry);
  ASSERT_TRUE(decoder.pop(f));
  EXPECT_EQ(f.seq, 8u);
  EXPECT_EQ(f.status[18], ChannelStatus::ok);
  EXPECT_EQ(f.counts[18], second[18]);
  EXPECT_EQ(f.status[31], ChannelStatus::stale);  // part 4: ch30, ch31 from sample 7
  EXPECT_EQ(f.counts[31], first[31]);
  EXPECT_EQ(decoder.next_expiry_ns(), std::numeric_limits<std::int64_t>::max());
  decoder.push(last_part.f, false, expiry + 5);
  EXPECT_FALSE(decoder.pop(f));
  EXPECT_EQ(decoder.counters().source.late, 1u);
  EXPECT_EQ(decoder.counters().partial, 1u);
}

TEST(CanCodec, ChannelsNeverSeenAreMissingAndOutOfRangeIsKept) {
  const CanLayout l;
  CanDecoder decoder(l);
  RawCounts c{};
  c.fill(2048);
  c[19] = 4096;    // one above the converter's span
  c[20] = 0xFFFF;  // the module's "no reading"
  std::vector<Wire> w = encode_sample(l, 0, c, 0);
  w.erase(w.begin() + 1);  // ch21..23 never seen
  decode(decoder, w);
  decoder.expire(5 * l.sample_period_ns);
  device::Frame partial;
  ASSERT_TRUE(decoder.pop(partial));
  EXPECT_EQ(partial.status[18], ChannelStatus::ok);
  EXPECT_EQ(partial.status[19], ChannelStatus::out_of_range);
  EXPECT_EQ(partial.status[20], ChannelStatus::out_of_range);
  EXPECT_EQ(partial.status[21], ChannelStatus::missing);
  w = encode_sample(l, 1, c, 10 * l.sample_period_ns);
  w.erase(w.begin());  // ch18..20 stale next time: 18 repeats an ok value, 19/20 stay out of range
  decode(decoder, w);
  decoder.expire(15 * l.sample_period_ns);
  ASSERT_TRUE(decoder.pop(partial));
  EXPECT_EQ(partial.status[18], ChannelStatus::stale);
  EXPECT_EQ(partial.counts[18], 2048);
  EXPECT_EQ(partial.status[19], ChannelStatus::out_of_range);
  EXPECT_EQ(partial.status[21], ChannelStatus::ok);
}

TEST(CanCodec, ResyncAfterALongSilenceUsesTheElapsedTime) {
  const CanLayout l;
  CanDecoder decoder(l);
  sim::Random rng(6);
  for (std::uint64_t s = 0; s < 10; ++s)
    decode(decoder, encode_sample(l, s, random_counts(rng), std::int64_t(s) * l.sample_period_ns));
  const std::vector<device::Frame> f =
      decode(decoder, encode_sample(l, 309, random_counts(rng), 309 * l.sample_period_ns));
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].seq, 309u);
  EXPECT_EQ(decoder.counters().source.lost, 299u);
  EXPECT_EQ(decoder.counters().resyncs, 1u);
}

TEST(CanCodec, ErrorFramesAndBusOff) {
  const CanLayout l;
  CanDecoder decoder(l);
  decoder.push(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW).f, false, 0);
  EXPECT_EQ(decoder.counters().bus.controller_overflows, 1u);
  EXPECT_FALSE(decoder.bus_off());
  decoder.push(error_frame(CAN_ERR_BUSOFF).f, false, 1);
  decoder.push(error_frame(CAN_ERR_BUSOFF).f, false, 2);
  EXPECT_TRUE(decoder.bus_off());
  EXPECT_EQ(decoder.counters().source.bus_off, 1u);
  decoder.push(error_frame(CAN_ERR_RESTARTED).f, false, 3);
  EXPECT_FALSE(decoder.bus_off());
  decoder.push(error_frame(CAN_ERR_BUSOFF).f, false, 4);
  EXPECT_EQ(decoder.counters().source.bus_off, 2u);
  decode(decoder, encode_sample(l, 0, RawCounts{}, 5));  // the module is heard again
  EXPECT_FALSE(decoder.bus_off());
  EXPECT_EQ(decoder.counters().source.error_frames, 5u);
  EXPECT_EQ(decoder.counters().source.frames, 1u);
  const device::BusCounters& bus = decoder.counters().bus;
  EXPECT_EQ(bus.state, device::BusState::error_active);
  EXPECT_EQ(bus.error_frames, 5u);
  EXPECT_EQ(bus.bus_offs, 2u);
  EXPECT_EQ(bus.restarts, 1u);  // the second bus-off ended with a module frame, no restart frame
}

// The controller's state as Linux's error frames report it (linux/can/error.h,
// can_change_state): each transition, entries counted once, overflows beside the state.
TEST(CanBus, StateAndCountersFollowTheErrorFrames) {
  using device::BusState;
  device::BusCounters bus = bus_at_open;
  EXPECT_EQ(bus.state, BusState::error_active);
  const auto apply = [&](canid_t classes, std::uint8_t data1 = 0) {
    return apply_error_frame(error_frame(classes, data1).f, bus);
  };
  EXPECT_FALSE(apply(CAN_ERR_PROT | CAN_ERR_TRX));  // a protocol error: counted, no state
  EXPECT_EQ(bus.state, BusState::error_active);
  EXPECT_TRUE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING));
  EXPECT_EQ(bus.state, BusState::error_warning);
  EXPECT_FALSE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING | CAN_ERR_CRTL_RX_WARNING));  // repeated: one entry
  EXPECT_EQ(bus.warnings, 1u);
  EXPECT_TRUE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE));
  EXPECT_EQ(bus.state, BusState::error_passive);
  EXPECT_FALSE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW));  // an overflow is not a state
  EXPECT_EQ(bus.state, BusState::error_passive);
  EXPECT_EQ(bus.controller_overflows, 1u);
  EXPECT_TRUE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));  // back down: not a new entry
  EXPECT_EQ(bus.state, BusState::error_warning);
  EXPECT_EQ(bus.warnings, 1u);
  EXPECT_TRUE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  EXPECT_EQ(bus.state, BusState::error_active);
  EXPECT_TRUE(apply(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_OVERFLOW));  // straight to passive
  EXPECT_EQ(bus.passives, 2u);
  EXPECT_EQ(bus.warnings, 1u);
  EXPECT_EQ(bus.controller_overflows, 2u);
  EXPECT_TRUE(apply(CAN_ERR_BUSOFF));
  EXPECT_FALSE(apply(CAN_ERR_BUSOFF));
  EXPECT_EQ(bus.state, BusState::bus_off);
  EXPECT_EQ(bus.bus_offs, 1u);
  EXPECT_TRUE(apply(CAN_ERR_RESTARTED));
  EXPECT_EQ(bus.state, BusState::error_active);
  EXPECT_EQ(bus.restarts, 1u);
  EXPECT_TRUE(apply(CAN_ERR_BUSOFF));
  EXPECT_TRUE(bus_heard(bus));  // frames again: the restart's error frame was not seen
  EXPECT_EQ(bus.state, BusState::error_active);
  EXPECT_FALSE(bus_heard(bus));
  EXPECT_EQ(bus.bus_offs, 2u);
  EXPECT_EQ(bus.restarts, 1u);
  EXPECT_EQ(bus.error_frames, 12u);
  EXPECT_EQ(bus.rx_queue_dropped, 0u);  // the socket's
  // A controller frame too short to say what it reports: counted only.
  canfd_frame short_crtl = error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE).f;
  short_crtl.len = 1;
  EXPECT_FALSE(apply_error_frame(short_crtl, bus));
  EXPECT_EQ(bus.state, BusState::error_active);
  EXPECT_EQ(bus.error_frames, 13u);
}

// The decoder's bus view and the source counters agree; while error-passive the module's
// samples still come (the controller still receives).
TEST(CanBus, DecoderFollowsTheBusAndKeepsDecodingWhenPassive) {
  const CanLayout l;
  CanDecoder decoder(l);
  sim::Random rng(3);
  decoder.push(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE).f, false, 0);
  EXPECT_EQ(decoder.counters().bus.state, device::BusState::error_passive);
  const RawCounts c = random_counts(rng);
  const std::vector<device::Frame> f = decode(decoder, encode_sample(l, 0, c, 1));
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].status[18], ChannelStatus::ok);
  EXPECT_EQ(decoder.counters().bus.state, device::BusState::error_passive);  // a frame is no recovery
  decoder.push(error_frame(CAN_ERR_BUSOFF).f, false, 2);
  EXPECT_EQ(decoder.counters().source.bus_off, decoder.counters().bus.bus_offs);
  EXPECT_EQ(decoder.counters().source.error_frames, decoder.counters().bus.error_frames);
  EXPECT_EQ(decoder.counters().bus.passives, 1u);
}

// Never a sample from mixed samples: whatever is lost to the socket queue or the
// controller (bursts of consecutive frames, as SO_RXQ_OVFL drops them) and however the bus
// goes off and restarts in between, every channel a decoded sample marks ok carries that
// sample's own reading; the rest are stale (the last ok reading) or missing.
TEST(CanBus, DroppedFramesAndBusOffNeverMixSamples) {
  for (const CanLayout& l : {CanLayout{}, fd_layout()}) {
    SCOPED_TRACE(l.fd ? "CAN FD" : "classic");
    sim::Random rng(l.fd ? 41 : 40);
    const int samples = 4000;
    std::vector<RawCounts> sent(samples);
    std::vector<Wire> wires;
    std::uint64_t dropped = 0, bus_offs = 0;
    std::int64_t t = 0;
    for (int s = 0; s < samples; ++s) {
      sent[s] = random_counts(rng);
      t = std::int64_t(s) * l.sample_period_ns;
      if (rng.uniform() < 0.01) {  // bus-off: silent for a while (the module's samples lost), restarted
        wires.push_back(error_frame(CAN_ERR_BUSOFF, 0, t));
        ++bus_offs;
        s = std::min(samples - 1, s + int(rng.next() % 90));
        t = std::int64_t(s) * l.sample_period_ns;
        wires.push_back(error_frame(CAN_ERR_RESTARTED, 0, t));
        sent[s] = random_counts(rng);
      }
      for (const Wire& w : encode_sample(l, std::uint64_t(s), sent[s], t)) wires.push_back(w);
    }
    // Bursts of consecutive frames dropped anywhere, error frames included.
    std::vector<Wire> received;
    for (std::size_t i = 0; i < wires.size(); ++i) {
      if (rng.uniform() < 0.02) {
        const std::size_t burst = 1 + rng.next() % 12;
        dropped += std::min(burst, wires.size() - i);
        i += burst - 1;
        continue;
      }
      received.push_back(wires[i]);
    }
    EXPECT_GT(dropped, l.fd ? 150u : 1000u);
    EXPECT_GT(bus_offs, 20u);
    CanDecoder decoder(l);
    const std::vector<device::Frame> frames = decode(decoder, received);
    decoder.expire(std::numeric_limits<std::int64_t>::max());
    if (!l.fd) {
      EXPECT_GT(decoder.counters().partial, 50u);  // one CAN FD frame is never partial
    }
    std::array<double, device::max_channels> last_ok{};
    std::array<bool, device::max_channels> seen{};
    std::uint64_t previous = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const device::Frame& f = frames[i];
      if (i > 0) {
        ASSERT_GT(f.seq, previous);
      }
      previous = f.seq;
      ASSERT_LT(f.seq, std::uint64_t(samples));
      for (int ch = l.first_channel; ch < l.first_channel + l.channel_count; ++ch) {
        if (f.status[ch] == ChannelStatus::ok) {
          ASSERT_EQ(f.counts[ch], sent[f.seq][ch]) << "seq " << f.seq << " ch " << ch;
          last_ok[ch] = f.counts[ch];
          seen[ch] = true;
        } else {
          ASSERT_EQ(f.status[ch], seen[ch] ? ChannelStatus::stale : ChannelStatus::missing) << f.seq;
          EXPECT_EQ(f.counts[ch], last_ok[ch]);
        }
      }
    }
  }
}

TEST(CanCodec, RawCountsFromAFrame) {
  device::Frame f;
  f.counts[0] = 2047.6;
  f.status[0] = ChannelStatus::ok;
  f.counts[1] = -3;
  f.status[1] = ChannelStatus::ok;
  f.counts[2] = 1e9;
  f.status[2] = ChannelStatus::ok;
  f.counts[3] = 100;
  f.status[3] = ChannelStatus::stale;
  const RawCounts raw = raw_counts_from_frame(f);
  EXPECT_EQ(raw[0], 2048);
  EXPECT_EQ(raw[1], 0);
  EXPECT_EQ(raw[2], 0xFFFE);
  EXPECT_EQ(raw[3], 0xFFFF);
  EXPECT_EQ(raw[4], 0xFFFF);
}

TEST(CanCodec, DecodePathDoesNotAllocate) {
  for (const CanLayout& l : {CanLayout{}, fd_layout()}) {
    CanDecoder decoder(l);
    sim::Random rng(7);
    std::vector<Wire> wires;
    for (std::uint64_t s = 0; s < 500; ++s)
      for (const Wire& w : encode_sample(l, s, random_counts(rng), std::int64_t(s) * l.sample_period_ns))
        if (rng.uniform() > 0.05) wires.push_back(w);
    wires.push_back(error_frame(CAN_ERR_BUSOFF));
    device::Frame f;
    std::uint64_t delivered = 0;
    const long allocations = test::allocations_in([&] {
      for (const Wire& w : wires) {
        decoder.push(w.f, w.fd, w.t_ns);
        while (decoder.pop(f)) ++delivered;
        canfd_frame out;
        encode_part(l, 0, delivered, RawCounts{}, out);
      }
      decoder.expire(std::numeric_limits<std::int64_t>::max());
    });
    EXPECT_EQ(allocations, 0);
    EXPECT_GT(delivered, 400u);
  }
}

// Whether or not this kernel has CAN: one line naming the interface (the VM test checks
// each message against a kernel with CAN).
TEST(SocketCanSource, ConfigurationErrorsAreOneLine) {
  auto message = [](const std::string& interface, const CanLayout& layout = CanLayout{}) {
    SocketCanOptions o;
    o.interface = interface;
    o.layout = layout;
    try {
      SocketCanSource source(o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string m = message("pk_no_such0");
  EXPECT_EQ(m.rfind("socketcan: interface pk_no_such0: ", 0), 0u) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  EXPECT_EQ(message("an_interface_name_too_long"),
            "socketcan: interface an_interface_name_too_long: an interface name has 1 to 15 characters");
  CanLayout bad;
  bad.channel_count = 40;
  EXPECT_EQ(message("can0", bad), "socketcan: channel_count 40: must be 1..32");
}

TEST(AllocationCounter, CountsAHeapAllocation) {
  EXPECT_GE(test::allocations_in([] { delete new int(1); }), 1);
}

}  // namespace
}  // namespace parakin::drivers
