// SPDX-License-Identifier: BSD-3-Clause
// hcdctl: talks to a running hcd over its Unix control socket (docs/hcd.md).
//   hcdctl [--socket PATH | --device N] status | reload | clear-fault | tare | record-start FILE | record-stop
// Exit status: 0 for an "ok" reply, 1 for an "error" reply, 2 for a usage or connection error
// (or no reply within 5 s).

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "control.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
  std::string socket_path, request;
  int device = 0;
  const auto needs_value = [&](int i) {
    if (i + 1 < argc) return false;
    std::fprintf(stderr, "hcdctl: %s: needs a value\n", argv[i]);
    return true;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--socket") {
      if (needs_value(i)) return 2;
      socket_path = argv[++i];
    } else if (a == "--device") {
      if (needs_value(i)) return 2;
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (*argv[i] == '\0' || *end != '\0' || n < 0 || n > 255) {
        std::fprintf(stderr, "hcdctl: --device: not a device id 0..255 (\"%s\")\n", argv[i]);
        return 2;
      }
      device = int(n);
    } else if (a == "--version") {
      std::puts(parakin::cli::version_line("hcdctl").c_str());
      return 0;
    } else if (a == "--help" || a == "-h") {
      std::puts(
          "usage: hcdctl [--socket PATH | --device N] status | reload | clear-fault | tare | record-start FILE | "
          "record-stop");
      return 0;
    } else if (request == "record-start" && !a.empty()) {
      // The daemon runs elsewhere: a relative FILE is relative to here.
      char cwd[4096];
      if (a[0] != '/' && !::getcwd(cwd, sizeof cwd)) {
        std::fprintf(stderr, "hcdctl: record-start: cannot resolve %s: %s\n", argv[i], std::strerror(errno));
        return 2;
      }
      request += " " + (a[0] == '/' ? a : std::string(cwd) + "/" + a);
    } else if (a.size() > 1 && a[0] == '-') {
      std::fprintf(stderr, "hcdctl: %s: unknown flag (hcdctl --help lists them)\n", argv[i]);
      return 2;
    } else {
      request += (request.empty() ? "" : " ") + a;
    }
  }
  if (request.empty()) {
    std::fputs("hcdctl: no request (status, reload, clear-fault, tare, record-start FILE, record-stop)\n", stderr);
    return 2;
  }
  const std::string path = parakin::hcd::control_socket_path(socket_path, device);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path) {
    std::fprintf(stderr, "hcdctl: --socket: bad path \"%s\"\n", path.c_str());
    return 2;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISSOCK(st.st_mode)) {
    std::fprintf(stderr, "hcdctl: %s: not a socket (%s; is this hcd's control socket?)\n", path.c_str(),
                 S_ISDIR(st.st_mode)   ? "a directory"
                 : S_ISREG(st.st_mode) ? "a regular file"
                                       : "not a socket file");
    return 2;
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    std::fprintf(stderr, "hcdctl: cannot connect to %s: %s (is hcd running?)\n", path.c_str(), std::strerror(errno));
    return 2;
  }
  request += "\n";
  if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) != ssize_t(request.size())) {
    std::fprintf(stderr, "hcdctl: cannot send to %s: %s\n", path.c_str(), std::strerror(errno));
    return 2;
  }
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  std::string reply;
  char buf[512];
  ssize_t n;
  while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0) reply.append(buf, std::size_t(n));
  ::close(fd);
  if (n < 0 && reply.empty()) {
    std::fprintf(stderr, "hcdctl: no reply from %s within 5 s (%s): is hcd stopped?\n", path.c_str(),
                 std::strerror(errno));
    return 2;
  }
  std::fputs(reply.c_str(), stdout);
  return reply.rfind("ok", 0) == 0 ? 0 : 1;
}
