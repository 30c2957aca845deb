// SPDX-License-Identifier: BSD-3-Clause
// parakin calibrate, simulate, capture (docs/calibration.md, docs/cli.md).
//
//   parakin calibrate (--model NAME | --model-file FILE) --level original|improved|complete
//                     [--free NAMES] [--fix NAMES] --log data.csv [--fixture] [--validate LOG] [--folds K]
//                     [--force] --out calibrated.yaml --summary summary.json [--report report.html]
//
// Reads a counts log (io/counts_log.hpp), calibrates (calibration/calibrate.hpp), prints the
// verdict (report.hpp) and writes the calibrated model file (with its provenance), the JSON
// summary and optionally an HTML report, each atomically and only once the calibration has
// run. Exit status: 0 converged; 1 over-fitted (nothing written without --force), or ran
// but did not converge (files still written, "converged": false); 2 bad arguments or input.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/estimation/options.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/io/atomic_file.hpp"
#include "parakin/io/counts_log.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/stream/packet.hpp"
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

/// The over-fitting and advice thresholds (docs/calibration.md "The verdict").
constexpr double min_floor_ratio = 0.7;     ///< fit residual below this times the floor: over-fitting
constexpr double max_fit_ratio = 2.0;       ///< above: the model leaves error the data can see
constexpr double max_held_out_ratio = 1.5;  ///< held-out residual above this (and twice the fit's): over-fitting

/// One sigma of a pose's averaged reading, counts: per-sample noise and the quantisation
/// of whole counts (fault::reading_variance), over `samples` samples.
double pose_noise_counts(double noise_counts, int samples) {
  fault::MonitorOptions m;
  m.noise_counts.fill(noise_counts);
  return std::sqrt(fault::reading_variance(m, 0) / samples);
}

Json score_json(const Score& s) {
  return {
      {"source", s.source}, {"poses", s.poses}, {"rms", s.rms}, {"noise_floor", s.floor}, {"floor_ratio", s.ratio()}};
}

Json verdict_json(const Model<double>& start, const Verdict& v) {
  Json gauge = Json::array(), undetermined = Json::array();
  for (int i = 0; i < parameter_count; ++i) {
    if (v.gauge[i]) gauge.push_back(parameter_name(start, i));
    if (v.undetermined[i]) undetermined.push_back(parameter_name(start, i));
  }
  Json held = Json::array();
  for (const Score& h : v.held_out) held.push_back(score_json(h));
  return {{"fit", score_json(v.fit)},
          {"held_out", held},
          {"condition_number", number_or_null(v.condition_number)},
          {"condition_number_bar", condition_number_bar},
          {"determined", v.free - v.gauge_count - v.undetermined_count},
          {"gauge", gauge},
          {"undetermined", undetermined},
          {"hcd", {{"noise_counts", v.noise_counts}, {"edge_sigma", v.edge_sigma_m}}},
          {"warnings", v.warnings},
          {"next", v.next}};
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
  std::string level, free, fix, log, out, summary, report, objective, edges, validate, name;
  bool fixture = false, mount = false, joint_level = false, force = false;
  double orientation_weight = 1.0, huber = 0, noise_counts = estimation::Settings{}.noise_counts;
  int max_iterations = 200, starts = 8, samples_per_pose = 20, folds = 0;
};

double rms(const std::vector<std::array<double, 3>>& errors) {
  double sum = 0;
  for (const auto& e : errors) sum += e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  return errors.empty() ? 0 : std::sqrt(sum / (3.0 * double(errors.size())));
}

/// The RMS branch-end distance error that noise of `sigma_counts` (one sigma) on each
/// averaged reading gives `model` on `poses` to first order (d errors / d counts by central
/// differences): the noise floor of a perfect model.
double noise_floor(const Model<double>& model, const std::vector<PoseSample>& poses, double sigma_counts) {
  const Data<double> data(model);
  const double h = 0.5;  // counts
  double sum = 0;
  for (const PoseSample& s : poses)
    for (int c = 0; c < 9; ++c) {
      PoseCounts up = s.counts, down = s.counts;
      up[c / 3][c % 3] += h;
      down[c / 3][c % 3] -= h;
      const std::array<Vector3<double>, 3> pu = branch_ends(model, data, up), pd = branch_ends(model, data, down);
      for (const auto& e : edge_pairs) {
        const double g = ((pu[e[0]] - pu[e[1]]).norm() - (pd[e[0]] - pd[e[1]]).norm()) / (2 * h);
        sum += g * g;
      }
    }
  return poses.empty() ? 0 : sigma_counts * std::sqrt(sum / (3.0 * double(poses.size())));
}

/// Poses every k-th of which (from `first`) is held out (`held` true) or kept.
std::vector<PoseSample> fold(const std::vector<PoseSample>& poses, int k, int first, bool held) {
  std::vector<PoseSample> out;
  for (std::size_t n = 0; n < poses.size(); ++n)
    if ((int(n % std::size_t(k)) == first) == held) out.push_back(poses[n]);
  return out;
}

/// The identifiability on a rich pose set (simulated over the workspace): its null
/// directions are the gauge of the objective, which no recording can determine.
/// Without a pose of this model in the workspace sampler's reach: none found (rank 0).
Identifiability rich_identifiability(const Model<double>& start, const Options& o, int free) {
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  try {
    return assess(start, pose_samples(start, simulate_random_poses(start, std::max(100, 3 * free), exact, 1)), o);
  } catch (const std::exception&) {
    return {};
  }
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string bytes = text.str();
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(stream::fnv1a64(bytes.data(), bytes.size())));
  return b;
}

/// The verdict of a calibration (report.hpp): scores, identifiability, what to do next, and
/// the over-fitting warnings.
Verdict make_verdict(const Model<double>& start, const Result& r, const CalibrateArgs& a, const Options& o,
                     const std::vector<PoseSample>& poses, std::vector<Score> held_out) {
  Verdict v;
  v.model = start.name;
  v.level = a.level;
  v.unit = to_string(start.unit);
  v.poses = poses.size();
  v.free = r.free_count;
  v.rank = r.identifiability.rank;
  v.condition_number = r.identifiability.condition_number;
  v.noise_counts = a.noise_counts;
  v.samples_per_pose = a.samples_per_pose;
  const double sigma = pose_noise_counts(a.noise_counts, a.samples_per_pose);
  const double residuals = 3.0 * double(poses.size());
  v.fit = {"the fit", poses.size(), rms(r.errors_after),
           noise_floor(r.model, poses, sigma) * std::sqrt(std::max(0.0, 1 - v.rank / residuals))};
  v.held_out = std::move(held_out);
  // The data's null space holds the gauge's; of the same dimension it is the gauge.
  const Identifiability rich = rich_identifiability(start, o, r.free_count);
  const bool only_gauge = rich.rank > 0 && v.rank >= rich.rank;
  for (int i = 0; i < parameter_count; ++i) {
    const bool gauge = only_gauge || rich.undetermined[i];
    v.gauge[i] = r.identifiability.undetermined[i] && gauge;
    v.undetermined[i] = r.identifiability.undetermined[i] && !gauge;
    v.gauge_count += v.gauge[i];
    v.undetermined_count += v.undetermined[i];
  }
  const Score& best = v.held_out.empty() ? v.fit : v.held_out.front();
  v.edge_sigma_m = std::sqrt(std::max(0.0, best.rms * best.rms - best.floor * best.floor)) * metres_per(start.unit);

  // Over-fitting (docs/calibration.md "The verdict").
  if (v.fit.ratio() < min_floor_ratio)
    v.warnings.push_back("residual " + three_digits(v.fit.ratio()) + " x the noise floor, below " +
                         show_number(min_floor_ratio) + ": the parameters absorb the noise");
  if (!(v.condition_number <= condition_number_bar))
    v.warnings.push_back("condition number " + three_digits(v.condition_number) + " over " +
                         show_number(condition_number_bar) + ": the poses do not tell the parameters apart");
  if (int(poses.size()) < v.rank)
    v.warnings.push_back(std::to_string(poses.size()) + " poses for rank " + std::to_string(v.rank) +
                         " (independent parameter combinations the fit determines): fewer than one pose, three "
                         "distances, per combination");
  for (const Score& h : v.held_out)
    if (h.ratio() > max_held_out_ratio && h.ratio() > 2 * v.fit.ratio())
      v.warnings.push_back("on " + h.source + " the residual is " + three_digits(h.ratio()) +
                           " x the noise floor, against " + three_digits(v.fit.ratio()) +
                           " on the fit: the model does not carry over to other poses");

  // What to do next.
  if (!v.warnings.empty() || v.undetermined_count > 0) {
    v.next.push_back("record more poses: at least " +
                     std::to_string(2 * std::max(v.rank, r.free_count - v.gauge_count)) +
                     " for this level, held still, spread over the whole workspace");
    const auto cover = coverage(poses);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (cover[i][j] < min_coverage)
          v.next.push_back("move joint " + start.branches[i].name + std::to_string(j + 1) +
                           " over more of its range (" + show_number(std::round(100 * cover[i][j])) +
                           "% of its pot's span so far)");
    if (!v.warnings.empty() && a.level != "original")
      v.next.push_back("or calibrate fewer parameters: --level " +
                       std::string(a.level == "complete" ? "improved" : "original"));
  } else if (v.fit.ratio() > max_fit_ratio) {
    v.next.push_back(a.level == "complete"
                         ? std::string("the residual stays above the noise floor at the complete level: check "
                                       "--noise-counts against a still hold, or outliers (--huber)")
                         : "the model leaves error above the noise floor: try --level " +
                               std::string(a.level == "original" ? "improved" : "complete"));
  }
  if (v.warnings.empty()) {
    if (v.held_out.empty())
      v.next.push_back("score it on poses it was not fitted to: --validate LOG (another recording) or --folds 5");
    v.next.push_back("use it: hcd --model-file " + a.out + " --noise-counts " + show_number(v.noise_counts) +
                     " --edge-sigma " + three_digits(v.edge_sigma_m));
  }
  return v;
}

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
    if (a.objective == "distances")
      o.objective = Objective::distances;
    else if (a.objective == "fixture")
      o.objective = Objective::fixture;
    else if (a.objective == "both")
      o.objective = Objective::both;
    else
      throw UsageError("calibrate: --objective: expected distances, fixture or both, got \"" + a.objective + "\"");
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
  const std::vector<PoseSample> validation =
      a.validate.empty() ? std::vector<PoseSample>{} : read_poses(start, a.validate);
  if (a.folds > int(poses.size()))
    throw UsageError("calibrate: --folds " + std::to_string(a.folds) + ": more folds than the " +
                     std::to_string(poses.size()) + " poses of " + a.log);
  const Model<double> first = a.joint_level ? joint_level_calibration(start, poses) : start;
  const Vector3<double> edges = o.has_edges ? o.edges : platform_edges(start);
  const double sigma = pose_noise_counts(a.noise_counts, a.samples_per_pose);
  Result r;
  std::vector<Score> held_out;
  try {
    r = calibrate(first, poses, o);
    if (!validation.empty())
      held_out.push_back({a.validate, validation.size(), rms(distance_errors(r.model, validation, edges)),
                          noise_floor(r.model, validation, sigma)});
    if (a.folds > 1) {
      std::vector<std::array<double, 3>> errors;
      for (int k = 0; k < a.folds; ++k) {
        const Result rk = calibrate(first, fold(poses, a.folds, k, false), o);
        for (const auto& e : distance_errors(rk.model, fold(poses, a.folds, k, true), edges)) errors.push_back(e);
      }
      held_out.push_back({std::to_string(a.folds) + "-fold cross-validation", poses.size(), rms(errors),
                          noise_floor(r.model, poses, sigma)});
    }
  } catch (const std::invalid_argument& e) {  // CalibrationError, CalibrationInputError
    throw UsageError("calibrate: " + a.log + ": " + e.what());
  }
  const Verdict verdict = make_verdict(start, r, a, o, poses, held_out);
  r.model.name = a.name.empty() ? start.name + "-" + a.level + "-" + utc_now().substr(0, 10) : a.name;
  const std::string date = utc_now();
  Json summary = summary_json(start, r, a.level, poses.size());
  summary["verdict"] = verdict_json(start, verdict);
  summary["provenance"] = {{"model", r.model.name},           {"source_model", start.name}, {"log", a.log},
                           {"log_fnv1a64", file_hash(a.log)}, {"level", a.level},           {"date", date}};
  std::cout << verdict.text();
  flush_stdout();
  if (!verdict.warnings.empty()) {
    for (const std::string& w : verdict.warnings)
      std::cerr << "parakin: calibrate: WARNING: over-fitting: " << w << "\n";
    if (!a.force) {
      std::cerr << "parakin: calibrate: nothing written (--force writes it anyway)\n";
      return exit_incomplete;
    }
  }
  try {
    std::ostringstream head;
    head << "# Calibrated by parakin calibrate, " << date << ": model " << start.name << " at level " << a.level << " ("
         << r.free_count << " free, rank " << r.identifiability.rank << "),\n# from " << a.log << " (" << poses.size()
         << " poses, FNV-1a 64 " << file_hash(a.log) << "). Branch-end distance error RMS "
         << three_digits(rms(r.errors_before)) << " -> " << three_digits(verdict.fit.rms) << " " << verdict.unit << ", "
         << three_digits(verdict.fit.ratio()) << " x the noise floor.\n";
    for (const Score& h : verdict.held_out)
      head << "# Held out, " << h.source << ": RMS " << three_digits(h.rms) << " " << verdict.unit << ", "
           << three_digits(h.ratio()) << " x the noise floor.\n";
    const std::string text = head.str() + format_model(r.model);
    parse_model(text, a.out);  // reads back
    write_file_atomically(a.out, text);
    write_file_atomically(a.summary, summary.dump(2) + "\n");
    if (!a.report.empty()) write_file_atomically(a.report, calibration_report_html(start, r, verdict, a.log));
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
  double noise = 0.7, rate_hz = 50;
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
    for (const device::Frame& f : simulate_recording(truth, a.poses, a.hold, a.move, so, a.seed, a.rate_hz)) {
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
    std::cerr << "parakin: simulate: " << skipped
              << " fixture poses of Table 5.2 are out of reach of the model, skipped\n";
  return 0;
}

// --- capture ---------------------------------------------------------------------------

struct CaptureArgs {
  ModelChoice model;
  std::string log, out, level = "improved", free, fix;
  int max_poses = 100;
  double hold_s = 0.4, rate_hz = 0, still = 4.0, separation = 30.0;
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
  if (log.columns.time == (a.rate_hz > 0))
    throw UsageError("capture: " + a.log +
                     (log.columns.time ? ": has a time_s column; --rate is only for a log without one"
                                       : ": has no time_s column; give the sample rate with --rate HZ"));
  std::vector<device::Frame> frames;
  for (const CountsRow& row : log.rows) {
    frames.push_back(row.frame);
    if (a.rate_hz > 0)
      frames.back().t_mono_ns = std::int64_t(std::llround(double(frames.size() - 1) / a.rate_hz * 1e9));
  }
  const int first_line = log.rows.front().line;
  const std::vector<PoseSample> still = still_poses(model, frames, a.hold_s, a.still, first_line);
  const std::vector<PoseSample> poses = spread_poses(still, a.max_poses, a.separation);
  int free = 0;
  for (bool f : o.free) free += f;
  Json verdict = {{"frames", frames.size()},
                  {"still_poses", still.size()},
                  {"poses", poses.size()},
                  {"level", a.level},
                  {"free", free}};
  Json advice = Json::array();
  bool good = int(poses.size()) >= free;
  if (!good)
    advice.push_back("only " + std::to_string(poses.size()) + " distinct still poses for " + std::to_string(free) +
                     " free parameters: hold the handle still for " + show_number(a.hold_s) +
                     " s or longer at more places");
  if (poses.size() * 3 > std::size_t(free)) {
    const Identifiability id = assess(model, poses, o);
    verdict["rank"] = id.rank;
    verdict["condition_number"] = number_or_null(id.condition_number);
    verdict["not_identifiable"] = id.not_identifiable;
    if (!(id.condition_number <= condition_number_bar)) {
      good = false;
      advice.push_back("condition number " + show_number(id.condition_number) + " over " +
                       show_number(condition_number_bar) +
                       ": spread the poses over the whole workspace, more of them near its limits");
    }
  }
  const auto cover = coverage(poses);
  Json cj = Json::object();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const std::string pot = model.branches[i].name + std::to_string(j + 1);
      cj[pot] = cover[i][j];
      if (cover[i][j] < min_coverage) {
        good = false;
        advice.push_back("pot " + pot + " moved over less than " + show_number(100 * min_coverage) + "% of its span");
      }
    }
  verdict["coverage"] = cj;
  if (!poses.empty()) {
    // The sensor noise as the holds see it, less the quantisation of whole counts (hcd's
    // noise_counts adds it back), and the samples a pose averages: calibrate's settings.
    double variance = 0;
    std::vector<int> samples;
    for (const PoseSample& p : poses) {
      variance += p.spread_counts * p.spread_counts / double(poses.size());
      samples.push_back(p.samples);
    }
    std::nth_element(samples.begin(), samples.begin() + std::ptrdiff_t(samples.size() / 2), samples.end());
    verdict["noise_counts"] = std::max(0.01, std::sqrt(std::max(0.0, variance - 1.0 / 12)));
    verdict["samples_per_pose"] = samples[samples.size() / 2];
  }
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
  cal->add_option("--free", c->free,
                  "Also free these parameters (names, globs like zb_*, or pots/gains/offsets/geometry)");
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
  cal->add_option("--starts", c->starts, "Most starts to try (1: plain Levenberg-Marquardt)")
      ->check(integer_in(1, 1000000));
  cal->add_option("--out", c->out, "Calibrated model file (YAML)")->required();
  cal->add_option("--summary", c->summary, "Summary (JSON)")->required();
  cal->add_option("--report", c->report, "HTML report");
  cal->add_option("--noise-counts", c->noise_counts,
                  "Sensor noise of one sample, counts (one sigma): sets the noise floor")
      ->check(real_in(0.01, 1000));
  cal->add_option("--samples-per-pose", c->samples_per_pose,
                  "Samples averaged into each pose of the log (capture: the hold)")
      ->check(integer_in(1, 100000000));
  cal->add_option("--validate", c->validate, "Score the calibrated model on this counts log too (poses not fitted)");
  cal->add_option("--folds", c->folds, "Score by k-fold cross-validation (K more calibrations); 0: none")
      ->check(integer_in(0, 1000));
  cal->add_option("--name", c->name, "Name of the calibrated model (default: SOURCE-LEVEL-DATE)");
  cal->add_flag("--force", c->force, "Write the files even when the verdict warns of over-fitting");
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
  sim->add_option("--rate", s->rate_hz, "With --hold: sample rate, Hz (time_s)")->check(real_in(1e-3, 1e9));
  sim->add_option("--out", s->out, "Counts log to write (CSV)")->required();
  out.push_back({sim, [s] { return run_simulate(*s); }});

  auto k = std::make_shared<CaptureArgs>();
  CLI::App* cap = app.add_subcommand("capture", "Still, well-spread poses from a recording, and whether they suffice");
  add_model_options(cap, k->model);
  cap->add_option("--log", k->log, "Recording (counts log, one row per sample)")->required();
  cap->add_option("--out", k->out, "Selected poses (counts log, averaged)")->required();
  cap->add_option("--hold", k->hold_s, "Least time a still pose lasts, s")->check(real_in(1e-3, 1e6));
  cap->add_option("--rate", k->rate_hz,
                  "Sample rate, Hz, of a log without a time_s column (hcd records at its rate, "
                  "default 1000)")
      ->default_str("from time_s")
      ->check(real_in(1e-3, 1e9));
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
