// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// A request line of hcd's control socket (control.hpp), parsed without I/O: status | reload |
/// clear-fault | tare | record-start FILE | record-stop.

#include <string>

namespace parakin::hcd {

/// One control request line, parsed.
struct Request {
  enum class Kind { status, reload, clear_fault, tare, record_start, record_stop, invalid };
  Kind kind = Kind::invalid;
  std::string file;   ///< record-start's FILE: the rest of the line, without control characters
  std::string error;  ///< for `invalid`: the reply's text after "error " (one line, printable ASCII)
};
Request parse_request(const std::string& line);

}  // namespace parakin::hcd
