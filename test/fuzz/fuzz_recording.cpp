// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: hcd recordings (drivers/replay, recording.hpp; docs/protocol.md,
// "Recording format") on arbitrary bytes. The first byte says what to repair in the rest
// before it is read, so that the fuzzer reaches past the header and the checksums: bit 0
// writes a good header (magic, version 1, record size 312; the rate from the input), bit 1
// gives every whole record its correct checksum. parse_recording then throws exactly when
// the header is not a version-1 one (a one-line message naming the input); otherwise its
// frames are the records whose checksum matches and whose statuses are valid, in file
// order, each re-encoding to its record's bytes, and its error is empty exactly when every
// record is good and there is no torn tail (else one line naming the input).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/stream/packet.hpp"

namespace {

using namespace parakin;
using drivers::recording_header_size;
using drivers::recording_record_size;

constexpr std::size_t checked_size = recording_record_size - 8;

std::uint64_t checksum(const std::uint8_t* record) {
  return stream::fnv1a64(reinterpret_cast<const char*>(record), checked_size);
}

bool good_record(const std::uint8_t* record) {
  if (stream::detail::get_le<std::uint64_t>(record, checked_size) != checksum(record)) return false;
  for (int c = 0; c < device::max_channels; ++c)
    if (record[272 + c] > std::uint8_t(device::ChannelStatus::out_of_range)) return false;
  return true;
}

bool one_line_about_input(const std::string& s) {
  return s.rfind("rec: ", 0) == 0 && s.find('\n') == std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t repair = data[0];
  std::vector<std::uint8_t> bytes(data + 1, data + size);
  if ((repair & 1) && bytes.size() >= recording_header_size) {
    const std::uint8_t header[8] = {'P', 'K', 'R', 'C', 1, 0, 0, 0};
    std::memcpy(bytes.data(), header, 8);
    stream::detail::put_le(bytes.data(), 12, std::uint32_t(recording_record_size));
  }
  const std::size_t whole =
      bytes.size() < recording_header_size ? 0 : (bytes.size() - recording_header_size) / recording_record_size;
  if (repair & 2)
    for (std::size_t k = 0; k < whole; ++k) {
      std::uint8_t* record = bytes.data() + recording_header_size + k * recording_record_size;
      stream::detail::put_le(record, checked_size, checksum(record));
    }

  const bool header_ok = bytes.size() >= recording_header_size && std::memcmp(bytes.data(), "PKRC", 4) == 0 &&
                         stream::detail::get_le<std::uint32_t>(bytes.data(), 4) == 1 &&
                         stream::detail::get_le<std::uint32_t>(bytes.data(), 12) == recording_record_size;
  drivers::Recording r;
  try {
    r = drivers::parse_recording(bytes.data(), bytes.size(), "rec");
  } catch (const std::runtime_error& e) {
    FUZZ_CHECK(!header_ok);
    FUZZ_CHECK(one_line_about_input(e.what()));
    return 0;
  }
  FUZZ_CHECK(header_ok);
  FUZZ_CHECK(r.rate_hz == stream::detail::get_le<std::uint32_t>(bytes.data(), 8));

  std::size_t next = 0, bad = 0;
  std::uint8_t encoded[recording_record_size];
  for (std::size_t k = 0; k < whole; ++k) {
    const std::uint8_t* record = bytes.data() + recording_header_size + k * recording_record_size;
    if (!good_record(record)) {
      ++bad;
      continue;
    }
    FUZZ_CHECK(next < r.frames.size());
    drivers::encode_record(r.frames[next++], encoded);
    FUZZ_CHECK(std::memcmp(encoded, record, recording_record_size) == 0);
  }
  FUZZ_CHECK(next == r.frames.size() && next + bad == whole);
  const bool torn =
      bytes.size() > recording_header_size && (bytes.size() - recording_header_size) % recording_record_size != 0;
  FUZZ_CHECK(r.error.empty() == (bad == 0 && !torn));
  if (!r.error.empty()) FUZZ_CHECK(one_line_about_input(r.error));
  return 0;
}
