// SPDX-License-Identifier: BSD-3-Clause
// The streaming protocol (docs/protocol.md): the required hex test vectors (the Python
// client tests the same bytes), round trips of random packets, rejection of malformed
// datagrams, the jitter buckets and the client: loss counting, restarts, the arrival timeout
// and the events kept between polls.

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "parakin/stream/client.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::stream {
namespace {

std::string hex(const std::uint8_t* b, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += digits[b[i] >> 4];
    s += digits[b[i] & 15];
  }
  return s;
}

std::vector<std::uint8_t> bytes(const std::string& h) {
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) b.push_back(std::uint8_t(std::stoi(h.substr(i, 2), nullptr, 16)));
  return b;
}

// docs/protocol.md, "Test vectors": the pose packet, version 1, version 2 (the same
// fields, with a covariance) and version 3 (version 2's with the bus-fault flag).
const char* const pose_vector_v1 =
    "504b4843010109002a00000000000000cb04fb711f01000000001d254b9d8018a60a462575028a3f1fa2d11dc4ce64bf"
    "772167abdc55b1bf468d32cf6b90ed3f0000000000000000000000000000000063a9aea6e27dd83f1102ff01c4090000"
    "9a9999999999b93f9a9999999999c9bf333333333333d33f00000000000000000000000000000000000000000000f83f";

const char* const pose_vector_v2 =
    "504b4843020109002a00000000000000cb04fb711f01000000001d254b9d8018a60a462575028a3f1fa2d11dc4ce64bf"
    "772167abdc55b1bf468d32cf6b90ed3f0000000000000000000000000000000063a9aea6e27dd83f1102ff01c4090000"
    "9a9999999999b93f9a9999999999c9bf333333333333d33f00000000000000000000000000000000000000000000f83f"
    "8dedb5a0f7c6b03e8dedb5a0f7c6a03e0000000000000000000000000000000000000000000000000000000000000000"
    "8dedb5a0f7c6d03e00000000000000000000000000000000000000000000000000000000000000003fabcc94d6dfe23e"
    "00000000000000000000000000000000f168e388b5f8f4be2d431cebe2361a3f00000000000000000000000000000000"
    "2d431cebe2363a3f000000000000000092cb7f48bf7d4d3f";

/// Version 2's bytes with version 3 and flags 0x0209 (bytes 4, 6 and 7).
std::string pose_vector_v3() {
  std::string v = pose_vector_v2;
  v.replace(8, 2, "03");
  v.replace(12, 4, "0902");
  return v;
}

PosePacket vector_pose(std::uint8_t version = protocol_version) {
  PosePacket p;
  p.version = version;
  p.flags = version >= 3 ? 0x0209 : 0x0009;
  p.seq = 42;
  p.t_mono_ns = 1234567890123ull;
  p.t_unix_ns = 1765584000000000000ull;
  p.position = {0.0127, -0.00254, -0.0677164};
  p.quaternion = {0.9238795325112867, 0, 0, 0.3826834323650898};
  p.buttons = 0b10001;
  p.modes = 2;
  p.isolated_channel = 255;
  p.device_id = 1;
  p.compute_ns = 2500;
  p.linear_velocity = {0.1, -0.2, 0.3};
  p.angular_velocity = {0, 0, 1.5};
  if (version >= 2) {
    const double diagonal[6] = {1e-6, 4e-6, 9e-6, 1e-4, 4e-4, 9e-4};
    for (int k = 0; k < 6; ++k) p.covariance[std::size_t(7 * k)] = diagonal[k];
    p.covariance[1] = p.covariance[6] = 5e-7;     // x y
    p.covariance[17] = p.covariance[32] = -2e-5;  // z, rotation about z
  }
  return p;
}

// docs/protocol.md, "Test vectors": the stats packet, version 1 and version 3.
const char* const stats_vector =
    "504b484301020100e703000000000000009435770000000000cab7604b9d8018e8030000e8030000e803000000000000"
    "03000000000000000200000000000000010000000000000004100000dc1e0000983a00000852000080bb000001000000"
    "efcdab89674523017273692d6e6f6d696e616c0000000000000000000000000000000000000000000000000000000000"
    "000000000000000000000000000000000000000000000000640000006500000066000000670000006800000069000000"
    "6a0000006b0000006c0000006d0000006e0000006f00000070000000710000007200000073000000";

const char* const stats_vector_v3 =
    "504b484303020102e703000000000000009435770000000000cab7604b9d8018e8030000e8030000e803000000000000"
    "03000000000000000200000000000000010000000000000004100000dc1e0000983a00000852000080bb000001010000"
    "efcdab89674523017273692d6e6f6d696e616c0000000000000000000000000000000000000000000000000000000000"
    "000000000000000000000000000000000000000000000000640000006500000066000000670000006800000069000000"
    "6a0000006b0000006c0000006d0000006e0000006f000000700000007100000072000000730000000300000000000000"
    "780000000000000002000000000000000100000000000000010000000000000001000000000000002500000000000000"
    "0400000000000000fa00000000000000";

StatsPacket vector_stats() {
  StatsPacket s;
  s.version = 1;
  s.flags = 0x0001;
  s.seq = 999;
  s.t_mono_ns = 2000000000;
  s.t_unix_ns = 1765584001000000000ull;
  s.rate_hz = 1000;
  s.interval_ms = 1000;
  s.cycles = 1000;
  s.overruns = 3;
  s.lost_input_frames = 2;
  s.invalid_cycles = 1;
  s.compute_p50_ns = 4100;
  s.compute_p99_ns = 7900;
  s.compute_max_ns = 15000;
  s.jitter_p99_ns = 21000;
  s.jitter_max_ns = 48000;
  s.device_id = 1;
  s.backend = 0;
  s.model_hash = 0x0123456789abcdefull;
  const std::string name = "rsi-nominal";
  std::copy(name.begin(), name.end(), s.model_name.begin());
  for (int k = 0; k < jitter_buckets; ++k) s.jitter_histogram[k] = std::uint32_t(100 + k);
  return s;
}

/// A stats packet's eight bus counters, in wire order.
std::array<std::uint64_t, 8> bus_counters(const StatsPacket& s) {
  return {s.bus_error_frames, s.bus_warnings,     s.bus_passives,         s.bus_offs,
          s.bus_restarts,     s.rx_queue_dropped, s.controller_overflows, s.bus_fault_cycles};
}

/// Version 3's vector: version 1's fields from a socketcan hcd, flags 0x0201 (valid, bus
/// fault), and its bus: error-passive, 120 error frames, 2 warning, 1 passive, 1 bus-off
/// and 1 restart entries, 37 frames dropped by the socket queue, 4 controller overflows, 250
/// bus-fault cycles.
StatsPacket vector_stats_v3() {
  StatsPacket s = vector_stats();
  s.version = 3;
  s.flags = 0x0201;
  s.backend = 1;
  s.bus_state = BusState::error_passive;
  s.bus_error_frames = 120;
  s.bus_warnings = 2;
  s.bus_passives = 1;
  s.bus_offs = 1;
  s.bus_restarts = 1;
  s.rx_queue_dropped = 37;
  s.controller_overflows = 4;
  s.bus_fault_cycles = 250;
  return s;
}

TEST(StreamPacket, PoseTestVectors) {
  for (const std::uint8_t version : {std::uint8_t(1), std::uint8_t(2), std::uint8_t(3)}) {
    SCOPED_TRACE(int(version));
    const std::string vector = version == 1 ? pose_vector_v1 : version == 2 ? pose_vector_v2 : pose_vector_v3();
    std::uint8_t b[max_packet_size];
    ASSERT_EQ(encode(vector_pose(version), b), pose_packet_size_of(version));
    EXPECT_EQ(hex(b, pose_packet_size_of(version)), vector);
    PosePacket d;
    const std::vector<std::uint8_t> v = bytes(vector);
    ASSERT_EQ(packet_kind(v.data(), v.size()), 1);
    ASSERT_TRUE(decode(v.data(), v.size(), d));
    EXPECT_EQ(d.version, version);
    EXPECT_EQ(d.seq, 42u);
    EXPECT_EQ(d.flags, version >= 3 ? 0x0209 : 0x0009);
    EXPECT_EQ(d.position[2], -0.0677164);
    EXPECT_EQ(d.quaternion[3], 0.3826834323650898);
    EXPECT_EQ(d.buttons, 0b10001);
    EXPECT_EQ(d.isolated_channel, 255);
    EXPECT_EQ(d.compute_ns, 2500u);
    EXPECT_EQ(d.angular_velocity[2], 1.5);
    EXPECT_EQ(d.covariance, vector_pose(version).covariance);
  }
}

TEST(StreamPacket, StatsTestVectors) {
  std::uint8_t b[stats_packet_size];
  ASSERT_EQ(encode(vector_stats(), b), stats_packet_size_v1);
  EXPECT_EQ(hex(b, stats_packet_size_v1), stats_vector);
  StatsPacket d;
  const std::vector<std::uint8_t> v = bytes(stats_vector);
  ASSERT_EQ(packet_kind(v.data(), v.size()), 2);
  ASSERT_TRUE(decode(v.data(), v.size(), d));
  EXPECT_EQ(d.model_hash, 0x0123456789abcdefull);
  EXPECT_EQ(std::string(d.model_name.data()), "rsi-nominal");
  EXPECT_EQ(d.jitter_histogram[15], 115u);
  EXPECT_EQ(d.compute_p99_ns, 7900u);
  EXPECT_EQ(d.bus_state, BusState::none);
  EXPECT_EQ(d.rx_queue_dropped, 0u);

  ASSERT_EQ(encode(vector_stats_v3(), b), stats_packet_size);
  EXPECT_EQ(hex(b, stats_packet_size), stats_vector_v3);
  const std::vector<std::uint8_t> v3 = bytes(stats_vector_v3);
  ASSERT_EQ(v3.size(), 304u);
  ASSERT_EQ(packet_kind(v3.data(), v3.size()), 2);
  ASSERT_TRUE(decode(v3.data(), v3.size(), d));
  EXPECT_EQ(d.version, 3);
  EXPECT_EQ(d.flags & flag::bus_fault, flag::bus_fault);
  EXPECT_EQ(d.backend, 1);
  EXPECT_EQ(d.bus_state, BusState::error_passive);
  EXPECT_STREQ(bus_state_name(d.bus_state), "error-passive");
  EXPECT_EQ(bus_counters(d), (std::array<std::uint64_t, 8>{120, 2, 1, 1, 1, 37, 4, 250}));
  EXPECT_EQ(std::string(d.model_name.data()), "rsi-nominal");
  EXPECT_EQ(d.jitter_histogram[15], 115u);
}

TEST(StreamPacket, RandomRoundTrips) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int n = 0; n < 1000; ++n) {
    PosePacket p;
    p.flags = std::uint16_t(rng());
    p.seq = rng();
    p.t_mono_ns = rng();
    p.t_unix_ns = rng();
    for (double& x : p.position) x = u(rng);
    for (double& x : p.quaternion) x = u(rng);
    for (double& x : p.linear_velocity) x = u(rng);
    for (double& x : p.angular_velocity) x = u(rng);
    p.buttons = std::uint8_t(rng());
    p.modes = std::uint8_t(rng());
    p.isolated_channel = std::uint8_t(rng());
    p.device_id = std::uint8_t(rng());
    p.compute_ns = std::uint32_t(rng());
    // A symmetric covariance: the wire carries its upper triangle.
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) p.covariance[std::size_t(6 * r + c)] = p.covariance[std::size_t(6 * c + r)] = u(rng);
    p.version = std::uint8_t(1 + n % 3);
    std::uint8_t b[max_packet_size], b2[max_packet_size];
    const std::size_t size = encode(p, b);
    ASSERT_EQ(size, pose_packet_size_of(p.version));
    PosePacket d;
    ASSERT_TRUE(decode(b, size, d));
    ASSERT_EQ(encode(d, b2), size);
    ASSERT_EQ(hex(b, size), hex(b2, size));
    EXPECT_EQ(d.version, p.version);
    EXPECT_EQ(d.seq, p.seq);
    EXPECT_EQ(d.position, p.position);
    EXPECT_EQ(d.flags, p.flags);
    if (p.version >= 2)
      EXPECT_EQ(d.covariance, p.covariance);
    else
      EXPECT_EQ(d.covariance, (std::array<double, 36>{}));
  }
}

TEST(StreamPacket, RejectsMalformedDatagrams) {
  std::uint8_t b[max_packet_size + 1] = {};
  for (const std::uint8_t version : {std::uint8_t(1), std::uint8_t(2), std::uint8_t(3)}) {
    SCOPED_TRACE(int(version));
    const std::size_t size = encode(vector_pose(version), b);
    PosePacket d;
    StatsPacket s;
    EXPECT_FALSE(decode(b, size - 1, d));       // short
    EXPECT_FALSE(decode(b, size + 1, d));       // long
    EXPECT_FALSE(decode(b, size, s));           // a pose is not stats
    b[4] = std::uint8_t(version == 1 ? 2 : 1);  // a version of another size
    EXPECT_FALSE(decode(b, size, d));
    EXPECT_EQ(packet_kind(b, size), 0);
    b[4] = 4;  // an unknown version
    EXPECT_FALSE(decode(b, size, d));
    b[4] = 0;
    EXPECT_FALSE(decode(b, size, d));
    b[4] = version;
    ASSERT_TRUE(decode(b, size, d));
    b[0] = 'X';  // magic
    EXPECT_FALSE(decode(b, size, d));
  }
  PosePacket unknown;
  unknown.version = 4;
  EXPECT_EQ(encode(unknown, b), 0u);
  StatsPacket unknown_stats;
  unknown_stats.version = 4;
  EXPECT_EQ(encode(unknown_stats, b), 0u);
}

// Versions 1 and 2: 232 bytes, the bus fields not on the wire (decoded as zero, state
// none); version 3: 304 bytes with them. A stats datagram of one version's size under
// another's version byte is malformed.
TEST(StreamPacket, StatsPacketOfEveryVersion) {
  StatsPacket s = vector_stats_v3();
  std::uint8_t b[max_packet_size];
  for (const std::uint8_t version : {std::uint8_t(1), std::uint8_t(2), std::uint8_t(3)}) {
    SCOPED_TRACE(int(version));
    s.version = version;
    const std::size_t size = encode(s, b);
    ASSERT_EQ(size, stats_packet_size_of(version));
    EXPECT_EQ(size, version >= 3 ? 304u : 232u);
    EXPECT_EQ(b[4], version);
    StatsPacket d;
    d.bus_offs = 99;
    ASSERT_TRUE(decode(b, size, d));
    EXPECT_EQ(d.version, version);
    EXPECT_EQ(d.model_hash, s.model_hash);
    EXPECT_EQ(d.bus_state, version >= 3 ? BusState::error_passive : BusState::none);
    EXPECT_EQ(d.bus_offs, version >= 3 ? 1u : 0u);
    EXPECT_EQ(d.bus_fault_cycles, version >= 3 ? 250u : 0u);
    b[4] = std::uint8_t(version >= 3 ? 2 : 3);
    EXPECT_FALSE(decode(b, size, d));
    EXPECT_EQ(packet_kind(b, size), 0);
  }
  // Random bus fields round trip in version 3.
  std::mt19937_64 rng(9);
  for (int n = 0; n < 200; ++n) {
    s.version = 3;
    s.bus_state = BusState(rng() % 5);
    for (std::uint64_t* x : {&s.bus_error_frames, &s.bus_warnings, &s.bus_passives, &s.bus_offs, &s.bus_restarts,
                             &s.rx_queue_dropped, &s.controller_overflows, &s.bus_fault_cycles})
      *x = rng();
    std::uint8_t b2[max_packet_size];
    ASSERT_EQ(encode(s, b), stats_packet_size);
    StatsPacket d;
    ASSERT_TRUE(decode(b, stats_packet_size, d));
    ASSERT_EQ(encode(d, b2), stats_packet_size);
    ASSERT_EQ(hex(b, stats_packet_size), hex(b2, stats_packet_size));
    EXPECT_EQ(d.bus_state, s.bus_state);
    EXPECT_EQ(bus_counters(d), bus_counters(s));
  }
}

TEST(StreamPacket, FlagsOfEachVersion) {
  EXPECT_EQ(flags_of_version(1), 0x01FF);
  EXPECT_EQ(flags_of_version(2), 0x01FF);
  EXPECT_EQ(flags_of_version(3), 0x03FF);
  EXPECT_EQ(flag::bus_fault, 0x0200);
  EXPECT_STREQ(bus_state_name(BusState::none), "none");
  EXPECT_STREQ(bus_state_name(BusState::bus_off), "bus-off");
  EXPECT_STREQ(bus_state_name(BusState(9)), "unknown");
  EXPECT_GE(max_packet_size, stats_packet_size);
  EXPECT_GE(max_packet_size, pose_packet_size);
}

TEST(StreamPacket, JitterBuckets) {
  EXPECT_EQ(jitter_bucket(0), 0);
  EXPECT_EQ(jitter_bucket(999), 0);
  EXPECT_EQ(jitter_bucket(-999), 0);
  EXPECT_EQ(jitter_bucket(1000), 1);
  EXPECT_EQ(jitter_bucket(1999), 1);
  EXPECT_EQ(jitter_bucket(2000), 2);
  EXPECT_EQ(jitter_bucket(-3999), 2);
  EXPECT_EQ(jitter_bucket(8191999), 13);
  EXPECT_EQ(jitter_bucket(8192000), 14);
  EXPECT_EQ(jitter_bucket(16383999), 14);
  EXPECT_EQ(jitter_bucket(16384000), 15);
  EXPECT_EQ(jitter_bucket(INT64_C(1) << 50), 15);
}

TEST(StreamPacket, Fnv1a64KnownValues) {
  EXPECT_EQ(fnv1a64("", 0), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a", 1), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar", 6), 0x85944171f73967e8ull);
}

TEST(StreamClient, CountsLossAndReorderingAndDecodesState) {
  Client c;
  PosePacket p = vector_pose();
  for (std::uint64_t s : {10u, 11u, 14u, 13u, 15u}) {
    p.seq = s;
    c.accept(p);
  }
  EXPECT_EQ(c.status().received, 4u);
  EXPECT_EQ(c.status().lost, 2u);  // 12 and 13 (13 came late and was dropped)
  EXPECT_EQ(c.status().out_of_order, 1u);
  EXPECT_TRUE(c.status().valid);
  EXPECT_TRUE(c.status().ambiguous);
  EXPECT_FALSE(c.status().stale);
  EXPECT_TRUE(c.status().bus_fault);  // the version 3 vector's flags 0x0209
  p.flags = flag::pose_valid;
  p.seq = 16;
  c.accept(p);
  EXPECT_FALSE(c.status().bus_fault);
  EXPECT_TRUE(c.button(0));
  EXPECT_TRUE(c.button(4));
  EXPECT_FALSE(c.button(1));
  EXPECT_DOUBLE_EQ(c.position().z(), -0.0677164);
  EXPECT_NEAR(
      c.orientation().angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.25 * M_PI, Eigen::Vector3d::UnitZ()))), 0,
      1e-12);
}

// One cycle of a 1 kHz run: seq and sample time advance together.
PosePacket cycle(std::uint64_t seq, std::uint64_t t0_ns, std::uint8_t buttons = 0,
                 std::uint16_t flags = flag::pose_valid) {
  PosePacket p = vector_pose();
  p.seq = seq;
  p.t_mono_ns = t0_ns + 1'000'000 * seq;
  p.buttons = buttons;
  p.flags = flags;
  return p;
}

constexpr std::uint64_t run1 = 5'000'000'000, run2 = 20'000'000'000;  // sample-time origins of two hcd runs

TEST(StreamClient, RestartedDaemonIsANewRunAndALatePacketIsStillDropped) {
  Client c;
  for (std::uint64_t s = 6000; s <= 6010; ++s) c.accept(cycle(s, run1));
  c.accept(cycle(6008, run1));  // late: an older sample
  c.accept(cycle(6010, run1));  // duplicate
  EXPECT_EQ(c.status().out_of_order, 2u);
  EXPECT_EQ(c.pose().seq, 6010u);
  c.accept(cycle(0, run2));  // hcd restarted: seq 0, a newer sample
  EXPECT_EQ(c.status().restarts, 1u);
  EXPECT_EQ(c.pose().seq, 0u);
  c.accept(cycle(1, run2));
  EXPECT_EQ(c.pose().seq, 1u);
  EXPECT_EQ(c.status().received, 13u);
  EXPECT_EQ(c.status().out_of_order, 2u);
}

TEST(StreamClient, RestartOfAShortRunIsSeenByItsNewerSampleTime) {
  Client c;
  for (std::uint64_t s = 0; s <= 20; ++s) c.accept(cycle(s, run1));
  c.accept(cycle(0, run2));
  c.accept(cycle(2, run2));
  c.accept(cycle(1, run2));  // late within the new run
  EXPECT_EQ(c.status().restarts, 1u);
  EXPECT_EQ(c.status().out_of_order, 1u);
  EXPECT_EQ(c.pose().seq, 2u);
  EXPECT_TRUE(c.status().valid);
}

TEST(StreamClient, SeqFarBelowTheNewestIsARestartWhateverItsSampleTime) {
  Client c;
  c.accept(cycle(10'000, run2));
  c.accept(cycle(10'000 - restart_window + 1, run2 - 1'000'000'000));  // within the window, older: late
  EXPECT_EQ(c.status().out_of_order, 1u);
  c.accept(cycle(3, 0));  // the sender's clock started again (a rebooted host)
  EXPECT_EQ(c.status().restarts, 1u);
  EXPECT_EQ(c.pose().seq, 3u);
}

// One forged sequence number far ahead (2^64-1) is a run of its own, not 1.8e19 lost
// packets, and the stream after it is the next run; a gap that far whose sample time fits
// the run's spacing is loss.
TEST(StreamClient, AForgedSeqFarAheadCostsNoLoss) {
  Client c;
  for (std::uint64_t s = 0; s < 100; ++s) c.accept(cycle(s, run1));
  PosePacket forged = cycle(100, run1);
  forged.seq = ~std::uint64_t(0);
  c.accept(forged);
  for (std::uint64_t s = 101; s < 200; ++s) c.accept(cycle(s, run1));
  EXPECT_EQ(c.status().lost, 0u);
  EXPECT_EQ(c.status().restarts, 2u);
  EXPECT_EQ(c.pose().seq, 199u);
  c.accept(cycle(199 + 5000, run1));  // 4999 cycles never received, at the run's 1 ms spacing
  EXPECT_EQ(c.status().lost, 4999u);
  EXPECT_EQ(c.status().restarts, 2u);
}

TEST(StreamClient, LossIsCountedWithinEachRunNotAcrossTheRestart) {
  Client c;
  for (std::uint64_t s : {100u, 101u, 103u, 104u}) c.accept(cycle(s, run1));  // 102 lost
  for (std::uint64_t s : {0u, 1u, 2u, 5u, 6u}) c.accept(cycle(s, run2));      // 3, 4 lost
  EXPECT_EQ(c.status().restarts, 1u);
  EXPECT_EQ(c.status().lost, 3u);
  EXPECT_EQ(c.status().received, 9u);
  EXPECT_EQ(c.status().out_of_order, 0u);
}

TEST(StreamClient, TimeoutClearsValidAndPacketsComingBackRestoreIt) {
  const std::int64_t ms = 1'000'000, t0 = 7'000 * ms;
  Client c;
  EXPECT_FALSE(c.status(t0).timed_out);  // nothing received: not valid, not timed out
  EXPECT_FALSE(c.status(t0).valid);
  c.accept(cycle(1, run1, 0, flag::pose_valid | flag::ambiguous_mode), t0);
  EXPECT_TRUE(c.status(t0 + 50 * ms).valid);
  EXPECT_FALSE(c.status(t0 + 50 * ms).timed_out);
  EXPECT_FALSE(c.status(t0 + 51 * ms).valid);
  EXPECT_TRUE(c.status(t0 + 51 * ms).timed_out);
  EXPECT_TRUE(c.status(t0 + 51 * ms).ambiguous);  // the newest pose's state is kept
  c.accept(cycle(2, run1), t0 + 400 * ms);
  EXPECT_TRUE(c.status(t0 + 401 * ms).valid);
  EXPECT_FALSE(c.status(t0 + 401 * ms).timed_out);
  c.accept(cycle(3, run1, 0, 0), t0 + 402 * ms);  // an invalid pose stays invalid when fresh
  EXPECT_FALSE(c.status(t0 + 402 * ms).valid);
  EXPECT_FALSE(c.status(t0 + 402 * ms).timed_out);

  c.accept(cycle(4, run1), t0 + 500 * ms);
  c.set_timeout_ns(200 * ms);
  EXPECT_TRUE(c.status(t0 + 650 * ms).valid);
  EXPECT_FALSE(c.status(t0 + 701 * ms).valid);
  c.set_timeout_ns(0);
  EXPECT_TRUE(c.status(t0 + 100'000 * ms).valid);
}

TEST(StreamClient, ReloadAndOverrunBitsStickUntilTheNextPoll) {
  Client c;
  c.poll();
  c.accept(cycle(1, run1));
  c.accept(cycle(2, run1, 0, flag::pose_valid | flag::model_reloaded));
  c.accept(cycle(3, run1, 0, flag::pose_valid | flag::overrun));
  c.accept(cycle(4, run1));
  EXPECT_FALSE(c.pose().flags & flag::model_reloaded);
  EXPECT_TRUE(c.status().model_reloaded);
  EXPECT_TRUE(c.status().overrun);
  EXPECT_EQ(c.status().flags_since_poll, flag::pose_valid | flag::model_reloaded | flag::overrun);
  c.poll();
  EXPECT_FALSE(c.status().model_reloaded);
  EXPECT_FALSE(c.status().overrun);
  c.accept(cycle(5, run1));
  EXPECT_EQ(c.status().flags_since_poll, flag::pose_valid);
}

TEST(StreamClient, ButtonPressShorterThanThePollPeriodIsSeen) {
  constexpr std::uint8_t trigger = 1u << 0, grip = 1u << 4;
  Client c;
  c.accept(cycle(1, run1, grip));  // held before the first pose: state, not a press
  EXPECT_EQ(c.status().pressed_since_poll, 0);
  EXPECT_TRUE(c.button(4));
  c.poll();
  for (std::uint64_t s = 2; s <= 20; ++s) c.accept(cycle(s, run1, s >= 8 && s < 11 ? grip | trigger : grip));
  c.accept(cycle(10, run1, grip | trigger));  // a late packet makes no edge
  EXPECT_FALSE(c.button(0));
  EXPECT_EQ(c.status().pressed_since_poll, trigger);
  EXPECT_EQ(c.status().released_since_poll, trigger);
  EXPECT_TRUE(c.pressed(0));
  EXPECT_TRUE(c.released(0));
  EXPECT_FALSE(c.pressed(4));
  c.accept(cycle(21, run1, trigger));
  EXPECT_TRUE(c.released(4));
  c.poll();
  EXPECT_FALSE(c.pressed(0));
  EXPECT_FALSE(c.released(4));
  EXPECT_TRUE(c.button(0));
}

/// Sends datagrams to a loopback port.
struct LoopbackSender {
  explicit LoopbackSender(std::uint16_t port) : fd(::socket(AF_INET, SOCK_DGRAM, 0)) {
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~LoopbackSender() { ::close(fd); }
  bool send(const std::uint8_t* b, std::size_t n) const {
    return ::sendto(fd, b, n, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) == ssize_t(n);
  }
  int fd;
  sockaddr_in a{};
};

TEST(StreamClient, ReceivesOverLoopback) {
  Client c;
  ASSERT_TRUE(c.open(39217, "127.0.0.1"));
  {
    const LoopbackSender to(39217);
    std::uint8_t b[max_packet_size];
    ASSERT_TRUE(to.send(b, encode(vector_pose(), b)));
    ASSERT_TRUE(to.send(b, encode(vector_stats(), b)));
  }
  int poses = 0;
  for (int k = 0; k < 100 && poses == 0; ++k) {
    poses += c.poll();
    usleep(1000);
  }
  usleep(2000);
  c.poll();
  EXPECT_EQ(poses, 1);
  EXPECT_EQ(c.pose().seq, 42u);
  StatsPacket s;
  EXPECT_TRUE(c.stats(s));
  EXPECT_EQ(s.overruns, 3u);
  EXPECT_EQ(s.version, 1);
  // A version 3 stats packet, the largest datagram: the bus as sent.
  {
    const LoopbackSender to(39217);
    std::uint8_t b[max_packet_size];
    ASSERT_TRUE(to.send(b, encode(vector_stats_v3(), b)));
  }
  for (int k = 0; k < 100 && s.version != 3; ++k) {
    c.poll();
    c.stats(s);
    usleep(1000);
  }
  EXPECT_EQ(s.version, 3);
  EXPECT_EQ(s.bus_state, BusState::error_passive);
  EXPECT_EQ(s.rx_queue_dropped, 37u);
}

// The reload bit on the first of three packets read by one poll() (the application polls
// slower than the stream), through the socket; the next poll() clears it, and the newest
// pose times out on the real clock.
TEST(StreamClient, ReloadBitOnAnOlderPacketOfOnePollOverLoopback) {
  Client c;
  ASSERT_TRUE(c.open(39218, "127.0.0.1"));
  const LoopbackSender to(39218);
  std::uint8_t b[pose_packet_size];
  for (std::uint64_t s = 1; s <= 3; ++s) {
    encode(cycle(s, run1, 0, s == 1 ? flag::pose_valid | flag::model_reloaded : flag::pose_valid), b);
    ASSERT_TRUE(to.send(b, sizeof b));
  }
  usleep(5000);
  EXPECT_EQ(c.poll(), 3);
  EXPECT_EQ(c.pose().seq, 3u);
  EXPECT_TRUE(c.status().model_reloaded);
  EXPECT_TRUE(c.status().valid);
  EXPECT_EQ(c.poll(), 0);
  EXPECT_FALSE(c.status().model_reloaded);
  usleep(useconds_t(c.timeout_ns() / 1000) + 10'000);
  EXPECT_TRUE(c.status().timed_out);
  EXPECT_FALSE(c.status().valid);
}

}  // namespace
}  // namespace parakin::stream
