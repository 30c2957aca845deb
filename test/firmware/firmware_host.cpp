// SPDX-License-Identifier: BSD-3-Clause
// Host side of the emulator test (firmware_qemu).
//   firmware_host sequence OUT        writes the frame sequence: simulated nominal motion of
//                                     the RSI device at 1 kHz with a drifting pot from mid-run
//   firmware_host compare COUNTS LOG  runs the same frames through the double estimator
//                                     and compares every cycle of the image's output
// The image's lines (emulated_run.cpp), fields separated by one space, floats as IEEE bits:
//   K <loop iterations> <instructions counted>
//   M <sizeof Estimator> <sizeof Monitor> <sizeof EstimatorModel> <heap bytes of the set-up>
//   C <cycle> <instructions> <soft-double calls> <stack bytes> <flags> <isolated channel>
//     <modes> <mode> <status> <detected> <latched channels> <p x3> <R x9 row-major>
//     <covariance diagonal x6> <v x3> <w x3> <statistic> <threshold> <window statistic>
//     <conditioning>
//   D <routine> <calls over the run>
//   S <return address> <calls from there over the run>
// Exit 1 on a disagreement beyond the stated tolerances, 2 on bad input.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimation_cycle.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/sim/device.hpp"

namespace {

using namespace parakin;

constexpr int cycles = 1000;  // 1 s at 1 kHz
constexpr double rate_hz = 1000;
// A pot drifting at 200 counts/s (0.2 counts a sample: no jump for the hardware checks):
// the windowed test's alarm, evidence building, the geometrically insensitive episode and
// the isolation all come in the first 50 ms; then the reading is latched.
constexpr int fault_channel = 22;  // branch B, joint 2
constexpr double fault_drift_counts_per_s = 200;
constexpr double fault_at_s = 0.5;

// Tolerances (justified in README.md): float's unit roundoff 6e-8 on the ~12 in of links
// of a branch gives ~1e-6 in per evaluation; the Gauss-Newton pose amplifies it by the
// readings' conditioning (sigma of the pose / sigma of the readings, up to ~30 here), and
// the pose filter averages over its time constant.
constexpr double position_tolerance = 1e-4;    // in: a hundredth of the pose's own noise
constexpr double rotation_tolerance = 1e-4;    // rad
constexpr double covariance_tolerance = 1e-2;  // relative, each diagonal entry
constexpr double velocity_tolerance = 1e-2;    // in/s and rad/s
// A statistic within this relative margin of its threshold may fall either side of it in
// float: its float error is a few 1e-4 relative (README.md).
constexpr double threshold_margin = 1e-2;

// Targets (issue: maximum over the sequence).
constexpr long agree_target = 50000, any_target = 110000;

int bad_input(const std::string& what) {
  std::fprintf(stderr, "firmware_host: %s\n", what.c_str());
  return 2;
}

int write_sequence(const char* path) {
  const Model<double> truth = rsi_nominal_model();
  sim::DeviceSimulator device(truth, sim::Trajectory(sim::rsi_workspace(), 17), sim::SensorOptions{}, 17);
  sim::Fault f;
  f.channel = fault_channel;
  f.kind = sim::FaultKind::drift;
  f.size = fault_drift_counts_per_s;
  f.at_s = fault_at_s;
  device.sensors().add_fault(f);
  std::FILE* out = std::fopen(path, "wb");
  if (!out) return bad_input(std::string("cannot write ") + path);
  for (int k = 0; k < cycles; ++k) {
    device::Frame frame;
    device.sample(k / rate_hz, std::uint64_t(k), frame);
    firmware::Sample s;  // the MCU's frame: float counts (whole counts, exact in float)
    s.seq = frame.seq;
    s.t_mono_ns = frame.t_mono_ns;
    s.status = frame.status;
    for (int ch = 0; ch < device::max_channels; ++ch)
      s.counts[std::size_t(ch)] = float(std::round(frame.counts[std::size_t(ch)]));
    std::fwrite(&s, sizeof s, 1, out);
  }
  std::fclose(out);
  std::printf("firmware_host: %d cycles at %.0f Hz (seed 17), drift of %+.0f counts/s on channel %d from %.1f s: %s\n",
              cycles, rate_hz, fault_drift_counts_per_s, fault_channel, fault_at_s, path);
  return 0;
}

float from_bits(const std::string& hex) {
  const std::uint32_t b = std::uint32_t(std::stoul(hex, nullptr, 16));
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

struct TargetCycle {
  int cycle = 0;
  long instructions = 0, soft_double = 0, stack = 0;
  unsigned flags = 0, modes = 0;
  int isolated = -1, mode = 0, status = 0, detected = 0;
  unsigned long latched = 0;
  Vector3<double> p, v, w;
  Matrix3<double> R;
  Eigen::Matrix<double, 6, 1> covariance;
  double statistic = 0, threshold = 0, window_statistic = 0, conditioning = 0;
};

bool parse_cycle(const std::string& line, TargetCycle& c) {
  std::istringstream in(line.substr(2));
  std::string h[28];
  in >> c.cycle >> c.instructions >> c.soft_double >> c.stack >> c.flags >> c.isolated >> c.modes >> c.mode >>
      c.status >> c.detected >> c.latched;
  for (std::string& x : h) in >> x;
  if (!in) return false;
  for (int k = 0; k < 3; ++k) c.p[k] = from_bits(h[k]);
  for (int k = 0; k < 9; ++k) c.R(k / 3, k % 3) = from_bits(h[3 + k]);
  for (int k = 0; k < 6; ++k) c.covariance[k] = from_bits(h[12 + k]);
  for (int k = 0; k < 3; ++k) c.v[k] = from_bits(h[18 + k]);
  for (int k = 0; k < 3; ++k) c.w[k] = from_bits(h[21 + k]);
  c.statistic = from_bits(h[24]);
  c.threshold = from_bits(h[25]);
  c.window_statistic = from_bits(h[26]);
  c.conditioning = from_bits(h[27]);
  return true;
}

bool near_threshold(double statistic, double threshold) {
  return std::abs(statistic - threshold) <= threshold_margin * threshold;
}

/// Whether the closed form on the estimator's moving-averaged readings (those the monitor
/// did not set aside) has a mode whose RMS edge residual lies within the margin of the miss
/// tolerance: float may keep or drop that mode (the estimator's mode count).
bool mode_near_miss_tolerance(const estimation::Estimator<double>& estimator,
                              const estimation::EstimatorModel<double>& model) {
  const Model<double>& m = model.model();
  const estimation::SensorCounts& counts = estimator.filtered_counts();
  const fault::JointMask excluded = model.monitor->status().excluded;
  Joints<double> q{};
  Sensed sensed{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      sensed[i][j] = !fault::has(excluded, 3 * i + j) && std::isfinite(counts[i][j]);
      q[i][j] = sensed[i][j] ? device::joint_value(m.branches[i].sensors[j], counts[i][j]) : 0.0;
    }
  if (sensing_case(sensed) == SensingCase::s333 || sensing_case(sensed) == SensingCase::invalid) return false;
  FdpOptions<double> wide = model.fdp;
  wide.miss_tolerance = (1 + threshold_margin) * model.fdp.miss_tolerance;
  FdpResult<double> r;
  fdp(m, model.data(), q, sensed, r, wide);
  for (const FdpSolution<double>& s : r.solutions)
    if (near_threshold(s.residual, model.fdp.miss_tolerance)) return true;
  return false;
}

/// The double frame of the image's float one (whole counts: the same values).
device::Frame to_double(const firmware::Sample& s) {
  device::Frame f;
  f.seq = s.seq;
  f.t_mono_ns = s.t_mono_ns;
  f.status = s.status;
  for (int ch = 0; ch < device::max_channels; ++ch) f.counts[std::size_t(ch)] = double(s.counts[std::size_t(ch)]);
  return f;
}

int compare(const char* counts_path, const char* log_path) {
  std::ifstream log(log_path);
  if (!log) return bad_input(std::string("cannot read ") + log_path);
  std::FILE* counts = std::fopen(counts_path, "rb");
  if (!counts) return bad_input(std::string("cannot read ") + counts_path);

  const estimation::Settings settings = firmware::settings();
  estimation::EstimatorModel<double> model(rsi_nominal_model(), settings);
  estimation::Estimator<double> estimator(settings);
  estimator.set_model(&model);
  const fault::Monitor<double>& monitor = *model.monitor;
  const double window_threshold = monitor.window_threshold();

  std::vector<std::pair<long, long>> loops;
  int line_no = 0, compared = 0, near = 0, near_differ = 0, flag_mismatch = 0, pose_mismatch = 0, poses = 0;
  long max_agree = 0, max_any = 0, max_soft = 0, soft_total = 0, max_stack = 0;
  int max_agree_cycle = -1, max_any_cycle = -1;
  double worst_p = 0, worst_r = 0, worst_stat = 0, worst_cov = 0, worst_v = 0;
  std::string line, routines, sizes;
  while (std::getline(log, line)) {
    ++line_no;
    if (line.rfind("K ", 0) == 0) {
      long n = 0, counted = 0;
      if (std::sscanf(line.c_str(), "K %ld %ld", &n, &counted) != 2)
        return bad_input(std::string(log_path) + ":" + std::to_string(line_no) + ": malformed K line");
      loops.emplace_back(n, counted);
      continue;
    }
    if (line.rfind("M ", 0) == 0) {
      unsigned e = 0, m = 0, em = 0, heap = 0;
      if (std::sscanf(line.c_str(), "M %u %u %u %u", &e, &m, &em, &heap) == 4)
        sizes = "Estimator<float> " + std::to_string(e) + " bytes, Monitor<float> " + std::to_string(m) +
                " (two: the live one and the rehearsal copy), EstimatorModel<float> " + std::to_string(em) +
                "; heap in use after the set-up " + std::to_string(heap) + " bytes";
      continue;
    }
    if (line.rfind("D ", 0) == 0) {
      routines += " " + line.substr(2);
      continue;
    }
    if (line.rfind("S ", 0) == 0) continue;  // calling addresses: run_on_qemu.sh names them
    if (line.rfind("C ", 0) != 0) {
      std::printf("image: %s\n", line.c_str());
      continue;
    }
    TargetCycle t;
    if (!parse_cycle(line, t))
      return bad_input(std::string(log_path) + ":" + std::to_string(line_no) + ": malformed cycle line");
    firmware::Sample sample;
    if (std::fread(&sample, sizeof sample, 1, counts) != 1 || t.cycle != compared)
      return bad_input(std::string(log_path) + ":" + std::to_string(line_no) + ": cycle " + std::to_string(t.cycle) +
                       " has no sample " + std::to_string(compared) + " in " + counts_path);
    ++compared;
    const estimation::Estimate<double>& d = firmware::estimation_cycle(estimator, to_double(sample));
    const fault::MonitorStatus<double>& m = monitor.status();

    const bool agree = (t.flags & stream::flag::fault_detected) == 0 && t.status == int(fault::Status::consistent);
    if (agree && t.instructions > max_agree) max_agree = t.instructions, max_agree_cycle = t.cycle;
    if (t.instructions > max_any) max_any = t.instructions, max_any_cycle = t.cycle;
    max_soft = std::max(max_soft, t.soft_double);
    soft_total += t.soft_double;
    max_stack = std::max(max_stack, t.stack);
    if (m.threshold > 0) worst_stat = std::max(worst_stat, std::abs(t.statistic - m.statistic) / m.threshold);

    const estimation::Health& hd = d.health;
    const bool flags_equal = t.flags == d.flags && t.isolated == d.isolated_channel && t.modes == d.modes &&
                             t.mode == int(hd.mode) && t.status == int(hd.status) && t.detected == int(hd.detected) &&
                             t.latched == hd.latched_channels;
    const bool excused = near_threshold(m.statistic, m.threshold) ||
                         (m.window_statistic > 0 && near_threshold(m.window_statistic, window_threshold)) ||
                         near_threshold(hd.conditioning, settings.near_uncertainty) ||
                         near_threshold(hd.conditioning, settings.near_uncertainty_clear) ||
                         mode_near_miss_tolerance(estimator, model);
    near += excused;
    near_differ += excused && !flags_equal;
    if (!flags_equal && !excused) {
      ++flag_mismatch;
      std::printf(
          "cycle %d: differ: float flags %#x isolated %d modes %u mode %s status %s detected %d latched %#lx"
          " | double flags %#x isolated %d modes %u mode %s status %s detected %d latched %#x"
          " (statistic %.4g / %.4g)\n",
          t.cycle, t.flags, t.isolated, t.modes, fault::to_string(fault::Mode(t.mode)),
          fault::to_string(fault::Status(t.status)), t.detected, t.latched, unsigned(d.flags), d.isolated_channel,
          unsigned(d.modes), fault::to_string(hd.mode), fault::to_string(hd.status), int(hd.detected),
          hd.latched_channels, m.statistic, m.threshold);
    }
    if ((t.flags & d.flags & stream::flag::pose_valid) != 0) {
      ++poses;
      const double dp = (t.p - d.T_0E.p).norm();
      const double dr = Eigen::AngleAxisd(Matrix3<double>(t.R.transpose() * d.T_0E.R)).angle();
      double dc = 0;
      for (int k = 0; k < 6; ++k) {
        const double c = d.covariance(k, k);
        dc = std::max(dc, c > 0 ? std::abs(t.covariance[k] - c) / c : std::abs(t.covariance[k]));
      }
      const double dv = std::max((t.v - d.v_0).norm(), (t.w - d.w_0).norm());
      worst_p = std::max(worst_p, dp);
      worst_r = std::max(worst_r, dr);
      worst_cov = std::max(worst_cov, dc);
      worst_v = std::max(worst_v, dv);
      if (!(dp <= position_tolerance && dr <= rotation_tolerance && dc <= covariance_tolerance &&
            dv <= velocity_tolerance)) {
        ++pose_mismatch;
        std::printf("cycle %d: estimate differs by %.3g in, %.3g rad, covariance %.3g relative, velocity %.3g\n",
                    t.cycle, dp, dr, dc, dv);
      }
    }
  }
  std::fclose(counts);
  if (compared != cycles)
    return bad_input(std::string(log_path) + ": " + std::to_string(compared) + " cycles, expected " +
                     std::to_string(cycles));
  if (loops.size() != 2) return bad_input(std::string(log_path) + ": expected two K lines (known loop)");

  // The known loop runs 2 n + 1 instructions: the difference of two runs is 2 dn exactly.
  const long executed = 2 * (loops[1].first - loops[0].first), counted = loops[1].second - loops[0].second;
  const bool clock_ok = std::abs(counted - executed) <= 80;
  std::printf(
      "instruction clock (SysTick at 25 MHz on QEMU's icount clock, 1 ns per instruction: 40 per tick): "
      "known_loop(%ld) - known_loop(%ld) = %ld instructions executed, %ld counted (%+ld; resolution 40)%s\n",
      loops[1].first, loops[0].first, executed, counted, counted - executed, clock_ok ? "" : "  DISAGREES");
  std::printf(
      "instructions per cycle: all readings agree max %ld (cycle %d; target %ld: %s), any cycle max %ld "
      "(cycle %d; target %ld: %s); at 168 MHz, 1-1.5 cycles per instruction: %.0f-%.0f us\n",
      max_agree, max_agree_cycle, agree_target, max_agree <= agree_target ? "met" : "NOT met", max_any, max_any_cycle,
      any_target, max_any <= any_target ? "met" : "NOT met", max_any / 168.0, 1.5 * max_any / 168.0);
  std::printf("soft-double calls per cycle: max %ld, %ld over %d cycles (target 0: %s)%s%s\n", max_soft, soft_total,
              compared, max_soft == 0 ? "met" : "NOT met", routines.empty() ? "" : "; by routine:", routines.c_str());
  std::printf("stack of the cycle (painted): %ld bytes\n", max_stack);
  if (!sizes.empty()) std::printf("RAM: %s\n", sizes.c_str());
  std::printf(
      "estimates compared: %d; largest difference %.3g in (tolerance %.0e), %.3g rad (tolerance %.0e), "
      "covariance %.3g relative (tolerance %.0e), velocity %.3g in/s or rad/s (tolerance %.0e); "
      "parity statistic's float error up to %.3g of its threshold\n",
      poses, worst_p, position_tolerance, worst_r, rotation_tolerance, worst_cov, covariance_tolerance, worst_v,
      velocity_tolerance, worst_stat);
  std::printf(
      "flags, isolated channel, modes: %d of %d cycles differ outside the margin; %d cycles have a statistic, "
      "conditioning or mode residual within %.0f%% of its threshold, %d of them differ (excused there)\n",
      flag_mismatch, compared, near, 100 * threshold_margin, near_differ);
  const bool ok = clock_ok && flag_mismatch == 0 && pose_mismatch == 0;
  std::printf("firmware_qemu: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "sequence") return write_sequence(argv[2]);
  if (argc == 4 && std::string(argv[1]) == "compare") return compare(argv[2], argv[3]);
  return bad_input("usage: firmware_host sequence OUT | compare COUNTS LOG");
}
