// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// A model as hcd runs it: the estimation pipeline's model (estimation/estimator.hpp), and
/// what the daemon reports of it (name, hash, where it came from). Built off the loop, then
/// handed over (Loop::offer_model).

#include <cstdint>
#include <string>

#include "parakin/estimation/estimator.hpp"

namespace parakin::hcd {

struct ModelState : estimation::EstimatorModel<double> {
  std::uint64_t hash = 0;  ///< FNV-1a 64 of format_model(model)
  std::string source;      ///< built-in name or file path

  template <class DeviceModel>
  ModelState(const DeviceModel& m, std::uint64_t model_hash, std::string from, const estimation::Settings& settings)
      : EstimatorModel(m, settings), hash(model_hash), source(std::move(from)) {}

  const std::string& name() const noexcept { return four ? four->model.name : model().name; }
};

using estimation::Health;
using estimation::SensorCounts;

}  // namespace parakin::hcd
