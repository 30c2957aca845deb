// The wrench system of the 3-4 form (thesis 4.3, Table 4.1; screw/four_branch_wrenches.hpp)
// on random four-branch designs: with 2-2-2-2 actuation, eight zero-pitch wrenches, each
// through its branch end and reciprocal to its branch's unactuated joint screws; it
// contains the three-branch system of view 0 (so its order is at least that one's); the
// unconstrained twists of analyse() are reciprocal to every wrench; no allocation.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/screw.hpp"
#include "support/allocation_counter.hpp"
#include "support/four_branch_designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

TEST(FourBranchWrenches, Actuation2222RandomDesigns) {
  std::mt19937 rng(4141);
  int full_rank = 0, lifted = 0;
  for (int n = 0; n < 100; ++n) {
    const FourSample s = random_four(rng);
    const FourBranchData<double> fd(s.model);
    FourActuated act;
    for (int i = 0; i < 4; ++i) {
      act[i] = {true, true, true};
      act[i][std::uniform_int_distribution<int>(0, 2)(rng)] = false;
    }
    WrenchSystem<double, 4> ws;
    wrench_system(s.model, fd, s.q, act, ws);
    WrenchAnalysis<double> a;
    analyse(ws, a);
    int actuated_lines = 0;
    for (int c = 0; c < ws.count; ++c) {
      const WrenchLabel& l = ws.labels[c];
      ASSERT_GE(l.branch, 0);
      const Screw<double> W = ws.lines.col(c);
      const BranchScrews<double>& b = ws.branches[l.branch];
      EXPECT_LT((W.tail<3>() - b.p.cross(W.head<3>())).norm(), 1e-9);  // through the branch end
      if (l.kind != WrenchKind::actuated) continue;
      ++actuated_lines;
      for (int j = 0; j < 3; ++j)
        if (!act[l.branch][j]) EXPECT_NEAR(reciprocal_product(W, b.joint[j]), 0, 1e-9);
      for (int j = 3; j < 6; ++j) EXPECT_NEAR(reciprocal_product(W, b.joint[j]), 0, 1e-9);  // spherical joint
    }
    EXPECT_EQ(ws.count, 8) << "design " << n;
    EXPECT_LE(actuated_lines, 8);
    for (const Screw<double>& t : a.twists)
      for (int c = 0; c < ws.count; ++c) EXPECT_NEAR(reciprocal_product(Screw<double>(ws.lines.col(c)), t), 0, 1e-6);
    // View 0 (branches 0, 2, 3) alone: the three-branch 2-2-2 system is part of this one.
    WrenchSystem<double> v;
    wrench_system(fd.views[0], fd.data[0], view_joints(s.q, 0), view_sensed(act, 0), v);
    WrenchAnalysis<double> va;
    analyse(v, va);
    EXPECT_GE(a.rank, va.rank);
    for (int c = 0; c < v.count; ++c) {
      bool found = false;
      for (int k = 0; k < ws.count; ++k) found = found || (v.lines.col(c) - ws.lines.col(k)).norm() < 1e-12;
      EXPECT_TRUE(found);
    }
    full_rank += a.rank == 6;
    lifted += a.index > va.index;
  }
  std::printf("3-4 form, 2-2-2-2 actuation: %d of 100 configurations full rank; the fourth branch raised the index of "
              "view 0 in %d\n",
              full_rank, lifted);
  EXPECT_GE(full_rank, 95);
}

TEST(FourBranchWrenches, NoAllocation) {
  std::mt19937 rng(5);
  const FourSample s = random_four(rng);
  const FourBranchData<double> fd(s.model);
  FourActuated act;
  for (int i = 0; i < 4; ++i) act[i] = {true, false, true};
  WrenchSystem<double, 4> ws;
  double index = 0;
  const long n = allocations_in([&] { index = conditioning_index(s.model, fd, s.q, act, ws); });
  EXPECT_EQ(n, 0);
  EXPECT_GT(index, 0);
  EXPECT_LE(index, 1);
}

}  // namespace
}  // namespace parakin
