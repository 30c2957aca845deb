// SPDX-License-Identifier: BSD-3-Clause
// Search for 2-2-2 designs with many real assembly modes (thesis 2.2.6, Table 2.4): the
// geometry of three_curves.hpp (three circles or lines and a platform triangle) is moved by
// a seeded random hill climb that maximises the number of real placements, helped by how
// close the eliminant's nearest complex pair is to the real axis; once a count is reached
// the same climb spreads the modes apart (largest smallest mode separation). Prints the
// best geometry as a test::CurveGeometry initialiser (test/support/curve_designs.hpp).
//
//   search_modes --kind RRR|RRP|RPP|PPP|parallel [--seed N] [--seconds S] [--target K]
//
// parallel: revolute unsensed joints with the first two circles in parallel planes (the
// footnote of 2.2.6). Not a test: the designs it finds are kept as fixtures and tested in
// test/unit/test_fdp_modes.cpp.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "parakin/geometry/three_curves.hpp"
#include "parakin/sim/random.hpp"
#include "support/curve_designs.hpp"

using namespace parakin;
using test::CurveGeometry;
using test::CurveSpec;

namespace {

struct Score {
  int modes = 0;          // distinct real placements
  int crossings = 0;      // sign changes of the eliminant over the circle of u_0
  double near = 0;        // 0..1: how close a non-crossing extremum of it comes to zero
  double separation = 0;  // smallest distance between two placements (largest of the 3 points)
  double value() const { return 4.0 * modes + 0.5 * crossings + near; }
};

bool valid(const CurveGeometry& g) {
  const Vector3<double>& d = g.edge;
  const double m = 0.25;
  if (d.minCoeff() < 0.8 || d.maxCoeff() > 6) return false;
  if (d[0] + d[1] < d[2] + m || d[0] + d[2] < d[1] + m || d[1] + d[2] < d[0] + m) return false;
  for (const CurveSpec& c : g.curves) {
    if (c.revolute && (c.radius < 0.4 || c.radius > 5)) return false;
    if (c.point.norm() > 6) return false;
    if (std::abs(c.axis.normalized().z()) > 0.995) return false;  // base_on_line needs a non-vertical axis
  }
  return true;
}

Score evaluate(const CurveGeometry& g) {
  Score s;
  const std::array<Curve<double>, 3> c{test::curve_of(g.curves[0]), test::curve_of(g.curves[1]),
                                       test::curve_of(g.curves[2])};
  ThreeCurvesResult<double> out;
  three_curves<double>(c, g.edge, 1.0, out);
  std::vector<std::array<Vector3<double>, 3>> found;
  s.separation = 1e9;
  for (const auto& cand : out.candidates) {
    if (!(cand.residual < 1e-9)) continue;
    double closest = 1e9;
    for (const auto& f : found) {
      double d = 0;
      for (int i = 0; i < 3; ++i) d = std::max(d, (f[i] - cand.x[i]).norm());
      closest = std::min(closest, d);
    }
    if (closest < 1e-6) continue;
    s.separation = std::min(s.separation, closest);
    found.push_back(cand.x);
  }
  s.modes = int(found.size());
  if (s.modes < 2) s.separation = 0;

  // The eliminant on a dense circle of u_0 (the same construction as three_curves).
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const CurveSpec& cs : g.curves) o += cs.point / 3.0;
  double reach = g.edge.maxCoeff();
  for (const CurveSpec& cs : g.curves)
    if (cs.revolute) reach = std::max(reach, (cs.point - o).norm() + cs.radius);
  detail::QuadraticCurve<double> q[3];
  for (int i = 0; i < 3; ++i) q[i] = detail::quadratic_curve(c[i], o, 1.0, reach);
  const auto F01 = detail::distance_condition(q[0], q[1], g.edge[2] * g.edge[2]);
  const auto F02 = detail::distance_condition(q[0], q[2], g.edge[1] * g.edge[1]);
  const auto F12 = detail::distance_condition(q[1], q[2], g.edge[0] * g.edge[0]);
  constexpr int N = 720;
  std::array<double, N> T;
  double biggest = 0;
  for (int m = 0; m < N; ++m) {
    const double half = 3.14159265358979323846 * m / N;
    T[m] = detail::eliminant(F01, F02, F12, std::sin(half), std::cos(half));
    biggest = std::max(biggest, std::abs(T[m]));
  }
  if (!(biggest > 0)) return s;
  for (int m = 0; m < N; ++m) {
    const double a = T[m], b = T[(m + 1) % N], prev = T[(m + N - 1) % N];
    if ((a < 0) != (b < 0)) ++s.crossings;
    // A local extremum of |T| that stays on one side: a complex pair near the real axis.
    if ((prev < 0) == (a < 0) && (a < 0) == (b < 0) && std::abs(a) < std::abs(prev) && std::abs(a) < std::abs(b)) {
      double window = 0;
      for (int k = -40; k <= 40; ++k) window = std::max(window, std::abs(T[(m + k + N) % N]));
      s.near = std::max(s.near, 1 - std::abs(a) / window);
    }
  }
  return s;
}

Vector3<double> random_unit(sim::Random& r) {
  Vector3<double> v(r.normal(), r.normal(), r.normal());
  return v.normalized();
}

CurveGeometry random_geometry(const std::string& kind, sim::Random& r) {
  for (;;) {
    CurveGeometry g;
    for (int i = 0; i < 3; ++i) {
      CurveSpec& c = g.curves[i];
      c.revolute = kind == "parallel" ? true : kind[i] == 'R';
      c.point = Vector3<double>(r.uniform(-2, 2), r.uniform(-2, 2), r.uniform(-2, 2));
      c.axis = random_unit(r);
      c.radius = r.uniform(0.6, 3);
    }
    if (kind == "parallel") g.curves[1].axis = g.curves[0].axis;
    g.edge = Vector3<double>(r.uniform(1, 4), r.uniform(1, 4), r.uniform(1, 4));
    if (valid(g)) return g;
  }
}

CurveGeometry perturbed(const CurveGeometry& g, const std::string& kind, double step, sim::Random& r) {
  CurveGeometry p = g;
  for (int i = 0; i < 3; ++i) {
    CurveSpec& c = p.curves[i];
    c.point += step * Vector3<double>(r.normal(), r.normal(), r.normal());
    c.axis = (c.axis + step * Vector3<double>(r.normal(), r.normal(), r.normal())).normalized();
    c.radius += step * r.normal();
  }
  if (kind == "parallel") p.curves[1].axis = p.curves[0].axis;
  p.edge += step * Vector3<double>(r.normal(), r.normal(), r.normal());
  return p;
}

void print(const CurveGeometry& g, const Score& s, const char* label) {
  std::printf("// %s: %d modes, smallest separation %.4g, %d eliminant sign changes\n", label, s.modes, s.separation,
              s.crossings);
  std::printf("{{{");
  for (int i = 0; i < 3; ++i) {
    const CurveSpec& c = g.curves[i];
    const Vector3<double> n = c.axis.normalized();
    std::printf("%s{%s, {%.17g, %.17g, %.17g}, {%.17g, %.17g, %.17g}, %.17g}", i ? ",\n   " : "",
                c.revolute ? "true" : "false", c.point.x(), c.point.y(), c.point.z(), n.x(), n.y(), n.z(), c.radius);
  }
  std::printf("}},\n  {%.17g, %.17g, %.17g}}\n", g.edge[0], g.edge[1], g.edge[2]);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string kind = "RRR";
  unsigned long seed = 1;
  double seconds = 60;
  int target = 16;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--kind"))
      kind = argv[a + 1];
    else if (!std::strcmp(argv[a], "--seed"))
      seed = std::strtoul(argv[a + 1], nullptr, 10);
    else if (!std::strcmp(argv[a], "--seconds"))
      seconds = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--target"))
      target = std::atoi(argv[a + 1]);
    else {
      std::fprintf(stderr, "search_modes: unknown option %s\n", argv[a]);
      return 2;
    }
  }
  if (kind != "parallel" && (kind.size() != 3 || kind.find_first_not_of("RP") != std::string::npos)) {
    std::fprintf(stderr, "search_modes: --kind must be three of R/P or 'parallel', not '%s'\n", kind.c_str());
    return 2;
  }
  sim::Random r(seed);
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  CurveGeometry best;
  Score best_score;
  long evaluations = 0;
  int restarts = 0;
  while (elapsed() < seconds && best_score.modes < target) {
    ++restarts;
    CurveGeometry g = random_geometry(kind, r);
    Score s = evaluate(g);
    double step = 0.2;
    int stale = 0;
    while (stale < 4000 && step > 1e-6 && elapsed() < seconds) {
      const CurveGeometry p = perturbed(g, kind, step, r);
      if (!valid(p)) {
        ++stale;
        continue;
      }
      const Score ps = evaluate(p);
      ++evaluations;
      if (ps.value() >= s.value()) {
        stale = ps.value() > s.value() + 1e-9 ? 0 : stale + 1;
        g = p;
        s = ps;
        step = std::min(0.5, step * 1.2);
      } else {
        ++stale;
        step *= 0.98;
      }
      if (s.modes > best_score.modes) {
        best = g;
        best_score = s;
        std::fprintf(stderr, "%.0fs restart %d: %d modes (%ld evaluations)\n", elapsed(), restarts, s.modes,
                     evaluations);
      }
    }
  }
  // Spread the modes apart, keeping their count.
  CurveGeometry g = best;
  Score s = best_score;
  double step = 0.02;
  for (int it = 0; it < 20000 && step > 1e-7; ++it) {
    const CurveGeometry p = perturbed(g, kind, step, r);
    if (!valid(p)) continue;
    const Score ps = evaluate(p);
    if (ps.modes == best_score.modes && ps.separation > s.separation) {
      g = p;
      s = ps;
      step *= 1.2;
    } else {
      step *= 0.995;
    }
  }
  print(g, s, kind.c_str());
  std::fprintf(stderr, "%ld evaluations, %d restarts, %.0f s\n", evaluations, restarts, elapsed());
  return 0;
}
