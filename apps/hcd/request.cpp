// SPDX-License-Identifier: BSD-3-Clause
#include "request.hpp"

namespace parakin::hcd {

Request parse_request(const std::string& line) {
  Request r;
  using Kind = Request::Kind;
  if (line == "status") r.kind = Kind::status;
  else if (line == "reload") r.kind = Kind::reload;
  else if (line == "clear-fault") r.kind = Kind::clear_fault;
  else if (line == "tare") r.kind = Kind::tare;
  else if (line == "record-stop") r.kind = Kind::record_stop;
  else if (line == "record-start" || line.rfind("record-start ", 0) == 0) {
    r.file = line.size() > 13 ? line.substr(13) : "";
    if (r.file.empty()) r.error = "record-start: needs a FILE";
    else r.kind = Kind::record_start;
  } else {
    std::string shown;
    for (const char ch : line.substr(0, 80)) shown += (ch >= 0x20 && ch < 0x7f) ? ch : '?';
    r.error = "unknown request \"" + shown + (line.size() > 80 ? "...\"" : "\"") +
              " (status, reload, clear-fault, tare, record-start FILE, record-stop)";
  }
  return r;
}


}  // namespace parakin::hcd
