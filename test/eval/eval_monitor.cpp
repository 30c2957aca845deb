// SPDX-License-Identifier: BSD-3-Clause
// Evaluation of the fault monitor on the simulated RSI hand controller:
// 1 kHz, 0.7-count noise, a smooth random trajectory over the workspace, faults of each kind
// and size on each of the nine channels. Writes a Markdown table to stdout.
//
//   eval_monitor [--trials N] [--hours H] [--seed K] [--check] [--no-jump-check]
//                [--device-model FILE --calibrate LEVEL [--calibration-poses N]]
//                [--model-error S] [--edge-sigma X] [--insensitive-window N] [--window N]
//                [--window-edge-sigma X]
//
// --trials: trials per kind and channel (default 30); --hours: fault-free run for the
// false-alarm count (default 1); --no-jump-check: consistency alone (the hardware jump
// check off). --check: exit 1 unless the quick targets hold (used by ctest with small
// --trials and --hours).
// Model error: --device-model FILE simulates the device
// from that model (models/rsi-thesis-complete.yaml: Tables 5.9/5.10); --calibrate LEVEL
// calibrates it first (parakin::calibration from rsi-nominal at that level on N simulated
// poses of 20-sample averages, default 200) and gives the monitor the calibrated model and
// the edge-closure model-error sigma estimated from the calibration's residuals (their
// mean square less what the averaged readings' noise explains), and for the windowed test
// a third of the largest residual (at least that sigma); pose errors are measured
// after the one rigid alignment of the base that distance-only calibration leaves free.
// --model-error S: the older synthetic stand-in (the nominal model with every length
// perturbed by N(0, S) in and every angle by N(0, S / 4) rad; edge sigma 3 S).
// --edge-sigma X overrides the edge sigma either way; --insensitive-window N the cycles of
// evidence the geometric-insensitivity flag allows for (MonitorOptions::insensitive_window);
// --window N the cycles of the windowed bias test (MonitorOptions::window_cycles; 0: off);
// --window-edge-sigma X the model error it allows for (MonitorOptions::window_edge_sigma).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "parakin/fault/monitor.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/device.hpp"
#ifdef PARAKIN_EVAL_CALIBRATION
#include "parakin/calibration/calibrate.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/io/model_file.hpp"
#endif

using namespace parakin;

namespace {

struct Kind {
  const char* label;
  sim::FaultKind kind;
  double size;
  double after_s;  // how long the trial runs after the fault starts
};

struct Row {
  int trials = 0, detected_10ms = 0, detected_50ms = 0, detected = 0, isolated_right = 0, isolated_wrong = 0;
  int flagged = 0, unflagged = 0, unflagged_detected_10ms = 0, unflagged_isolated = 0, early_latch = 0;
  double delay_sum = 0, isolation_delay_sum = 0;
  long pose_samples = 0, pose_valid = 0, ft_samples = 0, ft_tail = 0, ft_far_tail = 0;
  double ft_error2 = 0, ft_nees = 0;
  long mix_samples = 0, mix_tail = 0;  // pose while geometrically insensitive (mixture of hypotheses)
  double mix_error2 = 0, mix_nees = 0;
};

Model<double> perturbed(const Model<double>& m, double sigma, std::uint64_t seed) {
  Model<double> out = m;
  sim::Random rng(seed);
  const double s_angle = sigma / 4;
  for (Branch<double>& b : out.branches) {
    b.base.r_b += sigma * rng.normal();
    b.base.z_b += sigma * rng.normal();
    b.base.phi += s_angle * rng.normal();
    b.base.alpha_b += s_angle * rng.normal();
    for (Joint<double>& j : b.joints) {
      j.a += sigma * rng.normal();
      j.d += sigma * rng.normal();
      j.alpha += s_angle * rng.normal();
      j.theta += s_angle * rng.normal();
    }
    b.centre_3.z() += sigma * rng.normal();
    for (Sensor<double>& s : b.sensors) s.offset += s_angle * rng.normal();
  }
  return out;
}

/// The rigid motion from the monitor model's F0 to the device's (identity unless calibrated:
/// distance-only calibration leaves the base's rigid motion undetermined).
struct Gauge {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

/// Position error of the monitor's pose against the truth, and its NEES (3 dof).
struct PositionError {
  double error2 = 0, nees = 0;
};
PositionError position_error(const fault::MonitorStatus<double>& s, const Pose<double>& truth, const Gauge& g) {
  const Eigen::Vector3d e = g.R * s.T_0P.p + g.t - truth.p;
  const Eigen::Matrix3d P = g.R * s.covariance.topLeftCorner<3, 3>() * g.R.transpose();
  return {e.squaredNorm(), e.dot(P.ldlt().solve(e))};
}

#ifdef PARAKIN_EVAL_CALIBRATION
/// The device calibrated as the calibration workflow does it (docs/calibration.md): random
/// poses of 20-sample averages of 0.7-count noise, branch-end distances, from rsi-nominal.
struct Calibrated {
  Model<double> model;
  double edge_sigma = 0;                   ///< model-error sigma of an edge closure (from residuals)
  double residual_rms = 0, noise_rms = 0;  ///< per edge, at the calibration poses
  double residual_max = 0;                 ///< largest edge-closure residual at the calibration poses
  /// Model error for the windowed test: the sigma for which the largest residual is a
  /// 3-sigma value (about sigma for Gaussian errors; larger for heavy tails), at least edge_sigma.
  double window_edge_sigma = 0;
  int poses = 0, rank = 0, free = 0;
  bool converged = false;
  Gauge gauge;
  double held_out_rms = 0,
         held_out_max = 0;    ///< true edge-closure error, noise-free held-out poses (truth: report only)
  double branch_end_rms = 0;  ///< branch ends vs the device's after the alignment (report only)
};

Calibrated calibrate_device(const Model<double>& truth, const std::string& level_name, int poses, std::uint64_t seed) {
  calibration::Level level = calibration::Level::improved;
  if (!calibration::level_from_string(level_name, level))
    throw std::invalid_argument("--calibrate: unknown level \"" + level_name + "\" (original, improved, complete)");
  sim::SensorOptions grade;  // the thesis's calibration data (D.3): 20-sample averages
  grade.noise_counts = 0.7;
  grade.samples_averaged = 20;
  const auto simulated = calibration::simulate_random_poses(truth, poses, grade, seed);
  const auto samples = calibration::pose_samples(truth, simulated);
  const Model<double> start = rsi_nominal_model();
  calibration::Options o;
  o.free = calibration::free_parameters(start, level);
  const calibration::Result r = calibration::calibrate(start, samples, o);
  Calibrated out;
  out.model = r.model;
  out.poses = poses;
  out.rank = r.identifiability.rank;
  out.free = r.free_count;
  out.converged = r.converged;

  // Model error from the residuals: the edge closures at the calibration poses minus what the
  // averaged readings' noise explains (propagated through the closure Jacobian at each pose),
  // with the residual sum corrected for the rank fitted.
  const Data<double> d(out.model), dt(truth);
  fault::Closure<double> c;
  double e2 = 0, n2 = 0;
  const double avg_var = (square(grade.noise_counts) + 1.0 / 12.0) / grade.samples_averaged;
  Eigen::Matrix3Xd pe(3, 3 * samples.size()), pt(3, 3 * samples.size());
  for (std::size_t n = 0; n < samples.size(); ++n) {
    Joints<double> q;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const Sensor<double>& sn = out.model.branches[i].sensors[j];
        q[i][j] = sn.gain * samples[n].counts[i][j] + sn.offset;
      }
    fault::evaluate_closure(out.model, d, q, c);
    e2 += c.e.squaredNorm();
    out.residual_max = std::max(out.residual_max, c.e.cwiseAbs().maxCoeff());
    for (int e = 0; e < 3; ++e)
      for (int k = 0; k < fault::joint_count; ++k) {
        const double g = out.model.branches[k / 3].sensors[k % 3].gain;
        n2 += avg_var * g * g * square(c.J_e_q(e, k));
      }
    for (int i = 0; i < 3; ++i) {
      pe.col(Eigen::Index(3 * n) + i) = c.p[i];
      pt.col(Eigen::Index(3 * n) + i) = branch_end(truth, dt, i, simulated[n].q[i]);
    }
  }
  const double m = 3.0 * double(samples.size());
  out.residual_rms = std::sqrt(e2 / m);
  out.noise_rms = std::sqrt(n2 / m);
  out.edge_sigma = std::sqrt(std::max(0.0, e2 / (m - out.rank) - n2 / m));
  out.window_edge_sigma = std::max(out.edge_sigma, out.residual_max / 3);

  const Eigen::Matrix4d T = Eigen::umeyama(pe, pt, false);
  out.gauge.R = T.topLeftCorner<3, 3>();
  out.gauge.t = T.topRightCorner<3, 1>();
  out.branch_end_rms = std::sqrt(((out.gauge.R * pe).colwise() + out.gauge.t - pt).colwise().squaredNorm().mean());

  // What the monitor cannot know: the calibrated model's true closure error, noise-free poses.
  sim::SensorOptions exact;
  exact.noise_counts = 0;
  exact.quantise = false;
  const auto held_out = calibration::simulate_random_poses(truth, 1000, exact, seed + 1);
  double h2 = 0;
  for (const auto& h : held_out) {
    Joints<double> q;
    Sensed have;
    device::joints_from_frame(out.model, h.frame, q, have);
    fault::evaluate_closure(out.model, d, q, c);
    h2 += c.e.squaredNorm();
    out.held_out_max = std::max(out.held_out_max, c.e.cwiseAbs().maxCoeff());
  }
  out.held_out_rms = std::sqrt(h2 / (3.0 * double(held_out.size())));
  return out;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  int trials = 30;
  double hours = 1, model_error = 0, edge_sigma = -1, window_edge_sigma = -1;
  std::uint64_t seed = 1;
  bool check = false, jump_check = true;
  std::string device_model, calibrate_level;
  int calibration_poses = 200, insensitive_window = -1, window = -1;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const bool has_value = a + 1 < argc;
    if (arg == "--trials" && has_value)
      trials = std::atoi(argv[++a]);
    else if (arg == "--hours" && has_value)
      hours = std::atof(argv[++a]);
    else if (arg == "--model-error" && has_value)
      model_error = std::atof(argv[++a]);
    else if (arg == "--edge-sigma" && has_value)
      edge_sigma = std::atof(argv[++a]);
    else if (arg == "--seed" && has_value)
      seed = std::strtoull(argv[++a], nullptr, 10);
    else if (arg == "--device-model" && has_value)
      device_model = argv[++a];
    else if (arg == "--calibrate" && has_value)
      calibrate_level = argv[++a];
    else if (arg == "--calibration-poses" && has_value)
      calibration_poses = std::atoi(argv[++a]);
    else if (arg == "--no-jump-check")
      jump_check = false;
    else if (arg == "--insensitive-window" && has_value)
      insensitive_window = std::atoi(argv[++a]);
    else if (arg == "--window" && has_value)
      window = std::atoi(argv[++a]);
    else if (arg == "--window-edge-sigma" && has_value)
      window_edge_sigma = std::atof(argv[++a]);
    else if (arg == "--check")
      check = true;
    else {
      std::fprintf(stderr, "eval_monitor: unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  Model<double> nominal = rsi_nominal_model();  // the model the monitor is given
  Model<double> truth = model_error > 0 ? perturbed(nominal, model_error, seed + 77) : nominal;
  fault::MonitorOptions options;
  options.has_rest = true;
  options.rest = sim::rsi_rest_pose();
  options.edge_sigma = 3 * model_error;
  if (!jump_check) options.checks.max_counts_per_s = std::numeric_limits<double>::infinity();
  Gauge gauge;
  std::string model_note;
  if (!device_model.empty() || !calibrate_level.empty()) {
#ifdef PARAKIN_EVAL_CALIBRATION
    try {
      if (!device_model.empty()) truth = load_model_file(device_model);
      if (!calibrate_level.empty()) {
        const Calibrated cal = calibrate_device(truth, calibrate_level, calibration_poses, seed + 91);
        nominal = cal.model;
        options.edge_sigma = cal.edge_sigma;
        options.window_edge_sigma = cal.window_edge_sigma;
        gauge = cal.gauge;
        char buf[1600];
        std::snprintf(
            buf, sizeof buf,
            "Device simulated from %s; monitor given its %s-level calibration from rsi-nominal (%d poses of\n"
            "20-sample averages, %d free parameters, rank %d, %s). Calibration residual RMS per edge %.5f in,\n"
            "of which the averaged readings' noise explains %.5f in: model-error edge sigma %.5f in (given to\n"
            "the monitor); largest residual %.5f in, a third of it %.5f in the model error the windowed test\n"
            "allows for (fully correlated over its window). Truth, for the report only: the calibrated model's "
            "edge-closure error on 1000\n"
            "noise-free poses RMS %.5f in, largest %.5f in; branch ends %.5f in RMS from the device's after one\n"
            "rigid alignment of the base (applied to every pose error below).",
            device_model.empty() ? "rsi-nominal" : device_model.c_str(), calibrate_level.c_str(), cal.poses, cal.free,
            cal.rank, cal.converged ? "converged" : "NOT converged", cal.residual_rms, cal.noise_rms, cal.edge_sigma,
            cal.residual_max, cal.window_edge_sigma, cal.held_out_rms, cal.held_out_max, cal.branch_end_rms);
        model_note = buf;
      } else {
        model_note = "Device simulated from " + device_model + "; monitor given rsi-nominal.";
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "eval_monitor: %s\n", e.what());
      return 2;
    }
#else
    std::fprintf(stderr, "eval_monitor: built without parakin::calibration and parakin::io\n");
    return 2;
#endif
  }
  if (edge_sigma >= 0) options.edge_sigma = edge_sigma;
  if (insensitive_window > 0) options.insensitive_window = insensitive_window;
  if (window == 0) options.windowed = false;
  if (window > 0) options.window_cycles = window;
  if (window_edge_sigma >= 0) options.window_edge_sigma = window_edge_sigma;
  sim::SensorOptions sensor_options;  // 0.7 counts, quantised
  const double rate = 1000, dt = 1 / rate;

  // --- fault-free run: false alarms (events = rising edges), ML pose error and NEES ---
  long samples = 0, alarm_events = 0, latch_events = 0, nees_n = 0, flagged_any = 0;
  long sample_events = 0, window_events = 0;  // which test fired at the rising edge
  std::array<long, fault::joint_count> flagged{}, missed{};
  // Calibration of the windowed statistic: samples beyond the Bonferroni thresholds of these
  // per-sample probabilities (at most that fraction if it is chi-square(1) per reading).
  const std::array<double, 3> window_levels = {1e-2, 1e-3, 1e-4};
  std::array<long, 3> window_beyond{};
  double nees_sum = 0, ml_error2 = 0, plain_error2 = 0, predicted2 = 0;
  {
    const long n = long(hours * 3600 * rate);
    sim::Trajectory trajectory(sim::rsi_workspace(), seed);
    sim::DeviceSimulator device(truth, trajectory, sensor_options, seed + 1);
    fault::Monitor<double> monitor(nominal, options);
    bool was_detected = false;
    Data<double> data(nominal);
    for (long i = 0; i < n; ++i) {
      device::Frame f;
      sim::Truth t;
      device.sample(double(i) * dt, std::uint64_t(i), f, &t);
      const auto& s = monitor.update(f, double(i) * dt);
      ++samples;
      if (s.detected && !was_detected) {
        ++alarm_events;
        sample_events += s.statistic > s.threshold;
        window_events += s.window_statistic > monitor.window_threshold();
      }
      was_detected = s.detected;
      if (s.latched != 0) {
        ++latch_events;
        monitor.clear();
      }
      for (int k = 0; k < fault::joint_count; ++k) {
        flagged[k] += fault::has(s.insensitive, k);
        missed[k] += fault::has(s.undetectable, k);
      }
      for (std::size_t l = 0; l < window_levels.size(); ++l)
        window_beyond[l] += s.window_statistic > fault::chi_square_threshold(window_levels[l] / fault::joint_count, 1);
      flagged_any += s.insensitive != 0;
      if (s.pose_valid && s.covariance_valid && s.mode == fault::Mode::nominal) {
        const PositionError pe = position_error(s, t.T_0P, gauge);
        nees_sum += pe.nees;
        ++nees_n;
        ml_error2 += pe.error2;
        predicted2 += s.covariance.topLeftCorner<3, 3>().trace();
        Joints<double> q;
        Sensed have;
        device::joints_from_frame(nominal, f, q, have);
        std::array<Vector3<double>, 3> p;
        for (int b = 0; b < 3; ++b) p[b] = branch_end(nominal, data, b, q[b]);
        plain_error2 += (gauge.R * platform_from_points(data, p).p + gauge.t - t.T_0P.p).squaredNorm();
      }
    }
  }
  const double sim_hours = double(samples) / rate / 3600;

  // --- faults ---
  const std::vector<Kind> kinds = {
      {"bias 5", sim::FaultKind::bias, 5, 0.5},     {"bias 10", sim::FaultKind::bias, 10, 0.5},
      {"bias 20", sim::FaultKind::bias, 20, 0.5},   {"bias 50", sim::FaultKind::bias, 50, 0.5},
      {"drift 20/s", sim::FaultKind::drift, 20, 2}, {"stuck", sim::FaultKind::stuck, 0, 2},
      {"open", sim::FaultKind::open, 0, 0.5},       {"wiper", sim::FaultKind::wiper, 0, 0.5},
  };
  std::vector<Row> rows(kinds.size());
  std::array<std::array<int, 2>, fault::joint_count> bias20_channel{};  // right, trials
  sim::Random pick(seed + 5);
  for (std::size_t ki = 0; ki < kinds.size(); ++ki) {
    Row& r = rows[ki];
    for (int k = 0; k < fault::joint_count; ++k) {
      for (int trial = 0; trial < trials; ++trial) {
        const std::uint64_t ts = seed * 1000003 + ki * 10007 + std::uint64_t(k) * 101 + std::uint64_t(trial);
        sim::Trajectory trajectory(sim::rsi_workspace(), ts);
        sim::DeviceSimulator device(truth, trajectory, sensor_options, ts + 1);
        const double t_fault = 0.2 + 60 * pick.uniform();
        const double t_start = t_fault - 0.2;
        sim::Fault fault;
        fault.channel = nominal.branches[k / 3].sensors[k % 3].channel;
        fault.kind = kinds[ki].kind;
        fault.size = kinds[ki].size;
        fault.at_s = t_fault;
        device.sensors().add_fault(fault);
        fault::Monitor<double> monitor(nominal, options);
        ++r.trials;
        bool flag = false, detected = false, isolated = false;
        const long n = long((t_fault - t_start + kinds[ki].after_s) * rate);
        for (long i = 0; i < n; ++i) {
          const double t = t_start + double(i) * dt;
          device::Frame f;
          sim::Truth truth_now;
          device.sample(t, std::uint64_t(i), f, &truth_now);
          const auto& s = monitor.update(f, t);
          if (t < t_fault) {
            flag = fault::has(s.insensitive, k);
            if (s.latched != 0) ++r.early_latch;
            if (s.latched != 0) monitor.clear();
            continue;
          }
          const double since = t - t_fault;
          ++r.pose_samples;
          r.pose_valid += s.pose_valid;
          if (!detected && (s.detected || s.excluded != 0)) {
            detected = true;
            r.delay_sum += since;
            ++r.detected;
            if (since < 0.0105) ++r.detected_10ms;
            if (since < 0.0505) ++r.detected_50ms;
            if (!flag && since < 0.0105) ++r.unflagged_detected_10ms;
          }
          if (!isolated && s.latched != 0) {
            isolated = true;
            if (s.latched == fault::bit(k)) {
              ++r.isolated_right;
              r.isolation_delay_sum += since;
              if (!flag) ++r.unflagged_isolated;
              if (kinds[ki].kind == sim::FaultKind::bias && kinds[ki].size == 20) ++bias20_channel[k][0];
            } else {
              ++r.isolated_wrong;
            }
          }
          if (s.status == fault::Status::geometrically_insensitive && s.pose_valid && s.covariance_valid) {
            const PositionError pe = position_error(s, truth_now.T_0P, gauge);
            ++r.mix_samples;
            r.mix_error2 += pe.error2;
            r.mix_nees += pe.nees;
            r.mix_tail += pe.nees > 7.815;  // chi-square(3) 95% quantile
          }
          if (isolated && s.latched == fault::bit(k) && s.pose_valid && s.covariance_valid) {
            ++r.ft_samples;
            const PositionError pe = position_error(s, truth_now.T_0P, gauge);
            r.ft_error2 += pe.error2;
            r.ft_nees += pe.nees;
            r.ft_tail += pe.nees > 7.815;
            r.ft_far_tail += pe.nees > 16.27;  // 99.9% quantile
          }
        }
        if (kinds[ki].kind == sim::FaultKind::bias && kinds[ki].size == 20) ++bias20_channel[k][1];
        r.flagged += flag;
        r.unflagged += !flag;
      }
    }
  }

  // --- report ---
  const bool with_model_error = model_error > 0 || !model_note.empty();
  std::printf("## Fault monitor evaluation (%s%s)\n\n", with_model_error ? "model error" : "true model",
              jump_check ? "" : ", jump check off");
  std::printf(
      "Simulated RSI hand controller, 1 kHz, 0.7-count noise (quantised), trajectory over the\n"
      "workspace (+-1.5 in, +-0.6 rad about rest); %d trials per kind and channel (%d per kind);\n"
      "false-alarm probability 1e-7 per sample per test.",
      trials, trials * fault::joint_count);
  if (model_error > 0)
    std::printf(
        " Device simulated from a perturbed model (lengths N(0, %.3g in), angles N(0, %.3g rad));\n"
        "monitor given the nominal model and an edge sigma of %.3g in.",
        model_error, model_error / 4, options.edge_sigma);
  if (!model_note.empty()) std::printf("\n%s", model_note.c_str());
  std::printf("\n\n");
  std::printf(
      "Fault-free run: %.2f h simulated, %ld alarm events (%.2f per hour; raised by the single-sample test %ld,\n"
      "the windowed test %ld), %ld latched isolations.\n",
      sim_hours, alarm_events, double(alarm_events) / sim_hours, sample_events, window_events, latch_events);
  if (nees_n > 0)
    std::printf(
        "Nominal pose: RMS position error %.4f in (maximum likelihood) vs %.4f in (3-3-3 construction);\n"
        "predicted (Cramer-Rao) %.4f in; mean NEES (position, 3 dof) %.3f.\n",
        std::sqrt(ml_error2 / nees_n), std::sqrt(plain_error2 / nees_n), std::sqrt(predicted2 / nees_n),
        nees_sum / nees_n);
  std::printf("Samples flagged geometrically insensitive (%.0f-count bias, %d cycles of evidence, per reading):",
              options.insensitive_bias_counts, options.insensitive_window);
  for (int k = 0; k < fault::joint_count; ++k)
    std::printf(" %s%d %.1f%%", nominal.branches[k / 3].name.c_str(), k % 3 + 1, 100.0 * flagged[k] / samples);
  std::printf("; any reading %.1f%%.\nOf which a bias could be missed within 10 ms:", 100.0 * flagged_any / samples);
  for (int k = 0; k < fault::joint_count; ++k)
    std::printf(" %s%d %.1f%%", nominal.branches[k / 3].name.c_str(), k % 3 + 1, 100.0 * missed[k] / samples);
  std::printf(".\n");
  if (options.windowed) {
    std::printf("Windowed bias statistic (%d cycles) beyond its per-sample", options.window_cycles);
    for (std::size_t l = 0; l < window_levels.size(); ++l)
      std::printf("%s %.0e threshold in %.2e", l == 0 ? "" : ",", window_levels[l],
                  double(window_beyond[l]) / double(samples));
    std::printf(" of the samples (at most the level if honest).\n");
  } else {
    std::printf("Windowed bias test off.\n");
  }
  std::printf("\n");

  std::printf(
      "| fault | trials | flagged at onset | detected <= 10 ms | <= 10 ms, unflagged | <= 50 ms | ever | mean delay "
      "(ms) | "
      "isolated right | wrong | right, unflagged | mean isolation delay (ms) | pose returned | "
      "FT RMS error (in) | FT NEES, > chi2_3(0.95), > chi2_3(0.999) | insensitive: samples, RMS (in), NEES, > "
      "chi2_3(0.95) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  bool ok = alarm_events <= std::max(1.0, sim_hours) * 1.0 + 1;
  for (std::size_t ki = 0; ki < kinds.size(); ++ki) {
    const Row& r = rows[ki];
    const auto pct = [](int a, int b) { return b > 0 ? 100.0 * a / b : 0.0; };
    std::printf(
        "| %s | %d | %.1f%% | %.1f%% | %.1f%% | %.1f%% | %.1f%% | %.1f | %.1f%% | %.1f%% | %.1f%% | %.1f | %.3f%% (%ld "
        "missing) | %.4f | %.2f, %.1f%%, %.2f%% | %ld, %.4f, %.2f, %.1f%% |\n",
        kinds[ki].label, r.trials, pct(r.flagged, r.trials), pct(r.detected_10ms, r.trials),
        pct(r.unflagged_detected_10ms, r.unflagged), pct(r.detected_50ms, r.trials), pct(r.detected, r.trials),
        r.detected > 0 ? 1e3 * r.delay_sum / r.detected : 0.0, pct(r.isolated_right, r.trials),
        pct(r.isolated_wrong, r.trials), pct(r.unflagged_isolated, r.unflagged),
        r.isolated_right > 0 ? 1e3 * r.isolation_delay_sum / r.isolated_right : 0.0,
        r.pose_samples > 0 ? 100.0 * double(r.pose_valid) / double(r.pose_samples) : 0.0, r.pose_samples - r.pose_valid,
        r.ft_samples > 0 ? std::sqrt(r.ft_error2 / double(r.ft_samples)) : 0.0,
        r.ft_samples > 0 ? r.ft_nees / double(r.ft_samples) : 0.0,
        r.ft_samples > 0 ? 100.0 * double(r.ft_tail) / double(r.ft_samples) : 0.0,
        r.ft_samples > 0 ? 100.0 * double(r.ft_far_tail) / double(r.ft_samples) : 0.0, r.mix_samples,
        r.mix_samples > 0 ? std::sqrt(r.mix_error2 / double(r.mix_samples)) : 0.0,
        r.mix_samples > 0 ? r.mix_nees / double(r.mix_samples) : 0.0,
        r.mix_samples > 0 ? 100.0 * double(r.mix_tail) / double(r.mix_samples) : 0.0);
    if (kinds[ki].size >= 20 && kinds[ki].kind == sim::FaultKind::bias)
      ok = ok && r.detected_10ms == r.trials && r.isolated_wrong == 0;
    ok = ok && r.pose_valid == r.pose_samples;
  }
  std::printf("\nBias 20 counts, correct isolation by channel:");
  for (int k = 0; k < fault::joint_count; ++k)
    std::printf(" %s%d %d/%d", nominal.branches[k / 3].name.c_str(), k % 3 + 1, bias20_channel[k][0],
                bias20_channel[k][1]);
  std::printf("\n");
  if (check && !ok) {
    std::fprintf(stderr, "eval_monitor: targets not met\n");
    return 1;
  }
  return 0;
}
