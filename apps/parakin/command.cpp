#include "command.hpp"

#include <cmath>

#include "parakin/io/model_file.hpp"
#include "parakin/model/builtin.hpp"

namespace parakin::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void add_model_options(CLI::App* cmd, ModelChoice& c) {
  CLI::Option* name =
      cmd->add_option("--model", c.name, "Built-in model: example (thesis 2.4), rsi-nominal (thesis 2.5)")
          ->type_name("NAME");
  CLI::Option* file =
      cmd->add_option("--model-file", c.file, "Model file (YAML, docs/model-file.md)")->type_name("FILE");
  name->excludes(file);
  file->excludes(name);
}

AnyModel load_any_model(const ModelChoice& c, const std::string& command) {
  if (c.name.empty() == c.file.empty())
    throw UsageError(command + ": give one of --model NAME or --model-file FILE");
  AnyModel m;
  if (!c.file.empty()) {
    try {
      return load_any_model_file(c.file);
    } catch (const ModelFileError& e) {
      throw UsageError(e.what());
    }
  }
  if (!builtin_model(c.name, m.model))
    throw UsageError("unknown model \"" + c.name + "\" (built-in models: example, rsi-nominal)");
  return m;
}

Model<double> load_model(const ModelChoice& c, const std::string& command) {
  const AnyModel m = load_any_model(c, command);
  if (m.four_branch)
    throw UsageError(c.file + ": a four-branch 3-4 model; " + command + " takes a three-branch model");
  return m.model;
}

const CLI::Validator finite_non_negative(
    [](std::string& text) -> std::string {
      double x = 0;
      std::size_t used = 0;
      try {
        x = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != text.size() || !std::isfinite(x) || x < 0) return "expected a finite number >= 0, got " + text;
      return {};
    },
    "X >= 0");

}  // namespace parakin::cli
