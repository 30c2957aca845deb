// SPDX-License-Identifier: BSD-3-Clause
// Every assembly mode of the thesis's test vector (Tables 2.6/2.7) with 3-2-1 sensing: the
// README's first program.
#include <cstdio>

#include "parakin/geometry/transform.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"

int main() {
  using namespace parakin;
  const Model<double> model = example_model();  // the thesis's example manipulator (inches)
  const Data<double> data(model);               // derived once, reused for every sample
  const Joints<double> q{Vector3<double>(1.473550925, -2.203317106, 1.813900369),
                         Vector3<double>(1.365411446, -2.159415481, 1.601548489),
                         Vector3<double>(1.512361271, -2.431260684, 1.638358332)};
  const Sensed sensed{{{true, true, true}, {true, true, false}, {false, false, true}}};  // 3-2-1
  FdpResult<double> result;
  fdp(model, data, q, sensed, result);  // every assembly mode; allocates nothing
  std::printf("%s: %s, %zu modes\n", to_string(result.sensing_case), to_string(result.status), result.solutions.size());
  for (const FdpSolution<double>& s : result.solutions) {
    const Vector3<double> rpy = rpy_from_rotation(s.pose.R);
    std::printf("rpy %7.3f %7.3f %7.3f  p %7.3f %7.3f %7.3f in\n", rpy[0], rpy[1], rpy[2], s.pose.p[0], s.pose.p[1],
                s.pose.p[2]);
  }
}
