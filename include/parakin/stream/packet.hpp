// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The hcd streaming protocol (docs/protocol.md): UDP datagrams, little-endian, a pose packet
/// (kind 1) every cycle and a stats packet (kind 2) every second. Version 3 adds the CAN
/// bus's state and counters to the stats packet (304 bytes; 232 before) and the bus-fault
/// flag; version 2's pose packet (312 bytes, as version 3's) carries the pose's 6x6
/// covariance; version 1's (144 bytes) does not.
/// Positions in metres, velocities in m/s and rad/s, quaternion (w, x, y, z), all in the
/// world frame given by hcd's mounting transform (ROS REP 103: right-handed, metres).
/// Encoding and decoding are header-only, allocation-free and exception-free: real-time safe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace parakin::stream {

/// The newest version, which hcd sends unless configured otherwise; decoders also read
/// every version from `oldest_protocol_version`.
inline constexpr std::uint8_t protocol_version = 3;
inline constexpr std::uint8_t oldest_protocol_version = 1;  ///< the oldest version decoders read
/// The UDP port hcd sends to and clients listen on unless configured otherwise.
inline constexpr std::uint16_t default_port = 45454;
inline constexpr std::array<std::uint8_t, 4> magic{{'P', 'K', 'H', 'C'}};  ///< bytes 0..3 of every packet

/// Byte 5 of every packet.
enum class PacketKind : std::uint8_t { pose = 1, stats = 2 };

/// Bits of the pose packet's flags (also copied into the stats packet).
namespace flag {
inline constexpr std::uint16_t pose_valid = 1u << 0;        ///< the pose may be used
inline constexpr std::uint16_t degraded = 1u << 1;          ///< fault-tolerant sensing case in use
inline constexpr std::uint16_t fault_detected = 1u << 2;    ///< a reading failed a check or a fault-monitor test
inline constexpr std::uint16_t ambiguous_mode = 1u << 3;    ///< assembly mode not resolved by continuity
inline constexpr std::uint16_t near_uncertainty = 1u << 4;  ///< approximate or degenerate solution
inline constexpr std::uint16_t overrun = 1u << 5;           ///< the previous cycle missed its deadline
inline constexpr std::uint16_t stale_input = 1u << 6;       ///< no fresh frame this cycle (pose held)
inline constexpr std::uint16_t model_reloaded = 1u << 7;    ///< first packet after a model reload
/// The deadman (grip) switch is released: the pose is held where it was (velocity zero).
inline constexpr std::uint16_t pose_frozen = 1u << 8;
/// Version 3: the CAN bus is error-passive or bus-off, or since the previous cycle it went
/// bus-off or frames were dropped (socket receive queue, controller overflow).
inline constexpr std::uint16_t bus_fault = 1u << 9;
}  // namespace flag

/// The flags `version` defines (a sender clears the others).
inline constexpr std::uint16_t flags_of_version(std::uint8_t version) noexcept {
  return version >= 3 ? 0x03FF : 0x01FF;
}

/// The stats packet's bus state (version 3; device::BusState's values).
enum class BusState : std::uint8_t {
  none = 0,  ///< no bus (sim, replay), or a version 1 or 2 packet
  error_active = 1,
  error_warning = 2,
  error_passive = 3,
  bus_off = 4,
};
/// "none", "error-active", "error-warning", "error-passive", "bus-off" ("unknown" otherwise).
inline const char* bus_state_name(BusState s) noexcept {
  switch (s) {
    case BusState::none:
      return "none";
    case BusState::error_active:
      return "error-active";
    case BusState::error_warning:
      return "error-warning";
    case BusState::error_passive:
      return "error-passive";
    case BusState::bus_off:
      return "bus-off";
  }
  return "unknown";
}

/// PosePacket::isolated_channel when no channel is excluded.
inline constexpr std::uint8_t no_channel = 255;

/// Kind 1: one cycle's pose. Field order and units as on the wire.
struct PosePacket {
  std::uint8_t version = protocol_version;         ///< wire version: encode() writes it, decode() sets it
  std::uint16_t flags = 0;                         ///< flag:: bits
  std::uint64_t seq = 0;                           ///< +1 every cycle, valid or not
  std::uint64_t t_mono_ns = 0;                     ///< sample time (CLOCK_MONOTONIC of the sending host)
  std::uint64_t t_unix_ns = 0;                     ///< CLOCK_REALTIME when the packet was built
  std::array<double, 3> position{};                ///< m, world frame
  std::array<double, 4> quaternion{{1, 0, 0, 0}};  ///< w, x, y, z; world from end-effector
  std::uint8_t buttons = 0;                    ///< bit0 trigger in, 1 trigger out, 2 thumb right, 3 thumb left, 4 grip
  std::uint8_t modes = 0;                      ///< assembly modes found
  std::uint8_t isolated_channel = no_channel;  ///< A/D channel excluded from the solution
  std::uint8_t device_id = 0;                  ///< configured in hcd: one hcd per hand controller
  std::uint32_t compute_ns = 0;                ///< this cycle's computation, frame read to send
  std::array<double, 3> linear_velocity{};     ///< m/s, world frame, of the end-effector origin
  std::array<double, 3> angular_velocity{};    ///< rad/s, world frame
  /// Version 2: the pose's covariance, row-major 6x6, world frame, SI (m², m·rad, rad²), in
  /// the order x y z, then a small rotation dθ about world x y z (R_true = exp([dθ]x) R_est),
  /// as ROS geometry_msgs/PoseWithCovariance. All zero: unknown (a version 1 packet).
  std::array<double, 36> covariance{};
};

/// Buckets of the stats packet's period-jitter histogram (jitter_bucket()).
inline constexpr int jitter_buckets = 16;

/// Kind 2: the daemon's statistics, every second. The five compute/jitter figures and the
/// histogram cover the last `interval_ms`; the counters are totals since start.
struct StatsPacket {
  std::uint8_t version = protocol_version;  ///< wire version: encode() writes it, decode() sets it
  std::uint16_t flags = 0;                  ///< of the latest pose packet
  std::uint64_t seq = 0;                    ///< of the latest pose packet
  std::uint64_t t_mono_ns = 0;              ///< when it was built (CLOCK_MONOTONIC of the sending host)
  std::uint64_t t_unix_ns = 0;              ///< the same time in CLOCK_REALTIME
  std::uint32_t rate_hz = 0;                ///< the loop's configured rate, rounded
  std::uint32_t interval_ms = 0;            ///< the time the interval figures cover
  /// Since start: cycles run, cycles that missed their deadline, input frames lost (gaps in
  /// the backend's frame sequence), invalid cycles (no fresh frame or no pose).
  ///@{
  std::uint64_t cycles = 0, overruns = 0, lost_input_frames = 0, invalid_cycles = 0;
  ///@}
  /// Over the interval, one cycle's computation (as PosePacket::compute_ns): median, 99th
  /// percentile, maximum.
  ///@{
  std::uint32_t compute_p50_ns = 0, compute_p99_ns = 0, compute_max_ns = 0;
  ///@}
  /// Over the interval, the period jitter |j| (jitter_bucket()): 99th percentile, maximum.
  ///@{
  std::uint32_t jitter_p99_ns = 0, jitter_max_ns = 0;
  ///@}
  std::uint8_t device_id = 0;         ///< as the pose packets'
  std::uint8_t backend = 0;           ///< 0 sim, 1 socketcan, 2 replay, 3 canopen (version 3)
  std::uint64_t model_hash = 0;       ///< FNV-1a 64 of parakin::format_model(model)
  std::array<char, 64> model_name{};  ///< UTF-8, NUL-padded
  std::array<std::uint32_t, jitter_buckets> jitter_histogram{};  ///< see jitter_bucket()
  /// Version 3: the CAN bus, totals since start (all zero, state none, without a bus or in
  /// versions 1 and 2).
  BusState bus_state = BusState::none;
  std::uint64_t bus_error_frames = 0;      ///< kernel CAN error frames
  std::uint64_t bus_warnings = 0;          ///< entries into error-warning
  std::uint64_t bus_passives = 0;          ///< entries into error-passive
  std::uint64_t bus_offs = 0;              ///< bus-off events
  std::uint64_t bus_restarts = 0;          ///< controller restarts after bus-off
  std::uint64_t rx_queue_dropped = 0;      ///< frames dropped on the full socket receive queue (SO_RXQ_OVFL)
  std::uint64_t controller_overflows = 0;  ///< controller RX/TX buffer overflows
  std::uint64_t bus_fault_cycles = 0;      ///< pose packets sent with the bus-fault flag
};

inline constexpr std::size_t pose_packet_size_v1 = 144;   ///< version 1's pose packet
inline constexpr std::size_t pose_packet_size = 312;      ///< versions 2 and 3: version 1's and 21 x f64
inline constexpr std::size_t stats_packet_size_v1 = 232;  ///< versions 1 and 2
inline constexpr std::size_t stats_packet_size = 304;     ///< version 3: version 1's, the bus state, 8 x u64
/// The largest datagram of any version: a receive buffer of this size holds every packet.
inline constexpr std::size_t max_packet_size =
    pose_packet_size > stats_packet_size ? pose_packet_size : stats_packet_size;
/// The covariance's upper triangle on the wire (row by row: 00 01 .. 05 11 .. 55).
inline constexpr int covariance_entries = 21;

/// The pose packet's size in `version` (0 for a version this code does not know).
inline constexpr std::size_t pose_packet_size_of(std::uint8_t version) noexcept {
  return version == 1 ? pose_packet_size_v1 : version == 2 || version == 3 ? pose_packet_size : 0;
}
/// The stats packet's size in `version` (0 for a version this code does not know).
inline constexpr std::size_t stats_packet_size_of(std::uint8_t version) noexcept {
  return version == 1 || version == 2 ? stats_packet_size_v1 : version == 3 ? stats_packet_size : 0;
}

/// Histogram bucket of a period jitter |j| (ns): 0 below 1 us, k in 1..14 for
/// 2^(k-1) <= |j| < 2^k us, 15 from 16384 us.
inline int jitter_bucket(std::int64_t jitter_ns) noexcept {
  const std::uint64_t us = std::uint64_t(jitter_ns < 0 ? -jitter_ns : jitter_ns) / 1000;
  if (us == 0) return 0;
  int k = 1;
  while (k < 15 && us >= (std::uint64_t(1) << k)) ++k;
  return k;
}

/// FNV-1a 64-bit hash of `size` bytes.
inline std::uint64_t fnv1a64(const char* data, std::size_t size) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= std::uint8_t(data[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

namespace detail {

inline void put_u8(std::uint8_t* b, std::size_t at, std::uint8_t v) noexcept { b[at] = v; }
template <class U>
void put_le(std::uint8_t* b, std::size_t at, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) b[at + i] = std::uint8_t(std::uint64_t(v) >> (8 * i));
}
template <class U>
U get_le(const std::uint8_t* b, std::size_t at) noexcept {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i) v |= std::uint64_t(b[at + i]) << (8 * i);
  return U(v);
}
inline void put_f64(std::uint8_t* b, std::size_t at, double x) noexcept {
  std::uint64_t bits;
  std::memcpy(&bits, &x, 8);
  put_le(b, at, bits);
}
inline double get_f64(const std::uint8_t* b, std::size_t at) noexcept {
  const std::uint64_t bits = get_le<std::uint64_t>(b, at);
  double x;
  std::memcpy(&x, &bits, 8);
  return x;
}
template <std::size_t N>
void put_f64s(std::uint8_t* b, std::size_t at, const std::array<double, N>& v) noexcept {
  for (std::size_t i = 0; i < N; ++i) put_f64(b, at + 8 * i, v[i]);
}
template <std::size_t N>
void get_f64s(const std::uint8_t* b, std::size_t at, std::array<double, N>& v) noexcept {
  for (std::size_t i = 0; i < N; ++i) v[i] = get_f64(b, at + 8 * i);
}
/// Magic, version, kind, flags, seq, t_mono_ns, t_unix_ns: bytes 0..31 of both kinds.
inline void put_header(std::uint8_t* b, std::uint8_t version, PacketKind kind, std::uint16_t flags, std::uint64_t seq,
                       std::uint64_t t_mono_ns, std::uint64_t t_unix_ns) noexcept {
  std::memcpy(b, magic.data(), 4);
  put_u8(b, 4, version);
  put_u8(b, 5, std::uint8_t(kind));
  put_le(b, 6, flags);
  put_le(b, 8, seq);
  put_le(b, 16, t_mono_ns);
  put_le(b, 24, t_unix_ns);
}
/// The version of a well-formed datagram of `kind` (magic, a known version, kind and that
/// version's exact size), else 0.
inline std::uint8_t header_version(const std::uint8_t* b, std::size_t size, PacketKind kind) noexcept {
  if (size < 6 || std::memcmp(b, magic.data(), 4) != 0 || b[5] != std::uint8_t(kind)) return 0;
  const std::uint8_t version = b[4];
  if (version < oldest_protocol_version || version > protocol_version) return 0;
  const std::size_t expected = kind == PacketKind::pose ? pose_packet_size_of(version) : stats_packet_size_of(version);
  return size == expected ? version : 0;
}
/// Row and column of the covariance's upper-triangle entry k (0..20).
inline void upper_triangle(int k, int& row, int& col) noexcept {
  row = 0;
  while (k >= 6 - row) k -= 6 - row++;
  col = row + k;
}

}  // namespace detail

/// Writes `p` in its version (pose_packet_size_of(p.version) bytes, at most max_packet_size)
/// at `out`; returns the size written, 0 for an unknown version. Real-time safe.
inline std::size_t encode(const PosePacket& p, std::uint8_t* out) noexcept {
  using namespace detail;
  const std::size_t size = pose_packet_size_of(p.version);
  if (size == 0) return 0;
  put_header(out, p.version, PacketKind::pose, p.flags, p.seq, p.t_mono_ns, p.t_unix_ns);
  put_f64s(out, 32, p.position);
  put_f64s(out, 56, p.quaternion);
  put_u8(out, 88, p.buttons);
  put_u8(out, 89, p.modes);
  put_u8(out, 90, p.isolated_channel);
  put_u8(out, 91, p.device_id);
  put_le(out, 92, p.compute_ns);
  put_f64s(out, 96, p.linear_velocity);
  put_f64s(out, 120, p.angular_velocity);
  if (p.version >= 2)
    for (int k = 0; k < covariance_entries; ++k) {
      int row, col;
      upper_triangle(k, row, col);
      put_f64(out, pose_packet_size_v1 + 8 * std::size_t(k), p.covariance[std::size_t(6 * row + col)]);
    }
  return size;
}

/// Writes `s` in its version (stats_packet_size_of(s.version) bytes, at most max_packet_size;
/// versions 1 and 2 without the bus fields) at `out`; returns the size written, 0 for an
/// unknown version. Real-time safe.
inline std::size_t encode(const StatsPacket& s, std::uint8_t* out) noexcept {
  using namespace detail;
  const std::size_t size = stats_packet_size_of(s.version);
  if (size == 0) return 0;
  put_header(out, s.version, PacketKind::stats, s.flags, s.seq, s.t_mono_ns, s.t_unix_ns);
  put_le(out, 32, s.rate_hz);
  put_le(out, 36, s.interval_ms);
  put_le(out, 40, s.cycles);
  put_le(out, 48, s.overruns);
  put_le(out, 56, s.lost_input_frames);
  put_le(out, 64, s.invalid_cycles);
  put_le(out, 72, s.compute_p50_ns);
  put_le(out, 76, s.compute_p99_ns);
  put_le(out, 80, s.compute_max_ns);
  put_le(out, 84, s.jitter_p99_ns);
  put_le(out, 88, s.jitter_max_ns);
  put_u8(out, 92, s.device_id);
  put_u8(out, 93, s.backend);
  put_le(out, 94, std::uint16_t(0));
  put_le(out, 96, s.model_hash);
  std::memcpy(out + 104, s.model_name.data(), 64);
  for (int k = 0; k < jitter_buckets; ++k) put_le(out, 168 + 4 * std::size_t(k), s.jitter_histogram[k]);
  if (s.version >= 3) {
    put_u8(out, 232, std::uint8_t(s.bus_state));
    std::memset(out + 233, 0, 7);
    const std::uint64_t bus[] = {s.bus_error_frames, s.bus_warnings,     s.bus_passives,         s.bus_offs,
                                 s.bus_restarts,     s.rx_queue_dropped, s.controller_overflows, s.bus_fault_cycles};
    for (std::size_t k = 0; k < 8; ++k) put_le(out, 240 + 8 * k, bus[k]);
  }
  return size;
}

/// The kind of a datagram if it is a well-formed packet of a known protocol version (magic,
/// version, kind and that version's exact size), else 0.
inline int packet_kind(const std::uint8_t* in, std::size_t size) noexcept {
  if (detail::header_version(in, size, PacketKind::pose)) return int(PacketKind::pose);
  if (detail::header_version(in, size, PacketKind::stats)) return int(PacketKind::stats);
  return 0;
}

/// Decodes a pose datagram of any known version (version 1: covariance all zero); false (and
/// `p` untouched) unless it is one. Real-time safe.
inline bool decode(const std::uint8_t* in, std::size_t size, PosePacket& p) noexcept {
  using namespace detail;
  const std::uint8_t version = header_version(in, size, PacketKind::pose);
  if (!version) return false;
  p.version = version;
  p.flags = get_le<std::uint16_t>(in, 6);
  p.seq = get_le<std::uint64_t>(in, 8);
  p.t_mono_ns = get_le<std::uint64_t>(in, 16);
  p.t_unix_ns = get_le<std::uint64_t>(in, 24);
  get_f64s(in, 32, p.position);
  get_f64s(in, 56, p.quaternion);
  p.buttons = in[88];
  p.modes = in[89];
  p.isolated_channel = in[90];
  p.device_id = in[91];
  p.compute_ns = get_le<std::uint32_t>(in, 92);
  get_f64s(in, 96, p.linear_velocity);
  get_f64s(in, 120, p.angular_velocity);
  p.covariance.fill(0);
  if (version >= 2)
    for (int k = 0; k < covariance_entries; ++k) {
      int row, col;
      upper_triangle(k, row, col);
      const double c = get_f64(in, pose_packet_size_v1 + 8 * std::size_t(k));
      p.covariance[std::size_t(6 * row + col)] = p.covariance[std::size_t(6 * col + row)] = c;
    }
  return true;
}

/// Decodes a stats datagram of any known version (versions 1 and 2: the bus fields zero,
/// state none); false (and `s` untouched) unless it is one. Real-time safe.
inline bool decode(const std::uint8_t* in, std::size_t size, StatsPacket& s) noexcept {
  using namespace detail;
  const std::uint8_t version = header_version(in, size, PacketKind::stats);
  if (!version) return false;
  s.version = version;
  s.flags = get_le<std::uint16_t>(in, 6);
  s.seq = get_le<std::uint64_t>(in, 8);
  s.t_mono_ns = get_le<std::uint64_t>(in, 16);
  s.t_unix_ns = get_le<std::uint64_t>(in, 24);
  s.rate_hz = get_le<std::uint32_t>(in, 32);
  s.interval_ms = get_le<std::uint32_t>(in, 36);
  s.cycles = get_le<std::uint64_t>(in, 40);
  s.overruns = get_le<std::uint64_t>(in, 48);
  s.lost_input_frames = get_le<std::uint64_t>(in, 56);
  s.invalid_cycles = get_le<std::uint64_t>(in, 64);
  s.compute_p50_ns = get_le<std::uint32_t>(in, 72);
  s.compute_p99_ns = get_le<std::uint32_t>(in, 76);
  s.compute_max_ns = get_le<std::uint32_t>(in, 80);
  s.jitter_p99_ns = get_le<std::uint32_t>(in, 84);
  s.jitter_max_ns = get_le<std::uint32_t>(in, 88);
  s.device_id = in[92];
  s.backend = in[93];
  s.model_hash = get_le<std::uint64_t>(in, 96);
  std::memcpy(s.model_name.data(), in + 104, 64);
  for (int k = 0; k < jitter_buckets; ++k) s.jitter_histogram[k] = get_le<std::uint32_t>(in, 168 + 4 * std::size_t(k));
  const bool bus = version >= 3;
  s.bus_state = bus ? BusState(in[232]) : BusState::none;
  std::uint64_t* const fields[] = {
      &s.bus_error_frames, &s.bus_warnings,     &s.bus_passives,         &s.bus_offs,
      &s.bus_restarts,     &s.rx_queue_dropped, &s.controller_overflows, &s.bus_fault_cycles};
  for (std::size_t k = 0; k < 8; ++k) *fields[k] = bus ? get_le<std::uint64_t>(in, 240 + 8 * k) : 0;
  return true;
}

}  // namespace parakin::stream
