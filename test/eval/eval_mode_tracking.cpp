// SPDX-License-Identifier: BSD-3-Clause
// How often does warm-started Newton land in the wrong assembly mode near an uncertainty
// configuration, against the closed form with continuity tracking? The RSI
// nominal model with the original device's 2-2-2 sensing (joint 2 of each branch unsensed,
// thesis 2.5). Uncertainty configurations: poses where the edge Jacobian with respect to
// the unsensed joints is singular (two assembly modes meet), found by Newton on its
// determinant from random reachable poses. Trajectories through each, sampled at several
// step sizes:
//   crossing - a line through it (transversal to the singular surface: the sensor
//              readings fold back and the true mode passes through its partner)
//   near     - a parabola that comes within `pass` of the surface and turns back (no
//              crossing: the partner mode approaches and leaves)
// The true joints follow the pose continuously (branch_inverse nearest the previous).
// Each method starts on the truth and runs along the trajectory:
//   newton      - newton_fdp warm-started from its own previous solution
//   cf-previous - fdp() + track_mode with the previous chosen pose as the reference
//   cf-extrap   - fdp() + track_mode with the constant-velocity extrapolation 2 p_k - p_k-1
// A sample is a wrong mode when the method's pose is not the truth; silent when the method
// gave no sign (Newton converged; track_mode said `tracked`). Rates are per trajectory
// (ever wrong, ever silently wrong) and per sample. Writes a Markdown table to stdout.
//
//   eval_mode_tracking [--configurations N] [--trajectories M] [--seed K] [--check]
//
// --check: exit 1 unless the closed form with the default tracker (extrapolated) was never
// silently wrong and Newton was wrong on some crossing trajectory (ctest runs a small one).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <Eigen/LU>

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/random.hpp"
#include "parakin/sim/workspace.hpp"

using namespace parakin;

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Points = std::array<Vector3<double>, 3>;

struct Setup {
  Model<double> model = rsi_nominal_model();
  Data<double> data{model};
  Sensed sensed{{{true, false, true}, {true, false, true}, {true, false, true}}};
  Pose<double> rest = sim::rsi_rest_pose();
};

/// Pose coordinates: position offset (model unit) and rpy offset (rad) from the rest pose.
Pose<double> pose_at(const Setup& s, const Vec6& x) {
  Pose<double> T;
  T.p = s.rest.p + x.head<3>();
  T.R = rotation_from_rpy(Vector3<double>(rpy_from_rotation(s.rest.R) + x.tail<3>()));
  return T;
}

bool joints_near(const Setup& s, const Vec6& x, Joints<double>& q, const Joints<double>* near) {
  return sim::joints_at_pose(s.model, s.data, pose_at(s, x), q, near);
}

double singularity(const Setup& s, const Joints<double>& q) {
  Vector3<double> e;
  Matrix3<double> J;
  edge_errors(s.model, s.data, s.sensed, q, e, J);
  return J.determinant();
}

struct Uncertainty {
  Vec6 x;
  Joints<double> q;
  Vec6 normal;  // of the singular surface in pose coordinates
};

/// Newton on det(J_e_u)(x) from a random reachable pose; false if it leaves the workspace.
bool find_uncertainty(const Setup& s, sim::Random& rng, Uncertainty& u) {
  Vec6 x;
  for (int k = 0; k < 3; ++k) x[k] = rng.uniform(-1.2, 1.2), x[3 + k] = rng.uniform(-0.5, 0.5);
  Joints<double> q;
  if (!joints_near(s, x, q, nullptr)) return false;
  const double h = 1e-6;
  for (int it = 0; it < 30; ++it) {
    const double f = singularity(s, q);
    Vec6 g;
    for (int k = 0; k < 6; ++k) {
      Vec6 xk = x;
      xk[k] += h;
      Joints<double> qk;
      if (!joints_near(s, xk, qk, &q)) return false;
      g[k] = (singularity(s, qk) - f) / h;
    }
    if (!(g.norm() > 0)) return false;
    u.normal = g.normalized();
    if (std::abs(f) < 1e-12 * g.norm()) break;
    Vec6 step = -f / g.squaredNorm() * g;
    if (step.norm() > 0.2) step *= 0.2 / step.norm();
    x += step;
    Joints<double> qn;
    if (!joints_near(s, x, qn, &q)) return false;
    q = qn;
  }
  if (!(std::abs(singularity(s, q)) < 1e-8)) return false;
  u.x = x;
  u.q = q;
  return true;
}

Vec6 random_unit(sim::Random& rng) {
  Vec6 v;
  for (int k = 0; k < 6; ++k) v[k] = rng.normal();
  return v.normalized();
}

struct Sample {
  Joints<double> q;
  Points p;
};

/// The truth along x(t), t in [-half_length, half_length] at `step`; false if unreachable.
template <class Path>
bool truth_along(const Setup& s, const Uncertainty& u, const Path& path, double half_length, double step,
                 std::vector<Sample>& out) {
  out.clear();
  // Walk from the uncertainty configuration to the start, then along the path.
  Joints<double> q = u.q;
  const int n_back = int(std::ceil(half_length / 0.002));
  for (int k = 1; k <= n_back; ++k) {
    Joints<double> qn;
    if (!joints_near(s, path(-half_length * k / n_back), qn, &q)) return false;
    q = qn;
  }
  const int n = int(std::lround(2 * half_length / step));
  for (int k = 0; k <= n; ++k) {
    Joints<double> qn;
    if (!joints_near(s, path(-half_length + k * step), qn, &q)) return false;
    // Joint continuity within one step (no jump to another branch inverse).
    for (int i = 0; i < 3; ++i)
      if ((qn[i] - q[i]).norm() > 0.2) return false;
    q = qn;
    Sample smp;
    smp.q = q;
    for (int i = 0; i < 3; ++i) smp.p[i] = branch_end(s.model, s.data, i, q[i]);
    out.push_back(smp);
  }
  return true;
}

struct Tally {
  int trajectories = 0;
  long samples = 0;
  int wrong_traj[3] = {0, 0, 0}, silent_traj[3] = {0, 0, 0};
  long wrong[3] = {0, 0, 0}, silent[3] = {0, 0, 0}, failed[3] = {0, 0, 0}, flagged[3] = {0, 0, 0};
  double motion = 0;  // largest branch-end motion per step
};

/// Runs the three methods along one trajectory.
void run(const Setup& s, const std::vector<Sample>& truth, double ambiguity, Tally& t) {
  const double same = 1e-6 * s.data.length_scale;
  ++t.trajectories;
  t.samples += long(truth.size()) - 1;
  bool ever_wrong[3] = {false, false, false}, ever_silent[3] = {false, false, false};
  // Newton.
  {
    Joints<double> previous = truth[0].q;
    for (std::size_t k = 1; k < truth.size(); ++k) {
      Joints<double> q = previous;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (s.sensed[i][j]) q[i][j] = truth[k].q[i][j];
      FdpSolution<double> sol;
      if (!newton_fdp(s.model, s.data, q, s.sensed, sol)) {
        ++t.failed[0];
        continue;
      }
      previous = sol.joints;
      if (point_set_distance(sol.points, truth[k].p) > same) {
        ++t.wrong[0];
        ++t.silent[0];
        ever_wrong[0] = ever_silent[0] = true;
      }
    }
  }
  // Closed form with tracking: m = 1 previous pose, m = 2 extrapolated.
  FdpResult<double> r;
  for (int m = 1; m <= 2; ++m) {
    ModeTrackingOptions opt;
    opt.ambiguity_distance = ambiguity;
    opt.extrapolate = m == 2;
    ModeTracker<double, 3> tracker(opt);
    tracker.reset(truth[0].p);
    for (std::size_t k = 1; k < truth.size(); ++k) {
      fdp(s.model, s.data, truth[k].q, s.sensed, r);
      const ModeTrack tr = tracker.update(r.solutions);
      if (tr.index < 0) {
        ++t.failed[m];
        continue;
      }
      const Points& chosen = tracker.points();
      if (tr.verdict != ModeVerdict::tracked) ++t.flagged[m];
      if (point_set_distance(chosen, truth[k].p) > same) {
        ++t.wrong[m];
        ever_wrong[m] = true;
        if (tr.verdict == ModeVerdict::tracked) {
          ++t.silent[m];
          ever_silent[m] = true;
        }
      }
    }
  }
  for (int m = 0; m < 3; ++m) {
    t.wrong_traj[m] += ever_wrong[m];
    t.silent_traj[m] += ever_silent[m];
  }
}

}  // namespace

int main(int argc, char** argv) {
  int configurations = 20, per_configuration = 10;
  unsigned long seed = 7;
  bool check = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--check")) {
      check = true;
    } else if (a + 1 < argc && !std::strcmp(argv[a], "--configurations")) {
      configurations = std::atoi(argv[++a]);
    } else if (a + 1 < argc && !std::strcmp(argv[a], "--trajectories")) {
      per_configuration = std::atoi(argv[++a]);
    } else if (a + 1 < argc && !std::strcmp(argv[a], "--seed")) {
      seed = std::strtoul(argv[++a], nullptr, 10);
    } else {
      std::fprintf(stderr, "eval_mode_tracking: unknown option %s\n", argv[a]);
      return 2;
    }
  }
  const Setup s;
  sim::Random rng(seed);
  std::vector<Uncertainty> found;
  for (int tries = 0; int(found.size()) < configurations && tries < 200 * configurations; ++tries) {
    Uncertainty u;
    if (find_uncertainty(s, rng, u)) found.push_back(u);
  }
  const double steps[] = {0.001, 0.004, 0.016};
  const double passes[] = {0.0, 0.002, 0.01, 0.04};  // 0: crossing
  const double half_length = 0.15;
  std::printf(
      "RSI nominal model, 2-2-2 sensing (joint 2 unsensed), %d uncertainty configurations, "
      "%d trajectories each per row; ambiguity distance 2.5 x the largest branch-end motion per step.\n\n",
      int(found.size()), per_configuration);
  std::printf(
      "| trajectory | step (in, rad) | trajectories | samples | ambiguity (in) | Newton wrong / silent (traj) | "
      "Newton wrong samples | CF+previous wrong / silent (traj) | CF+previous flagged samples | "
      "CF+extrapolated wrong / silent (traj) | CF+extrapolated flagged samples |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  int newton_wrong_crossing = 0;
  for (double pass : passes) {
    for (double step : steps) {
      // Trajectories first (to set the ambiguity distance from their motion), then methods.
      std::vector<std::vector<Sample>> paths;
      sim::Random prng(seed * 1000 + std::uint64_t(step * 1e6) + std::uint64_t(pass * 1e4));
      for (const Uncertainty& u : found) {
        for (int n = 0; n < per_configuration; ++n) {
          std::vector<Sample> truth;
          bool ok_path = false;
          for (int attempt = 0; attempt < 5 && !ok_path; ++attempt) {
            if (pass == 0) {
              Vec6 v = random_unit(prng);
              if (std::abs(v.dot(u.normal)) < 0.3) v = (v + 0.5 * u.normal).normalized();
              ok_path = truth_along(
                  s, u, [&](double t) { return Vec6(u.x + t * v); }, half_length, step, truth);
            } else {
              Vec6 v = random_unit(prng);
              v = (v - v.dot(u.normal) * u.normal).normalized();
              const double side = prng.uniform() < 0.5 ? -1 : 1;
              ok_path = truth_along(
                  s, u, [&](double t) { return Vec6(u.x + t * v + side * (pass + 2 * t * t) * u.normal); }, half_length,
                  step, truth);
            }
          }
          if (ok_path) paths.push_back(truth);
        }
      }
      Tally t;
      for (const auto& p : paths)
        for (std::size_t k = 1; k < p.size(); ++k)
          t.motion = std::max(t.motion, point_set_distance(p[k].p, p[k - 1].p));
      const double ambiguity = 2.5 * t.motion;
      for (const auto& p : paths) run(s, p, ambiguity, t);
      const auto pct = [](double a, double b) { return b > 0 ? 100.0 * a / b : 0.0; };
      char kind[32];
      std::snprintf(kind, sizeof kind, pass == 0 ? "crossing" : "near (%.3f)", pass);
      std::printf("| %s | %.3f | %d | %ld | %.4f |", kind, step, t.trajectories, t.samples, ambiguity);
      for (int m = 0; m < 3; ++m) {
        std::printf(" %.1f%% / %.1f%% | %.2f%%", pct(t.wrong_traj[m], t.trajectories),
                    pct(t.silent_traj[m], t.trajectories), pct(m == 0 ? t.wrong[m] : t.flagged[m], t.samples));
        std::printf(m == 0 && t.failed[0] ? " (%ld failed) |" : " |", t.failed[0]);
      }
      std::printf("\n");
      std::fflush(stdout);
      ok = ok && t.silent_traj[2] == 0;
      if (pass == 0) newton_wrong_crossing += t.wrong_traj[0];
    }
  }
  if (check && !(ok && newton_wrong_crossing > 0)) {
    std::fprintf(stderr, "eval_mode_tracking: check failed (tracking silently wrong, or Newton never wrong)\n");
    return 1;
  }
  return 0;
}
