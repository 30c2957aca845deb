#include "parakin/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace parakin {

namespace {
[[noreturn]] void write_error(const std::string& what, int err) {
  throw std::runtime_error(what + ": " + std::strerror(err));
}
}  // namespace

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  if (base.empty()) throw std::runtime_error("cannot write: not a file name");

  // A fresh name in the same directory (rename is atomic only within a file system);
  // O_EXCL so a concurrent writer never shares it. Mode 0666 & ~umask, as for any new file.
  static std::atomic<unsigned> counter{0};
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    tmp = (dir == "/" ? "" : dir) + "/." + base + ".tmp." + std::to_string(::getpid()) + "." +
          std::to_string(counter++);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) write_error("cannot create a temporary file in " + dir, errno);
  }
  if (fd < 0) write_error("cannot create a temporary file in " + dir, EEXIST);

  const auto abandon = [&](const std::string& what) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    write_error(what, err);
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::fchmod(fd, st.st_mode & 07777) != 0)
    abandon("cannot set permissions");
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("cannot write");
    }
    p += n;
    left -= std::size_t(n);
  }
  if (::fsync(fd) != 0) abandon("cannot sync");
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0) abandon("cannot write");
  if (::rename(tmp.c_str(), path.c_str()) != 0) abandon("cannot replace");
  // Make the rename itself durable; a file system that cannot sync a directory is not an error.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace parakin
