// SPDX-License-Identifier: BSD-3-Clause
// parakin monitor (docs/cli.md, docs/fault-monitor.md).
//
//   parakin monitor (--model NAME | --model-file FILE) [--noise-counts S] [--false-alarm P]
//                   [--rate HZ] [--edge-sigma X] [--filter-window N] [--rest-pose X,Y,Z,R,P,Y]
//                   < counts.csv > status.jsonl
//
// Runs the estimation pipeline (parakin/estimation/estimator.hpp) over a counts log, one row
// per cycle in order, with the settings hcd gives it, and writes one JSON line per row:
//   {"row": n, "mode": ..., "detected": bool, "isolated": "ch21" | null, "suspect": "branch B" | null,
//    "status": ..., "reason": ..., "latched": ["ch21", ...], "rpy": [...] | null,
//    "position": [...] | null, "quaternion": [w, x, y, z] | null, "position_sigma": s | null,
//    "statistic": T, "flags": F}
// The pose is the handle frame's in F0, in the model's unit (the one hcd streams, before its
// mounting transform and the conversion to metres); position_sigma is sqrt(trace) of the
// monitor's position covariance. Sample times come from the log's time_s column, else
// row / rate. Exit status 0; 2 on bad arguments or a malformed row (one line on stderr
// naming the line and column).

#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "parakin/estimation/estimator.hpp"
#include "parakin/io/counts_log.hpp"

namespace parakin::cli {
namespace {

using Json = nlohmann::ordered_json;

struct MonitorSettings {
  ModelChoice model;
  estimation::Settings estimation;
  double rate_hz = 1000;
  double edge_sigma = 0;  ///< model unit
  std::vector<double> rest_pose;
};

Json channel_name(int channel) {
  if (channel < 0) return nullptr;
  return "ch" + std::to_string(channel);
}

Json status_line(const Model<double>& model, std::uint64_t row, const estimation::Estimate<double>& e) {
  const estimation::Health& h = e.health;
  const double metres_per_unit = metres_per(model.unit);
  Json out;
  out["row"] = row;
  out["mode"] = fault::to_string(h.mode);
  out["detected"] = h.detected;
  out["isolated"] = channel_name(h.isolated_channel);
  out["suspect"] = h.suspect_branch >= 0 ? Json("branch " + model.branches[h.suspect_branch].name) : Json(nullptr);
  out["status"] = fault::to_string(h.status);
  out["reason"] = fault::to_string(h.reason);
  Json latched = Json::array();
  for (int ch = 0; ch < device::max_channels; ++ch)
    if (h.latched_channels >> ch & 1u) latched.push_back(channel_name(ch));
  out["latched"] = latched;
  if (e.fresh && (e.flags & stream::flag::pose_valid)) {
    const Vector3<double> rpy = rpy_from_rotation(e.T_0E.R);
    out["rpy"] = {rpy[0], rpy[1], rpy[2]};
    out["position"] = {e.T_0E.p[0], e.T_0E.p[1], e.T_0E.p[2]};
    const Eigen::Vector4d q = quaternion_from_rotation<double>(e.T_0E.R);
    out["quaternion"] = {q[0], q[1], q[2], q[3]};
    out["position_sigma"] = h.position_sigma > 0 ? Json(h.position_sigma / metres_per_unit) : Json(nullptr);
  } else {
    out["rpy"] = nullptr;
    out["position"] = nullptr;
    out["quaternion"] = nullptr;
    out["position_sigma"] = nullptr;
  }
  out["statistic"] = h.statistic;
  out["flags"] = e.flags;
  return out;
}

int run_monitor(MonitorSettings& o) {
  const Model<double> model = load_model(o.model, "monitor");
  o.estimation.edge_sigma_m = o.edge_sigma * metres_per(model.unit);
  if (!o.rest_pose.empty()) std::copy(o.rest_pose.begin(), o.rest_pose.end(), o.estimation.rest_pose.begin());
  if (const std::string why = estimation::invalid_reason(o.estimation); !why.empty())
    throw UsageError("monitor: " + why);
  estimation::EstimatorModel<double> state(model, o.estimation);
  estimation::Estimator<double> estimator(o.estimation);
  estimator.set_model(&state);
  try {
    CountsLogReader reader(std::cin, "<stdin>");
    CountsRow row;
    std::uint64_t n = 0;
    while (reader.next(row)) {
      const double t = std::isfinite(row.time_s) ? row.time_s : double(n) / o.rate_hz;
      row.frame.t_mono_ns = std::llround(1e9 * t);
      std::cout << status_line(model, n, estimator.step(row.frame)).dump() << "\n";
      ++n;
    }
    std::cout.flush();
  } catch (const CountsLogError& e) {
    std::cout.flush();
    throw UsageError(e.what());
  }
  return 0;
}

}  // namespace

void add_monitor_commands(CLI::App& app, Subcommands& out) {
  auto o = std::make_shared<MonitorSettings>();
  CLI::App* cmd = app.add_subcommand(
      "monitor", "The estimation pipeline hcd runs, over a counts log (CSV on stdin); one JSON status line per row");
  add_model_options(cmd, o->model);
  cmd->add_option("--noise-counts", o->estimation.noise_counts,
                  "Standard deviation of one reading, counts (default 0.7)")
      ->type_name("S")
      ->check(finite_non_negative);
  cmd->add_option("--false-alarm", o->estimation.false_alarm,
                  "Per-sample false-alarm probability of each test (default 1e-7)")
      ->type_name("P")
      ->check(real_in(1e-15, 0.1));
  cmd->add_option("--rate", o->rate_hz, "Sample rate when the log has no time_s column, Hz (default 1000)")
      ->type_name("HZ")
      ->check(real_in(1e-3, 1e6));
  cmd->add_option("--edge-sigma", o->edge_sigma,
                  "Model error: standard deviation of each platform edge closure, model unit (default 0)")
      ->type_name("X")
      ->check(finite_non_negative);
  cmd->add_option("--filter-window", o->estimation.filter_window,
                  "Moving average of the readings the pose is computed from, samples (default 5)")
      ->type_name("N")
      ->check(integer_in(1, estimation::max_filter_window));
  cmd->add_option("--rest-pose", o->rest_pose,
                  "Platform in F0 at rest, the start-up choice of assembly mode: x,y,z (m),roll,pitch,yaw (rad) "
                  "(default 0,0,-0.0677164,0,0,0)")
      ->type_name("X,Y,Z,R,P,Y")
      ->delimiter(',')
      ->expected(6);
  out.push_back({cmd, [o] { return run_monitor(*o); }});
}

}  // namespace parakin::cli
