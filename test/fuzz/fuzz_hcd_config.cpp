// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: hcd's YAML configuration (apps/hcd/config.hpp, docs/hcd.md) on arbitrary
// text. The reader either throws a ConfigError of one line naming the file, or fills a
// Config; format_config of that reads back to a Config that formats to the same text
// (format -> read is the identity on what the reader accepts), and validate() either accepts
// it or throws a one-line ConfigError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config.hpp"
#include "fuzz_support.hpp"

namespace {

using parakin::hcd::Config;
using parakin::hcd::ConfigError;

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

/// The configuration `text` gives hcd's defaults, or false (after checking the error).
bool read(const std::string& text, Config& c) {
  try {
    parakin::hcd::load_config_text(text, "hcd.yaml", c);
    return true;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind("hcd.yaml", 0) == 0 && one_line(what));
    return false;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Config c;
  if (!read(std::string(reinterpret_cast<const char*>(data), size), c)) return 0;
  try {
    parakin::hcd::validate(c);
  } catch (const ConfigError& e) {
    FUZZ_CHECK(one_line(e.what()));
  }
  const std::string text = parakin::hcd::format_config(c);
  Config again;
  FUZZ_CHECK(read(text, again));
  FUZZ_CHECK(parakin::hcd::format_config(again) == text);
  return 0;
}
