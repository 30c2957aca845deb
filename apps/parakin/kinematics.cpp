// parakin fdp / ik / model (docs/cli.md).
//
//   parakin fdp   (--model NAME | --model-file FILE) [--miss-tolerance X] [--no-joint-limits]
//   parakin ik    (--model NAME | --model-file FILE) [--no-joint-limits]
//   parakin model (--model NAME | --model-file FILE) [--out FILE]
//
// fdp and ik read one JSON object per line on stdin and write one JSON line per input
// line on stdout (flushed), in the model's length unit and radians. A bad line gets
// {"error": "line N: ..."} and processing goes on. Exit status: 0 every line answered;
// 2 a bad line, or bad arguments / model (one line on stderr).

#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "json_lines.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/solution.hpp"

namespace parakin::cli {
namespace {

using cli::to_json;  // json_lines.hpp's, beside the FdpSolution one below

std::string index(const char* key, int i, int j) {
  return std::string(key) + "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
}

Sensed read_sensed(const Json& in) {
  const auto it = in.find("sensed");
  if (it == in.end()) return all_sensed();
  check_array(*it, 3, "sensed");
  Sensed s{};
  for (int i = 0; i < 3; ++i) {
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
Joints<double> read_joints(const Json& in, const Sensed& s) {
  const Json& jq = require(in, "joints");
  check_array(jq, 3, "joints");
  Joints<double> q;
  for (int i = 0; i < 3; ++i) {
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


Json to_json(const FdpSolution<double>& s) {
  const Eigen::Vector4d quat = quaternion_from_rotation(s.pose.R);
  Json out;
  out["rpy"] = to_json(rpy_from_rotation(s.pose.R));
  out["position"] = to_json(s.pose.p);
  out["quaternion"] = Json::array({quat[0], quat[1], quat[2], quat[3]});
  out["points"] = Json::array({to_json(s.points[0]), to_json(s.points[1]), to_json(s.points[2])});
  out["joints"] = Json::array({to_json(s.joints[0]), to_json(s.joints[1]), to_json(s.joints[2])});
  out["residual"] = s.residual;
  out["approximate"] = s.approximate;
  return out;
}


// --- commands -----------------------------------------------------------------------

struct FdpSettings {
  double miss_tolerance = -1;  ///< < 0: the solver's default
  bool no_joint_limits = false;
};

/// Answers one parsed fdp line.
Json fdp_line(const Model<double>& model, const Data<double>& data, const FdpSettings& settings, const Json& in) {
  check_keys(in, {"joints", "sensed", "id"});
  const Sensed s = read_sensed(in);
  const Joints<double> q = read_joints(in, s);
  const SensingCase c = sensing_case(s);
  if (c == SensingCase::invalid) {
    for (int i = 0; i < 3; ++i)
      if (sensed_count(s, i) == 0)
        throw LineError("branch " + model.branches[i].name + " (sensed[" + std::to_string(i) +
                        "]) has no sensed joint; every branch needs one");
    throw LineError("only " + std::to_string(sensed_count(s, 0) + sensed_count(s, 1) + sensed_count(s, 2)) +
                    " joints sensed; at least six are needed");
  }
  Json out;
  out["case"] = to_string(c);
  FdpOptions<double> options;
  // Typed-in or logged joint values carry a few significant digits, not double precision:
  // by default accept a miss of 1e-6 of the device's size.
  options.miss_tolerance = settings.miss_tolerance >= 0 ? settings.miss_tolerance : 1e-6 * data.length_scale;
  options.apply_joint_limits = !settings.no_joint_limits;
  FdpResult<double> result;
  fdp(model, data, q, s, result, options);
  switch (result.status) {
    case FdpStatus::ok:
    case FdpStatus::no_solution: break;
    case FdpStatus::invalid_sensing:
    case FdpStatus::invalid_input: throw LineError(std::string("solver: ") + to_string(result.status));
  }
  Json solutions = Json::array();
  for (const FdpSolution<double>& sol : result.solutions) solutions.push_back(to_json(sol));
  out["solutions"] = std::move(solutions);
  out["degenerate"] = result.degenerate;
  out["status"] = to_string(result.status);
  return out;
}

Json ik_line(const Model<double>& model, const Data<double>& data, bool joint_limits, const Json& in) {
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
    Json solutions = Json::array();
    StaticVector<Vector3<double>, 8> q;
    branch_inverse(model, data, i, p_0, q, joint_limits);
    for (const Vector3<double>& qi : q) solutions.push_back(to_json(qi));
    b["solutions"] = std::move(solutions);
    branches.push_back(std::move(b));
  }
  Json out;
  out["branches"] = std::move(branches);
  return out;
}

}  // namespace

void add_kinematics_commands(CLI::App& app, Subcommands& out) {
  struct Options {
    ModelChoice fdp_model, ik_model, model_model;
    FdpSettings fdp;
    bool ik_no_limits = false;
    std::string model_out;
  };
  auto o = std::make_shared<Options>();

  CLI::App* fdp_cmd = app.add_subcommand(
      "fdp", "Forward displacement (closed form, every assembly mode). In: {\"joints\": 3x3, \"sensed\": 3x3}");
  add_model_options(fdp_cmd, o->fdp_model);
  fdp_cmd->add_option("--miss-tolerance", o->fdp.miss_tolerance,
                      "Largest RMS platform edge-length error (model length unit) of an accepted assembly; "
                      "default 1e-6 of the model's size (Data::length_scale), raise it for noisy sensors")
      ->type_name("X")
      ->check(finite_non_negative);
  fdp_cmd->add_flag("--no-joint-limits", o->fdp.no_joint_limits, "Keep solutions outside the joint limits");
  out.push_back({fdp_cmd, [o] {
                   const Model<double> model = load_model(o->fdp_model, "fdp");
                   const Data<double> data(model);
                   return run_lines(std::cin, std::cout, [&](const Json& in) {
                     return fdp_line(model, data, o->fdp, in);
                   });
                 }});

  CLI::App* ik_cmd = app.add_subcommand(
      "ik", "Inverse displacement of each branch. In: {\"rpy\": [phi_z, theta_y, psi_x], \"position\": [x, y, z]}");
  add_model_options(ik_cmd, o->ik_model);
  ik_cmd->add_flag("--no-joint-limits", o->ik_no_limits, "Keep solutions outside the joint limits");
  out.push_back({ik_cmd, [o] {
                   const Model<double> model = load_model(o->ik_model, "ik");
                   const Data<double> data(model);
                   return run_lines(std::cin, std::cout, [&](const Json& in) {
                     return ik_line(model, data, !o->ik_no_limits, in);
                   });
                 }});

  CLI::App* model_cmd = app.add_subcommand("model", "Write the model file of a built-in model or a model file");
  add_model_options(model_cmd, o->model_model);
  model_cmd->add_option("--out", o->model_out, "Write to FILE (atomically) instead of stdout")->type_name("FILE");
  out.push_back({model_cmd, [o] {
                   const Model<double> model = load_model(o->model_model, "model");
                   if (o->model_out.empty()) {
                     std::cout << format_model(model);
                     std::cout.flush();
                     if (!std::cout) throw UsageError("cannot write to stdout");
                   } else {
                     save_model_file(model, o->model_out);
                   }
                   return 0;
                 }});
}

}  // namespace parakin::cli
