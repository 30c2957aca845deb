// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Model files: a `Model<double>` as YAML (format: docs/model-file.md, `version: 1`), or,
/// with four branches, a `FourBranchModel<double>` (the 3-4 form, thesis chapter 4:
/// branches 0 and 1 concurrent, their attachment_P equal).
///
/// Setup-time code (allocates, throws): never call it from the loop. Every failure is a
/// `ModelFileError` whose message is one line, `FILE:LINE: KEY: REASON`, e.g.
///   models/rsi.yaml:14: branches[1].joints[2].alpha: not a number ("1.5x")
/// Reading is strict: a missing required key, an unknown key (a typo), a value of the wrong
/// type, a non-finite number, a sequence of the wrong length, a duplicate key or branch
/// name, an unknown joint type and an unsupported unit or angle unit are all errors.
/// `format_model` writes every field with the shortest decimal that reads back to the same
/// double, so format -> parse is the identity on every model it accepts.
///
/// Built-in models (`builtin_model`, parakin/model/builtin.hpp) are separate: a file is
/// loaded only by path, a built-in only by name.

#include <stdexcept>
#include <string>

#include "parakin/model/four_branch.hpp"
#include "parakin/model/model.hpp"

namespace parakin {

/// The model file format version these functions read and write (`version:` in the file).
inline constexpr int model_file_version = 1;

/// A model file could not be read, parsed, validated or written.
class ModelFileError : public std::runtime_error {
 public:
  /// `line` is 1-based, 0 when no line applies (e.g. the file cannot be opened); `key` is
  /// the key path (`branches[1].joints[2].alpha`), empty for the whole document.
  ModelFileError(std::string source, int line, std::string key, std::string reason);

  /// The parts of what(), `SOURCE:LINE: KEY: REASON`, as given to the constructor.
  ///@{
  const std::string& source() const { return source_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }
  ///@}

 private:
  std::string source_, key_, reason_;
  int line_;
};

/// A model file's plausible values (docs/model-file.md): every length and offset within
/// +-max_model_length of the model's unit, every angle within +-max_model_angle rad, every
/// sensor gain within +-max_sensor_gain per count (and not zero on a wired channel).
///@{
constexpr double max_model_length = 1e4;
constexpr double max_model_angle = 4 * 3.14159265358979323846;
constexpr double max_sensor_gain = 1;
///@}
/// The largest model file read (docs/limits.md).
constexpr std::size_t max_model_file_bytes = std::size_t(1) << 20;
/// Reads and validates the model file at `path`.
Model<double> load_model_file(const std::string& path);

/// Parses model-file text; `source_name` (usually the path) is the file named in errors.
Model<double> parse_model(const std::string& yaml_text, const std::string& source_name);

/// The model-file text of `model`. Infinite joint limits are written as `.inf` / `-.inf`;
/// T_PE as `rpy` when that reproduces its rotation matrix exactly, else as `rotation`.
std::string format_model(const Model<double>& model);

/// Writes `format_model(model)` to `path` atomically: the text is first checked to read back
/// (a model with non-finite parameters is refused), written to a temporary file in the same
/// directory, flushed with fsync and renamed over `path`, so `path` is either the old file
/// or the complete new one. An existing file's permissions are kept.
void save_model_file(const Model<double>& model, const std::string& path);

/// A model file of either form: four_branch says which member holds it.
struct AnyModel {
  bool four_branch = false;      ///< true: `four` holds the model, else `model`
  Model<double> model;           ///< three branches (four_branch false)
  FourBranchModel<double> four;  ///< the 3-4 form (four_branch true)
};

/// Reads and validates the four-branch (3-4 form) model file at `path`: four branches,
/// branches[1].attachment_P equal to branches[0].attachment_P, and the platform triangle
/// (attachment_P of branches 0, 2, 3) not collinear.
FourBranchModel<double> load_four_branch_model_file(const std::string& path);
/// Parses four-branch model-file text, checked as load_four_branch_model_file does;
/// `source_name` is the file named in errors.
FourBranchModel<double> parse_four_branch_model(const std::string& yaml_text, const std::string& source_name);

/// Either form, by the number of branches in the file (3 or 4).
AnyModel load_any_model_file(const std::string& path);
/// Parses model-file text of either form; `source_name` is the file named in errors.
AnyModel parse_any_model(const std::string& yaml_text, const std::string& source_name);

/// The model-file text of a 3-4 form model (as format_model, with four branches).
std::string format_model(const FourBranchModel<double>& model);

/// Writes `format_model(model)` to `path` atomically (as for three branches).
void save_model_file(const FourBranchModel<double>& model, const std::string& path);

}  // namespace parakin
