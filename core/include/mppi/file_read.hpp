// Reading a data file (configuration, map) whole, refusing what is not a
// regular file or is larger than a limit: a FIFO, a device such as /dev/zero
// or a huge file is a one-line error, never a hang or an exhausted memory.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>

namespace mppi {

/// Reads `path` into *out. The file is opened with O_NONBLOCK (opening a FIFO
/// does not wait for a writer) and checked with fstat on the opened
/// descriptor: it must be a regular file of at most `max_bytes`. On failure
/// *error is "<path>: <cause>; <fix>" (one line) and false is returned.
/// `what` names the kind of file in the messages ("configuration file").
inline bool read_regular_file(const std::string& path, std::size_t max_bytes, const char* what, std::string* out,
                              std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0)
    return fail(std::string("cannot open ") + what + ": " + std::strerror(errno) +
                "; check the path and its permissions");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(std::string("cannot stat ") + what + ": " + std::strerror(e));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    const char* kind = S_ISFIFO(st.st_mode)  ? "a FIFO"
                       : S_ISCHR(st.st_mode) ? "a character device"
                       : S_ISBLK(st.st_mode) ? "a block device"
                       : S_ISDIR(st.st_mode) ? "a directory"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    return fail(std::string("is ") + kind + ", not a regular file; give a " + what + " on disk");
  }
  if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
    ::close(fd);
    return fail(std::string("the ") + what + " has " + std::to_string(static_cast<long long>(st.st_size)) +
                " bytes, more than the limit of " + std::to_string(max_bytes) + " bytes");
  }
  std::string data;
  data.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  // Read at most max_bytes + 1 so that a file growing while it is read is
  // still caught by the limit.
  for (;;) {
    if (got == data.size()) {
      if (data.size() > max_bytes) break;
      data.resize(std::min(max_bytes + 1, data.size() + 65536));
    }
    const ssize_t n = ::read(fd, &data[got], data.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      return fail(std::string("read error: ") + std::strerror(e));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got > max_bytes)
    return fail(std::string("the ") + what + " grew past the limit of " + std::to_string(max_bytes) +
                " bytes while it was read");
  data.resize(got);
  *out = std::move(data);
  return true;
}

}  // namespace mppi
