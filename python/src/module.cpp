// SPDX-License-Identifier: BSD-3-Clause
// parakin._parakin: the compiled part of the Python package `parakin` (docs/python.md).
// The NumPy helpers of common.hpp, the exceptions, and the module's parts.

#include <sstream>

#include "common.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/io/counts_log.hpp"
#include "parakin/io/model_file.hpp"

namespace parakin::python {

void value_error(const std::string& where, const std::string& message) {
  throw py::value_error(where + ": " + message);
}

namespace {
std::string shape_text(const py::ssize_t* dims, py::ssize_t n) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t k = 0; k < n; ++k) s << (k ? ", " : "") << dims[k];
  s << (n == 1 ? ",)" : ")");
  return s.str();
}
std::string wanted_text(std::initializer_list<py::ssize_t> shape) {
  std::ostringstream s;
  s << '(';
  std::size_t k = 0;
  for (py::ssize_t d : shape) {
    s << (k++ ? ", " : "");
    if (d < 0)
      s << 'N';
    else
      s << d;
  }
  s << (shape.size() == 1 ? ",)" : ")");
  return s.str();
}
}  // namespace

Array as_array(const py::handle& obj, std::initializer_list<py::ssize_t> shape, const std::string& where) {
  const Array a = Array::ensure(obj);  // null (error cleared) if obj is not numbers
  if (!a) {
    value_error(where, "expected an array of numbers of shape " + wanted_text(shape));
  }
  bool ok = a.ndim() == py::ssize_t(shape.size());
  std::size_t k = 0;
  for (py::ssize_t d : shape) {
    if (ok && d >= 0 && a.shape(k) != d) ok = false;
    ++k;
  }
  if (!ok) value_error(where, "expected shape " + wanted_text(shape) + ", got " + shape_text(a.shape(), a.ndim()));
  return a;
}

Vector3<double> as_vector3(const py::handle& obj, const std::string& where) {
  const Array a = as_array(obj, {3}, where);
  return Vector3<double>(a.data());
}

template <std::size_t B>
std::array<std::array<bool, 3>, B> as_sensed(const py::handle& obj, const std::string& where) {
  std::array<std::array<bool, 3>, B> s{};
  if (py::isinstance<py::str>(obj)) {
    const std::string text = obj.cast<std::string>();
    bool ok = text.size() == 4 * B - 1;
    for (std::size_t i = 0; ok && i < B; ++i) {
      for (int j = 0; ok && j < 3; ++j) {
        const char c = text[4 * i + j];
        ok = c == '0' || c == '1';
        s[i][j] = c == '1';
      }
      if (ok && i + 1 < B) ok = text[4 * i + 3] == '/';
    }
    if (!ok)
      value_error(where, "expected " + std::to_string(B) + " groups of three 0/1 separated by '/' (e.g. \"" +
                             std::string(B == 3 ? "111/110/001" : "110/110/111/111") + "\"), got \"" + text + "\"");
    return s;
  }
  const Array a = as_array(obj, {py::ssize_t(B), 3}, where);
  for (std::size_t i = 0; i < B; ++i)
    for (int j = 0; j < 3; ++j) {
      const double v = a.at(i, j);
      if (v != 0 && v != 1) value_error(where, "entries must be 0/1 or booleans, got " + std::to_string(v));
      s[i][j] = v != 0;
    }
  return s;
}
template std::array<std::array<bool, 3>, 3> as_sensed<3>(const py::handle&, const std::string&);
template std::array<std::array<bool, 3>, 4> as_sensed<4>(const py::handle&, const std::string&);

void write_pose(const Transform<double>& T, double* out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[4 * r + c] = T.R(r, c);
    out[4 * r + 3] = T.p[r];
  }
  out[12] = out[13] = out[14] = 0;
  out[15] = 1;
}

py::array_t<double> pose_array(const Transform<double>& T) {
  py::array_t<double> out({4, 4});
  write_pose(T, out.mutable_data());
  return out;
}

Transform<double> as_pose(const py::handle& obj, const std::string& where) {
  const Array a = as_array(obj, {4, 4}, where);
  Transform<double> T;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.R(r, c) = a.at(r, c);
    T.p[r] = a.at(r, 3);
  }
  if (!(std::abs((T.R.transpose() * T.R - Matrix3<double>::Identity()).norm()) < 1e-6) || !(T.R.determinant() > 0))
    value_error(where, "the upper-left 3x3 block is not a rotation matrix");
  return T;
}

}  // namespace parakin::python

PYBIND11_MODULE(_parakin, m) {
  namespace py = pybind11;
  using namespace parakin::python;
  m.doc() =
      "The compiled part of parakin: the C++ library's kinematics, screws, estimation and calibration "
      "(docs/python.md). Import `parakin`, not this module.";
  m.attr("__version__") = PARAKIN_VERSION;
  // C++ errors arrive with their one-line message.
  py::register_exception<parakin::ModelFileError>(m, "ModelFileError", PyExc_ValueError).doc() =
      "A model file could not be read, parsed, validated or written: 'FILE:LINE: KEY: REASON'.";
  py::register_exception<parakin::CountsLogError>(m, "CountsLogError", PyExc_ValueError).doc() =
      "A counts log could not be read or written: 'FILE:LINE: COLUMN: REASON'.";
  py::register_exception<parakin::calibration::CalibrationError>(m, "CalibrationError", PyExc_ValueError).doc() =
      "Calibration input that cannot be used (no poses, a pose missing a channel, ...).";
  // CalibrationInputError (a pose's frame misses a channel) is a CalibrationError in Python.
  static PyObject* calibration_error = m.attr("CalibrationError").ptr();  // the module keeps it alive
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const parakin::calibration::CalibrationInputError& e) {
      PyErr_SetString(calibration_error, e.what());
    }
  });
  bind_models(m);
  bind_kinematics(m);
  bind_screws(m);
  bind_estimation(m);
  bind_calibration(m);
}
