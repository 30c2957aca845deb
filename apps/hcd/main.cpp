// SPDX-License-Identifier: BSD-3-Clause
// hcd: the hand-controller daemon (docs/hcd.md). Parses the configuration (any error: one
// line, exit 2, nothing started), builds the backend, model and destinations, runs the loop
// in a real-time thread and, in this thread, handles signals, logging and the control socket.

#include <pthread.h>
#include <signal.h>
#include <sys/mman.h>

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include "backends.hpp"
#include "config.hpp"
#include "control.hpp"
#include "loop.hpp"
#include "version.hpp"
#ifdef PARAKIN_HAVE_ROS2
#include "publisher.hpp"
#endif

using namespace parakin;
using namespace parakin::hcd;

namespace {

std::string stats_line(const stream::StatsPacket& s) {
  char b[320];
  std::snprintf(b, sizeof b,
                "hcd: stats: seq %" PRIu64 " cycles %" PRIu64 " at %u Hz, overruns %" PRIu64 ", lost input %" PRIu64
                ", invalid %" PRIu64
                ", compute p50/p99/max %.1f/%.1f/%.1f us, jitter p99/max %.1f/%.1f us, flags 0x%04x",
                s.seq, s.cycles, s.rate_hz, s.overruns, s.lost_input_frames, s.invalid_cycles, s.compute_p50_ns / 1e3,
                s.compute_p99_ns / 1e3, s.compute_max_ns / 1e3, s.jitter_p99_ns / 1e3, s.jitter_max_ns / 1e3, s.flags);
  if (s.bus_state == stream::BusState::none) return b;
  char bus[320];
  std::snprintf(bus, sizeof bus,
                ", bus %s: error frames %" PRIu64 ", error-warning %" PRIu64 ", error-passive %" PRIu64
                ", bus-off %" PRIu64 ", restarts %" PRIu64 ", dropped %" PRIu64 " (socket queue) %" PRIu64
                " (controller), bus-fault cycles %" PRIu64,
                stream::bus_state_name(s.bus_state), s.bus_error_frames, s.bus_warnings, s.bus_passives, s.bus_offs,
                s.bus_restarts, s.rx_queue_dropped, s.controller_overflows, s.bus_fault_cycles);
  return std::string(b) + bus;
}

/// Reports what the loop signalled since the last call (one loud line per event).
struct EventLog {
  std::uint64_t lost = 0, recovered = 0, send_errors = 0;
  std::chrono::steady_clock::time_point send_errors_reported{};
  std::uint32_t latched = 0;
  bool pose_lost = false;
  void poll(const Loop& loop, const UdpSender& sender, int invalid_limit) {
    // Failed sends, at most one line per 5 s.
    const auto now = std::chrono::steady_clock::now();
    if (sender.errors() != send_errors && now - send_errors_reported >= std::chrono::seconds(5)) {
      std::fprintf(stderr, "hcd: warning: %" PRIu64 " datagrams not sent (%s)\n", sender.errors() - send_errors,
                   std::strerror(sender.last_errno()));
      send_errors = sender.errors();
      send_errors_reported = now;
    }
    // Latches, clears and losing the pose; not the cycles a reading is set aside for.
    Health h;
    if (loop.latest_health(h) && (h.latched_channels != latched || (h.mode == fault::Mode::lost) != pose_lost)) {
      const bool worse = (h.latched_channels & ~latched) != 0 || (h.mode == fault::Mode::lost && !pose_lost);
      std::fprintf(stderr, "hcd: %smonitor: %s\n", worse ? "FAULT: " : "", describe(h).c_str());
      latched = h.latched_channels;
      pose_lost = h.mode == fault::Mode::lost;
    }
    const LoopEvents& e = loop.events();
    if (const std::uint64_t n = e.input_lost.load(std::memory_order_acquire); n != lost) {
      lost = n;
      std::fprintf(stderr,
                   "hcd: INPUT LOST: %d consecutive cycles without a pose (seq %" PRIu64
                   "): streaming with the valid bit clear until the input recovers\n",
                   invalid_limit, e.input_lost_seq.load());
    }
    if (const std::uint64_t n = e.recovered.load(std::memory_order_acquire); n != recovered) {
      recovered = n;
      std::fprintf(stderr, "hcd: input recovered at seq %" PRIu64 " after %" PRIu64 " invalid cycles\n",
                   e.recovered_seq.load(), e.recovered_after.load());
    }
  }
};

int run(const Invocation& inv) {
  const Config& c = inv.config;
  std::vector<std::unique_ptr<ModelState>> models;  // every model handed to the loop stays alive
  models.push_back(load_model_state(c));
  std::string log;
  double rate_hz = 0;
  std::unique_ptr<device::Source> source = make_source(c, *models.back(), rate_hz, log);
  UdpSender sender;
  for (const std::string& d : c.dest) sender.add(d);
  const LoopOptions lo = loop_options(c, rate_hz);
  Loop loop(*source, *models.back(), estimation_settings(c), lo, sender);
  Control control(c.control_socket, c.device_id);
  // ROS 2 topics over DDS (docs/ros2.md): their own thread at normal priority, reading the
  // loop's hand-over. The participant starts before the memory is locked (its threads' stacks).
#ifdef PARAKIN_HAVE_ROS2
  std::unique_ptr<ros2::Publisher> ros2_publisher;
  if (c.ros2_enable) {
    ros2_publisher = std::make_unique<ros2::Publisher>(ros2::options_from(c, models.back()->name()), loop);
    log += "hcd: ros2: domain " + std::to_string(c.ros2_domain_id) + ", topics";
    for (const ros2::TopicInfo& t : ros2_publisher->topics()) log += " " + t.ros_topic;
    log += "\n";
  }
#else
  if (c.ros2_enable)
    throw ConfigError(
        "ros2: enable: this hcd was built without Cyclone DDS (install cyclonedds-dev and "
        "cyclonedds-tools, then rebuild)");
#endif
  // Last of all that can fail: an existing recording is replaced only by a run that starts.
  std::unique_ptr<drivers::RecordingWriter> recorder;
  if (!c.record.empty())
    recorder = std::make_unique<drivers::RecordingWriter>(c.record, unsigned(std::lround(rate_hz)));
  loop.set_recorder(recorder.get());

  // Signals go to this thread only (sigtimedwait below); the loop thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  for (int s : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (c.realtime) lock_memory(log);
  if (c.monitor && !models.back()->monitored)
    log += "hcd: warning: monitor off: model " + models.back()->name() +
           (models.back()->four ? " is a four-branch (3-4 form) model" : " has fewer than nine sensors") +
           ", no redundancy to test (plain checks only)\n";
  std::fputs(log.c_str(), stderr);
  std::fprintf(stderr, "hcd: %s, model %s (%s, hash %016" PRIx64 "), %.0f Hz, %zu destination(s) from %s%s%s\n",
               source->name(), models.back()->name().c_str(), models.back()->source.c_str(), models.back()->hash,
               rate_hz, c.dest.size(), c.dest.front().c_str(), control.path().empty() ? "" : ", control ",
               control.path().c_str());

  std::atomic<bool> finished{false};
  const auto body = [&] {
    loop.run();
    finished.store(true);
  };
#ifdef PARAKIN_HAVE_ROS2
  if (ros2_publisher) ros2_publisher->start();
#endif
  std::thread thread;
  try {
    thread = std::thread(body);
  } catch (const std::system_error& e) {
    if (!c.realtime) throw;
    munlockall();  // the locked stack did not fit the memory lock limit
    std::fprintf(stderr, "hcd: warning: cannot start the loop with memory locked (%s): running unlocked\n", e.what());
    thread = std::thread(body);
  }
  EventLog events;
  bool record_failure_logged = false;
  const timespec tick{0, 50 * 1000 * 1000};
  while (!finished.load()) {
    siginfo_t info;
    const int sig = sigtimedwait(&signals, &info, &tick);
    if (sig == SIGTERM || sig == SIGINT) {
      std::fprintf(stderr, "hcd: %s: stopping\n", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      loop.stop();
    } else if (sig == SIGUSR1) {
      stream::StatsPacket s;
      if (loop.latest_stats(s))
        std::fprintf(stderr, "%s\n", stats_line(s).c_str());
      else
        std::fprintf(stderr, "hcd: stats: none yet (the first after one second)\n");
    } else if (sig == SIGHUP) {
      std::fprintf(stderr, "hcd: SIGHUP: %s\n", reload_model(c, loop, models).c_str());
    }
    events.poll(loop, sender, c.invalid_limit);
    control.serve(loop, c, models, recorder);
    if (recorder && recorder->error() && !record_failure_logged) {
      std::fprintf(stderr, "hcd: recording %s: %s after %" PRIu64 " frames: recording stopped, the loop goes on\n",
                   recorder->path().c_str(), std::strerror(recorder->error()), recorder->written());
      record_failure_logged = true;
    }
  }
  thread.join();
#ifdef PARAKIN_HAVE_ROS2
  if (ros2_publisher) {
    ros2_publisher->stop();
    std::fprintf(stderr, "hcd: ros2: %" PRIu64 " poses published, %" PRIu64 " cycles skipped\n",
                 ros2_publisher->published(), ros2_publisher->skipped());
  }
#endif
  events.poll(loop, sender, c.invalid_limit);
  if (recorder) {
    recorder->stop();
    std::fprintf(stderr, "hcd: recording %s: %" PRIu64 " frames written, %" PRIu64 " dropped%s%s\n",
                 recorder->path().c_str(), recorder->written(), recorder->dropped(),
                 recorder->error() ? ", write error: " : "", recorder->error() ? std::strerror(recorder->error()) : "");
  }
  stream::StatsPacket s;
  std::fprintf(stderr, "hcd: stopped after %" PRIu64 " cycles, %" PRIu64 " overruns, %" PRIu64 " send errors\n",
               loop.cycles(), loop.overruns(), sender.errors());
  if (loop.latest_stats(s)) std::fprintf(stderr, "%s\n", stats_line(s).c_str());
  return recorder && recorder->error() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Invocation inv;
  try {
    inv = parse_command_line(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hcd: %s\n", e.what());
    return 2;
  }
  if (inv.help) {
    std::fputs(config_help().c_str(), stdout);
    return 0;
  }
  if (inv.version) {
    std::puts(cli::version_line("hcd").c_str());
    return 0;
  }
  try {
    if (inv.print_config) {
      load_model_state(inv.config);  // a model that would not start is an error here too
      std::fputs(format_config(inv.config).c_str(), stdout);
      return 0;
    }
    if (!inv.export_from.empty()) {
      const std::string warning = export_csv(inv.export_from, inv.export_to);
      if (!warning.empty()) std::fprintf(stderr, "hcd: warning: %s\n", warning.c_str());
      return 0;
    }
    return run(inv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hcd: %s\n", e.what());
    return 2;
  }
}
