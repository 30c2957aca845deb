// SPDX-License-Identifier: BSD-3-Clause
#include "control.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "backends.hpp"

namespace parakin::hcd {

std::string control_socket_path(const std::string& configured, int device_id) {
  if (configured == "none") return "";
  if (!configured.empty()) return configured;
  const std::string device = device_id == 0 ? "" : "-" + std::to_string(device_id);
  if (const char* dir = std::getenv("XDG_RUNTIME_DIR"); dir && *dir)
    return std::string(dir) + "/hcd" + device + ".sock";
  return "/tmp/hcd-" + std::to_string(::getuid()) + device + ".sock";
}

Control::Control(const std::string& configured, int device_id) : path_(control_socket_path(configured, device_id)) {
  if (path_.empty()) return;
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path_.size() >= sizeof a.sun_path) throw std::runtime_error("control_socket: path too long: " + path_);
  std::memcpy(a.sun_path, path_.c_str(), path_.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("control_socket: ") + std::strerror(errno));
  // A socket file left by a dead hcd is replaced; a live one is not.
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    ::close(fd_);
    throw std::runtime_error("control_socket: " + path_ + " is in use by a running hcd");
  }
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      ::close(fd_);
      throw std::runtime_error("control_socket: " + path_ + " exists and is not a socket (left untouched)");
    }
    ::unlink(path_.c_str());
  }
  const mode_t old = ::umask(0177);
  const int rc = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::umask(old);
  if (rc != 0 || ::chmod(path_.c_str(), 0600) != 0 || ::listen(fd_, 4) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("control_socket: cannot listen on " + path_ + ": " + reason);
  }
}

Control::~Control() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
}

void Control::serve(Loop& loop, const Config& c, std::vector<std::unique_ptr<ModelState>>& models,
                    std::unique_ptr<drivers::RecordingWriter>& recorder) {
  if (fd_ < 0) return;
  for (;;) {
    const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) return;
    // A client gets 200 ms to send its line: the signals and the log wait while it does.
    timeval timeout{0, 50 * 1000};
    ::setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    std::string request;
    char buf[512];
    while (request.find('\n') == std::string::npos && request.size() < 4096 &&
           std::chrono::steady_clock::now() < deadline) {
      const ssize_t n = ::recv(client, buf, sizeof buf, 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) break;
      if (n > 0) request.append(buf, std::size_t(n));
    }
    if (const auto nl = request.find('\n'); nl != std::string::npos) request.resize(nl);
    std::string reply;
    try {
      reply = handle(request, loop, c, models, recorder);
    } catch (const std::exception& e) {
      reply = std::string("error ") + e.what();
    }
    if (request != "status") std::fprintf(stderr, "hcd: control: %s\n", reply.c_str());
    reply += "\n";
    (void)!::send(client, reply.data(), reply.size(), MSG_NOSIGNAL);
    ::close(client);
  }
}

std::string describe(const Health& h) {
  std::string s = std::string(fault::to_string(h.mode)) + " " + fault::to_string(h.status);
  if (h.isolated_channel >= 0)
    s += " ch" + std::to_string(h.isolated_channel) + " (" + fault::to_string(h.reason) + ")";
  if (h.suspect_branch >= 0) s += " suspect branch " + std::to_string(h.suspect_branch);
  std::string latched;
  for (int ch = 0; ch < device::max_channels; ++ch)
    if ((h.latched_channels >> ch) & 1u) latched += (latched.empty() ? "ch" : ",ch") + std::to_string(ch);
  if (!latched.empty()) s += " latched " + latched;
  if (h.conditioning < 1) {
    char b[48];
    std::snprintf(b, sizeof b, " conditioning %.3f", h.conditioning);
    s += b;
  }
  return s;
}

std::string status_line(const Loop& loop, const drivers::RecordingWriter* recorder) {
  const ModelState* m = loop.model();
  char b[512];
  stream::StatsPacket s;
  const bool have = loop.latest_stats(s);
  // The CAN bus's state, once a stats packet has it (not for a backend without a bus).
  const std::string bus = have && s.bus_state != stream::BusState::none
                              ? std::string(" bus ") + stream::bus_state_name(s.bus_state)
                              : std::string();
  std::snprintf(b, sizeof b,
                "ok model %s hash %016" PRIx64 " cycles %" PRIu64 " overruns %" PRIu64 " flags 0x%04x invalid %" PRIu64
                " compute_p99_us %.1f jitter_p99_us %.1f%s recording %s",
                m->name().c_str(), m->hash, loop.cycles(), have ? s.overruns : 0, loop.latest_flags(),
                have ? s.invalid_cycles : 0, have ? s.compute_p99_ns / 1e3 : 0.0, have ? s.jitter_p99_ns / 1e3 : 0.0,
                bus.c_str(), recorder ? recorder->path().c_str() : "off");
  Health h;
  return std::string(b) + " monitor " + (loop.latest_health(h) ? describe(h) : "no frame yet");
}

std::string reload_model(const Config& c, Loop& loop, std::vector<std::unique_ptr<ModelState>>& models) {
  if (c.model_file.empty()) return "error reload: no model_file configured (a built-in model does not change)";
  std::unique_ptr<ModelState> m;
  try {
    m = load_model_state(c);
  } catch (const std::exception& e) {
    return std::string("error reload failed, keeping the current model: ") + e.what();
  }
  const auto form = [](const ModelState& s) { return s.four ? "four-branch (3-4 form)" : "three-branch"; };
  if (bool(m->four) != bool(loop.model()->four))
    return std::string("error reload failed, keeping the current model: ") + c.model_file + " now holds a " + form(*m) +
           " model and the device runs a " + form(*loop.model()) + " one (restart hcd to change it)";
  models.push_back(std::move(m));
  loop.offer_model(models.back().get());
  char b[64];
  std::snprintf(b, sizeof b, "%016" PRIx64, models.back()->hash);
  return "ok reload: model " + models.back()->name() + " from " + c.model_file + " (hash " + b +
         ") from the next cycle";
}

std::string Control::handle(const std::string& line, Loop& loop, const Config& c,
                            std::vector<std::unique_ptr<ModelState>>& models,
                            std::unique_ptr<drivers::RecordingWriter>& recorder) {
  const Request request = parse_request(line);
  using Kind = Request::Kind;
  if (request.kind == Kind::invalid) return "error " + request.error;
  if (request.kind == Kind::status) return status_line(loop, recorder.get());
  if (request.kind == Kind::reload) return reload_model(c, loop, models);
  if (request.kind == Kind::clear_fault) {
    loop.clear_fault();
    return "ok clear-fault: latched faults cleared; filters and assembly-mode tracking restart from the next cycle";
  }
  if (request.kind == Kind::tare) {
    // The mean of 20 snapshots of the (already filtered) counts over 0.1 s, held still.
    SensorCounts mean{}, low, high;
    for (int k = 0; k < 20; ++k) {
      SensorCounts now;
      if (!loop.latest_counts(now)) return "error tare: no frame yet";
      for (std::size_t i = 0; i < mean.size(); ++i)
        for (int j = 0; j < 3; ++j) {
          mean[i][j] += now[i][j] / 20;
          low[i][j] = k == 0 ? now[i][j] : std::min(low[i][j], now[i][j]);
          high[i][j] = k == 0 ? now[i][j] : std::max(high[i][j], now[i][j]);
        }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (std::size_t i = 0; i < mean.size(); ++i)
      for (int j = 0; j < 3; ++j)
        if (high[i][j] - low[i][j] > max_tare_motion_counts)
          return "error tare: the device moved (branch " + std::to_string(i) + " joint " + std::to_string(j + 1) +
                 " by " + std::to_string(int(std::lround(high[i][j] - low[i][j]))) +
                 " counts in 0.1 s): hold it still at its rest pose";
    try {
      models.push_back(tared_model(c, *loop.model(), mean));
    } catch (const std::exception& e) {
      return std::string("error tare: ") + e.what();
    }
    loop.offer_model(models.back().get());
    return "ok tare: sensor offsets re-homed at the rest pose from the next cycle (a reload restores the file's)";
  }
  if (request.kind == Kind::record_start) {
    if (recorder) return "error record-start: already recording to " + recorder->path();
    const std::string& file = request.file;
    struct stat st {};
    if (::stat(file.c_str(), &st) == 0) return "error record-start: " + file + " exists (choose another name)";
    recorder = std::make_unique<drivers::RecordingWriter>(file, unsigned(std::lround(loop.rate_hz())));
    loop.set_recorder(recorder.get());
    return "ok record-start: recording to " + file;
  }
  {  // record-stop
    if (!recorder) return "error record-stop: not recording";
    loop.set_recorder(nullptr);
    // The loop may be pushing to the writer in the cycle under way: wait for two cycles.
    const std::uint64_t n = loop.cycles();
    for (int k = 0; k < 2000 && loop.cycles() < n + 2; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    recorder->stop();
    const std::string reply =
        (recorder->error() ? "error record-stop: " : "ok record-stop: ") + recorder->path() + ": " +
        std::to_string(recorder->written()) + " frames, " + std::to_string(recorder->dropped()) + " dropped" +
        (recorder->error() ? ", write error: " + std::string(std::strerror(recorder->error())) : "");
    recorder.reset();
    return reply;
  }
}

}  // namespace parakin::hcd
