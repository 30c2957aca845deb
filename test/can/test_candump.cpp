// SPDX-License-Identifier: BSD-3-Clause
// drivers/replay candump -l lines: classic, 29-bit, remote, CAN FD and error frames read as
// can-utils writes them, seeded random frames round-tripped through the text form, and
// malformed lines refused with a reason.
#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "parakin/drivers/candump.hpp"
#include "parakin/sim/random.hpp"

namespace parakin::drivers {
namespace {

CanLogFrame parse(const std::string& line) {
  CanLogFrame f;
  const char* reason = "";
  EXPECT_TRUE(parse_candump_line(line.data(), line.size(), f, reason)) << line << ": " << reason;
  return f;
}

std::string refused(const std::string& line) {
  CanLogFrame f;
  const char* reason = "";
  EXPECT_FALSE(parse_candump_line(line.data(), line.size(), f, reason)) << line;
  return reason;
}

TEST(Candump, CanUtilsLines) {
  CanLogFrame f = parse("(1436509052.249713) vcan0 180#2A00080004FF0F");
  EXPECT_EQ(f.t_ns, 1436509052249713000);
  EXPECT_EQ(f.frame.can_id, 0x180u);
  EXPECT_EQ(f.frame.len, 7);
  EXPECT_EQ(f.frame.data[6], 0x0F);
  EXPECT_FALSE(f.fd);
  f = parse("(0000000001.000000) can0 1ABCDEF0#");
  EXPECT_EQ(f.frame.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG);
  EXPECT_EQ(f.frame.len, 0);
  f = parse("(1.000001) can0 123#R");
  EXPECT_EQ(f.frame.can_id, 0x123u | CAN_RTR_FLAG);
  f = parse("(1.000001) can0 123#R4");
  EXPECT_EQ(f.frame.len, 4);
  f = parse("(1.5) can1 180##1" + std::string(64, 'A'));
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.frame.len, 32);
  EXPECT_EQ(f.frame.flags, CANFD_BRS);
  f = parse("(1.5) can0 20000040#0000000000000000");
  EXPECT_EQ(f.frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  f = parse("(1.5) can0 181#0102 R");  // direction, newer can-utils
  EXPECT_EQ(f.frame.len, 2);
  f = parse("(1.5) can0 181#0102030405060708_C");  // len8_dlc
  EXPECT_EQ(f.frame.len, 8);
}

TEST(Candump, SeededFramesRoundTrip) {
  sim::Random rng(2101);
  const int fd_lengths[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int trial = 0; trial < 5000; ++trial) {
    const bool fd = rng.next() % 2, extended = rng.next() % 2;
    const std::uint32_t id = std::uint32_t(rng.next()) & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    const int len = fd ? fd_lengths[rng.next() % 16] : int(rng.next() % 9);
    const std::int64_t sec = std::int64_t(rng.next() % 2'000'000'000), usec = std::int64_t(rng.next() % 1'000'000);
    char head[64];
    std::snprintf(head, sizeof head, "(%010lld.%06lld) can0 %0*X#%s", static_cast<long long>(sec),
                  static_cast<long long>(usec), extended ? 8 : 3, id, fd ? "#1" : "");
    std::string line = head;
    std::uint8_t data[64];
    for (int i = 0; i < len; ++i) {
      data[i] = std::uint8_t(rng.next());
      char b[3];
      std::snprintf(b, sizeof b, "%02X", data[i]);
      line += b;
    }
    const CanLogFrame f = parse(line);
    EXPECT_EQ(f.t_ns, sec * 1'000'000'000 + usec * 1000);
    EXPECT_EQ(f.frame.can_id, id | (extended ? CAN_EFF_FLAG : 0u));
    EXPECT_EQ(f.fd, fd);
    ASSERT_EQ(f.frame.len, len) << line;
    for (int i = 0; i < len; ++i) EXPECT_EQ(f.frame.data[i], data[i]);
  }
}

TEST(Candump, MalformedLinesAreRefused) {
  EXPECT_EQ(refused(""), std::string("no '(' time stamp"));
  EXPECT_EQ(refused("(1.5 can0 180#00"), std::string("time stamp not closed by ')'"));
  EXPECT_EQ(refused("(1.5) can0 18#00"), std::string("no CAN ID of 3 or 8 hex digits followed by '#'"));
  EXPECT_EQ(refused("(1.5) can0 800#00"), std::string("11-bit CAN ID above 0x7FF"));
  EXPECT_EQ(refused("(1.5) can0 180#0"), std::string("odd number of data hex digits"));
  EXPECT_EQ(refused("(1.5) can0 180#000000000000000000"), std::string("more than 8 data bytes"));
  EXPECT_EQ(refused("(1.5) can0 180##1" + std::string(18, '0')),
            std::string("CAN FD data length not 0..8, 12, 16, 20, 24, 32, 48 or 64"));
  EXPECT_EQ(refused("(1.5) can0 180#00 xyz"), std::string("unexpected characters after the data"));
  EXPECT_EQ(refused("(1.5) can0"), std::string("no frame after the interface"));
  // Seconds whose nanoseconds overflow t_ns (fuzz_canopen).
  EXPECT_EQ(refused("(14365049052.249713) vcan0 180#2A"), std::string("time stamp beyond 9223372035 s"));
  EXPECT_EQ(refused("(9223372036.000000) vcan0 180#2A"), std::string("time stamp beyond 9223372035 s"));
  CanLogFrame f;
  const char* reason = "";
  const std::string last = "(9223372035.999999999) vcan0 180#2A";
  ASSERT_TRUE(parse_candump_line(last.data(), last.size(), f, reason)) << reason;
  EXPECT_EQ(f.t_ns, 9'223'372'035'999'999'999);
}

}  // namespace
}  // namespace parakin::drivers
