// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: counts logs (include/parakin/io/counts_log.hpp) on arbitrary text. The
// reader either throws a CountsLogError of one line naming the input, or gives rows whose
// values are in the documented ranges: the required channels ch18..ch26 among distinct
// columns, counts within the converter's span 0..4095 with status ok on the log's channels
// (missing and 0 elsewhere), finite fixture values on all six or none, a finite time_s and
// its t_mono_ns to the nanosecond (NaN and 0 without the column), seq the row index, line
// numbers rising. format_counts_log of what was read reads back to the same columns and
// rows, bit for bit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "parakin/io/counts_log.hpp"

namespace {

using namespace parakin;
using fuzz::same_bits;

/// The whole log, or false (after checking the error) when the reader refuses it.
bool read(const std::string& text, CountsLog& log) {
  std::istringstream in(text);
  try {
    CountsLogReader reader(in, "log.csv");
    log.columns = reader.columns();
    CountsRow row;
    while (reader.next(row)) log.rows.push_back(row);
    return true;
  } catch (const CountsLogError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind("log.csv:", 0) == 0);
    FUZZ_CHECK(what.find('\n') == std::string::npos);
    return false;
  }
}

void check_values(const CountsLog& log) {
  const CountsLogColumns& c = log.columns;
  bool has[device::max_channels] = {};
  for (const int ch : c.channels) {
    FUZZ_CHECK(device::channel_valid(ch) && !has[ch]);
    has[ch] = true;
  }
  for (int ch = 18; ch <= 26; ++ch) FUZZ_CHECK(has[ch]);
  int previous_line = 1;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const CountsRow& r = log.rows[k];
    FUZZ_CHECK(r.line > previous_line);
    previous_line = r.line;
    FUZZ_CHECK(r.frame.seq == k);
    for (int ch = 0; ch < device::max_channels; ++ch) {
      if (has[ch]) {
        FUZZ_CHECK(r.frame.status[ch] == device::ChannelStatus::ok);
        FUZZ_CHECK(r.frame.counts[ch] >= 0 && r.frame.counts[ch] <= device::AdSpan{}.converter_max);
      } else {
        FUZZ_CHECK(r.frame.status[ch] == device::ChannelStatus::missing && r.frame.counts[ch] == 0);
      }
    }
    if (c.time) {
      FUZZ_CHECK(std::isfinite(r.time_s));
      const double ns = r.time_s * 1e9;  // an int64 of nanoseconds holds it, to rounding
      FUZZ_CHECK(std::abs(ns) < 0x1p63);
      FUZZ_CHECK(std::abs(double(r.frame.t_mono_ns) - ns) <= 1 + 0x1p-52 * std::abs(ns));
    } else {
      FUZZ_CHECK(std::isnan(r.time_s) && r.frame.t_mono_ns == 0);
    }
    FUZZ_CHECK(r.has_fixture == c.fixture);
    for (const double x : r.fixture) FUZZ_CHECK(c.fixture ? std::isfinite(x) : x == 0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CountsLog log;
  if (!read(std::string(reinterpret_cast<const char*>(data), size), log)) return 0;
  check_values(log);

  CountsLog again;
  FUZZ_CHECK(read(format_counts_log(log), again));
  FUZZ_CHECK(again.columns.time == log.columns.time && again.columns.fixture == log.columns.fixture &&
             again.columns.channels == log.columns.channels);
  FUZZ_CHECK(again.rows.size() == log.rows.size());
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const CountsRow &a = log.rows[k], &b = again.rows[k];
    FUZZ_CHECK(same_bits(a.time_s, b.time_s) && a.frame.t_mono_ns == b.frame.t_mono_ns);
    for (int ch = 0; ch < device::max_channels; ++ch)
      FUZZ_CHECK(same_bits(a.frame.counts[ch], b.frame.counts[ch]) && a.frame.status[ch] == b.frame.status[ch]);
    for (std::size_t i = 0; i < 6; ++i) FUZZ_CHECK(same_bits(a.fixture[i], b.fixture[i]));
  }
  return 0;
}
