// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/replay: plays back an hcd recording (recording.hpp) or a counts-log CSV
/// (parakin/io/counts_log.hpp) as a device::Source. Paced by the loop, which runs at the
/// recorded rate or a chosen one; each read() returns the next frame unchanged (its recorded
/// seq and t_mono_ns), so the daemon reproduces the recorded run's packets. Loading
/// allocates and throws; read() is real-time safe.

#include <string>
#include <vector>

#include "parakin/device/source.hpp"

namespace parakin::drivers {

/// A log loaded for replay.
struct ReplayLog {
  std::vector<device::Frame> frames;  ///< every good frame, in file order
  double rate_hz = 0;   ///< recorded rate (recording header, or the median time_s step of a CSV); 0 unknown
  std::string warning;  ///< a torn or corrupt tail: the good prefix is in `frames`
};

/// Loads a recording or a CSV (told apart by the recording magic). Throws std::runtime_error
/// (CountsLogError for a malformed CSV) with a one-line message; an empty log is an error.
ReplayLog load_replay_log(const std::string& path);

/// A finite Source over loaded frames: read() returns them in order, then end_of_stream.
/// Counts gaps and backward steps in the recorded seq as lost and out_of_order.
class ReplaySource final : public device::Source {
 public:
  /// Takes the frames; `name` is what name() returns (e.g. "replay FILE").
  ReplaySource(std::vector<device::Frame> frames, std::string name)
      : frames_(std::move(frames)), name_(std::move(name)) {}

  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }
  device::ReadStatus read(std::int64_t, device::Frame& out) noexcept override {
    if (next_ >= frames_.size()) return device::ReadStatus::end_of_stream;
    const device::Frame& f = frames_[next_++];
    if (counters_.frames > 0 && f.seq > last_seq_ + 1) counters_.lost += f.seq - last_seq_ - 1;
    if (counters_.frames > 0 && f.seq <= last_seq_) ++counters_.out_of_order;
    last_seq_ = f.seq;
    ++counters_.frames;
    out = f;
    return device::ReadStatus::frame;
  }
  device::SourceCounters counters() const noexcept override { return counters_; }
  const char* name() const noexcept override { return name_.c_str(); }
  /// Frames in the log (read or not).
  std::size_t size() const noexcept { return frames_.size(); }

 private:
  std::vector<device::Frame> frames_;
  std::string name_;
  std::size_t next_ = 0;
  std::uint64_t last_seq_ = 0;
  device::SourceCounters counters_;
};

}  // namespace parakin::drivers
