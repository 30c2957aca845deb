// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// drivers/canopen: CiA 401 analog-input modules on a CANopen bus as a device::Source
/// (docs/canopen.md; messages and the decoder: canopen_codec.hpp). hcd is the NMT master.
///
/// Start-up (the constructor: allocates, blocks, throws std::runtime_error with one line
/// naming the node, the object and the SDO abort code): for each node, the identity
/// (0x1018) by SDO; with `configure`, NMT pre-operational and by SDO the heartbeat producer
/// time (0x1017), the CiA 401 default mapping where a node asks for it, and the transmission
/// type (SYNC or event) of the TPDOs in use; then the node's TPDO mapping (0x1800.., 0x1A00..)
/// is read and every channel resolved against it; then NMT start (or, with NmtMode::wait, a
/// wait for the nodes to be operational), until every supervised node's heartbeat says
/// operational.
///
/// read() (noexcept, allocation-free, blocks at most until its deadline: real-time safe):
/// with `sync`, sends a SYNC at the start of the cycle and waits for that SYNC's TPDOs (a
/// TPDO that does not come by the deadline leaves its channels stale); without, takes the
/// TPDOs the nodes sent on their own (event-driven). A node silent for 1.5 heartbeat times,
/// or reporting a state other than operational, has its channels missing at once; a
/// logging thread writes one line for that, for an EMCY, and for the node's return.
/// Pacing::loop.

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

struct CanOpenNode {
  std::uint8_t id = 1;
  std::vector<canopen::ChannelSpec> channels;
  /// With CanOpenOptions::configure, write the CiA 401 default mapping of this many analog
  /// inputs and digital input groups first (0, 0: leave the node's mapping as it is).
  int default_analog_inputs = 0, default_digital_groups = 0;
};

/// A node with the CiA 401 preset: analog input k (1-based) on `analog[k - 1]`, digital
/// input k on `switches[k - 1]` (-1: not used); analog counts = scale * value + offset, a
/// closed switch reads `switch_counts`. Its configuration writes the default mapping.
CanOpenNode cia401_node(std::uint8_t id, const std::vector<int>& analog, const std::vector<int>& switches,
                        double scale = 1, double offset = 0, double switch_counts = 4095);

enum class NmtMode : std::uint8_t {
  start,  ///< send NMT start to each node
  wait,   ///< wait for the nodes to be operational (another master starts them)
};

struct CanOpenOptions {
  std::string interface = "can0";
  std::vector<CanOpenNode> nodes;
  NmtMode nmt = NmtMode::start;
  bool sync = true;                           ///< SYNC producer at the loop rate; false: event-driven TPDOs
  std::int64_t sample_period_ns = 1'000'000;  ///< the loop's period
  /// Event mode: a TPDO's channels stay ok this long after it came (0: 2 sample periods,
  /// or 2 event timers when longer).
  std::int64_t max_age_ns = 0;
  bool configure = false;  ///< write the settings below by SDO at start
  int heartbeat_ms = 100;  ///< producer time written (configure) or expected; 0: read 0x1017
  int event_timer_ms = 0;  ///< event mode with configure: the TPDOs' event timer (0: leave)
  int sdo_timeout_ms = 500;
  int start_timeout_ms = 5000;  ///< for every node to report operational
  /// One line per call (identity, events); default: standard error.
  std::function<void(const std::string&)> log;
};

/// The decoder's configuration for `options` without a bus (a candump log): every node's
/// channels resolved against the CiA 401 default mapping (12 analog inputs, 64 digital),
/// heartbeat_ms as each node's producer time. Throws std::invalid_argument.
canopen::DecoderConfig offline_decoder_config(const CanOpenOptions& options);

class CanOpenSource final : public device::Source {
 public:
  explicit CanOpenSource(const CanOpenOptions& options);
  ~CanOpenSource() override;
  CanOpenSource(const CanOpenSource&) = delete;
  CanOpenSource& operator=(const CanOpenSource&) = delete;

  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }
  /// `failed` while the bus is off or the interface is down.
  device::ReadStatus read(std::int64_t deadline_ns, device::Frame& out) noexcept override;
  device::SourceCounters counters() const noexcept override { return decoder_->counters().source; }
  /// The bus's state from its error frames, their counters and the socket's drops.
  device::BusCounters bus() const noexcept override { return socket_.bus(decoder_->counters().bus); }
  const char* name() const noexcept override { return name_.c_str(); }

  const canopen::CanOpenCounters& canopen_counters() const noexcept { return decoder_->counters(); }
  /// The resolved channel places, for logs and tests.
  const std::vector<canopen::ChannelMap>& channels() const noexcept { return channels_; }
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
