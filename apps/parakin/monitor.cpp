// parakin monitor (docs/cli.md, docs/fault-monitor.md).
//
//   parakin monitor (--model NAME | --model-file FILE) [--noise-counts S] [--false-alarm P]
//                   [--rate HZ] [--edge-sigma X] < counts.csv > status.jsonl
//
// Runs the fault monitor (parakin/fault/monitor.hpp) over a counts log exactly as the daemon
// does, one row per cycle in order, and writes one JSON line per row:
//   {"row": n, "mode": ..., "detected": bool, "isolated": "ch21" | null, "suspect": "branch B" | null,
//    "status": ..., "reason": ..., "latched": ["ch21", ...], "rpy": [...] | null,
//    "position": [...] | null, "position_sigma": s | null}
// Position in the model's unit; position_sigma is sqrt(trace) of the position covariance.
// Sample times come from the log's time_s column, else row / rate. Exit status 0; 2 on bad
// arguments or a malformed row (one line on stderr naming the line and column).

#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/io/counts_log.hpp"

namespace parakin::cli {
namespace {

using Json = nlohmann::ordered_json;

struct MonitorSettings {
  ModelChoice model;
  double noise_counts = 0.7;
  double false_alarm = 1e-7;
  double rate_hz = 1000;
  double edge_sigma = 0;
};

Json channel_name(const Model<double>& model, int k) {
  if (k < 0) return nullptr;
  return "ch" + std::to_string(model.branches[k / 3].sensors[k % 3].channel);
}

Json status_line(const Model<double>& model, std::uint64_t row, const fault::MonitorStatus<double>& s) {
  Json out;
  out["row"] = row;
  out["mode"] = fault::to_string(s.mode);
  out["detected"] = s.detected;
  out["isolated"] = channel_name(model, s.isolated);
  out["suspect"] = s.suspect_branch >= 0 ? Json("branch " + model.branches[s.suspect_branch].name) : Json(nullptr);
  out["status"] = fault::to_string(s.status);
  out["reason"] = fault::to_string(s.reason);
  Json latched = Json::array();
  for (int k = 0; k < fault::joint_count; ++k)
    if (fault::has(s.latched, k)) latched.push_back(channel_name(model, k));
  out["latched"] = latched;
  if (s.pose_valid) {
    const Vector3<double> rpy = rpy_from_rotation(s.T_0P.R);
    out["rpy"] = {rpy[0], rpy[1], rpy[2]};
    out["position"] = {s.T_0P.p[0], s.T_0P.p[1], s.T_0P.p[2]};
    out["position_sigma"] = s.covariance_valid ? Json(s.position_sigma()) : Json(nullptr);
  } else {
    out["rpy"] = nullptr;
    out["position"] = nullptr;
    out["position_sigma"] = nullptr;
  }
  out["statistic"] = s.statistic;
  return out;
}

int run_monitor(const MonitorSettings& o) {
  const Model<double> model = load_model(o.model, "monitor");
  fault::MonitorOptions options;
  options.noise_counts.fill(o.noise_counts);
  options.false_alarm = o.false_alarm;
  options.edge_sigma = o.edge_sigma;
  if (o.noise_counts < 0.3) options.checks.frozen_samples = 0;  // quiet data repeats legitimately
  fault::Monitor<double> monitor(model, options);
  try {
    CountsLogReader reader(std::cin, "<stdin>");
    CountsRow row;
    std::uint64_t n = 0;
    while (reader.next(row)) {
      const double t = std::isfinite(row.time_s) ? row.time_s : double(n) / o.rate_hz;
      std::cout << status_line(model, n, monitor.update(row.frame, t)).dump() << "\n";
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
      "monitor", "Sensor fault monitor over a counts log (CSV on stdin); one JSON status line per row");
  add_model_options(cmd, o->model);
  cmd->add_option("--noise-counts", o->noise_counts, "Standard deviation of one reading, counts (default 0.7)")
      ->type_name("S")
      ->check(finite_non_negative);
  cmd->add_option("--false-alarm", o->false_alarm, "Per-sample false-alarm probability of each test (default 1e-7)")
      ->type_name("P")
      ->check(real_in(1e-15, 0.5));
  cmd->add_option("--rate", o->rate_hz, "Sample rate when the log has no time_s column, Hz (default 1000)")
      ->type_name("HZ")
      ->check(real_in(1e-3, 1e6));
  cmd->add_option("--edge-sigma", o->edge_sigma,
                  "Model error: standard deviation of each platform edge closure, model unit (default 0)")
      ->type_name("X")
      ->check(finite_non_negative);
  out.push_back({cmd, [o] { return run_monitor(*o); }});
}

}  // namespace parakin::cli
