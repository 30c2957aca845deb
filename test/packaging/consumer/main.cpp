// SPDX-License-Identifier: BSD-3-Clause
// Consumer of the installed parakin::core and parakin::analysis: the branch ends and the
// platform pose of the example manipulator (thesis 2.4) at the pose of Tables 2.6/2.7, and
// the line-dependency cases there (none: the 3-2-1 wrench system has order six).
#include <cmath>
#include <cstdio>

#include <parakin/parakin.hpp>

int main() {
  using namespace parakin;
  const Model<double> model = example_model();
  const Data<double> data(model);
  const Joints<double> q = {Eigen::Vector3d(1.473550925, -2.203317106, 1.813900369),
                            Eigen::Vector3d(1.365411446, -2.159415481, 1.601548489),
                            Eigen::Vector3d(1.512361271, -2.431260684, 1.638358332)};
  std::array<Eigen::Vector3d, 3> p;
  for (int i = 0; i < 3; ++i) {
    p[i] = branch_end(model, data, i, q[i]);
    std::printf("p%d %.6f %.6f %.6f\n", i + 1, p[i].x(), p[i].y(), p[i].z());
  }
  const Pose<double> T_0P = platform_from_points(data, p);
  const Eigen::Vector3d rpy = rpy_from_rotation(T_0P.R);
  std::printf("rpy %.6f %.6f %.6f\n", rpy[0], rpy[1], rpy[2]);
  std::printf("position %.6f %.6f %.6f\n", T_0P.p.x(), T_0P.p.y(), T_0P.p.z());

  const Eigen::Vector3d rpy_true(-0.3, 0.1, 0.2), p_true(0.5, -0.1, 0.3);
  const double err = (rpy - rpy_true).norm() + (T_0P.p - p_true).norm();
  if (!(err < 1e-6)) {
    std::printf("parakin consumer: FAILED (error %g)\n", err);
    return 1;
  }

  const Sensed layout = {{{true, true, true}, {true, true, false}, {false, false, true}}};
  WrenchSystem<double> ws;
  wrench_system(model, data, q, layout, ws);
  StaticVector<CaseReport, 16> cases;
  classify_uncertainty(ws, cases);
  if (!cases.empty()) {
    std::printf("parakin consumer: FAILED (%zu uncertainty cases at a regular pose)\n", cases.size());
    return 1;
  }
  std::printf("parakin consumer: ok\n");
  return 0;
}
