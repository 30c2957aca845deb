// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/canopen_codec.hpp"

#include "parakin/drivers/can_codec.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace parakin::drivers::canopen {
namespace {

using device::ChannelStatus;

constexpr std::uint32_t sff_id(const canfd_frame& f) noexcept { return f.can_id & CAN_SFF_MASK; }
/// A classic data frame with an 11-bit ID.
constexpr bool plain(const canfd_frame& f) noexcept {
  return !(f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG));
}

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*x", digits, v);
  return b;
}

std::uint32_t get_le(const std::uint8_t* p, int n) noexcept {
  std::uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = v << 8 | p[i];
  return v;
}

CanOpenEvent event(CanOpenEvent::Kind kind, std::uint8_t node, std::int64_t t_ns) noexcept {
  CanOpenEvent e;
  e.kind = kind;
  e.node = node;
  e.t_ns = t_ns;
  return e;
}

}  // namespace

const char* nmt_state_name(NmtState s) noexcept {
  switch (s) {
    case NmtState::boot_up:
      return "boot-up";
    case NmtState::stopped:
      return "stopped";
    case NmtState::operational:
      return "operational";
    case NmtState::pre_operational:
      return "pre-operational";
    case NmtState::unknown:
      break;
  }
  return "unknown";
}

void encode_nmt(NmtCommand command, std::uint8_t node, canfd_frame& out) noexcept {
  out = canfd_frame{};
  out.can_id = cob_nmt;
  out.len = 2;
  out.data[0] = std::uint8_t(command);
  out.data[1] = node;
}

void encode_sync(canfd_frame& out) noexcept {
  out = canfd_frame{};
  out.can_id = cob_sync;
}

bool decode_heartbeat(const canfd_frame& f, std::uint8_t& node, NmtState& state) noexcept {
  const std::uint32_t id = sff_id(f);
  if (!plain(f) || id <= cob_heartbeat || id > cob_heartbeat + 0x7F || f.len != 1) return false;
  node = std::uint8_t(id - cob_heartbeat);
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7: the toggle bit of node guarding
  state = s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F ? NmtState(s) : NmtState::unknown;
  return true;
}

bool decode_emcy(const canfd_frame& f, Emcy& out) noexcept {
  const std::uint32_t id = sff_id(f);
  if (!plain(f) || id <= cob_emcy || id > cob_emcy + 0x7F || f.len != 8) return false;
  out.node = std::uint8_t(id - cob_emcy);
  out.code = std::uint16_t(get_le(f.data, 2));
  out.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) out.vendor[std::size_t(i)] = f.data[3 + i];
  return true;
}

const char* emcy_class_name(std::uint16_t code) noexcept {
  switch (code >> 12) {
    case 0x0:
      return code == 0 ? "error reset" : "generic";
    case 0x1:
      return "generic";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      return "monitoring (communication)";
    case 0x9:
      return "external error";
    case 0xF:
      return "additional functions";
    case 0xFF:
      break;
  }
  return "device specific";
}

void encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, canfd_frame& out) noexcept {
  out = canfd_frame{};
  out.can_id = cob_sdo_request + node;
  out.len = 8;
  out.data[0] = 0x40;  // initiate upload
  out.data[1] = std::uint8_t(index);
  out.data[2] = std::uint8_t(index >> 8);
  out.data[3] = sub;
}

void encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size,
                         canfd_frame& out) noexcept {
  if (size < 1 || size > 4) size = 4;
  out = canfd_frame{};
  out.can_id = cob_sdo_request + node;
  out.len = 8;
  out.data[0] = std::uint8_t(0x23 | (4 - size) << 2);  // initiate download, expedited, size indicated
  out.data[1] = std::uint8_t(index);
  out.data[2] = std::uint8_t(index >> 8);
  out.data[3] = sub;
  for (int i = 0; i < size; ++i) out.data[4 + i] = std::uint8_t(value >> (8 * i));
}

bool decode_sdo_reply(const canfd_frame& f, std::uint8_t node, SdoReply& out) noexcept {
  if (!plain(f) || sff_id(f) != cob_sdo_reply + node || f.len != 8) return false;
  out = SdoReply{};
  out.index = std::uint16_t(get_le(f.data + 1, 2));
  out.sub = f.data[3];
  const std::uint8_t command = f.data[0];
  switch (command >> 5) {
    case 2:  // initiate upload response
      if (command & 0x02) {
        out.kind = SdoReply::Kind::upload;
        out.size = command & 0x01 ? 4 - (command >> 2 & 0x03) : 0;
        out.value = get_le(f.data + 4, out.size ? out.size : 4);
      } else {
        out.kind = SdoReply::Kind::segmented;
        out.value = command & 0x01 ? get_le(f.data + 4, 4) : 0;
      }
      break;
    case 3:
      out.kind = SdoReply::Kind::download;
      break;
    case 4:
      out.kind = SdoReply::Kind::abort;
      out.abort_code = get_le(f.data + 4, 4);
      break;
    default:
      out.kind = SdoReply::Kind::other;
      break;
  }
  return true;
}

const char* sdo_abort_text(std::uint32_t code) noexcept {
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write-only object";
    case 0x06010002:
      return "attempt to write a read-only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "the objects would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred because of local control";
    case 0x08000022:
      return "data cannot be transferred because of the present device state";
    case 0x08000023:
      return "object dictionary not present or dynamic generation failed";
    case 0x08000024:
      return "no data available";
  }
  return "unknown abort code";
}

const char* value_type_name(ValueType t) noexcept {
  switch (t) {
    case ValueType::u8:
      return "u8";
    case ValueType::i8:
      return "i8";
    case ValueType::u16:
      return "u16";
    case ValueType::i16:
      return "i16";
    case ValueType::u32:
      return "u32";
    case ValueType::i32:
      return "i32";
    case ValueType::bit:
      return "bit";
  }
  return "?";
}

bool parse_value_type(const std::string& name, ValueType& out) noexcept {
  for (ValueType t :
       {ValueType::u8, ValueType::i8, ValueType::u16, ValueType::i16, ValueType::u32, ValueType::i32, ValueType::bit})
    if (name == value_type_name(t)) {
      out = t;
      return true;
    }
  return false;
}

int value_bits(ValueType t) noexcept {
  switch (t) {
    case ValueType::u8:
    case ValueType::i8:
      return 8;
    case ValueType::u16:
    case ValueType::i16:
      return 16;
    case ValueType::u32:
    case ValueType::i32:
      return 32;
    case ValueType::bit:
      return 1;
  }
  return 0;
}

TpdoMaps cia401_default_mapping(int node, int analog_inputs, int digital_groups) {
  TpdoMaps t;
  for (int n = 1; n <= tpdo_count; ++n) t[std::size_t(n - 1)].cob_id = default_tpdo_cob_id(n, node);
  for (int g = 1; g <= digital_groups && g <= max_mapped; ++g)
    t[0].mapped.push_back({object_digital_inputs, std::uint8_t(g), 8});
  for (int a = 1; a <= analog_inputs && a <= 12; ++a)
    t[std::size_t(1 + (a - 1) / 4)].mapped.push_back({object_analog_inputs, std::uint8_t(a), 16});
  for (Tpdo& p : t) p.valid = !p.mapped.empty();
  return t;
}

std::vector<ChannelSpec> cia401_channels(const std::vector<int>& analog, const std::vector<int>& switches, double scale,
                                         double offset, double switch_counts) {
  std::vector<ChannelSpec> specs;
  for (std::size_t k = 0; k < analog.size(); ++k) {
    if (analog[k] < 0) continue;
    ChannelSpec s;
    s.channel = analog[k];
    s.object = object_analog_inputs;
    s.sub = std::uint8_t(k + 1);
    s.scale = scale;
    s.offset = offset;
    specs.push_back(s);
  }
  for (std::size_t k = 0; k < switches.size(); ++k) {
    if (switches[k] < 0) continue;
    ChannelSpec s;
    s.channel = switches[k];
    s.object = object_digital_inputs;
    s.sub = std::uint8_t(1 + k / 8);
    s.bit = int(k % 8);
    s.scale = switch_counts;
    specs.push_back(s);
  }
  return specs;
}

ChannelMap resolve_channel(int node, const ChannelSpec& spec, const TpdoMaps& tpdos) {
  const std::string where =
      "canopen: node " + std::to_string(node) + ": channel " + std::to_string(spec.channel) + ": ";
  auto fail = [&](const std::string& reason) { throw std::invalid_argument(where + reason); };
  if (!device::channel_valid(spec.channel)) fail("not an A/D channel 0..31");
  if (spec.bit < -1 || spec.bit > 7) fail("bit " + std::to_string(spec.bit) + ": must be 0..7");
  ChannelMap m;
  m.channel = spec.channel;
  m.node = node;
  m.scale = spec.scale;
  m.offset = spec.offset;
  m.bit = spec.bit;
  int bits = 0;
  if (spec.object != 0) {
    std::string mapped;
    for (int n = 1; n <= tpdo_count && bits == 0; ++n) {
      const Tpdo& p = tpdos[std::size_t(n - 1)];
      if (!p.valid) continue;
      mapped += " (TPDO" + std::to_string(n) + " " + hex(p.cob_id, 3) + ":";
      int at = 0;
      for (const MappedObject& o : p.mapped) {
        mapped += " " + hex(o.object, 4) + "/" + std::to_string(o.sub);
        if (o.object == spec.object && o.sub == spec.sub && bits == 0) {
          m.cob_id = p.cob_id;
          m.byte = at / 8;
          bits = o.bits;
          if (at % 8 != 0)
            fail("object " + hex(spec.object, 4) + " sub " + std::to_string(spec.sub) +
                 " starts inside a byte of TPDO" + std::to_string(n));
        }
        at += o.bits;
      }
      mapped += ")";
    }
    if (bits == 0)
      fail("object " + hex(spec.object, 4) + " sub " + std::to_string(spec.sub) +
           " is not in a valid TPDO of the node" + (mapped.empty() ? std::string(" (no TPDO valid)") : mapped));
  } else {
    if (spec.pdo != 0) {
      if (spec.pdo < 1 || spec.pdo > tpdo_count) fail("pdo " + std::to_string(spec.pdo) + ": must be 1..4");
      m.cob_id = tpdos[std::size_t(spec.pdo - 1)].cob_id;
    } else {
      m.cob_id = spec.cob_id;
    }
    if (m.cob_id == 0 || m.cob_id > CAN_SFF_MASK) fail("no pdo (1..4) or cob_id (0x1..0x7ff) given");
    if (spec.byte < 0 || spec.byte > 7) fail("byte " + std::to_string(spec.byte) + ": must be 0..7");
    m.byte = spec.byte;
  }
  m.type = spec.bit >= 0                         ? ValueType::bit
           : spec.type_given || spec.object == 0 ? spec.type
           : bits == 8                           ? ValueType::u8
           : bits == 32                          ? ValueType::i32
                                                 : ValueType::i16;
  if (spec.object != 0 && spec.bit < 0 && bits != value_bits(m.type))
    fail("object " + hex(spec.object, 4) + " sub " + std::to_string(spec.sub) + " is mapped with " +
         std::to_string(bits) + " bits, type " + value_type_name(m.type) + " has " +
         std::to_string(value_bits(m.type)));
  const int end = m.type == ValueType::bit ? m.byte + 1 : m.byte + value_bits(m.type) / 8;
  if (end > 8)
    fail("type " + std::string(value_type_name(m.type)) + " at byte " + std::to_string(m.byte) +
         " goes beyond the 8 bytes of a PDO");
  return m;
}

double decode_value(const std::uint8_t* data, int byte, int bit, ValueType type, bool& overflow) noexcept {
  overflow = false;
  const std::uint8_t* p = data + byte;
  switch (type) {
    case ValueType::bit:
      return double(p[0] >> (bit & 7) & 1);
    case ValueType::u8:
      return p[0];
    case ValueType::i8:
      return std::int8_t(p[0]);
    case ValueType::u16: {
      const std::uint32_t v = get_le(p, 2);
      overflow = v == 0xFFFF;
      return v;
    }
    case ValueType::i16: {
      const std::int16_t v = std::int16_t(get_le(p, 2));
      overflow = v == INT16_MAX || v == INT16_MIN;
      return v;
    }
    case ValueType::u32: {
      const std::uint32_t v = get_le(p, 4);
      overflow = v == 0xFFFFFFFFu;
      return v;
    }
    case ValueType::i32: {
      const std::int32_t v = std::int32_t(get_le(p, 4));
      overflow = v == INT32_MAX || v == INT32_MIN;
      return v;
    }
  }
  return 0;
}

void encode_value(std::uint8_t* data, int byte, int bit, ValueType type, std::int64_t value) noexcept {
  std::uint8_t* p = data + byte;
  if (type == ValueType::bit) {
    p[0] = std::uint8_t((p[0] & ~(1u << (bit & 7))) | (value & 1) << (bit & 7));
    return;
  }
  for (int i = 0; i < value_bits(type) / 8; ++i) p[i] = std::uint8_t(std::uint64_t(value) >> (8 * i));
}

std::string format_event(const CanOpenEvent& e) {
  const std::string node = "canopen: node " + std::to_string(e.node) + ": ";
  char b[200];
  switch (e.kind) {
    case CanOpenEvent::Kind::heartbeat_lost:
      std::snprintf(b, sizeof b, "no heartbeat for %lld ms (producer time %lld ms): its channels are missing",
                    static_cast<long long>(e.silent_ns / 1'000'000),
                    static_cast<long long>(e.heartbeat_ns / 1'000'000));
      return node + b;
    case CanOpenEvent::Kind::state:
      if (e.state == NmtState::operational) return node + "operational: its channels are back";
      return node + "NMT state " + nmt_state_name(e.state) + ": its channels are missing";
    case CanOpenEvent::Kind::emcy: {
      std::snprintf(b, sizeof b, "EMCY 0x%04x (%s), error register 0x%02x, vendor %02x %02x %02x %02x %02x",
                    e.emcy.code, emcy_class_name(e.emcy.code), e.emcy.error_register, e.emcy.vendor[0],
                    e.emcy.vendor[1], e.emcy.vendor[2], e.emcy.vendor[3], e.emcy.vendor[4]);
      return "canopen: node " + std::to_string(e.emcy.node) + ": " + b;
    }
    case CanOpenEvent::Kind::bus_off:
      return "canopen: bus-off (error frame): no samples until the controller restarts";
    case CanOpenEvent::Kind::bus_on:
      return "canopen: the bus works again after bus-off";
    case CanOpenEvent::Kind::dropped:
      return "canopen: the kernel dropped " + std::to_string(e.count) +
             " frame(s) on a full socket queue (SO_RXQ_OVFL): the loop did not read in time";
    case CanOpenEvent::Kind::late_pdos:
      return "canopen: " + std::to_string(e.count) +
             " TPDO(s) came after their SYNC's sample was taken (a node slower than the loop?)";
  }
  return node + "?";
}

bool EventRing::push(const CanOpenEvent& e) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= capacity) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  ring_[head % capacity] = e;
  head_.store(head + 1, std::memory_order_release);
  return true;
}

bool EventRing::pop(CanOpenEvent& e) noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  if (tail == head_.load(std::memory_order_acquire)) return false;
  e = ring_[tail % capacity];
  tail_.store(tail + 1, std::memory_order_release);
  return true;
}

CanOpenDecoder::CanOpenDecoder(const DecoderConfig& config, std::int64_t now_ns)
    : sync_(config.sync), max_age_ns_(config.max_age_ns) {
  auto fail = [](const std::string& reason) { throw std::invalid_argument("canopen: " + reason); };
  if (config.nodes.size() > std::size_t(max_nodes)) fail("at most " + std::to_string(max_nodes) + " nodes");
  if (config.channels.empty()) fail("no channel mapped");
  for (const DecoderConfig::Node& n : config.nodes) {
    if (n.id < 1 || n.id > 127) fail("node " + std::to_string(n.id) + ": a node id is 1..127");
    if (node_index(n.id) >= 0) fail("node " + std::to_string(n.id) + " given twice");
    NodeState& s = nodes_[std::size_t(node_count_++)];
    s.id = n.id;
    s.heartbeat_ns = n.heartbeat_ns;
    s.last_heartbeat = now_ns;
    // A supervised node is operational once its heartbeat says so; another is taken to be.
    s.state = n.heartbeat_ns > 0 ? NmtState::unknown : NmtState::operational;
  }
  for (const ChannelMap& m : config.channels) {
    if (!device::channel_valid(m.channel)) fail("channel " + std::to_string(m.channel) + ": not 0..31");
    for (int i = 0; i < channel_count_; ++i)
      if (channels_[std::size_t(i)].map.channel == m.channel)
        fail("channel " + std::to_string(m.channel) + " mapped twice");
    const int ni = node_index(std::uint8_t(m.node));
    if (ni < 0) fail("channel " + std::to_string(m.channel) + ": node " + std::to_string(m.node) + " not configured");
    int p = 0;
    while (p < pdo_count_ && pdos_[std::size_t(p)].cob_id != m.cob_id) ++p;
    if (p == pdo_count_) {
      if (pdo_count_ == max_pdos) fail("more than " + std::to_string(max_pdos) + " PDOs");
      pdos_[std::size_t(pdo_count_++)].cob_id = m.cob_id;
      pdos_[std::size_t(p)].node_index = ni;
    } else if (pdos_[std::size_t(p)].node_index != ni) {
      fail("COB-ID " + hex(m.cob_id, 3) + " mapped for two nodes");
    }
    const int end = m.type == ValueType::bit ? m.byte + 1 : m.byte + value_bits(m.type) / 8;
    if (end > pdos_[std::size_t(p)].min_len) pdos_[std::size_t(p)].min_len = end;
    Channel& c = channels_[std::size_t(channel_count_++)];
    c.map = m;
    c.pdo = p;
  }
  all_ = (std::uint64_t(1) << pdo_count_) - 1;
}

int CanOpenDecoder::node_index(std::uint8_t id) const noexcept {
  for (int i = 0; i < node_count_; ++i)
    if (nodes_[std::size_t(i)].id == id) return i;
  return -1;
}

void CanOpenDecoder::push(const canfd_frame& f, bool fd, std::int64_t t_ns) noexcept {
  const bool was_off = bus_off();
  if (f.can_id & CAN_ERR_FLAG) {
    apply_error_frame(f, counters_.bus);
    ++counters_.source.error_frames;
    counters_.source.bus_off = counters_.bus.bus_offs;
    if (bus_off() != was_off)
      events_.push(event(was_off ? CanOpenEvent::Kind::bus_on : CanOpenEvent::Kind::bus_off, 0, t_ns));
    return;
  }
  std::uint8_t node = 0;
  NmtState state;
  if (decode_heartbeat(f, node, state)) {
    if (node_index(node) >= 0) return heartbeat(node, state, t_ns);
    ++counters_.source.foreign;
    return;
  }
  Emcy emcy;
  if (decode_emcy(f, emcy)) {
    if (node_index(emcy.node) < 0) {
      ++counters_.source.foreign;
      return;
    }
    ++counters_.emcy;
    CanOpenEvent e = event(CanOpenEvent::Kind::emcy, emcy.node, t_ns);
    e.emcy = emcy;
    events_.push(e);
    return;
  }
  if (!plain(f)) {
    ++counters_.source.foreign;
    return;
  }
  const std::uint32_t id = sff_id(f);
  int p = 0;
  while (p < pdo_count_ && pdos_[std::size_t(p)].cob_id != id) ++p;
  if (p == pdo_count_) {
    ++counters_.source.foreign;
    return;
  }
  Pdo& pdo = pdos_[std::size_t(p)];
  if (fd || f.len < pdo.min_len || f.len > 8) {
    ++counters_.malformed;
    ++counters_.source.error_frames;
    return;
  }
  if (bus_heard(counters_.bus)) events_.push(event(CanOpenEvent::Kind::bus_on, 0, t_ns));
  const std::uint64_t bit = std::uint64_t(1) << p;
  // SYNC mode: a TPDO received before this sample's SYNC answers an earlier one (it was
  // held up, by bus errors or a restart): late, never part of this sample.
  if (sync_ && (!open_ || t_ns < sample_t_)) {
    ++counters_.source.late;
    ++late_;
    if (t_ns - late_event_t_ >= 1'000'000'000) {
      CanOpenEvent e = event(CanOpenEvent::Kind::late_pdos, 0, t_ns);
      e.count = late_ - late_reported_;
      if (events_.push(e)) late_reported_ = late_;
      late_event_t_ = t_ns;
    }
    return;
  }
  if (arrived_ & bit) ++counters_.superseded;
  std::copy(f.data, f.data + 8, pdo.data.begin());
  pdo.t_ns = t_ns;
  pdo.seen = true;
  arrived_ |= bit;
  if (!sync_ && t_ns > sample_t_) sample_t_ = t_ns;
}

void CanOpenDecoder::heartbeat(std::uint8_t id, NmtState state, std::int64_t t_ns) noexcept {
  NodeState& n = nodes_[std::size_t(node_index(id))];
  n.last_heartbeat = t_ns;
  const bool was_ok = !n.silent && n.state == NmtState::operational;
  n.silent = false;
  if (state == NmtState::boot_up) booted_ |= 1u << node_index(id);
  if (state == n.state && !(state == NmtState::operational && !was_ok)) return;
  const bool first = n.state == NmtState::unknown && state == NmtState::operational;
  n.state = state;
  if (first) return;  // the start-up, not news
  if (state != NmtState::operational) ++counters_.not_operational;
  CanOpenEvent e = event(CanOpenEvent::Kind::state, id, t_ns);
  e.state = state;
  events_.push(e);
}

void CanOpenDecoder::supervise(std::int64_t now_ns) noexcept {
  for (int i = 0; i < node_count_; ++i) {
    NodeState& n = nodes_[std::size_t(i)];
    if (n.heartbeat_ns <= 0 || n.silent) continue;
    const std::int64_t silent = now_ns - n.last_heartbeat;
    if (silent <= n.heartbeat_ns + n.heartbeat_ns / 2) continue;
    n.silent = true;
    ++counters_.heartbeat_lost;
    CanOpenEvent e = event(CanOpenEvent::Kind::heartbeat_lost, n.id, now_ns);
    e.silent_ns = silent;
    e.heartbeat_ns = n.heartbeat_ns;
    events_.push(e);
  }
}

bool CanOpenDecoder::node_ok(std::uint8_t id) const noexcept {
  const int i = node_index(id);
  return i >= 0 && !nodes_[std::size_t(i)].silent && nodes_[std::size_t(i)].state == NmtState::operational;
}

std::uint32_t CanOpenDecoder::take_booted() noexcept {
  const std::uint32_t b = booted_;
  booted_ = 0;
  return b;
}

void CanOpenDecoder::begin_sample(std::int64_t t_ns) noexcept {
  arrived_ = 0;
  sample_t_ = t_ns;
  open_ = true;
}

void CanOpenDecoder::take(device::Frame& out) noexcept {
  out = device::Frame{};
  out.seq = seq_++;
  out.t_mono_ns = sample_t_;
  for (int i = 0; i < channel_count_; ++i) {
    Channel& c = channels_[std::size_t(i)];
    const Pdo& pdo = pdos_[std::size_t(c.pdo)];
    const bool fresh = (arrived_ >> c.pdo & 1) || (!sync_ && pdo.seen && sample_t_ - pdo.t_ns <= max_age_ns_);
    if (!node_ok(std::uint8_t(c.map.node))) {
      c.status = ChannelStatus::missing;
    } else if (fresh) {
      bool overflow = false;
      const double v = decode_value(pdo.data.data(), c.map.byte, c.map.bit, c.map.type, overflow);
      c.value = c.map.scale * v + c.map.offset;
      c.status = overflow ? ChannelStatus::out_of_range : ChannelStatus::ok;
    } else if (c.status == ChannelStatus::ok) {
      c.status = ChannelStatus::stale;
    }
    out.counts[std::size_t(c.map.channel)] = c.status == ChannelStatus::missing ? 0 : c.value;
    out.status[std::size_t(c.map.channel)] = c.status;
  }
  ++counters_.source.frames;
  if (arrived_ != all_) ++counters_.partial;
  arrived_ = 0;
  if (sync_) open_ = false;
}

}  // namespace parakin::drivers::canopen
