// SPDX-License-Identifier: BSD-3-Clause
// Kinematic calibration with Ceres (calibration/calibrate.hpp).

#include "parakin/calibration/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>
#include <Eigen/SVD>

namespace parakin::calibration {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Vector = std::array<double, solver_size>;

/// x + B z: the step confined to the columns of B (the identifiable subspace in solver
/// coordinates); the parameters outside it stay where they started.
class SubspaceManifold : public ceres::Manifold {
 public:
  explicit SubspaceManifold(MatrixXd B)
      : B_(std::move(B)), pinv_(B_.completeOrthogonalDecomposition().pseudoInverse()) {}
  int AmbientSize() const override { return int(B_.rows()); }
  int TangentSize() const override { return int(B_.cols()); }
  bool Plus(const double* x, const double* delta, double* out) const override {
    Eigen::Map<const VectorXd> xv(x, B_.rows()), dv(delta, B_.cols());
    Eigen::Map<VectorXd>(out, B_.rows()) = xv + B_ * dv;
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobian, B_.rows(), B_.cols()) =
        B_;
    return true;
  }
  bool Minus(const double* y, const double* x, double* out) const override {
    Eigen::Map<const VectorXd> yv(y, B_.rows()), xv(x, B_.rows());
    Eigen::Map<VectorXd>(out, B_.cols()) = pinv_ * (yv - xv);
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobian, B_.cols(), B_.rows()) =
        pinv_;
    return true;
  }

 private:
  MatrixXd B_, pinv_;
};

/// The residual blocks of one problem (owned here, shared by every solve and evaluation).
struct Residuals {
  std::vector<std::unique_ptr<ceres::CostFunction>> blocks;
  int rows = 0;
  int poses = 0;

  void evaluate(const Vector& y, VectorXd& r, MatrixXd* J) const {
    r.resize(rows);
    if (J) J->resize(rows, solver_size);
    const double* params[] = {y.data()};
    int row = 0;
    std::vector<double> jac;
    for (const auto& b : blocks) {
      const int n = b->num_residuals();
      jac.resize(std::size_t(n) * solver_size);
      double* jacs[] = {jac.data()};
      b->Evaluate(params, r.data() + row, J ? jacs : nullptr);
      if (J)
        J->middleRows(row, n) = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            jac.data(), n, solver_size);
      row += n;
    }
  }
};

/// Free coordinates in the solver's space (columns of E) and the user-parameter change each
/// one stands for (columns of U): see residuals.hpp for the pivot reparameterisation.
struct Coordinates {
  MatrixXd E, U;
  std::vector<int> user;  ///< the user parameter (or 60 + k for the mount) of each coordinate
};

Coordinates coordinates(const std::array<bool, parameter_count>& free, bool mount, double pivot) {
  std::vector<int> idx;
  for (int i = 0; i < parameter_count; ++i)
    if (free[i]) idx.push_back(i);
  if (mount)
    for (int k = 0; k < mount_size; ++k) idx.push_back(parameter_count + k);
  Coordinates c;
  c.user = idx;
  c.E = MatrixXd::Zero(solver_size, Eigen::Index(idx.size()));
  c.U = c.E;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    c.E(i, Eigen::Index(k)) = 1;
    c.U(i, Eigen::Index(k)) = 1;
    if (i < parameter_count && is_gain(kind_of(i))) {
      if (free[i + 1])
        c.U(i + 1, Eigen::Index(k)) = -pivot;  // mid-span angle kept: offset moves
      else
        c.E(i + 1, Eigen::Index(k)) = pivot;  // offset kept: mid-span angle moves
    }
  }
  return c;
}

struct Spectrum {
  VectorXd scale;  ///< column norms of J E (1 where zero)
  Eigen::JacobiSVD<MatrixXd> svd;
  int rank = 0;
};

Spectrum spectrum(const MatrixXd& J, const Coordinates& c, double tolerance) {
  Spectrum s;
  MatrixXd Js = J * c.E;
  s.scale = Js.colwise().norm().transpose();
  for (Eigen::Index k = 0; k < s.scale.size(); ++k)
    if (!(s.scale[k] > 0)) s.scale[k] = 1;
  Js = Js * s.scale.cwiseInverse().asDiagonal();
  s.svd.compute(Js, Eigen::ComputeFullV);
  const VectorXd& sv = s.svd.singularValues();
  for (Eigen::Index k = 0; k < sv.size(); ++k)
    if (sv[k] > tolerance * sv[0]) ++s.rank;
  return s;
}

/// B = E D^-1 V_r: the identifiable directions in solver coordinates.
MatrixXd subspace(const Coordinates& c, const Spectrum& s) {
  return c.E * s.scale.cwiseInverse().asDiagonal() * s.svd.matrixV().leftCols(s.rank);
}

struct Run {
  Vector y{};
  ceres::Solver::Summary summary;
};

Run solve(const Residuals& res, const Vector& y0, const MatrixXd& B, const Options& o) {
  Run run;
  run.y = y0;
  if (B.cols() == 0) return run;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const auto& b : res.blocks)
    problem.AddResidualBlock(b.get(), o.huber ? new ceres::HuberLoss(o.loss_scale) : nullptr, run.y.data());
  problem.SetManifold(run.y.data(), new SubspaceManifold(B));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solve(so, &problem, &run.summary);
  return run;
}

double cost_of(const Residuals& res, const Vector& y) {
  VectorXd r;
  res.evaluate(y, r, nullptr);
  return 0.5 * r.squaredNorm();
}

/// Gains that kept their sign and stayed within a factor 2 of the start (a shrinking gain
/// lowers the cost toward a trivial null solution, thesis 1.3.3).
bool physical(const Vector& y, const Vector& y0, std::string* why, const Model<double>& names) {
  for (int i = 0; i < parameter_count; ++i) {
    if (!is_gain(kind_of(i)) || y0[i] == 0) continue;
    const double ratio = y[i] / y0[i];
    if (!(ratio > 0.5 && ratio < 2.0)) {
      if (why) *why = parameter_name(names, i) + " moved to " + std::to_string(y[i]) + " from " + std::to_string(y0[i]);
      return false;
    }
  }
  return true;
}

std::string format_coefficient(double c) {
  std::ostringstream s;
  s.precision(3);
  s << c;
  return s.str();
}

/// Typical size of a unit change of user parameter i (for dropping negligible terms).
double typical(int i, double pivot) {
  if (i < parameter_count && is_gain(kind_of(i))) return 1.0 / (0.25 * pivot);
  return 1.0;
}

std::string user_name(const Model<double>& m, int i) {
  static const char* mount[mount_size] = {"mount_rx", "mount_ry", "mount_rz", "mount_x", "mount_y", "mount_z"};
  return i < parameter_count ? parameter_name(m, i) : mount[i - parameter_count];
}

Identifiability identify(const MatrixXd& J, const Coordinates& c, const Options& o, int poses, const Model<double>& m) {
  Identifiability id;
  const Spectrum s = spectrum(J, c, o.rank_tolerance);
  const VectorXd& sv = s.svd.singularValues();
  id.rank = s.rank;
  id.singular_values.assign(sv.data(), sv.data() + sv.size());
  if (s.rank > 0) {
    const double s1 = sv[0], sr = sv[s.rank - 1];
    double log_sum = 0;
    for (int k = 0; k < s.rank; ++k) log_sum += std::log(sv[k]);
    id.condition_number = s1 / sr;
    id.O1 = std::exp(log_sum / s.rank) / std::sqrt(double(poses));
    id.O2 = sr / s1;
    id.O3 = sr;
    id.O4 = sr * sr / s1;
  }
  const Eigen::Index n = sv.size(), k = n - s.rank;
  if (k == 0) return id;
  // Null directions in scaled coordinates, in reduced row echelon form (complete pivoting)
  // so that each names one parameter and the fewest others.
  MatrixXd N = s.svd.matrixV().rightCols(k).transpose();
  std::vector<Eigen::Index> pivots;
  for (Eigen::Index r = 0; r < k; ++r) {
    Eigen::Index pr = r, pc = 0;
    N.bottomRows(k - r).cwiseAbs().maxCoeff(&pr, &pc);
    pr += r;
    N.row(r).swap(N.row(pr));
    N.row(r) /= N(r, pc);
    for (Eigen::Index q = 0; q < k; ++q)
      if (q != r) N.row(q) -= N(q, pc) * N.row(r);
    pivots.push_back(pc);
  }
  const MatrixXd Dinv = s.scale.cwiseInverse().asDiagonal();
  for (Eigen::Index r = 0; r < k; ++r) {
    const VectorXd du = c.U * Dinv * N.row(r).transpose();
    const int lead = c.user[std::size_t(pivots[std::size_t(r)])];
    const double norm = du[lead];
    double biggest = 0;
    for (Eigen::Index i = 0; i < du.size(); ++i)
      biggest = std::max(biggest, std::abs(du[i]) / typical(int(i), o.pivot_counts));
    std::string text = user_name(m, lead);
    for (Eigen::Index i = 0; i < du.size(); ++i) {
      if (i == lead || std::abs(du[i]) / typical(int(i), o.pivot_counts) < 1e-3 * biggest) continue;
      const double coef = du[i] / norm;
      text += (coef < 0 ? " - " : " + ") + format_coefficient(std::abs(coef)) + " " + user_name(m, int(i));
    }
    id.not_identifiable.push_back(text);
  }
  // A parameter is undetermined when its value changes along some null direction.
  const MatrixXd W = c.U * Dinv * s.svd.matrixV().rightCols(k);
  for (std::size_t q = 0; q < c.user.size(); ++q) {
    const int i = c.user[q];
    if (i < parameter_count && W.row(i).norm() * s.scale[Eigen::Index(q)] > 1e-3) id.undetermined[i] = true;
  }
  return id;
}

}  // namespace

std::vector<std::array<double, 3>> distance_errors(const Model<double>& model, const std::vector<PoseSample>& poses,
                                                   const Vector3<double>& edges) {
  const Data<double> data(model);
  std::vector<std::array<double, 3>> out;
  for (const PoseSample& s : poses) {
    const std::array<Vector3<double>, 3> p = branch_ends(model, data, s.counts);
    std::array<double, 3> e;
    for (int k = 0; k < 3; ++k) e[k] = (p[edge_pairs[k][0]] - p[edge_pairs[k][1]]).norm() - edges[k];
    out.push_back(e);
  }
  return out;
}

std::array<EdgeStats, 3> edge_stats(const std::vector<std::array<double, 3>>& errors) {
  std::array<EdgeStats, 3> st;
  if (errors.empty()) return st;
  for (int k = 0; k < 3; ++k) {
    double lo = errors[0][k], hi = lo, sum = 0, sq = 0;
    for (const auto& e : errors) {
      lo = std::min(lo, e[k]);
      hi = std::max(hi, e[k]);
      sum += e[k];
    }
    const double mean = sum / double(errors.size());
    for (const auto& e : errors) sq += square(e[k] - mean);
    st[k] = {lo, hi, mean, errors.size() > 1 ? std::sqrt(sq / double(errors.size() - 1)) : 0.0};
  }
  return st;
}

namespace {

/// What calibrate() and assess() share: the checked input, the residual blocks (rebuilt
/// with weights at any y), the start and the free coordinates.
struct Setup {
  std::function<Residuals(const Vector&)> build;
  Residuals res;
  Vector y0{};
  Coordinates coords;
  bool use_distances = true, mount = false;
  Vector3<double> edges;
};

Setup prepare(const Model<double>& start, const std::vector<PoseSample>& poses, const Options& o) {
  Setup setup;
  if (poses.empty()) throw CalibrationError("no poses to calibrate from");
  for (const PoseSample& s : poses)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!std::isfinite(s.counts[i][j]))
          throw CalibrationError("line " + std::to_string(s.line) + ": ch" +
                                 std::to_string(start.branches[i].sensors[j].channel) + ": counts not finite");
  const bool use_distances = o.objective != Objective::fixture, use_fixture = o.objective != Objective::distances;
  const Vector3<double> edges = o.has_edges ? o.edges : platform_edges(start);
  setup.edges = edges;
  setup.use_distances = use_distances;

  // Each pose's distance errors whitened by their covariance under independent, equal
  // noise on the nine counts, G G^T (G = d errors / d counts at `y`), scaled so that the
  // weights average to one (the cost stays in the model's length unit).
  setup.build = [start, poses, o, edges, use_distances, use_fixture](const Vector& y) {
    Residuals res;
    res.poses = int(poses.size());
    std::vector<Matrix3<double>> weights;
    double mean_gain = 0;
    if (use_distances) {
      for (const PoseSample& s : poses) {
        const Eigen::Matrix<double, 3, 9> G =
            distance_count_jacobian({start, s.counts, edges, o.pivot_counts}, y.data());
        const Matrix3<double> C = G * G.transpose() + 1e-12 * Matrix3<double>::Identity();
        mean_gain += std::sqrt(C.trace() / 3);
        weights.push_back(Eigen::LLT<Matrix3<double>>(C).matrixL().solve(Matrix3<double>::Identity()));
      }
      mean_gain /= double(poses.size());
    }
    for (std::size_t n = 0; n < poses.size(); ++n) {
      const PoseSample& s = poses[n];
      if (use_distances) {
        res.blocks.emplace_back(new ceres::AutoDiffCostFunction<DistanceResidual, 3, solver_size>(
            new DistanceResidual{start, s.counts, edges, o.pivot_counts, mean_gain * weights[n]}));
        res.rows += 3;
      }
      if (use_fixture && s.has_fixture) {
        res.blocks.emplace_back(new ceres::AutoDiffCostFunction<PoseResidual, 6, solver_size>(
            new PoseResidual{start, s.counts, fixture_pose(s.fixture), o.orientation_weight, o.pivot_counts}));
        res.rows += 6;
      }
    }
    return res;
  };
  setup.y0 = to_solver(start, o.pivot_counts);
  const Residuals& res = setup.res = setup.build(setup.y0);
  if (use_fixture && !use_distances && res.rows == 0)
    throw CalibrationError("the fixture objective needs fixture poses (columns x y z thx thy thz)");

  setup.mount = use_fixture && o.fixture_mount;
  setup.coords = coordinates(o.free, setup.mount, o.pivot_counts);
  const int nfree = int(setup.coords.user.size());
  if (nfree == 0) throw CalibrationError("no free parameters");
  if (res.rows <= nfree)
    throw CalibrationError("too few poses: " + std::to_string(poses.size()) + " poses give " +
                           std::to_string(res.rows) + " residuals for " + std::to_string(nfree) +
                           " free parameters (need more residuals than parameters)");

  return setup;
}

}  // namespace

Identifiability assess(const Model<double>& start, const std::vector<PoseSample>& poses, const Options& o) {
  const Setup setup = prepare(start, poses, o);
  VectorXd r;
  MatrixXd J;
  setup.res.evaluate(setup.y0, r, &J);
  return identify(J, setup.coords, o, setup.res.poses, start);
}

Result calibrate(const Model<double>& start, const std::vector<PoseSample>& poses, const Options& o) {
  Setup setup = prepare(start, poses, o);
  Residuals& res = setup.res;
  const Vector& y0 = setup.y0;
  const Coordinates& coords = setup.coords;
  const bool mount = setup.mount, use_distances = setup.use_distances;
  const Vector3<double> edges = setup.edges;
  const auto& build = setup.build;
  const int nfree = int(coords.user.size());

  Result out;
  out.free = o.free;
  out.free_count = nfree;
  VectorXd r;
  MatrixXd J;
  res.evaluate(y0, r, &J);
  out.initial_cost = 0.5 * r.squaredNorm();
  const Spectrum s0 = spectrum(J, coords, o.rank_tolerance);
  const MatrixXd B0 = subspace(coords, s0);

  // First the plain solve. If it ends at a trivial null solution (a gain collapsing toward
  // zero, thesis 1.3.3) or does not converge, further starts are staged from scaled gains:
  // the sensors' mid-span angles alone, then every sensor parameter, then all, each in its
  // own identifiable subspace; the result is carried back into the starting gauge and
  // polished there.
  const auto usable = [&](const Run& run) {
    return (run.summary.termination_type == ceres::CONVERGENCE ||
            run.summary.termination_type == ceres::USER_SUCCESS) &&
           physical(run.y, y0, nullptr, start);
  };
  Run best = solve(res, y0, B0, o);
  out.starts = 1;
  const double scales[] = {1.0, 0.85, 1.15, 0.75, 1.3, 0.95, 1.05};
  for (int attempt = 0; !usable(best) && attempt < o.max_starts - 1 && attempt < 7; ++attempt) {
    Vector y = y0;
    for (int i = 0; i < parameter_count; ++i)
      if (is_gain(kind_of(i)) && o.free[i]) y[i] *= scales[attempt];
    std::array<bool, parameter_count> stage{};
    for (int phase = 0; phase < 3; ++phase) {
      for (int i = 0; i < parameter_count; ++i) {
        const Kind k = kind_of(i);
        stage[i] = o.free[i] && (phase == 2 || (phase == 1 && is_sensor(k)) || (phase == 0 && is_offset(k)));
      }
      const Coordinates c = coordinates(stage, mount && phase == 2, o.pivot_counts);
      if (c.user.empty()) continue;
      MatrixXd Js;
      res.evaluate(y, r, &Js);
      y = solve(res, y, subspace(c, spectrum(Js, c, o.rank_tolerance)), o).y;
    }
    ++out.starts;
    const VectorXd dy =
        Eigen::Map<const VectorXd>(y.data(), solver_size) - Eigen::Map<const VectorXd>(y0.data(), solver_size);
    const VectorXd z = B0.completeOrthogonalDecomposition().solve(dy);
    Vector yp;
    Eigen::Map<VectorXd>(yp.data(), solver_size) = Eigen::Map<const VectorXd>(y0.data(), solver_size) + B0 * z;
    Run run = solve(res, yp, B0, o);
    if (usable(run)) best = run;
  }
  // The weights again at the solution, and a polish with them.
  if (use_distances && usable(best)) {
    res = build(best.y);
    Run again = solve(res, best.y, B0, o);
    if (usable(again)) {
      again.summary.iterations.insert(again.summary.iterations.begin(), best.summary.iterations.begin(),
                                      best.summary.iterations.end());
      best = again;
    }
  }
  std::string why;
  const bool best_ok = physical(best.y, y0, &why, start);
  const bool solver_ok =
      best.summary.termination_type == ceres::CONVERGENCE || best.summary.termination_type == ceres::USER_SUCCESS;
  out.converged = solver_ok && best_ok;
  out.message = best_ok ? best.summary.message : "not physical: " + why;
  out.iterations = int(best.summary.iterations.size()) - 1;
  out.final_cost = cost_of(res, best.y);

  out.model = start;
  apply_solver(best.y.data(), o.pivot_counts, out.model);
  out.values = parameter_values(out.model);
  for (int k = 0; k < mount_size; ++k) out.mount[k] = best.y[std::size_t(parameter_count + k)];

  res.evaluate(best.y, r, &J);
  out.identifiability = identify(J, coords, o, res.poses, start);

  // Standard errors in the gauge: cov(z) = sigma^2 (Jb^T Jb)^-1 with Jb = J B0, mapped to
  // the user parameters through M = U D^-1 V_r.
  out.std_errors.fill(std::numeric_limits<double>::quiet_NaN());
  const MatrixXd Jb = J * B0;
  const int dof = res.rows - int(B0.cols());
  const double sigma2 = dof > 0 ? 2 * out.final_cost / dof : std::numeric_limits<double>::quiet_NaN();
  const MatrixXd M = coords.U * s0.scale.cwiseInverse().asDiagonal() * s0.svd.matrixV().leftCols(s0.rank);
  const MatrixXd cov =
      M * (Jb.transpose() * Jb).completeOrthogonalDecomposition().pseudoInverse() * M.transpose() * sigma2;
  for (int i = 0; i < parameter_count; ++i)
    if (o.free[i]) out.std_errors[i] = std::sqrt(std::max(0.0, cov(i, i)));

  out.errors_before = distance_errors(start, poses, edges);
  out.errors_after = distance_errors(out.model, poses, edges);
  out.before = edge_stats(out.errors_before);
  out.after = edge_stats(out.errors_after);
  return out;
}

}  // namespace parakin::calibration
