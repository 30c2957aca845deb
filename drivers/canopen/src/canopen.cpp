// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/canopen.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

namespace parakin::drivers {
namespace {

using namespace canopen;

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*x", digits, v);
  return b;
}

std::string object_name(std::uint16_t index, std::uint8_t sub) { return hex(index, 4) + " sub " + std::to_string(sub); }

/// Accepts every 11-bit data frame (remote frames excluded).
std::vector<can_filter> setup_filters() { return {{0, CAN_EFF_FLAG | CAN_RTR_FLAG}}; }

}  // namespace

CanOpenNode cia401_node(std::uint8_t id, const std::vector<int>& analog, const std::vector<int>& switches, double scale,
                        double offset, double switch_counts) {
  CanOpenNode n;
  n.id = id;
  n.channels = cia401_channels(analog, switches, scale, offset, switch_counts);
  n.default_analog_inputs = int(analog.size());
  n.default_digital_groups = int((switches.size() + 7) / 8);
  return n;
}

DecoderConfig offline_decoder_config(const CanOpenOptions& options) {
  DecoderConfig config;
  config.sync = options.sync;
  config.max_age_ns = options.max_age_ns > 0 ? options.max_age_ns : 2 * options.sample_period_ns;
  for (const CanOpenNode& node : options.nodes) {
    const TpdoMaps maps = cia401_default_mapping(node.id, 12, max_mapped);
    for (const ChannelSpec& spec : node.channels) config.channels.push_back(resolve_channel(node.id, spec, maps));
    config.nodes.push_back({node.id, std::int64_t(options.heartbeat_ms) * 1'000'000});
  }
  return config;
}

CanOpenSource::CanOpenSource(const CanOpenOptions& options)
    : options_(options),
      name_("canopen " + options.interface),
      socket_("canopen", options.interface, false, setup_filters()) {
  if (!options_.log) options_.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  if (options_.nodes.empty()) throw std::runtime_error("canopen: no node configured");
  DecoderConfig config;
  config.sync = options_.sync;
  const std::int64_t period = options_.sample_period_ns;
  config.max_age_ns = options_.max_age_ns > 0 ? options_.max_age_ns
                                              : 2 * std::max<std::int64_t>(period, options_.event_timer_ms * 1'000'000);
  for (const CanOpenNode& node : options_.nodes) {
    const std::uint8_t id = node.id;
    if (id < 1 || id > 127) throw std::runtime_error("canopen: node " + std::to_string(id) + ": a node id is 1..127");
    if (std::count(node_ids_.begin(), node_ids_.end(), id) > 0)
      throw std::runtime_error("canopen: node " + std::to_string(id) + " given twice");
    node_ids_.push_back(id);
    const std::string where = "canopen: node " + std::to_string(id) + ": ";
    std::uint32_t identity[4] = {upload(id, 0x1018, 1, "identity (vendor-id)"), 0, 0, 0};
    std::string line = where + "vendor " + hex(identity[0], 8);
    const char* names[] = {"product", "revision", "serial"};
    for (std::uint8_t sub = 2; sub <= 4; ++sub) {
      canfd_frame request;
      encode_sdo_upload(id, 0x1018, sub, request);
      const SdoReply r = sdo(id, request, "identity");
      if (r.kind == SdoReply::Kind::upload) line += std::string(" ") + names[sub - 2] + " " + hex(r.value, 8);
    }
    options_.log(line);

    if (options_.configure) {
      canfd_frame nmt;
      encode_nmt(NmtCommand::enter_pre_operational, id, nmt);
      socket_.send(nmt);
      if (options_.heartbeat_ms > 0)
        download(id, 0x1017, 0, std::uint32_t(options_.heartbeat_ms), 2, "heartbeat producer time");
      if (node.default_analog_inputs > 0 || node.default_digital_groups > 0)
        write_mapping(id, cia401_default_mapping(id, node.default_analog_inputs, node.default_digital_groups));
    }
    const TpdoMaps maps = read_mapping(id);
    std::array<bool, tpdo_count> used{};
    for (const ChannelSpec& spec : node.channels) {
      try {
        config.channels.push_back(resolve_channel(id, spec, maps));
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(e.what());
      }
      for (int n = 0; n < tpdo_count; ++n)
        if (maps[std::size_t(n)].valid && maps[std::size_t(n)].cob_id == config.channels.back().cob_id)
          used[std::size_t(n)] = true;
    }
    if (options_.configure)
      for (int n = 0; n < tpdo_count; ++n) {
        if (!used[std::size_t(n)]) continue;
        const auto index = std::uint16_t(0x1800 + n);
        const std::string tpdo = "TPDO" + std::to_string(n + 1);
        download(id, index, 2, options_.sync ? 1 : 255, 1, tpdo + " transmission type");
        if (!options_.sync && options_.event_timer_ms > 0)
          download(id, index, 5, std::uint32_t(options_.event_timer_ms), 2, tpdo + " event timer");
      }
    std::int64_t heartbeat_ms = options_.heartbeat_ms;
    if (heartbeat_ms == 0) {
      canfd_frame request;
      encode_sdo_upload(id, 0x1017, 0, request);
      const SdoReply r = sdo(id, request, "heartbeat producer time");
      if (r.kind == SdoReply::Kind::upload) heartbeat_ms = r.value & 0xFFFF;
      if (heartbeat_ms == 0) options_.log(where + "no heartbeat (0x1017 is 0): the node is not supervised");
    }
    if (heartbeat_ms == 0 && options_.nmt == NmtMode::wait)
      throw std::runtime_error(where + "nmt: wait needs the node's heartbeat (set heartbeat_ms, or nmt: start)");
    config.nodes.push_back({id, heartbeat_ms * 1'000'000});
  }
  channels_ = config.channels;
  try {
    decoder_ = std::make_unique<CanOpenDecoder>(config, can_monotonic_ns());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }

  std::vector<can_filter> filters;
  for (std::uint8_t id : node_ids_)
    for (std::uint32_t cob : {cob_emcy + id, cob_heartbeat + id})
      filters.push_back({cob, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  for (const ChannelMap& m : channels_)
    if (std::none_of(filters.begin(), filters.end(), [&](const can_filter& f) { return f.can_id == m.cob_id; }))
      filters.push_back({m.cob_id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  socket_.set_filters(filters);

  if (options_.nmt == NmtMode::start)
    for (std::uint8_t id : node_ids_) {
      canfd_frame nmt;
      encode_nmt(NmtCommand::start, id, nmt);
      if (!socket_.send(nmt))
        throw std::runtime_error("canopen: node " + std::to_string(id) + ": cannot send NMT start");
    }
  wait_operational(can_monotonic_ns() + std::int64_t(options_.start_timeout_ms) * 1'000'000);
  decoder_->take_booted();
  logger_ = std::thread([this] {
    while (!stop_logging_.load(std::memory_order_acquire)) {
      log_events();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    log_events();
  });
}

CanOpenSource::~CanOpenSource() {
  stop_logging_.store(true, std::memory_order_release);
  if (logger_.joinable()) logger_.join();
}

void CanOpenSource::log_events() {
  CanOpenEvent e;
  while (decoder_->events().pop(e)) options_.log(format_event(e));
  const std::uint64_t dropped = socket_.dropped();
  if (dropped > logged_dropped_) {
    e = CanOpenEvent{};
    e.kind = CanOpenEvent::Kind::dropped;
    e.count = dropped - logged_dropped_;
    options_.log(format_event(e));
    logged_dropped_ = dropped;
  }
}

SdoReply CanOpenSource::sdo(std::uint8_t node, const canfd_frame& request, const std::string& what) {
  const std::string where =
      "canopen: node " + std::to_string(node) + ": SDO " + (request.data[0] == 0x40 ? "upload " : "download ") +
      object_name(std::uint16_t(request.data[1] | request.data[2] << 8), request.data[3]) + " (" + what + "): ";
  if (!socket_.send(request)) throw std::runtime_error(where + "cannot send the request");
  const std::int64_t until = can_monotonic_ns() + std::int64_t(options_.sdo_timeout_ms) * 1'000'000;
  for (;;) {
    ReceivedCanFrame r;
    const CanSocket::Receive got = socket_.receive(r);
    if (got == CanSocket::Receive::error) throw std::runtime_error(where + "the interface went down");
    if (got == CanSocket::Receive::frame) {
      SdoReply reply;
      if (decode_sdo_reply(r.frame, node, reply) && reply.index == (request.data[1] | request.data[2] << 8) &&
          reply.sub == request.data[3])
        return reply;
      continue;
    }
    if (can_monotonic_ns() >= until)
      throw std::runtime_error(where + "no reply within " + std::to_string(options_.sdo_timeout_ms) +
                               " ms (is the node on the bus, with this node id and bit rate?)");
    socket_.wait(until);
  }
}

std::uint32_t CanOpenSource::upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, const std::string& what) {
  canfd_frame request;
  encode_sdo_upload(node, index, sub, request);
  return checked_upload(node, index, sub, what, sdo(node, request, what));
}

std::uint32_t CanOpenSource::checked_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                            const std::string& what, const SdoReply& r) {
  const std::string where =
      "canopen: node " + std::to_string(node) + ": SDO upload " + object_name(index, sub) + " (" + what + "): ";
  if (r.kind == SdoReply::Kind::abort)
    throw std::runtime_error(where + "abort " + hex(r.abort_code, 8) + " (" + sdo_abort_text(r.abort_code) + ")");
  if (r.kind != SdoReply::Kind::upload)
    throw std::runtime_error(
        where + (r.kind == SdoReply::Kind::segmented ? "a segmented transfer (not supported)" : "an unexpected reply"));
  return r.value;
}

void CanOpenSource::download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size,
                             const std::string& what) {
  canfd_frame request;
  encode_sdo_download(node, index, sub, value, size, request);
  const SdoReply r = sdo(node, request, what);
  const std::string where = "canopen: node " + std::to_string(node) + ": SDO download " + object_name(index, sub) +
                            " = " + hex(value, 2 * size) + " (" + what + "): ";
  if (r.kind == SdoReply::Kind::abort)
    throw std::runtime_error(where + "abort " + hex(r.abort_code, 8) + " (" + sdo_abort_text(r.abort_code) + ")");
  if (r.kind != SdoReply::Kind::download) throw std::runtime_error(where + "an unexpected reply");
}

TpdoMaps CanOpenSource::read_mapping(std::uint8_t node) {
  TpdoMaps maps;
  for (int n = 0; n < tpdo_count; ++n) {
    Tpdo& t = maps[std::size_t(n)];
    const std::string tpdo = "TPDO" + std::to_string(n + 1);
    canfd_frame request;
    encode_sdo_upload(node, std::uint16_t(0x1800 + n), 1, request);
    const SdoReply r = sdo(node, request, tpdo + " COB-ID");
    if (r.kind == SdoReply::Kind::abort && r.abort_code == 0x06020000) continue;  // the node has no such TPDO
    const std::uint32_t cob = checked_upload(node, std::uint16_t(0x1800 + n), 1, tpdo + " COB-ID", r);
    t.cob_id = cob & CAN_SFF_MASK;
    t.valid = !(cob & 0x80000000u) && !(cob & 0x20000000u);
    const std::uint32_t count = upload(node, std::uint16_t(0x1A00 + n), 0, tpdo + " mapping count");
    for (std::uint32_t k = 1; k <= count && k <= std::uint32_t(max_mapped); ++k)
      t.mapped.push_back(mapped_object(upload(node, std::uint16_t(0x1A00 + n), std::uint8_t(k), tpdo + " mapping")));
    t.valid = t.valid && !t.mapped.empty();  // a TPDO that maps nothing carries no channel
  }
  return maps;
}

void CanOpenSource::write_mapping(std::uint8_t node, const TpdoMaps& maps) {
  for (int n = 0; n < tpdo_count; ++n) {
    const Tpdo& t = maps[std::size_t(n)];
    if (!t.valid) continue;
    const auto comm = std::uint16_t(0x1800 + n), map = std::uint16_t(0x1A00 + n);
    const std::string tpdo = "TPDO" + std::to_string(n + 1);
    download(node, comm, 1, t.cob_id | 0x80000000u, 4, tpdo + " disabled for its mapping");
    download(node, map, 0, 0, 1, tpdo + " mapping cleared");
    for (std::size_t k = 0; k < t.mapped.size(); ++k)
      download(node, map, std::uint8_t(k + 1), mapping_value(t.mapped[k]), 4, tpdo + " mapping");
    download(node, map, 0, std::uint32_t(t.mapped.size()), 1, tpdo + " mapping count");
    download(node, comm, 1, t.cob_id, 4, tpdo + " enabled");
  }
}

void CanOpenSource::wait_operational(std::int64_t until_ns) {
  for (;;) {
    if (!drain()) throw std::runtime_error("canopen: interface " + options_.interface + ": went down during start-up");
    bool all = true;
    for (std::uint8_t id : node_ids_) all = all && decoder_->node_ok(id);
    if (all) return;
    const std::int64_t now = can_monotonic_ns();
    if (now >= until_ns) {
      std::string late;
      for (std::uint8_t id : node_ids_)
        if (!decoder_->node_ok(id)) late += (late.empty() ? "" : ", ") + std::to_string(id);
      throw std::runtime_error("canopen: node(s) " + late + ": not operational within " +
                               std::to_string(options_.start_timeout_ms) + " ms" +
                               (options_.nmt == NmtMode::wait ? " (nmt: wait: is another master starting them?)"
                                                              : " of NMT start (no heartbeat saying operational)"));
    }
    socket_.wait(std::min(until_ns, now + 10'000'000));
  }
}

bool CanOpenSource::drain() noexcept {
  for (int i = 0; i < 4096; ++i) {  // more than a socket queue holds: a bound, not a limit
    ReceivedCanFrame r;
    const CanSocket::Receive got = socket_.receive(r);
    if (got == CanSocket::Receive::empty) return !down_;
    if (got == CanSocket::Receive::error) {
      down_ = true;
      return false;
    }
    down_ = false;
    decoder_->push(r.frame, r.fd, r.t_mono_ns);
  }
  return true;
}

device::ReadStatus CanOpenSource::read(std::int64_t deadline_ns, device::Frame& out) noexcept {
  if (!drain()) return device::ReadStatus::failed;
  std::int64_t now = can_monotonic_ns();
  decoder_->supervise(now);
  if (const std::uint32_t booted = decoder_->take_booted(); booted && options_.nmt == NmtMode::start)
    for (std::size_t i = 0; i < node_ids_.size(); ++i)
      if (booted >> i & 1) {
        canfd_frame nmt;
        encode_nmt(NmtCommand::start, node_ids_[i], nmt);
        socket_.send(nmt);
      }
  if (decoder_->bus_off()) return device::ReadStatus::failed;
  if (options_.sync) {
    canfd_frame sync;
    encode_sync(sync);
    decoder_->begin_sample(now);
    if (socket_.send(sync)) decoder_->count_sync();
  }
  for (;;) {
    if (!drain()) return device::ReadStatus::failed;
    if (options_.sync ? decoder_->complete() : decoder_->any()) {
      decoder_->take(out);
      return device::ReadStatus::frame;
    }
    now = can_monotonic_ns();
    decoder_->supervise(now);
    if (now >= deadline_ns) {
      if (!decoder_->any()) return device::ReadStatus::timeout;
      decoder_->take(out);
      return device::ReadStatus::frame;
    }
    if (!socket_.wait(deadline_ns)) return device::ReadStatus::failed;
  }
}

}  // namespace parakin::drivers
