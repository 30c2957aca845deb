// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// hcd's raw recording: an append-only file of fixed-size, individually checksummed records
/// of device frames (docs/protocol.md, "Recording format"), so a kill -9 loses at most the
/// writer's last buffer and a torn or corrupt tail is detected on read.
///   header  16 bytes: "PKRC" | u32 version = 1 | u32 rate_hz | u32 record size = 312
///   record 312 bytes: u64 seq | i64 t_mono_ns | 32 x f64 counts | 32 x u8 status |
///                     u64 FNV-1a 64 of the 304 bytes before it
/// All little-endian. RecordingWriter takes frames from the loop through a lock-free
/// single-producer single-consumer ring (push() is real-time safe) and writes them from its
/// own thread; everything else here is setup-time code (allocates, throws).

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "parakin/device/frame.hpp"

namespace parakin::drivers {

/// Bytes of the file header and of each record (recording.hpp).
///@{
inline constexpr std::size_t recording_header_size = 16;
inline constexpr std::size_t recording_record_size = 312;
///@}

/// Encodes one record (312 bytes at `out`). Real-time safe.
void encode_record(const device::Frame& f, unsigned char* out) noexcept;
/// Decodes one record; false if its checksum does not match.
bool decode_record(const unsigned char* in, device::Frame& f) noexcept;

/// A recording read back: the frames of its good prefix, and what stopped the read early
/// ("" if the whole file was good), one line naming the file, the record and the reason.
struct Recording {
  unsigned rate_hz = 0;               ///< the sample rate in the header, Hz
  std::vector<device::Frame> frames;  ///< in file order, as recorded (seq, t_mono_ns kept)
  std::string error;                  ///< "" or the one-line reason the read stopped early
};

/// True if the file at `path` starts with the recording magic (else it is taken as a CSV).
bool is_recording_file(const std::string& path);
/// Reads a recording. Throws std::runtime_error if the file cannot be opened or its header is
/// not a recording's; a torn tail ends the read, a corrupt record is skipped, and both are
/// reported in `error`.
Recording read_recording(const std::string& path);
/// The same, on a recording's bytes already in memory; `source` (usually the path) names it
/// in errors.
Recording parse_recording(const unsigned char* data, std::size_t size, const std::string& source);

/// Appends frames to a new recording file from a writer thread.
class RecordingWriter {
 public:
  /// Creates `path` (truncating), writes the header and starts the writer thread; the ring
  /// holds `capacity` frames (rounded up to a power of two). Throws std::runtime_error.
  RecordingWriter(const std::string& path, unsigned rate_hz, std::size_t capacity = 8192);
  ~RecordingWriter();  ///< stop()
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Queues a frame; false (and counted in dropped()) if the ring is full. Real-time safe,
  /// lock-free, wait-free.
  bool push(const device::Frame& f) noexcept;
  /// Drains the ring, flushes, fsyncs and closes the file; joins the thread. Idempotent.
  void stop();

  /// Frames written to the file so far, and frames push() refused on a full ring. Any thread.
  ///@{
  std::uint64_t written() const noexcept { return written_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  ///@}
  /// The first write error (errno), 0 if none.
  int error() const noexcept { return error_.load(std::memory_order_relaxed); }
  /// The file written, as given to the constructor.
  const std::string& path() const noexcept { return path_; }

 private:
  void run();
  std::size_t drain(std::vector<unsigned char>& buffer);

  std::string path_;
  int fd_ = -1;
  std::vector<device::Frame> ring_;
  std::size_t mask_;
  alignas(64) std::atomic<std::size_t> head_{0};  ///< next slot the producer writes
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< next slot the consumer reads
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> written_{0}, dropped_{0};
  std::atomic<int> error_{0};
  std::thread thread_;
};

}  // namespace parakin::drivers
