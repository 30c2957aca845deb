#pragma once
/// An empirical Table 3.1: for an actuation layout, which line-dependency cases occur in the
/// workspace of a model. For each set S of the layout's lines whose dependency could take
/// the system below order six (|S| - rank(S) >= n - 5 is not excluded by the bound that
/// lines through one or two branch ends impose), the singular values of S that must vanish
/// are driven to zero by Nelder-Mead over the platform pose from random reachable starts
/// (random working modes; each branch keeps the inverse solution nearest its start). Where
/// they reach zero, the configuration is classified (cases.hpp). A case not found may still
/// exist (the search is local); a case found is exhibited by the configuration returned.
/// Not real-time code: it allocates.

#include <algorithm>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "parakin/kinematics/inverse.hpp"
#include "parakin/screw/cases.hpp"
#include "parakin/sim/random.hpp"

namespace parakin {

struct SurveyOptions {
  int starts = 6;                ///< random starting poses per line set
  int evaluations = 1500;        ///< Nelder-Mead budget per start
  double reached = 1e-8;         ///< vanishing singular values below this: dependency reached
  double tolerance = 1e-6;       ///< rank and classification tolerance at the end
  /// A finding counts only if classifying with `margin` as the tolerance names the same
  /// cases: a set only nearly dependent (the search approaching it without reaching it) or
  /// a pitch only nearly zero would change the name.
  double margin = 1e-3;
  Vector3<double> centre{0, 0, 0};       ///< sampled positions: centre +- half (model unit)
  Vector3<double> half{3, 3, 4};
  std::uint64_t seed = 1;
};

/// A case found, with the configuration that shows it.
struct SurveyFinding {
  LineCase kind = LineCase::c5b;
  Pose<double> T_0P;
  Joints<double> q{};
  double smallest = 0;  ///< the vanishing singular values reached (RMS)
};

struct SurveyResult {
  std::vector<SurveyFinding> findings;  ///< one per case found (the first configuration)
  double min_index = 1;                 ///< smallest index seen over the whole search
  int ambiguous = 0;  ///< dependencies reached whose name depends on the tolerance
  int sets = 0, minimisations = 0;  ///< searches (line set, target) and local minimisations
};

namespace detail {

/// Lower bound on the rank of lines drawn c[i] from the bundle at branch end i: lines of one
/// bundle are independent, two bundles share at most the line p_i p_j.
inline int rank_bound(const std::array<int, 3>& c) {
  int b = std::max({c[0], c[1], c[2]});
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (c[i] && c[j]) b = std::max(b, c[i] + c[j] - 1);
  return b;
}

/// Minimises f over R^6 from x0 (Nelder-Mead, restarted from the best vertex with a smaller
/// simplex when it stalls). Returns the best value; x0 receives the minimiser.
inline double nelder_mead(const std::function<double(const Eigen::Matrix<double, 6, 1>&)>& f,
                          Eigen::Matrix<double, 6, 1>& x0, double step, int budget, double stop) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  std::array<Vec6, 7> x;
  std::array<double, 7> y;
  int used = 0;
  double best = f(x0);
  ++used;
  for (int restart = 0; used < budget && best > stop; ++restart, step *= 0.3) {
    x[0] = x0;
    y[0] = best;
    for (int k = 0; k < 6; ++k) {
      x[k + 1] = x0;
      x[k + 1][k] += step;
      y[k + 1] = f(x[k + 1]);
      ++used;
    }
    for (int it = 0; it < 400 && used < budget; ++it) {
      std::array<int, 7> o{0, 1, 2, 3, 4, 5, 6};
      std::sort(o.begin(), o.end(), [&](int a, int b) { return y[a] < y[b]; });
      if (y[o[0]] < stop || y[o[6]] - y[o[0]] < 1e-3 * y[o[0]]) break;
      Vec6 c = Vec6::Zero();
      for (int k = 0; k < 6; ++k) c += x[o[k]] / 6.0;
      const int w = o[6];
      const Vec6 r = c + (c - x[w]);
      const double fr = f(r);
      ++used;
      if (fr < y[o[0]]) {
        const Vec6 e = c + 2.0 * (c - x[w]);
        const double fe = f(e);
        ++used;
        if (fe < fr) x[w] = e, y[w] = fe; else x[w] = r, y[w] = fr;
      } else if (fr < y[o[5]]) {
        x[w] = r, y[w] = fr;
      } else {
        const Vec6 k = c + 0.5 * (x[w] - c);
        const double fk = f(k);
        ++used;
        if (fk < y[w]) {
          x[w] = k, y[w] = fk;
        } else {
          for (int v = 1; v < 7; ++v) {
            x[o[v]] = x[o[0]] + 0.5 * (x[o[v]] - x[o[0]]);
            y[o[v]] = f(x[o[v]]);
            ++used;
          }
        }
      }
    }
    for (int k = 0; k < 7; ++k)
      if (y[k] < best) best = y[k], x0 = x[k];
  }
  return best;
}

}  // namespace detail

/// The survey of one layout (see the file comment).
inline SurveyResult survey_layout(const Model<double>& model, const Data<double>& data, const Actuated& actuated,
                                  const SurveyOptions& opt = {}) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  SurveyResult out;
  sim::Random rng(opt.seed);
  std::array<int, 3> n_i{};
  int n = 0;
  for (int i = 0; i < 3; ++i) n += n_i[i] = sensed_count(actuated, i);
  const int need = n - 5;
  // Candidate line sets: masks over the n lines (branch-major, as wrench_system orders them).
  std::vector<unsigned> sets;
  for (unsigned mask = 1; mask < (1u << n); ++mask) {
    std::array<int, 3> c{};
    for (int l = 0, i = 0, seen = 0; l < n; ++l) {
      while (seen == n_i[i]) ++i, seen = 0;
      c[i] += (mask >> l) & 1u;
      ++seen;
    }
    const int size = detail::popcount(mask);
    if (size - detail::rank_bound(c) >= need) sets.push_back(mask);
  }
  
  auto at = [&](const Pose<double>& start, const Vec6& x) {
    Pose<double> T;
    T.R = rotation_from_rpy(Vector3<double>(x.tail<3>())) * start.R;
    T.p = start.p + x.head<3>();
    return T;
  };
  auto joints = [&](const Pose<double>& T, const Joints<double>& near, Joints<double>& q) {
    for (int i = 0; i < 3; ++i) {
      StaticVector<Vector3<double>, 8> s;
      branch_inverse(model, data, i, Vector3<double>(T * model.branches[i].attachment_P), s, true);
      if (s.empty()) return false;
      int best = 0;
      for (int k = 1; k < int(s.size()); ++k)
        if ((s[k] - near[i]).squaredNorm() < (s[best] - near[i]).squaredNorm()) best = k;
      q[i] = s[best];
    }
    return true;
  };
  // RMS of the singular values of set `mask` that must vanish (1e3 if unreachable), plus
  // for a targeted search the distance to the target variety: concurrency (3c), coplanarity
  // (3d), a zero-pitch reciprocal 2-system (4d) or one zero-pitch direction of it (4c), a
  // zero-pitch reciprocal screw (5b).
  WrenchSystem<double> ws;
  detail::LineSet lines;
  auto objective = [&](unsigned mask, LineCase target, const Joints<double>& q) {
    wrench_system(model, data, q, actuated, ws, 1e-9);
    if (ws.count != n) return 1e3;
    detail::fill_line_set(ws, lines);
    const int size = detail::popcount(mask);
    const int vanish = size <= 6 ? need : n + 1 - size;
    const Eigen::JacobiSVD<detail::Lines9> svd(detail::columns(lines, mask), Eigen::ComputeFullU);
    double s = 0;
    for (int k = std::min(size, 6) - vanish; k < std::min(size, 6); ++k) s += square(svd.singularValues()[k]);
    s = std::sqrt(s / vanish);
    const Eigen::Matrix<double, 6, 6> U = svd.matrixU();
    switch (target) {
      case LineCase::c3c: return detail::concurrency_residual(lines, mask);
      case LineCase::c3d: return detail::coplanarity_residual(lines, mask);
      case LineCase::c4c:
      case LineCase::c4d: {
        const Eigen::Matrix2d Q = detail::pitch_matrix(U.col(4), U.col(5));
        return s + (target == LineCase::c4d ? Q.norm() : std::abs(Q.determinant()));
      }
      case LineCase::c5b: return s + std::abs(detail::pitch_form(U.col(5), U.col(5)));
      default: return s;
    }
  };

  struct Search {
    unsigned mask;
    LineCase target;  ///< c1: no target, only the rank
  };
  std::vector<Search> searches;
  for (unsigned mask : sets) {
    searches.push_back({mask, LineCase::c1});
    const int rho = detail::popcount(mask) - need;
    if (rho == 3) searches.push_back({mask, LineCase::c3c}), searches.push_back({mask, LineCase::c3d});
    if (rho == 4 && detail::popcount(mask) <= 6) searches.push_back({mask, LineCase::c4c}), searches.push_back({mask, LineCase::c4d});
    if (rho == 5 || detail::popcount(mask) > 6) searches.push_back({mask, LineCase::c5b});
  }
  for (const Search& search : searches) {
    for (int start = 0; start < opt.starts; ++start) {
      Pose<double> T0;
      Joints<double> q0{};
      bool ok = false;
      for (int tries = 0; tries < 1000 && !ok; ++tries) {
        Eigen::Quaterniond r(rng.normal(), rng.normal(), rng.normal(), rng.normal());
        T0.R = r.normalized().toRotationMatrix();
        for (int k = 0; k < 3; ++k) T0.p[k] = opt.centre[k] + rng.uniform(-opt.half[k], opt.half[k]);
        ok = true;
        for (int i = 0; i < 3 && ok; ++i) {
          StaticVector<Vector3<double>, 8> s;
          branch_inverse(model, data, i, Vector3<double>(T0 * model.branches[i].attachment_P), s, true);
          ok = !s.empty();
          if (ok) q0[i] = s[std::min<std::size_t>(s.size() - 1, std::size_t(rng.uniform() * double(s.size())))];
        }
      }
      if (!ok) continue;
      ++out.minimisations;
      Vec6 x = Vec6::Zero();
      Joints<double> q = q0;
      const auto f = [&](const Vec6& y) {
        Joints<double> qy;
        if (!joints(at(T0, y), q0, qy)) return 1e3;
        return objective(search.mask, search.target, qy);
      };
      const double best = detail::nelder_mead(f, x, 0.3, opt.evaluations, opt.reached * 0.1);
      const Pose<double> T = at(T0, x);
      if (!joints(T, q0, q)) continue;
      wrench_system(model, data, q, actuated, ws, 1e-9);
      WrenchAnalysis<double> a;
      analyse(ws, a, opt.tolerance);
      out.min_index = std::min(out.min_index, a.index);
      if (best > opt.reached) continue;
      StaticVector<CaseReport, 16> cases, coarse;
      classify_uncertainty(ws, cases, opt.tolerance);
      classify_uncertainty(ws, coarse, opt.margin);
      bool same = cases.size() == coarse.size();
      for (std::size_t k = 0; same && k < cases.size(); ++k) same = cases[k].kind == coarse[k].kind;
      if (!same) {
        ++out.ambiguous;
        continue;
      }
      for (const CaseReport& c : cases) {
        bool known = false;
        for (const SurveyFinding& s : out.findings) known = known || s.kind == c.kind;
        if (!known) out.findings.push_back({c.kind, T, q, best});
      }
    }
  }
  out.sets = int(searches.size());
  return out;
}

}  // namespace parakin
