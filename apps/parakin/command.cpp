// SPDX-License-Identifier: BSD-3-Clause
#include "command.hpp"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "parakin/io/model_file.hpp"
#include "parakin/io/model_source.hpp"

namespace parakin::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void flush_stdout() {
  std::cout.flush();  // errno: from the write that failed, here or in an earlier << or printf
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
    throw UsageError(std::string("cannot write to stdout") + (errno ? ": " + std::string(std::strerror(errno)) : ""));
}

void show_defaults(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_items_expected_max() == 0 || !opt->get_default_str().empty()) continue;  // a flag, or set already
    std::string text = opt->get_description();
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (text.find("default") == std::string::npos) opt->capture_default_str();
  }
  for (CLI::App* sub : app.get_subcommands({})) show_defaults(*sub);
}

void add_model_options(CLI::App* cmd, ModelChoice& c) {
  CLI::Option* name =
      cmd->add_option("--model", c.name,
                      "Model by name: example (thesis 2.4), rsi-nominal (thesis 2.5), or a file of models/ "
                      "(rsi-thesis-complete, ...)")
          ->type_name("NAME");
  CLI::Option* file =
      cmd->add_option("--model-file", c.file, "Model file (YAML, docs/model-file.md)")->type_name("FILE");
  name->excludes(file);
  file->excludes(name);
}

AnyModel load_any_model(const ModelChoice& c, const std::string& command) {
  if (c.name.empty() == c.file.empty()) throw UsageError(command + ": give one of --model NAME or --model-file FILE");
  try {
    return c.file.empty() ? load_named_model(c.name) : load_any_model_file(c.file);
  } catch (const ModelFileError& e) {
    throw UsageError(e.what());
  }
}

Model<double> load_model(const ModelChoice& c, const std::string& command) {
  const AnyModel m = load_any_model(c, command);
  if (m.four_branch)
    throw UsageError((c.file.empty() ? c.name : c.file) + ": a four-branch 3-4 model; " + command +
                     " takes a three-branch model");
  return m.model;
}

}  // namespace parakin::cli
