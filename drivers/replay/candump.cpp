// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/candump.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace parakin::drivers {
namespace {

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool valid_fd_length(int n) noexcept {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

}  // namespace

bool parse_candump_line(const char* line, std::size_t size, CanLogFrame& out, const char*& reason) noexcept {
  out = CanLogFrame{};
  const char* p = line;
  const char* end = line + size;
  // (seconds.fraction)
  if (p == end || *p++ != '(') return reason = "no '(' time stamp", false;
  std::int64_t seconds = 0;
  int digits = 0;
  for (; p < end && *p >= '0' && *p <= '9'; ++p, ++digits) {
    if (digits >= 12) return reason = "time stamp too long", false;
    seconds = seconds * 10 + (*p - '0');
  }
  if (digits == 0 || p == end || *p++ != '.') return reason = "time stamp not SECONDS.FRACTION", false;
  std::int64_t ns = 0, scale = 100'000'000;
  digits = 0;
  for (; p < end && *p >= '0' && *p <= '9'; ++p, ++digits) {
    if (digits >= 9) return reason = "time stamp fraction longer than 9 digits", false;
    ns += (*p - '0') * scale;
    scale /= 10;
  }
  if (digits == 0 || p == end || *p++ != ')') return reason = "time stamp not closed by ')'", false;
  // t_ns (int64 nanoseconds) holds up to 9223372036.854775807 s.
  if (seconds > 9'223'372'035) return reason = "time stamp beyond 9223372035 s", false;
  out.t_ns = seconds * 1'000'000'000 + ns;
  // interface
  if (p == end || *p++ != ' ') return reason = "no interface after the time stamp", false;
  const char* iface = p;
  while (p < end && *p != ' ') ++p;
  if (p == iface || p == end) return reason = "no frame after the interface", false;
  ++p;
  // ID
  const char* id_start = p;
  std::uint32_t id = 0;
  for (; p < end && hex_digit(*p) >= 0; ++p) {
    if (p - id_start >= 8) return reason = "CAN ID longer than 8 hex digits", false;
    id = id << 4 | std::uint32_t(hex_digit(*p));
  }
  const long id_digits = p - id_start;
  if ((id_digits != 3 && id_digits != 8) || p == end || *p++ != '#')
    return reason = "no CAN ID of 3 or 8 hex digits followed by '#'", false;
  if (id_digits == 3) {
    if (id > CAN_SFF_MASK) return reason = "11-bit CAN ID above 0x7FF", false;
    out.frame.can_id = id;
  } else if (id & CAN_ERR_FLAG) {
    out.frame.can_id = id & (CAN_ERR_FLAG | CAN_ERR_MASK);
  } else {
    if (id > CAN_EFF_MASK) return reason = "29-bit CAN ID above 0x1FFFFFFF", false;
    out.frame.can_id = id | CAN_EFF_FLAG;
  }
  int max_len = CAN_MAX_DLEN;
  if (p < end && *p == '#') {  // CAN FD: flags nibble
    ++p;
    const int flags = p < end ? hex_digit(*p) : -1;
    if (flags < 0) return reason = "CAN FD frame without its flags digit after '##'", false;
    ++p;
    out.fd = true;
    out.frame.flags = std::uint8_t(flags & (CANFD_BRS | CANFD_ESI));
    max_len = CANFD_MAX_DLEN;
  } else if (p < end && *p == 'R') {
    ++p;
    out.frame.can_id |= CAN_RTR_FLAG;
    if (p < end && hex_digit(*p) >= 0 && hex_digit(*p) <= 8) out.frame.len = std::uint8_t(hex_digit(*p++));
    max_len = 0;
  }
  int n = 0;
  while (p < end && hex_digit(*p) >= 0) {
    if (p + 1 >= end || hex_digit(p[1]) < 0) return reason = "odd number of data hex digits", false;
    if (n >= max_len) return reason = out.fd ? "more than 64 data bytes" : "more than 8 data bytes", false;
    out.frame.data[n++] = std::uint8_t(hex_digit(p[0]) << 4 | hex_digit(p[1]));
    p += 2;
  }
  if (!(out.frame.can_id & CAN_RTR_FLAG)) out.frame.len = std::uint8_t(n);
  if (out.fd && !valid_fd_length(n)) return reason = "CAN FD data length not 0..8, 12, 16, 20, 24, 32, 48 or 64", false;
  if (!out.fd && p + 1 < end && *p == '_' && hex_digit(p[1]) >= 9) p += 2;  // len8_dlc
  if (p < end && *p == ' ') {                                               // direction, newer can-utils
    ++p;
    if (p < end && (*p == 'T' || *p == 'R')) ++p;
  }
  while (p < end && (*p == '\r' || *p == ' ')) ++p;
  if (p != end) return reason = "unexpected characters after the data", false;
  return true;
}

bool is_candump_file(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    return line[first] == '(';
  }
  return false;
}

std::vector<CanLogFrame> read_candump(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  std::vector<CanLogFrame> frames;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    CanLogFrame f;
    const char* reason = "";
    if (!parse_candump_line(line.data(), line.size(), f, reason))
      throw std::runtime_error(path + ":" + std::to_string(number) + ": not a candump -l line: " + reason);
    if (!frames.empty() && f.t_ns < frames.back().t_ns)
      throw std::runtime_error(path + ":" + std::to_string(number) + ": time stamp before the previous line's");
    frames.push_back(f);
  }
  if (frames.empty()) throw std::runtime_error(path + ": no frames in the candump log");
  return frames;
}

}  // namespace parakin::drivers
