// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Where the tools' model comes from: a built-in model (example, rsi-nominal), a model file
/// shipped in models/ named without its .yaml (rsi-thesis-complete, ...), or a file path.
/// One list of names for every tool. Setup-time code: allocates, throws ModelFileError.

#include <string>
#include <vector>

#include "parakin/io/model_file.hpp"

namespace parakin {

/// Every model name, the built-in ones first.
const std::vector<std::string>& model_names();

/// The model called `name` (one of model_names()); ModelFileError "unknown model" listing
/// the names otherwise. The shipped files are read from $PARAKIN_MODELS_DIR if set, else
/// from PREFIX/share/parakin/models for a tool installed in PREFIX/bin, else from the source
/// tree's models/.
AnyModel load_named_model(const std::string& name);

/// A name of model_names(), else a model file path.
AnyModel load_model_source(const std::string& name_or_path);

}  // namespace parakin
