// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// drivers/canopen: CiA 301 / CiA 401 on CAN as pure functions (no sockets, no clock: times
/// are passed in), so every message the CANopen backend sends or reads is testable without a
/// kernel (docs/canopen.md):
///   NMT        COB-ID 0x000, 2 bytes: command, node (0: all)
///   SYNC       COB-ID 0x080, no data
///   EMCY       COB-ID 0x080 + node, 8 bytes: u16 error code, u8 error register, 5 vendor bytes
///   TPDO1..4   COB-ID 0x180 / 0x280 / 0x380 / 0x480 + node (default), the mapped objects
///   SDO        client to server 0x600 + node, server to client 0x580 + node (expedited only)
///   heartbeat  COB-ID 0x700 + node, 1 byte: NMT state
/// All multi-byte values little-endian. Encoding and decoding are noexcept and
/// allocation-free; the mapping resolution (setup time) throws std::invalid_argument with one
/// line naming the node, the channel and the object.

#include <linux/can.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "parakin/device/frame.hpp"
#include "parakin/device/source.hpp"
#include "parakin/drivers/can_codec.hpp"

namespace parakin::drivers::canopen {

inline constexpr std::uint32_t cob_nmt = 0x000, cob_sync = 0x080, cob_emcy = 0x080, cob_sdo_reply = 0x580,
                               cob_sdo_request = 0x600, cob_heartbeat = 0x700;
/// Default COB-ID of TPDO `n` (1..4) of `node`: 0x180 + 0x100 (n - 1) + node.
constexpr std::uint32_t default_tpdo_cob_id(int n, int node) noexcept {
  return 0x180u + 0x100u * std::uint32_t(n - 1) + std::uint32_t(node);
}
/// TPDOs a node has here (CiA 301 pre-defined connection set).
inline constexpr int tpdo_count = 4;
/// Objects one TPDO maps at most (8 bytes of 8-bit objects).
inline constexpr int max_mapped = 8;
inline constexpr int max_nodes = 16;
/// Distinct TPDO COB-IDs the decoder follows.
inline constexpr int max_pdos = 32;

/// CiA 401 objects.
inline constexpr std::uint16_t object_digital_inputs = 0x6000;  ///< u8 groups of 8 inputs, sub 1..
inline constexpr std::uint16_t object_analog_inputs = 0x6401;   ///< i16 analog inputs, sub 1..

enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};

enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
  unknown = 0xFF,  ///< nothing heard, or a value CiA 301 does not define
};
const char* nmt_state_name(NmtState s) noexcept;

void encode_nmt(NmtCommand command, std::uint8_t node, canfd_frame& out) noexcept;
void encode_sync(canfd_frame& out) noexcept;
/// A heartbeat (or boot-up) message: ID 0x701..0x77F, one data byte, not remote.
bool decode_heartbeat(const canfd_frame& f, std::uint8_t& node, NmtState& state) noexcept;

struct Emcy {
  std::uint8_t node = 0;
  std::uint16_t code = 0;           ///< 0x0000: error reset (no error)
  std::uint8_t error_register = 0;  ///< object 0x1001
  std::array<std::uint8_t, 5> vendor{};
};
/// An emergency message: ID 0x081..0x0FF, 8 data bytes, not remote.
bool decode_emcy(const canfd_frame& f, Emcy& out) noexcept;
/// The error code's class in words (CiA 301 table 21: "voltage", "temperature", ...).
const char* emcy_class_name(std::uint16_t code) noexcept;

/// Expedited SDO requests of a client (hcd) to node `node`.
void encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, canfd_frame& out) noexcept;
/// `size`: 1..4 bytes of `value`, little-endian.
void encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size,
                         canfd_frame& out) noexcept;

struct SdoReply {
  enum class Kind : std::uint8_t {
    upload,     ///< expedited upload: `value`, `size` bytes (0: size not indicated, 4 taken)
    download,   ///< download confirmed
    abort,      ///< `abort_code`
    segmented,  ///< a segmented upload starts (`value`: its size): not supported here
    other,      ///< a command specifier this client never asks for
  };
  Kind kind = Kind::other;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;
  int size = 0;
  std::uint32_t abort_code = 0;
};
/// A reply of node `node`'s SDO server (ID 0x580 + node, 8 bytes); false for any other frame.
bool decode_sdo_reply(const canfd_frame& f, std::uint8_t node, SdoReply& out) noexcept;
/// The abort code's meaning (CiA 301 table 22), "unknown abort code" otherwise.
const char* sdo_abort_text(std::uint32_t code) noexcept;

/// How a mapped value is read from a PDO's bytes.
enum class ValueType : std::uint8_t { u8, i8, u16, i16, u32, i32, bit };
/// "u8", "i16", "bit", ... (parse_value_type reads them back; false for another word).
const char* value_type_name(ValueType t) noexcept;
bool parse_value_type(const std::string& name, ValueType& out) noexcept;
int value_bits(ValueType t) noexcept;

/// One entry of a TPDO's mapping (object 0x1A00 + n - 1, sub k): `object:sub`, `bits` long.
struct MappedObject {
  std::uint16_t object = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
};
/// A node's TPDO as read from (or written to) its object dictionary.
struct Tpdo {
  std::uint32_t cob_id = 0;  ///< 11-bit
  bool valid = false;        ///< bit 31 of 0x1800 + n - 1 sub 1 clear
  std::vector<MappedObject> mapped;
};
using TpdoMaps = std::array<Tpdo, tpdo_count>;
/// The 32-bit value of a mapping entry: object << 16 | sub << 8 | bits.
constexpr std::uint32_t mapping_value(const MappedObject& m) noexcept {
  return std::uint32_t(m.object) << 16 | std::uint32_t(m.sub) << 8 | m.bits;
}
constexpr MappedObject mapped_object(std::uint32_t value) noexcept {
  return {std::uint16_t(value >> 16), std::uint8_t(value >> 8), std::uint8_t(value)};
}
/// The CiA 401 default mapping of `node`: TPDO1 the digital inputs 0x6000 sub 1..
/// `digital_groups` (8 inputs each), TPDO2..4 the analog inputs 0x6401 sub 1..4, 5..8 and
/// 9..12 (as many as `analog_inputs`, at most 12), on the default COB-IDs.
TpdoMaps cia401_default_mapping(int node, int analog_inputs, int digital_groups);

/// A model channel as the configuration names it: either an object the node maps in a TPDO
/// (`object`, `sub`, and for a digital input its `bit`), or a place in a PDO (`cob_id` or
/// TPDO number `pdo`, `byte`, `type`, `bit`).
struct ChannelSpec {
  int channel = -1;          ///< A/D channel of the model, 0..31
  std::uint16_t object = 0;  ///< 0: the place is given by pdo / cob_id and byte
  std::uint8_t sub = 0;
  int pdo = 0;               ///< TPDO 1..4 of the node (its COB-ID as the node reports it)
  std::uint32_t cob_id = 0;  ///< or the COB-ID itself
  int byte = -1;             ///< byte offset in the PDO
  bool type_given = false;   ///< else: from the mapped object's length (16 bits: i16, 8: u8, 32: i32)
  ValueType type = ValueType::i16;
  int bit = -1;                  ///< a single bit (a switch on a digital input): type bit
  double scale = 1, offset = 0;  ///< counts = scale * value + offset
};

/// The CiA 401 preset's channels: analog input k (0x6401 sub k) on `analog[k - 1]`, digital
/// input k (0x6000 sub 1 + (k - 1) / 8, bit (k - 1) % 8) on `switches[k - 1]` (-1: not
/// used); analog counts = scale * value + offset, a closed switch `switch_counts`.
std::vector<ChannelSpec> cia401_channels(const std::vector<int>& analog, const std::vector<int>& switches, double scale,
                                         double offset, double switch_counts);

/// A channel's place, resolved against the node's mapping.
struct ChannelMap {
  int channel = -1;
  int node = 0;
  std::uint32_t cob_id = 0;
  int byte = 0;
  int bit = -1;
  ValueType type = ValueType::i16;
  double scale = 1, offset = 0;
};

/// Resolves `spec` of node `node` against that node's TPDO mapping. Throws
/// std::invalid_argument: "canopen: node 2: channel 26: object 0x6401 sub 5 is not in a
/// valid TPDO of the node (TPDO2 0x282: 0x6401/1 0x6401/2)".
ChannelMap resolve_channel(int node, const ChannelSpec& spec, const TpdoMaps& tpdos);

/// Raw value of `type` at `byte` (and `bit`) in `data`; `overflow` for the module's
/// out-of-range codes: i16 0x7FFF / 0x8000 (CiA 401 overflow / underflow), u16 0xFFFF, i32
/// 0x7FFFFFFF / 0x80000000, u32 0xFFFFFFFF. Real-time safe.
double decode_value(const std::uint8_t* data, int byte, int bit, ValueType type, bool& overflow) noexcept;

/// The inverse of decode_value (for tests and simulated nodes): `value`'s low bits at `byte`.
void encode_value(std::uint8_t* data, int byte, int bit, ValueType type, std::int64_t value) noexcept;

/// Something the log should say, pushed by the loop's thread and taken by a logging thread.
struct CanOpenEvent {
  enum class Kind : std::uint8_t {
    heartbeat_lost,  ///< `silent_ns` since the node's last heartbeat
    state,           ///< the node's heartbeat reports `state` (not operational, or operational again)
    emcy,            ///< `emcy`
    late_pdos,       ///< `count` TPDOs came after their sample was delivered (one event per second at most)
    bus_off,         ///< an error frame reports bus-off
    bus_on,          ///< ... a restart, error-active again, or a good frame after bus-off
    dropped,         ///< the kernel dropped `count` frames on a full socket queue (CanOpenSource)
  };
  Kind kind = Kind::state;
  std::uint8_t node = 0;
  NmtState state = NmtState::unknown;
  Emcy emcy;
  std::int64_t t_ns = 0;
  std::int64_t silent_ns = 0;
  std::int64_t heartbeat_ns = 0;
  std::uint64_t count = 0;
};
/// One log line ("canopen: node 2: no heartbeat for 152 ms (producer time 100 ms): its
/// channels are missing").
std::string format_event(const CanOpenEvent& e);

/// A fixed ring of events between one producer and one consumer thread: push() never blocks
/// or allocates; a full ring drops the event (counted).
class EventRing {
 public:
  bool push(const CanOpenEvent& e) noexcept;
  bool pop(CanOpenEvent& e) noexcept;
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t capacity = 64;
  std::array<CanOpenEvent, capacity> ring_{};
  std::atomic<std::size_t> head_{0}, tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

/// What the decoder follows: the resolved channels, and each node with its heartbeat
/// producer time (0: not supervised).
struct DecoderConfig {
  std::vector<ChannelMap> channels;
  struct Node {
    std::uint8_t id = 0;
    std::int64_t heartbeat_ns = 0;
  };
  std::vector<Node> nodes;
  /// SYNC mode: a sample is that SYNC's TPDOs, a channel whose TPDO did not come is stale.
  /// Event mode: a sample is taken whenever a TPDO came; a channel is ok while its TPDO is
  /// at most `max_age_ns` old.
  bool sync = true;
  std::int64_t max_age_ns = 2'000'000;
};

struct CanOpenCounters {
  device::SourceCounters source;
  std::uint64_t partial = 0;          ///< samples delivered with a TPDO missing (its channels stale)
  std::uint64_t malformed = 0;        ///< TPDOs shorter than their mapping (also in source.error_frames)
  std::uint64_t emcy = 0;             ///< emergency messages (error resets included)
  std::uint64_t heartbeat_lost = 0;   ///< times a node fell silent
  std::uint64_t not_operational = 0;  ///< heartbeats reporting a node stopped, pre-operational or booting
  std::uint64_t superseded = 0;       ///< TPDOs replaced by a newer one before their sample was taken
  std::uint64_t sync_sent = 0;
  /// The bus as its error frames report it (apply_error_frame, can_codec.hpp;
  /// rx_queue_dropped is the socket's, added by the source).
  device::BusCounters bus = bus_at_open;
};

/// Builds device::Frames from the TPDOs of several nodes and supervises the nodes by their
/// heartbeats: a node that is silent for 1.5 producer times, or reports a state other than
/// operational, has its channels missing (and an event) until it is operational again.
/// Real-time safe after construction.
class CanOpenDecoder {
 public:
  /// Throws std::invalid_argument (too many nodes or PDOs, a channel twice).
  CanOpenDecoder(const DecoderConfig& config, std::int64_t now_ns);

  /// Feeds one received frame (`t_ns`: its arrival, CLOCK_MONOTONIC).
  void push(const canfd_frame& f, bool fd, std::int64_t t_ns) noexcept;
  /// SYNC mode: a SYNC went out at `t_ns`; the TPDOs that follow are its sample.
  void begin_sample(std::int64_t t_ns) noexcept;
  /// Every TPDO has come since begin_sample() (or since the last sample in event mode).
  bool complete() const noexcept { return arrived_ == all_; }
  /// A TPDO has come since then.
  bool any() const noexcept { return arrived_ != 0; }
  /// Writes the sample into `out` and starts the next one. Real-time safe.
  void take(device::Frame& out) noexcept;
  /// Heartbeat timeouts due at `now_ns`.
  void supervise(std::int64_t now_ns) noexcept;
  /// The node `id` is operational and heard.
  bool node_ok(std::uint8_t id) const noexcept;
  /// Between a bus-off error frame and a restart or a good frame.
  bool bus_off() const noexcept { return counters_.bus.state == device::BusState::bus_off; }
  /// Nodes whose heartbeat reported a boot-up since the last call (bit per node index).
  std::uint32_t take_booted() noexcept;
  const CanOpenCounters& counters() const noexcept { return counters_; }
  EventRing& events() noexcept { return events_; }
  void count_sync() noexcept { ++counters_.sync_sent; }

 private:
  struct Pdo {
    std::uint32_t cob_id = 0;
    int node_index = 0;
    int min_len = 0;
    std::array<std::uint8_t, 8> data{};
    std::int64_t t_ns = 0;
    bool seen = false;
  };
  struct NodeState {
    std::uint8_t id = 0;
    std::int64_t heartbeat_ns = 0;
    std::int64_t last_heartbeat = 0;
    NmtState state = NmtState::unknown;
    bool silent = false;
  };
  struct Channel {
    ChannelMap map;
    int pdo = 0;
    double value = 0;
    device::ChannelStatus status = device::ChannelStatus::missing;
  };

  void heartbeat(std::uint8_t node, NmtState state, std::int64_t t_ns) noexcept;
  int node_index(std::uint8_t id) const noexcept;

  bool sync_;
  std::int64_t max_age_ns_;
  std::array<Pdo, max_pdos> pdos_{};
  int pdo_count_ = 0;
  std::array<NodeState, max_nodes> nodes_{};
  int node_count_ = 0;
  std::array<Channel, device::max_channels> channels_{};
  int channel_count_ = 0;
  std::uint64_t all_ = 0, arrived_ = 0;
  std::int64_t sample_t_ = 0;
  std::uint64_t seq_ = 0;
  std::uint64_t late_ = 0, late_reported_ = 0;
  std::int64_t late_event_t_ = 0;
  std::uint32_t booted_ = 0;
  bool open_ = false;  ///< SYNC mode: between begin_sample() and take()
  CanOpenCounters counters_;
  EventRing events_;
};

}  // namespace parakin::drivers::canopen
