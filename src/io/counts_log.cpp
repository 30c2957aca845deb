// SPDX-License-Identifier: BSD-3-Clause
// Counts logs (CSV): reader and writer. Format: include/parakin/io/counts_log.hpp.

#include "parakin/io/counts_log.hpp"

#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "parakin/io/atomic_file.hpp"

namespace parakin {

namespace {

const char* const fixture_names[6] = {"x", "y", "z", "thx", "thy", "thz"};

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

/// The channel of a column named chN (0 <= N < max_channels), else -1.
int channel_of(const std::string& name) {
  if (name.size() < 3 || name.compare(0, 2, "ch") != 0) return -1;
  int ch = -1;
  const char* end = name.data() + name.size();
  const auto r = std::from_chars(name.data() + 2, end, ch);
  return r.ec == std::errc() && r.ptr == end && device::channel_valid(ch) ? ch : -1;
}

/// A shortest round-trip decimal of x.
std::string number(double x) {
  char buf[32];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

}  // namespace

CountsLogError::CountsLogError(const std::string& source, int line, const std::string& column,
                               const std::string& reason)
    : std::runtime_error(source + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                         (column.empty() ? "" : column + ": ") + reason) {}

bool CountsLogReader::next_line(std::string& text) {
  const LineRead read = read_line(in_, text, max_counts_line_bytes);
  if (read == LineRead::end) return false;
  ++line_;
  if (read == LineRead::too_long)
    throw CountsLogError(source_, line_, "", "longer than " + std::to_string(max_counts_line_bytes) + " bytes");
  if (read == LineRead::binary) throw CountsLogError(source_, line_, "", "a NUL byte: not a text file");
  return true;
}

CountsLogReader::CountsLogReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {
  std::string header;
  if (!next_line(header)) throw CountsLogError(source_, 0, "", "empty file (no header row)");
  names_ = split(header);
  bool fixture_seen[6] = {};
  for (const std::string& name : names_) {
    int field = Field::ignored;
    if (name == "time_s") {
      field = Field::time;
      columns_.time = true;
    } else if (const int ch = channel_of(name); ch >= 0) {
      field = ch;
      columns_.channels.push_back(ch);
    } else {
      for (int k = 0; k < 6; ++k)
        if (name == fixture_names[k]) {
          field = Field::fixture0 - k;
          fixture_seen[k] = true;
        }
    }
    for (int earlier : fields_)
      if (field != Field::ignored && earlier == field) throw CountsLogError(source_, 1, name, "duplicate column");
    fields_.push_back(field);
  }
  for (int ch = 18; ch <= 26; ++ch) {
    bool found = false;
    for (int c : columns_.channels) found = found || c == ch;
    if (!found) throw CountsLogError(source_, 1, "ch" + std::to_string(ch), "required column missing");
  }
  int fixtures = 0;
  for (bool b : fixture_seen) fixtures += b;
  if (fixtures != 0 && fixtures != 6)
    throw CountsLogError(source_, 1, "", "fixture columns need all of x y z thx thy thz");
  columns_.fixture = fixtures == 6;
}

bool CountsLogReader::next(CountsRow& row) {
  std::string text;
  while (next_line(text)) {
    if (trim(text).empty()) continue;
    const std::vector<std::string> values = split(text);
    if (values.size() != fields_.size())
      throw CountsLogError(source_, line_, "",
                           std::to_string(values.size()) + " fields, the header has " + std::to_string(fields_.size()));
    row = CountsRow{};
    row.line = line_;
    row.frame.seq = rows_++;
    row.has_fixture = columns_.fixture;
    for (std::size_t k = 0; k < values.size(); ++k) {
      const int field = fields_[k];
      if (field == Field::ignored) continue;
      const std::string& v = values[k];
      double x = 0;
      const char* end = v.data() + v.size();
      const auto r = std::from_chars(v.data(), end, x);
      if (v.empty()) throw CountsLogError(source_, line_, names_[k], "empty field");
      if (r.ec != std::errc() || r.ptr != end)
        throw CountsLogError(source_, line_, names_[k], "not a number (\"" + v + "\")");
      if (!std::isfinite(x)) throw CountsLogError(source_, line_, names_[k], "not a finite number (\"" + v + "\")");
      if (field == Field::time) {
        if (!(std::abs(x) <= max_counts_time_s))
          throw CountsLogError(
              source_, line_, names_[k],
              "beyond +-" + number(max_counts_time_s) + " s, the nanosecond clock's range (" + v + ")");
        row.time_s = x;
        row.frame.t_mono_ns = std::int64_t(std::llround(x * 1e9));
      } else if (field >= 0) {
        if (x < 0) throw CountsLogError(source_, line_, names_[k], "negative counts (" + v + ")");
        if (x > device::AdSpan{}.converter_max)
          throw CountsLogError(
              source_, line_, names_[k],
              "counts beyond the converter's span 0.." + number(device::AdSpan{}.converter_max) + " (" + v + ")");
        row.frame.counts[field] = x;
        row.frame.status[field] = device::ChannelStatus::ok;
      } else {
        row.fixture[Field::fixture0 - field] = x;
      }
    }
    return true;
  }
  return false;
}

CountsLog load_counts_log(const std::string& path) {
  std::istringstream in;
  try {
    in.str(read_regular_file(path, max_counts_log_bytes));
  } catch (const std::runtime_error& e) {
    throw CountsLogError(path, 0, "", e.what());
  }
  CountsLogReader reader(in, path);
  CountsLog log;
  log.columns = reader.columns();
  CountsRow row;
  while (reader.next(row)) log.rows.push_back(row);
  if (in.bad()) throw CountsLogError(path, 0, "", "read error");
  if (log.rows.empty()) throw CountsLogError(path, 0, "", "no data rows");
  return log;
}

std::string format_counts_log(const CountsLog& log) {
  std::ostringstream out;
  std::string sep;
  if (log.columns.time) {
    out << "time_s";
    sep = ",";
  }
  for (int ch : log.columns.channels) {
    out << sep << "ch" << ch;
    sep = ",";
  }
  if (log.columns.fixture)
    for (const char* name : fixture_names) out << sep << name;
  out << '\n';
  for (const CountsRow& row : log.rows) {
    sep.clear();
    if (log.columns.time) {
      out << number(row.time_s);
      sep = ",";
    }
    for (int ch : log.columns.channels) {
      out << sep << number(row.frame.counts[ch]);
      sep = ",";
    }
    if (log.columns.fixture)
      for (double x : row.fixture) out << sep << number(x);
    out << '\n';
  }
  return out.str();
}

void save_counts_log(const CountsLog& log, const std::string& path) {
  try {
    write_file_atomically(path, format_counts_log(log));
  } catch (const std::runtime_error& e) {
    throw CountsLogError(path, 0, "", e.what());
  }
}

}  // namespace parakin
