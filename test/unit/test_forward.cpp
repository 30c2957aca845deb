// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>

#include "parakin/kinematics/forward.hpp"
#include "parakin/model/builtin.hpp"

namespace parakin {
namespace {

// hand-controller.md section 1: the exact test vector of Tables 2.6/2.7.
TEST(Forward, ThesisTestVectorTable26) {
  const Model<double> m = example_model();
  const Data<double> d(m);
  const Joints<double> q{Vector3<double>(1.473550925, -2.203317106, 1.813900369),
                         Vector3<double>(1.365411446, -2.159415481, 1.601548489),
                         Vector3<double>(1.512361271, -2.431260684, 1.638358332)};
  const std::array<Vector3<double>, 3> expected{Vector3<double>(0.962866200, 1.295648095, 0.596515217),
                                                Vector3<double>(-0.966251680, -0.415849899, 0.281429804),
                                                Vector3<double>(1.503385480, -1.179798196, 0.022054979)};
  std::array<Vector3<double>, 3> p;
  for (int i = 0; i < 3; ++i) {
    p[i] = branch_end(m, d, i, q[i]);
    EXPECT_LT((p[i] - expected[i]).norm(), 1e-8) << "branch " << i;
  }
  const Pose<double> T = platform_from_points(d, p);
  EXPECT_LT((rpy_from_rotation(T.R) - Vector3<double>(-0.3, 0.1, 0.2)).norm(), 1e-8);
  EXPECT_LT((T.p - Vector3<double>(0.5, -0.1, 0.3)).norm(), 1e-8);
}

// hand-controller.md section 2: rest pose (0, 0, -2.666), identity, at (0.420, -1.971, 1.571).
TEST(Forward, RsiRestPose) {
  const Model<double> m = rsi_nominal_model();
  const Data<double> d(m);
  std::array<Vector3<double>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = branch_end(m, d, i, Vector3<double>(0.420, -1.971, 1.571));
  const Pose<double> T = platform_from_points(d, p);
  EXPECT_NEAR(T.p.z(), -2.666, 2e-3);
  EXPECT_NEAR(T.p.head<2>().norm(), 0.0, 2e-3);
  EXPECT_LT(rpy_from_rotation(T.R).norm(), 2e-3);
}

}  // namespace
}  // namespace parakin
