// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/canopen: CiA 401 analog-input modules on a CANopen bus as a device::Source
/// (docs/canopen.md; messages and the decoder: canopen_codec.hpp). hcd is the NMT master and,
/// with `sync`, the SYNC producer.
///
/// Start-up (the constructor: allocates, blocks, throws std::runtime_error with one line
/// naming the node, the object and the SDO abort code): for each node, the identity
/// (0x1018 sub 1..4) by SDO; with `configure`, NMT enter pre-operational and by SDO the
/// heartbeat producer time (0x1017) and the CiA 401 default mapping where a node asks for it;
/// then the node's TPDOs (0x1800..0x1803 sub 1, 0x1A00..0x1A03) are read and every channel
/// resolved against them; with `configure`, the transmission type (sub 2: 1, every SYNC; 255,
/// event-driven) and event timer (sub 5) of the TPDOs that carry a channel. Then NMT start
/// (or, with NmtMode::wait, nothing) and a wait until every supervised node's heartbeat says
/// operational.
///
/// read() (noexcept, allocation-free, blocks at most until its deadline: real-time safe;
/// Pacing::loop): with `sync`, sends a SYNC at the start of the cycle and waits for that
/// SYNC's TPDOs (a TPDO that does not come by the deadline leaves its channels stale);
/// without, takes the TPDOs the nodes sent on their own (event-driven). A node silent for 1.5
/// heartbeat times, or reporting a state other than operational, has its channels missing at
/// once; a node reporting boot-up is sent NMT start again (NmtMode::start). The source's
/// logging thread writes one line for each of these, for the node's return, for an EMCY, for
/// bus-off and its end, and for frames the kernel dropped.

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "parakin/device/source.hpp"
#include "parakin/drivers/can_socket.hpp"
#include "parakin/drivers/canopen_codec.hpp"

namespace parakin::drivers {

/// One node (module) on the bus and the model channels it carries.
struct CanOpenNode {
  std::uint8_t id = 1;                         ///< the node id, 1..127
  std::vector<canopen::ChannelSpec> channels;  ///< the model channels it carries (none: only supervised)
  /// With CanOpenOptions::configure, write the CiA 401 default mapping (cia401_default_mapping)
  /// of this many analog inputs (0x6401, at most 12) and digital input groups (0x6000, 8
  /// inputs each, at most 8) first (0, 0: leave the node's mapping as it is).
  ///@{
  int default_analog_inputs = 0, default_digital_groups = 0;
  ///@}
};

/// A node with the CiA 401 preset (canopen::cia401_channels): analog input k (1-based,
/// 0x6401 sub k) on model channel `analog[k - 1]`, digital input k on `switches[k - 1]` (-1:
/// not used); analog counts = scale * value + offset, a closed switch reads `switch_counts`,
/// an open one 0. Its configuration writes the default mapping of `analog.size()` analog
/// inputs and `(switches.size() + 7) / 8` digital groups. Setup time (allocates).
CanOpenNode cia401_node(std::uint8_t id, const std::vector<int>& analog, const std::vector<int>& switches,
                        double scale = 1, double offset = 0, double switch_counts = 4095);

/// Who brings the nodes to NMT operational.
enum class NmtMode : std::uint8_t {
  start,  ///< send NMT start to each node (and again to a node that reports boot-up)
  wait,   ///< wait for the nodes to be operational (another master starts them; every node needs a heartbeat)
};

/// The canopen backend's configuration (hcd's `can_if` and `canopen:` section, docs/canopen.md).
struct CanOpenOptions {
  std::string interface = "can0";             ///< the SocketCAN network interface, e.g. "can0", "vcan0"
  std::vector<CanOpenNode> nodes;             ///< at least one, each id once, at most canopen::max_nodes
  NmtMode nmt = NmtMode::start;               ///< who starts the nodes
  bool sync = true;                           ///< SYNC producer: one SYNC per read(); false: event-driven TPDOs
  std::int64_t sample_period_ns = 1'000'000;  ///< the loop's period, ns (for max_age_ns's default)
  /// Event mode: a TPDO's channels stay ok this long after it came, ns (0: 2 sample periods,
  /// or 2 event timers when longer). Unused with `sync`.
  std::int64_t max_age_ns = 0;
  bool configure = false;  ///< write the settings below and the preset mappings by SDO at start
  /// The nodes' heartbeat producer time (0x1017 sub 0), ms: written with `configure`, else
  /// expected; 0: each node's 0x1017 is read (a node whose 0x1017 is 0 is not supervised, and
  /// NmtMode::wait refuses it).
  int heartbeat_ms = 100;
  /// Event mode with `configure`: the TPDOs' event timer (0x1800.. sub 5), ms (0: leave it).
  /// Also lengthens max_age_ns's default.
  int event_timer_ms = 0;
  int sdo_timeout_ms = 500;     ///< how long one SDO transfer waits for the node's reply, ms
  int start_timeout_ms = 5000;  ///< for every supervised node to report operational after NMT start, ms
  /// One line per call (the identity, the loop's events); empty: standard error. Called by
  /// the constructor's thread, then by the source's logging thread, never by both at once.
  std::function<void(const std::string&)> log;
};

/// The decoder's configuration for `options` without a bus (a candump log): every node's
/// channels resolved against the CiA 401 default mapping (12 analog inputs, 64 digital) on
/// the default COB-IDs, heartbeat_ms as each node's producer time (0: not supervised),
/// max_age_ns or else 2 sample periods (event_timer_ms is not considered). Throws
/// std::invalid_argument (resolve_channel's line). Setup time.
canopen::DecoderConfig offline_decoder_config(const CanOpenOptions& options);

/// The nodes of CanOpenOptions as one Source (see the file comment). Owns the socket, the
/// decoder and the logging thread; not copyable. Besides that thread, one thread (the loop)
/// calls it.
class CanOpenSource final : public device::Source {
 public:
  /// Opens the socket on options.interface, configures and starts the nodes (the file
  /// comment) and starts the logging thread. Blocks for the SDO transfers (sdo_timeout_ms
  /// each at most) and at most start_timeout_ms for the nodes to be operational. Throws
  /// std::runtime_error with one line: no node, a node id not 1..127 or given twice, an SDO
  /// abort or timeout, a channel that does not resolve, NmtMode::wait with a node without
  /// heartbeat, the nodes not operational in time, the interface missing or down.
  explicit CanOpenSource(const CanOpenOptions& options);
  /// Stops the logging thread after it has written the events still queued.
  ~CanOpenSource() override;
  CanOpenSource(const CanOpenSource&) = delete;
  CanOpenSource& operator=(const CanOpenSource&) = delete;

  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }
  /// `failed` while the bus is off (until a restart or a good frame) or the interface is
  /// down (until a frame arrives again); `timeout` when no TPDO of the sample came by the
  /// deadline. Also supervises the heartbeats and sends NMT start to a node that rebooted
  /// (NmtMode::start).
  device::ReadStatus read(std::int64_t deadline_ns, device::Frame& out) noexcept override;
  /// The decoder's: frames (samples delivered), late (SYNC mode: TPDOs outside their
  /// sample), error_frames (malformed TPDOs included), bus_off, foreign; lost and
  /// out_of_order stay 0. Real-time safe.
  device::SourceCounters counters() const noexcept override { return decoder_->counters().source; }
  /// The bus's state from its error frames, their counters and the socket's drops.
  device::BusCounters bus() const noexcept override { return socket_.bus(decoder_->counters().bus); }
  /// "canopen " and the interface.
  const char* name() const noexcept override { return name_.c_str(); }

  /// The decoder's counters (their `bus` without the socket's drops), updated by read():
  /// the loop's thread. Real-time safe.
  const canopen::CanOpenCounters& canopen_counters() const noexcept { return decoder_->counters(); }
  /// The resolved channel places, node by node in the configuration's order, for logs and tests.
  const std::vector<canopen::ChannelMap>& channels() const noexcept { return channels_; }
  /// Frames the kernel dropped on a full socket queue (SO_RXQ_OVFL), since opening. Any thread.
  std::uint64_t socket_dropped() const noexcept { return socket_.dropped(); }

 private:
  /// Setup time: one SDO transfer with node `node`, its reply or a thrown one-line error.
  canopen::SdoReply sdo(std::uint8_t node, const canfd_frame& request, const std::string& what);
  std::uint32_t upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, const std::string& what);
  /// The value of an upload's reply `r`, or a thrown one-line error naming the abort code.
  std::uint32_t checked_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, const std::string& what,
                               const canopen::SdoReply& r);
  void download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size,
                const std::string& what);
  /// Reads TPDO1..4's COB-IDs and mappings of `node`.
  canopen::TpdoMaps read_mapping(std::uint8_t node);
  void write_mapping(std::uint8_t node, const canopen::TpdoMaps& maps);
  void wait_operational(std::int64_t until_ns);
  /// Feeds what has arrived to the decoder; false on a socket error.
  bool drain() noexcept;
  void log_events();

  CanOpenOptions options_;
  std::string name_;
  CanSocket socket_;
  std::vector<canopen::ChannelMap> channels_;
  std::vector<std::uint8_t> node_ids_;
  std::unique_ptr<canopen::CanOpenDecoder> decoder_;
  bool down_ = false;
  std::uint64_t logged_dropped_ = 0;  ///< the logging thread's
  std::atomic<bool> stop_logging_{false};
  std::thread logger_;
};

}  // namespace parakin::drivers
