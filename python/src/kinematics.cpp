// SPDX-License-Identifier: BSD-3-Clause
// Forward displacement (every sensing case, three branches and the 3-4 form), one sample or
// N in one call (the GIL released), inverse displacement of the branches, and the branch
// forward kinematics. Layouts: docs/python.md.

#include <pybind11/stl.h>

#include <memory>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/inverse.hpp"

namespace parakin::python {
namespace {

/// A forward displacement answer as Python sees it (FdpResult or FourBranchFdpResult).
template <class Result>
struct Answer {
  Result result;
};
using ThreeAnswer = Answer<FdpResult<double>>;
using FourAnswer = Answer<FourBranchFdpResult<double>>;

template <class Result>
constexpr py::ssize_t branches_of() {
  return py::ssize_t(std::tuple_size<decltype(Result{}.solutions[0].points)>::value);
}

/// The modes' columns, appended to flat buffers: one home for the layout of a mode.
template <class Result>
struct ModeColumns {
  static constexpr py::ssize_t B = branches_of<Result>();
  std::vector<double> poses, points, joints, residuals;
  std::vector<std::uint8_t> approximate;  // NumPy's bool layout

  void reserve(std::size_t modes) {
    poses.reserve(16 * modes);
    points.reserve(3 * B * modes);
    joints.reserve(3 * B * modes);
    residuals.reserve(modes);
    approximate.reserve(modes);
  }
  void append(const Result& r) {
    const std::size_t m0 = size(), m = m0 + r.solutions.size();
    poses.resize(16 * m);
    points.resize(3 * B * m);
    joints.resize(3 * B * m);
    residuals.resize(m);
    approximate.resize(m);
    for (std::size_t k = m0; k < m; ++k) {
      const auto& s = r.solutions[k - m0];
      write_pose(s.pose, poses.data() + 16 * k);
      double* p = points.data() + 3 * B * k;
      double* q = joints.data() + 3 * B * k;
      for (py::ssize_t i = 0; i < B; ++i)
        for (int j = 0; j < 3; ++j) {
          *p++ = s.points[i][j];
          *q++ = s.joints[i][j];
        }
      residuals[k] = s.residual;
      approximate[k] = s.approximate;
    }
  }
  std::size_t size() const { return approximate.size(); }

  /// An array that takes over the buffer (no copy).
  static py::array_t<double> array(std::vector<double>&& v, std::vector<py::ssize_t> shape) {
    auto* owned = new std::vector<double>(std::move(v));
    py::capsule free(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
    return py::array_t<double>(shape, owned->data(), free);
  }
  py::array_t<double> pose_array() { return array(std::move(poses), {py::ssize_t(size()), 4, 4}); }
  py::array_t<double> point_array() { return array(std::move(points), {py::ssize_t(size()), B, 3}); }
  py::array_t<double> joint_array() { return array(std::move(joints), {py::ssize_t(size()), B, 3}); }
  py::array_t<double> residual_array() { return array(std::move(residuals), {py::ssize_t(size())}); }
  py::array_t<bool> approximate_array() const {
    py::array_t<bool> a(std::vector<py::ssize_t>{py::ssize_t(size())});
    std::copy(approximate.begin(), approximate.end(), reinterpret_cast<std::uint8_t*>(a.mutable_data()));
    return a;
  }
};

template <class Result>
ModeColumns<Result> columns_of(const Result& r) {
  ModeColumns<Result> c;
  c.reserve(r.solutions.size());
  c.append(r);
  return c;
}

/// fdp's options from Python's: miss_tolerance None is automatic (round-off only).
FdpOptions<double> fdp_options(const py::object& miss_tolerance, bool joint_limits, const char* where) {
  FdpOptions<double> o;
  o.apply_joint_limits = joint_limits;
  if (!miss_tolerance.is_none()) {
    o.miss_tolerance = miss_tolerance.cast<double>();
    if (!(o.miss_tolerance >= 0) || !std::isfinite(o.miss_tolerance))
      value_error(where, "miss_tolerance must be a finite length >= 0 (model unit), or None for automatic");
  }
  return o;
}

/// N samples' answers in the flat layout of docs/python.md: mode k of sample n is row
/// offsets[n] + k of the mode arrays.
struct Batch {
  py::object offsets, counts, status, sensing, degenerate, poses, points, joints, residuals, approximate;
  py::ssize_t samples = 0;
};

template <class Result>
py::ssize_t sensing_code(const Result& r) {
  if constexpr (std::is_same_v<Result, FdpResult<double>>)
    return py::ssize_t(r.sensing_case);
  else
    return py::ssize_t(r.method);
}

/// Runs `solve(n, result)` for n in [0, N) without the GIL and collects the answers.
template <class Result, class Solve>
Batch run_batch(py::ssize_t N, const Solve& solve) {
  ModeColumns<Result> modes;
  std::vector<std::int64_t> offsets(std::size_t(N) + 1, 0);
  std::vector<std::uint8_t> status(N), sensing(N);
  std::vector<bool> degenerate(N);
  {
    py::gil_scoped_release release;
    modes.reserve(std::size_t(N) * 8);  // address space only: pages are touched as modes arrive
    Result r;
    for (py::ssize_t n = 0; n < N; ++n) {
      solve(n, r);
      modes.append(r);
      offsets[n + 1] = std::int64_t(modes.size());
      status[n] = std::uint8_t(r.status);
      sensing[n] = std::uint8_t(sensing_code(r));
      degenerate[n] = r.degenerate;
    }
  }
  Batch b;
  b.samples = N;
  py::array_t<std::int64_t> off(N + 1), cnt(N);
  py::array_t<std::uint8_t> st(N), se(N);
  py::array_t<bool> dg(N);
  for (py::ssize_t n = 0; n <= N; ++n) off.mutable_at(n) = offsets[n];
  for (py::ssize_t n = 0; n < N; ++n) {
    cnt.mutable_at(n) = offsets[n + 1] - offsets[n];
    st.mutable_at(n) = status[n];
    se.mutable_at(n) = sensing[n];
    dg.mutable_at(n) = degenerate[n];
  }
  b.offsets = off;
  b.counts = cnt;
  b.status = st;
  b.sensing = se;
  b.degenerate = dg;
  b.poses = modes.pose_array();
  b.points = modes.point_array();
  b.joints = modes.joint_array();
  b.residuals = modes.residual_array();
  b.approximate = modes.approximate_array();
  return b;
}

/// The sensing of a batch: one (B, 3) pattern for every sample, or (N, B, 3) one per sample.
template <std::size_t B>
struct BatchSensing {
  std::vector<std::array<std::array<bool, 3>, B>> each;
  const std::array<std::array<bool, 3>, B>& operator[](py::ssize_t n) const {
    return each.size() == 1 ? each[0] : each[n];
  }
};
template <std::size_t B>
BatchSensing<B> as_batch_sensing(const py::handle& obj, py::ssize_t N, const std::string& where) {
  BatchSensing<B> s;
  const Array probe = py::isinstance<py::str>(obj) ? Array() : Array::ensure(obj);
  if (probe && probe.ndim() == 3) {
    const Array a = as_array(obj, {N, py::ssize_t(B), 3}, where);
    s.each.resize(N);
    for (py::ssize_t n = 0; n < N; ++n)
      for (std::size_t i = 0; i < B; ++i)
        for (int j = 0; j < 3; ++j) {
          const double v = a.at(n, i, j);
          if (v != 0 && v != 1) value_error(where, "entries must be 0/1 or booleans");
          s.each[n][i][j] = v != 0;
        }
  } else {
    s.each.push_back(as_sensed<B>(obj, where));
  }
  return s;
}

template <class Result, class C>
void answer_properties(C& c) {
  using A = Answer<Result>;
  c.def_property_readonly(
       "status", [](const A& a) { return to_string(a.result.status); },
       "'ok' (at least one mode), 'no solution', 'invalid sensing' or 'invalid input'.")
      .def_property_readonly(
          "ok", [](const A& a) { return a.result.status == FdpStatus::ok; }, "status == 'ok'.")
      .def_property_readonly(
          "degenerate", [](const A& a) { return a.result.degenerate; },
          "A locus coincided with another over a curve: the modes listed are not all of them.")
      .def_property_readonly(
          "poses", [](const A& a) { return columns_of(a.result).pose_array(); },
          "(M, 4, 4): T_0P of each assembly mode, the platform frame in F0 (model unit).")
      .def_property_readonly(
          "points", [](const A& a) { return columns_of(a.result).point_array(); },
          "(M, B, 3): the branch ends (spherical centres) in F0 (model unit).")
      .def_property_readonly(
          "joints", [](const A& a) { return columns_of(a.result).joint_array(); },
          "(M, B, 3): every joint value of each mode, unsensed ones solved (rad or model unit).")
      .def_property_readonly(
          "residuals", [](const A& a) { return columns_of(a.result).residual_array(); },
          "(M,): RMS platform edge-length error of each mode (model unit).")
      .def_property_readonly(
          "approximate", [](const A& a) { return columns_of(a.result).approximate_array(); },
          "(M,) bool: the loci missed each other (noise) and the closest point was returned.")
      .def(
          "__len__", [](const A& a) { return a.result.solutions.size(); }, "M, the number of assembly modes.");
}

}  // namespace

void bind_kinematics(py::module_& m) {
  py::class_<ThreeAnswer> three(m, "FdpResult", "Every assembly mode of one forward displacement problem (fdp()).");
  answer_properties<FdpResult<double>>(three);
  three
      .def_property_readonly(
          "sensing_case", [](const ThreeAnswer& a) { return to_string(a.result.sensing_case); },
          "'3-3-3', '3-3-2', '3-3-1', '3-2-2', '3-2-1', '2-2-2' or 'invalid'.")
      .def("__repr__", [](const ThreeAnswer& a) {
        return "<parakin.FdpResult " + std::string(to_string(a.result.sensing_case)) + ": " +
               to_string(a.result.status) + ", " + std::to_string(a.result.solutions.size()) + " modes>";
      });
  py::class_<FourAnswer> four(m, "FourBranchFdpResult", "Every assembly mode of the 3-4 form (fdp_four()).");
  answer_properties<FourBranchFdpResult<double>>(four);
  four.def_property_readonly(
          "method", [](const FourAnswer& a) { return to_string(a.result.method); },
          "'concurrent' (2-2-2-2 and more), 'two views' (3-3-1-1 and more) or 'invalid'.")
      .def("__repr__", [](const FourAnswer& a) {
        return "<parakin.FourBranchFdpResult " + std::string(to_string(a.result.method)) + ": " +
               to_string(a.result.status) + ", " + std::to_string(a.result.solutions.size()) + " modes>";
      });

  py::class_<Batch>(m, "FdpBatch", R"doc(
The answers of fdp_batch() / fdp_four_batch() over N samples, flat: the modes of sample n are
rows offsets[n]:offsets[n + 1] of poses, points, joints, residuals and approximate (M rows in
all); counts[n] = offsets[n + 1] - offsets[n]. status[n] indexes FDP_STATUS, sensing[n]
SENSING_CASES (three branches) or FOUR_BRANCH_METHODS (the 3-4 form).)doc")
      .def_readonly("offsets", &Batch::offsets, "(N + 1,) int64: where each sample's modes start.")
      .def_readonly("counts", &Batch::counts, "(N,) int64: modes per sample.")
      .def_readonly("status", &Batch::status, "(N,) uint8: index into FDP_STATUS (0: ok).")
      .def_readonly("sensing", &Batch::sensing, "(N,) uint8: index into SENSING_CASES or FOUR_BRANCH_METHODS.")
      .def_readonly("degenerate", &Batch::degenerate, "(N,) bool: see FdpResult.degenerate.")
      .def_readonly("poses", &Batch::poses, "(M, 4, 4): T_0P of every mode (model unit).")
      .def_readonly("points", &Batch::points, "(M, B, 3): branch ends in F0 (model unit).")
      .def_readonly("joints", &Batch::joints, "(M, B, 3): every joint value (rad or model unit).")
      .def_readonly("residuals", &Batch::residuals, "(M,): RMS edge-length error (model unit).")
      .def_readonly("approximate", &Batch::approximate, "(M,) bool: closest-point modes.")
      .def(
          "__len__", [](const Batch& b) { return b.samples; }, "N, the number of samples.")
      .def(
          "modes",
          [](const Batch& b, py::ssize_t n) {
            if (n < 0 || n >= b.samples) throw py::index_error("FdpBatch.modes: sample out of range");
            return py::slice(b.offsets.attr("__getitem__")(n).cast<py::ssize_t>(),
                             b.offsets.attr("__getitem__")(n + 1).cast<py::ssize_t>(), 1);
          },
          py::arg("n"), "The slice of the mode arrays that holds sample n's modes.");

  m.attr("FDP_STATUS") = py::make_tuple("ok", "no solution", "invalid sensing", "invalid input");
  m.attr("SENSING_CASES") = py::make_tuple("3-3-3", "3-3-2", "3-3-1", "3-2-2", "3-2-1", "2-2-2", "invalid");
  m.attr("FOUR_BRANCH_METHODS") = py::make_tuple("concurrent", "two views", "invalid");

  m.def(
      "fdp",
      [](const ModelObject& o, const py::handle& q, const py::handle& sensed, const py::object& miss_tolerance,
         bool joint_limits) {
        const Joints<double> qq = as_joints<3>(q, "fdp: q");
        const Sensed s = as_sensed<3>(sensed, "fdp: sensed");
        auto a = std::make_unique<ThreeAnswer>();  // Python owns it as it is: no copy of the result
        fdp(o.model, o.data, qq, s, a->result, fdp_options(miss_tolerance, joint_limits, "fdp"));
        return a;
      },
      py::arg("model"), py::arg("q"), py::arg("sensed"), py::arg("miss_tolerance") = py::none(),
      py::arg("joint_limits") = true, R"doc(
Every assembly mode for joint values q (3, 3) (q[i, j]: joint j of branch i, rad or model
unit; unsensed entries ignored) and the sensed joints: a pattern '111/110/001' or a (3, 3)
bool array. Every sensing case: 3-3-3 ... 3-2-1 in closed form, 2-2-2 (up to 16 modes).
miss_tolerance: the largest RMS edge error accepted (model unit; None: round-off only,
see miss_tolerance_for_noise); joint_limits: drop modes outside the joint limits.)doc");

  m.def(
      "fdp_batch",
      [](const ModelObject& o, const py::handle& q, const py::handle& sensed, const py::object& miss_tolerance,
         bool joint_limits) {
        const Array a = as_array(q, {-1, 3, 3}, "fdp_batch: q");
        const py::ssize_t N = a.shape(0);
        const BatchSensing<3> s = as_batch_sensing<3>(sensed, N, "fdp_batch: sensed");
        const FdpOptions<double> opt = fdp_options(miss_tolerance, joint_limits, "fdp_batch");
        const double* data = a.data();
        return run_batch<FdpResult<double>>(N, [&](py::ssize_t n, FdpResult<double>& r) {
          Joints<double> qq;
          for (int i = 0; i < 3; ++i) qq[i] = Vector3<double>(data + 9 * n + 3 * i);
          fdp(o.model, o.data, qq, s[n], r, opt);
        });
      },
      py::arg("model"), py::arg("q"), py::arg("sensed"), py::arg("miss_tolerance") = py::none(),
      py::arg("joint_limits") = true,
      "fdp() over N samples in one call, without the GIL: q (N, 3, 3), sensed one pattern or (N, 3, 3). "
      "Returns an FdpBatch (flat layout: docs/python.md).");

  m.def(
      "fdp_four",
      [](const FourModelObject& o, const py::handle& q, const py::handle& sensed, const py::object& miss_tolerance,
         bool joint_limits) {
        const FourJoints<double> qq = as_joints<4>(q, "fdp_four: q");
        const FourSensed s = as_sensed<4>(sensed, "fdp_four: sensed");
        auto a = std::make_unique<FourAnswer>();
        fdp_four(o.model, o.data, qq, s, a->result, fdp_options(miss_tolerance, joint_limits, "fdp_four"));
        return a;
      },
      py::arg("model"), py::arg("q"), py::arg("sensed"), py::arg("miss_tolerance") = py::none(),
      py::arg("joint_limits") = true,
      "Every assembly mode of the 3-4 form: q (4, 3), sensed a pattern '110/110/111/111' or a (4, 3) bool "
      "array (2-2-2-2, 3-3-1-1 and more). Options as fdp().");

  m.def(
      "fdp_four_batch",
      [](const FourModelObject& o, const py::handle& q, const py::handle& sensed, const py::object& miss_tolerance,
         bool joint_limits) {
        const Array a = as_array(q, {-1, 4, 3}, "fdp_four_batch: q");
        const py::ssize_t N = a.shape(0);
        const BatchSensing<4> s = as_batch_sensing<4>(sensed, N, "fdp_four_batch: sensed");
        const FdpOptions<double> opt = fdp_options(miss_tolerance, joint_limits, "fdp_four_batch");
        const double* data = a.data();
        return run_batch<FourBranchFdpResult<double>>(N, [&](py::ssize_t n, FourBranchFdpResult<double>& r) {
          FourJoints<double> qq;
          for (int i = 0; i < 4; ++i) qq[i] = Vector3<double>(data + 12 * n + 3 * i);
          fdp_four(o.model, o.data, qq, s[n], r, opt);
        });
      },
      py::arg("model"), py::arg("q"), py::arg("sensed"), py::arg("miss_tolerance") = py::none(),
      py::arg("joint_limits") = true, "fdp_four() over N samples, without the GIL: q (N, 4, 3). Returns an FdpBatch.");

  m.def(
      "miss_tolerance_for_noise",
      [](const ModelObject& o, double joint_sigma, double k) {
        return miss_tolerance_for_noise(o.data, joint_sigma, k);
      },
      py::arg("model"), py::arg("joint_sigma"), py::arg("k") = 4.0,
      "A miss tolerance (model unit) for joint readings of standard deviation joint_sigma (rad or model unit): "
      "k sigmas of branch-end error over the model's length scale.");

  m.def(
      "ik",
      [](const ModelObject& o, const py::handle& pose, bool joint_limits) {
        const Pose<double> T = as_pose(pose, "ik: pose");
        py::list out;
        for (int i = 0; i < 3; ++i) {
          StaticVector<Vector3<double>, 8> q;
          branch_inverse(o.model, o.data, i, Vector3<double>(T * o.model.branches[i].attachment_P), q, joint_limits);
          py::array_t<double> a({py::ssize_t(q.size()), py::ssize_t(3)});
          for (std::size_t k = 0; k < q.size(); ++k)
            for (int j = 0; j < 3; ++j) a.mutable_at(k, j) = q[k][j];
          out.append(a);
        }
        return out;
      },
      py::arg("model"), py::arg("pose"), py::arg("joint_limits") = true,
      "Inverse displacement: for the platform pose T_0P (4, 4), a list of three (K_i, 3) arrays, every joint "
      "solution of branch i (at most 8; within the joint limits unless joint_limits is False).");

  const auto check_branch = [](int i, int count, const char* where) {
    if (i < 0 || i >= count)
      value_error(where, "branch must be 0.." + std::to_string(count - 1) + ", got " + std::to_string(i));
  };
  m.def(
      "branch_end",
      [check_branch](const ModelObject& o, int i, const py::handle& q_i) {
        check_branch(i, 3, "branch_end");
        const Vector3<double> p = branch_end(o.model, o.data, i, as_vector3(q_i, "branch_end: q_i"));
        return py::array_t<double>(3, p.data());
      },
      py::arg("model"), py::arg("branch"), py::arg("q_i"),
      "Forward kinematics of one branch: its spherical centre in F0 (3,) for its joint values q_i (3,).");
  m.def(
      "branch_ends",
      [](const ModelObject& o, const py::handle& q) {
        const Array a = Array::ensure(q);
        const bool batch = a && a.ndim() == 3;
        const Array qa = batch ? as_array(q, {-1, 3, 3}, "branch_ends: q") : as_array(q, {3, 3}, "branch_ends: q");
        const py::ssize_t N = batch ? qa.shape(0) : 1;
        py::array_t<double> out(batch ? std::vector<py::ssize_t>{N, 3, 3} : std::vector<py::ssize_t>{3, 3});
        const double* in = qa.data();
        double* w = out.mutable_data();
        for (py::ssize_t n = 0; n < N; ++n)
          for (int i = 0; i < 3; ++i) {
            const Vector3<double> p = branch_end(o.model, o.data, i, Vector3<double>(in + 9 * n + 3 * i));
            for (int k = 0; k < 3; ++k) w[9 * n + 3 * i + k] = p[k];
          }
        return out;
      },
      py::arg("model"), py::arg("q"), "Every branch end in F0: q (3, 3) -> (3, 3), or q (N, 3, 3) -> (N, 3, 3).");
  m.def(
      "branch_ends",
      [](const FourModelObject& o, const py::handle& q) {
        const std::array<Vector3<double>, 4> p = branch_ends(o.model, o.data, as_joints<4>(q, "branch_ends: q"));
        return joints_array(p);
      },
      py::arg("model"), py::arg("q"), "The 3-4 form's four branch ends in F0: q (4, 3) -> (4, 3).");
  m.def(
      "branch_frames",
      [check_branch](const ModelObject& o, int i, const py::handle& q_i) {
        check_branch(i, 3, "branch_frames");
        std::array<Transform<double>, 4> frames;
        branch_frames(o.model, o.data, i, as_vector3(q_i, "branch_frames: q_i"), frames);
        py::array_t<double> out({4, 4, 4});
        for (int k = 0; k < 4; ++k) write_pose(frames[k], out.mutable_data(k));
        return out;
      },
      py::arg("model"), py::arg("branch"), py::arg("q_i"),
      "(4, 4, 4): the frames of branch i in F0, [T_0B, T_01, T_02, T_03]; joint j's axis is the z axis of frame j.");
  m.def(
      "platform_pose",
      [](const ModelObject& o, const py::handle& points) {
        return pose_array(platform_from_points(o.data, as_joints<3>(points, "platform_pose: points")));
      },
      py::arg("model"), py::arg("points"),
      "T_0P (4, 4) that carries the attachment points onto the branch ends `points` (3, 3) in F0.");
  m.def(
      "pose",
      [](const py::handle& rpy, const py::handle& position) {
        Transform<double> T;
        T.R = rotation_from_rpy(as_vector3(rpy, "pose: rpy"));
        T.p = as_vector3(position, "pose: position");
        return pose_array(T);
      },
      py::arg("rpy"), py::arg("position"),
      "The 4x4 pose of roll-pitch-yaw (phi_z, theta_y, psi_x), R = Rz(phi_z) Ry(theta_y) Rx(psi_x) (eq. 5.5), "
      "and a position.");
  m.def(
      "rpy",
      [](const py::handle& pose) {
        const Vector3<double> r = rpy_from_rotation(as_pose(pose, "rpy: pose").R);
        return py::array_t<double>(3, r.data());
      },
      py::arg("pose"), "(phi_z, theta_y, psi_x) of a 4x4 pose's rotation, theta_y in [-pi/2, pi/2].");
}

}  // namespace parakin::python
