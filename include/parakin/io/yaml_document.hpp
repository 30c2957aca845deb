// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// The one-document rule of the YAML files parakin reads: a model file, hcd's configuration.

#include <stdexcept>
#include <string>

namespace parakin::io {

/// YAML text that is not a single document: the line (1-based) and what is wrong.
class YamlDocumentError : public std::runtime_error {
 public:
  /// The problem `reason` at `line` (1-based).
  YamlDocumentError(int line, const std::string& reason) : std::runtime_error(reason), line_(line) {}
  /// Line of the text where the problem starts, 1-based.
  int line() const noexcept { return line_; }

 private:
  int line_;
};

/// Throws YamlDocumentError unless `yaml_text` holds at most one YAML document (the message
/// then ends with `rule` in parentheses, e.g. "one model per file"), and for the
/// text that yaml-cpp (0.7 at least) would read forever: a ',' outside a flow collection
/// ("[a],", jbeder/yaml-cpp#1040) is reported as an empty document at the same place again
/// and again. A syntax error before that throws yaml-cpp's YAML::ParserException.
void check_single_yaml_document(const std::string& yaml_text, const std::string& rule);

}  // namespace parakin::io
