// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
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
/// allocation-free (real-time safe); the mapping resolution (setup time) throws
/// std::invalid_argument with one line naming the node, the channel and the object.
/// CanOpenDecoder turns the TPDOs into device::Frames and supervises the nodes; EventRing
/// carries what the log should say from the loop's thread to a logging thread.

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

/// CiA 301 COB-IDs (11-bit, pre-defined connection set): NMT 0x000; SYNC 0x080; EMCY
/// 0x080 + node; SDO server to client (the reply) 0x580 + node, client to server (the
/// request) 0x600 + node; heartbeat 0x700 + node.
///@{
inline constexpr std::uint32_t cob_nmt = 0x000, cob_sync = 0x080, cob_emcy = 0x080, cob_sdo_reply = 0x580,
                               cob_sdo_request = 0x600, cob_heartbeat = 0x700;
///@}
/// Default COB-ID of TPDO `n` (1..4) of `node` (1..127): 0x180 + 0x100 (n - 1) + node.
constexpr std::uint32_t default_tpdo_cob_id(int n, int node) noexcept {
  return 0x180u + 0x100u * std::uint32_t(n - 1) + std::uint32_t(node);
}
/// TPDOs a node has here: TPDO1..4 (0x1800..0x1803, 0x1A00..0x1A03; CiA 301 pre-defined
/// connection set).
inline constexpr int tpdo_count = 4;
/// Objects one TPDO maps at most (8 bytes of 8-bit objects); a longer mapping is read up to here.
inline constexpr int max_mapped = 8;
/// Nodes one decoder follows at most.
inline constexpr int max_nodes = 16;
/// Distinct TPDO COB-IDs the decoder follows.
inline constexpr int max_pdos = 32;

inline constexpr std::uint16_t object_digital_inputs = 0x6000;  ///< CiA 401 digital inputs: u8, 8 inputs, sub 1..
inline constexpr std::uint16_t object_analog_inputs = 0x6401;   ///< CiA 401 analog inputs: i16, sub 1..

/// NMT command specifiers (CiA 301): byte 0 of an NMT message.
enum class NmtCommand : std::uint8_t {
  start = 0x01,                  ///< start remote node: to operational
  stop = 0x02,                   ///< stop remote node: to stopped
  enter_pre_operational = 0x80,  ///< to pre-operational
  reset_node = 0x81,             ///< reset the application and communication (boot-up follows)
  reset_communication = 0x82,    ///< reset the communication (boot-up follows)
};

/// A node's NMT state as its heartbeat reports it (CiA 301; bit 7, node guarding's toggle
/// bit, masked).
enum class NmtState : std::uint8_t {
  boot_up = 0x00,          ///< the boot-up message: the node (re)started and is pre-operational
  stopped = 0x04,          ///< no PDO, no SDO
  operational = 0x05,      ///< PDOs sent
  pre_operational = 0x7F,  ///< SDO, no PDO
  unknown = 0xFF,          ///< nothing heard, or a value CiA 301 does not define
};
/// "boot-up", "stopped", "operational", "pre-operational"; "unknown" otherwise.
const char* nmt_state_name(NmtState s) noexcept;

/// An NMT `command` to `node` (0: all nodes) into `out`: COB-ID 0x000, 2 bytes.
void encode_nmt(NmtCommand command, std::uint8_t node, canfd_frame& out) noexcept;
/// A SYNC into `out`: COB-ID 0x080, no data (no counter).
void encode_sync(canfd_frame& out) noexcept;
/// A heartbeat (or boot-up) message: ID 0x701..0x77F, one data byte, not remote; then its
/// `node` and `state` (a value CiA 301 does not define: unknown). False for any other frame.
bool decode_heartbeat(const canfd_frame& f, std::uint8_t& node, NmtState& state) noexcept;

/// An emergency message (CiA 301 EMCY) as decode_emcy() reads it.
struct Emcy {
  std::uint8_t node = 0;                 ///< the sender's node id (COB-ID - 0x080)
  std::uint16_t code = 0;                ///< error code (CiA 301 table 21); 0x0000: error reset (no error)
  std::uint8_t error_register = 0;       ///< object 0x1001
  std::array<std::uint8_t, 5> vendor{};  ///< bytes 3..7: the manufacturer-specific error field
};
/// An emergency message: ID 0x081..0x0FF, 8 data bytes, not remote. False for any other frame.
bool decode_emcy(const canfd_frame& f, Emcy& out) noexcept;
/// The error code's class in words from its top hex digit (CiA 301 table 21: "error reset"
/// for 0x0000, "generic", "current", "voltage", "temperature", ..., "additional functions"
/// for 0xF000..0xFFFF), "device specific" for 0xA000..0xEFFF.
const char* emcy_class_name(std::uint16_t code) noexcept;

/// Expedited SDO upload request (read) of a client (hcd) to node `node`: object `index` sub
/// `sub`, COB-ID 0x600 + node, 8 bytes, command 0x40.
void encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, canfd_frame& out) noexcept;
/// Expedited SDO download request (write), size indicated: `size`: 1..4 bytes of `value`,
/// little-endian (another size: 4).
void encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size,
                         canfd_frame& out) noexcept;

/// A node's SDO server reply as decode_sdo_reply() reads it.
struct SdoReply {
  /// What the server answered (its command specifier, byte 0 bits 5..7).
  enum class Kind : std::uint8_t {
    upload,     ///< expedited upload: `value`, `size` bytes (0: size not indicated, 4 taken)
    download,   ///< download confirmed
    abort,      ///< `abort_code`
    segmented,  ///< a segmented upload starts (`value`: its size): not supported here
    other,      ///< a command specifier this client never asks for
  };
  Kind kind = Kind::other;       ///< what the reply is
  std::uint16_t index = 0;       ///< the object index it is about (bytes 1..2)
  std::uint8_t sub = 0;          ///< the sub-index it is about (byte 3)
  std::uint32_t value = 0;       ///< upload: the value read; segmented: the size announced (0: none)
  int size = 0;                  ///< upload: the value's bytes, 1..4 (0: not indicated)
  std::uint32_t abort_code = 0;  ///< abort: the SDO abort code (CiA 301 table 22, sdo_abort_text())
};
/// A reply of node `node`'s SDO server (ID 0x580 + node, 8 bytes); false for any other frame.
bool decode_sdo_reply(const canfd_frame& f, std::uint8_t node, SdoReply& out) noexcept;
/// The abort code's meaning (CiA 301 table 22), "unknown abort code" otherwise.
const char* sdo_abort_text(std::uint32_t code) noexcept;

/// How a mapped value is read from a PDO's bytes: an unsigned or signed integer of 8, 16 or
/// 32 bits, or one bit of a byte.
enum class ValueType : std::uint8_t { u8, i8, u16, i16, u32, i32, bit };
/// "u8", "i16", "bit", ... (parse_value_type reads them back; false for another word).
const char* value_type_name(ValueType t) noexcept;
/// The ValueType value_type_name() calls `name` into `out`; false (`out` untouched) for another word.
bool parse_value_type(const std::string& name, ValueType& out) noexcept;
/// A value's length, bits: 8, 16 or 32; 1 for ValueType::bit.
int value_bits(ValueType t) noexcept;

/// One entry of a TPDO's mapping (object 0x1A00 + n - 1, sub k): `object:sub`, `bits` long.
struct MappedObject {
  std::uint16_t object = 0;  ///< the mapped object's index, e.g. 0x6401
  std::uint8_t sub = 0;      ///< its sub-index
  std::uint8_t bits = 0;     ///< its length in the PDO, bits
};
/// A node's TPDO as read from (or written to) its object dictionary.
struct Tpdo {
  std::uint32_t cob_id = 0;          ///< 11-bit, from 0x1800 + n - 1 sub 1 (0: the node has no such TPDO)
  bool valid = false;                ///< bit 31 of 0x1800 + n - 1 sub 1 clear (read: bit 29 too), and a mapping
  std::vector<MappedObject> mapped;  ///< 0x1A00 + n - 1 sub 1.., in PDO order, at most max_mapped
};
/// TPDO1..4 of one node (TPDO n at n - 1).
using TpdoMaps = std::array<Tpdo, tpdo_count>;
/// The 32-bit value of a mapping entry: object << 16 | sub << 8 | bits.
constexpr std::uint32_t mapping_value(const MappedObject& m) noexcept {
  return std::uint32_t(m.object) << 16 | std::uint32_t(m.sub) << 8 | m.bits;
}
/// The mapping entry of a 32-bit value (mapping_value()'s inverse).
constexpr MappedObject mapped_object(std::uint32_t value) noexcept {
  return {std::uint16_t(value >> 16), std::uint8_t(value >> 8), std::uint8_t(value)};
}
/// The CiA 401 default mapping of `node`: TPDO1 the digital inputs 0x6000 sub 1..
/// `digital_groups` (8 inputs each, at most max_mapped), TPDO2..4 the analog inputs 0x6401
/// sub 1..4, 5..8 and 9..12 (as many as `analog_inputs`, at most 12), on the default
/// COB-IDs; a TPDO is valid when it maps something. Setup time (allocates).
TpdoMaps cia401_default_mapping(int node, int analog_inputs, int digital_groups);

/// A model channel as the configuration names it: either an object the node maps in a TPDO
/// (`object`, `sub`, and for a digital input its `bit`), or a place in a PDO (`cob_id` or
/// TPDO number `pdo`, `byte`, `type`, `bit`).
struct ChannelSpec {
  int channel = -1;                 ///< A/D channel of the model, 0..31
  std::uint16_t object = 0;         ///< 0: the place is given by pdo / cob_id and byte
  std::uint8_t sub = 0;             ///< the object's sub-index (with `object`)
  int pdo = 0;                      ///< TPDO 1..4 of the node (its COB-ID as the node reports it); 0: `cob_id`
  std::uint32_t cob_id = 0;         ///< or the COB-ID itself (11-bit)
  int byte = -1;                    ///< byte offset in the PDO, 0..7 (without `object`)
  bool type_given = false;          ///< else: from the mapped object's length (16 bits: i16, 8: u8, 32: i32)
  ValueType type = ValueType::i16;  ///< without `object`, or with type_given: how the value is read
  int bit = -1;                     ///< a single bit 0..7 (a switch on a digital input): type bit; -1: none
  /// counts = scale * value + offset
  ///@{
  double scale = 1, offset = 0;
  ///@}
};

/// The CiA 401 preset's channels: analog input k (0x6401 sub k) on `analog[k - 1]`, digital
/// input k (0x6000 sub 1 + (k - 1) / 8, bit (k - 1) % 8) on `switches[k - 1]` (-1: not
/// used); analog counts = scale * value + offset, a closed switch `switch_counts`, an open
/// one 0. Setup time (allocates).
std::vector<ChannelSpec> cia401_channels(const std::vector<int>& analog, const std::vector<int>& switches, double scale,
                                         double offset, double switch_counts);

/// A channel's place, resolved against the node's mapping: what the decoder reads.
struct ChannelMap {
  int channel = -1;                 ///< A/D channel of the model, 0..31
  int node = 0;                     ///< the node id whose TPDO carries it
  std::uint32_t cob_id = 0;         ///< that TPDO's COB-ID (11-bit)
  int byte = 0;                     ///< the value's first byte in the PDO, 0..7
  int bit = -1;                     ///< type bit: the bit 0..7 of that byte; else -1
  ValueType type = ValueType::i16;  ///< how the value is read
  /// counts = scale * value + offset
  ///@{
  double scale = 1, offset = 0;
  ///@}
};

/// Resolves `spec` of node `node` against that node's TPDO mapping. Throws
/// std::invalid_argument: "canopen: node 2: channel 26: object 0x6401 sub 5 is not in a
/// valid TPDO of the node (TPDO2 0x282: 0x6401/1 0x6401/2)"; likewise for a channel not
/// 0..31, a bit not 0..7, a pdo not 1..4, no COB-ID, a byte not 0..7, an object starting
/// inside a byte or mapped with another length than `type`'s, a value beyond byte 7.
/// Setup time.
ChannelMap resolve_channel(int node, const ChannelSpec& spec, const TpdoMaps& tpdos);

/// Raw value of `type` at `byte` (and `bit`) in `data`; `overflow` for the module's
/// out-of-range codes: i16 0x7FFF / 0x8000 (CiA 401 overflow / underflow), u16 0xFFFF, i32
/// 0x7FFFFFFF / 0x80000000, u32 0xFFFFFFFF (never for u8, i8, bit). Real-time safe.
double decode_value(const std::uint8_t* data, int byte, int bit, ValueType type, bool& overflow) noexcept;

/// The inverse of decode_value (for tests and simulated nodes): `value`'s low bits at `byte`
/// (type bit: only that bit changes).
void encode_value(std::uint8_t* data, int byte, int bit, ValueType type, std::int64_t value) noexcept;

/// Something the log should say, pushed by the loop's thread and taken by a logging thread.
struct CanOpenEvent {
  /// What happened, and the fields that say more.
  enum class Kind : std::uint8_t {
    heartbeat_lost,  ///< `silent_ns` since the node's last heartbeat
    state,           ///< the node's heartbeat reports `state` (not operational, or operational again)
    emcy,            ///< `emcy`
    late_pdos,       ///< `count` TPDOs came outside their SYNC's sample (one event per second at most)
    bus_off,         ///< an error frame reports bus-off
    bus_on,          ///< ... a restart, error-active again, or a good frame after bus-off
    dropped,         ///< the kernel dropped `count` frames on a full socket queue (CanOpenSource)
  };
  Kind kind = Kind::state;             ///< what happened
  std::uint8_t node = 0;               ///< the node id (heartbeat_lost, state, emcy); 0: the bus
  NmtState state = NmtState::unknown;  ///< state: the state reported
  Emcy emcy;                           ///< emcy: the message
  std::int64_t t_ns = 0;               ///< when, ns (CLOCK_MONOTONIC; 0 for dropped)
  std::int64_t silent_ns = 0;          ///< heartbeat_lost: time since the last heartbeat, ns
  std::int64_t heartbeat_ns = 0;       ///< heartbeat_lost: the node's producer time, ns
  std::uint64_t count = 0;             ///< late_pdos, dropped: how many since the last such event
};
/// One log line ("canopen: node 2: no heartbeat for 152 ms (producer time 100 ms): its
/// channels are missing"). Allocates: the logging thread's.
std::string format_event(const CanOpenEvent& e);

/// A fixed ring of 64 events between one producer and one consumer thread: push() never
/// blocks or allocates; a full ring drops the event (counted).
class EventRing {
 public:
  /// The producer: appends `e`; false when the ring is full (counted in dropped()). Real-time safe.
  bool push(const CanOpenEvent& e) noexcept;
  /// The consumer: the oldest event into `e`; false when there is none.
  bool pop(CanOpenEvent& e) noexcept;
  /// Events push() dropped on a full ring, since construction. Any thread.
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
  std::vector<ChannelMap> channels;  ///< at least one, each A/D channel once, each of a node in `nodes`
  /// A node and its heartbeat producer time.
  struct Node {
    std::uint8_t id = 0;            ///< node id, 1..127
    std::int64_t heartbeat_ns = 0;  ///< producer time, ns (0: not supervised, taken to be operational)
  };
  std::vector<Node> nodes;  ///< each id once, at most max_nodes
  /// SYNC mode: a sample is that SYNC's TPDOs, a channel whose TPDO did not come is stale.
  /// Event mode: a sample is taken whenever a TPDO came; a channel is ok while its TPDO is
  /// at most `max_age_ns` old.
  bool sync = true;
  std::int64_t max_age_ns = 2'000'000;  ///< event mode: how long a TPDO's channels stay ok, ns
};

/// What the decoder has counted since construction. `source` is what
/// device::Source::counters() reports: frames (samples taken), late (SYNC mode: TPDOs
/// received outside their sample), error_frames (malformed TPDOs included), bus_off,
/// foreign (frames of no configured node or TPDO).
struct CanOpenCounters {
  device::SourceCounters source;  ///< the Source's counters (above)
  /// Samples taken with a TPDO that did not come for them: SYNC mode, its channels stale;
  /// event mode, any sample in which not every TPDO was new (their channels ok by age).
  std::uint64_t partial = 0;
  std::uint64_t malformed = 0;        ///< TPDOs shorter than their channels need, CAN FD or over 8 bytes
  std::uint64_t emcy = 0;             ///< emergency messages (error resets included)
  std::uint64_t heartbeat_lost = 0;   ///< times a node fell silent
  std::uint64_t not_operational = 0;  ///< changes of a node's reported state to one other than operational
  std::uint64_t superseded = 0;       ///< TPDOs replaced by a newer one before their sample was taken
  std::uint64_t sync_sent = 0;        ///< SYNCs sent (count_sync())
  /// The bus as its error frames report it (apply_error_frame, can_codec.hpp;
  /// rx_queue_dropped is the socket's, added by the source).
  device::BusCounters bus = bus_at_open;
};

/// Builds device::Frames from the TPDOs of several nodes and supervises the nodes by their
/// heartbeats: a node that is silent for 1.5 producer times, or reports a state other than
/// operational, has its channels missing (and an event) until it is operational again.
/// Real-time safe after construction. Not thread-safe: one thread (the loop) calls it;
/// another thread may pop events().
class CanOpenDecoder {
 public:
  /// Throws std::invalid_argument (no channel, too many nodes or PDOs, a node id not 1..127
  /// or given twice, a channel twice, not 0..31 or of a node not configured, a COB-ID for
  /// two nodes). `now_ns`: the supervision's start (CLOCK_MONOTONIC).
  CanOpenDecoder(const DecoderConfig& config, std::int64_t now_ns);

  /// Feeds one received frame (`fd`: it came as a CAN FD frame; `t_ns`: its arrival,
  /// CLOCK_MONOTONIC): an error frame, a heartbeat, an EMCY or a TPDO; anything else is
  /// counted foreign.
  void push(const canfd_frame& f, bool fd, std::int64_t t_ns) noexcept;
  /// SYNC mode: a SYNC went out at `t_ns`; the TPDOs that follow are its sample.
  void begin_sample(std::int64_t t_ns) noexcept;
  /// Every TPDO has come since begin_sample() (or since the last sample in event mode).
  bool complete() const noexcept { return arrived_ == all_; }
  /// A TPDO has come since then.
  bool any() const noexcept { return arrived_ != 0; }
  /// Writes the sample into `out` and starts the next one: `seq` from 0, `t_mono_ns` the
  /// SYNC's time (event mode: the newest TPDO's arrival); a channel whose TPDO came is ok or
  /// out_of_range, else it keeps its value (ok becomes stale); missing (0) while its node is
  /// not ok, and before its first TPDO. Real-time safe.
  void take(device::Frame& out) noexcept;
  /// Heartbeat timeouts due at `now_ns`: a supervised node silent for more than 1.5 producer
  /// times is marked silent (counted, one event).
  void supervise(std::int64_t now_ns) noexcept;
  /// The node `id` is operational and heard.
  bool node_ok(std::uint8_t id) const noexcept;
  /// Between a bus-off error frame and a restart or a good frame.
  bool bus_off() const noexcept { return counters_.bus.state == device::BusState::bus_off; }
  /// Nodes whose heartbeat reported a boot-up since the last call (bit i: DecoderConfig's
  /// nodes[i]).
  std::uint32_t take_booted() noexcept;
  /// The counters since construction.
  const CanOpenCounters& counters() const noexcept { return counters_; }
  /// The events for the log: this decoder pushes, one other thread may pop.
  EventRing& events() noexcept { return events_; }
  /// Counts a SYNC sent in sync_sent (the source, when the kernel took it).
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
