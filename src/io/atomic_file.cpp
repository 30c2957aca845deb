// SPDX-License-Identifier: BSD-3-Clause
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
const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

[[noreturn]] void not_regular(mode_t mode) {
  throw std::runtime_error(std::string("not a regular file (") + file_kind(mode) + ")");
}

}  // namespace

LineRead read_line(std::istream& in, std::string& line, std::size_t max_bytes) {
  line.clear();
  bool too_long = false, any = false;
  std::streambuf& buf = *in.rdbuf();
  for (;;) {
    const int c = buf.sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return too_long ? LineRead::too_long : any ? LineRead::line : LineRead::end;
    }
    if (c == '\n') return too_long ? LineRead::too_long : LineRead::line;
    if (c == '\0') return LineRead::binary;
    any = true;
    if (line.size() < max_bytes)
      line.push_back(char(c));
    else
      too_long = true;
  }
}

std::string read_regular_file(const std::string& path, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO without a writer does not wait; the fstat refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) write_error("cannot open", errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    write_error("cannot read", err);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    not_regular(st.st_mode);
  }
  if (std::size_t(st.st_size) > max_bytes) {
    ::close(fd);
    throw std::runtime_error("larger than " + std::to_string(max_bytes) + " bytes");
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      write_error("cannot read", err);
    }
    if (n == 0) break;
    text.append(buf, std::size_t(n));
    if (text.size() > max_bytes) {
      ::close(fd);
      throw std::runtime_error("larger than " + std::to_string(max_bytes) + " bytes");
    }
  }
  ::close(fd);
  return text;
}

std::string output_target(const std::string& path) {
  std::string target = path;
  struct stat st {};
  for (int hops = 0; ::lstat(target.c_str(), &st) == 0 && S_ISLNK(st.st_mode); ++hops) {
    char link[4096];
    const ssize_t n = ::readlink(target.c_str(), link, sizeof link - 1);
    if (n < 0 || hops > 40) write_error("cannot follow the symlink", n < 0 ? errno : ELOOP);
    const std::string to(link, std::size_t(n));
    const std::size_t slash = target.find_last_of('/');
    target = to[0] == '/' || slash == std::string::npos ? to : target.substr(0, slash + 1) + to;
  }
  if (::stat(target.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) not_regular(st.st_mode);
  } else if (errno != ENOENT) {
    write_error("cannot write", errno);
  }
  const std::size_t slash = target.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : target.substr(0, slash);
  if (slash + 1 == target.size()) throw std::runtime_error("cannot write: not a file name");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) write_error("cannot write in " + dir, errno);
  return target;
}

void check_outputs(const std::vector<std::string>& paths) {
  std::vector<std::string> targets;
  for (const std::string& p : paths) {
    try {
      targets.push_back(output_target(p));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(p + ": " + e.what());
    }
  }
  for (std::size_t i = 0; i < targets.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      struct stat a {
      }, b{};
      const bool both_exist = ::stat(targets[i].c_str(), &a) == 0 && ::stat(targets[j].c_str(), &b) == 0;
      if (targets[i] == targets[j] || (both_exist && a.st_dev == b.st_dev && a.st_ino == b.st_ino))
        throw std::runtime_error(paths[i] + ": the same file as the other output " + paths[j]);
    }
}

void write_file_atomically(const std::string& requested, const std::string& text) {
  const std::string path = output_target(requested);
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
    tmp =
        (dir == "/" ? "" : dir) + "/." + base + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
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
