// SPDX-License-Identifier: BSD-3-Clause
// fdp() is real-time safe: no heap allocation in any sensing case (style.md, Tests 10).
// A counting replacement of the global operator new/delete proves it; one test shows the
// counter sees an allocation. Eigen's own malloc guard is armed too.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/model/builtin.hpp"
#include "support/allocation_counter.hpp"
#include "support/designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

TEST(FdpNoAlloc, CounterSeesAnAllocation) {
  std::vector<int>* v = nullptr;
  const long n = allocations_in([&] {
    v = new std::vector<int>(100);  // the vector object and its buffer
  });
  EXPECT_GE(n, 2);
  delete v;
}

struct Input {
  Joints<double> q;
  Sensed sensed;
};

// Every closed-form sensing pattern, on the example and RSI models and on random designs
// (prismatic joints included), exact and noisy inputs, and inputs with no solution.
TEST(FdpNoAlloc, NoAllocationInAnyCase) {
  std::mt19937 rng(91);
  const std::vector<Sensed> patterns = closed_form_patterns();
  // Inputs are prepared before counting (the generators allocate).
  std::vector<Model<double>> models;
  std::vector<std::vector<Input>> inputs;
  const auto add_config = [&](const Configuration& c) {
    for (const Sensed& s : patterns) {
      Input in{c.q, s};
      inputs.back().push_back(in);
      for (auto& v : in.q) v += Vec3(uniform(rng, -1e-4, 1e-4), uniform(rng, -1e-4, 1e-4), uniform(rng, -1e-4, 1e-4));
      inputs.back().push_back(in);  // noisy
      in.q[0][0] += 0.5;
      in.q[1][1] -= 0.5;
      inputs.back().push_back(in);  // usually no solution
    }
  };
  const Model<double> fixed[] = {example_model(), rsi_nominal_model()};
  const PoseBox boxes[] = {example_box(), rsi_box()};
  for (int k = 0; k < 2; ++k) {
    models.push_back(fixed[k]);
    inputs.emplace_back();
    const Data<double> d(fixed[k]);
    for (int n = 0; n < 6; ++n) {
      Configuration c;
      ASSERT_TRUE(random_configuration(fixed[k], d, boxes[k], rng, c));
      add_config(c);
    }
  }
  for (int n = 0; n < 12; ++n) {
    const DesignSample ds = random_design_sample(rng);
    models.push_back(ds.model);
    inputs.emplace_back();
    add_config(ds.config);
  }
  // Invalid sensing and 2-2-2 (the eigenvalue solve of three_curves.hpp) too.
  for (const Sensed& s : all_patterns()) {
    const SensingCase c = sensing_case(s);
    if (c == SensingCase::invalid || c == SensingCase::s222) inputs[0].push_back({thesis_test_joints(), s});
  }

  FdpResult<double> result;
  FdpOptions<double> noisy;
  noisy.miss_tolerance = 0.01;
  long total = 0, calls = 0;
  for (std::size_t k = 0; k < models.size(); ++k) {
    const Data<double> d(models[k]);
    for (const Input& in : inputs[k]) {
      const FdpOptions<double>* options[] = {nullptr, &noisy};
      for (const FdpOptions<double>* opt : options) {
        const long n = allocations_in([&] {
          if (opt) {
            fdp(models[k], d, in.q, in.sensed, result, *opt);
          } else {
            fdp(models[k], d, in.q, in.sensed, result);
          }
        });
        if (n != 0 && total == 0)
          ADD_FAILURE() << "first allocating call: model " << models[k].name << " sensing " << unsensed_name(in.sensed);
        total += n;
        ++calls;
      }
    }
  }
  EXPECT_EQ(total, 0) << "allocations in " << calls << " fdp calls";
  EXPECT_GT(calls, 5000);
}

// branch_inverse too (it is on the same path).
TEST(FdpNoAlloc, BranchInverseNoAllocation) {
  std::mt19937 rng(92);
  std::vector<Model<double>> models;
  std::vector<Points> points;
  for (int n = 0; n < 50; ++n) {
    const DesignSample ds = random_design_sample(rng);
    models.push_back(ds.model);
    points.push_back(ds.config.p);
  }
  StaticVector<Vec3, 8> sols;
  long total = 0;
  for (std::size_t k = 0; k < models.size(); ++k) {
    const Data<double> d(models[k]);
    total += allocations_in([&] {
      for (int i = 0; i < 3; ++i) {
        branch_inverse(models[k], d, i, points[k][i], sols, true);
        branch_inverse(models[k], d, i, points[k][i], sols, false);
      }
    });
  }
  EXPECT_EQ(total, 0);
}

#ifndef PARAKIN_TEST_DOUBLE_ONLY
// The float instantiation too.
TEST(FdpNoAlloc, FloatNoAllocation) {
  const Model<float> m = example_model().cast<float>();
  const Data<float> d(m);
  const Joints<double> qd = thesis_test_joints();
  Joints<float> q;
  for (int i = 0; i < 3; ++i) q[i] = qd[i].cast<float>();
  const std::vector<Sensed> patterns = closed_form_patterns();
  FdpResult<float> r;
  const long n = allocations_in([&] {
    for (const Sensed& s : patterns) fdp(m, d, q, s, r);
  });
  EXPECT_EQ(n, 0);
}
#endif

}  // namespace
}  // namespace parakin
