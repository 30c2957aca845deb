// SPDX-License-Identifier: BSD-3-Clause
#include "config.hpp"

#include <yaml-cpp/yaml.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <sstream>

#include "numbers.hpp"
#include "parakin/estimation/options.hpp"
#include "parakin/io/atomic_file.hpp"
#include "parakin/io/yaml_document.hpp"
#include "parakin/model/model.hpp"
#include "parakin/stream/packet.hpp"
#include "udp.hpp"
#ifdef PARAKIN_HAVE_CANOPEN
#include "parakin/drivers/canopen_codec.hpp"
#endif

namespace parakin::hcd {
namespace {

using Reason = std::invalid_argument;
using cli::parse_integer;
using cli::parse_real;
using cli::show_number;

constexpr std::size_t max_config_file_bytes = std::size_t(1) << 20;
/// The YAML section `ros2:` holds the keys named ros2_* (flags --ros2-*).
constexpr const char* section_ros2 = "ros2";

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

bool to_bool(const std::string& s) {
  if (s == "true" || s == "yes" || s == "on" || s == "1") return true;
  if (s == "false" || s == "no" || s == "off" || s == "0") return false;
  throw Reason("not true or false (\"" + s + "\")");
}

struct Key {
  const char* name;
  const char* help;
  bool list;
  std::function<void(Config&, const std::string&)> set;  ///< throws Reason; a list key appends
  std::function<std::vector<std::string>(const Config&)> get;
  std::function<void(Config&)> clear;
};

template <class T>
Key scalar(const char* name, const char* help, T Config::*field, std::function<T(const std::string&)> parse,
           std::function<std::string(const T&)> show) {
  return {name,
          help,
          false,
          [=](Config& c, const std::string& v) { c.*field = parse(v); },
          [=](const Config& c) { return std::vector<std::string>{show(c.*field)}; },
          nullptr};
}

Key text(const char* name, const char* help, std::string Config::*field) {
  return scalar<std::string>(
      name, help, field, [](const std::string& v) { return v; }, [](const std::string& v) { return v; });
}

Key real(const char* name, const char* help, double Config::*field, double lo, double hi) {
  return scalar<double>(
      name, help, field, [=](const std::string& v) { return parse_real(v, lo, hi); }, show_number);
}

Key integer(const char* name, const char* help, int Config::*field, int lo, int hi) {
  return scalar<int>(
      name, help, field, [=](const std::string& v) { return int(parse_integer(v, lo, hi)); },
      [](const int& v) { return std::to_string(v); });
}

/// A key of estimation::Settings, in the range the library checks.
Key real(const char* name, const char* help, double Config::*field, const estimation::Range& r) {
  return real(name, help, field, r.lo, r.hi);
}
Key integer(const char* name, const char* help, int Config::*field, const estimation::Range& r) {
  return integer(name, help, field, int(r.lo), int(r.hi));
}

Key boolean(const char* name, const char* help, bool Config::*field) {
  return scalar<bool>(name, help, field, to_bool, [](const bool& b) { return std::string(b ? "true" : "false"); });
}

/// x,y,z (m),roll,pitch,yaw (rad): six numbers.
Key pose(const char* name, const char* help, std::vector<double> Config::*field) {
  return scalar<std::vector<double>>(
      name, help, field,
      [](const std::string& v) {
        const std::vector<std::string> parts = split(v, ',');
        if (parts.size() != 6) throw Reason("needs 6 numbers x,y,z,roll,pitch,yaw (\"" + v + "\")");
        std::vector<double> m;
        for (const std::string& p : parts) m.push_back(parse_real(p, -1e6, 1e6));
        return m;
      },
      [](const std::vector<double>& m) {
        std::string s;
        for (double x : m) s += (s.empty() ? "" : ",") + show_number(x);
        return s;
      });
}

/// The five switch channels, -1 for one not wired.
Key button_channels(const char* name, const char* help, std::vector<int> Config::*field) {
  return scalar<std::vector<int>>(
      name, help, field,
      [](const std::string& v) {
        const std::vector<std::string> parts = split(v, ',');
        if (parts.size() != device::ButtonMap::count)
          throw Reason("needs 5 channels: trigger in, trigger out, thumb right, thumb left, grip (\"" + v + "\")");
        std::vector<int> channels;
        for (const std::string& p : parts) {
          channels.push_back(int(parse_integer(p, -1, device::max_channels - 1)));
          if (channels.back() >= 0 && std::count(channels.begin(), channels.end(), channels.back()) > 1)
            throw Reason("channel " + p + " given twice");
        }
        return channels;
      },
      [](const std::vector<int>& channels) {
        std::string s;
        for (int ch : channels) s += (s.empty() ? "" : ",") + std::to_string(ch);
        return s;
      });
}

/// A ROS name (a namespace or a frame id): letters, digits, underscores and inner slashes,
/// not starting with a digit; leading and trailing slashes are dropped.
Key ros_name(const char* name, const char* help, std::string Config::*field) {
  return scalar<std::string>(
      name, help, field,
      [](const std::string& v) {
        const std::size_t first = v.find_first_not_of('/'), last = v.find_last_not_of('/');
        const std::string n = first == std::string::npos ? "" : v.substr(first, last - first + 1);
        const bool chars_ok = std::all_of(n.begin(), n.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '/';
        });
        if (n.empty() || std::isdigit(static_cast<unsigned char>(n[0])) || !chars_ok ||
            n.find("//") != std::string::npos)
          throw Reason("not a ROS name: letters, digits, _ and /, not starting with a digit (\"" + v + "\")");
        return n;
      },
      [](const std::string& v) { return v; });
}

Key list(const char* name, const char* help, std::vector<std::string> Config::*field,
         std::function<void(const std::string&)> check) {
  return {name,
          help,
          true,
          [=](Config& c, const std::string& v) {
            check(v);
            (c.*field).push_back(v);
          },
          [=](const Config& c) { return c.*field; },
          [=](Config& c) { (c.*field).clear(); }};
}

const std::vector<Key>& keys() {
  static const std::vector<Key> k = {
      scalar<std::string>(
          "backend", "sim | socketcan | canopen | replay", &Config::backend,
          [](const std::string& v) {
            if (v != "sim" && v != "socketcan" && v != "canopen" && v != "replay")
              throw Reason("unknown backend \"" + v + "\" (sim, socketcan, canopen, replay)");
            return v;
          },
          [](const std::string& v) { return v; }),
      text("model",
           "model by name: built in (rsi-nominal) or shipped in models/ (rsi-thesis-complete, ...); other devices: "
           "model_file",
           &Config::model),
      text("model_file", "model file (overrides model; SIGHUP reloads it)", &Config::model_file),
      real("rate", "loop rate, Hz", &Config::rate, 1, 10000),
      list("dest", "HOST:PORT to send to (repeatable; unicast or multicast)", &Config::dest,
           [](const std::string& v) { UdpSender::resolve(v); }),
      integer("stream_version",
              "protocol version of the packets sent: 3; 2 for clients without the bus state, 1 without the covariance",
              &Config::stream_version, stream::oldest_protocol_version, stream::protocol_version),
      real("duration", "stop after S seconds (0: run until SIGTERM/SIGINT)", &Config::duration, 0, 1e9),
      scalar<std::uint8_t>(
          "device_id", "device id in every packet, 0..255", &Config::device_id,
          [](const std::string& v) { return std::uint8_t(parse_integer(v, 0, 255)); },
          [](const std::uint8_t& v) { return std::to_string(v); }),
      integer("filter_window", "moving-average window, samples (thesis D.3)", &Config::filter_window,
              estimation::range::filter_window),
      integer("invalid_limit", "consecutive invalid cycles before the valid bit clears", &Config::invalid_limit,
              estimation::range::hold_cycles),
      pose("mount", "world from F0: x,y,z (m),roll,pitch,yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)", &Config::mount),
      pose("rest_pose", "platform in F0 at rest (tare, start-up mode choice): x,y,z (m),roll,pitch,yaw (rad)",
           &Config::rest_pose),
      button_channels("button_channels",
                      "A/D channels of trigger in, trigger out, thumb right, thumb left, grip (-1: not wired)",
                      &Config::button_channels),
      real("button_threshold", "a switch reads pressed above this many counts", &Config::button_threshold, 0, 65535),
      integer("deadman_button", "button bit (0..4) whose release freezes the pose; -1 none", &Config::deadman_button,
              estimation::range::deadman_button),
      boolean("monitor", "run the fault monitor (false: plain per-channel checks only)", &Config::monitor),
      real("noise_counts", "the device's sensor noise, counts (one sigma per sample)", &Config::noise_counts,
           estimation::range::noise_counts),
      real("false_alarm", "the monitor's per-sample false-alarm probability", &Config::false_alarm,
           estimation::range::false_alarm),
      real("edge_sigma", "model error of a platform edge closure, m (one sigma)", &Config::edge_sigma,
           estimation::range::edge_sigma_m),
      scalar<std::string>(
          "uncertainty_layout", "layout judged for near-uncertainty: in-use | 111/110/011", &Config::uncertainty_layout,
          [](const std::string& v) {
            Sensed layout;
            if (v != "in-use" && !parse_sensed_pattern(v, layout))
              throw Reason("not in-use or three groups of three 0/1 like 111/110/011 (\"" + v + "\")");
            return v;
          },
          [](const std::string& v) { return v; }),
      real("near_uncertainty", "near-uncertainty flag below this conditioning index", &Config::near_uncertainty,
           estimation::range::near_uncertainty),
      real("near_uncertainty_clear", "and cleared above this index (hysteresis)", &Config::near_uncertainty_clear,
           estimation::range::near_uncertainty),
      real("mode_ambiguity", "another assembly mode this near (m) sets the ambiguous flag", &Config::mode_ambiguity,
           estimation::range::mode_ambiguity_m),
      boolean("realtime", "try SCHED_FIFO, mlockall and the CPU affinity", &Config::realtime),
      integer("priority", "SCHED_FIFO priority 1..99", &Config::priority, 1, 99),
      integer("cpu", "CPU to pin the loop thread to (-1: none)", &Config::cpu, -1, 1023),
      boolean("spin", "busy-wait to each deadline instead of sleeping (a core for hcd alone)", &Config::spin),
      boolean("warm_up", "run the cycle on a copy of its state before each read (a shorter read-to-send)",
              &Config::warm_up),
      text("control_socket", "Unix socket for hcdctl (\"\": default path, \"none\": off)", &Config::control_socket),
      scalar<std::uint64_t>(
          "sim_seed", "simulator seed", &Config::sim_seed,
          [](const std::string& v) { return std::uint64_t(parse_integer(v, 0, INT64_MAX)); },
          [](const std::uint64_t& v) { return std::to_string(v); }),
      text("sim_trajectory",
           "smooth (random, seeded) | rest (held still) | FILE (CSV t_s,x,y,z,roll,pitch,yaw from rest_pose, m, rad)",
           &Config::sim_trajectory),
      real("sim_noise", "simulated sensor noise, counts (one sigma)", &Config::sim_noise, 0, 1000),
      list("sim_fault", "CH:KIND:SIZE:AT_S[:FOR_S] injected fault (repeatable)", &Config::sim_fault,
           [](const std::string& v) { parse_fault(v); }),
      list("sim_button", "BIT:AT_S[:FOR_S] scripted button press (repeatable)", &Config::sim_button,
           [](const std::string& v) { parse_button(v); }),
      text("record", "record raw frames to FILE", &Config::record),
      text("replay", "recording or counts-log CSV to replay", &Config::replay),
      real("replay_rate", "replay rate, Hz (0: the recorded rate)", &Config::replay_rate, 0, 10000),
      text("can_if", "CAN interface of the socketcan and canopen backends", &Config::can_if),
      scalar<std::uint32_t>(
          "can_base_id", "CAN ID of a sample's first frame (0x... or decimal)", &Config::can_base_id,
          [](const std::string& v) {
            char* end = nullptr;
            const unsigned long id = std::strtoul(v.c_str(), &end, 0);
            if (v.empty() || *end != '\0' || id > 0x1FFFFFFFul)
              throw Reason("not a CAN ID 0..0x1FFFFFFF (\"" + v + "\")");
            return std::uint32_t(id);
          },
          [](const std::uint32_t& v) {
            char b[16];
            std::snprintf(b, sizeof b, "0x%x", v);
            return std::string(b);
          }),
      boolean("can_fd", "every channel in one CAN FD frame (4 kHz needs it)", &Config::can_fd),
      scalar<std::string>(
          "replay_can", "decoder of a replayed candump -l log: socketcan (can_base_id, can_fd) | canopen",
          &Config::replay_can,
          [](const std::string& v) {
            if (v != "socketcan" && v != "canopen") throw Reason("not socketcan or canopen (\"" + v + "\")");
            return v;
          },
          [](const std::string& v) { return v; }),
      // The ros2: section (docs/ros2.md).
      boolean("ros2_enable", "publish ROS 2 topics over DDS (docs/ros2.md)", &Config::ros2_enable),
      integer("ros2_domain_id", "DDS domain, as ROS_DOMAIN_ID: 0..232", &Config::ros2_domain_id, 0, 232),
      ros_name("ros2_namespace", "topic namespace: /NS/pose, /NS/twist, ...", &Config::ros2_namespace),
      ros_name("ros2_world_frame", "frame_id of the pose and twist: the stream's world frame",
               &Config::ros2_world_frame),
      ros_name("ros2_handle_frame", "child frame of /tf: the handle", &Config::ros2_handle_frame),
      real("ros2_rate", "pose, twist and joy rate, Hz (0: every cycle, up to 2 kHz)", &Config::ros2_rate, 0, 10000),
      real("ros2_diagnostics_rate", "/diagnostics rate, Hz", &Config::ros2_diagnostics_rate, 0.1, 100),
      boolean("ros2_tf", "also publish the handle frame on /tf", &Config::ros2_tf),
  };
  return k;
}

const Key* find_key(const std::string& name) {
  for (const Key& k : keys())
    if (name == k.name) return &k;
  return nullptr;
}

std::string yaml_line(const YAML::Node& n) { return std::to_string(n.Mark().line + 1); }

}  // namespace

namespace {

/// Runs `parse` on one field of a spec; its error names the field and quotes the spec.
template <class Parse>
auto field(const char* name, const std::string& spec, Parse parse) {
  try {
    return parse();
  } catch (const Reason& e) {
    throw Reason(std::string(name) + " " + e.what() + " in \"" + spec + "\"");
  }
}

}  // namespace

// --- canopen backend: the `canopen:` section ---
namespace {

/// Reads the `canopen:` map; every error names the file, the line and the key path.
class CanOpenSection {
 public:
  explicit CanOpenSection(const std::string& path) : path_(path) {}

  void read(const YAML::Node& n, CanOpenConfig& c) {
    map(n, "canopen",
        {"nmt", "sync", "configure", "heartbeat_ms", "event_timer_ms", "sdo_timeout_ms", "start_timeout_ms", "nodes"});
    if (n["nmt"]) {
      c.nmt = scalar(n["nmt"], "canopen: nmt");
      if (c.nmt != "start" && c.nmt != "wait") fail(n["nmt"], "canopen: nmt", "not start or wait (\"" + c.nmt + "\")");
    }
    if (n["sync"]) c.sync = boolean(n["sync"], "canopen: sync");
    if (n["configure"]) c.configure = boolean(n["configure"], "canopen: configure");
    if (n["heartbeat_ms"]) c.heartbeat_ms = int(integer(n["heartbeat_ms"], "canopen: heartbeat_ms", 0, 65535));
    if (n["event_timer_ms"]) c.event_timer_ms = int(integer(n["event_timer_ms"], "canopen: event_timer_ms", 0, 65535));
    if (n["sdo_timeout_ms"]) c.sdo_timeout_ms = int(integer(n["sdo_timeout_ms"], "canopen: sdo_timeout_ms", 1, 60000));
    if (n["start_timeout_ms"])
      c.start_timeout_ms = int(integer(n["start_timeout_ms"], "canopen: start_timeout_ms", 1, 600000));
    c.nodes.clear();
    if (const YAML::Node nodes = n["nodes"]) {
      if (!nodes.IsSequence()) fail(nodes, "canopen: nodes", "must be a list of nodes");
      for (std::size_t i = 0; i < nodes.size(); ++i)
        c.nodes.push_back(node(nodes[i], "canopen: nodes[" + std::to_string(i) + "]"));
    }
  }

 private:
  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& reason) const {
    throw ConfigError(path_ + ":" + yaml_line(n) + ": " + key + ": " + reason);
  }
  void map(const YAML::Node& n, const std::string& key, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail(n, key, "must be a map");
    for (const auto& e : n) {
      const std::string name = e.first.as<std::string>();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return name == a; }))
        fail(e.first, key + ": " + name, "unknown key");
    }
  }
  std::string scalar(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "must be a value");
    return n.Scalar();
  }
  long long integer(const YAML::Node& n, const std::string& key, long long lo, long long hi) const {
    const std::string v = scalar(n, key);
    char* end = nullptr;
    errno = 0;
    const long long x = std::strtoll(v.c_str(), &end, 0);  // 0x... or decimal
    if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi)
      fail(n, key, "not an integer " + std::to_string(lo) + ".." + std::to_string(hi) + " (\"" + v + "\")");
    return x;
  }
  double real(const YAML::Node& n, const std::string& key) const {
    try {
      return parse_real(scalar(n, key), -1e9, 1e9);
    } catch (const Reason& e) {
      fail(n, key, e.what());
    }
  }
  bool boolean(const YAML::Node& n, const std::string& key) const {
    try {
      return to_bool(scalar(n, key));
    } catch (const Reason& e) {
      fail(n, key, e.what());
    }
  }
  std::vector<int> channels(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(n, key, "must be a list of A/D channels (-1: input not used)");
    std::vector<int> v;
    for (const YAML::Node& item : n) v.push_back(int(integer(item, key, -1, device::max_channels - 1)));
    return v;
  }
  CanOpenNodeConfig node(const YAML::Node& n, const std::string& key) const {
    map(n, key, {"id", "preset", "analog", "switches", "scale", "offset", "switch_counts", "channels"});
    CanOpenNodeConfig c;
    if (!n["id"]) fail(n, key, "needs an id (the node id 1..127)");
    c.id = int(integer(n["id"], key + ": id", 1, 127));
    if (n["preset"]) {
      c.preset = scalar(n["preset"], key + ": preset");
      if (c.preset != "cia401") fail(n["preset"], key + ": preset", "unknown preset \"" + c.preset + "\" (cia401)");
    }
    if (n["analog"]) c.analog = channels(n["analog"], key + ": analog");
    if (n["switches"]) c.switches = channels(n["switches"], key + ": switches");
    if (c.analog.size() > 12) fail(n["analog"], key + ": analog", "CiA 401's default mapping has 12 analog inputs");
    if (c.switches.size() > 64) fail(n["switches"], key + ": switches", "at most 64 digital inputs");
    if (c.preset.empty() && (n["analog"] || n["switches"]))
      fail(n, key, "analog and switches need preset: cia401 (else list channels)");
    if (n["scale"]) c.scale = real(n["scale"], key + ": scale");
    if (n["offset"]) c.offset = real(n["offset"], key + ": offset");
    if (n["switch_counts"]) c.switch_counts = real(n["switch_counts"], key + ": switch_counts");
    if (const YAML::Node list = n["channels"]) {
      if (!list.IsSequence()) fail(list, key + ": channels", "must be a list");
      for (std::size_t i = 0; i < list.size(); ++i)
        c.channels.push_back(channel(list[i], key + ": channels[" + std::to_string(i) + "]"));
    }
    if (c.preset.empty() && c.channels.empty())
      fail(n, key, "no channel (give preset: cia401 with analog/switches, or channels)");
    return c;
  }
  CanOpenChannelConfig channel(const YAML::Node& n, const std::string& key) const {
    map(n, key, {"channel", "object", "sub", "pdo", "cob_id", "byte", "type", "bit", "scale", "offset"});
    CanOpenChannelConfig c;
    if (!n["channel"]) fail(n, key, "needs channel (the model's A/D channel 0..31)");
    c.channel = int(integer(n["channel"], key + ": channel", 0, device::max_channels - 1));
    if (n["object"]) c.object = int(integer(n["object"], key + ": object", 0x1000, 0xFFFF));
    if (n["sub"]) c.sub = int(integer(n["sub"], key + ": sub", 0, 255));
    if (n["pdo"]) c.pdo = int(integer(n["pdo"], key + ": pdo", 1, 4));
    if (n["cob_id"]) c.cob_id = std::uint32_t(integer(n["cob_id"], key + ": cob_id", 1, 0x7FF));
    if (n["byte"]) c.byte = int(integer(n["byte"], key + ": byte", 0, 7));
    if (n["bit"]) c.bit = int(integer(n["bit"], key + ": bit", 0, 7));
    if (n["type"]) {
      c.type = scalar(n["type"], key + ": type");
#ifdef PARAKIN_HAVE_CANOPEN
      drivers::canopen::ValueType t;
      if (!drivers::canopen::parse_value_type(c.type, t))
        fail(n["type"], key + ": type", "not u8 i8 u16 i16 u32 i32 bit");
#endif
    }
    if (n["scale"]) c.scale = real(n["scale"], key + ": scale");
    if (n["offset"]) c.offset = real(n["offset"], key + ": offset");
    const bool by_object = c.object != 0, by_place = c.pdo != 0 || c.cob_id != 0;
    if (by_object == by_place) fail(n, key, "give either object (and sub) or pdo / cob_id with byte");
    if (by_object && !n["sub"]) fail(n, key, "object without sub");
    if (by_place && c.byte < 0) fail(n, key, "pdo / cob_id without byte");
    if (c.pdo != 0 && c.cob_id != 0) fail(n, key, "pdo and cob_id both given");
    return c;
  }

  std::string path_;
};

void emit_canopen(YAML::Emitter& out, const CanOpenConfig& c) {
  out << YAML::Key << "canopen" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "nmt" << YAML::Value << c.nmt;
  out << YAML::Key << "sync" << YAML::Value << (c.sync ? "true" : "false");
  out << YAML::Key << "configure" << YAML::Value << (c.configure ? "true" : "false");
  out << YAML::Key << "heartbeat_ms" << YAML::Value << c.heartbeat_ms;
  out << YAML::Key << "event_timer_ms" << YAML::Value << c.event_timer_ms;
  out << YAML::Key << "sdo_timeout_ms" << YAML::Value << c.sdo_timeout_ms;
  out << YAML::Key << "start_timeout_ms" << YAML::Value << c.start_timeout_ms;
  out << YAML::Key << "nodes" << YAML::Value << YAML::BeginSeq;
  for (const CanOpenNodeConfig& n : c.nodes) {
    out << YAML::BeginMap << YAML::Key << "id" << YAML::Value << n.id;
    if (!n.preset.empty()) {
      out << YAML::Key << "preset" << YAML::Value << n.preset;
      out << YAML::Key << "analog" << YAML::Value << YAML::Flow << n.analog;
      out << YAML::Key << "switches" << YAML::Value << YAML::Flow << n.switches;
      out << YAML::Key << "scale" << YAML::Value << show_number(n.scale);
      out << YAML::Key << "offset" << YAML::Value << show_number(n.offset);
      out << YAML::Key << "switch_counts" << YAML::Value << show_number(n.switch_counts);
    }
    if (!n.channels.empty()) {
      out << YAML::Key << "channels" << YAML::Value << YAML::BeginSeq;
      for (const CanOpenChannelConfig& ch : n.channels) {
        char hex[16];
        out << YAML::Flow << YAML::BeginMap << YAML::Key << "channel" << YAML::Value << ch.channel;
        if (ch.object != 0) {
          std::snprintf(hex, sizeof hex, "0x%04x", ch.object);
          out << YAML::Key << "object" << YAML::Value << hex << YAML::Key << "sub" << YAML::Value << ch.sub;
        }
        if (ch.pdo != 0) out << YAML::Key << "pdo" << YAML::Value << ch.pdo;
        if (ch.cob_id != 0) {
          std::snprintf(hex, sizeof hex, "0x%03x", ch.cob_id);
          out << YAML::Key << "cob_id" << YAML::Value << hex;
        }
        if (ch.byte >= 0) out << YAML::Key << "byte" << YAML::Value << ch.byte;
        if (!ch.type.empty()) out << YAML::Key << "type" << YAML::Value << ch.type;
        if (ch.bit >= 0) out << YAML::Key << "bit" << YAML::Value << ch.bit;
        out << YAML::Key << "scale" << YAML::Value << show_number(ch.scale);
        out << YAML::Key << "offset" << YAML::Value << show_number(ch.offset) << YAML::EndMap;
      }
      out << YAML::EndSeq;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
}

}  // namespace

std::vector<CanOpenNodeConfig> canopen_nodes(const CanOpenConfig& c) {
  if (!c.nodes.empty()) return c.nodes;
  CanOpenNodeConfig pots, rest;
  pots.id = 1;
  pots.preset = rest.preset = "cia401";
  pots.analog = {18, 19, 20, 21, 22, 23, 24, 25};
  rest.id = 2;
  rest.analog = {26};
  rest.switches = {27, 28, 29, 30, 31};
  return {pots, rest};
}
// --- end canopen ---

sim::Fault parse_fault(const std::string& spec) {
  const std::vector<std::string> p = split(spec, ':');
  if (p.size() != 4 && p.size() != 5) throw Reason("not CH:KIND:SIZE:AT_S[:FOR_S] (\"" + spec + "\")");
  sim::Fault f;
  f.channel = field("CH", spec, [&] { return int(parse_integer(p[0], 0, 31)); });
  if (!sim::fault_kind_from_string(p[1], f.kind))
    throw Reason("unknown fault kind \"" + p[1] + "\" (stuck, bias, drift, gain, noise, open, wiper, dropout)");
  f.size = field("SIZE", spec, [&] {
    return f.kind == sim::FaultKind::dropout ? parse_real(p[2], 0, 100) : parse_real(p[2], -1e6, 1e6);
  });
  f.at_s = field("AT_S", spec, [&] { return parse_real(p[3], 0, 1e9); });
  if (p.size() == 5) f.for_s = field("FOR_S", spec, [&] { return parse_real(p[4], 0, 1e9); });
  return f;
}

std::vector<sim::ButtonEvent> parse_button(const std::string& spec) {
  const std::vector<std::string> p = split(spec, ':');
  if (p.size() != 2 && p.size() != 3) throw Reason("not BIT:AT_S[:FOR_S] (\"" + spec + "\")");
  const int bit = field("BIT", spec, [&] { return int(parse_integer(p[0], 0, 4)); });
  const double at = field("AT_S", spec, [&] { return parse_real(p[1], 0, 1e9); });
  std::vector<sim::ButtonEvent> e{{bit, at, true}};
  if (p.size() == 3) e.push_back({bit, at + field("FOR_S", spec, [&] { return parse_real(p[2], 0, 1e9); }), false});
  return e;
}

namespace {

std::string on_one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

/// yaml-cpp's error as a ConfigError naming the file and line.
ConfigError yaml_error(const std::string& path, const YAML::Exception& e) {
  return ConfigError(path + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) + ": " + e.msg);
}

}  // namespace

ConfigError::ConfigError(std::string message) : std::runtime_error(on_one_line(std::move(message))) {}

void load_config_file(const std::string& path, Config& c) {
  std::string text;
  try {
    text = read_regular_file(path, max_config_file_bytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError(path + ": cannot read the config file: " + e.what());
  }
  load_config_text(text, path, c);
}

void load_config_text(const std::string& text, const std::string& path, Config& c) {
  YAML::Node root;
  try {
    io::check_single_yaml_document(text, "one configuration per file");
    root = YAML::Load(text);
  } catch (const io::YamlDocumentError& e) {
    throw ConfigError(path + ":" + std::to_string(e.line()) + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw yaml_error(path, e);
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) throw ConfigError(path + ":" + yaml_line(root) + ": the config must be a map of key: value");
  std::vector<std::string> seen;
  // The top level, and the keys of a section (`ros2:` holds the ros2_* keys).
  std::function<void(const YAML::Node&, const std::string&)> read_map = [&](const YAML::Node& map,
                                                                            const std::string& section) {
    for (const auto& entry : map) {
      const std::string name =
          section.empty() ? entry.first.as<std::string>() : section + "_" + entry.first.as<std::string>();
      const std::string where = path + ":" + yaml_line(entry.first) + ": " + (section.empty() ? "" : section + ": ") +
                                entry.first.as<std::string>() + ": ";
      if (section.empty() && name == "canopen") {  // the canopen backend's structured section
        if (std::find(seen.begin(), seen.end(), name) != seen.end()) throw ConfigError(where + "duplicate key");
        seen.push_back(name);
        CanOpenSection(path).read(entry.second, c.canopen);
        continue;
      }
      if (section.empty() && name == section_ros2) {
        if (std::find(seen.begin(), seen.end(), name) != seen.end()) throw ConfigError(where + "duplicate key");
        seen.push_back(name);
        if (!entry.second.IsMap() && !entry.second.IsNull())
          throw ConfigError(where + "must be a map of key: value (docs/ros2.md)");
        read_map(entry.second, name);
        continue;
      }
      const Key* key = find_key(name);
      const std::string section_prefix = std::string(section_ros2) + "_";
      if (section.empty() && key && name.rfind(section_prefix, 0) == 0)
        throw ConfigError(where + "unknown key (under " + section_ros2 + ": it is " +
                          name.substr(section_prefix.size()) + ")");
      if (!key) throw ConfigError(where + "unknown key");
      if (std::find(seen.begin(), seen.end(), name) != seen.end()) throw ConfigError(where + "duplicate key");
      seen.push_back(name);
      const YAML::Node& v = entry.second;
      try {
        if (key->list) {
          key->clear(c);
          if (v.IsSequence()) {
            for (const YAML::Node& item : v) {
              if (!item.IsScalar()) throw Reason("list items must be plain values");
              key->set(c, item.Scalar());
            }
          } else if (v.IsScalar()) {
            key->set(c, v.Scalar());
          } else if (!v.IsNull()) {
            throw Reason("must be a value or a list of values");
          }
        } else if (v.IsScalar()) {
          key->set(c, v.Scalar());
        } else if (v.IsSequence()) {
          std::string joined;
          for (const YAML::Node& item : v) {
            if (!item.IsScalar()) throw Reason("list items must be plain values");
            joined += (joined.empty() ? "" : ",") + item.Scalar();
          }
          key->set(c, joined);
        } else if (v.IsMap()) {
          throw Reason("expected a value or a list of values, got a map");
        } else {
          throw Reason("missing value");
        }
      } catch (const Reason& e) {
        throw ConfigError(where + e.what());
      }
    }
  };
  try {
    read_map(root, "");
  } catch (const YAML::BadConversion& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) +
                      ": a map or list where a key or value belongs (yaml-cpp: bad conversion)");
  } catch (const YAML::Exception& e) {
    throw yaml_error(path, e);
  }
}

std::string format_config(const Config& c) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  const std::string section_prefix = std::string(section_ros2) + "_";
  bool in_section = false;
  for (const Key& k : keys()) {
    const bool of_section = std::string(k.name).rfind(section_prefix, 0) == 0;
    if (of_section && !in_section) {  // the section's keys come last, together
      out << YAML::Key << section_ros2 << YAML::Value << YAML::BeginMap;
      in_section = true;
    }
    out << YAML::Key << (of_section ? k.name + section_prefix.size() : k.name) << YAML::Value;
    const std::vector<std::string> values = k.get(c);
    if (k.list) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const std::string& v : values) out << v;
      out << YAML::EndSeq;
    } else if (std::string(k.name) == "mount" || std::string(k.name) == "rest_pose" ||
               std::string(k.name) == "button_channels") {
      out << YAML::Flow << YAML::BeginSeq;
      for (const std::string& v : split(values[0], ',')) out << YAML::Value << v;
      out << YAML::EndSeq;
    } else {
      out << (values[0].empty() ? YAML::DoubleQuoted : YAML::Auto) << values[0];
    }
  }
  if (in_section) out << YAML::EndMap;
  if (!c.canopen.nodes.empty()) emit_canopen(out, c.canopen);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

namespace {

/// The two paths name the same file (which need not exist yet).
}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  std::error_code e;
  if (std::filesystem::equivalent(a, b, e) && !e) return true;  // by device and inode: hard links too
  std::error_code ea, eb;
  const auto ca = std::filesystem::weakly_canonical(a, ea), cb = std::filesystem::weakly_canonical(b, eb);
  return ea || eb ? a == b : ca == cb;
}

void validate(const Config& c) {
  if (c.backend == "replay" && c.replay.empty()) throw ConfigError("replay: the replay backend needs --replay FILE");
  if (c.backend != "replay" && !c.replay.empty()) throw ConfigError("replay: set, but the backend is " + c.backend);
  if (c.backend != "replay" && c.replay_rate > 0)
    throw ConfigError("replay_rate: set, but the backend is " + c.backend);
  if (c.backend == "socketcan" && !c.can_fd && c.rate > 1000)
    throw ConfigError("can_fd: a sample is 5 classic CAN frames, more than a 1 Mbit/s bus carries at " +
                      show_number(c.rate) + " Hz: set can_fd: true");
  if (c.backend != "sim" && (!c.sim_fault.empty() || !c.sim_button.empty()))
    throw ConfigError(std::string(c.sim_fault.empty() ? "sim_button" : "sim_fault") + ": set, but the backend is " +
                      c.backend);
  if (c.backend != "canopen" && !(c.backend == "replay" && c.replay_can == "canopen") && !c.canopen.nodes.empty())
    throw ConfigError("canopen: a section given, but the backend is " + c.backend);
  if (c.backend == "canopen" && c.rate > 1000)
    throw ConfigError("rate: " + show_number(c.rate) +
                      " Hz: the canopen backend's SYNC and TPDOs fill a 1 Mbit/s bus above 1000 Hz (docs/canopen.md)");
  if (c.dest.empty()) throw ConfigError("dest: no destination");
  if (c.dest.size() > std::size_t(UdpSender::max_destinations))
    throw ConfigError("dest: at most " + std::to_string(UdpSender::max_destinations) + " destinations");
  if (c.model_file.empty() && c.model.empty()) throw ConfigError("model: no model (give model or model_file)");
  if (c.near_uncertainty_clear < c.near_uncertainty)
    throw ConfigError("near_uncertainty_clear: " + show_number(c.near_uncertainty_clear) +
                      " is below near_uncertainty " + show_number(c.near_uncertainty) +
                      " (the flag would never clear)");
  if (!c.record.empty()) {
    if (same_file(c.record, c.replay)) throw ConfigError("record: would overwrite the replayed file " + c.replay);
    if (same_file(c.record, c.model_file)) throw ConfigError("record: would overwrite the model file " + c.model_file);
  }
}

namespace {

std::string flag_name(const char* key) {
  std::string flag = key;
  for (char& ch : flag)
    if (ch == '_') ch = '-';
  return flag;
}

}  // namespace

Invocation parse_command_line(const std::vector<std::string>& args) {
  Invocation inv;
  CLI::App app{"hcd", "hcd"};
  app.set_help_flag();
  app.allow_extras();
  std::vector<std::string> config_files, export_files;
  app.add_option("--config", config_files)->type_name("FILE");
  app.add_flag("--print-config", inv.print_config);
  app.add_flag("--help,-h", inv.help);
  app.add_flag("--version", inv.version);
  app.add_option("--export-csv", export_files)->expected(2);
  std::vector<std::pair<const CLI::Option*, const Key*>> options;
  for (const Key& k : keys())
    options.emplace_back(
        app.add_option("--" + flag_name(k.name))->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll),
        &k);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ArgumentMismatch& e) {
    const std::string what = e.what();
    throw ConfigError(what.substr(0, what.find(':')) +
                      (what.rfind("--export-csv", 0) == 0 ? ": needs RECORDING CSV" : ": needs a value"));
  } catch (const CLI::ParseError& e) {
    throw ConfigError(e.what());
  }
  if (!app.remaining().empty()) {
    const std::string first = app.remaining().front();
    if (first.rfind("--", 0) == 0)
      throw ConfigError(first.substr(0, first.find('=')) + ": unknown flag (hcd --help lists them)");
    throw ConfigError(first + ": unexpected argument (flags are --KEY VALUE)");
  }
  if (!export_files.empty()) {
    inv.export_from = export_files[0];
    inv.export_to = export_files[1];
  }
  // The config files first, so that flags override them wherever they appear; then the flags in order.
  for (const std::string& f : config_files) load_config_file(f, inv.config);
  std::vector<const Key*> cleared;
  std::vector<std::pair<const CLI::Option*, std::size_t>> used;
  for (const CLI::Option* opt : app.parse_order()) {
    const auto key = std::find_if(options.begin(), options.end(), [&](const auto& o) { return o.first == opt; });
    if (key == options.end()) continue;
    auto seen = std::find_if(used.begin(), used.end(), [&](const auto& u) { return u.first == opt; });
    if (seen == used.end()) seen = used.insert(used.end(), {opt, 0});
    const std::string& value = opt->results()[seen->second++];
    const Key& k = *key->second;
    try {
      if (k.list && std::find(cleared.begin(), cleared.end(), &k) == cleared.end()) {
        k.clear(inv.config);
        cleared.push_back(&k);
      }
      k.set(inv.config, value);
    } catch (const Reason& e) {
      throw ConfigError("--" + flag_name(k.name) + ": " + e.what());
    }
  }
  if (inv.export_from.empty()) validate(inv.config);
  for (const std::string& f : config_files)
    if (same_file(inv.config.record, f)) throw ConfigError("record: would overwrite the config file " + f);
  return inv;
}

std::string config_help() {
  std::string s =
      "usage: hcd [--config FILE] [--KEY VALUE ...] [--print-config]\n"
      "       hcd --export-csv RECORDING CSV\n"
      "Every key of the YAML config is also a flag (underscores as dashes), with its default;\n"
      "--ros2-KEY is KEY under the config's ros2: section:\n";
  const Config defaults;
  for (const Key& k : keys()) {
    std::string flag = "  --" + flag_name(k.name);
    flag.resize(std::max<std::size_t>(flag.size() + 1, 29), ' ');
    std::string shown;
    for (const std::string& v : k.get(defaults)) shown += (shown.empty() ? "" : ",") + v;
    if (shown.empty()) shown = k.list ? "none" : "\"\"";
    s += flag + k.help + " (default " + shown + ")\n";
  }
  s += "The canopen backend's nodes and mapping: the config file's canopen: section (docs/canopen.md).\n";
  s += "Signals: SIGTERM/SIGINT stop, SIGHUP reloads the model file, SIGUSR1 logs the statistics.\n";
  return s;
}

}  // namespace parakin::hcd
