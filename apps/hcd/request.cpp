// SPDX-License-Identifier: BSD-3-Clause
#include "request.hpp"

#include <algorithm>
#include <cstdio>

namespace parakin::hcd {

Request parse_request(const std::string& line) {
  Request r;
  using Kind = Request::Kind;
  if (line == "status")
    r.kind = Kind::status;
  else if (line == "reload")
    r.kind = Kind::reload;
  else if (line == "clear-fault")
    r.kind = Kind::clear_fault;
  else if (line == "tare")
    r.kind = Kind::tare;
  else if (line == "record-stop")
    r.kind = Kind::record_stop;
  else if (line == "record-start" || line.rfind("record-start ", 0) == 0) {
    r.file = line.size() > 13 ? line.substr(13) : "";
    // A NUL would cut the name the file system sees short of the one in the reply; the
    // other control characters would garble the reply and hcd's log.
    const auto control = std::find_if(r.file.begin(), r.file.end(), [](char ch) {
      const auto c = static_cast<unsigned char>(ch);
      return c < 0x20 || c == 0x7f;
    });
    if (r.file.empty()) {
      r.error = "record-start: needs a FILE";
    } else if (control != r.file.end()) {
      char b[80];
      std::snprintf(b, sizeof b, "record-start: FILE has a control character (0x%02x, byte %zu of FILE)",
                    unsigned(static_cast<unsigned char>(*control)), std::size_t(control - r.file.begin()) + 1);
      r.error = b;
      r.file.clear();
    } else {
      r.kind = Kind::record_start;
    }
  } else {
    std::string shown;
    for (const char ch : line.substr(0, 80)) shown += (ch >= 0x20 && ch < 0x7f) ? ch : '?';
    r.error = "unknown request \"" + shown + (line.size() > 80 ? "...\"" : "\"") +
              " (status, reload, clear-fault, tare, record-start FILE, record-stop)";
  }
  return r;
}

}  // namespace parakin::hcd
