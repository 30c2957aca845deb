// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/io/model_source.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "parakin/model/builtin.hpp"

namespace parakin {
namespace {

const std::vector<std::string> builtin_names = {"example", "rsi-nominal"};
const std::vector<std::string> shipped_names = {"rsi-thesis-original", "rsi-thesis-improved", "rsi-thesis-complete",
                                                "rsi-four-branch", "four-branch-eight-modes"};

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

/// $PARAKIN_MODELS_DIR; else, for an installed tool (PREFIX/bin), PREFIX/share/parakin/models;
/// else the source tree's models/.
std::string shipped_dir() {
  const char* dir = std::getenv("PARAKIN_MODELS_DIR");
  if (dir && *dir) return dir;
  std::error_code e;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", e);
  if (!e) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "parakin" / "models";
    if (std::filesystem::is_directory(installed, e)) return installed.string();
  }
  return PARAKIN_SHIPPED_MODELS_DIR;
}

}  // namespace

const std::vector<std::string>& model_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all = builtin_names;
    all.insert(all.end(), shipped_names.begin(), shipped_names.end());
    return all;
  }();
  return names;
}

AnyModel load_named_model(const std::string& name) {
  AnyModel m;
  if (contains(builtin_names, name) && builtin_model(name, m.model)) return m;
  if (contains(shipped_names, name)) return load_any_model_file(shipped_dir() + "/" + name + ".yaml");
  std::string list;
  for (const std::string& n : model_names()) list += (list.empty() ? "" : ", ") + n;
  throw ModelFileError(name, 0, "", "unknown model (models: " + list + ")");
}

AnyModel load_model_source(const std::string& name_or_path) {
  return contains(model_names(), name_or_path) ? load_named_model(name_or_path) : load_any_model_file(name_or_path);
}

}  // namespace parakin
