// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/socketcan: the A/D module's frame layout on CAN (docs/can-frame-layout.md) as a
/// pure codec: no sockets, no clock (times are passed in). Frames are the kernel's
/// `struct canfd_frame` (a classic frame is read into one as well), so the backend hands
/// over what recvmsg() gave it.
///
/// Classic CAN: part k of a sample is frame ID base_id + k, payload `u8 seq | 3 x u16 LE
/// counts` (the last part carries what is left: length 1 + 2n). CAN FD: one frame, ID
/// base_id, `u8 seq | n x u16 LE counts`, zero-padded to a valid FD length. `seq` is the
/// module's sample counter modulo 256, the same in every part of one sample.
///
/// Configure (CanLayout::validate, CanDecoder's constructor) may throw; encoding and
/// decoding are noexcept, allocation-free and bounded: real-time safe.

#include <linux/can.h>

#include <array>
#include <cstdint>

#include "parakin/device/frame.hpp"
#include "parakin/device/source.hpp"

namespace parakin::drivers {

/// Channels per classic part: three u16 after the sequence byte fill 7 of the 8 bytes.
inline constexpr int can_channels_per_part = 3;
/// At most ceil(32 / 3) classic parts per sample.
inline constexpr int can_max_parts = (device::max_channels + can_channels_per_part - 1) / can_channels_per_part;
/// Channels one CAN FD frame can carry: (64 - 1) / 2.
inline constexpr int can_fd_max_channels = (CANFD_MAX_DLEN - 1) / 2;

/// Where the module's channels sit on the bus. Defaults: the RSI hand controller's 14
/// channels (pots ch18..26, switches ch27..31, Table D.1) from ID 0x180 at 1 kHz.
struct CanLayout {
  std::uint32_t base_id = 0x180;   ///< CAN ID of part 0; part k is base_id + k
  bool extended_id = false;        ///< 29-bit IDs instead of 11-bit
  bool fd = false;                 ///< every channel in one CAN FD frame
  int first_channel = 18;          ///< A/D channel of the first value on the wire
  int channel_count = 14;          ///< consecutive channels carried
  std::uint16_t max_count = 4095;  ///< readings above are out_of_range (0xFFFF: "no reading")
  /// The module's sample period, ns. A sample whose parts do not all arrive within 1.5
  /// periods of its first is closed with the missing channels stale (so a part overtaken by
  /// the next sample's first frame is still in time); it also resolves the 8-bit sequence
  /// after a silence longer than 64 periods.
  std::int64_t sample_period_ns = 1'000'000;

  /// Frames per sample: ceil(channel_count / 3) classic, 1 for CAN FD.
  int parts() const noexcept { return fd ? 1 : (channel_count + can_channels_per_part - 1) / can_channels_per_part; }
  /// Channels carried by part `part`.
  int channels_in(int part) const noexcept {
    if (fd) return channel_count;
    const int rest = channel_count - part * can_channels_per_part;
    return rest < can_channels_per_part ? rest : can_channels_per_part;
  }
  /// Payload length of part `part`, bytes (CAN FD: rounded up to a valid FD length).
  int payload_bytes(int part) const noexcept;
  /// `can_id` of part `part` as the kernel writes it (with CAN_EFF_FLAG for 29-bit IDs).
  canid_t can_id(int part) const noexcept {
    return canid_t(base_id + std::uint32_t(part)) | (extended_id ? CAN_EFF_FLAG : 0u);
  }
  /// Throws std::invalid_argument with one line naming the field and the reason.
  void validate() const;
};

/// Readings as the module sends them, indexed by A/D channel.
using RawCounts = std::array<std::uint16_t, device::max_channels>;

/// A device::Frame's counts as the module would send them: rounded, clamped to 0..0xFFFE;
/// channels not ok in `f` become 0xFFFF ("no reading").
RawCounts raw_counts_from_frame(const device::Frame& f) noexcept;

/// Part `part` of sample `seq` (its low 8 bits go on the wire). For tests and simulated
/// modules. Real-time safe.
void encode_part(const CanLayout& layout, int part, std::uint64_t seq, const RawCounts& counts,
                 canfd_frame& out) noexcept;

/// A CAN backend's bus before any error frame: error-active, nothing counted.
inline constexpr device::BusCounters bus_at_open{device::BusState::error_active};

/// One kernel error frame (CAN_ERR_FLAG, linux/can/error.h) applied to `bus`, the one
/// place both CAN backends read error frames: counted in error_frames. CAN_ERR_CRTL: data[1]
/// names the controller's new state (a passive bit: error-passive; else a warning bit:
/// error-warning; else CAN_ERR_CRTL_ACTIVE: error-active) and its RX/TX buffer overflows
/// (controller_overflows). CAN_ERR_BUSOFF: bus-off. CAN_ERR_RESTARTED: a restart, and
/// error-active. Entries into warning, passive and bus-off are counted when the state rises
/// to them (a repeated report counts once). Returns whether the state changed. Real-time safe.
bool apply_error_frame(const canfd_frame& f, device::BusCounters& bus) noexcept;

/// A good frame from the module after bus-off: the bus works, the controller is
/// error-active again (its restart's error frame was not seen). Real-time safe.
inline bool bus_heard(device::BusCounters& bus) noexcept {
  if (bus.state != device::BusState::bus_off) return false;
  bus.state = device::BusState::error_active;
  return true;
}

/// What the decoder has seen. `source` is what device::Source::counters() reports; the
/// rest say why a frame was not used as it came.
struct CanCounters {
  device::SourceCounters source;  ///< frames, lost, late, out_of_order, error_frames, bus_off, foreign
  std::uint64_t partial = 0;      ///< samples delivered with parts missing (those channels stale)
  std::uint64_t duplicates = 0;   ///< parts received a second time, ignored
  std::uint64_t malformed = 0;    ///< module IDs with a wrong length or frame type (also in source.error_frames)
  std::uint64_t resyncs = 0;      ///< sequence resolved from time after a long silence
  std::uint64_t overwritten = 0;  ///< decoded samples dropped because pop() was not called
  /// The bus as its error frames report it (apply_error_frame; rx_queue_dropped is the
  /// socket's, added by the source).
  device::BusCounters bus = bus_at_open;
};

/// Assembles device::Frames from a module's CAN frames; detects lost samples (sequence
/// gaps), parts that are missing, late (after their sample was closed), from the past
/// (out of order), duplicated, malformed or foreign, and the bus's state from its error
/// frames. A sample's channels come from that sample's parts only: a part of another
/// sample, or one lost with the frames the socket or the controller dropped, never fills
/// them (those channels are stale).
///
/// Two samples are assembled at once (the newest and the one before), so a part overtaken
/// by the next sample's first frame is still used. A sample is delivered when all its parts
/// are in, or closed as partial when a newer sample completes, a sample two newer starts,
/// or 1.5 sample periods have passed since its first part (missing channels stale: the last
/// value with status stale, or missing if never seen). Samples come out of pop() in
/// sequence order; Frame::seq is the module's counter extended to 64 bits and
/// Frame::t_mono_ns the arrival time of the sample's first part.
class CanDecoder {
 public:
  /// Validates `layout` (throws std::invalid_argument).
  explicit CanDecoder(const CanLayout& layout);

  /// Feeds one received frame; `fd`: it came as a CAN FD frame (CANFD_MTU bytes); `t_ns`:
  /// its arrival time (CLOCK_MONOTONIC; non-decreasing). Real-time safe.
  void push(const canfd_frame& f, bool fd, std::int64_t t_ns) noexcept;
  /// Closes the samples due at `now_ns` (1.5 periods after their first part). Real-time safe.
  void expire(std::int64_t now_ns) noexcept;
  /// When the oldest open sample expires (INT64_MAX: none open).
  std::int64_t next_expiry_ns() const noexcept;
  /// Takes the oldest decoded sample; false when none. Call after each push(): at most
  /// three samples become ready per push, four are kept. Real-time safe.
  bool pop(device::Frame& out) noexcept;
  /// Samples waiting in pop().
  int ready() const noexcept { return queue_size_; }
  /// Between an error frame reporting bus-off and one reporting a restart (or recovery to
  /// error-active, or a good module frame).
  bool bus_off() const noexcept { return counters_.bus.state == device::BusState::bus_off; }
  /// Counters since construction.
  const CanCounters& counters() const noexcept { return counters_; }
  /// The layout it decodes, as given to the constructor.
  const CanLayout& layout() const noexcept { return layout_; }

 private:
  enum class SlotState : std::uint8_t { empty, open, closed };
  struct Slot {
    SlotState state = SlotState::empty;
    std::uint64_t seq = 0;
    std::uint32_t received = 0;  ///< bit k: part k is in
    std::int64_t first_t = 0;
    RawCounts raw{};
  };
  struct Last {
    std::uint16_t value = 0;
    device::ChannelStatus status = device::ChannelStatus::missing;
  };
  static constexpr int queue_capacity = 4;

  void push_error(const canfd_frame& f) noexcept;
  void push_part(int part, const canfd_frame& f, std::int64_t t_ns) noexcept;
  void advance(std::uint64_t seq, std::int64_t t_ns) noexcept;
  void close_older_than(std::uint64_t seq) noexcept;
  void close(Slot& s) noexcept;
  std::int64_t expiry(const Slot& s) const noexcept;

  CanLayout layout_;
  std::uint32_t all_parts_ = 0;
  std::array<Slot, 2> slots_{};  ///< indexed by seq & 1
  std::array<Last, device::max_channels> last_{};
  std::array<device::Frame, queue_capacity> queue_{};
  int queue_head_ = 0, queue_size_ = 0;
  bool have_head_ = false;
  std::uint64_t head_ = 0;   ///< newest sequence seen
  std::int64_t last_t_ = 0;  ///< arrival of the newest accepted module frame
  CanCounters counters_;
};

}  // namespace parakin::drivers
