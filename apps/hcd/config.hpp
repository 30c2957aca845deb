// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// hcd's configuration: a YAML file (`--config FILE`) whose every key is also a flag
/// (`--KEY VALUE` or `--KEY=VALUE`, underscores as dashes); flags override the file, and a
/// repeated list flag (--dest, --sim-fault, --sim-button) replaces the file's list. Every
/// error is a ConfigError whose message is one line naming the key and the reason
/// ("cfg.yaml:4: rate: not a number (\"fast\")", "--backend: unknown backend \"can\" (sim,
/// socketcan, replay)"). Setup-time code (allocates, throws). Keys: docs/hcd.md.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/estimation/options.hpp"
#include "parakin/sim/device.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::hcd {

class ConfigError : public std::runtime_error {
 public:
  /// One line whatever the message quotes: its line breaks become spaces.
  explicit ConfigError(std::string message);
};

// --- canopen backend: the `canopen:` section of the YAML file (no flags; docs/canopen.md) ---
/// One model channel on a CANopen node: an object the node maps (`object`, `sub`, `bit` for
/// a digital input), or a place in a PDO (`pdo` 1..4 or `cob_id`, `byte`, `type`, `bit`).
struct CanOpenChannelConfig {
  int channel = -1;
  int object = 0, sub = 0;
  int pdo = 0;
  std::uint32_t cob_id = 0;
  int byte = -1;
  std::string type;  ///< u8 i8 u16 i16 u32 i32 bit; "": from the mapping (i16 for a byte place)
  int bit = -1;
  double scale = 1, offset = 0;  ///< counts = scale * value + offset
};
struct CanOpenNodeConfig {
  int id = 1;
  /// "cia401": analog input k on analog[k - 1], digital input k on switches[k - 1], the
  /// default mapping written at start with `configure`; "": `channels` only.
  std::string preset;
  std::vector<int> analog, switches;
  double scale = 1.0 / 16, offset = 2048;  ///< of the preset's analog inputs
  double switch_counts = 4095;             ///< a closed switch (preset)
  std::vector<CanOpenChannelConfig> channels;
};
struct CanOpenConfig {
  std::string nmt = "start";  ///< start | wait
  bool sync = true;           ///< SYNC producer at the loop rate; false: event-driven TPDOs
  bool configure = false;     ///< write heartbeat time, transmission types (and preset mappings) by SDO
  int heartbeat_ms = 100;     ///< producer time expected (and written with configure); 0: read 0x1017
  int event_timer_ms = 0;     ///< event mode with configure: the TPDOs' event timer
  int sdo_timeout_ms = 500;
  int start_timeout_ms = 5000;
  /// Empty: the RSI device on two CiA 401 nodes (node 1: analog 1-8 on ch18..25; node 2:
  /// analog 1 on ch26, digital inputs 1-5 on ch27..31).
  std::vector<CanOpenNodeConfig> nodes;
};
/// The nodes the canopen backend uses: `c.nodes`, or the RSI default when empty.
std::vector<CanOpenNodeConfig> canopen_nodes(const CanOpenConfig& c);
// --- end canopen ---

/// The estimation pipeline's default settings: the defaults of the keys that configure it.
inline const estimation::Settings& pipeline_defaults() {
  static const estimation::Settings s;
  return s;
}

struct Config {
  std::string backend = "sim";                       ///< sim | socketcan | canopen | replay
  std::string model = "rsi-nominal";                 ///< built-in model name
  std::string model_file;                            ///< model file (overrides `model`; SIGHUP reloads it)
  double rate = 1000;                                ///< Hz
  std::vector<std::string> dest{"127.0.0.1:45454"};  ///< HOST:PORT destinations
  int stream_version = stream::protocol_version;     ///< of the packets sent (2: no bus state, 1: no covariance)
  double duration = 0;                               ///< s; 0: until SIGTERM / SIGINT
  std::uint8_t device_id = 0;
  int filter_window = pipeline_defaults().filter_window;
  int invalid_limit = pipeline_defaults().hold_cycles;
  std::vector<double> mount{0, 0, 0, 0, 0, 0};  ///< world from F0: x y z (m) roll pitch yaw (rad)
  std::vector<double> rest_pose{
      pipeline_defaults().rest_pose.begin(),
      pipeline_defaults().rest_pose.end()};              ///< platform in F0 at rest: x y z (m) roll pitch yaw (rad)
  std::vector<int> button_channels{27, 28, 29, 30, 31};  ///< switches (Table D.1), bit order of the wire format
  double button_threshold = 2560;                        ///< counts: pressed above
  int deadman_button = pipeline_defaults().deadman_button;
  bool monitor = true;  ///< run the fault monitor (false: plain per-channel checks only)
  double noise_counts = pipeline_defaults().noise_counts;  ///< the device's sensor noise, counts (one sigma per sample)
  double false_alarm = pipeline_defaults().false_alarm;    ///< the monitor's per-sample false-alarm probability
  double edge_sigma = pipeline_defaults().edge_sigma_m;    ///< model error of a platform edge closure, m (one sigma)
  std::string uncertainty_layout = "in-use";               ///< layout judged for near-uncertainty: in-use | 111/110/011
  double near_uncertainty = pipeline_defaults().near_uncertainty;              ///< flag below this conditioning index
  double near_uncertainty_clear = pipeline_defaults().near_uncertainty_clear;  ///< clear above this index
  double mode_ambiguity =
      pipeline_defaults().mode_ambiguity_m;  ///< m: another assembly mode this near sets the ambiguous flag
  bool realtime = true;
  int priority = 80;
  bool spin = false;
  bool warm_up = true;  ///< LoopOptions::warm_up
  int cpu = -1;
  std::string control_socket;  ///< Unix socket path; "" = $XDG_RUNTIME_DIR/hcd.sock (or /tmp/hcd-UID.sock); "none": off
  std::uint64_t sim_seed = 1;
  std::string sim_trajectory = "smooth";  ///< smooth | rest | CSV file of waypoints (load_waypoints)
  double sim_noise = 0.7;                 ///< counts, one standard deviation
  std::vector<std::string> sim_fault;     ///< CH:KIND:SIZE:AT_S[:FOR_S] (parse_fault)
  std::vector<std::string> sim_button;    ///< BIT:AT_S[:FOR_S] (parse_button)
  std::string record;                     ///< record raw frames to this file
  std::string replay;                     ///< recording or counts-log CSV to replay
  double replay_rate = 0;                 ///< Hz; 0: the recorded rate
  std::string can_if = "can0";
  std::uint32_t can_base_id = 0x180;     ///< CAN ID of the first frame of a sample
  bool can_fd = false;                   ///< every channel in one CAN FD frame (needed for 4 kHz)
  CanOpenConfig canopen;                 ///< the canopen backend (interface: can_if)
  std::string replay_can = "socketcan";  ///< a candump log replayed through: socketcan | canopen (its section)

  // The ros2: section (YAML `ros2: {enable: true, ...}`, flags --ros2-*): docs/ros2.md.
  bool ros2_enable = false;
  int ros2_domain_id = 0;                                    ///< ROS_DOMAIN_ID
  std::string ros2_namespace = "hand_controller";            ///< topics /NS/pose, ...
  std::string ros2_world_frame = "world";                    ///< frame_id of pose, twist, /tf
  std::string ros2_handle_frame = "hand_controller_handle";  ///< child frame of /tf
  double ros2_rate = 0;                                      ///< Hz, pose, twist, joy; 0: every cycle (up to 2 kHz)
  double ros2_diagnostics_rate = 1;                          ///< Hz
  bool ros2_tf = false;                                      ///< publish /tf
};

/// What the command line asked for besides the configuration.
struct Invocation {
  Config config;
  bool print_config = false;
  bool help = false;
  bool version = false;
  std::string export_from, export_to;  ///< --export-csv RECORDING CSV
};

/// Parses argv (after argv[0]): `--config FILE` is read first wherever it appears, then
/// every flag in order. Validates the result. Throws ConfigError.
Invocation parse_command_line(const std::vector<std::string>& args);

/// Reads a YAML config file into `c` (only the keys it has). Throws ConfigError.
void load_config_file(const std::string& path, Config& c);
/// The same for the file's text; `path` names it in the errors.
void load_config_text(const std::string& text, const std::string& path, Config& c);

/// The configuration as YAML that load_config_file reads back to the same values.
std::string format_config(const Config& c);

/// Checks values that depend on each other (backend needs, rate range, ...). Throws ConfigError.
void validate(const Config& c);

/// A --sim-fault spec CH:KIND:SIZE:AT_S[:FOR_S] (KIND as sim::fault_kind_from_string; SIZE in
/// counts, counts per second for a drift, percent for a dropout). Throws std::invalid_argument.
sim::Fault parse_fault(const std::string& spec);
/// A --sim-button spec BIT:AT_S[:FOR_S]: button BIT pressed at AT_S, released FOR_S later
/// (never if absent). Throws std::invalid_argument.
std::vector<sim::ButtonEvent> parse_button(const std::string& spec);

/// `a` and `b` name one file: the same device and inode (a hard link, a symlink), or, where
/// one does not exist yet, the same canonical path.
bool same_file(const std::string& a, const std::string& b);

/// The flags' help text.
std::string config_help();

}  // namespace parakin::hcd
