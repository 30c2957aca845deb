// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the stream's packet decoders (include/parakin/stream/packet.hpp,
// docs/protocol.md) and the C++ client's sequence accounting (client.hpp). The first byte
// chooses what the rest is:
//   0  one datagram. At most one kind decodes, as packet_kind() says, only at that version's
//      exact size; a decoded packet re-encodes to the same bytes (a stats packet's reserved
//      bytes 94..95, and 233..239 from version 3, as zero), a pose's covariance is symmetric and all zero in version 1;
//      a refused datagram leaves the packet untouched.
//   1  a pose packet's fields (any version): decode(encode(p)) == p bit for bit, the
//      covariance as its symmetrised upper triangle.
//   2  a stats packet's fields: decode(encode(s)) == s bit for bit (no bus fields before
//      version 3).
//   3  a run of (seq, t_mono_ns, flags, buttons) poses fed to Client::accept: every one is
//      received or out of order, restarts start runs, and the lost count is the sum over
//      runs of the seqs between a run's first and newest pose that were not received.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "fuzz_support.hpp"
#include "parakin/stream/client.hpp"
#include "parakin/stream/packet.hpp"

namespace {

using namespace parakin::stream;
using parakin::fuzz::Input;
using parakin::fuzz::same_bits;

/// The fields both kinds start with (after magic and kind): a known version, then from the input.
template <class Packet>
void header_fields(Input& in, Packet& p) {
  p.version = std::uint8_t(oldest_protocol_version + in.byte() % (protocol_version - oldest_protocol_version + 1));
  p.flags = in.u16();
  p.seq = in.get<std::uint64_t>();
  p.t_mono_ns = in.get<std::uint64_t>();
  p.t_unix_ns = in.get<std::uint64_t>();
}

bool same(const PosePacket& a, const PosePacket& b) {
  return a.version == b.version && a.flags == b.flags && a.seq == b.seq && a.t_mono_ns == b.t_mono_ns &&
         a.t_unix_ns == b.t_unix_ns && same_bits(a.position, b.position) && same_bits(a.quaternion, b.quaternion) &&
         a.buttons == b.buttons && a.modes == b.modes && a.isolated_channel == b.isolated_channel &&
         a.device_id == b.device_id && a.compute_ns == b.compute_ns &&
         same_bits(a.linear_velocity, b.linear_velocity) && same_bits(a.angular_velocity, b.angular_velocity) &&
         same_bits(a.covariance, b.covariance);
}

bool same(const StatsPacket& a, const StatsPacket& b) {
  return a.version == b.version && a.flags == b.flags && a.seq == b.seq && a.t_mono_ns == b.t_mono_ns &&
         a.t_unix_ns == b.t_unix_ns && a.rate_hz == b.rate_hz && a.interval_ms == b.interval_ms &&
         a.cycles == b.cycles && a.overruns == b.overruns && a.lost_input_frames == b.lost_input_frames &&
         a.invalid_cycles == b.invalid_cycles && a.compute_p50_ns == b.compute_p50_ns &&
         a.compute_p99_ns == b.compute_p99_ns && a.compute_max_ns == b.compute_max_ns &&
         a.jitter_p99_ns == b.jitter_p99_ns && a.jitter_max_ns == b.jitter_max_ns && a.device_id == b.device_id &&
         a.backend == b.backend && a.model_hash == b.model_hash && a.model_name == b.model_name &&
         a.jitter_histogram == b.jitter_histogram && a.bus_state == b.bus_state &&
         a.bus_error_frames == b.bus_error_frames && a.bus_warnings == b.bus_warnings &&
         a.bus_passives == b.bus_passives && a.bus_offs == b.bus_offs && a.bus_restarts == b.bus_restarts &&
         a.rx_queue_dropped == b.rx_queue_dropped && a.controller_overflows == b.controller_overflows &&
         a.bus_fault_cycles == b.bus_fault_cycles;
}

void datagram(const std::uint8_t* in, std::size_t size) {
  PosePacket pose, pose_before;
  pose.seq = pose_before.seq = 0x5eed;
  StatsPacket stats, stats_before;
  stats.seq = stats_before.seq = 0x5eed;
  const bool is_pose = decode(in, size, pose), is_stats = decode(in, size, stats);
  const int kind = packet_kind(in, size);
  FUZZ_CHECK(!(is_pose && is_stats));
  FUZZ_CHECK(kind == (is_pose ? int(PacketKind::pose) : is_stats ? int(PacketKind::stats) : 0));
  std::uint8_t out[max_packet_size + 8];
  if (is_pose) {
    FUZZ_CHECK(pose.version >= oldest_protocol_version && pose.version <= protocol_version);
    FUZZ_CHECK(size == pose_packet_size_of(pose.version));
    FUZZ_CHECK(encode(pose, out) == size && std::memcmp(out, in, size) == 0);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) {
        FUZZ_CHECK(same_bits(pose.covariance[std::size_t(6 * r + c)], pose.covariance[std::size_t(6 * c + r)]));
        if (pose.version == 1) FUZZ_CHECK(same_bits(pose.covariance[std::size_t(6 * r + c)], 0.0));
      }
  } else {
    FUZZ_CHECK(same(pose, pose_before));
  }
  if (is_stats) {
    FUZZ_CHECK(stats.version >= oldest_protocol_version && stats.version <= protocol_version);
    FUZZ_CHECK(size == stats_packet_size_of(stats.version));
    FUZZ_CHECK(encode(stats, out) == size);
    // Padding written as zero: bytes 94..95, and 233..239 from version 3.
    FUZZ_CHECK(std::memcmp(out, in, 94) == 0 && out[94] == 0 && out[95] == 0);
    if (stats.version >= 3) {
      FUZZ_CHECK(std::memcmp(out + 96, in + 96, 233 - 96) == 0);
      for (std::size_t k = 233; k < 240; ++k) FUZZ_CHECK(out[k] == 0);
      FUZZ_CHECK(std::memcmp(out + 240, in + 240, size - 240) == 0);
    } else {
      FUZZ_CHECK(std::memcmp(out + 96, in + 96, size - 96) == 0);
      FUZZ_CHECK(stats.bus_state == BusState::none && stats.bus_error_frames == 0 && stats.bus_fault_cycles == 0);
    }
  } else {
    FUZZ_CHECK(same(stats, stats_before));
  }
}

/// encode(p) writes `size` bytes that decode to `wire` (p as the wire carries it) and pass
/// the datagram checks.
template <class Packet>
void round_trip(const Packet& p, const Packet& wire, std::size_t size) {
  std::uint8_t out[max_packet_size];
  FUZZ_CHECK(encode(p, out) == size);
  Packet q;
  q.version = 0;
  FUZZ_CHECK(decode(out, size, q) && same(q, wire));
  datagram(out, size);
}

void pose_fields(Input& in) {
  PosePacket p;
  header_fields(in, p);
  for (double& x : p.position) x = in.f64();
  for (double& x : p.quaternion) x = in.f64();
  p.buttons = in.byte();
  p.modes = in.byte();
  p.isolated_channel = in.byte();
  p.device_id = in.byte();
  p.compute_ns = in.u32();
  for (double& x : p.linear_velocity) x = in.f64();
  for (double& x : p.angular_velocity) x = in.f64();
  for (double& x : p.covariance) x = in.f64();
  // What the wire carries: the upper triangle, mirrored; nothing in version 1.
  PosePacket wire = p;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      wire.covariance[std::size_t(6 * r + c)] =
          p.version == 1 ? 0.0 : p.covariance[std::size_t(6 * std::min(r, c) + std::max(r, c))];
  round_trip(p, wire, pose_packet_size_of(p.version));
}

void stats_fields(Input& in) {
  StatsPacket s;
  header_fields(in, s);
  s.rate_hz = in.u32();
  s.interval_ms = in.u32();
  s.cycles = in.get<std::uint64_t>();
  s.overruns = in.get<std::uint64_t>();
  s.lost_input_frames = in.get<std::uint64_t>();
  s.invalid_cycles = in.get<std::uint64_t>();
  s.compute_p50_ns = in.u32();
  s.compute_p99_ns = in.u32();
  s.compute_max_ns = in.u32();
  s.jitter_p99_ns = in.u32();
  s.jitter_max_ns = in.u32();
  s.device_id = in.byte();
  s.backend = in.byte();
  s.model_hash = in.get<std::uint64_t>();
  for (char& c : s.model_name) c = char(in.byte());
  for (std::uint32_t& h : s.jitter_histogram) h = in.u32();
  s.bus_state = BusState(in.byte());
  for (std::uint64_t* x : {&s.bus_error_frames, &s.bus_warnings, &s.bus_passives, &s.bus_offs, &s.bus_restarts,
                           &s.rx_queue_dropped, &s.controller_overflows, &s.bus_fault_cycles})
    *x = in.get<std::uint64_t>();
  // What the wire carries: no bus fields before version 3.
  StatsPacket wire = s;
  if (s.version < 3) {
    wire.bus_state = BusState::none;
    wire.bus_error_frames = wire.bus_warnings = wire.bus_passives = wire.bus_offs = wire.bus_restarts =
        wire.rx_queue_dropped = wire.controller_overflows = wire.bus_fault_cycles = 0;
  }
  round_trip(s, wire, stats_packet_size_of(s.version));
}

void client_run(Input& in) {
  Client client;
  std::uint64_t calls = 0;
  // The current run: its first seq, poses received in it, the lost count when it began.
  std::uint64_t run_start = 0, run_received = 0, lost_before_run = 0;
  while (in.left() >= 18) {
    PosePacket p;
    p.seq = in.get<std::uint64_t>();
    p.t_mono_ns = in.get<std::uint64_t>();
    p.flags = in.byte();
    p.buttons = in.byte();
    const Status before = client.status(0);
    const std::uint64_t newest_before = client.pose().seq;
    client.accept(p, 0);
    ++calls;
    const Status s = client.status(0);
    FUZZ_CHECK(s.received + s.out_of_order == calls);
    FUZZ_CHECK(s.received == 0 || s.restarts < s.received);
    if (s.received == before.received) {  // dropped as out of order: nothing else changes
      FUZZ_CHECK(before.received > 0 && p.seq <= newest_before);
      FUZZ_CHECK(s.out_of_order == before.out_of_order + 1 && s.lost == before.lost && s.restarts == before.restarts);
      FUZZ_CHECK(client.pose().seq == newest_before);
      continue;
    }
    FUZZ_CHECK(s.received == before.received + 1 && s.out_of_order == before.out_of_order);
    FUZZ_CHECK(client.pose().seq == p.seq && client.pose().t_mono_ns == p.t_mono_ns);
    FUZZ_CHECK(s.valid == bool(p.flags & flag::pose_valid) && s.frozen == bool(p.flags & flag::pose_frozen));
    if (before.received == 0 || s.restarts != before.restarts) {  // a new run
      FUZZ_CHECK(s.restarts == before.restarts + (before.received > 0));
      FUZZ_CHECK(s.lost == before.lost);
      run_start = p.seq;
      run_received = 0;
      lost_before_run = s.lost;
    } else {
      FUZZ_CHECK(p.seq > newest_before);
    }
    ++run_received;
    FUZZ_CHECK(s.lost - lost_before_run == p.seq - run_start + 1 - run_received);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Input in(data + 1, size - 1);
  switch (data[0] & 3) {
    case 0:
      datagram(data + 1, size - 1);
      break;
    case 1:
      pose_fields(in);
      break;
    case 2:
      stats_fields(in);
      break;
    case 3:
      client_run(in);
      break;
  }
  return 0;
}
