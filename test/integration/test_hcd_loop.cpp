// SPDX-License-Identifier: BSD-3-Clause
// hcd's loop driven cycle by cycle (no sleeping) on injected sources: the loop body
// allocates nothing (style.md, Tests 10); poses follow the simulator's truth within the
// stated error; a sensor on the rail is isolated (3-3-2, degraded) with the pose kept; a
// bias only the fault monitor's consistency test sees is isolated, latched and cleared; the
// near-uncertainty flag follows the conditioning index with hysteresis; lost
// input holds the pose, then clears the valid bit after invalid_limit cycles and recovers;
// a model hand-over marks exactly one packet; the deadman freezes the pose; a recording
// replays to the same packets bit for bit apart from t_unix_ns and compute ns; a torn or
// corrupt recording keeps its good prefix.

#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <vector>

#include "backends.hpp"
#include "control.hpp"
#include "loop.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/drivers/replay.hpp"
#include "parakin/drivers/sim.hpp"
#include "parakin/model/builtin.hpp"
#include "support/allocation_counter.hpp"

namespace parakin::hcd {
namespace {

using stream::PosePacket;

/// A UDP socket on an ephemeral loopback port that collects every datagram it receives.
struct Receiver {
  int fd = -1;
  std::uint16_t port = 0;
  Receiver() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    const int size = 16 << 20;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof size);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd); }
  std::string dest() const { return "127.0.0.1:" + std::to_string(port); }
  /// Datagrams of `kind` waiting (raw bytes), in arrival order; the others are dropped.
  std::vector<std::vector<std::uint8_t>> take(int kind) {
    std::vector<std::vector<std::uint8_t>> out;
    std::uint8_t b[512];
    for (ssize_t n; (n = ::recv(fd, b, sizeof b, 0)) > 0;)
      if (stream::packet_kind(b, std::size_t(n)) == kind) out.emplace_back(b, b + n);
    return out;
  }
  std::vector<std::vector<std::uint8_t>> poses() { return take(1); }
};

/// A port nobody listens on (ICMP port unreachable comes back).
std::string closed_port() {
  Receiver r;
  return r.dest();  // closed when r goes out of scope
}

std::string temp(const std::string& name) { return ::testing::TempDir() + std::to_string(::getpid()) + "_" + name; }

Config sim_config() {
  Config c;
  c.realtime = false;
  return c;
}

struct Rig {
  Config config;
  std::unique_ptr<ModelState> model;
  std::unique_ptr<device::Source> source;
  UdpSender sender;
  std::unique_ptr<Loop> loop;
  double rate = 0;
  explicit Rig(const Config& c, const std::string& dest) : config(c) {
    model = load_model_state(c);
    std::string log;
    source = make_source(c, *model, rate, log);
    sender.add(dest);
    loop = std::make_unique<Loop>(*source, *model, estimation_settings(c), loop_options(c, rate), sender);
  }
  drivers::SimSource& sim() { return static_cast<drivers::SimSource&>(*source); }
  bool step() { return loop->cycle(device::monotonic_ns(), 0); }
};

TEST(HcdLoop, CounterSeesAnAllocation) {
  EXPECT_GE(test::allocations_in([] { delete new int(3); }), 1);
}

/// Yields a frame, then `gap` timeouts, repeatedly: the stale-input path.
class GappySource final : public device::Source {
 public:
  GappySource(device::Source& inner, int every, int gap) : inner_(inner), every_(every), gap_(gap) {}
  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }
  device::ReadStatus read(std::int64_t d, device::Frame& out) noexcept override {
    const int phase = n_++ % (every_ + gap_);
    if (phase >= every_) return device::ReadStatus::timeout;
    return inner_.read(d, out);
  }
  device::SourceCounters counters() const noexcept override { return inner_.counters(); }
  const char* name() const noexcept override { return "gappy"; }

 private:
  device::Source& inner_;
  int every_, gap_, n_ = 0;
};

TEST(HcdLoop, LoopBodyAllocatesNothing) {
  Config c = sim_config();
  // The degraded 3-3-2 path from 1.0 s to 1.5 s; from 1.8 s a bias only the consistency
  // test sees: the isolation path (nine eight-reading solves).
  c.sim_fault = {"20:open:1:1.0:0.5", "24:bias:9:1.8"};
  c.sim_button = {"4:0.3:0.4"};
  c.deadman_button = 4;
  Rig rig(c, closed_port());
  for (int k = 0; k < 100; ++k) rig.step();
  std::uint64_t degraded = 0;
  const long n = test::allocations_in([&] {
    for (int k = 0; k < 2500; ++k) {  // two stats packets included
      rig.step();
      degraded += (rig.loop->last_packet().flags & stream::flag::degraded) != 0;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_GT(degraded, 400u);
  ASSERT_GE(rig.loop->cycles(), 2600u);

  GappySource gappy(*rig.source, 3, 25);
  Loop loop(gappy, *rig.model, estimation_settings(c), loop_options(c, 1000), rig.sender);
  for (int k = 0; k < 10; ++k) loop.cycle(device::monotonic_ns(), 0);
  EXPECT_EQ(test::allocations_in([&] {
              for (int k = 0; k < 1200; ++k) loop.cycle(device::monotonic_ns(), 0);
            }),
            0);
  EXPECT_GE(loop.events().input_lost.load(), 10u);
}

// Stated error of the streamed pose on the simulated RSI device (noise 0.7 counts, window
// 5, trajectory up to ~0.1 m/s): position within 2 mm of the truth at the sample time,
// orientation within 0.02 rad; the filter's lag of (window - 1) / 2 samples is most of it.
TEST(HcdLoop, PosesFollowTheSimulatorTruth) {
  Config c = sim_config();
  c.sim_seed = 7;
  Receiver rx;
  Rig rig(c, rx.dest());
  double worst_p = 0, worst_R = 0, sum_p = 0;
  int n = 0, valid = 0;
  for (int k = 0; k < 3000; ++k) {
    rig.step();
    const PosePacket& p = rig.loop->last_packet();
    const sim::Truth& t = rig.sim().truth();
    const Pose<double> T_0E = t.T_0P * rig.model->model().T_PE;
    const Vector3<double> p_true = 0.0254 * T_0E.p;
    const Eigen::Quaterniond q(p.quaternion[0], p.quaternion[1], p.quaternion[2], p.quaternion[3]);
    if (p.flags & stream::flag::pose_valid) ++valid;
    if (k < 10) continue;
    const double e = (Vector3<double>(p.position[0], p.position[1], p.position[2]) - p_true).norm();
    worst_p = std::max(worst_p, e);
    sum_p += e;
    worst_R = std::max(worst_R, q.angularDistance(Eigen::Quaterniond(T_0E.R)));
    ++n;
    EXPECT_EQ(p.seq, std::uint64_t(k));
    EXPECT_EQ(p.modes, 1);
  }
  EXPECT_EQ(valid, 3000);
  EXPECT_LT(worst_p, 2e-3);
  EXPECT_LT(sum_p / n, 0.7e-3);
  EXPECT_LT(worst_R, 0.02);
  std::printf("sim seed 7: position error mean %.3f mm, max %.3f mm; orientation max %.4f rad\n", 1e3 * sum_p / n,
              1e3 * worst_p, worst_R);
}

/// The largest errors of streamed velocities against the truth's finite difference between
/// consecutive samples (end-effector poses T and previous, inches at 1 kHz), and the
/// largest true speed.
struct VelocityErrors {
  double v = 0, w = 0, speed = 0;  ///< m/s, rad/s, m/s
  void add(const PosePacket& p, const Pose<double>& T, const Pose<double>& previous) {
    const Vector3<double> v_true = 0.0254 * (T.p - previous.p) * 1000;
    const Eigen::AngleAxisd d(T.R * previous.R.transpose());
    const Vector3<double> w_true = d.angle() * d.axis() * 1000;
    const Vector3<double> v_p(p.linear_velocity[0], p.linear_velocity[1], p.linear_velocity[2]);
    const Vector3<double> w_p(p.angular_velocity[0], p.angular_velocity[1], p.angular_velocity[2]);
    v = std::max(v, (v_p - v_true).norm());
    w = std::max(w, (w_p - w_true).norm());
    speed = std::max(speed, v_true.norm());
  }
};

// Velocity through the branch Jacobians (thesis C.19-C.22) against the truth's finite
// difference: zero until the filter window is full, then within 2 mm/s and 0.02 rad/s.
TEST(HcdLoop, VelocityFromBranchJacobiansMatchesTheTruth) {
  // Exact counts (no noise, no quantisation: one count is 2.9 mrad, 0.6 rad/s over the
  // 5 ms window), so what is compared is the kinematics.
  Config c = sim_config();
  Receiver rx;
  UdpSender sender;
  sender.add(rx.dest());
  const std::unique_ptr<ModelState> model = load_model_state(c);
  drivers::SimOptions o;
  o.seed = 3;
  o.sensors.noise_counts = 0;
  o.sensors.quantise = false;
  drivers::SimSource sim(model->model(), o);
  Loop loop(sim, *model, estimation_settings(c), loop_options(c, 1000), sender);
  Pose<double> previous;
  VelocityErrors worst;
  for (int k = 0; k < 2000; ++k) {
    loop.cycle(device::monotonic_ns(), 0);
    const PosePacket& p = loop.last_packet();
    const Pose<double> T = sim.truth().T_0P * model->model().T_PE;
    if (k < 5) {
      EXPECT_EQ(p.linear_velocity[0], 0.0);
      EXPECT_EQ(p.angular_velocity[2], 0.0);
    }
    if (k > 10) {
      // The window's rate is the rate at its midpoint, 2.5 samples back: compare there.
      worst.add(p, T, previous);
    }
    previous = T;
  }
  EXPECT_GT(worst.speed, 0.01);  // the trajectory moves
  EXPECT_LT(worst.v, 0.002);
  EXPECT_LT(worst.w, 0.02);
  std::printf("velocity: max speed %.3f m/s, max error %.4f m/s, %.4f rad/s\n", worst.speed, worst.v, worst.w);
}

TEST(HcdLoop, OpenSensorIsIsolatedAndThePoseKept) {
  Config c = sim_config();
  c.sim_fault = {"22:open:1:0.5"};  // ch22 (branch B joint 1) to the rail from 0.5 s
  Receiver rx;
  Rig rig(c, rx.dest());
  double worst = 0;
  for (int k = 0; k < 1500; ++k) {
    rig.step();
    const PosePacket& p = rig.loop->last_packet();
    if (k < 500) {
      EXPECT_EQ(p.flags & (stream::flag::degraded | stream::flag::fault_detected), 0) << k;
      continue;
    }
    EXPECT_TRUE(p.flags & stream::flag::degraded) << k;
    EXPECT_TRUE(p.flags & stream::flag::fault_detected) << k;
    EXPECT_EQ(p.isolated_channel, 22);
    if (p.flags & stream::flag::pose_valid) {
      const Vector3<double> p_true = 0.0254 * (rig.sim().truth().T_0P * rig.model->model().T_PE).p;
      worst = std::max(worst, (Vector3<double>(p.position[0], p.position[1], p.position[2]) - p_true).norm());
    }
  }
  EXPECT_LT(worst, 5e-3);
}

Vector3<double> position(const PosePacket& p) { return {p.position[0], p.position[1], p.position[2]}; }

/// One estimator cycle as the loop streams it (no mounting transform); true when a pose was
/// computed from the frame.
bool step(estimation::Estimator<double>& estimator, const device::Frame& f, PosePacket& p) {
  to_packet(estimator.step(f), Transform<double>{}, estimator.model()->metres_per_unit, p);
  return estimator.invalid_cycles() == 0;
}

// A 9-count bias on ch24 from 0.5 s to 1.5 s (under the jump check's 13.5 counts with room
// for noise and motion: only the consistency test sees it): flagged within the monitor's
// detection delay, isolated and latched, the pose from the other eight within the stated
// error; the latch outlives the fault until the operator clears it, then all is nominal.
TEST(HcdLoop, ConsistencyFaultIsIsolatedLatchedAndCleared) {
  Config c = sim_config();
  c.sim_fault = {"24:bias:9:0.5:1.0"};
  Receiver rx;
  Rig rig(c, rx.dest());
  int first_detected = -1, first_isolated = -1;
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    if (k == 1700) rig.loop->clear_fault();
    rig.step();
    const PosePacket& p = rig.loop->last_packet();
    Health h;
    ASSERT_TRUE(rig.loop->latest_health(h));
    if (k < 500) {
      EXPECT_EQ(p.flags & (stream::flag::degraded | stream::flag::fault_detected), 0) << k;
      EXPECT_EQ(h.mode, fault::Mode::nominal) << k;
      continue;
    }
    if (first_detected < 0 && (p.flags & stream::flag::fault_detected)) first_detected = k;
    if (first_isolated < 0 && h.latched_channels == 1u << 24) {
      first_isolated = k;
      EXPECT_EQ(h.reason, fault::Reason::consistency);
    }
    if (k >= 600 && k < 1700) {
      EXPECT_EQ(h.latched_channels, 1u << 24) << k;
      EXPECT_EQ(p.isolated_channel, 24) << k;
      EXPECT_TRUE(p.flags & stream::flag::degraded) << k;
      ASSERT_TRUE(p.flags & stream::flag::pose_valid) << k;
      worst = std::max(worst, (position(p) - 0.0254 * (rig.sim().truth().T_0P * rig.model->model().T_PE).p).norm());
    }
    if (k >= 1710) {
      EXPECT_EQ(h.latched_channels, 0u) << k;
      EXPECT_EQ(h.mode, fault::Mode::nominal) << k;
      EXPECT_EQ(p.flags & (stream::flag::degraded | stream::flag::fault_detected), 0) << k;
      EXPECT_EQ(p.isolated_channel, stream::no_channel) << k;
    }
  }
  EXPECT_GE(first_detected, 500);
  EXPECT_LT(first_detected, 550);  // a 10-count bias within 50 ms
  EXPECT_GE(first_isolated, first_detected);
  EXPECT_LT(first_isolated, 600);
  EXPECT_LT(worst, 5e-3);
  std::printf("bias 9 counts on ch24 at 0.5 s: flagged after %d ms, latched after %d ms; worst error %.2f mm\n",
              first_detected - 500, first_isolated - 500, 1e3 * worst);
}

// The near-uncertainty flag on a fixed 3-3-1 layout follows the conditioning index through
// its hysteresis band, and the index is that of the simulator's true joints.
TEST(HcdLoop, NearUncertaintyFlagFollowsTheIndexWithHysteresis) {
  Config c = sim_config();
  c.uncertainty_layout = "111/111/100";
  Receiver rx;
  {  // the index range along this trajectory, to put the band inside it
    Rig probe(c, rx.dest());
    std::vector<double> index;
    for (int k = 0; k < 3000; ++k) {
      probe.step();
      Health h;
      ASSERT_TRUE(probe.loop->latest_health(h));
      index.push_back(h.conditioning);
    }
    std::sort(index.begin(), index.end());
    c.near_uncertainty = index[1000];
    c.near_uncertainty_clear = index[2000];
  }
  Rig rig(c, rx.dest());
  const ModelState& m = *rig.model;
  Actuated layout;
  ASSERT_TRUE(parse_sensed_pattern(c.uncertainty_layout, layout));
  WrenchSystem<double> ws;
  bool near = false;
  int set = 0, cleared = 0;
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    rig.step();
    Health h;
    ASSERT_TRUE(rig.loop->latest_health(h));
    const bool was = near;
    if (h.conditioning < c.near_uncertainty) near = true;
    if (h.conditioning > c.near_uncertainty_clear) near = false;
    set += near && !was;
    cleared += was && !near;
    EXPECT_EQ(bool(rig.loop->last_packet().flags & stream::flag::near_uncertainty), near) << k;
    const double truth = conditioning_index(m.model(), m.data(), rig.sim().truth().q, layout, ws);
    worst = std::max(worst, std::abs(truth - h.conditioning));
  }
  EXPECT_GE(set, 1);
  EXPECT_GE(cleared, 1);
  EXPECT_LT(worst, 0.02);
}

// The original RSI sensing, two pots per branch (2-2-2: every joint 3 unsensed): several
// assembly modes each cycle. Until the rest pose singles one out (here the trajectory
// starts away from rest) there is no pose, with the ambiguous flag; from then on the
// tracked mode is the device's, within the stated error of the truth every cycle. The
// monitor is off (no redundancy to test).
TEST(HcdLoop, TwoTwoTwoSensingTracksTheTrueAssemblyMode) {
  Config c = sim_config();
  const std::unique_ptr<ModelState> truth = load_model_state(c);
  Model<double> m = truth->model();
  for (Branch<double>& b : m.branches) b.sensors[2].channel = -1;
  ModelState two(m, 2, "2-2-2", estimation_settings(c));
  EXPECT_FALSE(two.monitored);
  drivers::SimOptions o;
  drivers::SimSource sim(truth->model(), o);
  estimation::Estimator<double> pipeline(estimation_settings(c));
  pipeline.set_model(&two);
  device::Frame f;
  PosePacket p;
  double worst = 0;
  int most_modes = 0, first = -1;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_EQ(sim.read(0, f), device::ReadStatus::frame);
    const bool ok = step(pipeline, f, p);
    most_modes = std::max(most_modes, int(p.modes));
    EXPECT_EQ(p.flags & (stream::flag::degraded | stream::flag::fault_detected), 0) << k;
    if (first < 0 && ok) first = k;
    if (first < 0) {
      EXPECT_EQ(p.flags & ~stream::flag::stale_input, stream::flag::ambiguous_mode) << k;
      continue;
    }
    ASSERT_TRUE(ok) << k << " modes " << int(p.modes) << " flags " << p.flags;
    worst = std::max(worst, (position(p) - 0.0254 * (sim.truth().T_0P * m.T_PE).p).norm());
  }
  EXPECT_GE(first, 0);
  EXPECT_GE(most_modes, 2);
  EXPECT_LT(worst, 2e-3);
  std::printf("2-2-2: up to %d modes per cycle; mode chosen at cycle %d, then worst error %.2f mm\n", most_modes, first,
              1e3 * worst);
}

Config four_branch_config() {
  Config c = sim_config();
  c.model_file = PARAKIN_MODELS_DIR "/rsi-four-branch.yaml";
  return c;
}

// The 3-4 form (models/rsi-four-branch.yaml, 2-2-2-2: eight pots, joint 1 of every branch
// unsensed) in the daemon: fdp_four on the simulated device, the mode continuous with the
// tracked one, within the three-branch device's stated error. A pot on the rail (ch22) is
// named, and no pose is computed while it is out (the fallback to 2-2-1-2 is not
// trusted); after it the mode is chosen afresh. Where the closed form loses the tracked
// mode the pose is withheld, never another mode's: every fresh pose is within the bound.
// The loop body allocates nothing.
TEST(HcdLoop, FourBranchModelTracksItsModeAndWithholdsThePoseWithAPotLost) {
  Config c = four_branch_config();
  c.sim_fault = {"22:open:1:1.0:0.5"};
  Receiver rx;
  Rig rig(c, rx.dest());
  ASSERT_TRUE(rig.model->four);
  EXPECT_FALSE(rig.model->monitored);
  auto& sim = static_cast<drivers::FourBranchSimSource&>(*rig.source);
  double worst_p = 0, worst_R = 0;
  int most_modes = 0, withheld = 0, first = -1;
  long allocations = 0;
  for (int k = 0; k < 6000; ++k) {
    allocations += test::allocations_in([&] { rig.step(); });
    const PosePacket& p = rig.loop->last_packet();
    const Pose<double> T_0E = sim.truth().T_0P * rig.model->T_PE();
    const bool fresh = (p.flags & stream::flag::pose_valid) && !(p.flags & stream::flag::stale_input);
    const double t = k / 1000.0;
    if (t > 1.001 && t < 1.5) {
      EXPECT_FALSE(fresh) << k;
      EXPECT_TRUE(p.flags & stream::flag::fault_detected) << k;
      EXPECT_EQ(p.isolated_channel, 22) << k;
      continue;
    }
    if (first < 0 && fresh) first = k;
    if (first < 0 || (t > 1.0 && t < 1.51)) continue;
    if (!fresh) {
      ++withheld;
      continue;
    }
    EXPECT_FALSE(p.flags & (stream::flag::degraded | stream::flag::fault_detected)) << k;
    EXPECT_EQ(p.isolated_channel, stream::no_channel) << k;
    most_modes = std::max(most_modes, int(p.modes));
    const Eigen::Quaterniond q(p.quaternion[0], p.quaternion[1], p.quaternion[2], p.quaternion[3]);
    worst_R = std::max(worst_R, q.angularDistance(Eigen::Quaterniond(T_0E.R)));
    worst_p = std::max(worst_p, (position(p) - 0.0254 * T_0E.p).norm());
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GE(first, 0);
  EXPECT_LT(first, 10);
  EXPECT_GE(most_modes, 2);  // tracking had a choice to make
  EXPECT_LT(withheld, 100);
  EXPECT_LT(worst_p, 2e-3);
  EXPECT_LT(worst_R, 0.02);
  std::printf("3-4 form: first pose at cycle %d, up to %d modes, %d cycles withheld; error max %.2f mm, %.4f rad\n",
              first, most_modes, withheld, 1e3 * worst_p, worst_R);
}

// 3-3-1-1 sensing of the same device (one pot on each concurrent branch, joint 1; all
// three on B and C): fdp_four's two views, within the same error bound.
TEST(HcdLoop, FourBranchThreeThreeOneOneSensingFollowsTheTruth) {
  Config c = four_branch_config();
  FourBranchModel<double> m = load_model_state(c)->four->model;
  const Model<double> rsi = rsi_nominal_model();
  for (int i : {0, 1}) m.branches[i].sensors[2].channel = -1;
  for (int i : {2, 3}) {
    m.branches[i].sensors[1] = rsi.branches[i - 1].sensors[1];
    m.branches[i].sensors[1].channel = 14 + i;  // ch16, ch17
  }
  ModelState model(m, 3, "3-3-1-1", estimation_settings(c));
  drivers::SimOptions o;
  o.workspace.centre = model.rest;
  drivers::FourBranchSimSource sim(m, o);
  estimation::Estimator<double> pipeline(estimation_settings(c));
  pipeline.set_model(&model);
  device::Frame f;
  PosePacket p;
  double worst = 0;
  int valid = 0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(sim.read(0, f), device::ReadStatus::frame);
    if (!step(pipeline, f, p)) continue;
    ++valid;
    EXPECT_FALSE(p.flags & (stream::flag::degraded | stream::flag::fault_detected)) << k;
    worst = std::max(worst, (position(p) - 0.0254 * (sim.truth().T_0P * m.T_PE).p).norm());
  }
  EXPECT_GT(valid, 2950);
  EXPECT_LT(worst, 2e-3);
  std::printf("3-3-1-1: %d of 3000 cycles with a pose, error max %.2f mm\n", valid, 1e3 * worst);
}

TEST(HcdLoop, FourBranchModelRefusesAFixedUncertaintyLayout) {
  Config c = four_branch_config();
  c.uncertainty_layout = "111/111/110";
  try {
    load_model_state(c);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty_layout"), std::string::npos) << e.what();
  }
}

// With the ambiguity distance above every mode separation, exactly the cycles with another
// mode are flagged ambiguous (what the flag says is continuity cannot vouch for the
// choice); the 3-4 velocity over four branches matches the truth's finite difference away
// from uncertainty configurations (flagged: there the unsensed joints of merging modes are
// ill-determined, and so are their rates).
TEST(HcdLoop, FourBranchAmbiguityFlagAndVelocity) {
  Config c = four_branch_config();
  c.mode_ambiguity = 10;  // m
  c.noise_counts = 0.01;  // nearly exact counts: the miss tolerance near its floor
  const std::unique_ptr<ModelState> model = load_model_state(c);
  drivers::SimOptions o;
  o.seed = 3;
  o.sensors.noise_counts = 0;
  o.sensors.quantise = false;
  o.workspace.centre = model->rest;
  drivers::FourBranchSimSource sim(model->four->model, o);
  estimation::Estimator<double> pipeline(estimation_settings(c));
  pipeline.set_model(model.get());
  device::Frame f;
  PosePacket p;
  Pose<double> previous;
  int several = 0, flagged = 0;
  VelocityErrors worst;
  for (int k = 0; k < 4000; ++k) {
    ASSERT_EQ(sim.read(0, f), device::ReadStatus::frame);
    const bool ok = step(pipeline, f, p);
    const Pose<double> T = sim.truth().T_0P * model->T_PE();
    if (k == 0) {
      // At start-up the rest pose must pick the mode: with this ambiguity distance only a
      // single mode is accepted.
      EXPECT_EQ(ok, p.modes == 1);
    }
    if (ok && k > 0) {
      several += p.modes > 1;
      flagged += (p.flags & stream::flag::ambiguous_mode) != 0;
      EXPECT_EQ(p.modes > 1, (p.flags & stream::flag::ambiguous_mode) != 0) << k;
    }
    if (ok && k > 10 && !(p.flags & stream::flag::near_uncertainty)) {
      worst.add(p, T, previous);
    }
    previous = T;
  }
  EXPECT_GT(several, 100);
  EXPECT_EQ(flagged, several);
  EXPECT_GT(worst.speed, 0.01);
  EXPECT_LT(worst.v, 0.002);
  EXPECT_LT(worst.w, 0.02);
  std::printf("3-4 form: %d cycles with several modes, all flagged; velocity max error %.4f m/s, %.4f rad/s\n", several,
              worst.v, worst.w);
}

TEST(HcdLoop, LostInputHoldsThenClearsValidThenRecovers) {
  Config c = sim_config();
  c.invalid_limit = 20;
  Receiver rx;
  Rig rig(c, rx.dest());
  GappySource gappy(*rig.source, 50, 30);  // 50 frames, 30 timeouts
  Loop loop(gappy, *rig.model, estimation_settings(c), loop_options(c, 1000), rig.sender);
  std::vector<PosePacket> packets;
  for (int k = 0; k < 160; ++k) {
    loop.cycle(device::monotonic_ns(), 0);
    packets.push_back(loop.last_packet());
  }
  for (int k = 50; k < 80; ++k) {
    const PosePacket& p = packets[std::size_t(k)];
    EXPECT_TRUE(p.flags & stream::flag::stale_input) << k;
    EXPECT_EQ(bool(p.flags & stream::flag::pose_valid), k - 50 + 1 < 20) << k;
    EXPECT_EQ(p.position, packets[49].position);  // held
    EXPECT_EQ(p.t_mono_ns, packets[49].t_mono_ns);
    EXPECT_EQ(p.linear_velocity[0], 0.0);
  }
  EXPECT_TRUE(packets[80].flags & stream::flag::pose_valid);
  EXPECT_FALSE(packets[80].flags & stream::flag::stale_input);
  EXPECT_EQ(loop.events().input_lost.load(), 2u);  // cycles 69 and 149
  EXPECT_EQ(loop.events().recovered.load(), 1u);
  EXPECT_EQ(loop.events().recovered_after.load(), 30u);
  for (std::size_t k = 0; k < packets.size(); ++k) EXPECT_EQ(packets[k].seq, k);
}

TEST(HcdLoop, ModelHandOverMarksExactlyOnePacket) {
  Config c = sim_config();
  Receiver rx;
  Rig rig(c, rx.dest());
  Model<double> m = rsi_nominal_model();
  m.name = "rsi-recalibrated";
  m.branches[0].sensors[0].offset += 1e-3;
  ModelState other(m, 12345, "test", estimation::Settings{});
  int marked = 0;
  for (int k = 0; k < 1000; ++k) {
    if (k == 100) rig.loop->offer_model(&other);
    rig.step();
    const bool reloaded = rig.loop->last_packet().flags & stream::flag::model_reloaded;
    marked += reloaded;
    if (reloaded) {
      EXPECT_EQ(k, 100);
    }
    EXPECT_TRUE(rig.loop->last_packet().flags & stream::flag::pose_valid);
  }
  EXPECT_EQ(marked, 1);
  EXPECT_EQ(rig.loop->model(), &other);
  EXPECT_EQ(rig.loop->events().model_applied.load(), 1u);
  stream::StatsPacket s;
  ASSERT_TRUE(rig.loop->latest_stats(s));
  EXPECT_EQ(s.model_hash, 12345u);
  EXPECT_EQ(std::string(s.model_name.data()), "rsi-recalibrated");
}

// Both protocol versions on the wire, the stream's datagram being the packet other threads
// read through latest_pose().
TEST(HcdLoop, StreamVersionSetsTheDatagramAndLatestPoseIsTheLastOneSent) {
  for (const int version : {1, 2}) {
    SCOPED_TRACE(version);
    Config c = sim_config();
    c.stream_version = version;
    Receiver rx;
    Rig rig(c, rx.dest());
    PosePacket latest;
    EXPECT_FALSE(rig.loop->latest_pose(latest));
    for (int k = 0; k < 1000; ++k) rig.step();
    usleep(2000);
    const std::vector<std::vector<std::uint8_t>> sent = rx.poses();
    ASSERT_FALSE(sent.empty());
    EXPECT_EQ(sent.back().size(), stream::pose_packet_size_of(std::uint8_t(version)));
    PosePacket last;
    ASSERT_TRUE(stream::decode(sent.back().data(), sent.back().size(), last));
    ASSERT_TRUE(rig.loop->latest_pose(latest));
    EXPECT_EQ(latest.seq, 999u);
    EXPECT_EQ(last.seq, latest.seq);
    EXPECT_EQ(last.position, latest.position);
    EXPECT_EQ(latest.version, version);
    stream::StatsPacket stats;
    ASSERT_TRUE(rig.loop->latest_stats(stats));
    EXPECT_EQ(stats.version, version);
    if (version == 1)
      EXPECT_EQ(last.covariance, (std::array<double, 36>{}));
    else
      EXPECT_EQ(last.covariance, latest.covariance);
  }
}

/// The sim's frames behind a scripted CAN bus, by read: error-passive for reads 100..149,
/// error-warning from 150, 5 frames dropped by the socket queue at 200, bus-off for reads
/// 250..299 (read fails, as a CAN backend's does), restarted at 300, a controller overflow
/// at 400.
class ScriptedBusSource final : public device::Source {
 public:
  explicit ScriptedBusSource(device::Source& inner) : inner_(inner) { bus_.state = device::BusState::error_active; }
  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }
  device::ReadStatus read(std::int64_t d, device::Frame& out) noexcept override {
    using device::BusState;
    switch (n_++) {
      case 100:
        bus_.state = BusState::error_passive, ++bus_.warnings, ++bus_.passives, bus_.error_frames += 2;
        break;
      case 150:
        bus_.state = BusState::error_warning, ++bus_.error_frames;
        break;
      case 200:
        bus_.rx_queue_dropped += 5;
        break;
      case 250:
        bus_.state = BusState::bus_off, ++bus_.bus_offs, ++bus_.error_frames;
        break;
      case 300:
        bus_.state = BusState::error_active, ++bus_.restarts, ++bus_.error_frames;
        break;
      case 400:
        ++bus_.controller_overflows, ++bus_.error_frames;
        break;
      default:
        break;
    }
    if (bus_.state == BusState::bus_off) return device::ReadStatus::failed;
    return inner_.read(d, out);
  }
  device::SourceCounters counters() const noexcept override { return inner_.counters(); }
  device::BusCounters bus() const noexcept override { return bus_; }
  const char* name() const noexcept override { return "scripted bus"; }

 private:
  device::Source& inner_;
  device::BusCounters bus_;
  int n_ = 0;
};

// The bus-fault flag cycle by cycle: while error-passive or bus-off, and on the cycle that
// learns of dropped frames; during bus-off the pose is the last good one held (stale input,
// the valid bit clear after invalid_limit cycles), never a pose from another sample. The
// stats packet carries the bus; a version 2 stream carries neither (232-byte stats, bit 9
// clear).
TEST(HcdLoop, BusFaultFlagAndBusCountersFollowTheBackend) {
  for (const int version : {3, 2}) {
    SCOPED_TRACE(version);
    Config c = sim_config();
    c.stream_version = version;
    Receiver rx;
    Rig rig(c, rx.dest());
    ScriptedBusSource bus(*rig.source);
    LoopOptions o = loop_options(c, rig.rate);
    o.backend = Backend::canopen;
    Loop loop(bus, *rig.model, estimation_settings(c), o, rig.sender);
    std::vector<PosePacket> p;
    for (int k = 0; k < 1000; ++k) {
      loop.cycle(device::monotonic_ns(), 0);
      p.push_back(loop.last_packet());
    }
    const auto faulty = [](int k) { return (k >= 100 && k < 150) || k == 200 || (k >= 250 && k < 300) || k == 400; };
    for (int k = 0; k < 1000; ++k) {
      const bool flagged = p[std::size_t(k)].flags & stream::flag::bus_fault;
      ASSERT_EQ(flagged, version >= 3 && faulty(k)) << k;
    }
    for (int k = 100; k < 150; ++k) {  // error-passive: frames still come, the pose is live
      EXPECT_TRUE(p[std::size_t(k)].flags & stream::flag::pose_valid) << k;
      EXPECT_FALSE(p[std::size_t(k)].flags & stream::flag::stale_input) << k;
    }
    EXPECT_NE(p[149].position, p[100].position);
    const PosePacket& last_good = p[249];
    EXPECT_FALSE(last_good.flags & stream::flag::stale_input);
    for (int k = 250; k < 300; ++k) {  // bus-off: the last good pose, held
      const PosePacket& q = p[std::size_t(k)];
      EXPECT_TRUE(q.flags & stream::flag::stale_input) << k;
      EXPECT_EQ(q.position, last_good.position) << k;
      EXPECT_EQ(q.quaternion, last_good.quaternion) << k;
      EXPECT_EQ(q.t_mono_ns, last_good.t_mono_ns) << k;
      EXPECT_EQ(q.linear_velocity, (std::array<double, 3>{})) << k;
      EXPECT_EQ(bool(q.flags & stream::flag::pose_valid), k < 250 + c.invalid_limit - 1) << k;
    }
    EXPECT_FALSE(p[320].flags & stream::flag::stale_input);  // frames again after the restart
    EXPECT_TRUE(p[320].flags & stream::flag::pose_valid);

    stream::StatsPacket s;
    ASSERT_TRUE(loop.latest_stats(s));
    EXPECT_EQ(s.backend, version >= 3 ? 3 : 1);  // canopen from version 3, a CAN backend before
    EXPECT_EQ(s.bus_state, stream::BusState::error_active);
    EXPECT_EQ(
        (std::array<std::uint64_t, 8>{s.bus_error_frames, s.bus_warnings, s.bus_passives, s.bus_offs, s.bus_restarts,
                                      s.rx_queue_dropped, s.controller_overflows, s.bus_fault_cycles}),
        (std::array<std::uint64_t, 8>{6, 1, 1, 1, 1, 5, 1, 102}));
    usleep(2000);
    const std::vector<std::vector<std::uint8_t>> sent = rx.take(2);
    ASSERT_EQ(sent.size(), 1u);
    ASSERT_EQ(sent[0].size(), stream::stats_packet_size_of(std::uint8_t(version)));
    stream::StatsPacket wire;
    ASSERT_TRUE(stream::decode(sent[0].data(), sent[0].size(), wire));
    EXPECT_EQ(wire.backend, s.backend);
    EXPECT_EQ(wire.bus_offs, version >= 3 ? 1u : 0u);
    EXPECT_EQ(wire.bus_fault_cycles, version >= 3 ? 102u : 0u);
  }
}

TEST(HcdLoop, DeadmanReleaseFreezesThePose) {
  Config c = sim_config();
  c.deadman_button = 4;
  c.sim_button = {"4:0.2:0.3"};  // grip held from 0.2 s to 0.5 s
  Receiver rx;
  Rig rig(c, rx.dest());
  std::vector<PosePacket> p;
  for (int k = 0; k < 800; ++k) {
    rig.step();
    p.push_back(rig.loop->last_packet());
  }
  EXPECT_EQ(p[100].position, p[0].position);    // released from the start: frozen at the first pose
  EXPECT_NE(p[300].position, p[250].position);  // held: moving
  EXPECT_TRUE(p[300].buttons & 0x10);
  EXPECT_FALSE(p[600].buttons & 0x10);
  EXPECT_EQ(p[700].position, p[500].position);  // released at 0.5 s: frozen there
  EXPECT_EQ(p[700].linear_velocity[0], 0.0);
}

// Re-homing at the rest pose: a model whose offsets are off by up to 0.03 rad reads the
// resting device millimetres off; tared from the filtered counts, within the noise.
TEST(HcdLoop, TareAtTheRestPoseRemovesOffsetErrors) {
  Config c = sim_config();
  Receiver rx;
  UdpSender sender;
  sender.add(rx.dest());
  const std::unique_ptr<ModelState> truth = load_model_state(c);
  drivers::SimOptions o;
  o.workspace = {sim::rsi_rest_pose(), Vector3<double>::Zero(), Vector3<double>::Zero()};  // resting
  drivers::SimSource sim(truth->model(), o);
  Model<double> wrong = truth->model();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  for (Branch<double>& b : wrong.branches)
    for (Sensor<double>& s : b.sensors) s.offset += u(rng);
  ModelState miscalibrated(wrong, 1, "wrong", estimation_settings(c));
  miscalibrated.fdp = truth->fdp;
  Loop loop(sim, miscalibrated, estimation_settings(c), loop_options(c, 1000), sender);
  const Vector3<double> rest = 0.0254 * sim::rsi_rest_pose().p;
  const auto error = [&] {
    return (Vector3<double>(loop.last_packet().position[0], loop.last_packet().position[1],
                            loop.last_packet().position[2]) -
            rest)
        .norm();
  };
  SensorCounts mean{};
  for (int k = 0; k < 200; ++k) {
    loop.cycle(device::monotonic_ns(), 0);
    SensorCounts now;
    ASSERT_TRUE(loop.latest_counts(now));
    if (k >= 100)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) mean[i][j] += now[i][j] / 100;
  }
  const double before = error();  // the monitor sets the worst reading aside: under 1 mm off already
  const std::unique_ptr<ModelState> tared = tared_model(c, miscalibrated, mean);
  loop.offer_model(tared.get());
  for (int k = 0; k < 20; ++k) loop.cycle(device::monotonic_ns(), 0);
  EXPECT_GT(before, 0.5e-3);
  EXPECT_LT(error(), 0.2e-3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(tared->model().branches[i].sensors[j].offset, truth->model().branches[i].sensors[j].offset, 2e-3);
  SensorCounts missing = mean;
  missing[1][2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(tared_model(c, miscalibrated, missing), std::runtime_error);
  SensorCounts away = mean;  // joint B2 0.29 rad from its rest value: not at the rest pose
  away[1][1] += 100;
  try {
    tared_model(c, miscalibrated, away);
    ADD_FAILURE() << "tared away from the rest pose";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ch22 reads"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not at its rest pose"), std::string::npos) << e.what();
  }
}

/// A backend that paces the loop (like an A/D module sending frames at its own rate):
/// read() waits until its next frame is due, every `period_ns`; it stops delivering after
/// `silent_after` frames for `silence` frames' time.
class PacingSource final : public device::Source {
 public:
  PacingSource(device::Source& inner, std::int64_t period_ns, int silent_after, int silence)
      : inner_(inner), period_ns_(period_ns), silent_after_(silent_after), silence_(silence) {}
  device::Pacing pacing() const noexcept override { return device::Pacing::source; }
  device::ReadStatus read(std::int64_t deadline_ns, device::Frame& out) noexcept override {
    if (next_ns_ == 0) next_ns_ = device::monotonic_ns() + period_ns_;
    const bool silent = sent_ >= silent_after_ && sent_ < silent_after_ + silence_;
    const std::int64_t due = next_ns_;
    if (silent || due > deadline_ns) {
      const std::int64_t until = std::min(deadline_ns, silent ? deadline_ns : due);
      timespec ts{time_t(until / 1000000000), long(until % 1000000000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      if (silent && device::monotonic_ns() >= next_ns_) {
        next_ns_ += period_ns_;
        ++sent_;  // a frame time passed without a frame
      }
      return device::ReadStatus::timeout;
    }
    timespec ts{time_t(due / 1000000000), long(due % 1000000000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    next_ns_ += period_ns_;
    ++sent_;
    return inner_.read(deadline_ns, out);
  }
  device::SourceCounters counters() const noexcept override { return inner_.counters(); }
  const char* name() const noexcept override { return "pacing"; }

 private:
  device::Source& inner_;
  std::int64_t period_ns_, next_ns_ = 0;
  int silent_after_, silence_, sent_ = 0;
};

// `spin`: busy-waiting to the deadlines keeps the same grid as sleeping (neither early nor
// late overall) and sends every cycle.
TEST(HcdLoop, SpinningLoopKeepsTheDeadlineGrid) {
  Config c = sim_config();
  c.duration = 0.3;
  c.spin = true;
  Receiver rx;
  Rig rig(c, rx.dest());
  const std::int64_t t0 = device::monotonic_ns();
  rig.loop->run();
  const double elapsed = 1e-9 * double(device::monotonic_ns() - t0);
  EXPECT_EQ(rig.loop->cycles(), 300u);
  EXPECT_GT(elapsed, 0.299);
  EXPECT_LT(elapsed, 1.0);
  EXPECT_EQ(rx.poses().size(), 300u);
}

// Source pacing (the socketcan case): the loop follows the frames; when they stop, each
// period without one is a stale cycle, and the loop carries on when they return.
TEST(HcdLoop, SourcePacedLoopFollowsTheFramesAndReportsSilence) {
  Config c = sim_config();
  c.duration = 0.6;
  c.invalid_limit = 20;
  Receiver rx;
  Rig rig(c, rx.dest());
  PacingSource paced(*rig.source, 1000000, 200, 50);
  Loop loop(paced, *rig.model, estimation_settings(c), loop_options(c, 1000), rig.sender);
  const std::int64_t t0 = device::monotonic_ns();
  loop.run();
  const double elapsed = 1e-9 * double(device::monotonic_ns() - t0);
  EXPECT_EQ(loop.cycles(), 600u);
  EXPECT_GT(elapsed, 0.55);  // paced by the frames, not run flat out
  EXPECT_LT(elapsed, 1.5);
  std::size_t stale = 0, valid = 0;
  for (const auto& b : rx.poses()) {
    PosePacket p;
    ASSERT_TRUE(stream::decode(b.data(), b.size(), p));
    stale += (p.flags & stream::flag::stale_input) != 0;
    valid += (p.flags & stream::flag::pose_valid) != 0;
  }
  EXPECT_NEAR(double(stale), 50, 10);
  EXPECT_NEAR(double(valid), 600 - 50 + 19, 10);
  EXPECT_EQ(loop.events().input_lost.load(), 1u);
  EXPECT_EQ(loop.events().recovered.load(), 1u);
}

std::vector<std::vector<std::uint8_t>> run_collect(Rig& rig, Receiver& rx, int cycles) {
  std::vector<std::vector<std::uint8_t>> all;
  while (rig.step() && cycles-- > 0)
    for (auto& b : rx.poses()) all.push_back(std::move(b));
  for (auto& b : rx.poses()) all.push_back(std::move(b));
  return all;
}

/// The bytes of a pose packet that must reproduce: all but t_unix_ns (24..31) and compute
/// ns (92..95).
std::vector<std::uint8_t> reproducible(std::vector<std::uint8_t> b) {
  std::fill(b.begin() + 24, b.begin() + 32, 0);
  std::fill(b.begin() + 92, b.begin() + 96, 0);
  return b;
}

TEST(HcdLoop, ReplayOfARecordingReproducesThePacketsBitForBit) {
  const std::string file = temp("hcd_replay_test.pkrc");
  Config c = sim_config();
  c.sim_seed = 11;
  c.sim_fault = {"19:open:1:0.6:0.3"};
  c.sim_button = {"0:0.2:0.5"};
  Receiver rx;
  std::vector<std::vector<std::uint8_t>> live;
  {
    Rig rig(c, rx.dest());
    drivers::RecordingWriter writer(file, 1000);
    rig.loop->set_recorder(&writer);
    live = run_collect(rig, rx, 1500);
    writer.stop();
    EXPECT_EQ(writer.written(), 1501u);
    EXPECT_EQ(writer.dropped(), 0u);
  }
  ASSERT_GE(live.size(), 1500u);
  Config r = c;
  r.backend = "replay";
  r.replay = file;
  r.sim_fault.clear();
  r.sim_button.clear();
  Rig replay(r, rx.dest());
  EXPECT_EQ(replay.rate, 1000);
  const auto again = run_collect(replay, rx, 100000);
  ASSERT_EQ(again.size(), live.size());
  int differ = 0;
  for (std::size_t k = 0; k < live.size(); ++k) differ += reproducible(live[k]) != reproducible(again[k]);
  EXPECT_EQ(differ, 0);
  std::remove(file.c_str());
}

// The warm-up step runs on a copy of the pipeline's state: with it and without it the
// packets are the same bit for bit (apart from the timing fields and the overrun flag),
// through a degraded stretch, an isolation, its latch, a clear and the pose held by the deadman.
TEST(HcdLoop, WarmUpChangesNoPacket) {
  Config c = sim_config();
  c.sim_fault = {"20:open:1:0.3:0.4", "24:bias:9:1.0"};
  c.sim_button = {"4:0.1:1.5"};
  c.deadman_button = 4;
  Config cold = c;
  cold.warm_up = false;
  Rig warm_rig(c, closed_port()), cold_rig(cold, closed_port());
  int differ = 0, degraded = 0, frozen = 0;
  for (int k = 0; k < 2000; ++k) {
    if (k == 1500) {
      warm_rig.loop->clear_fault();
      cold_rig.loop->clear_fault();
    }
    warm_rig.step();
    cold_rig.step();
    std::vector<std::uint8_t> a(stream::pose_packet_size), b(stream::pose_packet_size);
    stream::PosePacket pa = warm_rig.loop->last_packet(), pb = cold_rig.loop->last_packet();
    pa.flags &= std::uint16_t(~stream::flag::overrun);
    pb.flags &= std::uint16_t(~stream::flag::overrun);
    pa.t_mono_ns = pb.t_mono_ns = 0;  // each simulator's clock starts at its first read
    stream::encode(pa, a.data());
    stream::encode(pb, b.data());
    differ += reproducible(a) != reproducible(b);
    degraded += (pa.flags & stream::flag::degraded) != 0;
    frozen += (pa.flags & stream::flag::pose_frozen) != 0;
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(degraded, 800);
  EXPECT_GT(frozen, 300);
}

TEST(HcdLoop, CsvExportReplaysToTheSamePoses) {
  const std::string file = temp("hcd_export_test.pkrc"), csv = file + ".csv";
  Config c = sim_config();
  Receiver rx;
  std::vector<std::vector<std::uint8_t>> live;
  {
    Rig rig(c, rx.dest());
    drivers::RecordingWriter writer(file, 1000);
    rig.loop->set_recorder(&writer);
    live = run_collect(rig, rx, 600);
  }
  EXPECT_EQ(export_csv(file, csv), "");
  Config r = c;
  r.backend = "replay";
  r.replay = csv;
  Rig replay(r, rx.dest());
  EXPECT_NEAR(replay.rate, 1000, 50);  // from the time_s steps
  const auto again = run_collect(replay, rx, 100000);
  ASSERT_EQ(again.size(), live.size());
  double worst = 0;
  for (std::size_t k = 0; k < live.size(); ++k) {
    PosePacket a, b;
    ASSERT_TRUE(stream::decode(live[k].data(), live[k].size(), a));
    ASSERT_TRUE(stream::decode(again[k].data(), again[k].size(), b));
    for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(a.position[i] - b.position[i]));
    EXPECT_EQ(a.buttons, b.buttons);
    EXPECT_EQ(a.flags, b.flags);
  }
  EXPECT_LT(worst, 1e-9);
  std::remove(file.c_str());
  std::remove(csv.c_str());
}

// A recording's header rate is held to the loop's range (0xFFFFFFFF Hz would spin), and an
// export onto the recording itself (a hard link too) is refused with the file left whole.
TEST(HcdRecording, AnImpossibleRateOrAnExportOntoItselfIsRefused) {
  const std::string file = temp("hcd_rate_test.pkrc"), link = file + ".link";
  for (unsigned rate : {20000u, 0xFFFFFFFFu}) {
    {
      drivers::RecordingWriter writer(file, rate);
      device::Frame f;
      f.status[18] = device::ChannelStatus::ok;
      ASSERT_TRUE(writer.push(f));
    }
    Config c = sim_config();
    c.backend = "replay";
    c.replay = file;
    const std::unique_ptr<ModelState> model = load_model_state(c);
    double rate_hz = 0;
    std::string log;
    try {
      make_source(c, *model, rate_hz, log);
      ADD_FAILURE() << rate << " Hz accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("outside the loop's 1..10000 Hz"), std::string::npos) << e.what();
    }
    c.replay_rate = 1000;  // a rate of one's own replays it
    EXPECT_NO_THROW(make_source(c, *model, rate_hz, log));
  }
  const auto size = [](const std::string& f) { return std::ifstream(f, std::ios::binary | std::ios::ate).tellg(); };
  const auto before = size(file);
  std::remove(link.c_str());
  ASSERT_EQ(::link(file.c_str(), link.c_str()), 0);
  for (const std::string& out : {file, link}) {
    try {
      export_csv(file, out);
      ADD_FAILURE() << "exported onto " << out;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("is the recording itself"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(size(file), before);
  std::remove(link.c_str());
  std::remove(file.c_str());
}

// A reload that would change the model's form (three branches to the 3-4 form) is refused:
// the device does not change with the file, so its readings would fit no pose.
TEST(HcdLoop, AReloadThatChangesTheFormIsRefused) {
  const std::string file = temp("hcd_form_test.yaml");
  std::remove(file.c_str());
  {
    std::ifstream in(PARAKIN_MODELS_DIR "/rsi-nominal.yaml");
    std::ofstream(file) << in.rdbuf();
  }
  Config c = sim_config();
  c.model_file = file;
  Receiver rx;
  Rig rig(c, rx.dest());
  std::vector<std::unique_ptr<ModelState>> models;
  EXPECT_EQ(reload_model(c, *rig.loop, models).rfind("ok reload", 0), 0u);
  {
    std::ifstream in(PARAKIN_MODELS_DIR "/rsi-four-branch.yaml");
    std::ofstream(file) << in.rdbuf();
  }
  const std::string reply = reload_model(c, *rig.loop, models);
  EXPECT_EQ(reply.rfind("error reload failed, keeping the current model", 0), 0u) << reply;
  EXPECT_NE(reply.find("four-branch"), std::string::npos) << reply;
  EXPECT_EQ(models.size(), 1u);
  std::remove(file.c_str());
}

TEST(HcdRecording, TornAndCorruptTailsKeepTheGoodPrefix) {
  const std::string file = temp("hcd_torn_test.pkrc");
  {
    drivers::RecordingWriter writer(file, 500);
    device::Frame f;
    for (int k = 0; k < 100; ++k) {
      f.seq = std::uint64_t(k);
      f.t_mono_ns = 1000000 * k;
      f.counts[18] = 2048 + k;
      f.status[18] = device::ChannelStatus::ok;
      ASSERT_TRUE(writer.push(f));
    }
  }
  drivers::Recording whole = drivers::read_recording(file);
  EXPECT_EQ(whole.error, "");
  EXPECT_EQ(whole.rate_hz, 500u);
  ASSERT_EQ(whole.frames.size(), 100u);
  EXPECT_EQ(whole.frames[99].counts[18], 2147);
  EXPECT_EQ(whole.frames[99].status[18], device::ChannelStatus::ok);
  EXPECT_EQ(whole.frames[99].status[17], device::ChannelStatus::missing);

  // kill -9 in the middle of a write: a torn last record.
  ::truncate(file.c_str(), off_t(drivers::recording_header_size + 60 * drivers::recording_record_size + 100));
  drivers::Recording torn = drivers::read_recording(file);
  EXPECT_EQ(torn.frames.size(), 60u);
  EXPECT_NE(torn.error.find("torn tail: record 60 has 100 of 312 bytes"), std::string::npos) << torn.error;

  // One flipped byte in record 42.
  {
    std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(std::streamoff(drivers::recording_header_size + 42 * drivers::recording_record_size + 30));
    io.put('\x7f');
  }
  drivers::Recording corrupt = drivers::read_recording(file);
  ASSERT_EQ(corrupt.frames.size(), 59u);  // the good records on both sides of it
  EXPECT_EQ(corrupt.frames[41].counts[18], 2048 + 41);
  EXPECT_EQ(corrupt.frames[42].counts[18], 2048 + 43);
  EXPECT_NE(corrupt.error.find("1 record(s) with a checksum mismatch skipped, the first record 42"), std::string::npos)
      << corrupt.error;
  EXPECT_NE(corrupt.error.find("torn tail"), std::string::npos);
  EXPECT_NE(corrupt.error.find("59 of 61 records used"), std::string::npos) << corrupt.error;
  const drivers::ReplayLog log = drivers::load_replay_log(file);
  EXPECT_EQ(log.frames.size(), 59u);
  EXPECT_NE(log.warning, "");

  std::ofstream(file, std::ios::binary) << "PKRX garbage";
  EXPECT_FALSE(drivers::is_recording_file(file));
  std::remove(file.c_str());
  EXPECT_THROW(drivers::read_recording(file), std::runtime_error);
}

TEST(HcdRecording, FullRingDropsAndCounts) {
  const std::string file = temp("hcd_ring_test.pkrc");
  drivers::RecordingWriter writer(file, 1000, 4);
  device::Frame f;
  int accepted = 0;
  for (int k = 0; k < 100000; ++k) accepted += writer.push(f);
  writer.stop();
  EXPECT_EQ(writer.written(), std::uint64_t(accepted));
  EXPECT_EQ(writer.dropped(), std::uint64_t(100000 - accepted));
  EXPECT_EQ(drivers::read_recording(file).frames.size(), std::size_t(accepted));
  std::remove(file.c_str());
}

TEST(HcdControl, RequestLinesParse) {
  using Kind = Request::Kind;
  EXPECT_EQ(parse_request("status").kind, Kind::status);
  EXPECT_EQ(parse_request("clear-fault").kind, Kind::clear_fault);
  EXPECT_EQ(parse_request("record-start /tmp/a b.pkrc").file, "/tmp/a b.pkrc");
  EXPECT_EQ(parse_request("record-start").error, "record-start: needs a FILE");
  EXPECT_EQ(parse_request("status ").error,
            "unknown request \"status \" (status, reload, clear-fault, tare, record-start FILE, record-stop)");
  // A NUL in FILE would record to a file other than the one the reply names (fuzz_control_request).
  const Request nul = parse_request(std::string("record-start /tmp/a\0b", 21));
  EXPECT_EQ(nul.kind, Kind::invalid);
  EXPECT_EQ(nul.file, "");
  EXPECT_EQ(nul.error, "record-start: FILE has a control character (0x00, byte 7 of FILE)");
  EXPECT_EQ(parse_request("record-start /tmp/\x1b[2Jx").error,
            "record-start: FILE has a control character (0x1b, byte 6 of FILE)");
  EXPECT_EQ(parse_request("record-start /tmp/\xc3\xa9t\xc3\xa9").file, "/tmp/\xc3\xa9t\xc3\xa9");  // UTF-8 is fine
}

}  // namespace
}  // namespace parakin::hcd
