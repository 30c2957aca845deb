// SPDX-License-Identifier: BSD-3-Clause
// The Table 3.1 survey (include/parakin/screw/survey.hpp): Nelder-Mead over the platform
// pose towards each line-dependency case, compiled once.
#include "parakin/screw/survey.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <functional>

#include "parakin/kinematics/inverse.hpp"
#include "parakin/sim/random.hpp"
#include "screw/line_geometry.hpp"

namespace parakin::detail {
namespace {

/// The branches of a mechanism as the survey sees them: branch i is branch slot[i] of
/// model[i]; branches with equal point[i] share their end (the concurrent pair of the 3-4 form).
template <int B>
struct SurveyMechanism {
  std::array<const Model<double>*, std::size_t(B)> model{};
  std::array<const Data<double>*, std::size_t(B)> data{};
  std::array<int, std::size_t(B)> slot{}, point{};
  std::array<std::array<bool, 3>, std::size_t(B)> actuated{};
};

/// Lower bound on the rank of lines drawn c[i] from branch i: the lines of one branch are
/// independent, two bundles at different points share at most the line between them.
template <int B>
int rank_bound(const std::array<int, std::size_t(B)>& c, const std::array<int, std::size_t(B)>& point) {
  int b = *std::max_element(c.begin(), c.end());
  for (int i = 0; i < B; ++i)
    for (int j = i + 1; j < B; ++j)
      if (c[i] && c[j] && point[i] != point[j]) b = std::max(b, c[i] + c[j] - 1);
  return b;
}

/// The case names of a found configuration; false if they depend on the tolerance.
template <int B>
bool stable_names(const WrenchSystem<double, B>& ws, bool thesis, const SurveyOptions& opt,
                  StaticVector<CaseReport, 16>& cases) {
  StaticVector<CaseReport, 16> coarse;
  (thesis ? classify_thesis<double, B> : classify_uncertainty<double, B>)(ws, cases, opt.tolerance);
  (thesis ? classify_thesis<double, B> : classify_uncertainty<double, B>)(ws, coarse, opt.margin);
  bool same = cases.size() == coarse.size();
  for (std::size_t k = 0; same && k < cases.size(); ++k) same = cases[k].kind == coarse[k].kind;
  return same;
}

/// Minimises f over R^6 from x0 (Nelder-Mead, restarted from the best vertex with a smaller
/// simplex when it stalls). Returns the best value; x0 receives the minimiser.
double nelder_mead(const std::function<double(const Eigen::Matrix<double, 6, 1>&)>& f, Eigen::Matrix<double, 6, 1>& x0,
                   double step, int budget, double stop) {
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
        if (fe < fr)
          x[w] = e, y[w] = fe;
        else
          x[w] = r, y[w] = fr;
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

/// The survey of one mechanism and layout (see the file comment).
template <int B>
SurveyResultOf<B> survey(const SurveyMechanism<B>& m, const SurveyOptions& opt) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Q = std::array<Vector3<double>, std::size_t(B)>;
  SurveyResultOf<B> out;
  sim::Random rng(opt.seed);
  std::array<int, std::size_t(B)> n_i{};
  int n = 0;
  for (int i = 0; i < B; ++i) n += n_i[i] = int(m.actuated[i][0]) + int(m.actuated[i][1]) + int(m.actuated[i][2]);
  const int need = n - 5;
  // Candidate line sets: masks over the n lines (branch-major, as wrench_system orders them).
  std::vector<unsigned> sets;
  for (unsigned mask = 1; mask < (1u << n); ++mask) {
    std::array<int, std::size_t(B)> c{};
    for (int l = 0, i = 0, seen = 0; l < n; ++l) {
      while (seen == n_i[i]) ++i, seen = 0;
      c[i] += (mask >> l) & 1u;
      ++seen;
    }
    const int size = popcount(mask);
    if (size - rank_bound<B>(c, m.point) >= need) sets.push_back(mask);
  }

  auto at = [&](const Pose<double>& start, const Vec6& x) {
    Pose<double> T;
    T.R = rotation_from_rpy(Vector3<double>(x.tail<3>())) * start.R;
    T.p = start.p + x.head<3>();
    return T;
  };
  auto inverse = [&](int i, const Pose<double>& T, StaticVector<Vector3<double>, 8>& s) {
    const Model<double>& model = *m.model[i];
    branch_inverse(model, *m.data[i], m.slot[i], Vector3<double>(T * model.branches[m.slot[i]].attachment_P), s, true);
  };
  auto joints = [&](const Pose<double>& T, const Q& near, Q& q) {
    for (int i = 0; i < B; ++i) {
      StaticVector<Vector3<double>, 8> s;
      inverse(i, T, s);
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
  WrenchSystem<double, B> ws;
  auto system = [&](const Q& q) {
    for (int i = 0; i < B; ++i) branch_screws(*m.model[i], *m.data[i], m.slot[i], q[i], ws.branches[i]);
    assemble(ws, m.actuated, 1e-9, true);
  };
  LineSet lines;
  auto objective = [&](unsigned mask, LineCase target, const Q& q) {
    system(q);
    if (ws.count != n) return 1e3;
    fill_line_set(ws, lines);
    const int size = popcount(mask);
    const int vanish = size <= 6 ? need : n + 1 - size;
    const Eigen::JacobiSVD<Lines> svd(columns(lines, mask), Eigen::ComputeFullU);
    double s = 0;
    for (int k = std::min(size, 6) - vanish; k < std::min(size, 6); ++k) s += square(svd.singularValues()[k]);
    s = std::sqrt(s / vanish);
    const Eigen::Matrix<double, 6, 6> U = svd.matrixU();
    switch (target) {
      case LineCase::c3c:
        return concurrency_residual(lines, mask);
      case LineCase::c3d:
        return coplanarity_residual(lines, mask);
      case LineCase::c4c:
      case LineCase::c4d: {
        const Eigen::Matrix2d P = pitch_matrix(U.col(4), U.col(5));
        return s + (target == LineCase::c4d ? P.norm() : std::abs(P.determinant()));
      }
      case LineCase::c5b:
        return s + std::abs(pitch_form(U.col(5), U.col(5)));
      default:
        return s;
    }
  };

  struct Search {
    unsigned mask;
    LineCase target;  ///< c1: no target, only the rank
  };
  std::vector<Search> searches;
  for (unsigned mask : sets) {
    searches.push_back({mask, LineCase::c1});
    const int rho = popcount(mask) - need;
    if (rho == 3) searches.push_back({mask, LineCase::c3c}), searches.push_back({mask, LineCase::c3d});
    if (rho == 4 && popcount(mask) <= 6)
      searches.push_back({mask, LineCase::c4c}), searches.push_back({mask, LineCase::c4d});
    if (rho == 5 || popcount(mask) > 6) searches.push_back({mask, LineCase::c5b});
  }
  for (const Search& search : searches) {
    for (int start = 0; start < opt.starts; ++start) {
      Pose<double> T0;
      Q q0{};
      bool ok = false;
      for (int tries = 0; tries < 1000 && !ok; ++tries) {
        Eigen::Quaterniond r(rng.normal(), rng.normal(), rng.normal(), rng.normal());
        T0.R = r.normalized().toRotationMatrix();
        for (int k = 0; k < 3; ++k) T0.p[k] = opt.centre[k] + rng.uniform(-opt.half[k], opt.half[k]);
        ok = true;
        for (int i = 0; i < B && ok; ++i) {
          StaticVector<Vector3<double>, 8> s;
          inverse(i, T0, s);
          ok = !s.empty();
          if (ok) q0[i] = s[std::min<std::size_t>(s.size() - 1, std::size_t(rng.uniform() * double(s.size())))];
        }
      }
      if (!ok) continue;
      ++out.minimisations;
      Vec6 x = Vec6::Zero();
      Q q = q0;
      const auto f = [&](const Vec6& y) {
        Q qy;
        if (!joints(at(T0, y), q0, qy)) return 1e3;
        return objective(search.mask, search.target, qy);
      };
      const double best = nelder_mead(f, x, 0.3, opt.evaluations, opt.reached * 0.1);
      const Pose<double> T = at(T0, x);
      if (!joints(T, q0, q)) continue;
      system(q);
      WrenchAnalysis<double> a;
      analyse(ws, a, opt.tolerance);
      out.min_index = std::min(out.min_index, a.index);
      if (best > opt.reached) continue;
      for (const bool thesis : {false, true}) {
        StaticVector<CaseReport, 16> cases;
        if (!stable_names(ws, thesis, opt, cases)) {
          out.ambiguous += thesis ? 0 : 1;
          continue;
        }
        std::vector<SurveyFindingOf<B>>& found = thesis ? out.thesis_findings : out.findings;
        for (const CaseReport& c : cases) {
          bool known = false;
          for (const SurveyFindingOf<B>& s : found) known = known || s.kind == c.kind;
          if (!known) found.push_back({c.kind, T, q, best});
        }
      }
    }
  }
  out.sets = int(searches.size());
  return out;
}

}  // namespace
}  // namespace parakin::detail

namespace parakin {

SurveyResult survey_layout(const Model<double>& model, const Data<double>& data, const Actuated& actuated,
                           const SurveyOptions& opt) {
  detail::SurveyMechanism<3> m;
  for (int i = 0; i < 3; ++i) m.model[i] = &model, m.data[i] = &data, m.slot[i] = m.point[i] = i;
  m.actuated = actuated;
  return detail::survey(m, opt);
}

FourBranchModel<double> concurrent_fourth_branch(const Model<double>& model, double dphi) {
  FourBranchModel<double> four;
  four.name = model.name + " 3-4";
  four.unit = model.unit;
  four.branches = {model.branches[0], model.branches[0], model.branches[1], model.branches[2]};
  four.branches[1].name = model.branches[0].name + "'";
  four.branches[1].base.phi += dphi;
  four.T_PE = model.T_PE;
  return four;
}

SurveyResultOf<4> survey_four_layout(const FourBranchModel<double>& model, const FourBranchData<double>& data,
                                     const FourActuated& actuated, const SurveyOptions& opt) {
  (void)model;
  detail::SurveyMechanism<4> m;
  constexpr int point[4] = {0, 0, 1, 2};
  for (int i = 0; i < 4; ++i) {
    const int v = view_of_branch[i];
    m.model[i] = &data.views[v], m.data[i] = &data.data[v], m.slot[i] = slot_in_view[i], m.point[i] = point[i];
  }
  m.actuated = actuated;
  return detail::survey(m, opt);
}

}  // namespace parakin
