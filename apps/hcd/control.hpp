// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// hcd's local control interface: a Unix domain stream socket, owner-only (0600), no network
/// exposure. One request line per connection, one reply line ("ok ..." or "error ...").
/// Requests: status | reload | clear-fault | tare | record-start FILE | record-stop. Served from
/// the main thread (never the loop), non-blocking. Setup throws std::runtime_error.

#include <memory>
#include <string>
#include <vector>

#include "config.hpp"
#include "loop.hpp"
#include "request.hpp"

namespace parakin::hcd {

/// The socket path for `configured` ("" = default, "none" = no socket): the default is
/// $XDG_RUNTIME_DIR/hcd.sock, or /tmp/hcd-UID.sock without XDG_RUNTIME_DIR; hcd-N.sock and
/// hcd-UID-N.sock for a device id N other than 0 (one hcd per hand controller).
std::string control_socket_path(const std::string& configured, int device_id);

class Control {
 public:
  Control(const std::string& configured, int device_id);
  ~Control();
  Control(const Control&) = delete;
  Control& operator=(const Control&) = delete;

  /// Answers every waiting request; returns at once when there is none.
  void serve(Loop& loop, const Config& c, std::vector<std::unique_ptr<ModelState>>& models,
             std::unique_ptr<drivers::RecordingWriter>& recorder);
  const std::string& path() const noexcept { return path_; }

 private:
  std::string handle(const std::string& request, Loop& loop, const Config& c,
                     std::vector<std::unique_ptr<ModelState>>& models,
                     std::unique_ptr<drivers::RecordingWriter>& recorder);
  std::string path_;
  int fd_ = -1;
};

/// Reloads the config's model file and hands it to the loop (applied at the next cycle
/// boundary); the reply line says what happened. The loop keeps its model on any error.
std::string reload_model(const Config& c, Loop& loop, std::vector<std::unique_ptr<ModelState>>& models);

/// The monitor's verdict in words: "nominal consistent", "degraded fault_isolated ch21
/// (consistency) latched ch21", "lost two_branches", with the conditioning index when judged.
std::string describe(const Health& h);

/// The status line: model, cycles, the latest statistics, the monitor's verdict, recording.
std::string status_line(const Loop& loop, const drivers::RecordingWriter* recorder);

}  // namespace parakin::hcd
