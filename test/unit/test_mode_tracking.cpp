// SPDX-License-Identifier: BSD-3-Clause
// Assembly-mode tracking (kinematics/mode_tracking.hpp): the verdicts on hand-made solution
// sets, every one of the 16 modes of a constructed 2-2-2 design followed along a sensor
// path (checked against a fine continuation by newton_fdp), the eight-mode 3-4 design
// followed with fdp_four past the place where its true mode meets its mirror image, and no
// allocation.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "support/allocation_counter.hpp"
#include "support/constructed_designs.hpp"
#include "support/designs.hpp"
#include "support/four_branch_designs.hpp"

namespace parakin {
namespace {

using namespace parakin::test;

struct Mode {
  Points points;
};

StaticVector<Mode, 4> modes_at(std::initializer_list<double> xs) {
  StaticVector<Mode, 4> out;
  for (double x : xs) out.push_back({{Vec3(x, 0, 0), Vec3(x, 1, 0), Vec3(x, 0, 1)}});
  return out;
}

TEST(TrackMode, NearestModeAndItsVerdict) {
  const Points previous{Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  ModeTrackingOptions opt;
  opt.ambiguity_distance = 0.1;
  ModeTrack t = track_mode(modes_at({2.0, 0.01, -1.0}), previous, opt);
  EXPECT_EQ(t.index, 1);
  EXPECT_EQ(t.verdict, ModeVerdict::tracked);
  EXPECT_NEAR(t.step, 0.01, 1e-15);
  EXPECT_NEAR(t.separation, 1.01, 1e-15);
  EXPECT_NEAR(t.margin, 0.99, 1e-15);
  // Another mode within the ambiguity distance of the chosen one.
  t = track_mode(modes_at({0.01, 0.08, 3.0}), previous, opt);
  EXPECT_EQ(t.index, 0);
  EXPECT_EQ(t.verdict, ModeVerdict::ambiguous);
  // Two modes nearly equally near the previous pose, far from each other.
  t = track_mode(modes_at({0.5, -0.55}), previous, opt);
  EXPECT_EQ(t.index, 0);
  EXPECT_EQ(t.verdict, ModeVerdict::ambiguous);
  opt.max_step = 0.2;
  t = track_mode(modes_at({0.5, 3.0}), previous, opt);
  EXPECT_EQ(t.verdict, ModeVerdict::jumped);
  t = track_mode(modes_at({}), previous, opt);
  EXPECT_EQ(t.index, -1);
  EXPECT_EQ(t.verdict, ModeVerdict::none);
}

TEST(ModeTracker, ExtrapolatesAndStartsOnlyFromOneMode) {
  ModeTracker<double, 3> tracker;
  EXPECT_EQ(tracker.update(modes_at({0.0, 1.0})).verdict, ModeVerdict::ambiguous);  // no history: cannot choose
  tracker.clear();
  EXPECT_EQ(tracker.update(modes_at({0.0})).verdict, ModeVerdict::tracked);
  ModeTrackingOptions opt;
  opt.ambiguity_distance = 0.01;
  ModeTracker<double, 3> t(opt);
  t.reset(modes_at({0.0})[0].points);
  EXPECT_EQ(t.update(modes_at({0.1, -0.12})).index, 0);
  // Moving at +0.1 per cycle: the prediction is 0.2, so 0.21 beats 0.05 (nearer the last pose).
  EXPECT_EQ(t.update(modes_at({0.05, 0.21})).index, 1);
  opt.extrapolate = false;
  ModeTracker<double, 3> plain(opt);
  plain.reset(modes_at({0.0})[0].points);
  plain.update(modes_at({0.1, -0.12}));
  EXPECT_EQ(plain.update(modes_at({0.05, 0.21})).index, 0);
}

/// The constructed RRR design with 16 real modes, and its joint values there.
Model<double> sixteen_mode_model(Joints<double>& q) {
  const std::array<Vector3<double>, 3> q_sensed{Vector3<double>(0, 0.7, -1.1), Vector3<double>(0, -0.4, 0.9),
                                                Vector3<double>(0, 1.3, 0.2)};
  const std::array<std::array<double, 4>, 3> links{
      {{1.2, 0.9, 0.6, -0.4}, {0.8, 1.1, -0.9, 0.3}, {1.0, 0.7, 1.2, 0.5}}};
  return model_from_curves(rrr_16(), q_sensed, links, q);
}

// Each of the 16 modes of the constructed RRR design, followed while the six sensed joints
// move 1e-3 rad per cycle for 100 cycles: the tracker stays on the mode's continuation
// (newton_fdp in ten sub-steps per cycle) and says `tracked` throughout.
TEST(ModeTracker, FollowsEachOfSixteenModes) {
  Joints<double> q;
  const Model<double> m = sixteen_mode_model(q);
  const Data<double> d(m);
  const Sensed s = sensed_from_name("1-1-1");
  FdpResult<double> r;
  fdp(m, d, q, s, r);
  ASSERT_EQ(r.solutions.size(), 16u);
  const Vector3<double> rate(0, 1e-3, -0.7e-3);
  NewtonOptions nopt;
  nopt.apply_limits = false;
  int completed = 0;
  const FdpResult<double> initial = r;
  for (const FdpSolution<double>& start : initial.solutions) {
    ModeTrackingOptions opt;
    opt.ambiguity_distance = 0.05;
    ModeTracker<double, 3> tracker(opt);
    tracker.reset(start.points);
    Joints<double> truth = start.joints;
    bool followed = true;
    for (int k = 1; k <= 100 && followed; ++k) {
      for (int sub = 1; sub <= 10; ++sub) {
        Joints<double> qs = truth;
        for (int i = 0; i < 3; ++i)
          qs[i] = Vector3<double>(truth[i][0], q[i][1], q[i][2]) + (k - 1 + sub / 10.0) * rate;
        FdpSolution<double> next;
        followed = newton_fdp(m, d, qs, s, next, nopt);
        if (!followed) break;  // the mode met another one and left (a fold)
        truth = next.joints;
      }
      if (!followed) break;
      fdp(m, d, truth, s, r);
      const ModeTrack t = tracker.update(r.solutions);
      ASSERT_GE(t.index, 0);
      EXPECT_EQ(t.verdict, ModeVerdict::tracked) << "cycle " << k;
      EXPECT_LT(point_set_distance(tracker.points(), branch_ends(m, d, truth)), 1e-8) << "cycle " << k;
    }
    completed += followed;
  }
  EXPECT_EQ(completed, 16);
}

TEST(ModeTracker, NoAllocation) {
  Joints<double> q;
  const Model<double> m = sixteen_mode_model(q);
  const Data<double> d(m);
  const Sensed s = sensed_from_name("1-1-1");
  FdpResult<double> r;
  fdp(m, d, q, s, r);
  ModeTracker<double, 3> tracker;
  tracker.reset(r.solutions[3].points);
  ModeTrack t;
  const long n = allocations_in([&] {
    for (int k = 0; k < 10; ++k) {
      fdp(m, d, q, s, r);
      t = tracker.update(r.solutions);
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(t.index, 3);
  EXPECT_GT(allocations_in([] { delete new int(1); }), 0);  // the counter sees allocations
}

// The eight-mode 3-4 design (2-2-2-2 sensing, test_fdp_four) is symmetric about y = 0, so
// every mode has its mirror image as a mode, |2 y_01| away. The platform turns about the
// line p_2 p_3 (in that plane; branches 2 and 3 stay still), which carries p_01 towards the
// plane until y_01 = 0.01 in and back: the true mode passes within 0.02 in of its partner.
// The truth comes from the pose (branch inverse nearest the previous sample), independent
// of fdp_four. The tracker stays on the truth at every sample, says `ambiguous` whenever
// another mode is within the ambiguity distance, and `tracked` when every other is far.
TEST(ModeTracker, FollowsTheEightModeDesignPastMeetingModes) {
  const FourSample s = revolute_eight_design();
  const FourBranchData<double> fd(s.model);
  FourSensed sensed;
  for (auto& b : sensed) b = {false, true, true};
  const Vec3 p2 = s.p[2], axis = (s.p[3] - s.p[2]).normalized();
  const auto p01_at = [&](double theta) -> Vec3 { return rot_axis(axis, theta) * (s.p[0] - p2) + p2; };
  const double sign = p01_at(1e-3).y() < s.p[0].y() ? 1.0 : -1.0;
  double lo = 0, hi = sign * 3.0;  // p_01.y = 0.01 between: bisection
  ASSERT_LT(p01_at(hi).y(), 0.01);
  for (int k = 0; k < 60; ++k) {
    const double mid = (lo + hi) / 2;
    (p01_at(mid).y() > 0.01 ? lo : hi) = mid;
  }
  const double theta_near = lo;
  constexpr int K = 300;  // samples to the nearest point, then as many back
  ModeTrackingOptions opt;
  opt.ambiguity_distance = 0.05;
  ModeTracker<double, 4> tracker(opt);
  tracker.reset(s.p);
  FourJoints<double> q = s.q;
  FourBranchFdpResult<double> r;
  int ambiguous = 0, tracked = 0;
  double closest = 1e9;
  for (int k = 1; k <= 2 * K; ++k) {
    const Vec3 p01 = p01_at(theta_near * (1 - std::cos(kPi * k / K)) / 2);
    for (int c = 0; c < 2; ++c) {
      StaticVector<Vector3<double>, 8> sol;
      branch_inverse(fd.views[c], fd.data[c], 0, p01, sol, false);
      ASSERT_FALSE(sol.empty()) << "sample " << k;
      int best = 0;
      for (int m = 1; m < int(sol.size()); ++m)
        if ((sol[m] - q[c]).norm() < (sol[best] - q[c]).norm()) best = m;
      q[c] = sol[best];
    }
    const std::array<Vec3, 4> truth{p01, p01, s.p[2], s.p[3]};
    ASSERT_LT(distance4(branch_ends(s.model, fd, q), truth), 1e-9) << "sample " << k;
    fdp_four(s.model, fd, q, sensed, r);
    ASSERT_EQ(r.status, FdpStatus::ok) << "sample " << k;
    const ModeTrack t = tracker.update(r.solutions);
    ASSERT_GE(t.index, 0) << "sample " << k;
    EXPECT_LT(distance4(r.solutions[t.index].points, truth), 1e-8) << "sample " << k << ": left the true mode";
    double nearest = 1e9;  // the nearest other mode to the truth
    for (const FourBranchSolution<double>& m : r.solutions) {
      const double d = distance4(m.points, truth);
      if (d > 1e-6) nearest = std::min(nearest, d);
    }
    closest = std::min(closest, nearest);
    if (nearest <= opt.ambiguity_distance) {
      EXPECT_EQ(t.verdict, ModeVerdict::ambiguous) << "sample " << k << ": a mode " << nearest << " away";
      ++ambiguous;
    } else if (nearest > 3 * opt.ambiguity_distance) {
      EXPECT_EQ(t.verdict, ModeVerdict::tracked) << "sample " << k;
      tracked += t.verdict == ModeVerdict::tracked;
    }
  }
  EXPECT_NEAR(closest, 0.02, 1e-6);  // the mirror partner at the nearest point
  EXPECT_GT(ambiguous, 10);
  EXPECT_GT(tracked, K);
  std::printf("eight-mode 3-4 design: %d of %d samples ambiguous, %d tracked far from other modes\n", ambiguous, 2 * K,
              tracked);

  // Real-time safe with fdp_four: no allocation in the solve-and-track cycle.
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 5; ++k) {
                fdp_four(s.model, fd, s.q, sensed, r);
                tracker.update(r.solutions);
              }
            }),
            0);
}

}  // namespace
}  // namespace parakin
