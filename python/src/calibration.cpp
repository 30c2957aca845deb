// SPDX-License-Identifier: BSD-3-Clause
// Kinematic calibration through parakin::calibration (Ceres; calibration/calibrate.hpp) on
// the poses of a Log, with the identifiability of the free parameters. Where the library is
// not built (no Ceres), parakin.calibrate raises RuntimeError saying so.

#include <pybind11/stl.h>

#include "common.hpp"
#include "parakin/calibration/experiment.hpp"

namespace parakin::python {
namespace {

#if PARAKIN_HAVE_CALIBRATION
using namespace parakin::calibration;

std::vector<PoseSample> poses_of(const Model<double>& model, const LogObject& log) {
  const std::vector<device::Frame> frames = frames_of(log, "calibrate: log");
  std::vector<PoseSample> poses;
  for (std::size_t n = 0; n < frames.size(); ++n) {
    PoseSample s = pose_from_frame(model, frames[n], int(n));
    s.has_fixture = fixture_of(log, py::ssize_t(n), s.fixture);
    poses.push_back(s);
  }
  return poses;
}

Options options_of(const Model<double>& start, const std::string& level, const std::string& free,
                   const std::string& fix, const std::string& objective) {
  Level l;
  if (!level_from_string(level, l))
    value_error("calibrate", "level: expected original, improved or complete, got \"" + level + "\"");
  Options o;
  try {
    o.free = free_parameters(start, l, free, fix);
  } catch (const std::invalid_argument& e) {
    value_error("calibrate", e.what());
  }
  if (objective == "distances")
    o.objective = Objective::distances;
  else if (objective == "fixture")
    o.objective = Objective::fixture;
  else if (objective == "both")
    o.objective = Objective::both;
  else
    value_error("calibrate", "objective: expected distances, fixture or both, got \"" + objective + "\"");
  return o;
}

py::dict identifiability_dict(const Identifiability& id) {
  py::dict d;
  d["rank"] = id.rank;
  d["singular_values"] = id.singular_values;
  d["condition_number"] = id.condition_number;
  d["O1"] = id.O1;
  d["O2"] = id.O2;
  d["O3"] = id.O3;
  d["O4"] = id.O4;
  d["not_identifiable"] = id.not_identifiable;
  return d;
}

py::array_t<double> errors_array(const std::vector<std::array<double, 3>>& e) {
  py::array_t<double> a({py::ssize_t(e.size()), py::ssize_t(3)});
  for (std::size_t n = 0; n < e.size(); ++n)
    for (int k = 0; k < 3; ++k) a.mutable_at(n, k) = e[n][k];
  return a;
}
#endif

}  // namespace

void bind_calibration(py::module_& m) {
#if PARAKIN_HAVE_CALIBRATION
  m.attr("HAVE_CALIBRATION") = true;
  m.def(
      "calibrate",
      [](const ModelObject& start, const LogObject& log, const std::string& level, const std::string& free,
         const std::string& fix, const std::string& objective, bool fixture_mount, int max_iterations, int max_starts,
         bool joint_level) {
        Options o = options_of(start.model, level, free, fix, objective);
        o.fixture_mount = fixture_mount;
        o.max_iterations = max_iterations;
        o.max_starts = max_starts;
        const std::vector<PoseSample> poses = poses_of(start.model, log);
        Result r;
        {
          py::gil_scoped_release release;
          r = calibrate(joint_level ? joint_level_calibration(start.model, poses) : start.model, poses, o);
        }
        py::dict d, params, errors;
        for (int k = 0; k < parameter_count; ++k) {
          if (!r.free[k]) continue;
          params[py::str(parameter_name(start.model, k))] = r.values[k];
          errors[py::str(parameter_name(start.model, k))] = r.std_errors[k];
        }
        d["model"] = py::cast(ModelObject(r.model));
        d["converged"] = r.converged;
        d["message"] = r.message;
        d["iterations"] = r.iterations;
        d["starts"] = r.starts;
        d["initial_cost"] = r.initial_cost;
        d["final_cost"] = r.final_cost;
        d["parameters"] = params;
        d["std_errors"] = errors;
        d["identifiability"] = identifiability_dict(r.identifiability);
        d["errors_before"] = errors_array(r.errors_before);
        d["errors_after"] = errors_array(r.errors_after);
        return d;
      },
      py::arg("model"), py::arg("log"), py::arg("level") = "improved", py::arg("free") = "", py::arg("fix") = "",
      py::arg("objective") = "distances", py::arg("fixture_mount") = false, py::arg("max_iterations") = 200,
      py::arg("max_starts") = 8, py::arg("joint_level") = false, R"doc(
Calibrates `model` on the poses of `log` (one row per pose: averaged counts, fixture poses for
objective 'fixture' or 'both'), as `parakin calibrate` does (docs/calibration.md): Ceres
Levenberg-Marquardt over the free parameters of `level` ('original', 'improved', 'complete')
plus `free` minus `fix` (comma-separated names or globs). Returns a dict: model (the
calibrated Model), converged, message, iterations, starts, initial_cost, final_cost,
parameters and std_errors (free ones, by name), identifiability (rank, singular_values,
condition_number, O1..O4, not_identifiable), errors_before / errors_after (poses, 3): branch-end
distance errors AB, BC, AC (model unit). Raises CalibrationError for input it cannot use.)doc");
#else
  m.attr("HAVE_CALIBRATION") = false;
  m.def(
      "calibrate",
      [](const py::args&, const py::kwargs&) {
        throw std::runtime_error("calibrate: this parakin was built without parakin::calibration (Ceres not found)");
      },
      "Not available: this parakin was built without Ceres.");
#endif
}

}  // namespace parakin::python
