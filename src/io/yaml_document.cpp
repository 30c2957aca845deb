// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/io/yaml_document.hpp"

#include <sstream>
#include <vector>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

namespace parakin::io {
namespace {

/// Where each document of a YAML stream starts; builds nothing.
class DocumentStarts : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> marks;
  void OnDocumentStart(const YAML::Mark& mark) override { marks.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

void check_single_yaml_document(const std::string& yaml_text, const std::string& rule) {
  // Up to three documents are counted: a document starting where the previous one did is
  // the endless case.
  std::istringstream in(yaml_text);
  YAML::Parser parser(in);
  DocumentStarts starts;
  while (starts.marks.size() < 3 && parser.HandleNextDocument(starts)) {}
  const std::vector<YAML::Mark>& m = starts.marks;
  for (std::size_t k = 1; k < m.size(); ++k)
    if (m[k].pos == m[k - 1].pos) {
      const bool comma =
          m[k].pos >= 0 && std::size_t(m[k].pos) < yaml_text.size() && yaml_text[std::size_t(m[k].pos)] == ',';
      throw YamlDocumentError(m[k].line + 1,
                              std::string("YAML syntax error: ") +
                                  (comma ? "',' outside a flow sequence or mapping" : "a token that begins no value") +
                                  " (column " + std::to_string(m[k].column + 1) + ")");
    }
  if (m.size() > 1) throw YamlDocumentError(m[1].line + 1, "more than one YAML document (" + rule + ")");
}

}  // namespace parakin::io
