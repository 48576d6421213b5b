// Reading untrusted input with a size limit: never more than limit + 1 bytes are buffered, so an
// endless stream or an oversized reply is refused in bounded time and memory.
#pragma once

#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstddef>
#include <fstream>
#include <optional>
#include <string>

#include "gptpolicy/interrupt.hpp"

namespace gptpolicy {

struct BoundedRead {
  std::string bytes;       //!< at most limit + 1 bytes
  bool too_large = false;  //!< more than limit bytes were available
  bool interrupted = false;
  int error = 0;           //!< errno of a failed read, 0 otherwise
};

//! Reads fd to its end or until more than limit bytes arrived, whichever is first.
inline BoundedRead read_bounded(int fd, std::size_t limit) {
  BoundedRead out;
  char buf[65536];
  while (out.bytes.size() <= limit) {
    if (!interrupt::wait_readable(fd, -1)) {
      out.interrupted = interrupt::requested();
      if (!out.interrupted) out.error = EIO;
      break;
    }
    const std::size_t want = std::min(sizeof buf, limit + 1 - out.bytes.size());
    const ssize_t n = ::read(fd, buf, want);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) {
      out.error = errno;
      break;
    }
    if (n == 0) break;
    out.bytes.append(buf, static_cast<std::size_t>(n));
  }
  out.too_large = out.bytes.size() > limit;
  return out;
}

//! The same for a stream (files): reads at most limit + 1 bytes.
inline BoundedRead read_bounded(std::istream& in, std::size_t limit) {
  BoundedRead out;
  char buf[65536];
  while (out.bytes.size() <= limit && in) {
    in.read(buf, static_cast<std::streamsize>(std::min(sizeof buf, limit + 1 - out.bytes.size())));
    const auto n = in.gcount();
    if (n <= 0) break;
    out.bytes.append(buf, static_cast<std::size_t>(n));
  }
  out.too_large = out.bytes.size() > limit;
  return out;
}

//! One line from fd, read a byte at a time so nothing after the newline is consumed: the
//! operator's answers on one stdin are shared by a campaign and the runs it starts. Empty
//! optional at the end of input, on an interrupt or an error; at most limit bytes are kept.
inline std::optional<std::string> read_line_unbuffered(int fd, std::size_t limit = 4096) {
  std::string line;
  for (;;) {
    if (!interrupt::wait_readable(fd, -1)) return std::nullopt;
    char c = 0;
    const ssize_t n = ::read(fd, &c, 1);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return line.empty() ? std::nullopt : std::optional<std::string>(line);
    if (c == '\n') return line;
    if (line.size() < limit) line.push_back(c);
  }
}

}  // namespace gptpolicy
