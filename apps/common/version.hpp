// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The line every tool's --version prints: the release, and the versions of the formats it
// reads and writes.

#include <string>

#include "parakin/io/model_file.hpp"
#include "parakin/stream/packet.hpp"

namespace parakin::cli {

inline std::string version_line(const std::string& tool) {
  return tool + " " + PARAKIN_VERSION + " (model file version " + std::to_string(model_file_version) +
         ", stream protocol version " + std::to_string(stream::protocol_version) + ")";
}

}  // namespace parakin::cli
