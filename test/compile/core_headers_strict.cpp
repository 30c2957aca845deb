// SPDX-License-Identifier: BSD-3-Clause
// core_headers_strict: the umbrella header and the main templates of parakin::core for
// double and float, compiled with -Wall -Wextra -Wpedantic -Werror -fno-exceptions
// -fno-rtti (see CMakeLists.txt). Compiles only; nothing here runs.

#include "parakin/parakin.hpp"

// Class templates: explicit instantiation compiles every non-template member.
template struct parakin::Transform<double>;
template struct parakin::Transform<float>;
template struct parakin::Joint<double>;
template struct parakin::Joint<float>;
template struct parakin::BaseFrame<double>;
template struct parakin::BaseFrame<float>;
template struct parakin::Sensor<double>;
template struct parakin::Sensor<float>;
template struct parakin::Branch<double>;
template struct parakin::Branch<float>;
template struct parakin::Model<double>;
template struct parakin::Model<float>;
template struct parakin::Data<double>;
template struct parakin::Data<float>;
template struct parakin::FdpSolution<double>;
template struct parakin::FdpSolution<float>;
template struct parakin::FdpResult<double>;
template struct parakin::FdpResult<float>;
template struct parakin::Poly<double, 4>;
template struct parakin::Poly<float, 4>;
template class parakin::StaticVector<parakin::FdpSolution<float>, 16>;
template class parakin::StaticVector<parakin::PolyRoot<float>, 8>;
template class parakin::fault::Monitor<double>;
template class parakin::fault::Monitor<float>;

namespace {

// Function templates: one call of each main algorithm per scalar.
template <class Scalar>
Scalar exercise() {
  using namespace parakin;
  const Model<Scalar> model = example_model().cast<Scalar>();
  const Data<Scalar> data(model);
  const Model<float> narrowed = model.template cast<float>();

  Joints<Scalar> q;
  for (int i = 0; i < 3; ++i) q[i] = Vector3<Scalar>(Scalar(1.47), Scalar(-2.2), Scalar(1.8));

  std::array<Vector3<Scalar>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = branch_end(model, data, i, q[i]);
  std::array<Transform<Scalar>, 4> frames;
  branch_frames(model, data, 0, q[0], frames);
  const Pose<Scalar> T_0P = platform_from_points(data, p);
  const Transform<Scalar> T_0E = T_0P * model.T_PE;

  const Vector3<Scalar> rpy = rpy_from_rotation(T_0P.R);
  const Matrix3<Scalar> R = rotation_from_rpy(rpy) * rot_axis(Vector3<Scalar>::UnitZ().eval(), rpy[0]);
  const Eigen::Matrix<Scalar, 4, 1> wxyz = quaternion_from_rotation(R);

  Poly4<Scalar> f;
  f.c = {Scalar(-1), Scalar(0), Scalar(2), Scalar(0), Scalar(1)};
  PolyRoots<Scalar> roots;
  real_roots(f, roots, 1e-6);
  real_roots(Poly2<Scalar>{{Scalar(1), Scalar(-3), Scalar(2)}}, roots);

  // Closed-form FDP (3-2-1 sensing), the iterative one, and the branch inverse.
  const Sensed sensed = {{{true, true, true}, {true, true, false}, {false, false, true}}};
  FdpResult<Scalar> result;
  fdp(model, data, q, sensed, result);
  FdpOptions<Scalar> options;
  options.miss_tolerance = miss_tolerance_for_noise(data, Scalar(0.0045));
  fdp(model, data, q, all_sensed(), result, options);
  FdpSolution<Scalar> s;
  NewtonSummary<Scalar> summary;
  const bool converged = newton_fdp(model, data, q, sensed, s, NewtonOptions{}, &summary);
  StaticVector<Vector3<Scalar>, 8> inverse;
  branch_inverse(model, data, 0, p[0], inverse);

  // Screw theory: the wrench system and its index, velocity and statics (3-2-1 layout).
  WrenchSystem<Scalar> ws;
  const Scalar index = conditioning_index(model, data, q, sensed, ws);
  WrenchAnalysis<Scalar> analysis;
  wrench_system(model, data, q, sensed, ws);
  analyse(ws, analysis);
  StaticVector<CaseReport, 16> cases;
  classify_uncertainty(ws, cases);
  Screw<Scalar> V = Screw<Scalar>::Zero(), F = Screw<Scalar>::Zero();
  Joints<Scalar> qdot, tau;
  inverse_velocity(model, data, q, V, qdot);
  forward_velocity(model, data, q, qdot, sensed, V, ws);
  inverse_statics(model, data, q, sensed, F, tau, ws);
  forward_statics(model, data, q, sensed, tau, F);

  // The 3-4 form (branch 0 doubled as the concurrent pair), its wrenches, mode tracking.
  FourBranchModel<Scalar> four;
  four.branches = {model.branches[0], model.branches[0], model.branches[1], model.branches[2]};
  const FourBranchData<Scalar> four_data(four);
  const FourJoints<Scalar> q4{q[0], q[0], q[1], q[2]};
  FourSensed sensed4;
  for (auto& b : sensed4) b = {true, false, true};
  FourBranchFdpResult<Scalar> four_result;
  fdp_four(four, four_data, q4, sensed4, four_result);
  WrenchSystem<Scalar, 4> ws4;
  const Scalar index4 = conditioning_index(four, four_data, q4, sensed4, ws4);
  wrench_system(four, four_data, q4, sensed4, ws4);
  StaticVector<CaseReport, 16> cases4, thesis;
  classify_uncertainty(ws4, cases4);
  classify_thesis(ws, thesis);
  ModeTracker<Scalar, 3> tracker;
  tracker.reset(p);
  const auto track = tracker.update(result.solutions);

  return index4 + Scalar(track.index) + Scalar(four_result.solutions.size()) + index + V.sum() + F.sum() +
         Scalar(cases.size()) + Scalar(cases4.size()) + Scalar(thesis.size()) + analysis.index + Scalar(converged) +
         s.residual + Scalar(inverse.size()) + T_0E.p.sum() + wxyz.sum() + frames[3].p.sum() + Scalar(roots.size()) +
         Scalar(narrowed.branches[0].joints[0].a) + Scalar(to_string(result.status)[0]) +
         Scalar(to_string(result.sensing_case)[0]) + Scalar(metres_per(model.unit));
}

}  // namespace

double parakin_core_headers_strict() { return exercise<double>() + double(exercise<float>()); }
