// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the JSON-lines loop of parakin fdp / ik / screws (apps/parakin/json_lines.hpp,
// docs/cli.md) on arbitrary input, answering with the request's own checks: a request with
// "p" is checked as the subcommands check theirs (known keys, a vector of three finite
// numbers) and answered with that vector, any other one is echoed. Against a line-by-line
// reading of the input (lines split at '\n', a trailing '\r' dropped, blank lines skipped,
// a NUL byte ending the input, a line over max_line_bytes refused): one output line per
// request line, each a JSON object; a line that is not JSON, or nests deeper than
// max_nesting, is answered {"error": "line N: ..."} with its own line number; a line that
// is JSON within the nesting limit reaches the answer, whose reply comes back (an echo
// equal to the request, "p" equal to the request's), after the request's "id" when it has
// one; the exit code is exit_bad exactly when some line got an error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "json_lines.hpp"

namespace {

using namespace parakin::cli;

int depth(const Json& j) {
  int d = 0;
  if (j.is_structured())
    for (const Json& e : j) d = std::max(d, depth(e));
  return j.is_structured() ? d + 1 : 0;
}

/// One request line as the loop should see it.
struct Line {
  long number;
  std::string text;
  bool binary, too_long;
};

std::vector<Line> request_lines(const std::string& input) {
  std::vector<Line> out;
  std::size_t start = 0;
  for (long n = 1; start < input.size(); ++n) {
    std::size_t end = input.find('\n', start);
    if (end == std::string::npos) end = input.size();
    std::string text = input.substr(start, end - start);
    start = end + 1;
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
      out.push_back({n, "", true, false});
      break;
    }
    const bool too_long = text.size() > max_line_bytes;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos && !too_long) continue;
    out.push_back({n, text, false, too_long});
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::istringstream in(input);
  std::ostringstream out;
  std::streambuf* const saved = std::cout.rdbuf(out.rdbuf());
  long answered = 0;
  const int code = run_lines(in, [&](const Json& request) {
    ++answered;
    if (request.is_object() && request.contains("p")) {
      check_keys(request, {"id", "p"});
      Json reply;
      reply["p"] = to_json(vector3(require(request, "p"), "p"));
      return reply;
    }
    Json reply;
    reply["echo"] = request;
    return reply;
  });
  std::cout.rdbuf(saved);

  const std::vector<Line> lines = request_lines(input);
  std::istringstream replies(out.str());
  std::string reply_text;
  bool any_error = false;
  long reached = 0;
  for (const Line& line : lines) {
    FUZZ_CHECK(std::getline(replies, reply_text));
    const Json reply = Json::parse(reply_text);  // throws (a finding) if not JSON
    FUZZ_CHECK(reply.is_object() && !reply.empty());
    const std::string prefix = "line " + std::to_string(line.number) + ": ";
    const bool error = reply.contains("error");
    if (error) {
      FUZZ_CHECK(reply["error"].is_string() && reply["error"].get<std::string>().rfind(prefix, 0) == 0);
      any_error = true;
    }
    if (line.binary || line.too_long) {
      FUZZ_CHECK(error && reply.size() == 1);
      continue;
    }
    Json request;
    bool json = true;
    try {
      request = Json::parse(line.text);
    } catch (const Json::exception&) {
      json = false;
    }
    if (!json || depth(request) > max_nesting) {
      FUZZ_CHECK(error && reply.size() == 1);
      continue;
    }
    ++reached;
    const bool has_id = request.is_object() && request.contains("id");
    if (has_id) FUZZ_CHECK(reply.begin().key() == "id" && reply["id"] == request["id"]);
    FUZZ_CHECK(reply.size() == 1u + has_id);
    if (request.is_object() && request.contains("p")) {
      if (error) continue;  // a LineError of the checks
      const Json& p = reply["p"];
      FUZZ_CHECK(p.is_array() && p.size() == 3);
      for (std::size_t k = 0; k < 3; ++k) FUZZ_CHECK(p[k].get<double>() == request["p"][k].get<double>());
    } else {
      FUZZ_CHECK(!error && reply["echo"] == request);
    }
  }
  FUZZ_CHECK(!std::getline(replies, reply_text));
  FUZZ_CHECK(answered == reached);
  FUZZ_CHECK(code == (any_error ? exit_bad : 0));
  return 0;
}
