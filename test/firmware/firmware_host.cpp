// SPDX-License-Identifier: BSD-3-Clause
// Host side of the emulator test (firmware_qemu).
//   firmware_host sequence OUT        writes the counts sequence: simulated nominal motion of
//                                     the RSI device at 1 kHz with a bias injected mid-run
//   firmware_host compare COUNTS LOG  runs the same sequence through the double estimation
//                                     cycle and compares every cycle of the image's output
// The image's lines (emulated_run.cpp), fields separated by one space, floats as IEEE bits:
//   K <loop iterations> <instructions counted>
//   C <cycle> <instructions> <soft-double calls> <stack bytes> <mode> <status> <detected>
//     <isolated> <excluded> <latched> <insensitive> <pose valid> <p x3> <R x9 row-major>
//     <statistic> <threshold> <window statistic>
//   D <routine> <calls over the run>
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

constexpr int cycles = 1000;     // 1 s at 1 kHz
constexpr double rate_hz = 1000;
constexpr int fault_channel = 22;  // branch B, joint 2
constexpr double fault_bias_counts = 25;
constexpr double fault_at_s = 0.5;

// Tolerances (justified in README.md): float's unit roundoff 6e-8 on the ~12 in of links
// of a branch gives ~1e-6 in per evaluation; the Gauss-Newton pose amplifies it by the
// readings' conditioning (sigma of the pose / sigma of the readings, up to ~30 here).
constexpr double position_tolerance = 1e-4;  // in: a hundredth of the pose's own noise
constexpr double rotation_tolerance = 1e-4;  // rad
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
  f.kind = sim::FaultKind::bias;
  f.size = fault_bias_counts;
  f.at_s = fault_at_s;
  device.sensors().add_fault(f);
  std::FILE* out = std::fopen(path, "wb");
  if (!out) return bad_input(std::string("cannot write ") + path);
  for (int k = 0; k < cycles; ++k) {
    device::Frame frame;
    device.sample(k / rate_hz, std::uint64_t(k), frame);
    firmware::Sample s;
    s.t_ns = frame.t_mono_ns;
    for (int ch = 0; ch < device::max_channels; ++ch) {
      if (frame.status[std::size_t(ch)] != device::ChannelStatus::ok) continue;
      s.counts[std::size_t(ch)] = std::uint16_t(std::lround(frame.counts[std::size_t(ch)]));
      s.fresh |= 1u << ch;
    }
    std::fwrite(&s, sizeof s, 1, out);
  }
  std::fclose(out);
  std::printf("firmware_host: %d cycles at %.0f Hz (seed 17), bias of %+.0f counts on channel %d from %.1f s: %s\n",
              cycles, rate_hz, fault_bias_counts, fault_channel, fault_at_s, path);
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
  int mode = 0, status = 0, detected = 0, isolated = 0, excluded = 0, latched = 0, insensitive = 0, pose_valid = 0;
  Vector3<double> p;
  Matrix3<double> R;
  double statistic = 0, threshold = 0, window_statistic = 0;
};

bool parse_cycle(const std::string& line, TargetCycle& c) {
  std::istringstream in(line.substr(2));
  std::string h[15];
  in >> c.cycle >> c.instructions >> c.soft_double >> c.stack >> c.mode >> c.status >> c.detected >> c.isolated >>
      c.excluded >> c.latched >> c.insensitive >> c.pose_valid;
  for (std::string& x : h) in >> x;
  if (!in) return false;
  for (int k = 0; k < 3; ++k) c.p[k] = from_bits(h[k]);
  for (int k = 0; k < 9; ++k) c.R(k / 3, k % 3) = from_bits(h[3 + k]);
  c.statistic = from_bits(h[12]);
  c.threshold = from_bits(h[13]);
  c.window_statistic = from_bits(h[14]);
  return true;
}

bool near_threshold(double statistic, double threshold) {
  return std::abs(statistic - threshold) <= threshold_margin * threshold;
}

int compare(const char* counts_path, const char* log_path) {
  std::ifstream log(log_path);
  if (!log) return bad_input(std::string("cannot read ") + log_path);
  std::FILE* counts = std::fopen(counts_path, "rb");
  if (!counts) return bad_input(std::string("cannot read ") + counts_path);

  const Model<double> model = rsi_nominal_model();
  fault::Monitor<double> monitor(model, firmware::monitor_options());
  const double window_threshold = monitor.window_threshold();

  std::vector<std::pair<long, long>> loops;
  int line_no = 0, compared = 0, near = 0, flag_mismatch = 0, pose_mismatch = 0, poses = 0;
  long max_agree = 0, max_any = 0, max_soft = 0, soft_total = 0, max_stack = 0;
  int max_agree_cycle = -1, max_any_cycle = -1;
  double worst_p = 0, worst_r = 0, worst_stat = 0;
  std::string line, routines;
  while (std::getline(log, line)) {
    ++line_no;
    if (line.rfind("K ", 0) == 0) {
      long n = 0, counted = 0;
      if (std::sscanf(line.c_str(), "K %ld %ld", &n, &counted) != 2)
        return bad_input(std::string(log_path) + ":" + std::to_string(line_no) + ": malformed K line");
      loops.emplace_back(n, counted);
      continue;
    }
    if (line.rfind("D ", 0) == 0) {
      routines += " " + line.substr(2);
      continue;
    }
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
    const fault::MonitorStatus<double>& d = firmware::estimation_cycle(monitor, sample);

    const bool agree = t.status == int(fault::Status::consistent) && t.excluded == 0 && !t.detected;
    if (agree && t.instructions > max_agree) max_agree = t.instructions, max_agree_cycle = t.cycle;
    if (t.instructions > max_any) max_any = t.instructions, max_any_cycle = t.cycle;
    max_soft = std::max(max_soft, t.soft_double);
    soft_total += t.soft_double;
    max_stack = std::max(max_stack, t.stack);
    if (d.threshold > 0) worst_stat = std::max(worst_stat, std::abs(t.statistic - d.statistic) / d.threshold);

    const bool flags_equal = t.mode == int(d.mode) && t.status == int(d.status) && t.detected == int(d.detected) &&
                             t.isolated == d.isolated && t.excluded == int(d.excluded) &&
                             t.latched == int(d.latched) && t.insensitive == int(d.insensitive) &&
                             t.pose_valid == int(d.pose_valid);
    const bool excused = near_threshold(d.statistic, d.threshold) ||
                         (d.window_statistic > 0 && near_threshold(d.window_statistic, window_threshold));
    near += excused;
    if (!flags_equal && !excused) {
      ++flag_mismatch;
      std::printf("cycle %d: flags differ: float mode %s status %s detected %d isolated %d excluded %#x latched %#x "
                  "insensitive %#x | double mode %s status %s detected %d isolated %d excluded %#x latched %#x "
                  "insensitive %#x (statistic %.4g / %.4g)\n",
                  t.cycle, fault::to_string(fault::Mode(t.mode)), fault::to_string(fault::Status(t.status)), t.detected,
                  t.isolated, t.excluded, t.latched, t.insensitive, fault::to_string(d.mode), fault::to_string(d.status),
                  int(d.detected), d.isolated, int(d.excluded), int(d.latched), int(d.insensitive), d.statistic,
                  d.threshold);
    }
    if (t.pose_valid && d.pose_valid) {
      ++poses;
      const double dp = (t.p - d.T_0P.p).norm();
      const double dr = Eigen::AngleAxisd(Matrix3<double>(t.R.transpose() * d.T_0P.R)).angle();
      worst_p = std::max(worst_p, dp);
      worst_r = std::max(worst_r, dr);
      if (!(dp <= position_tolerance && dr <= rotation_tolerance)) {
        ++pose_mismatch;
        std::printf("cycle %d: pose differs by %.3g in, %.3g rad\n", t.cycle, dp, dr);
      }
    }
  }
  std::fclose(counts);
  if (compared != cycles) return bad_input(std::string(log_path) + ": " + std::to_string(compared) + " cycles, expected " + std::to_string(cycles));
  if (loops.size() != 2) return bad_input(std::string(log_path) + ": expected two K lines (known loop)");

  // The known loop runs 2 n + 1 instructions: the difference of two runs is 2 dn exactly.
  const long executed = 2 * (loops[1].first - loops[0].first), counted = loops[1].second - loops[0].second;
  const bool clock_ok = std::abs(counted - executed) <= 80;
  std::printf("instruction clock (SysTick at 25 MHz on QEMU's icount clock, 1 ns per instruction: 40 per tick): "
              "known_loop(%ld) - known_loop(%ld) = %ld instructions executed, %ld counted (%+ld; resolution 40)%s\n",
              loops[1].first, loops[0].first, executed, counted, counted - executed, clock_ok ? "" : "  DISAGREES");
  std::printf("instructions per cycle: all readings agree max %ld (cycle %d; target %ld: %s), any cycle max %ld "
              "(cycle %d; target %ld: %s); at 168 MHz, 1-1.5 cycles per instruction: %.0f-%.0f us\n",
              max_agree, max_agree_cycle, agree_target, max_agree <= agree_target ? "met" : "NOT met", max_any,
              max_any_cycle, any_target, max_any <= any_target ? "met" : "NOT met", max_any / 168.0,
              1.5 * max_any / 168.0);
  std::printf("soft-double calls per cycle: max %ld, %ld over %d cycles (target 0: %s)%s%s\n", max_soft, soft_total,
              compared, max_soft == 0 ? "met" : "NOT met", routines.empty() ? "" : "; by routine:", routines.c_str());
  std::printf("stack of the cycle (painted): %ld bytes\n", max_stack);
  std::printf("poses compared: %d; largest difference %.3g in (tolerance %.0e), %.3g rad (tolerance %.0e); "
              "statistic's float error up to %.3g of its threshold\n",
              poses, worst_p, position_tolerance, worst_r, rotation_tolerance, worst_stat);
  std::printf("flags: %d of %d cycles differ; %d cycles have a statistic within %.0f%% of its threshold "
              "(differences excused there)\n",
              flag_mismatch, compared, near, 100 * threshold_margin);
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
