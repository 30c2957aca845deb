// SPDX-License-Identifier: BSD-3-Clause
// Evaluation of the streamed estimate against simulator truth on the simulated RSI hand
// controller (1 kHz, 0.7-count noise, the smooth random trajectory over the workspace): the
// estimator's filtered pose and covariance (estimation/pose_filter.hpp) beside the peer, the
// closed form on 5-sample moving-averaged readings (Estimator::closed_form_pose(), the same
// run). Two runs: fault-free, and with a fault every 20 s (a kind and channel in turn,
// 5 s long, the operator's clear 2 s after). Writes a Markdown table to stdout.
//
//   eval_estimator [--minutes M] [--seed K] [--acceleration-noise X] [--angular-noise X] [--check]
//
// --minutes: length of each run (default 10). --check: exit 1 unless the targets hold in
// both runs: mean NEES of the position and of the orientation block each in 2.5..3.5, a lag
// and an RMS position error no worse than the peer's, and at most 0.2% of samples beyond
// chi-square(3)'s 99.9% point (16.27) in each block. The error and tail of each fault kind,
// and of each phase of the fault episodes, go to stderr.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "parakin/drivers/sim.hpp"
#include "parakin/estimation/estimator.hpp"
#include "parakin/model/builtin.hpp"

using namespace parakin;

namespace {

constexpr double metres_per_inch = 0.0254;
constexpr double chi2_3_999 = 16.266;  // chi-square(3) 99.9% point
constexpr int max_shift = 20;          // lag search, samples each way

/// One estimator's positions (m), with the truth, over a run.
struct Track {
  std::vector<Vector3<double>> p;
  std::vector<double> error2_at, nees_p_at, nees_R_at;  ///< per scored sample: squared error (m²), NEES p, NEES R
  double nees_p = 0, nees_R = 0, error2 = 0, angle2 = 0;
  long scored = 0, with_covariance = 0, tail_p = 0, tail_R = 0;

  void add(const Pose<double>& T, const Pose<double>& truth, const Eigen::Matrix<double, 6, 6>* C) {
    p.push_back(metres_per_inch * T.p);
    const Vector3<double> dp = metres_per_inch * (truth.p - T.p);
    const Eigen::AngleAxisd aa(Matrix3<double>(truth.R * T.R.transpose()));
    const Vector3<double> dtheta = aa.angle() * aa.axis();
    error2 += dp.squaredNorm();
    error2_at.push_back(dp.squaredNorm());
    nees_p_at.push_back(0);
    nees_R_at.push_back(0);
    angle2 += dtheta.squaredNorm();
    ++scored;
    if (!C) return;
    const Matrix3<double> Cp = metres_per_inch * metres_per_inch * C->topLeftCorner<3, 3>();
    const double np = dp.dot(Cp.ldlt().solve(dp));
    const double nR = dtheta.dot(C->bottomRightCorner<3, 3>().ldlt().solve(dtheta));
    nees_p += np;
    nees_R += nR;
    tail_p += np > chi2_3_999;
    tail_R += nR > chi2_3_999;
    nees_p_at.back() = np;
    nees_R_at.back() = nR;
    ++with_covariance;
  }
};

struct Result {
  double rms_mm = 0, rms_deg = 0, lag_ms = 0, rms_at_lag_mm = 0;
  double nees_p = 0, nees_R = 0, tail_p = 0, tail_R = 0;  // tails as fractions
  bool has_covariance = false;
};

/// The time shift (samples, parabolic between the best integers) that best aligns the
/// streamed positions with the truth: est[n] ~ truth[n - lag].
Result summarise(const Track& t, const std::vector<Vector3<double>>& truth, const std::vector<char>& scored,
                 double rate_hz) {
  Result r;
  r.rms_mm = 1e3 * std::sqrt(t.error2 / double(t.scored));
  r.rms_deg = 180 / Constants<double>::pi() * std::sqrt(t.angle2 / double(t.scored));
  std::vector<double> ms(2 * max_shift + 1);
  for (int s = -max_shift; s <= max_shift; ++s) {
    double sum = 0;
    long n = 0;
    for (std::size_t k = max_shift; k + max_shift < truth.size(); ++k)
      if (scored[k]) {
        sum += (t.p[k] - truth[std::size_t(long(k) - s)]).squaredNorm();
        ++n;
      }
    ms[std::size_t(s + max_shift)] = sum / double(n);
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k < ms.size(); ++k)
    if (ms[k] < ms[best]) best = k;
  double offset = 0;
  if (best > 0 && best + 1 < ms.size()) {
    const double a = ms[best - 1], b = ms[best], c = ms[best + 1];
    if (a - 2 * b + c > 0) offset = 0.5 * (a - c) / (a - 2 * b + c);
  }
  r.lag_ms = 1e3 * (double(best) - max_shift + offset) / rate_hz;
  r.rms_at_lag_mm = 1e3 * std::sqrt(ms[best]);
  if (t.with_covariance > 0) {
    r.has_covariance = true;
    const double n = double(t.with_covariance);
    r.nees_p = t.nees_p / n;
    r.nees_R = t.nees_R / n;
    r.tail_p = double(t.tail_p) / n;
    r.tail_R = double(t.tail_R) / n;
  }
  return r;
}

struct Run {
  Result filtered, peer;
  long cycles = 0, scored = 0, restarts = 0;
  std::uint64_t filter_restarts = 0;
};

Run run(double minutes, std::uint64_t seed, bool faults, const estimation::Settings& settings) {
  const Model<double> truth_model = rsi_nominal_model();
  drivers::SimOptions o;
  o.seed = seed;
  const double duration_s = 60 * minutes;
  std::vector<double> clear_at;
  if (faults) {
    // A fault every 20 s, 5 s long, from 10 s: kinds and channels in turn.
    const sim::FaultKind kinds[] = {sim::FaultKind::bias, sim::FaultKind::stuck, sim::FaultKind::drift,
                                    sim::FaultKind::open, sim::FaultKind::noise_burst};
    const double sizes[] = {30, 0, 20, 1, 10};
    int n = 0;
    for (double t = 10; t + 8 < duration_s; t += 20, ++n) {
      sim::Fault f;
      f.kind = kinds[n % 5];
      f.size = sizes[n % 5];
      f.channel = truth_model.branches[n % 3].sensors[(n / 3) % 3].channel;
      f.at_s = t;
      f.for_s = 5;
      o.faults.push_back(f);
      clear_at.push_back(t + 7);
    }
  }
  drivers::SimSource sim(truth_model, o);
  estimation::EstimatorModel<double> model(truth_model, settings);
  estimation::Estimator<double> estimator(settings);
  estimator.set_model(&model);
  const auto cycles = std::size_t(std::llround(duration_s * o.rate_hz));
  Track filtered, peer;
  filtered.p.reserve(cycles);
  peer.p.reserve(cycles);
  std::vector<Vector3<double>> truth_p;
  truth_p.reserve(cycles);
  std::vector<char> scored(cycles, 0);
  Run r;
  std::size_t next_clear = 0;
  std::vector<char> phase_at;  // per scored sample: episode phase (phase_names)
  std::vector<char> kind_at;
  int episode = -1;
  bool episode_alarmed = false;
  device::Frame f;
  for (std::size_t k = 0; k < cycles; ++k) {
    const double t = double(k) / o.rate_hz;
    if (next_clear < clear_at.size() && t >= clear_at[next_clear]) {
      estimator.reset();
      ++next_clear;
    }
    sim.read(0, f);
    const estimation::Estimate<double>& e = estimator.step(f);
    const Pose<double> T_true = sim.truth().T_0P * truth_model.T_PE;
    truth_p.push_back(metres_per_inch * T_true.p);
    const bool has_covariance = e.covariance(0, 0) > 0;
    // Scored: a fresh valid pose, after the first second (the filters filling).
    const bool score = e.fresh && (e.flags & stream::flag::pose_valid) && t >= 1;
    scored[k] = score;
    if (score && faults) {
      int in = -1;
      for (std::size_t i = 0; i < o.faults.size(); ++i)
        if (t >= o.faults[i].at_s && t < o.faults[i].at_s + 7.5) in = int(i);
      if (in != episode) {
        episode = in;
        episode_alarmed = false;
      }
      char ph = 0;
      const bool active = in >= 0 && t < o.faults[std::size_t(in)].at_s + o.faults[std::size_t(in)].for_s;
      const bool aside = e.isolated_channel >= 0 || e.health.latched_channels != 0;
      const bool alarm = e.health.detected || e.health.status != fault::Status::consistent;
      if (in >= 0) {
        if (active) {
          if (aside)
            ph = 4;
          else if (alarm)
            ph = 2;
          else
            ph = episode_alarmed ? 3 : 1;
        } else {
          ph = aside ? 5 : 6;
        }
        episode_alarmed = episode_alarmed || alarm || aside;
      }
      phase_at.push_back(ph);
      kind_at.push_back(char(in >= 0 ? in % 5 : -1));
    }
    if (score) {
      filtered.add(e.T_0E, T_true, has_covariance ? &e.covariance : nullptr);
      peer.add(estimator.closed_form_pose(), T_true, nullptr);
      ++r.scored;
    } else {
      filtered.p.push_back(metres_per_inch * e.T_0E.p);
      peer.p.push_back(metres_per_inch * estimator.closed_form_pose().p);
    }
    r.restarts += !has_covariance;
  }
  if (faults) {
    // Per fault kind: RMS of both and the filtered tail, over the fault and the 2 s after.
    const char* names[] = {"bias", "stuck", "drift", "open", "noise"};
    double e_f[5] = {}, e_p[5] = {};
    long n[5] = {}, tail[5] = {};
    std::size_t j = 0;
    for (std::size_t k = 0; k < cycles; ++k) {
      if (!scored[k]) continue;
      const double t = double(k) / o.rate_hz;
      for (std::size_t i = 0; i < o.faults.size(); ++i)
        if (t >= o.faults[i].at_s && t < o.faults[i].at_s + 7) {
          const std::size_t kind = i % 5;
          e_f[kind] += filtered.error2_at[j];
          e_p[kind] += peer.error2_at[j];
          tail[kind] += std::max(filtered.nees_p_at[j], filtered.nees_R_at[j]) > chi2_3_999;
          ++n[kind];
        }
      ++j;
    }
    for (int i = 0; i < 5; ++i)
      if (n[i])
        std::fprintf(stderr, "  %s: %ld samples, RMS filtered %.4f mm, peer %.4f mm, tail %ld\n", names[i], n[i],
                     1e3 * std::sqrt(e_f[i] / double(n[i])), 1e3 * std::sqrt(e_p[i] / double(n[i])), tail[i]);
  }
  if (faults) {
    // Per episode phase and fault kind: samples, tails (position, orientation), mean NEES and
    // the sum of squared position error, filtered minus peer (mm², over the run's samples).
    const char* phase_names[] = {"clean",     "undetected",       "alarm",        "quiet after alarm",
                                 "set aside", "ended, set aside", "ended, in use"};
    const char* kind_names[] = {"bias", "stuck", "drift", "open", "noise"};
    for (int ph = 0; ph < 7; ++ph)
      for (int kind = -1; kind < 5; ++kind) {
        long n = 0, tp = 0, tR = 0;
        double np = 0, nR = 0, ef = 0, ep = 0;
        for (std::size_t j = 0; j < phase_at.size(); ++j) {
          if (phase_at[j] != ph || (kind >= 0 && kind_at[j] != kind)) continue;
          ++n;
          tp += filtered.nees_p_at[j] > chi2_3_999;
          tR += filtered.nees_R_at[j] > chi2_3_999;
          np += filtered.nees_p_at[j];
          nR += filtered.nees_R_at[j];
          ef += filtered.error2_at[j];
          ep += peer.error2_at[j];
        }
        if (n == 0 || (ph == 0 && kind >= 0)) continue;
        std::fprintf(stderr,
                     "  phase %-17s %-5s %7ld samples, tail %5ld / %5ld, NEES %7.2f / %7.2f, RMS %.4f / %.4f mm, "
                     "excess %+.5f mm²\n",
                     phase_names[ph], kind >= 0 ? kind_names[kind] : "all", n, tp, tR, np / double(n), nR / double(n),
                     1e3 * std::sqrt(ef / double(n)), 1e3 * std::sqrt(ep / double(n)),
                     1e6 * (ef - ep) / double(phase_at.size()));
      }
  }
  r.cycles = long(cycles);
  r.filter_restarts = estimator.pose_filter().restarts();
  r.filtered = summarise(filtered, truth_p, scored, o.rate_hz);
  r.peer = summarise(peer, truth_p, scored, o.rate_hz);
  return r;
}

void print_row(const char* label, const char* estimate, const Result& r) {
  std::printf("| %s | %s | %.4f | %.4f | %.2f | %.4f |", label, estimate, r.rms_mm, r.rms_deg, r.lag_ms,
              r.rms_at_lag_mm);
  if (r.has_covariance)
    std::printf(" %.2f | %.2f | %.3f%% | %.3f%% |\n", r.nees_p, r.nees_R, 100 * r.tail_p, 100 * r.tail_R);
  else
    std::printf(" - | - | - | - |\n");
}

/// Every target, in both runs.
bool targets_hold(const Run& r) {
  const Result& f = r.filtered;
  const bool nees = f.has_covariance && f.nees_p >= 2.5 && f.nees_p <= 3.5 && f.nees_R >= 2.5 && f.nees_R <= 3.5;
  const bool tails = f.tail_p <= 0.002 && f.tail_R <= 0.002;
  return nees && tails && f.rms_mm <= r.peer.rms_mm && std::abs(f.lag_ms) <= std::abs(r.peer.lag_ms);
}

double number(const char* flag, const char* text) {
  char* end = nullptr;
  const double x = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(x)) {
    std::fprintf(stderr, "eval_estimator: %s: not a number (\"%s\")\n", flag, text);
    std::exit(2);
  }
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 10;
  std::uint64_t seed = 1;
  bool check = false;
  estimation::Settings settings;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--check")
      check = true;
    else if (a == "--minutes" && has_value)
      minutes = number("--minutes", argv[++i]);
    else if (a == "--seed" && has_value)
      seed = std::uint64_t(number("--seed", argv[++i]));
    else if (a == "--acceleration-noise" && has_value)
      settings.acceleration_noise_m = number(a.c_str(), argv[++i]);
    else if (a == "--angular-noise" && has_value)
      settings.angular_acceleration_noise = number(a.c_str(), argv[++i]);
    else {
      std::fprintf(stderr, "eval_estimator: unknown or incomplete argument \"%s\"\n", a.c_str());
      return 2;
    }
  }
  if (!(minutes > 0 && minutes <= 600)) {
    std::fprintf(stderr, "eval_estimator: --minutes: %g is not in (0, 600]\n", minutes);
    return 2;
  }
  if (const std::string why = estimation::invalid_reason(settings); !why.empty()) {
    std::fprintf(stderr, "eval_estimator: %s\n", why.c_str());
    return 2;
  }
  std::printf(
      "Simulated RSI hand controller, 1 kHz, 0.7-count noise, %.1f min per run, seed %llu; "
      "acceleration noise %g m/s^1.5, angular %g rad/s^1.5.\n\n",
      minutes, (unsigned long long)seed, settings.acceleration_noise_m, settings.angular_acceleration_noise);
  std::printf(
      "| run | estimate | RMS position error (mm) | RMS orientation error (deg) | lag (ms) | "
      "RMS at that lag (mm) | mean NEES position | mean NEES orientation | beyond 99.9%% position | "
      "beyond 99.9%% orientation |\n|---|---|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  for (const bool faults : {false, true}) {
    const Run r = run(minutes, seed, faults, settings);
    const char* label = faults ? "faults" : "fault-free";
    print_row(label, "filtered (streamed)", r.filtered);
    print_row(label, "peer: 5-sample average + closed form", r.peer);
    std::fprintf(stderr, "%s: %ld cycles, %ld scored, %ld without a covariance, %llu filter restarts\n", label,
                 r.cycles, r.scored, r.restarts, (unsigned long long)r.filter_restarts);
    ok = ok && targets_hold(r);
  }
  if (check && !ok) {
    std::fprintf(stderr, "eval_estimator: a target does not hold (table above)\n");
    return 1;
  }
  return 0;
}
