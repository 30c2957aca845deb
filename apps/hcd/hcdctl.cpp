// hcdctl: talks to a running hcd over its Unix control socket (docs/hcd.md).
//   hcdctl [--socket PATH] status | reload | clear-fault | tare | record-start FILE | record-stop
// Exit status: 0 for an "ok" reply, 1 for an "error" reply, 2 for a usage or connection error.

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "control.hpp"

int main(int argc, char** argv) {
  std::string socket_path, request;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--socket" && i + 1 < argc) {
      socket_path = argv[++i];
    } else if (a == "--help" || a == "-h") {
      std::puts("usage: hcdctl [--socket PATH] status | reload | clear-fault | tare | record-start FILE | record-stop");
      return 0;
    } else {
      request += (request.empty() ? "" : " ") + a;
    }
  }
  if (request.empty()) {
    std::fputs("hcdctl: no request (status, reload, clear-fault, tare, record-start FILE, record-stop)\n", stderr);
    return 2;
  }
  const std::string path = parakin::hcd::control_socket_path(socket_path);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path) {
    std::fprintf(stderr, "hcdctl: --socket: bad path \"%s\"\n", path.c_str());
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
  std::string reply;
  char buf[512];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, std::size_t(n));
  ::close(fd);
  std::fputs(reply.c_str(), stdout);
  return reply.rfind("ok", 0) == 0 ? 0 : 1;
}
