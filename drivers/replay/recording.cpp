// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/recording.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "parakin/stream/packet.hpp"

namespace parakin::drivers {
namespace {

using stream::detail::get_le;
using stream::detail::put_le;
constexpr unsigned char recording_magic[4] = {'P', 'K', 'R', 'C'};
constexpr std::uint32_t recording_version = 1;
constexpr std::size_t checked_size = recording_record_size - 8;

std::uint64_t checksum(const unsigned char* in) noexcept {
  return stream::fnv1a64(reinterpret_cast<const char*>(in), checked_size);
}

std::string errno_text(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

}  // namespace

void encode_record(const device::Frame& f, unsigned char* out) noexcept {
  put_le(out, 0, f.seq);
  put_le(out, 8, std::uint64_t(f.t_mono_ns));
  for (int c = 0; c < device::max_channels; ++c) stream::detail::put_f64(out, 16 + 8 * std::size_t(c), f.counts[c]);
  for (int c = 0; c < device::max_channels; ++c) out[272 + c] = std::uint8_t(f.status[c]);
  put_le(out, checked_size, checksum(out));
}

bool decode_record(const unsigned char* in, device::Frame& f) noexcept {
  if (get_le<std::uint64_t>(in, checked_size) != checksum(in)) return false;
  f.seq = get_le<std::uint64_t>(in, 0);
  f.t_mono_ns = std::int64_t(get_le<std::uint64_t>(in, 8));
  for (int c = 0; c < device::max_channels; ++c) f.counts[c] = stream::detail::get_f64(in, 16 + 8 * std::size_t(c));
  for (int c = 0; c < device::max_channels; ++c) {
    if (in[272 + c] > std::uint8_t(device::ChannelStatus::out_of_range)) return false;
    f.status[c] = device::ChannelStatus(in[272 + c]);
  }
  return true;
}

bool is_recording_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char m[4] = {};
  return in.read(m, 4) && std::memcmp(m, recording_magic, 4) == 0;
}

Recording read_recording(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(errno_text("cannot open", path));
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_recording(bytes.data(), bytes.size(), path);
}

Recording parse_recording(const unsigned char* data, std::size_t size, const std::string& source) {
  if (size < recording_header_size || std::memcmp(data, recording_magic, 4) != 0)
    throw std::runtime_error(source + ": not an hcd recording (no PKRC header)");
  if (get_le<std::uint32_t>(data, 4) != recording_version)
    throw std::runtime_error(source + ": recording version " + std::to_string(get_le<std::uint32_t>(data, 4)) +
                             " not supported (1 is)");
  if (get_le<std::uint32_t>(data, 12) != recording_record_size)
    throw std::runtime_error(source + ": record size " + std::to_string(get_le<std::uint32_t>(data, 12)) +
                             " is not 312");
  Recording r;
  r.rate_hz = get_le<std::uint32_t>(data, 8);
  const std::size_t body = size - recording_header_size;
  const std::size_t whole = body / recording_record_size;
  r.frames.reserve(whole);
  // Records are fixed-size and checked one by one: a corrupt one is skipped (its frame
  // shows as lost input), the rest are used.
  std::size_t corrupt = 0, first_corrupt = 0;
  for (std::size_t k = 0; k < whole; ++k) {
    device::Frame f;
    if (decode_record(data + recording_header_size + k * recording_record_size, f)) {
      r.frames.push_back(f);
    } else if (corrupt++ == 0) {
      first_corrupt = k;
    }
  }
  std::string problems;
  if (corrupt > 0)
    problems = std::to_string(corrupt) + " record(s) with a checksum mismatch skipped, the first record " +
               std::to_string(first_corrupt) + " (byte " +
               std::to_string(recording_header_size + first_corrupt * recording_record_size) + ")";
  if (body % recording_record_size != 0)
    problems += (problems.empty() ? "" : "; ") + std::string("torn tail: record ") + std::to_string(whole) + " has " +
                std::to_string(body % recording_record_size) + " of 312 bytes";
  if (!problems.empty())
    r.error = source + ": " + problems + "; " + std::to_string(r.frames.size()) + " of " +
              std::to_string(whole + (body % recording_record_size != 0)) + " records used";
  return r;
}

RecordingWriter::RecordingWriter(const std::string& path, unsigned rate_hz, std::size_t capacity) : path_(path) {
  std::size_t n = 1;
  while (n < capacity) n <<= 1;
  ring_.resize(n);
  mask_ = n - 1;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(errno_text("cannot create recording", path));
  unsigned char header[recording_header_size];
  std::memcpy(header, recording_magic, 4);
  put_le(header, 4, recording_version);
  put_le(header, 8, std::uint32_t(rate_hz));
  put_le(header, 12, std::uint32_t(recording_record_size));
  if (::write(fd_, header, sizeof header) != ssize_t(sizeof header)) {
    const std::string message = errno_text("cannot write recording", path);
    ::close(fd_);
    throw std::runtime_error(message);
  }
  thread_ = std::thread([this] { run(); });
}

RecordingWriter::~RecordingWriter() { stop(); }

bool RecordingWriter::push(const device::Frame& f) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) > mask_) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  ring_[head & mask_] = f;
  head_.store(head + 1, std::memory_order_release);
  return true;
}

std::size_t RecordingWriter::drain(std::vector<unsigned char>& buffer) {
  const std::size_t head = head_.load(std::memory_order_acquire);
  std::size_t tail = tail_.load(std::memory_order_relaxed);
  std::size_t n = 0;
  while (tail != head) {
    const std::size_t batch = std::min<std::size_t>(head - tail, buffer.size() / recording_record_size);
    for (std::size_t k = 0; k < batch; ++k)
      encode_record(ring_[(tail + k) & mask_], buffer.data() + k * recording_record_size);
    tail_.store(tail + batch, std::memory_order_release);
    tail += batch;
    std::size_t off = 0, len = batch * recording_record_size;
    while (off < len && error_.load() == 0) {
      const ssize_t w = ::write(fd_, buffer.data() + off, len - off);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0)
        error_.store(errno);
      else
        off += std::size_t(w);
    }
    if (error_.load() == 0) written_.fetch_add(batch, std::memory_order_relaxed);
    n += batch;
  }
  return n;
}

void RecordingWriter::run() {
  // Records leave the process every 20 ms at most: a kill -9 loses no more than that.
  std::vector<unsigned char> buffer(256 * recording_record_size);
  while (!stopping_.load(std::memory_order_acquire)) {
    if (drain(buffer) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  drain(buffer);
}

void RecordingWriter::stop() {
  if (fd_ < 0) return;
  stopping_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (::fsync(fd_) != 0 && error_.load() == 0) error_.store(errno);
  ::close(fd_);
  fd_ = -1;
}

}  // namespace parakin::drivers
