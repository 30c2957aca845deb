// SPDX-License-Identifier: BSD-3-Clause
// parakin calibrate, simulate, capture (docs/calibration.md, docs/cli.md).
//
//   parakin calibrate (--model NAME | --model-file FILE) --level original|improved|complete
//                     [--free NAMES] [--fix NAMES] --log data.csv [--fixture] --out calibrated.yaml
//                     --summary summary.json [--report report.html]
//
// Reads a counts log (io/counts_log.hpp), calibrates (calibration/calibrate.hpp) and writes
// the calibrated model file, the JSON summary and optionally an HTML report, each
// atomically and only once the calibration has run. Exit status: 0 converged; 1 ran but did
// not converge (files still written, "converged": false); 2 bad arguments or input.

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/io/atomic_file.hpp"
#include "parakin/io/counts_log.hpp"
#include "parakin/io/model_file.hpp"
#include "report.hpp"

namespace parakin::cli {
namespace {

using Json = nlohmann::ordered_json;
using namespace parakin::calibration;

const char* const edge_names[3] = {"AB", "BC", "AC"};

Json number_or_null(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

Json residual_json(const std::array<EdgeStats, 3>& st) {
  Json j = Json::object();
  for (int k = 0; k < 3; ++k)
    j[edge_names[k]] = {{"min", st[k].min}, {"max", st[k].max}, {"mean", st[k].mean}, {"std", st[k].std}};
  return j;
}

Json summary_json(const Model<double>& start, const Result& r, const std::string& level, std::size_t poses) {
  Json params = Json::object(), errors = Json::object();
  for (int i = 0; i < parameter_count; ++i) {
    if (!r.free[i]) continue;
    params[parameter_name(start, i)] = r.values[i];
    errors[parameter_name(start, i)] = number_or_null(r.std_errors[i]);
  }
  const Identifiability& id = r.identifiability;
  Json j = {{"converged", r.converged},
            {"iterations", r.iterations},
            {"cost", {{"initial", r.initial_cost}, {"final", r.final_cost}}},
            {"parameters", params},
            {"std_errors", errors},
            {"not_identifiable", id.not_identifiable},
            {"residuals", {{"before", residual_json(r.before)}, {"after", residual_json(r.after)}}}};
  j["identifiability"] = {{"free", r.free_count},
                          {"rank", id.rank},
                          {"condition_number", number_or_null(id.condition_number)},
                          {"O1", id.O1},
                          {"O2", id.O2},
                          {"O3", id.O3},
                          {"O4_noise_amplification", id.O4},
                          {"singular_values", id.singular_values}};
  j["level"] = level;
  j["poses"] = poses;
  j["starts"] = r.starts;
  j["message"] = r.message;
  return j;
}

/// The model of a command that reads or makes counts: UsageError when no joint has a sensor.
Model<double> load_sensed_model(const ModelChoice& c, const std::string& command) {
  const Model<double> m = load_model(c, command);
  int wired = 0;
  for (const auto& b : m.branches)
    for (const auto& s : b.sensors) wired += device::channel_valid(s.channel);
  if (wired == 0)
    throw UsageError(command + ": model " + m.name + " has no sensors wired (no joint has an A/D channel); " + command +
                     " needs a device model such as rsi-nominal");
  return m;
}

std::vector<PoseSample> read_poses(const Model<double>& model, const std::string& path) {
  CountsLog log;
  try {
    log = load_counts_log(path);
  } catch (const CountsLogError& e) {
    throw UsageError(e.what());
  }
  std::vector<PoseSample> poses;
  try {
    for (const CountsRow& row : log.rows) {
      PoseSample s = pose_from_frame(model, row.frame, row.line);
      s.has_fixture = row.has_fixture;
      s.fixture = row.fixture;
      poses.push_back(s);
    }
  } catch (const CalibrationInputError& e) {
    throw UsageError(path + ":" + std::string(e.what()).substr(5));  // "line N: ..." -> "FILE:N: ..."
  }
  return poses;
}

struct CalibrateArgs {
  ModelChoice model;
  std::string level, free, fix, log, out, summary, report, objective, edges;
  bool fixture = false, mount = false, joint_level = false;
  double orientation_weight = 1.0, huber = 0;
  int max_iterations = 200, starts = 8;
};

/// Three edge lengths AB,BC,AC, each in (0, max_edge] model units.
Vector3<double> parse_edges(const std::string& text) {
  constexpr double max_edge = 1e4;
  Vector3<double> e;
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = k < 2 ? text.find(',', start) : text.size();
    try {
      if (comma == std::string::npos || (k == 2 && text.find(',', start) != std::string::npos))
        throw std::invalid_argument("not three lengths");
      e[k] = parse_real(text.substr(start, comma - start), 0, max_edge);
      if (!(e[k] > 0)) throw std::invalid_argument("0 not > 0");
    } catch (const std::invalid_argument& err) {
      throw UsageError("calibrate: --edges: expected three positive lengths AB,BC,AC (at most " +
                       show_number(max_edge) + " model units), got \"" + text + "\": " + err.what());
    }
    start = comma + 1;
  }
  return e;
}

int run_calibrate(const CalibrateArgs& a) {
  const Model<double> start = load_sensed_model(a.model, "calibrate");
  Level level;
  if (!level_from_string(a.level, level))
    throw UsageError("calibrate: --level: expected original, improved or complete, got \"" + a.level + "\"");
  Options o;
  try {
    o.free = free_parameters(start, level, a.free, a.fix);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("calibrate: ") + e.what());
  }
  o.objective = a.fixture ? Objective::both : Objective::distances;
  if (!a.objective.empty()) {
    if (a.objective == "distances") o.objective = Objective::distances;
    else if (a.objective == "fixture") o.objective = Objective::fixture;
    else if (a.objective == "both") o.objective = Objective::both;
    else throw UsageError("calibrate: --objective: expected distances, fixture or both, got \"" + a.objective + "\"");
  }
  o.fixture_mount = a.mount;
  o.orientation_weight = a.orientation_weight;
  o.max_iterations = a.max_iterations;
  o.max_starts = a.starts;
  if (a.huber > 0) {
    o.huber = true;
    o.loss_scale = a.huber;
  }
  if (!a.edges.empty()) {
    o.has_edges = true;
    o.edges = parse_edges(a.edges);
  }
  try {
    check_outputs(a.report.empty() ? std::vector<std::string>{a.out, a.summary}
                                   : std::vector<std::string>{a.out, a.summary, a.report});
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("calibrate: ") + e.what() + " (nothing written)");
  }
  const std::vector<PoseSample> poses = read_poses(start, a.log);
  if (o.objective != Objective::distances) {
    bool any = false;
    for (const PoseSample& s : poses) any = any || s.has_fixture;
    if (!any) throw UsageError("calibrate: " + a.log + ": --fixture needs the fixture columns x y z thx thy thz");
  }
  Result r;
  try {
    r = calibrate(a.joint_level ? joint_level_calibration(start, poses) : start, poses, o);
  } catch (const std::invalid_argument& e) {  // CalibrationError, CalibrationInputError
    throw UsageError("calibrate: " + a.log + ": " + e.what());
  }
  const Json summary = summary_json(start, r, a.level, poses.size());
  save_model_file(r.model, a.out);
  try {
    write_file_atomically(a.summary, summary.dump(2) + "\n");
    if (!a.report.empty()) write_file_atomically(a.report, calibration_report_html(start, r, a.log));
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("calibrate: ") + e.what());
  }
  if (!r.converged) std::cerr << "parakin: calibrate: did not converge: " << one_line(r.message) << "\n";
  return r.converged ? 0 : exit_incomplete;
}

// --- simulate -------------------------------------------------------------------------

struct SimulateArgs {
  ModelChoice model;
  int poses = 0, samples = 20, hold = 0, move = 25;
  bool fixture = false, no_quantise = false;
  double noise = 0.7;
  std::uint64_t seed = 1;
  std::string out;
};

int run_simulate(const SimulateArgs& a) {
  const Model<double> truth = load_sensed_model(a.model, "simulate");
  if ((a.poses > 0) == a.fixture) throw UsageError("simulate: give one of --poses N (N > 0) or --fixture");
  sim::SensorOptions so;
  so.noise_counts = a.noise;
  so.samples_averaged = a.samples;
  so.quantise = !a.no_quantise;
  CountsLog log;
  log.columns.time = true;
  log.columns.fixture = a.fixture;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (device::channel_valid(truth.branches[i].sensors[j].channel))
        log.columns.channels.push_back(truth.branches[i].sensors[j].channel);
  if (a.hold > 0) {  // a raw recording: one row per sample
    if (a.fixture) throw UsageError("simulate: --hold makes a recording of random poses, not of the fixture");
    so.samples_averaged = 1;
    for (const device::Frame& f : simulate_recording(truth, a.poses, a.hold, a.move, so, a.seed)) {
      CountsRow row;
      row.time_s = double(f.t_mono_ns) * 1e-9;
      row.frame = f;
      log.rows.push_back(row);
    }
    try {
      save_counts_log(log, a.out);
    } catch (const CountsLogError& e) {
      throw UsageError(e.what());
    }
    return 0;
  }
  std::vector<SimulatedPose> poses;
  int skipped = 0;
  try {
    poses = a.fixture ? simulate_fixture_poses(truth, so, a.seed, &skipped)
                      : simulate_random_poses(truth, a.poses, so, a.seed);
  } catch (const CalibrationInputError& e) {
    throw UsageError(std::string("simulate: ") + e.what());
  }
  for (std::size_t k = 0; k < poses.size(); ++k) {
    CountsRow row;
    row.time_s = double(k);
    row.frame = poses[k].frame;
    row.has_fixture = poses[k].has_fixture;
    row.fixture = poses[k].fixture;
    log.rows.push_back(row);
  }
  try {
    save_counts_log(log, a.out);
  } catch (const CountsLogError& e) {
    throw UsageError(e.what());
  }
  if (skipped > 0)
    std::cerr << "parakin: simulate: " << skipped << " fixture poses of Table 5.2 are out of reach of the model, skipped\n";
  return 0;
}

// --- capture ---------------------------------------------------------------------------

struct CaptureArgs {
  ModelChoice model;
  std::string log, out, level = "improved", free, fix;
  int window = 20, max_poses = 100;
  double still = 4.0, separation = 30.0;
};

int run_capture(const CaptureArgs& a) {
  const Model<double> model = load_sensed_model(a.model, "capture");
  Level level;
  if (!level_from_string(a.level, level))
    throw UsageError("capture: --level: expected original, improved or complete, got \"" + a.level + "\"");
  Options o;
  try {
    o.free = free_parameters(model, level, a.free, a.fix);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("capture: ") + e.what());
  }
  CountsLog log;
  try {
    log = load_counts_log(a.log);
  } catch (const CountsLogError& e) {
    throw UsageError(e.what());
  }
  std::vector<device::Frame> frames;
  for (const CountsRow& row : log.rows) frames.push_back(row.frame);
  const int first_line = log.rows.front().line;
  const std::vector<PoseSample> still = still_poses(model, frames, a.window, a.still, first_line);
  const std::vector<PoseSample> poses = spread_poses(still, a.max_poses, a.separation);
  int free = 0;
  for (bool f : o.free) free += f;
  Json verdict = {{"frames", frames.size()}, {"still_poses", still.size()}, {"poses", poses.size()},
                  {"level", a.level}, {"free", free}};
  Json advice = Json::array();
  bool good = int(poses.size()) >= free;
  if (!good)
    advice.push_back("only " + std::to_string(poses.size()) + " distinct still poses for " + std::to_string(free) +
                     " free parameters: hold the handle still (" + std::to_string(a.window) +
                     " samples) at more places");
  if (poses.size() * 3 > std::size_t(free)) {
    const Identifiability id = assess(model, poses, o);
    verdict["rank"] = id.rank;
    verdict["condition_number"] = number_or_null(id.condition_number);
    verdict["not_identifiable"] = id.not_identifiable;
    if (!(id.condition_number < 1000)) {
      good = false;
      advice.push_back("condition number over 1000: spread the poses over the whole workspace");
    } else if (!(id.condition_number < 100)) {
      advice.push_back("condition number over 100 (the usual bar for a reliable set): more poses near the workspace limits help");
    }
  }
  const auto cover = coverage(poses);
  Json cj = Json::object();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const std::string pot = model.branches[i].name + std::to_string(j + 1);
      cj[pot] = cover[i][j];
      if (cover[i][j] < 0.1) {
        good = false;
        advice.push_back("pot " + pot + " moved over less than 10% of its span");
      }
    }
  verdict["coverage"] = cj;
  verdict["good"] = good;
  verdict["advice"] = advice;
  CountsLog out;
  out.columns.time = log.columns.time;
  out.columns.channels = log.columns.channels;
  for (const PoseSample& p : poses) {
    CountsRow row;
    const CountsRow& src = log.rows[std::size_t(p.line - first_line)];
    row.time_s = src.time_s;
    row.frame = src.frame;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) row.frame.counts[model.branches[i].sensors[j].channel] = p.counts[i][j];
    out.rows.push_back(row);
  }
  if (!out.rows.empty()) {
    try {
      save_counts_log(out, a.out);
    } catch (const CountsLogError& e) {
      throw UsageError(e.what());
    }
  }
  std::cout << verdict.dump() << "\n";
  return good ? 0 : exit_incomplete;
}

}  // namespace

void add_calibration_commands(CLI::App& app, Subcommands& out) {
  auto c = std::make_shared<CalibrateArgs>();
  CLI::App* cal = app.add_subcommand("calibrate", "Kinematic calibration from a counts log (docs/calibration.md)");
  add_model_options(cal, c->model);
  cal->add_option("--level", c->level, "Model level: original (29 free), improved (44), complete (59)")->required();
  cal->add_option("--free", c->free, "Also free these parameters (names, globs like zb_*, or pots/gains/offsets/geometry)");
  cal->add_option("--fix", c->fix, "Fix these parameters (same syntax)");
  cal->add_option("--log", c->log, "Counts log (CSV: ch18..ch26, optional fixture x y z thx thy thz)")->required();
  cal->add_flag("--fixture", c->fixture, "Add the fixture pose error (eq. 5.6) to the distance errors");
  cal->add_option("--objective", c->objective, "distances (default), fixture, or both");
  cal->add_flag("--joint-level", c->joint_level, "Start from the joint-level regression on the fixture poses (5.3.1)");
  cal->add_flag("--fixture-mount", c->mount, "Estimate the fixture's mounting pose (6 nuisance parameters)");
  cal->add_option("--orientation-weight", c->orientation_weight, "w of eq. 5.6 (model unit per radian)")
      ->check(finite_non_negative);
  cal->add_option("--edges", c->edges, "Measured platform edge lengths AB,BC,AC (e.g. CMM, D.3)");
  cal->add_option("--huber", c->huber, "Huber loss with this scale (model unit); 0: none")->check(finite_non_negative);
  cal->add_option("--max-iterations", c->max_iterations, "Levenberg-Marquardt iterations per solve")
      ->check(integer_in(1, 1000000));
  cal->add_option("--starts", c->starts, "Most starts to try (1: plain Levenberg-Marquardt)")->check(integer_in(1, 1000000));
  cal->add_option("--out", c->out, "Calibrated model file (YAML)")->required();
  cal->add_option("--summary", c->summary, "Summary (JSON)")->required();
  cal->add_option("--report", c->report, "HTML report");
  out.push_back({cal, [c] { return run_calibrate(*c); }});

  auto s = std::make_shared<SimulateArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Simulated calibration data from a known device (counts log)");
  add_model_options(sim, s->model);
  sim->add_option("--poses", s->poses, "Random reachable poses over the workspace")->check(integer_in(1, 1000000));
  sim->add_flag("--fixture", s->fixture, "The fixture poses of thesis Table 5.2 (with fixture columns)");
  sim->add_option("--samples-per-pose", s->samples, "Samples averaged per pose")->check(integer_in(1, 1000000));
  sim->add_option("--noise-counts", s->noise, "Noise of one sample, counts (std)")->check(finite_non_negative);
  sim->add_option("--seed", s->seed, "Random seed");
  sim->add_flag("--no-quantise", s->no_quantise, "Do not round samples to whole counts");
  sim->add_option("--hold", s->hold, "A raw recording instead (for capture): each pose held this many samples")
      ->check(integer_in(1, 1000000));
  sim->add_option("--move", s->move, "With --hold: samples moving between poses")->check(integer_in(0, 1000000));
  sim->add_option("--out", s->out, "Counts log to write (CSV)")->required();
  out.push_back({sim, [s] { return run_simulate(*s); }});

  auto k = std::make_shared<CaptureArgs>();
  CLI::App* cap = app.add_subcommand("capture", "Still, well-spread poses from a recording, and whether they suffice");
  add_model_options(cap, k->model);
  cap->add_option("--log", k->log, "Recording (counts log, one row per sample)")->required();
  cap->add_option("--out", k->out, "Selected poses (counts log, averaged)")->required();
  cap->add_option("--window", k->window, "Samples a still pose lasts at least")->check(integer_in(1, 1000000));
  cap->add_option("--still-counts", k->still, "Largest change of any pot within a still pose, counts")
      ->check(finite_non_negative);
  cap->add_option("--max-poses", k->max_poses, "Most poses to keep")->check(integer_in(1, 1000000));
  cap->add_option("--min-separation", k->separation, "Smallest distance between kept poses (counts over the nine pots)")
      ->check(finite_non_negative);
  cap->add_option("--level", k->level, "Model level the set is judged for");
  cap->add_option("--free", k->free, "Also free these parameters");
  cap->add_option("--fix", k->fix, "Fix these parameters");
  out.push_back({cap, [k] { return run_capture(*k); }});
}

}  // namespace parakin::cli
