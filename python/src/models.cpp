// SPDX-License-Identifier: BSD-3-Clause
// parakin.Model and parakin.FourBranchModel: built-in models by name, model files (YAML,
// docs/model-file.md), calibration parameters by name (calibration/parameters.hpp),
// pickling and copying through the model-file text (exact: format -> parse is the identity).

#include <pybind11/stl.h>

#include "common.hpp"
#include "parakin/calibration/parameters.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/io/model_source.hpp"
#include "parakin/model/builtin.hpp"

namespace parakin::python {
namespace {

int parameter_index(const Model<double>& m, const std::string& name) {
  const int k = calibration::find_parameter(m, name);
  if (k < 0)
    throw py::key_error("model " + m.name + " has no parameter \"" + name +
                        "\" (parameter_names() lists them: g_X h_X rb_X ... offset_X3 for each branch X)");
  return k;
}

template <std::size_t B>
py::array_t<double> attachment_points(const std::array<Branch<double>, B>& branches) {
  std::array<Vector3<double>, B> a;
  for (std::size_t i = 0; i < B; ++i) a[i] = branches[i].attachment_P;
  return joints_array(a);
}

template <std::size_t B>
py::list branch_names(const std::array<Branch<double>, B>& branches) {
  py::list out;
  for (const Branch<double>& b : branches) out.append(b.name);
  return out;
}

template <std::size_t B>
py::array_t<double> joint_limits(const std::array<Branch<double>, B>& branches) {
  py::array_t<double> out({py::ssize_t(B), py::ssize_t(3), py::ssize_t(2)});
  for (std::size_t i = 0; i < B; ++i)
    for (int j = 0; j < 3; ++j) {
      out.mutable_at(i, j, 0) = branches[i].joints[j].lower;
      out.mutable_at(i, j, 1) = branches[i].joints[j].upper;
    }
  return out;
}

template <std::size_t B>
py::array_t<int> sensor_channels(const std::array<Branch<double>, B>& branches) {
  py::array_t<int> out({py::ssize_t(B), py::ssize_t(3)});
  for (std::size_t i = 0; i < B; ++i)
    for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = branches[i].sensors[j].channel;
  return out;
}

template <std::size_t B>
py::list joint_types(const std::array<Branch<double>, B>& branches) {
  py::list out;
  for (const Branch<double>& b : branches) {
    py::list row;
    for (const Joint<double>& j : b.joints) row.append(j.type == JointType::revolute ? "revolute" : "prismatic");
    out.append(row);
  }
  return out;
}

/// The properties both model classes have, on their C++ model.
template <class Object, class Class>
void common_properties(Class& c) {
  c.def_property(
       "name", [](const Object& o) { return o.model.name; }, [](Object& o, const std::string& n) { o.model.name = n; },
       "The model's name.")
      .def_property_readonly(
          "unit", [](const Object& o) { return to_string(o.model.unit); },
          "Length unit of every length in the model and in every result: 'inch', 'millimetre' or 'metre'.")
      .def_property_readonly(
          "metres_per_unit", [](const Object& o) { return metres_per(o.model.unit); }, "Metres in one model unit.")
      .def_property_readonly(
          "branch_names", [](const Object& o) { return branch_names(o.model.branches); }, "Branch names, in order.")
      .def_property_readonly(
          "attachment_points", [](const Object& o) { return attachment_points(o.model.branches); },
          "(B, 3): the spherical joints' centres in the platform frame F_P (model unit).")
      .def_property_readonly(
          "joint_limits", [](const Object& o) { return joint_limits(o.model.branches); },
          "(B, 3, 2): [lower, upper] of joint j of branch i (rad or model unit; +-inf: none).")
      .def_property_readonly(
          "joint_types", [](const Object& o) { return joint_types(o.model.branches); },
          "B lists of three 'revolute' / 'prismatic'.")
      .def_property_readonly(
          "sensor_channels", [](const Object& o) { return sensor_channels(o.model.branches); },
          "(B, 3) int: the A/D channel of joint j of branch i, -1 where it has no sensor.")
      .def_property_readonly(
          "T_PE", [](const Object& o) { return pose_array(o.model.T_PE); },
          "(4, 4): the end-effector frame E in the platform frame F_P.")
      .def(
          "to_yaml", [](const Object& o) { return format_model(o.model); },
          "The model-file text (docs/model-file.md); from_yaml() reads it back exactly.")
      .def(
          "save", [](const Object& o, const std::string& path) { save_model_file(o.model, path); }, py::arg("path"),
          "Writes the model file to `path` atomically. Raises ModelFileError.")
      .def("__copy__", [](const Object& o) { return Object(o); })
      .def(
          "__deepcopy__", [](const Object& o, py::dict) { return Object(o); }, py::arg("memo"))
      .def("__eq__", [](const Object& a, const Object& b) { return format_model(a.model) == format_model(b.model); })
      .def("__repr__", [](const Object& o) {
        return "<parakin." + std::string(Object::python_name) + " '" + o.model.name + "' (" + to_string(o.model.unit) +
               ")>";
      });
}

}  // namespace

void bind_models(py::module_& m) {
  m.def("model_names", &model_names, "Every model name load_model() knows, the built-in ones first.");

  py::class_<ModelObject> model(m, "Model", R"doc(
A three-branch manipulator model (constant parameters) with the data derived from it.

Lengths in `unit`, angles in radians. Build one with Model.builtin("example"),
Model.from_file(path), Model.from_yaml(text) or load_model(name_or_path). Calibration
parameters are read and set by name: model["g_A"], model["gain_B2"] = -0.0029 (names:
parameter_names(); a set rebuilds the derived data). Models pickle and copy exactly.)doc");
  model
      .def(py::init([](const ModelObject& other) { return ModelObject(other); }), py::arg("other"),
           "A copy of `other`.")
      .def_static(
          "builtin",
          [](const std::string& name) {
            Model<double> out;
            if (!builtin_model(name, out))
              throw py::value_error("Model.builtin: no built-in model \"" + name +
                                    "\" (built in: example, rsi-nominal)");
            return ModelObject(out);
          },
          py::arg("name"), "A built-in model: 'example' (thesis 2.4) or 'rsi-nominal' (the RSI hand controller).")
      .def_static(
          "from_file", [](const std::string& path) { return ModelObject(load_model_file(path)); }, py::arg("path"),
          "Reads a three-branch model file. Raises ModelFileError ('FILE:LINE: KEY: REASON').")
      .def_static(
          "from_yaml",
          [](const std::string& text, const std::string& source) { return ModelObject(parse_model(text, source)); },
          py::arg("text"), py::arg("source") = "<string>",
          "Parses model-file text; `source` names it in errors. Raises ModelFileError.")
      .def(
          "parameter_names",
          [](const ModelObject& o) {
            std::vector<std::string> names;
            for (int k = 0; k < calibration::parameter_count; ++k)
              names.push_back(calibration::parameter_name(o.model, k));
            return names;
          },
          "The 60 calibration parameter names (thesis Table 5.1): per branch X, g_X h_X rb_X phi_X zb_X alphab_X "
          "l_X k_X n_X m_X alpha1_X beta1_X alpha2_X alpha3_X gain_X1 offset_X1 gain_X2 offset_X2 gain_X3 offset_X3.")
      .def(
          "parameters",
          [](const ModelObject& o) {
            py::dict d;
            for (int k = 0; k < calibration::parameter_count; ++k)
              d[py::str(calibration::parameter_name(o.model, k))] = calibration::parameter(o.model, k);
            return d;
          },
          "Every calibration parameter by name (dict, in parameter_names() order).")
      .def(
          "__getitem__",
          [](const ModelObject& o, const std::string& name) {
            return calibration::parameter(o.model, parameter_index(o.model, name));
          },
          py::arg("name"), "A calibration parameter's value (model unit, rad, or rad per count).")
      .def(
          "__setitem__",
          [](ModelObject& o, const std::string& name, double value) {
            if (!std::isfinite(value)) throw py::value_error("Model[\"" + name + "\"]: not a finite number");
            calibration::parameter(o.model, parameter_index(o.model, name)) = value;
            o.rebuild();
          },
          py::arg("name"), py::arg("value"), "Sets a calibration parameter and rebuilds the derived data.")
      .def_property_readonly(
          "base_transforms",
          [](const ModelObject& o) {
            py::array_t<double> out({3, 4, 4});
            for (int i = 0; i < 3; ++i) write_pose(o.data.T_0B[i], out.mutable_data(i));
            return out;
          },
          "(3, 4, 4): T_0B of each branch, its base frame in F0 (eq. 5.22).")
      .def_property_readonly(
          "length_scale", [](const ModelObject& o) { return o.data.length_scale; },
          "A characteristic length of the device (model unit): the longest branch reach plus the platform size.")
      .def(py::pickle([](const ModelObject& o) { return format_model(o.model); },
                      [](const std::string& text) { return ModelObject(parse_model(text, "<pickle>")); }));
  common_properties<ModelObject>(model);

  py::class_<FourModelObject> four(m, "FourBranchModel", R"doc(
The 3-4 form of the four-branch manipulator (thesis chapter 4): branches 0 and 1 meet at one
platform point. Lengths in `unit`, angles in radians. FourBranchModel.from_file(path) or
load_model(name_or_path); view(c) is the three-branch model of branches (c, 2, 3).)doc");
  four.def_static(
          "from_file", [](const std::string& path) { return FourModelObject(load_four_branch_model_file(path)); },
          py::arg("path"), "Reads a four-branch model file. Raises ModelFileError.")
      .def_static(
          "from_yaml",
          [](const std::string& text, const std::string& source) {
            return FourModelObject(parse_four_branch_model(text, source));
          },
          py::arg("text"), py::arg("source") = "<string>", "Parses four-branch model-file text. Raises ModelFileError.")
      .def(
          "view",
          [](const FourModelObject& o, int c) {
            if (c != 0 && c != 1)
              throw py::value_error("FourBranchModel.view: c must be 0 or 1, got " + std::to_string(c));
            return ModelObject(o.model.view(c));
          },
          py::arg("c"), "The three-branch model of branches (c, 2, 3), c = 0 or 1.")
      .def(py::pickle(
          [](const FourModelObject& o) { return format_model(o.model); },
          [](const std::string& text) { return FourModelObject(parse_four_branch_model(text, "<pickle>")); }));
  common_properties<FourModelObject>(four);

  m.def(
      "load_model",
      [](const std::string& name_or_path) -> py::object {
        const AnyModel any = load_model_source(name_or_path);
        if (any.four_branch) return py::cast(FourModelObject(any.four));
        return py::cast(ModelObject(any.model));
      },
      py::arg("name_or_path"),
      "A model by name (model_names(): built-in, or shipped in models/) or a model-file path: a Model, or a "
      "FourBranchModel for a four-branch file. Raises ModelFileError.");
}

}  // namespace parakin::python
