// SPDX-License-Identifier: BSD-3-Clause
#include "parakin/drivers/replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "parakin/drivers/recording.hpp"
#include "parakin/io/counts_log.hpp"

namespace parakin::drivers {

ReplayLog load_replay_log(const std::string& path) {
  ReplayLog log;
  if (is_recording_file(path)) {
    Recording r = read_recording(path);
    log.frames = std::move(r.frames);
    log.rate_hz = r.rate_hz;
    log.warning = std::move(r.error);
  } else {
    CountsLog csv = load_counts_log(path);
    std::vector<double> steps;
    for (std::size_t k = 0; k < csv.rows.size(); ++k) {
      log.frames.push_back(csv.rows[k].frame);
      if (k > 0 && std::isfinite(csv.rows[k].time_s)) steps.push_back(csv.rows[k].time_s - csv.rows[k - 1].time_s);
    }
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + std::ptrdiff_t(steps.size() / 2), steps.end());
      const double step = steps[steps.size() / 2];
      if (step > 0) log.rate_hz = 1.0 / step;
    }
  }
  if (log.frames.empty())
    throw std::runtime_error(path + ": no frames to replay" + (log.warning.empty() ? "" : " (" + log.warning + ")"));
  return log;
}

}  // namespace parakin::drivers
