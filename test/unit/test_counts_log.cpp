// SPDX-License-Identifier: BSD-3-Clause
// Counts logs (include/parakin/io/counts_log.hpp): round trip, and each malformed input
// gives an error naming the line and the column.

#include <gtest/gtest.h>

#include <sstream>

#include "parakin/io/counts_log.hpp"
#include "parakin/sim/random.hpp"

namespace parakin {
namespace {

const std::string header = "time_s,ch18,ch19,ch20,ch21,ch22,ch23,ch24,ch25,ch26";

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    CountsLogReader reader(in, "log.csv");
    CountsRow row;
    while (reader.next(row)) {}
  } catch (const CountsLogError& e) {
    return e.what();
  }
  return "";
}

TEST(CountsLog, FormatThenReadIsTheIdentity) {
  sim::Random rng(4);
  CountsLog log;
  log.columns.time = true;
  log.columns.fixture = true;
  for (int ch = 18; ch <= 31; ++ch) log.columns.channels.push_back(ch);
  for (int r = 0; r < 50; ++r) {
    CountsRow row;
    row.time_s = r * 1e-3 + rng.uniform();
    for (int ch = 18; ch <= 31; ++ch) row.frame.counts[ch] = rng.uniform(1024, 3072);
    for (double& x : row.fixture) x = rng.uniform(-3, 3);
    log.rows.push_back(row);
  }
  std::istringstream in(format_counts_log(log));
  CountsLogReader reader(in, "round-trip");
  EXPECT_TRUE(reader.columns().time && reader.columns().fixture);
  EXPECT_EQ(reader.columns().channels, log.columns.channels);
  CountsRow row;
  for (const CountsRow& expected : log.rows) {
    ASSERT_TRUE(reader.next(row));
    EXPECT_EQ(row.time_s, expected.time_s);
    for (int ch = 18; ch <= 31; ++ch) {
      EXPECT_EQ(row.frame.counts[ch], expected.frame.counts[ch]);
      EXPECT_EQ(row.frame.status[ch], device::ChannelStatus::ok);
    }
    EXPECT_EQ(row.frame.status[17], device::ChannelStatus::missing);
    EXPECT_EQ(row.fixture, expected.fixture);
  }
  EXPECT_FALSE(reader.next(row));
}

TEST(CountsLog, UnknownColumnsAndBlankLinesAreIgnored) {
  std::istringstream in(
      "note,ch18,ch19,ch20,ch21,ch22,ch23,ch24,ch25,ch26,ch30\n"
      "hello,1,2,3,4,5,6,7,8,9,3000.5\n\n");
  CountsLogReader reader(in, "x");
  CountsRow row;
  ASSERT_TRUE(reader.next(row));
  EXPECT_EQ(row.line, 2);
  EXPECT_EQ(row.frame.counts[26], 9);
  EXPECT_EQ(row.frame.counts[30], 3000.5);
  EXPECT_TRUE(std::isnan(row.time_s));
  EXPECT_FALSE(reader.next(row));
}

TEST(CountsLog, MalformedInputNamesLineAndColumn) {
  EXPECT_EQ(error_of(""), "log.csv: empty file (no header row)");
  EXPECT_EQ(error_of("ch18,ch19\n"), "log.csv:1: ch20: required column missing");
  EXPECT_EQ(error_of(header + ",ch18\n"), "log.csv:1: ch18: duplicate column");
  EXPECT_EQ(error_of(header + ",x,y\n"), "log.csv:1: fixture columns need all of x y z thx thy thz");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,5,6,7,8,9\n0,1,2,3,4,5x,6,7,8,9\n"),
            "log.csv:3: ch22: not a number (\"5x\")");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,nan,6,7,8,9\n"), "log.csv:2: ch22: not a finite number (\"nan\")");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,,6,7,8,9\n"), "log.csv:2: ch22: empty field");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,-5,6,7,8,9\n"), "log.csv:2: ch22: negative counts (-5)");
  EXPECT_EQ(error_of(header + "\n0,1,2\n"), "log.csv:2: 3 fields, the header has 10");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,4096,6,7,8,9\n"),
            "log.csv:2: ch22: counts beyond the converter's span 0..4095 (4096)");
  EXPECT_EQ(error_of(header + "\n0,1,2,3,4,1e308,6,7,8,9\n"),
            "log.csv:2: ch22: counts beyond the converter's span 0..4095 (1e308)");
  EXPECT_EQ(error_of(header + "\r\n0,1,2,3,4,4095,6,7,8,9\r\n"), "");
  // A time whose nanoseconds overflow t_mono_ns (fuzz_counts_log).
  EXPECT_EQ(error_of(header + "\n1e10,1,2,3,4,5,6,7,8,9\n"),
            "log.csv:2: time_s: beyond +-9200000000 s, the nanosecond clock's range (1e10)");
  EXPECT_EQ(error_of(header + "\n-9.2e9,1,2,3,4,5,6,7,8,9\n"), "");
  EXPECT_EQ(error_of(header + "\n" + std::string(100000, '1') + "\n"), "log.csv:2: longer than 65536 bytes");
  EXPECT_EQ(error_of(std::string(100, '\0')), "log.csv:1: a NUL byte: not a text file");
  EXPECT_THROW(load_counts_log("/nonexistent/log.csv"), CountsLogError);
  for (const std::string path : {"/dev/zero", "/dev/urandom"}) {
    try {
      load_counts_log(path);
      ADD_FAILURE() << path << " accepted";
    } catch (const CountsLogError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": not a regular file (a character device)");
    }
  }
}

}  // namespace
}  // namespace parakin
