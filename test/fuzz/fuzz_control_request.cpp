// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: hcd's control request parser (apps/hcd/request.hpp) on one request line,
// arbitrary bytes as Control::serve passes them (a line cut at its first newline). A request
// is one of the six, exactly as spelled; `invalid` exactly when an error is set, and then
// the error (the reply after "error ") is one line of printable ASCII; record-start's FILE is
// the rest of the line, not empty, and names the file hcd opens (no NUL byte, which would
// cut the name the file system sees short of the name in the reply).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string line(reinterpret_cast<const char*>(data), size);
  if (const auto nl = line.find('\n'); nl != std::string::npos) line.resize(nl);
  using parakin::hcd::Request;
  using Kind = Request::Kind;
  const Request r = parakin::hcd::parse_request(line);

  FUZZ_CHECK((r.kind == Kind::invalid) == !r.error.empty());
  for (const char c : r.error) FUZZ_CHECK(c >= 0x20 && c < 0x7f);
  FUZZ_CHECK(r.error.size() <= 200);
  FUZZ_CHECK(r.file.empty() || r.kind == Kind::record_start);
  FUZZ_CHECK((r.kind == Kind::status) == (line == "status"));
  FUZZ_CHECK((r.kind == Kind::reload) == (line == "reload"));
  FUZZ_CHECK((r.kind == Kind::clear_fault) == (line == "clear-fault"));
  FUZZ_CHECK((r.kind == Kind::tare) == (line == "tare"));
  FUZZ_CHECK((r.kind == Kind::record_stop) == (line == "record-stop"));
  if (r.kind == Kind::record_start) {
    FUZZ_CHECK(line.rfind("record-start ", 0) == 0 && r.file == line.substr(13));
    FUZZ_CHECK(!r.file.empty() && r.file.find('\0') == std::string::npos);
  }
  return 0;
}
