// SPDX-License-Identifier: BSD-3-Clause
// parakin fdp / ik / model (docs/cli.md).
//
//   parakin fdp   (--model NAME | --model-file FILE) [--noise RAD | --noise-counts C | --miss-tolerance X]
//                 [--no-joint-limits]
//                 (a four-branch, 3-4 form model file: joints and sensed 4 x 3)
//   parakin ik    (--model NAME | --model-file FILE) [--noise RAD | --noise-counts C | --miss-tolerance X]
//                 [--no-joint-limits]
//   parakin model (--model NAME | --model-file FILE) [--out FILE]
//
// fdp and ik read one JSON object per line on stdin and write one JSON line per input
// line on stdout (flushed), in the model's length unit and radians. A bad line gets
// {"error": "line N: ..."} and processing goes on. Exit status: 0 every line answered;
// 2 a bad line, or bad arguments / model (one line on stderr).

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "json_lines.hpp"
#include "parakin/estimation/options.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/solution.hpp"

namespace parakin::cli {
namespace {

std::string index(const char* key, int i, int j) {
  return std::string(key) + "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
}

/// "sensed": N x 3 (N branches), default all sensed.
template <std::size_t N>
std::array<std::array<bool, 3>, N> read_sensed(const Json& in) {
  std::array<std::array<bool, 3>, N> s{};
  const auto it = in.find("sensed");
  if (it == in.end()) {
    for (auto& b : s) b = {true, true, true};
    return s;
  }
  check_array(*it, N, "sensed");
  for (int i = 0; i < int(N); ++i) {
    check_array((*it)[i], 3, "sensed[" + std::to_string(i) + "]");
    for (int j = 0; j < 3; ++j) {
      const Json& v = (*it)[i][j];
      if (v.is_boolean()) {
        s[i][j] = v.get<bool>();
      } else if (v.is_number_integer() && (v.get<long long>() == 0 || v.get<long long>() == 1)) {
        s[i][j] = v.get<long long>() == 1;
      } else {
        throw LineError(index("sensed", i, j) + ": expected 0, 1, true or false, got " + one_line(v.dump()));
      }
    }
  }
  return s;
}

/// Branch-major joint values; an unsensed joint's value is ignored (null allowed), a
/// sensed one must be a finite number.
template <std::size_t N>
std::array<Vector3<double>, N> read_joints(const Json& in, const std::array<std::array<bool, 3>, N>& s) {
  const Json& jq = require(in, "joints");
  check_array(jq, N, "joints");
  std::array<Vector3<double>, N> q;
  for (int i = 0; i < int(N); ++i) {
    check_array(jq[i], 3, "joints[" + std::to_string(i) + "]");
    for (int j = 0; j < 3; ++j) {
      const Json& v = jq[i][j];
      q[i][j] = 0.0;
      if (s[i][j]) {
        if (v.is_null()) throw LineError(index("joints", i, j) + ": null, but the joint is sensed");
        q[i][j] = finite_number(v, index("joints", i, j));
      } else if (!v.is_null() && !v.is_number()) {
        throw LineError(index("joints", i, j) + ": not a number or null (" + one_line(v.dump()) + ")");
      }
    }
  }
  return q;
}

// --- JSON out -----------------------------------------------------------------------

/// An FdpSolution or a FourBranchSolution.
template <class Solution>
Json solution_json(const Solution& s) {
  const Eigen::Vector4d quat = quaternion_from_rotation(s.pose.R);
  Json out;
  out["rpy"] = to_json(rpy_from_rotation(s.pose.R));
  out["position"] = to_json(s.pose.p);
  out["quaternion"] = Json::array({quat[0], quat[1], quat[2], quat[3]});
  Json points = Json::array(), joints = Json::array();
  for (const Vector3<double>& p : s.points) points.push_back(to_json(p));
  for (const Vector3<double>& q : s.joints) joints.push_back(to_json(q));
  out["points"] = std::move(points);
  out["joints"] = std::move(joints);
  out["residual"] = s.residual;
  out["approximate"] = s.approximate;
  return out;
}

/// The solutions, degenerate flag and status of a solve (FdpResult or FourBranchFdpResult).
template <class Result>
void add_result(const Result& result, Json& out) {
  switch (result.status) {
    case FdpStatus::ok:
    case FdpStatus::no_solution:
      break;
    case FdpStatus::invalid_sensing:
    case FdpStatus::invalid_input:
      throw LineError(std::string("solver: ") + to_string(result.status));
  }
  Json solutions = Json::array();
  for (const auto& sol : result.solutions) solutions.push_back(solution_json(sol));
  out["solutions"] = std::move(solutions);
  out["degenerate"] = result.degenerate;
  out["status"] = to_string(result.status);
}

// --- commands -----------------------------------------------------------------------

struct SolveSettings {
  double miss_tolerance = -1;  ///< < 0: from the noise
  double noise = -1;           ///< one sigma of a reading (rad, or model unit for a prismatic joint); < 0: not given
  double noise_counts = -1;    ///< one sigma of a reading in counts, through the model's gains; < 0: not given
  bool no_joint_limits = false;
};

/// The largest |gain| of the model's wired sensors (0: none wired).
template <class Branches>
double largest_gain(const Branches& branches) {
  double g = 0;
  for (const auto& b : branches)
    for (const auto& s : b.sensors)
      if (device::channel_valid(s.channel)) g = std::max(g, std::abs(double(s.gain)));
  return g;
}

/// One sigma of a joint reading (rad, or model unit): --noise; or --noise-counts (default
/// hcd's noise_counts) through the largest gain, with the quantisation of whole counts, as
/// hcd's estimator derives it (estimation/estimator.hpp). 0 for a model without sensors
/// and neither option: readings taken as exact.
template <class Branches>
double joint_noise(const SolveSettings& settings, const Branches& branches) {
  if (settings.noise >= 0) return settings.noise;
  const double gain = largest_gain(branches);
  if (gain == 0) {
    if (settings.noise_counts >= 0)
      throw UsageError("--noise-counts: the model has no sensors wired (no gains); give --noise in radians");
    return 0;
  }
  fault::MonitorOptions o;
  o.noise_counts.fill(settings.noise_counts >= 0 ? settings.noise_counts : estimation::Settings{}.noise_counts);
  return std::sqrt(fault::reading_variance(o, 0)) * gain;
}

/// The miss tolerance: --miss-tolerance, else from the joint noise (miss_tolerance_for_noise);
/// exact readings: 1e-6 of the device's size (typed-in values carry a few digits only).
double miss_tolerance(const SolveSettings& settings, const Data<double>& data, double noise) {
  if (settings.miss_tolerance >= 0) return settings.miss_tolerance;
  return noise > 0 ? miss_tolerance_for_noise(data, noise) : 1e-6 * data.length_scale;
}

FdpOptions<double> fdp_options(const SolveSettings& settings, double miss) {
  FdpOptions<double> options;
  options.miss_tolerance = miss;
  options.apply_joint_limits = !settings.no_joint_limits;
  return options;
}

/// Solves with `miss`; without a solution, again with the tolerance raised tenfold at a
/// time (up to `largest`) to find the closest assembly: `out` gets "miss_tolerance", and
/// without a solution "smallest_miss" and "closest" (null when none is found). All nine
/// joints sensed (3-3-3), the closest pose is the answer: in "solutions", status "outside
/// tolerance" (the sensors disagree by more than their noise).
template <class Result, class Solve>
void solve_reporting_miss(Solve solve, double miss, double largest, bool closest_answers, Json& out) {
  Result result;
  solve(miss, result);
  add_result(result, out);
  out["miss_tolerance"] = miss;
  if (!result.solutions.empty()) return;
  out["smallest_miss"] = nullptr;
  out["closest"] = nullptr;
  for (double wider = std::max(10 * miss, 1e-12 * largest); wider <= largest; wider *= 10) {
    Result r;
    solve(wider, r);
    if (r.solutions.empty()) continue;
    std::size_t best = 0;
    for (std::size_t k = 1; k < r.solutions.size(); ++k)
      if (r.solutions[k].residual < r.solutions[best].residual) best = k;
    out["smallest_miss"] = r.solutions[best].residual;
    if (closest_answers) {
      out.erase("closest");
      out["solutions"].push_back(solution_json(r.solutions[best]));
      out["status"] = "outside tolerance";
    } else {
      out["closest"] = solution_json(r.solutions[best]);
    }
    return;
  }
}

/// A branch without a sensed joint: the error naming it.
template <class Branches, class Sensing>
void check_every_branch_sensed(const Branches& branches, const Sensing& s) {
  for (int i = 0; i < int(s.size()); ++i)
    if (!s[i][0] && !s[i][1] && !s[i][2])
      throw LineError("branch " + branches[i].name + " (sensed[" + std::to_string(i) +
                      "]) has no sensed joint; every branch needs one");
}

/// Answers one parsed fdp line.
Json fdp_line(const Model<double>& model, const Data<double>& data, const SolveSettings& settings, const Json& in) {
  check_keys(in, {"joints", "sensed", "id"});
  const Sensed s = read_sensed<3>(in);
  const Joints<double> q = read_joints(in, s);
  const SensingCase c = sensing_case(s);
  if (c == SensingCase::invalid) {
    check_every_branch_sensed(model.branches, s);
    throw LineError("only " + std::to_string(sensed_count(s, 0) + sensed_count(s, 1) + sensed_count(s, 2)) +
                    " joints sensed; at least six are needed");
  }
  Json out;
  out["case"] = to_string(c);
  const double miss = miss_tolerance(settings, data, joint_noise(settings, model.branches));
  solve_reporting_miss<FdpResult<double>>(
      [&](double tol, FdpResult<double>& r) { fdp(model, data, q, s, r, fdp_options(settings, tol)); }, miss,
      1e3 * data.length_scale, c == SensingCase::s333, out);
  return out;
}

/// Answers one parsed fdp line for a four-branch (3-4 form) model.
Json fdp_four_line(const FourBranchModel<double>& model, const FourBranchData<double>& data,
                   const SolveSettings& settings, const Json& in) {
  check_keys(in, {"joints", "sensed", "id"});
  const FourSensed s = read_sensed<4>(in);
  const FourJoints<double> q = read_joints(in, s);
  char name[8];
  four_sensing_name(s, name);
  const FourBranchMethod method = four_branch_method(s);
  if (method == FourBranchMethod::invalid) {
    check_every_branch_sensed(model.branches, s);
    throw LineError(std::string("sensing ") + name +
                    " has no closed form for the 3-4 form: both concurrent branches (0, 1) need two sensed joints "
                    "with branches 2 and 3 as for 3-2-2 or better, or each view (branches c, 2, 3) a "
                    "closed-form three-branch case");
  }
  Json out;
  out["case"] = name;
  out["method"] = to_string(method);
  const double noise = joint_noise(settings, model.branches);
  const double miss =
      std::max(miss_tolerance(settings, data.data[0], noise), miss_tolerance(settings, data.data[1], noise));
  solve_reporting_miss<FourBranchFdpResult<double>>(
      [&](double tol, FourBranchFdpResult<double>& r) { fdp_four(model, data, q, s, r, fdp_options(settings, tol)); },
      miss, 1e3 * data.length_scale, false, out);
  return out;
}

/// Answers one parsed ik line: each branch's solutions reaching its point within `miss`,
/// with how far each one's branch end lies from it.
Json ik_line(const Model<double>& model, const Data<double>& data, bool joint_limits, double miss, const Json& in) {
  check_keys(in, {"rpy", "position", "id"});
  Pose<double> T_0P;
  T_0P.R = rotation_from_rpy(vector3(require(in, "rpy"), "rpy"));
  T_0P.p = vector3(require(in, "position"), "position");
  Json branches = Json::array();
  for (int i = 0; i < 3; ++i) {
    const Vector3<double> p_0 = T_0P * model.branches[i].attachment_P;
    Json b;
    b["name"] = model.branches[i].name;
    b["point"] = to_json(p_0);
    Json solutions = Json::array(), misses = Json::array();
    StaticVector<Vector3<double>, 8> q;
    branch_inverse(model, data, i, p_0, q, joint_limits, miss);
    for (const Vector3<double>& qi : q) {
      solutions.push_back(to_json(qi));
      misses.push_back((branch_end(model, data, i, qi) - p_0).norm());
    }
    b["solutions"] = std::move(solutions);
    b["misses"] = std::move(misses);
    branches.push_back(std::move(b));
  }
  Json out;
  out["branches"] = std::move(branches);
  out["miss_tolerance"] = miss;
  return out;
}

/// --noise, --noise-counts and --miss-tolerance (`miss_help`: what the tolerance bounds) of
/// fdp and ik.
void add_noise_options(CLI::App* cmd, SolveSettings& settings, const std::string& miss_help) {
  CLI::Option* noise =
      cmd->add_option("--noise", settings.noise,
                      "One sigma of each sensed reading, rad (model unit for a prismatic joint); the miss "
                      "tolerance is 4 sigmas of branch-end error as in hcd")
          ->type_name("RAD")
          ->default_str("none")
          ->check(finite_non_negative);
  CLI::Option* noise_counts =
      cmd->add_option("--noise-counts", settings.noise_counts,
                      "One sigma of each reading, counts, through the model's largest gain (default for a model "
                      "with sensors: hcd's noise_counts, 0.7)")
          ->type_name("C")
          ->check(finite_non_negative);
  CLI::Option* miss = cmd->add_option("--miss-tolerance", settings.miss_tolerance,
                                      miss_help +
                                          "; default from the noise, or 1e-6 of the model's size for a model "
                                          "without sensors and no --noise")
                          ->type_name("X")
                          ->check(finite_non_negative);
  noise->excludes(noise_counts);
  miss->excludes(noise)->excludes(noise_counts);
}

}  // namespace

void add_kinematics_commands(CLI::App& app, Subcommands& out) {
  struct Options {
    ModelChoice fdp_model, ik_model, model_model;
    SolveSettings fdp, ik;
    std::string model_out;
  };
  auto o = std::make_shared<Options>();

  CLI::App* fdp_cmd = app.add_subcommand(
      "fdp",
      "Forward displacement (closed form, every assembly mode). In: {\"joints\": 3x3, \"sensed\": 3x3}; "
      "4x3 for a four-branch (3-4 form) model file");
  add_model_options(fdp_cmd, o->fdp_model);
  add_noise_options(fdp_cmd, o->fdp,
                    "Largest RMS platform edge-length error (model length unit) of an accepted assembly");
  fdp_cmd->add_flag("--no-joint-limits", o->fdp.no_joint_limits, "Keep solutions outside the joint limits");
  out.push_back({fdp_cmd, [o] {
                   const AnyModel any = load_any_model(o->fdp_model, "fdp");
                   if (any.four_branch) {
                     const FourBranchData<double> data(any.four);
                     return run_lines(std::cin,
                                      [&](const Json& in) { return fdp_four_line(any.four, data, o->fdp, in); });
                   }
                   const Data<double> data(any.model);
                   return run_lines(std::cin, [&](const Json& in) { return fdp_line(any.model, data, o->fdp, in); });
                 }});

  CLI::App* ik_cmd = app.add_subcommand(
      "ik", "Inverse displacement of each branch. In: {\"rpy\": [phi_z, theta_y, psi_x], \"position\": [x, y, z]}");
  add_model_options(ik_cmd, o->ik_model);
  add_noise_options(ik_cmd, o->ik, "Largest distance (model length unit) of a branch end from its point");
  ik_cmd->add_flag("--no-joint-limits", o->ik.no_joint_limits, "Keep solutions outside the joint limits");
  out.push_back({ik_cmd, [o] {
                   const Model<double> model = load_model(o->ik_model, "ik");
                   const Data<double> data(model);
                   const double miss = miss_tolerance(o->ik, data, joint_noise(o->ik, model.branches));
                   return run_lines(std::cin, [&](const Json& in) {
                     return ik_line(model, data, !o->ik.no_joint_limits, miss, in);
                   });
                 }});

  CLI::App* model_cmd = app.add_subcommand(
      "model", "Write the model file of a built-in model or a model file (three branches or the 3-4 form)");
  add_model_options(model_cmd, o->model_model);
  model_cmd->add_option("--out", o->model_out, "Write to FILE (atomically) instead of stdout")->type_name("FILE");
  out.push_back({model_cmd, [o] {
                   const AnyModel any = load_any_model(o->model_model, "model");
                   if (o->model_out.empty()) {
                     std::cout << (any.four_branch ? format_model(any.four) : format_model(any.model));
                     flush_stdout();
                   } else if (any.four_branch) {
                     save_model_file(any.four, o->model_out);
                   } else {
                     save_model_file(any.model, o->model_out);
                   }
                   return 0;
                 }});
}

}  // namespace parakin::cli
