// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Counts logs: the CSV that recordings export to and that calibration and the monitor read
/// (thesis chapter 5). A header row, then one row per sample or per pose:
///   time_s (optional), ch18 ... ch26 (required; counts, decimals allowed for averaged data),
///   ch27 ... ch31 (switches, optional), x y z thx thy thz (a fixture pose, optional: all six
///   or none; lengths in the model's unit, R = Rz(thz) Ry(thy) Rx(thx)).
/// Any other chN column (N < 32) is read too; unknown columns are ignored. Fields are plain
/// decimal numbers; a malformed row is a CountsLogError naming the line and the column.
///
/// Setup-time code (allocates, throws); never call it from the loop.

#include <array>
#include <cmath>
#include <istream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/device/frame.hpp"

namespace parakin {

/// A counts log could not be read or written: one line, `FILE:LINE: COLUMN: REASON`
/// (LINE 0 and no column when the whole file is at fault).
class CountsLogError : public std::runtime_error {
 public:
  /// `line` 0 and an empty `column` leave them out of the message.
  CountsLogError(const std::string& source, int line, const std::string& column, const std::string& reason);
};

/// One row. Channels not in the file have status missing; those in it are ok.
struct CountsRow {
  int line = 0;                                              ///< 1-based line number in the file
  double time_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a time_s column
  device::Frame frame;       ///< counts by channel; t_mono_ns from time_s, seq = row index
  bool has_fixture = false;  ///< the log has the fixture columns
  /// x y z thx thy thz (model unit, rad): calibration's PoseSample::fixture.
  std::array<double, 6> fixture{};
};

/// The columns a log has, in file order.
struct CountsLogColumns {
  /// A time_s column; the six fixture columns.
  ///@{
  bool time = false, fixture = false;
  ///@}
  std::vector<int> channels;  ///< the chN columns' N
};

/// The longest line of a counts log (docs/limits.md).
constexpr std::size_t max_counts_line_bytes = std::size_t(64) << 10;
/// The largest |time_s| of a counts log, s: its t_mono_ns (int64 nanoseconds) holds it.
constexpr double max_counts_time_s = 9.2e9;

/// Reads a log row by row (the monitor streams stdin through it).
class CountsLogReader {
 public:
  /// Reads the header; `source` names the input in errors. Throws CountsLogError.
  CountsLogReader(std::istream& in, std::string source);
  /// The next row into `row`; false at the end of the input. Throws CountsLogError.
  bool next(CountsRow& row);
  /// The columns the header named.
  const CountsLogColumns& columns() const { return columns_; }

 private:
  enum Field : int { ignored = -1, time = -2, fixture0 = -10 };  ///< else: the channel number
  /// The next line (bounded, docs/limits.md); false at the end. Throws CountsLogError.
  bool next_line(std::string& text);
  std::istream& in_;
  std::string source_;
  std::vector<std::string> names_;
  std::vector<int> fields_;
  CountsLogColumns columns_;
  int line_ = 0;
  std::uint64_t rows_ = 0;
};

/// A whole counts log in memory.
struct CountsLog {
  CountsLogColumns columns;     ///< also what format_counts_log writes
  std::vector<CountsRow> rows;  ///< in file order
};

/// The largest counts log read (docs/limits.md).
constexpr std::size_t max_counts_log_bytes = std::size_t(256) << 20;
/// The whole log at `path`; at least one row. Throws CountsLogError.
CountsLog load_counts_log(const std::string& path);

/// The CSV text of `log` (its columns; counts with full precision).
std::string format_counts_log(const CountsLog& log);

/// Writes `format_counts_log(log)` to `path` atomically. Throws CountsLogError.
void save_counts_log(const CountsLog& log, const std::string& path);

}  // namespace parakin
