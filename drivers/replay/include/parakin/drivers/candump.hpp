// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/replay: can-utils' `candump -l` log files, one frame a line:
///
///     (1702123456.123456) can0 181#2A00080004FF0F     classic: ID (3 hex digits, 8 for 29-bit), data
///     (1702123456.123456) can0 181#R                  remote frame (R, or R and a DLC digit)
///     (1702123456.123456) can0 181##1<hex data>       CAN FD: flags nibble (1: BRS), data of an FD length
///     (1702123456.123456) can0 20000004#0004000000000000   an error frame (CAN_ERR_FLAG in the ID)
///
/// and, from newer can-utils, a trailing direction (" T" or " R") and a classic DLC above 8
/// ("_9" .. "_F"), both ignored. Parsing is pure and allocation-free; reading a file throws
/// std::runtime_error naming the file and line.

#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace parakin::drivers {

/// One frame of a candump log.
struct CanLogFrame {
  canfd_frame frame{};  ///< a classic frame in the FD frame's layout too
  bool fd = false;      ///< logged as a CAN FD frame (`##`)
  std::int64_t t_ns = 0;  ///< the log's time stamp, ns (CLOCK_REALTIME of the capturing host)
};

/// Parses one line (without its newline). False with `reason` (a static string) when it is
/// not a candump -l line. Real-time safe.
bool parse_candump_line(const char* line, std::size_t size, CanLogFrame& out, const char*& reason) noexcept;

/// The file's first non-blank line starts with '(': a candump log.
bool is_candump_file(const std::string& path);
/// Every frame of a candump log, in file order. Blank lines and lines starting with '#' are
/// skipped; time stamps must not go backwards. Throws std::runtime_error ("FILE:LINE: reason").
std::vector<CanLogFrame> read_candump(const std::string& path);

}  // namespace parakin::drivers
