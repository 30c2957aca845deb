// SPDX-License-Identifier: BSD-3-Clause
// Screws (thesis chapter 3, appendix C): branch screws and Jacobians, the wrench system of an
// actuation layout with its analysis and conditioning index, velocity and statics. Screws
// are (6,) arrays in ray coordinates {s; s0} in F0 (screw/screw.hpp): twists {omega; v0},
// wrenches {f; m0}.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "common.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/velocity.hpp"
#include "parakin/screw/wrench_system.hpp"

namespace parakin::python {
namespace {

/// A configuration where the asked quantity is not defined (ScrewStatus other than ok).
struct SingularityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void check(ScrewStatus s, const char* where) {
  if (s == ScrewStatus::invalid_layout)
    value_error(where, "invalid layout (fewer than six joints, or a branch with none)");
  if (s != ScrewStatus::ok)
    throw SingularityError(
        std::string(where) + ": " + to_string(s) +
        (s == ScrewStatus::uncertain ? " (the wrench system has order < 6)" : " (a branch Jacobian is singular)"));
}

const char* kind_name(WrenchKind k) {
  switch (k) {
    case WrenchKind::actuated:
      return "actuated";
    case WrenchKind::structural:
      return "structural";
    case WrenchKind::combined:
      return "combined";
  }
  return "actuated";
}

/// A wrench system with its analysis, as parakin.WrenchSystem holds it.
template <int B>
struct System {
  WrenchSystem<double, B> ws;
  WrenchAnalysis<double> analysis;
};

template <int B, class C>
void system_properties(C& c) {
  using S = System<B>;
  c.def_property_readonly(
       "lines", [](const S& s) { return Eigen::MatrixXd(s.ws.lines.leftCols(s.ws.count)); },
       "(6, K): the thesis's lines, unit zero-pitch wrenches {f; p x f} in F0, branch by branch.")
      .def_property_readonly(
          "labels",
          [](const S& s) {
            py::list out;
            for (int l = 0; l < s.ws.count; ++l)
              out.append(py::make_tuple(int(s.ws.labels[l].branch), int(s.ws.labels[l].joint),
                                        kind_name(s.ws.labels[l].kind)));
            return out;
          },
          "K tuples (branch, joint, kind) naming each line: kind 'actuated' (joint: its actuated joint), "
          "'structural' or 'combined' (joint -1).")
      .def_property_readonly(
          "scaled", [](const S& s) { return Eigen::MatrixXd(s.ws.scaled.leftCols(s.ws.scaled_count)); },
          "(6, K'): per branch an orthonormal basis of the same forces, {f; (p - c) x f / L} (dimensionless).")
      .def_property_readonly(
          "centre", [](const S& s) { return Eigen::Vector3d(s.ws.centre); }, "c: centroid of the branch ends (F0).")
      .def_property_readonly(
          "length", [](const S& s) { return s.ws.length; }, "L: RMS distance of the branch ends from c (model unit).")
      .def_property_readonly(
          "degenerate", [](const S& s) { return std::vector<bool>(s.ws.degenerate.begin(), s.ws.degenerate.end()); },
          "Per branch: its Jacobian J_p_q is rank deficient (thesis 3.4).")
      .def_property_readonly(
          "rank", [](const S& s) { return s.analysis.rank; }, "Order of the wrench system (6: no uncertainty).")
      .def_property_readonly(
          "singular_values", [](const S& s) { return Eigen::VectorXd(s.analysis.singular_values); },
          "(6,): singular values of the scaled matrix, descending.")
      .def_property_readonly(
          "index", [](const S& s) { return s.analysis.index; },
          "Conditioning index sigma_6 / sigma_1 in [0, 1] (0 at an uncertainty configuration).")
      .def_property_readonly(
          "twists",
          [](const S& s) {
            Eigen::MatrixXd t(s.analysis.twists.size(), 6);
            for (std::size_t k = 0; k < s.analysis.twists.size(); ++k) t.row(k) = s.analysis.twists[k].transpose();
            return t;
          },
          "(6 - rank, 6): the unconstrained twists {omega; v0} in F0 at an uncertainty configuration.");
}

}  // namespace

void bind_screws(py::module_& m) {
  py::register_exception<SingularityError>(m, "SingularityError", PyExc_ArithmeticError).doc() =
      "The quantity is not defined at this configuration: an uncertainty configuration or a singular branch.";

  py::class_<System<3>> three(m, "WrenchSystem",
                              "The wrench system of an actuation layout and its analysis (thesis 3.1-3.4).");
  system_properties<3>(three);
  py::class_<System<4>> four(m, "FourBranchWrenchSystem", "The wrench system of the 3-4 form (6 x 12).");
  system_properties<4>(four);

  const char* layout_doc = " `actuated`: the layout, a pattern such as '111/110/001' or a bool array.";
  m.def(
      "wrench_system",
      [](const ModelObject& o, const py::handle& q, const py::handle& actuated) {
        System<3> s;
        wrench_system(o.model, o.data, as_joints<3>(q, "wrench_system: q"),
                      as_sensed<3>(actuated, "wrench_system: actuated"), s.ws);
        analyse(s.ws, s.analysis);
        return s;
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"),
      (std::string("The wrench system at joint values q (3, 3), with its rank, singular values, index and twists.") +
       layout_doc)
          .c_str());
  m.def(
      "wrench_system",
      [](const FourModelObject& o, const py::handle& q, const py::handle& actuated) {
        System<4> s;
        wrench_system(o.model, o.data, as_joints<4>(q, "wrench_system: q"),
                      as_sensed<4>(actuated, "wrench_system: actuated"), s.ws);
        analyse(s.ws, s.analysis);
        return s;
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"), "The 3-4 form's wrench system at q (4, 3).");

  m.def(
      "conditioning_index",
      [](const ModelObject& o, const py::handle& q, const py::handle& actuated) -> py::object {
        const Actuated a = as_sensed<3>(actuated, "conditioning_index: actuated");
        const Array probe = Array::ensure(q);
        if (probe && probe.ndim() == 3) {
          const Array qa = as_array(q, {-1, 3, 3}, "conditioning_index: q");
          const py::ssize_t N = qa.shape(0);
          py::array_t<double> out(N);
          double* w = out.mutable_data();
          const double* in = qa.data();
          py::gil_scoped_release release;
          WrenchSystem<double> ws;
          for (py::ssize_t n = 0; n < N; ++n) {
            Joints<double> qq;
            for (int i = 0; i < 3; ++i) qq[i] = Vector3<double>(in + 9 * n + 3 * i);
            w[n] = conditioning_index(o.model, o.data, qq, a, ws);
          }
          return std::move(out);
        }
        WrenchSystem<double> ws;
        return py::float_(conditioning_index(o.model, o.data, as_joints<3>(q, "conditioning_index: q"), a, ws));
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"),
      "The conditioning index sigma_6 / sigma_1 of the scaled wrench matrix (dimensionless, 0 at an uncertainty "
      "configuration): q (3, 3) -> float, or q (N, 3, 3) -> (N,) without the GIL.");
  m.def(
      "conditioning_index",
      [](const FourModelObject& o, const py::handle& q, const py::handle& actuated) {
        WrenchSystem<double, 4> ws;
        return conditioning_index(o.model, o.data, as_joints<4>(q, "conditioning_index: q"),
                                  as_sensed<4>(actuated, "conditioning_index: actuated"), ws);
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"), "The 3-4 form's conditioning index at q (4, 3).");

  const auto check_branch = [](int i, const char* where) {
    if (i < 0 || i > 2) value_error(where, "branch must be 0..2, got " + std::to_string(i));
  };
  m.def(
      "branch_screws",
      [check_branch](const ModelObject& o, int i, const py::handle& q_i) {
        check_branch(i, "branch_screws");
        BranchScrews<double> b;
        branch_screws(o.model, o.data, i, as_vector3(q_i, "branch_screws: q_i"), b);
        Eigen::Matrix<double, 6, 6> S;
        for (int k = 0; k < 6; ++k) S.row(k) = b.joint[k].transpose();
        py::dict d;
        d["screws"] = S;
        d["point"] = Eigen::Vector3d(b.p);
        d["jacobian"] = Eigen::Matrix3d(b.J_p_q);
        return d;
      },
      py::arg("model"), py::arg("branch"), py::arg("q_i"),
      "Branch i's joint screws at q_i: {'screws': (6, 6), rows = main-arm joints 1-3 then the spherical joint's "
      "three axes, ray coordinates in F0; 'point': the spherical centre p (3,); 'jacobian': J_p_q (3, 3)}.");
  m.def(
      "branch_jacobian",
      [check_branch](const ModelObject& o, int i, const py::handle& q_i) {
        check_branch(i, "branch_jacobian");
        BranchScrews<double> b;
        branch_screws(o.model, o.data, i, as_vector3(q_i, "branch_jacobian: q_i"), b);
        return Eigen::Matrix3d(b.J_p_q);
      },
      py::arg("model"), py::arg("branch"), py::arg("q_i"),
      "J_p_q (3, 3) of branch i: column j is the velocity of its spherical centre in F0 per unit rate of joint j "
      "(model unit per rad, or 1 for a prismatic joint).");

  m.def(
      "inverse_velocity",
      [](const ModelObject& o, const py::handle& q, const py::handle& twist) {
        const Array t = as_array(twist, {6}, "inverse_velocity: twist");
        Joints<double> qdot;
        check(inverse_velocity(o.model, o.data, as_joints<3>(q, "inverse_velocity: q"), Screw<double>(t.data()), qdot),
              "inverse_velocity");
        return joints_array(qdot);
      },
      py::arg("model"), py::arg("q"), py::arg("twist"),
      "Every joint rate (3, 3) for the platform twist {omega; v0} (6,) in F0 (rad/s, model unit/s). Raises "
      "SingularityError at a singular branch.");
  m.def(
      "forward_velocity",
      [](const ModelObject& o, const py::handle& q, const py::handle& qdot, const py::handle& sensed) {
        Screw<double> V;
        WrenchSystem<double> ws;
        check(forward_velocity(o.model, o.data, as_joints<3>(q, "forward_velocity: q"),
                               as_joints<3>(qdot, "forward_velocity: qdot"),
                               as_sensed<3>(sensed, "forward_velocity: sensed"), V, ws),
              "forward_velocity");
        return Eigen::VectorXd(V);
      },
      py::arg("model"), py::arg("q"), py::arg("qdot"), py::arg("sensed"),
      "The platform twist {omega; v0} (6,) in F0 from the rates qdot (3, 3) of the sensed joints (least squares "
      "beyond six). Raises SingularityError at an uncertainty configuration.");
  m.def(
      "forward_statics",
      [](const ModelObject& o, const py::handle& q, const py::handle& actuated, const py::handle& tau) {
        Screw<double> F;
        check(forward_statics(o.model, o.data, as_joints<3>(q, "forward_statics: q"),
                              as_sensed<3>(actuated, "forward_statics: actuated"),
                              as_joints<3>(tau, "forward_statics: tau"), F),
              "forward_statics");
        return Eigen::VectorXd(F);
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"), py::arg("tau"),
      "The platform wrench {f; m0} (6,) in F0 that actuator torques tau (3, 3) exert (entries outside `actuated` "
      "ignored).");
  m.def(
      "inverse_statics",
      [](const ModelObject& o, const py::handle& q, const py::handle& actuated, const py::handle& wrench) {
        const Array f = as_array(wrench, {6}, "inverse_statics: wrench");
        Joints<double> tau;
        WrenchSystem<double> ws;
        check(inverse_statics(o.model, o.data, as_joints<3>(q, "inverse_statics: q"),
                              as_sensed<3>(actuated, "inverse_statics: actuated"), Screw<double>(f.data()), tau, ws),
              "inverse_statics");
        return joints_array(tau);
      },
      py::arg("model"), py::arg("q"), py::arg("actuated"), py::arg("wrench"),
      "Actuator torques (3, 3) that make the branches exert the wrench {f; m0} (6,) on the platform (least-norm "
      "with redundant actuation; 0 outside `actuated`). Raises SingularityError at an uncertainty configuration.");
}

}  // namespace parakin::python
