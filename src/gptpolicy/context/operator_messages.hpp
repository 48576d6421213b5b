// Operator channels (paper F5, "online interaction"): where live operator messages come from.
// A file or FIFO named by `--operator-messages PATH`, one message per line; an in-process queue
// that the human provider's terminal and a task's simulated human push to; and several channels
// polled as one. Every poll is non-blocking and bounded.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/context/operator_channel.hpp"

namespace gptpolicy::context {

//! A message source that cannot be used: names the path and why.
class OperatorChannelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! Text as a message: invalid UTF-8 replaced by U+FFFD, control characters other than tab
//! dropped, surrounding blanks trimmed (the text goes into JSON events and API requests).
std::string clean_message_text(const std::string& raw);

//! Messages from a regular file (read incrementally as it grows; lines already there arrive at
//! the first poll) or a FIFO (opened O_NONBLOCK, so no writer is needed at the start; writers may
//! come and go). One message per line; blank lines are skipped; a line over max_line_bytes is cut
//! there and marked; at most max_messages_per_poll messages and max_bytes_per_poll bytes per
//! poll, the rest waits for the next poll.
class FileOperatorChannel : public OperatorChannel {
 public:
  static constexpr std::size_t kMaxLineBytes = 4096;
  static constexpr std::size_t kMaxMessagesPerPoll = 16;
  static constexpr std::size_t kMaxBytesPerPoll = 64 * 1024;

  //! Throws OperatorChannelError when the path is missing, not a regular file or FIFO, or
  //! cannot be opened for reading.
  explicit FileOperatorChannel(const std::filesystem::path& path, std::string source = "operator",
                               std::size_t max_line_bytes = kMaxLineBytes);
  ~FileOperatorChannel() override;
  FileOperatorChannel(const FileOperatorChannel&) = delete;
  FileOperatorChannel& operator=(const FileOperatorChannel&) = delete;

  std::vector<OperatorMessage> poll() override;
  bool is_fifo() const { return fifo_; }

  //! The path is usable as a message source (exists; regular file or FIFO; readable). Checks
  //! without opening a FIFO's other end; throws OperatorChannelError naming the path.
  static void check_path(const std::filesystem::path& path);

 private:
  //! Takes complete lines out of pending_ (and, when flush, the unfinished rest).
  void take_lines(std::vector<OperatorMessage>& out, bool flush);
  void emit(std::vector<OperatorMessage>& out, std::string line, bool cut);

  std::filesystem::path path_;
  std::string source_;
  std::size_t max_line_;
  int fd_ = -1;
  bool fifo_ = false;
  std::string pending_;    //!< bytes after the last complete line (at most max_line_ kept)
  bool dropping_ = false;  //!< the current line is over the limit: its rest is skipped
  std::vector<OperatorMessage> backlog_;  //!< complete lines over the per-poll cap
  std::chrono::steady_clock::time_point start_;
};

//! Messages pushed from inside the process (the human provider's terminal, a simulated human):
//! push from any thread, poll from the runner.
class QueueOperatorChannel : public OperatorChannel {
 public:
  void push(OperatorMessage message);
  std::vector<OperatorMessage> poll() override;

 private:
  std::mutex mutex_;
  std::vector<OperatorMessage> queue_;
};

//! Several channels as one: each poll collects theirs in the order they were added.
class CombinedOperatorChannel : public OperatorChannel {
 public:
  void add(OperatorChannel* channel);
  bool empty() const { return channels_.empty(); }
  std::vector<OperatorMessage> poll() override;

 private:
  std::vector<OperatorChannel*> channels_;
};

}  // namespace gptpolicy::context
