// SPDX-License-Identifier: BSD-3-Clause
// End to end: the hcd executable on the sim backend at 1 kHz to a receiver on loopback.
// Sequence contiguous and >= 99.9% received; the poses equal (1e-9 m) the poses recomputed
// from the recorded counts (moving average of the last 5 counts -> eq. D.1 -> FDP) and lie
// within the stated error of the simulator's truth; buttons follow the scripted events; an
// injected fault sets the flags at once; SIGHUP reloads with no missed cycle; SIGTERM
// flushes the recording; bad input exits 2 with one line, nothing started; the sim backend's
// stats packets carry a zero bus.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include "backends.hpp"
#include "numbers.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/drivers/sim.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/kinematics/fdp.hpp"
#include "parakin/model/builtin.hpp"
#include "parakin/stream/client.hpp"
#include "parakin/stream/packet.hpp"

extern char** environ;

namespace parakin::hcd {
namespace {

using stream::PosePacket;
using stream::StatsPacket;

std::string temp(const std::string& name) {
  return ::testing::TempDir() + "hcd_e2e_" + std::to_string(::getpid()) + "_" + name;
}

/// Collects pose and stats packets on an ephemeral loopback port from a thread.
class Listener {
 public:
  Listener() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    const int size = 8 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
    timeval tv{0, 20000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] {
      std::uint8_t b[512];
      while (!stop_) {
        const ssize_t n = ::recv(fd_, b, sizeof b, 0);
        PosePacket p;
        StatsPacket s;
        if (n > 0 && stream::decode(b, std::size_t(n), p))
          poses.push_back(p);
        else if (n > 0 && stream::decode(b, std::size_t(n), s))
          stats.push_back(s);
      }
    });
  }
  ~Listener() {
    finish();
    ::close(fd_);
  }
  void finish() {
    if (thread_.joinable()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      stop_ = true;
      thread_.join();
    }
  }
  std::string dest() const { return "127.0.0.1:" + std::to_string(port_); }
  std::vector<PosePacket> poses;
  std::vector<StatsPacket> stats;

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Process {
  pid_t pid = -1;
  std::string err_file;
  Process() = default;
  Process(Process&& o) noexcept : pid(o.pid), err_file(std::exchange(o.err_file, {})) {}
  Process(const Process&) = delete;
  ~Process() {
    if (!err_file.empty()) std::remove(err_file.c_str());
  }
  /// Waits; the exit status (128 + signal if killed).
  int wait() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  std::string stderr_text() const {
    std::ifstream in(err_file);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
};

Process spawn_hcd(std::vector<std::string> args) {
  static int n = 0;
  Process p;
  p.err_file = temp("stderr_" + std::to_string(n++));
  args.insert(args.begin(), HCD_BINARY);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, p.err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  EXPECT_EQ(posix_spawn(&p.pid, HCD_BINARY, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

/// Runs hcd to completion: exit status and stderr.
std::pair<int, std::string> run_hcd(const std::vector<std::string>& args) {
  Process p = spawn_hcd(args);
  const int rc = p.wait();
  return {rc, p.stderr_text()};
}

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

void expect_contiguous(const std::vector<PosePacket>& poses, std::uint64_t expected) {
  ASSERT_FALSE(poses.empty());
  std::uint64_t gaps = 0, back = 0;
  for (std::size_t k = 1; k < poses.size(); ++k) {
    if (poses[k].seq <= poses[k - 1].seq)
      ++back;
    else
      gaps += poses[k].seq - poses[k - 1].seq - 1;
  }
  EXPECT_EQ(back, 0u);
  EXPECT_EQ(poses.front().seq, 0u);
  EXPECT_EQ(poses.back().seq, expected - 1);
  EXPECT_GE(double(poses.size()), 0.999 * double(expected));
  EXPECT_EQ(gaps, expected - poses.size());
}

Vector3<double> position(const PosePacket& p) { return {p.position[0], p.position[1], p.position[2]}; }

TEST(HcdEndToEnd, SimAt1kHzMatchesRecordedCountsTruthAndButtons) {
  Listener rx;
  const std::string record = temp("run.pkrc");
  const auto [rc, err] =
      run_hcd({"--duration", "3", "--rate", "1000", "--dest", rx.dest(), "--record", record, "--sim-seed", "5",
               "--sim-button", "0:0.5:1.0", "--sim-button", "4:1.2", "--control-socket", "none"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  expect_contiguous(rx.poses, 3000);

  // The recorded counts, recomputed here: the library's estimation pipeline with hcd's
  // settings, sample by sample (the stream's world frame is F0: no mount configured).
  const drivers::Recording rec = drivers::read_recording(record);
  ASSERT_EQ(rec.error, "");
  ASSERT_EQ(rec.frames.size(), 3000u);
  const Model<double> model = rsi_nominal_model();
  Config c;
  const std::unique_ptr<ModelState> state = load_model_state(c);
  estimation::Estimator<double> estimator(estimation_settings(c));
  estimator.set_model(state.get());
  std::vector<Vector3<double>> recomputed(rec.frames.size());
  for (std::size_t k = 0; k < rec.frames.size(); ++k) {
    const estimation::Estimate<double>& e = estimator.step(rec.frames[k]);
    ASSERT_TRUE(e.flags & stream::flag::pose_valid) << k;
    recomputed[k] = 0.0254 * e.T_0E.p;
  }

  // The simulator's truth, from a simulator built as hcd builds it.
  drivers::SimOptions o;
  o.seed = 5;
  drivers::SimSource sim(model, o);
  device::Frame f;
  double worst_recomputed = 0, worst_truth = 0;
  std::size_t next = 0;
  for (std::size_t k = 0; k < rec.frames.size(); ++k) {
    sim.read(0, f);
    EXPECT_EQ(f.counts[20], rec.frames[k].counts[20]) << k;  // the same noise: deterministic for the seed
    if (next >= rx.poses.size() || rx.poses[next].seq != k) continue;
    const PosePacket& p = rx.poses[next++];
    worst_recomputed = std::max(worst_recomputed, (position(p) - recomputed[k]).norm());
    worst_truth = std::max(worst_truth, (position(p) - 0.0254 * (sim.truth().T_0P * model.T_PE).p).norm());
    EXPECT_TRUE(p.flags & stream::flag::pose_valid);
    EXPECT_EQ(p.t_mono_ns, std::uint64_t(rec.frames[k].t_mono_ns));
    const bool trigger = k >= 500 && k < 1500, grip = k >= 1200;
    EXPECT_EQ(p.buttons, (trigger ? 1 : 0) | (grip ? 0x10 : 0)) << k;
  }
  EXPECT_LT(worst_recomputed, 1e-9);
  EXPECT_LT(worst_truth, 2e-3);

  ASSERT_GE(rx.stats.size(), 2u);
  const StatsPacket& s = rx.stats.back();
  EXPECT_EQ(s.rate_hz, 1000u);
  EXPECT_EQ(s.cycles % 1000, 0u);
  EXPECT_EQ(s.backend, 0);
  const std::string text = format_model(model);
  EXPECT_EQ(s.model_hash, stream::fnv1a64(text.data(), text.size()));
  EXPECT_EQ(std::string(s.model_name.data()), "rsi-nominal");
  EXPECT_EQ(s.invalid_cycles, 0u);
  std::printf(
      "1 kHz, 3 s: %zu of 3000 packets; max |pose - recomputed| %.2e m, max |pose - truth| %.3f mm; "
      "last stats: compute p99 %.1f us, jitter p99 %.1f us, overruns %llu\n",
      rx.poses.size(), worst_recomputed, 1e3 * worst_truth, s.compute_p99_ns / 1e3, s.jitter_p99_ns / 1e3,
      static_cast<unsigned long long>(s.overruns));
  std::remove(record.c_str());
}

// The sim backend has no bus: version 3 stats packets (304 bytes) with the bus block all
// zero, state none, and no pose with the bus-fault flag; SIGUSR1's line names no bus.
TEST(HcdEndToEnd, SimStatsCarryZeroBusCounters) {
  Listener rx;
  const auto [rc, err] = run_hcd({"--duration", "2.2", "--dest", rx.dest(), "--control-socket", "none"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  ASSERT_GE(rx.stats.size(), 2u);
  for (const StatsPacket& s : rx.stats) {
    EXPECT_EQ(s.version, stream::protocol_version);
    EXPECT_EQ(s.version, 3);
    EXPECT_EQ(s.backend, 0);
    EXPECT_EQ(s.bus_state, stream::BusState::none);
    EXPECT_EQ(
        (std::array<std::uint64_t, 8>{s.bus_error_frames, s.bus_warnings, s.bus_passives, s.bus_offs, s.bus_restarts,
                                      s.rx_queue_dropped, s.controller_overflows, s.bus_fault_cycles}),
        (std::array<std::uint64_t, 8>{}));
  }
  ASSERT_GE(rx.poses.size(), 2000u);
  for (const PosePacket& p : rx.poses) {
    ASSERT_EQ(p.version, 3);
    ASSERT_FALSE(p.flags & stream::flag::bus_fault) << p.seq;
  }
  EXPECT_EQ(err.find(", bus "), std::string::npos) << err;
}

TEST(HcdEndToEnd, InjectedFaultSetsTheFlagsAndKeepsThePose) {
  Listener rx;
  const auto [rc, err] =
      run_hcd({"--duration", "2", "--dest", rx.dest(), "--sim-fault", "21:open:1:1.0", "--control-socket", "none"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  expect_contiguous(rx.poses, 2000);
  for (const PosePacket& p : rx.poses) {
    const bool faulty = p.seq >= 1000;  // the plain checks see a rail at once
    EXPECT_EQ(bool(p.flags & stream::flag::degraded), faulty) << p.seq;
    EXPECT_EQ(p.isolated_channel, faulty ? 21 : 255) << p.seq;
    EXPECT_TRUE(p.flags & stream::flag::pose_valid);
  }
}

// A bias that only the monitor's consistency test sees, on ch19 from 1.0 s: the flags
// within its detection delay (50 ms for 10 counts), the isolated channel soon
// after, and the pose within its stated error of the truth throughout.
TEST(HcdEndToEnd, ConsistencyFaultSetsTheFlagsWithinTheDetectionDelay) {
  Listener rx;
  const auto [rc, err] = run_hcd({"--duration", "2", "--dest", rx.dest(), "--sim-seed", "3", "--sim-fault",
                                  "19:bias:9:1.0", "--control-socket", "none"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("FAULT: monitor: degraded fault_isolated ch19 (consistency) latched ch19"), std::string::npos)
      << err;
  expect_contiguous(rx.poses, 2000);
  drivers::SimOptions o;
  o.seed = 3;
  o.faults = {parse_fault("19:bias:9:1.0")};
  const Model<double> model = rsi_nominal_model();
  drivers::SimSource sim(model, o);
  device::Frame f;
  std::uint64_t flagged = 0, isolated = 0;
  double worst = 0;
  std::size_t next = 0;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    sim.read(0, f);
    if (next >= rx.poses.size() || rx.poses[next].seq != k) continue;
    const PosePacket& p = rx.poses[next++];
    if (k < 1000) {
      EXPECT_EQ(p.flags & (stream::flag::fault_detected | stream::flag::degraded), 0) << k;
    }
    if (!flagged && (p.flags & stream::flag::fault_detected)) flagged = k;
    if (!isolated && p.isolated_channel == 19) isolated = k;
    if (p.flags & stream::flag::pose_valid)
      worst = std::max(worst, (position(p) - 0.0254 * (sim.truth().T_0P * model.T_PE).p).norm());
  }
  EXPECT_GE(flagged, 1000u);
  EXPECT_LT(flagged, 1050u);
  EXPECT_GE(isolated, flagged);
  EXPECT_LT(isolated, 1100u);
  EXPECT_EQ(rx.poses.back().isolated_channel, 19);
  EXPECT_TRUE(rx.poses.back().flags & stream::flag::degraded);
  EXPECT_LT(worst, 2e-3);
}

TEST(HcdEndToEnd, SighupReloadsTheModelWithoutMissingACycle) {
  Listener rx;
  const std::string model_file = temp("model.yaml");
  save_model_file(rsi_nominal_model(), model_file);
  Process p =
      spawn_hcd({"--duration", "2.5", "--dest", rx.dest(), "--model-file", model_file, "--control-socket", "none"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  Model<double> m = rsi_nominal_model();
  m.name = "rsi-recalibrated";
  save_model_file(m, model_file);
  ::kill(p.pid, SIGHUP);
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  rx.finish();
  expect_contiguous(rx.poses, 2500);
  int reloaded = 0;
  for (const PosePacket& q : rx.poses) reloaded += (q.flags & stream::flag::model_reloaded) != 0;
  EXPECT_EQ(reloaded, 1);
  EXPECT_EQ(std::string(rx.stats.back().model_name.data()), "rsi-recalibrated");
  EXPECT_NE(p.stderr_text().find("ok reload: model rsi-recalibrated"), std::string::npos) << p.stderr_text();
  std::remove(model_file.c_str());
}

TEST(HcdEndToEnd, SigtermStopsCleanlyAndFlushesTheRecording) {
  Listener rx;
  const std::string record = temp("term.pkrc");
  Process p = spawn_hcd({"--dest", rx.dest(), "--record", record, "--control-socket", "none"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  ::kill(p.pid, SIGTERM);
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  rx.finish();
  const drivers::Recording rec = drivers::read_recording(record);
  EXPECT_EQ(rec.error, "");
  ASSERT_FALSE(rx.poses.empty());
  EXPECT_EQ(rec.frames.size(), rx.poses.back().seq + 1);  // every cycle's frame is on disk
  EXPECT_NE(p.stderr_text().find("SIGTERM: stopping"), std::string::npos);
  std::remove(record.c_str());
}

TEST(HcdEndToEnd, UnreachableDestinationDoesNotStopTheLoop) {
  Listener rx;
  std::string closed;
  {
    Listener gone;
    closed = gone.dest();
  }
  const auto [rc, err] = run_hcd(
      {"--duration", "1", "--dest", closed, "--dest", "192.0.2.1:9", "--dest", rx.dest(), "--control-socket", "none"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  expect_contiguous(rx.poses, 1000);
}

// A full disk (a 64 KiB tmpfs, where this process may mount one) mid-recording: one log
// line naming the error, every pose still sent, the partial recording replayable, exit 1.
TEST(HcdEndToEnd, ADiskFillingUpStopsTheRecordingNotTheLoop) {
  const std::string dir = temp("full_disk");
  ASSERT_EQ(::mkdir(dir.c_str(), 0755), 0);
  if (std::system(("mount -t tmpfs -o size=64k tmpfs '" + dir + "' 2>/dev/null").c_str()) != 0) {
    ::rmdir(dir.c_str());
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  }
  const std::string record = dir + "/run.pkrc";
  Listener rx;
  const auto [rc, err] =
      run_hcd({"--duration", "1", "--dest", rx.dest(), "--record", record, "--control-socket", "none"});
  rx.finish();
  const drivers::Recording r = drivers::read_recording(record);
  std::system(("umount '" + dir + "'").c_str());
  ::rmdir(dir.c_str());

  EXPECT_EQ(rc, 1) << err;
  EXPECT_NE(err.find("hcd: recording " + record + ": No space left on device after "), std::string::npos) << err;
  EXPECT_NE(err.find("recording stopped, the loop goes on"), std::string::npos) << err;
  EXPECT_NE(err.find("write error: No space left on device"), std::string::npos) << err;
  expect_contiguous(rx.poses, 1000);
  EXPECT_GT(r.frames.size(), 0u);
  EXPECT_LT(r.frames.size(), 1000u);
}

TEST(HcdEndToEnd, ReplayOfATornRecordingUsesTheGoodPrefix) {
  Listener rx;
  const std::string record = temp("torn.pkrc");
  ASSERT_EQ(run_hcd({"--duration", "0.5", "--dest", rx.dest(), "--record", record, "--control-socket", "none"}).first,
            0);
  ::truncate(record.c_str(), off_t(drivers::recording_header_size + 300 * drivers::recording_record_size + 7));
  Listener rx2;
  const auto [rc, err] =
      run_hcd({"--backend", "replay", "--replay", record, "--dest", rx2.dest(), "--control-socket", "none"});
  rx2.finish();
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("torn tail: record 300 has 7 of 312 bytes"), std::string::npos) << err;
  expect_contiguous(rx2.poses, 300);
  std::remove(record.c_str());
}

TEST(HcdEndToEnd, BadInputIsOneLineExit2AndNothingStarted) {
  const std::string cfg = temp("bad.yaml");
  struct Case {
    std::vector<std::string> args;
    std::string file_text, expected;
  };
  const std::vector<Case> cases = {
      {{"--backend", "canbus"}, "", "--backend: unknown backend \"canbus\" (sim, socketcan, canopen, replay)"},
      {{"--rate", "fast"}, "", "--rate: not a number (\"fast\")"},
      {{"--rate", "0"}, "", "--rate: 0 not in [1, 10000]"},
      {{"--no-such-flag", "1"}, "", "--no-such-flag: unknown flag"},
      {{"--dest", "localhost"}, "", "--dest: not HOST:PORT"},
      {{"--dest", "127.0.0.1:99999"}, "", "--dest: port \"99999\" not in 1..65535"},
      {{"--sim-fault", "20:melt:1:0"}, "", "--sim-fault: unknown fault kind \"melt\""},
      {{"--backend", "replay"}, "", "replay: the replay backend needs --replay FILE"},
      {{"--backend", "replay", "--replay", "/nonexistent.pkrc"}, "", "/nonexistent.pkrc"},
      {{"--model", "nope"}, "", "model: nope: unknown model (models: example, rsi-nominal"},
      {{"--model", "nope", "--print-config"}, "", "model: nope: unknown model (models: example, rsi-nominal"},
      {{"--model-file", "/nonexistent.yaml"}, "", "/nonexistent.yaml"},
      {{"--config", cfg}, "rate: 1000\nfilter_window: 99\n", "bad.yaml:2: filter_window: 99 not in [1, 32]"},
      {{"--config", cfg}, "rate: 1000\nspeed: 3\n", "bad.yaml:2: speed: unknown key"},
      {{"--config", cfg}, "rate: [1, 2\n", "bad.yaml:"},
      {{"--config", cfg},
       "rate: 1000\n---\nrate: 2000\n",
       "bad.yaml:2: more than one YAML document (one configuration per file)"},
      {{"--config", cfg}, "rate: 1000\n,\n", "bad.yaml:2: end of map not found"},
      {{"--config", cfg}, "rate: 1000\n{a: 1}: 2\n", "bad.yaml:2: a map or list where a key or value belongs"},
      // Without drivers/socketcan: "not available"; with it: no CAN interface on this machine.
      {{"--config", cfg}, "backend: socketcan\ncan_if: nocan7\n", "socketcan"},
      {{"--backend", "socketcan", "--rate", "4000"}, "", "can_fd: a sample is 5 classic CAN frames"},
      {{"--sim-fault", "5:bias:100:0"}, "", "sim_fault: channel 5 (\"5:bias:100:0\") is neither a sensor"},
      {{"--sim-fault", "18:dropout:150:0"}, "", "--sim-fault: SIZE 150 not in [0, 100] in \"18:dropout:150:0\""},
      {{"--sim-fault", "18:bias:nan:0"}, "", "--sim-fault: SIZE not a number (\"nan\") in \"18:bias:nan:0\""},
      {{"--sim-button", "0:1:x"}, "", "--sim-button: FOR_S not a number (\"x\") in \"0:1:x\""},
      {{"--rate", "nan"}, "", "--rate: not a number (\"nan\")"},
      {{"--miss-tolerance", "1"}, "", "--miss-tolerance: unknown flag"},
      {{"--false-alarm", ""}, "", "--false-alarm: not a number (\"\")"},
      {{"--filter-window", "1.5"}, "", "--filter-window: not an integer (\"1.5\")"},
      {{"--rate"}, "", "--rate: needs a value"},
      {{"--config", "/"}, "", "/: cannot read the config file: not a regular file (a directory)"},
      {{"--button-channels", "27,28,29,30"}, "", "--button-channels: needs 5 channels"},
      {{"--button-channels", "27,28,29,30,27"}, "", "--button-channels: channel 27 given twice"},
      {{"--button-channels", "18,28,29,30,31"}, "", "button_channels: channel 18 is also branch A's joint 1 sensor"},
      {{"--sim-trajectory", "/nonexistent.csv"}, "", "sim_trajectory: /nonexistent.csv: cannot open"},
      {{"--config", cfg}, "rate: 1000\nrate: 2000\n", "bad.yaml:2: rate: duplicate key"},
      {{"--config", cfg}, "mount: {x: 1}\n", "bad.yaml:1: mount: expected a value or a list of values, got a map"},
      {{"--sim-trajectory", cfg}, "0,0,0,0,0,0,0\n0,1,0,0,0,0,0\n", "bad.yaml:2: time not after the previous row's"},
  };
  for (const Case& c : cases) {
    if (!c.file_text.empty()) std::ofstream(cfg) << c.file_text;
    const auto [rc, err] = run_hcd(c.args);
    EXPECT_EQ(rc, 2) << c.args[0] << " " << err;
    EXPECT_EQ(count_lines(err), 1) << err;
    EXPECT_EQ(err.rfind("hcd: ", 0), 0u) << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << err;
  }
  std::remove(cfg.c_str());
}

std::pair<int, std::string> run_hcdctl(const std::vector<std::string>& args) {
  std::string cmd = std::string(HCDCTL_BINARY);
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  std::string out;
  char b[512];
  while (std::fgets(b, sizeof b, f)) out += b;
  const int status = ::pclose(f);
  return {WEXITSTATUS(status), out};
}

// --version names the release and the formats: hcd and hcdctl alike, exit 0.
TEST(HcdEndToEnd, VersionNamesTheReleaseAndTheFormats) {
  const std::string formats = " (model file version 1, stream protocol version 3)";
  auto [rc, out] = run_hcdctl({"--version"});
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(out, "hcdctl " PARAKIN_VERSION + formats + "\n");
  const std::string cmd = std::string(HCD_BINARY) + " --version";
  FILE* f = ::popen(cmd.c_str(), "r");
  char b[256] = {};
  ASSERT_TRUE(std::fgets(b, sizeof b, f));
  EXPECT_EQ(::pclose(f), 0);
  EXPECT_EQ(std::string(b), "hcd " PARAKIN_VERSION + formats + "\n");
}

// A start that fails after the configuration was read leaves every file as it was: an
// existing recording is replaced only by a run that starts; a regular file where the
// control socket goes is not deleted; neither the model nor the config file can be recorded
// over. A duration shorter than a period runs one cycle, not forever.
TEST(HcdEndToEnd, AFailedStartLeavesFilesAsTheyWere) {
  const std::string record = temp("precious.pkrc"), not_socket = temp("not_a_socket"), model = temp("m.yaml");
  std::ofstream(record) << "an earlier recording";
  std::ofstream(not_socket) << "keep";
  save_model_file(rsi_nominal_model(), model);
  const auto read = [](const std::string& f) {
    std::ifstream in(f);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  auto [rc, err] = run_hcd({"--duration", "0.1", "--record", record, "--control-socket", "/nonexistent/dir/x.sock"});
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find("control_socket: cannot listen on /nonexistent/dir/x.sock"), std::string::npos) << err;
  EXPECT_EQ(read(record), "an earlier recording");
  std::tie(rc, err) = run_hcd({"--duration", "0.1", "--control-socket", not_socket});
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find("exists and is not a socket"), std::string::npos) << err;
  EXPECT_EQ(read(not_socket), "keep");
  std::tie(rc, err) = run_hcd({"--duration", "0.1", "--model-file", model, "--record", model});
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find("record: would overwrite the model file"), std::string::npos) << err;
  const std::string hard_link = model + ".link";  // the same file by another name
  std::remove(hard_link.c_str());
  ASSERT_EQ(::link(model.c_str(), hard_link.c_str()), 0);
  std::tie(rc, err) = run_hcd({"--duration", "0.1", "--model-file", model, "--record", hard_link});
  EXPECT_EQ(rc, 2) << err;
  EXPECT_NE(err.find("record: would overwrite the model file"), std::string::npos) << err;
  std::remove(hard_link.c_str());
  EXPECT_EQ(load_model_file(model).name, "rsi-nominal");
  Listener rx;
  std::tie(rc, err) = run_hcd({"--duration", "0.0004", "--dest", rx.dest(), "--control-socket", "none"});
  rx.finish();
  EXPECT_EQ(rc, 0) << err;
  EXPECT_EQ(rx.poses.size(), 1u);
  for (const std::string& f : {record, not_socket, model}) std::remove(f.c_str());
}

// A connector glitch: branch B's three pots open for 100 ms. The pose is lost (valid bit
// clear after invalid_limit cycles, "INPUT LOST"), and comes back on its own once the
// readings have been healthy for the monitor's reinstate_samples (100 ms): nominal, nothing
// latched, within the stated error of the truth.
TEST(HcdEndToEnd, ASignalLostBrieflyComesBackWithoutTheOperator) {
  Listener rx;
  const auto [rc, err] =
      run_hcd({"--duration", "1.2", "--dest", rx.dest(), "--control-socket", "none", "--sim-fault", "21:open:0:0.2:0.1",
               "--sim-fault", "22:open:0:0.2:0.1", "--sim-fault", "23:open:0:0.2:0.1"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  expect_contiguous(rx.poses, 1200);
  EXPECT_NE(err.find("hcd: INPUT LOST"), std::string::npos) << err;
  EXPECT_NE(err.find("hcd: input recovered at seq "), std::string::npos) << err;
  int invalid = 0;
  for (const PosePacket& p : rx.poses) {
    if (p.seq >= 200 && p.seq < 300) invalid += !(p.flags & stream::flag::pose_valid);
    if (p.seq >= 500) {
      EXPECT_EQ(p.flags & (stream::flag::pose_valid | stream::flag::degraded | stream::flag::fault_detected),
                stream::flag::pose_valid)
          << p.seq;
      EXPECT_EQ(p.isolated_channel, stream::no_channel) << p.seq;
    }
  }
  EXPECT_GE(invalid, 100 - 20);
}

// The grip as a deadman: released, the pose is held where it was and the packet says so
// (pose_frozen); pressed, the pose follows the device.
TEST(HcdEndToEnd, DeadmanReleaseHoldsThePoseAndSaysSo) {
  Listener rx;
  const auto [rc, err] = run_hcd({"--duration", "1", "--dest", rx.dest(), "--control-socket", "none",
                                  "--deadman-button", "4", "--sim-button", "4:0.2:0.3"});
  rx.finish();
  ASSERT_EQ(rc, 0) << err;
  expect_contiguous(rx.poses, 1000);
  const PosePacket* at_release = nullptr;  // the first packet after the release
  int moved_while_pressed = 0;
  for (std::size_t k = 1; k < rx.poses.size(); ++k) {
    const PosePacket& p = rx.poses[k];
    const bool pressed = p.buttons & (1u << 4);
    EXPECT_EQ(bool(p.flags & stream::flag::pose_frozen), !pressed) << p.seq;
    EXPECT_TRUE(p.flags & stream::flag::pose_valid) << p.seq;
    if (pressed) {
      moved_while_pressed += position(p) != position(rx.poses[k - 1]);
      at_release = nullptr;
    } else if (!at_release) {
      at_release = &p;
    } else {
      EXPECT_EQ(position(p), position(*at_release)) << p.seq;
      EXPECT_EQ(p.linear_velocity, (std::array<double, 3>{}));
    }
  }
  EXPECT_GT(moved_while_pressed, 250);
}

// The simulator scripted: held still at the rest pose, or along waypoints (offsets from the
// rest pose, metres and radians) followed within the stated error.
TEST(HcdEndToEnd, ScriptedTrajectoryIsFollowed) {
  const std::string script = temp("script.csv");
  std::ofstream(script) << "t_s,x,y,z,roll,pitch,yaw\n0.1,0,0,0,0,0,0\n# then 1 cm along x and 0.1 rad of yaw\n"
                           "0.5,0.01,0,0,0,0,0.1\n";
  const Vector3<double> rest(0, 0, -0.0677164);
  for (const std::string& trajectory : {std::string("rest"), script}) {
    Listener rx;
    const auto [rc, err] =
        run_hcd({"--duration", "1", "--dest", rx.dest(), "--control-socket", "none", "--sim-trajectory", trajectory});
    rx.finish();
    ASSERT_EQ(rc, 0) << err;
    expect_contiguous(rx.poses, 1000);
    const bool still = trajectory == "rest";
    const Vector3<double> start = position(rx.poses[50]), end = position(rx.poses.back());
    EXPECT_LT((start - rest).norm(), 0.5e-3) << trajectory;
    EXPECT_LT((end - rest - (still ? Vector3<double>::Zero() : Vector3<double>(0.01, 0, 0))).norm(), 0.5e-3);
    const double yaw = 2 * std::atan2(rx.poses.back().quaternion[3], rx.poses.back().quaternion[0]);
    EXPECT_NEAR(yaw, still ? 0.0 : 0.1, 0.005) << trajectory;
  }
  std::remove(script.c_str());
}

// hcdctl tare re-homes only a device held still at its rest pose: moving, or still but
// elsewhere, it is refused with the reason and the model is not changed.
TEST(HcdEndToEnd, TareNeedsTheDeviceStillAtItsRestPose) {
  const std::string sock = temp("tare.sock"), turning = temp("turning.csv"), away = temp("away.csv");
  std::ofstream(turning) << "0,0,0,0,0,0,0\n3,0,0,0.06,0,0,0\n";  // rising at 2 cm/s past the run's end
  std::ofstream(away) << "0,0,0,0.02,0,0,0\n";                    // 2 cm above the rest pose
  struct Case {
    std::string trajectory, reply;
    int rc;
  };
  for (const Case& c : {Case{"rest", "ok tare", 0}, Case{turning, "error tare: the device moved", 1},
                        Case{away, "not at its rest pose", 1}}) {
    Listener rx;
    Process p = spawn_hcd(
        {"--duration", "1.5", "--dest", rx.dest(), "--control-socket", sock, "--sim-trajectory", c.trajectory});
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    const auto [rc, out] = run_hcdctl({"--socket", sock, "tare"});
    EXPECT_EQ(rc, c.rc) << out;
    EXPECT_NE(out.find(c.reply), std::string::npos) << out;
    ASSERT_EQ(p.wait(), 0) << p.stderr_text();
    EXPECT_NE(p.stderr_text().find("hcd: control: " + out), std::string::npos) << p.stderr_text();  // logged
    rx.finish();
    int reloaded = 0;
    for (const PosePacket& q : rx.poses) reloaded += (q.flags & stream::flag::model_reloaded) != 0;
    EXPECT_EQ(reloaded, c.rc == 0 ? 1 : 0) << c.trajectory;
  }
  for (const std::string& f : {turning, away}) std::remove(f.c_str());
}

// The C++ receiving client on a multicast group: the DHD/CHAI3D-shaped accessors follow the
// stream. Skipped where the host has no multicast route.
TEST(HcdEndToEnd, MulticastToTheReceivingClient) {
  stream::Client client;
  const std::uint16_t port = std::uint16_t(40000 + ::getpid() % 20000);
  if (!client.open(port, "239.255.77.1")) GTEST_SKIP() << "no multicast here: " << std::strerror(errno);
  Process p = spawn_hcd({"--duration", "1.5", "--dest", "239.255.77.1:" + std::to_string(port), "--sim-button", "4:0.5",
                         "--control-socket", "none"});
  bool grip_seen = false, valid_seen = false;
  Vector3<double> first = Vector3<double>::Zero();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  while (std::chrono::steady_clock::now() < until && client.status().received < 1500) {
    if (client.poll() > 0) {
      if (first.isZero()) first = client.position();
      grip_seen |= client.button(4);
      valid_seen |= client.status().valid;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  if (client.status().received == 0) GTEST_SKIP() << "multicast not delivered on this host";
  EXPECT_GE(double(client.status().received), 0.999 * 1500);
  EXPECT_EQ(client.status().lost + client.status().received, client.pose().seq + 1);
  EXPECT_TRUE(valid_seen);
  EXPECT_TRUE(grip_seen);
  EXPECT_NEAR(first.z(), -2.666 * 0.0254, 0.04);  // about the rest pose
  EXPECT_NEAR(client.orientation().norm(), 1.0, 1e-12);
  StatsPacket s;
  EXPECT_TRUE(client.stats(s));
}

/// hcdctl's exit status and output.

TEST(HcdEndToEnd, SigusrOneLogsStatsAndHcdctlControlsTheDaemon) {
  Listener rx;
  const std::string sock = temp("ctl.sock"), record = temp("ctl.pkrc");
  // A bias from 0.5 s to 1.0 s: latched by the monitor until hcdctl clears it.
  Process p =
      spawn_hcd({"--duration", "4", "--dest", rx.dest(), "--control-socket", sock, "--sim-fault", "19:bias:9:0.5:0.5"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));
  ::kill(p.pid, SIGUSR1);
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);  // owner only
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  auto [rc, out] = run_hcdctl({"--socket", sock, "status"});
  EXPECT_EQ(rc, 0) << out;
  const std::string text = format_model(rsi_nominal_model());
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx",
                static_cast<unsigned long long>(stream::fnv1a64(text.data(), text.size())));
  EXPECT_EQ(out.rfind("ok model rsi-nominal hash " + std::string(hash) + " cycles ", 0), 0u) << out;
  EXPECT_NE(out.find(" monitor degraded fault_isolated ch19 (consistency) latched ch19"), std::string::npos) << out;
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "record-start", record});
  EXPECT_EQ(rc, 0) << out;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "record-stop"});
  EXPECT_EQ(rc, 0) << out;
  const std::size_t frames = drivers::read_recording(record).frames.size();
  EXPECT_GT(frames, 300u);
  EXPECT_LT(frames, 1500u);
  EXPECT_NE(out.find(std::to_string(frames) + " frames"), std::string::npos) << out;
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "reload"});
  EXPECT_EQ(rc, 1) << out;  // a built-in model: nothing to reload
  EXPECT_NE(out.find("no model_file"), std::string::npos) << out;
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "clear-fault"});
  EXPECT_EQ(rc, 0) << out;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "status"});
  EXPECT_NE(out.find(" monitor nominal consistent"), std::string::npos) << out;
  EXPECT_EQ(out.find("latched"), std::string::npos) << out;
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "dance"});
  EXPECT_EQ(rc, 1) << out;
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  rx.finish();
  expect_contiguous(rx.poses, 4000);  // clear-fault restarts the monitor and the filters, not the sequence
  EXPECT_NE(p.stderr_text().find("hcd: stats: seq "), std::string::npos) << p.stderr_text();
  EXPECT_NE(::access(sock.c_str(), F_OK), 0);  // removed at exit
  std::tie(rc, out) = run_hcdctl({"--socket", sock, "status"});
  EXPECT_EQ(rc, 2) << out;
  std::remove(record.c_str());
}

// Without the privileges (an unprivileged user, no LimitRTPRIO / LimitMEMLOCK): one warning
// line each for SCHED_FIFO and the memory lock, and the daemon runs on.
TEST(HcdEndToEnd, WithoutRealTimePrivilegesOneWarningEachAndRunsOn) {
  if (::geteuid() != 0 || ::access("/usr/bin/setpriv", X_OK) != 0) GTEST_SKIP() << "needs root and setpriv";
  const std::string cmd = std::string("/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups --inh-caps=-all ") +
                          HCD_BINARY + " --duration 0.3 --dest 127.0.0.1:9 --control-socket none 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  std::string out;
  char b[512];
  while (std::fgets(b, sizeof b, f)) out += b;
  const int rc = WEXITSTATUS(::pclose(f));
  if (rc == 126 || rc == 127) GTEST_SKIP() << "the build is not executable by nobody: " << out;
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("hcd: warning: SCHED_FIFO priority 80 not permitted"), std::string::npos) << out;
  rlimit memlock{};
  ::getrlimit(RLIMIT_MEMLOCK, &memlock);  // inherited by the child
  if (memlock.rlim_cur != RLIM_INFINITY && memlock.rlim_cur < (rlim_t(256) << 20)) {
    EXPECT_NE(out.find("hcd: warning: memory lock limit"), std::string::npos) << out;
  }
  EXPECT_NE(out.find("hcd: stopped after 300 cycles"), std::string::npos) << out;
}

TEST(HcdEndToEnd, PrintConfigReadsBackAsTheSameConfig) {
  const std::string cfg = temp("round.yaml");
  const std::string out = temp("round.out");
  {
    Process p = spawn_hcd({"--print-config"});
    p.wait();
  }
  // A config with every kind of value, printed, then read back and printed again.
  std::ofstream(cfg)
      << "rate: 4000\ndest: [\"127.0.0.1:7001\", \"127.0.0.1:7002\"]\nmount: [0.1, 0, 0.5, 0, 0, 1.5707963267948966]\n"
         "sim_fault: \"20:drift:3:1.5:2\"\nsim_noise: 0.7\nrealtime: false\n";
  Invocation a = parse_command_line({"--config", cfg, "--device-id", "3"});
  std::ofstream(out) << format_config(a.config);
  Invocation b = parse_command_line({"--config", out});
  EXPECT_EQ(format_config(a.config), format_config(b.config));
  EXPECT_EQ(b.config.rate, 4000);
  EXPECT_EQ(b.config.dest.size(), 2u);
  EXPECT_EQ(b.config.mount[5], 1.5707963267948966);
  EXPECT_EQ(b.config.sim_fault, std::vector<std::string>{"20:drift:3:1.5:2"});
  EXPECT_EQ(b.config.sim_noise, 0.7);
  EXPECT_EQ(b.config.device_id, 3);
  EXPECT_FALSE(b.config.realtime);
  // A flag overrides the file; a list flag replaces the file's list.
  Invocation c = parse_command_line({"--rate=500", "--config", cfg, "--dest", "127.0.0.1:9"});
  EXPECT_EQ(c.config.rate, 500);
  EXPECT_EQ(c.config.dest, std::vector<std::string>{"127.0.0.1:9"});
  std::remove(cfg.c_str());
  std::remove(out.c_str());
}

// --help lists every key of --print-config as a flag, with the default that --print-config
// shows for it (lists comma-separated, an empty text as "").
TEST(HcdEndToEnd, HelpShowsEveryKeyWithItsDefault) {
  const std::string help = config_help();
  std::istringstream printed(format_config(Config{}));
  int keys = 0;
  std::string section;  // a key of the ros2: section is the flag --ros2-KEY
  for (std::string line; std::getline(printed, line); ++keys) {
    if (!line.empty() && line.back() == ':') {
      section = line.substr(0, line.size() - 1) + "_";
      continue;
    }
    if (line.rfind("  ", 0) == 0) line = section + line.substr(2);
    const std::size_t colon = line.find(": ");
    ASSERT_NE(colon, std::string::npos) << line;
    std::string flag = "--" + line.substr(0, colon), value = line.substr(colon + 2);
    std::replace(flag.begin(), flag.end(), '_', '-');
    if (value.size() >= 2 && value.front() == '[') value = value.substr(1, value.size() - 2);
    value.erase(std::remove(value.begin(), value.end(), ' '), value.end());
    if (value.empty()) value = "none";
    const std::size_t at = help.find("\n  " + flag + " ");
    ASSERT_NE(at, std::string::npos) << flag;
    const std::string help_line = help.substr(at + 1, help.find('\n', at + 1) - at - 1);
    EXPECT_NE(help_line.find("(default " + value + ")"), std::string::npos) << help_line;
  }
  EXPECT_GT(keys, 30);
}

// The numbers of both tools' command lines (apps/common/numbers.hpp), on seeded random
// input: every decimal reads as strtod reads it, every other text is refused, and
// show_number reads back to the same double.
TEST(CommandLineNumbers, DecimalsReadExactlyAndEverythingElseIsRefused) {
  std::mt19937_64 rng(18);
  std::uniform_int_distribution<int> digits(1, 17), exponent(-300, 300), pick(0, 9);
  for (int n = 0; n < 20000; ++n) {
    const double x = std::ldexp(std::uniform_real_distribution<double>(-1, 1)(rng), exponent(rng) / 10);
    char text[64];
    std::snprintf(text, sizeof text, pick(rng) < 5 ? "%.*g" : "%.*e", digits(rng), x);
    ASSERT_EQ(cli::parse_real(text), std::strtod(text, nullptr)) << text;
    ASSERT_EQ(cli::parse_real(cli::show_number(x)), x) << cli::show_number(x);
    // One character inserted, appended or prefixed that no decimal has.
    std::string bad = text;
    const char* junk[] = {"x", " ", ",", "nan", "inf", "0x", "e", "--", "\t", "."};
    const std::string j = junk[pick(rng)];
    bad.insert(pick(rng) < 5 ? bad.size() : 0, j);
    if (j == "." && bad.find('.') != bad.rfind('.')) {
      EXPECT_THROW(cli::parse_real(bad), std::invalid_argument) << bad;
    } else if (j != ".") {
      EXPECT_THROW(cli::parse_real(bad), std::invalid_argument) << bad;
    }
    const long long k = std::uniform_int_distribution<long long>(-1000000, 1000000)(rng);
    ASSERT_EQ(cli::parse_integer(std::to_string(k), -1000000, 1000000), k);
    EXPECT_THROW(cli::parse_integer(std::to_string(k) + ".5", -1000000, 1000000), std::invalid_argument);
    EXPECT_THROW(cli::parse_integer(std::to_string(k), k + 1, k + 2), std::invalid_argument);
  }
  for (const char* text : {"", "nan", "NaN", "inf", "-Infinity", "0x10", "1e", "e5", "+", "-", ".", "1e999", "1 "})
    EXPECT_THROW(cli::parse_real(text), std::invalid_argument) << text;
  try {
    cli::parse_real("0", 1, 10000);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "0 not in [1, 10000]");
  }
  try {
    cli::parse_real("-1", 0, 1.7976931348623157e308);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "-1 not >= 0");
  }
}

}  // namespace
}  // namespace parakin::hcd
