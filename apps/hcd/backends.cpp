// SPDX-License-Identifier: BSD-3-Clause
#include "backends.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "parakin/drivers/candump.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/drivers/replay.hpp"
#include "parakin/drivers/sim.hpp"
#include "parakin/io/counts_log.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/io/model_source.hpp"
#ifdef PARAKIN_HAVE_SOCKETCAN
#include "parakin/drivers/socketcan.hpp"
#endif

namespace parakin::hcd {

namespace {

std::uint64_t model_hash(const std::string& text) { return stream::fnv1a64(text.data(), text.size()); }

/// Which joints of `branches` have a sensor.
template <std::size_t N>
std::array<std::array<bool, 3>, N> wired(const std::array<Branch<double>, N>& branches) {
  std::array<std::array<bool, 3>, N> s{};
  for (std::size_t i = 0; i < N; ++i)
    for (int j = 0; j < 3; ++j) s[i][j] = device::channel_valid(branches[i].sensors[j].channel);
  return s;
}

std::unique_ptr<ModelState> four_branch_state(const Config& c, const FourBranchModel<double>& m,
                                              const std::string& from) {
  const FourSensed sensors = wired(m.branches);
  if (four_branch_method(sensors) == FourBranchMethod::invalid) {
    char name[8];
    four_sensing_name(sensors, name);
    throw ConfigError("model: four-branch sensors " + std::string(name) +
                      " are not a sensing fdp_four solves (both concurrent branches with two sensors, or each "
                      "view a closed-form case: 2-2-2-2, 3-3-1-1 and more)");
  }
  if (c.uncertainty_layout != "in-use")
    throw ConfigError(
        "uncertainty_layout: a fixed layout is for three-branch models; a four-branch model is judged "
        "by the readings in use");
  return std::make_unique<ModelState>(m, model_hash(format_model(m)), from, estimation_settings(c));
}

/// No switch on a potentiometer's channel.
template <class Branches>
void check_button_channels(const Config& c, const Branches& branches) {
  for (std::size_t i = 0; i < branches.size(); ++i)
    for (int j = 0; j < 3; ++j)
      for (int ch : c.button_channels)
        if (ch >= 0 && branches[i].sensors[j].channel == ch)
          throw ConfigError("button_channels: channel " + std::to_string(ch) + " is also branch " + branches[i].name +
                            "'s joint " + std::to_string(j + 1) + " sensor in the model");
}

/// `--sim-trajectory FILE`: waypoints t_s,x,y,z,roll,pitch,yaw (m, rad; offsets from the
/// rest pose), times rising; blank lines, '#' comments and a header line are skipped.
std::vector<sim::Trajectory::Waypoint> load_waypoints(const std::string& path, double metres_per_unit) {
  std::ifstream in(path);
  if (!in) throw ConfigError("sim_trajectory: " + path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<sim::Trajectory::Waypoint> script;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string where = "sim_trajectory: " + path + ":" + std::to_string(n) + ": ";
    if (line.empty() || line[0] == '#' || (script.empty() && std::isalpha(static_cast<unsigned char>(line[0]))))
      continue;
    std::array<double, 7> v{};
    std::istringstream fields(line);
    std::string field;
    std::size_t k = 0;
    for (; std::getline(fields, field, ','); ++k) {
      char* end = nullptr;
      const double x = k < v.size() ? std::strtod(field.c_str(), &end) : 0;
      if (k >= v.size() || end == field.c_str() || *end != '\0' || !std::isfinite(x))
        throw ConfigError(where + (k >= v.size() ? "more than 7 fields" : "not a number \"" + field + "\""));
      v[k] = x;
    }
    if (k != v.size()) throw ConfigError(where + "needs 7 fields t_s,x,y,z,roll,pitch,yaw, got " + std::to_string(k));
    if (!script.empty() && !(v[0] > script.back().t)) throw ConfigError(where + "time not after the previous row's");
    script.push_back({v[0], Vector3<double>(v[1], v[2], v[3]) / metres_per_unit, Vector3<double>(v[6], v[5], v[4])});
  }
  if (script.empty()) throw ConfigError("sim_trajectory: " + path + ": no waypoints");
  return script;
}

/// `channel` carries a potentiometer of the model or a switch.
bool wired_channel(const Config& c, const ModelState& model, int channel) {
  if (std::count(c.button_channels.begin(), c.button_channels.end(), channel) > 0) return true;
  const auto has = [&](const auto& branches) {
    for (const auto& b : branches)
      for (const Sensor<double>& s : b.sensors)
        if (s.channel == channel) return true;
    return false;
  };
  return model.four ? has(model.four->model.branches) : has(model.model().branches);
}

}  // namespace

// --- canopen backend ---
#ifdef PARAKIN_HAVE_CANOPEN
drivers::CanOpenOptions canopen_options(const Config& c) {
  namespace co = drivers::canopen;
  drivers::CanOpenOptions o;
  o.interface = c.can_if;
  o.nmt = c.canopen.nmt == "wait" ? drivers::NmtMode::wait : drivers::NmtMode::start;
  o.sync = c.canopen.sync;
  o.sample_period_ns = std::llround(1e9 / c.rate);
  o.configure = c.canopen.configure;
  o.heartbeat_ms = c.canopen.heartbeat_ms;
  o.event_timer_ms = c.canopen.event_timer_ms;
  o.sdo_timeout_ms = c.canopen.sdo_timeout_ms;
  o.start_timeout_ms = c.canopen.start_timeout_ms;
  o.log = [](const std::string& line) { std::fprintf(stderr, "hcd: %s\n", line.c_str()); };
  for (const CanOpenNodeConfig& n : canopen_nodes(c.canopen)) {
    drivers::CanOpenNode node = n.preset == "cia401" ? drivers::cia401_node(std::uint8_t(n.id), n.analog, n.switches,
                                                                            n.scale, n.offset, n.switch_counts)
                                                     : drivers::CanOpenNode{};
    node.id = std::uint8_t(n.id);
    for (const CanOpenChannelConfig& ch : n.channels) {
      co::ChannelSpec s;
      s.channel = ch.channel;
      s.object = std::uint16_t(ch.object);
      s.sub = std::uint8_t(ch.sub);
      s.pdo = ch.pdo;
      s.cob_id = ch.cob_id;
      s.byte = ch.byte;
      s.type_given = !ch.type.empty();
      if (s.type_given) co::parse_value_type(ch.type, s.type);
      s.bit = ch.bit;
      s.scale = ch.scale;
      s.offset = ch.offset;
      node.channels.push_back(s);
    }
    o.nodes.push_back(std::move(node));
  }
  return o;
}
#endif

/// A candump -l log through the CAN decoder `replay_can` names, with the log's time stamps
/// as arrival times: the same file gives the same frames on every run.
static std::vector<device::Frame> frames_from_candump(const Config& c, double rate_hz, std::string& log) {
  const std::vector<drivers::CanLogFrame> input = drivers::read_candump(c.replay);
  const auto period = std::int64_t(std::llround(1e9 / rate_hz));
  std::vector<device::Frame> frames;
  device::Frame f;
  if (c.replay_can == "socketcan") {
#ifdef PARAKIN_HAVE_SOCKETCAN
    drivers::CanLayout layout;
    layout.base_id = c.can_base_id;
    layout.fd = c.can_fd;
    layout.sample_period_ns = period;
    drivers::CanDecoder decoder(layout);
    for (const drivers::CanLogFrame& in : input) {
      decoder.push(in.frame, in.fd, in.t_ns);
      while (decoder.pop(f)) frames.push_back(f);
    }
    decoder.expire(input.back().t_ns + 2 * period);
    while (decoder.pop(f)) frames.push_back(f);
#else
    throw ConfigError("replay_can: socketcan is not available in this build of hcd");
#endif
  } else {
#ifdef PARAKIN_HAVE_CANOPEN
    drivers::CanOpenOptions o = canopen_options(c);
    o.sample_period_ns = period;
    drivers::canopen::DecoderConfig config;
    try {
      config = drivers::offline_decoder_config(o);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    // The log's nodes are taken as operational until a heartbeat tells otherwise.
    for (auto& n : config.nodes) n.heartbeat_ns = 0;
    drivers::canopen::CanOpenDecoder decoder(config, input.front().t_ns);
    drivers::canopen::CanOpenEvent event;
    const auto flush = [&] {
      if (!decoder.any()) return;
      decoder.take(f);
      frames.push_back(f);
    };
    std::int64_t next_tick = input.front().t_ns + period;
    for (const drivers::CanLogFrame& in : input) {
      const bool sync = !(in.frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) &&
                        in.frame.can_id == drivers::canopen::cob_sync;
      if (o.sync && sync) {
        flush();
        decoder.begin_sample(in.t_ns);
      } else if (!o.sync && in.t_ns >= next_tick) {
        flush();
        next_tick = in.t_ns + period;
      }
      decoder.push(in.frame, in.fd, in.t_ns);
      while (decoder.events().pop(event)) log += "hcd: replay: " + drivers::canopen::format_event(event) + "\n";
    }
    flush();
#else
    throw ConfigError("replay_can: canopen is not available in this build of hcd");
#endif
  }
  if (frames.empty())
    throw ConfigError("replay: " + c.replay + ": no sample of the " + c.replay_can + " layout in the candump log (" +
                      std::to_string(input.size()) + " frames)");
  return frames;
}
// --- end canopen ---

device::ButtonMap button_map(const Config& c) {
  device::ButtonMap map;
  std::copy(c.button_channels.begin(), c.button_channels.end(), map.channel.begin());
  map.threshold = c.button_threshold;
  return map;
}

std::unique_ptr<ModelState> load_model_state(const Config& c) {
  const std::string& from = c.model_file.empty() ? c.model : c.model_file;
  AnyModel any;
  try {
    any = c.model_file.empty() ? load_named_model(c.model) : load_any_model_file(c.model_file);
  } catch (const ModelFileError& e) {
    throw ConfigError(std::string(c.model_file.empty() ? "model: " : "") + e.what());  // FILE:LINE: KEY: REASON
  }
  if (any.four_branch) {
    check_button_channels(c, any.four.branches);
    return four_branch_state(c, any.four, from);
  }
  const Model<double>& m = any.model;
  check_button_channels(c, m.branches);
  const Sensed sensors = wired(m.branches);
  if (sensing_case(sensors) == SensingCase::invalid)
    throw ConfigError("model: sensors " + sensed_pattern(sensors) +
                      " are not a sensing case the FDP solves (3-3-3, 3-3-2, 3-3-1, 3-2-2, 3-2-1 or 2-2-2)");
  return std::make_unique<ModelState>(m, model_hash(format_model(m)), from, estimation_settings(c));
}

estimation::Settings estimation_settings(const Config& c) {
  estimation::Settings s;
  s.filter_window = c.filter_window;
  s.buttons = button_map(c);
  s.monitor = c.monitor;
  s.noise_counts = c.noise_counts;
  s.false_alarm = c.false_alarm;
  s.edge_sigma_m = c.edge_sigma;
  std::copy(c.rest_pose.begin(), c.rest_pose.end(), s.rest_pose.begin());
  s.layout_in_use = c.uncertainty_layout == "in-use";
  if (!s.layout_in_use) parse_sensed_pattern(c.uncertainty_layout, s.layout);
  s.near_uncertainty = c.near_uncertainty;
  s.near_uncertainty_clear = c.near_uncertainty_clear;
  s.mode_ambiguity_m = c.mode_ambiguity;
  s.hold_cycles = c.invalid_limit;
  s.deadman_button = c.deadman_button;
  if (const std::string why = estimation::invalid_reason(s); !why.empty()) throw ConfigError(why);
  return s;
}

std::unique_ptr<device::Source> make_source(const Config& c, const ModelState& model, double& rate_hz,
                                            std::string& log) {
  rate_hz = c.rate;
  if (c.backend == "sim") {
    drivers::SimOptions o;
    o.seed = c.sim_seed;
    o.rate_hz = c.rate;
    o.sensors.noise_counts = c.sim_noise;
    for (const std::string& f : c.sim_fault) {
      o.faults.push_back(parse_fault(f));
      if (!wired_channel(c, model, o.faults.back().channel))
        throw ConfigError("sim_fault: channel " + std::to_string(o.faults.back().channel) + " (\"" + f +
                          "\") is neither a sensor of model " + model.name() + " nor a switch");
    }
    for (const std::string& b : c.sim_button)
      for (const sim::ButtonEvent& e : parse_button(b)) o.buttons.push_back(e);
    // The trajectory moves about the configured rest pose.
    o.workspace.centre = model.rest;
    o.workspace.half_position *= metres_per(LengthUnit::inch) / model.metres_per_unit;
    o.sensors.buttons = button_map(c);
    o.scripted = c.sim_trajectory != "smooth";
    if (o.scripted && c.sim_trajectory != "rest") o.script = load_waypoints(c.sim_trajectory, model.metres_per_unit);
    if (model.four) return std::make_unique<drivers::FourBranchSimSource>(model.four->model, o);
    return std::make_unique<drivers::SimSource>(model.model(), o);
  }
  if (c.backend == "replay" && drivers::is_candump_file(c.replay)) {
    rate_hz = c.replay_rate > 0 ? c.replay_rate : c.rate;
    return std::make_unique<drivers::ReplaySource>(frames_from_candump(c, rate_hz, log), "replay " + c.replay);
  }
  if (c.backend == "replay") {
    drivers::ReplayLog replay = drivers::load_replay_log(c.replay);
    if (!replay.warning.empty()) log += "hcd: warning: " + replay.warning + "\n";
    rate_hz = c.replay_rate > 0 ? c.replay_rate : replay.rate_hz > 0 ? replay.rate_hz : c.rate;
    if (!(rate_hz >= min_rate_hz && rate_hz <= max_rate_hz))
      throw ConfigError("replay: " + c.replay + ": recorded rate " + std::to_string(std::llround(rate_hz)) +
                        " Hz is outside the loop's 1..10000 Hz (set replay_rate)");
    return std::make_unique<drivers::ReplaySource>(std::move(replay.frames), "replay " + c.replay);
  }
  // --- canopen backend ---
  if (c.backend == "canopen") {
#ifdef PARAKIN_HAVE_CANOPEN
    return std::make_unique<drivers::CanOpenSource>(canopen_options(c));
#else
    throw ConfigError("backend: canopen is not available in this build of hcd (drivers/canopen missing)");
#endif
  }
  // --- end canopen ---
#ifdef PARAKIN_HAVE_SOCKETCAN
  drivers::SocketCanOptions o;  // the module free-runs; the loop samples its newest frame
  o.interface = c.can_if;
  o.layout.base_id = c.can_base_id;
  o.layout.fd = c.can_fd;
  o.layout.sample_period_ns = std::llround(1e9 / c.rate);
  return std::make_unique<drivers::SocketCanSource>(o);
#else
  throw ConfigError("backend: socketcan is not available in this build of hcd (drivers/socketcan missing)");
#endif
}

namespace {

/// `m` with each sensor's offset re-homed so that its reading `at_rest` gives the joint
/// value at the rest pose.
template <class DeviceModel, class DeviceData, class JointValues>
DeviceModel tared(DeviceModel m, const DeviceData& data, const Pose<double>& rest, const SensorCounts& at_rest) {
  JointValues q;
  if (!sim::joints_at_pose(m, data, rest, q))
    throw std::runtime_error("the rest pose (rest_pose) is out of reach of model " + m.name);
  for (std::size_t i = 0; i < m.branches.size(); ++i)
    for (int j = 0; j < 3; ++j) {
      Sensor<double>& s = m.branches[i].sensors[j];
      if (!device::channel_valid(s.channel)) continue;
      if (!std::isfinite(at_rest[i][j])) throw std::runtime_error("no reading on channel " + std::to_string(s.channel));
      const double off_rest = s.gain * at_rest[i][j] + s.offset - q[i][j];
      if (std::abs(off_rest) > max_tare_rad) {
        char b[160];
        std::snprintf(b, sizeof b, "ch%d reads %.3f rad from its value at the rest pose (more than %.2f)", s.channel,
                      off_rest, max_tare_rad);
        throw std::runtime_error(std::string(b) + ": the device is not at its rest pose");
      }
      s.offset = q[i][j] - s.gain * at_rest[i][j];
    }
  return m;
}

}  // namespace

std::unique_ptr<ModelState> tared_model(const Config& c, const ModelState& current, const SensorCounts& at_rest) {
  const Pose<double>& rest = current.rest;
  const estimation::Settings o = estimation_settings(c);
  const std::string from = current.source + " (tared)";
  if (current.four) {
    const FourBranchModel<double> m = tared<FourBranchModel<double>, FourBranchData<double>, FourJoints<double>>(
        current.four->model, current.four->data, rest, at_rest);
    return std::make_unique<ModelState>(m, model_hash(format_model(m)), from, o);
  }
  const Model<double> m =
      tared<Model<double>, Data<double>, Joints<double>>(current.model(), current.data(), rest, at_rest);
  return std::make_unique<ModelState>(m, model_hash(format_model(m)), from, o);
}

LoopOptions loop_options(const Config& c, double rate_hz) {
  LoopOptions o;
  o.rate_hz = rate_hz;
  o.duration_s = c.duration;
  o.device_id = c.device_id;
  o.backend = c.backend == "sim"       ? Backend::sim
              : c.backend == "replay"  ? Backend::replay
              : c.backend == "canopen" ? Backend::canopen
                                       : Backend::socketcan;
  o.T_W0.p = Vector3<double>(c.mount[0], c.mount[1], c.mount[2]);
  o.T_W0.R = rotation_from_rpy(Vector3<double>(c.mount[5], c.mount[4], c.mount[3]));
  o.realtime = c.realtime;
  o.priority = c.priority;
  o.cpu = c.cpu;
  o.spin = c.spin;
  o.warm_up = c.warm_up;
  o.stream_version = std::uint8_t(c.stream_version);
  return o;
}

std::string export_csv(const std::string& recording, const std::string& csv) {
  if (same_file(recording, csv))
    throw std::runtime_error(csv + ": is the recording itself (" + recording + "): choose another output");
  drivers::Recording r = drivers::read_recording(recording);
  if (r.frames.empty())
    throw std::runtime_error(recording + ": no records" + (r.error.empty() ? "" : " (" + r.error + ")"));
  CountsLog log;
  log.columns.time = true;
  for (int ch = 0; ch < device::max_channels; ++ch)
    for (const device::Frame& f : r.frames)
      if (f.status[ch] == device::ChannelStatus::ok) {
        log.columns.channels.push_back(ch);
        break;
      }
  for (const device::Frame& f : r.frames) {
    CountsRow row;
    row.line = int(log.rows.size()) + 2;
    row.time_s = 1e-9 * double(f.t_mono_ns - r.frames.front().t_mono_ns);
    row.frame = f;
    log.rows.push_back(row);
  }
  save_counts_log(log, csv);
  return r.error;
}

}  // namespace parakin::hcd
