// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The JSON-lines protocol shared by parakin's line-oriented subcommands (fdp, ik, screws):
// strict parsing of one request object per line with one-line errors, and the loop that
// answers each line (docs/cli.md).

#include <cmath>
#include <initializer_list>
#include <iostream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "parakin/geometry/transform.hpp"
#include "parakin/io/atomic_file.hpp"

namespace parakin::cli {

using Json = nlohmann::ordered_json;

/// A bad input line: becomes {"error": "line N: <what>"}.
struct LineError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --- JSON in ------------------------------------------------------------------------

inline void check_keys(const Json& in, std::initializer_list<const char*> allowed) {
  if (!in.is_object()) throw LineError(std::string("expected a JSON object, got ") + in.type_name());
  for (const auto& kv : in.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || kv.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw LineError("unknown key \"" + kv.key() + "\" (expected " + list + ")");
    }
  }
}

inline const Json& require(const Json& in, const char* key) {
  const auto it = in.find(key);
  if (it == in.end()) throw LineError(std::string("missing \"") + key + "\"");
  return *it;
}

inline void check_array(const Json& j, std::size_t n, const std::string& what) {
  if (!j.is_array()) throw LineError(what + ": expected an array of " + std::to_string(n) + ", got " + j.type_name());
  if (j.size() != n)
    throw LineError(what + ": expected " + std::to_string(n) + " elements, got " + std::to_string(j.size()));
}

inline double finite_number(const Json& j, const std::string& what) {
  if (!j.is_number()) throw LineError(what + ": not a number (" + one_line(j.dump()) + ")");
  const double x = j.get<double>();
  if (!std::isfinite(x)) throw LineError(what + ": not a finite number");
  return x;
}

inline Vector3<double> vector3(const Json& j, const std::string& what) {
  check_array(j, 3, what);
  return {finite_number(j[0], what + "[0]"), finite_number(j[1], what + "[1]"), finite_number(j[2], what + "[2]")};
}

inline Json to_json(const Vector3<double>& v) { return Json::array({v[0], v[1], v[2]}); }

/// Limits of one request line (docs/limits.md).
constexpr std::size_t max_line_bytes = std::size_t(1) << 20;
constexpr int max_nesting = 64;

/// Throws LineError when arrays and objects nest deeper than max_nesting.
inline void check_nesting(const std::string& line) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_nesting)
        throw LineError("arrays and objects nested deeper than " + std::to_string(max_nesting) + " (column " +
                        std::to_string(i + 1) + ")");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

/// The JSON-lines loop: one output line per non-blank input line, flushed. Blank lines
/// are skipped (they still count for the line numbers in errors). Binary input (a NUL
/// byte) ends the loop after its error line. Throws UsageError when stdout cannot be written.
template <class Answer>
int run_lines(std::istream& in, Answer answer) {
  bool any_bad = false;
  std::string line;
  for (long n = 1;; ++n) {
    const LineRead read = read_line(in, line, max_line_bytes);
    if (read == LineRead::end) break;
    const bool too_long = read == LineRead::too_long, binary = read == LineRead::binary;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!too_long && !binary && line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = "line " + std::to_string(n) + ": ";
    Json result, request;
    try {
      if (binary) throw LineError("a NUL byte: not text; the rest of the input is not read");
      if (too_long) throw LineError("longer than " + std::to_string(max_line_bytes) + " bytes");
      check_nesting(line);
      try {
        request = Json::parse(line);
      } catch (const Json::out_of_range& e) {  // e.g. a number too large for a double
        std::string what = e.what();
        const std::size_t msg = what.find("] ");
        throw LineError("not JSON (" + one_line(msg == std::string::npos ? what : what.substr(msg + 2)) + ")");
      } catch (const Json::parse_error& e) {
        // "[json.exception.parse_error.101] parse error at line 1, column 4: ..." -> "column 4: ..."
        std::string what = e.what();
        const std::size_t col = what.find("column ");
        throw LineError("not JSON (" + one_line(col == std::string::npos ? what : what.substr(col)) + ")");
      }
      result = answer(request);
    } catch (const LineError& e) {
      result = Json::object();
      result["error"] = where + one_line(e.what());
      any_bad = true;
    } catch (const Json::exception& e) {  // not expected: every access above is checked
      result = Json::object();
      result["error"] = where + one_line(e.what());
      any_bad = true;
    }
    if (request.is_object() && request.contains("id")) {
      Json with_id;
      with_id["id"] = request["id"];
      for (auto& kv : result.items()) with_id[kv.key()] = kv.value();
      result = std::move(with_id);
    }
    std::cout << result.dump(-1, ' ', false, Json::error_handler_t::replace) << '\n';
    flush_stdout();
    if (binary) break;
  }
  return any_bad ? exit_bad : 0;
}

}  // namespace parakin::cli
