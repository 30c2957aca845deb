// SPDX-License-Identifier: BSD-3-Clause
// Firmware proof: the closed-form forward displacement (parakin::fdp) in single precision
// on a Cortex-M4F, built without exceptions or RTTI. The TU is linked into a bare-metal
// image (newlib-nano) so that arm-none-eabi-size reports what it costs in flash and RAM.
//
// Inputs come from a volatile buffer and results go to one, so nothing is constant-folded.
#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"

namespace {

// Joint values (rad), branch-major: the test vector of Tables 2.6/2.7.
volatile float g_joints[9] = {1.473550925f, -2.203317106f, 1.813900369f,  1.365411446f, -2.159415481f,
                              1.601548489f, 1.512361271f,  -2.431260684f, 1.638358332f};
// Sensing pattern, row per branch (3-2-1 here); any pattern the closed forms handle.
volatile bool g_sensed[9] = {true, true, true, true, true, false, false, false, true};
volatile float g_pose[6];
volatile int g_status, g_modes;

}  // namespace

int main() {
  using namespace parakin;
  // Set-up (not real-time): the model in float and its Data, once.
  static const Model<float> model = example_model().cast<float>();
  static const Data<float> data(model);

  // The loop body (real-time): read joints, solve, write the pose.
  for (;;) {
    Joints<float> q;
    Sensed sensed;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        q[i][j] = g_joints[3 * i + j];
        sensed[i][j] = g_sensed[3 * i + j];
      }
    }

    FdpResult<float> result;
    fdp<float>(model, data, q, sensed, result);

    g_status = int(result.status);
    g_modes = int(result.solutions.size());
    if (!result.solutions.empty()) {
      const Pose<float>& T_0P = result.solutions[0].pose;
      const Vector3<float> rpy = rpy_from_rotation(T_0P.R);
      for (int k = 0; k < 3; ++k) {
        g_pose[k] = rpy[k];
        g_pose[3 + k] = T_0P.p[k];
      }
    }
  }
}
