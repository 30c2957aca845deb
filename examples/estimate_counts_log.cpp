// SPDX-License-Identifier: BSD-3-Clause
// The estimation pipeline over a counts log (CSV on stdin, as `hcd --export-csv` writes):
// one line per row with the flags, the isolated channel and the handle position (inches,
// F0) — what `parakin monitor` does, in 40 lines.
#include <cstdio>
#include <iostream>

#include "parakin/estimation/estimator.hpp"
#include "parakin/io/counts_log.hpp"
#include "parakin/model/builtin.hpp"

int main() {
  using namespace parakin;
  const estimation::Settings settings;  // hcd's defaults: 0.7-count noise, the RSI rest pose, ...
  if (const std::string why = estimation::invalid_reason(settings); !why.empty()) {
    std::fprintf(stderr, "settings: %s\n", why.c_str());
    return 2;
  }
  estimation::EstimatorModel<double> model(rsi_nominal_model(), settings);
  estimation::Estimator<double> estimator(settings);
  estimator.set_model(&model);
  try {
    CountsLogReader log(std::cin, "<stdin>");
    CountsRow row;
    for (int n = 0; log.next(row); ++n) {
      const estimation::Estimate<double>& e = estimator.step(row.frame);
      const bool posed = e.fresh && (e.flags & stream::flag::pose_valid);
      std::printf("%d flags %#06x isolated %3d", n, unsigned(e.flags), e.isolated_channel);
      if (posed) std::printf("  p %8.4f %8.4f %8.4f in", e.T_0E.p[0], e.T_0E.p[1], e.T_0E.p[2]);
      std::printf("\n");
    }
  } catch (const CountsLogError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
