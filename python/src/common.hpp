// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the binding's translation units share: the Python-side model objects (a model with
// its Data, rebuilt when a parameter changes) and the NumPy conversions with their shape
// checks. Every check raises ValueError with one line naming the function and argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <string>

#include "parakin/device/frame.hpp"
#include "parakin/model/four_branch.hpp"
#include "parakin/model/model.hpp"

namespace parakin::python {

namespace py = pybind11;

/// A C-contiguous float64 array (any input converted).
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A three-branch model and the Data derived from it (model.hpp), as parakin.Model holds it.
struct ModelObject {
  Model<double> model;
  Data<double> data;
  static constexpr const char* python_name = "Model";
  explicit ModelObject(const Model<double>& m) : model(m), data(m) {}
  void rebuild() { data = Data<double>(model); }
};

/// The 3-4 form and its FourBranchData, as parakin.FourBranchModel holds it.
struct FourModelObject {
  FourBranchModel<double> model;
  FourBranchData<double> data;
  static constexpr const char* python_name = "FourBranchModel";
  explicit FourModelObject(const FourBranchModel<double>& m) : model(m), data(m) {}
};

/// ValueError("WHERE: MESSAGE").
[[noreturn]] void value_error(const std::string& where, const std::string& message);

/// `obj` as a float64 array of shape `shape` (-1: any length), else ValueError naming `where`.
Array as_array(const py::handle& obj, std::initializer_list<py::ssize_t> shape, const std::string& where);

/// A (3,) array as a vector.
Vector3<double> as_vector3(const py::handle& obj, const std::string& where);

/// Joint values, shape (B, 3) for B branches (B = 3 or 4): q[i][j] joint j of branch i.
template <std::size_t B>
std::array<Vector3<double>, B> as_joints(const py::handle& obj, const std::string& where) {
  const Array a = as_array(obj, {py::ssize_t(B), 3}, where);
  std::array<Vector3<double>, B> q;
  for (std::size_t i = 0; i < B; ++i) q[i] = Vector3<double>(a.data(i, 0));
  return q;
}
template <std::size_t B>
py::array_t<double> joints_array(const std::array<Vector3<double>, B>& q) {
  py::array_t<double> out({py::ssize_t(B), py::ssize_t(3)});
  for (std::size_t i = 0; i < B; ++i)
    for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = q[i][j];
  return out;
}

/// Which joints are sensed (or actuated), B branches: a pattern "111/110/001" (one group of
/// 0/1 per branch) or a (B, 3) array of booleans.
template <std::size_t B>
std::array<std::array<bool, 3>, B> as_sensed(const py::handle& obj, const std::string& where);

/// A pose as a 4x4 homogeneous matrix [[R, p], [0, 0, 0, 1]] and back.
void write_pose(const Transform<double>& T, double* out16);
py::array_t<double> pose_array(const Transform<double>& T);
Transform<double> as_pose(const py::handle& obj, const std::string& where);

/// A counts log or recording as NumPy arrays (parakin.Log): N frames of the A/D channels.
struct LogObject {
  py::object counts;    ///< (N, 32) float64 counts by channel, NaN where the channel is missing
  py::object status;    ///< (N, 32) uint8 device::ChannelStatus (0 missing, 1 ok, 2 stale, 3 out of range)
  py::object t_s;       ///< (N,) sample time, s (NaN: unknown)
  py::object fixture;   ///< (N, 6) fixture poses x y z thx thy thz, or None
  py::object joints;    ///< (N, 3, 3) true joint values of a simulation, or None
  py::object poses;     ///< (N, 4, 4) true T_0P of a simulation, or None
  double rate_hz = 0;   ///< recorded rate, 0 unknown
  std::string warning;  ///< what ended a recording's read early ("" if nothing)
};

/// The frames of a log (t_mono_ns from t_s, seq = row index); ValueError naming `where`.
std::vector<device::Frame> frames_of(const LogObject& log, const std::string& where);
/// Row n's fixture pose, if the log has them.
bool fixture_of(const LogObject& log, py::ssize_t n, std::array<double, 6>& out);

/// The parts of the module, one per translation unit.
void bind_models(py::module_& m);
void bind_kinematics(py::module_& m);
void bind_screws(py::module_& m);
void bind_estimation(py::module_& m);
void bind_calibration(py::module_& m);

}  // namespace parakin::python
