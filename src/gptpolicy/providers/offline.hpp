// Providers that need no network: scripted oracle, noop, replay of recorded replies, and a human
// typing replies in the terminal.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "gptpolicy/context/operator_messages.hpp"
#include "gptpolicy/providers/provider.hpp"

namespace gptpolicy::providers {

//! Replies with whatever the oracle callback returns (a task's privileged-state oracle).
class ScriptedProvider : public Provider {
 public:
  explicit ScriptedProvider(std::function<std::string()> oracle) : oracle_(std::move(oracle)) {}
  std::string name() const override { return "scripted"; }
  Expected<Reply, ProviderError> decide(const context::Conversation&) override;

 private:
  std::function<std::string()> oracle_;
};

//! Calls done at once: its outcome must be failure on every task (checkers are not vacuous).
class NoopProvider : public Provider {
 public:
  std::string name() const override { return "noop"; }
  Expected<Reply, ProviderError> decide(const context::Conversation&) override;
};

//! One reply per line of a file, sent as it is: a JSON object line is that object's text, any
//! other line (fenced, broken, prose) raw text. A line longer than reply_limit is kept to
//! reply_limit + 1 bytes, so that decision is refused as too_large. The end of the file is the
//! error replay_exhausted.
class ReplayProvider : public Provider {
 public:
  static constexpr std::size_t kMaxFileBytes = std::size_t{64} << 20;
  //! Throws std::runtime_error when the file cannot be read or is larger than max_file_bytes.
  explicit ReplayProvider(const std::string& path, std::size_t reply_limit = std::size_t{1} << 20,
                          std::size_t max_file_bytes = kMaxFileBytes);
  std::string name() const override { return "replay"; }
  Expected<Reply, ProviderError> decide(const context::Conversation&) override;
  size_t remaining() const { return lines_.size() - next_; }

 private:
  std::vector<std::string> lines_;
  size_t next_ = 0;
};

//! The operator types each reply (one line) after seeing the observation summary. The line is
//! read from a file descriptor (stdin; a pipe in tests), bounded to reply_limit + 1 bytes, and an
//! operator interrupt ends the wait. A line starting with "say " is not a reply but an operator
//! message (source "terminal") for the next decision's observation; the wait for the reply goes
//! on after it.
class HumanProvider : public Provider {
 public:
  static constexpr const char* kSayPrefix = "say ";
  HumanProvider(int in_fd, std::ostream& out, std::size_t reply_limit = std::size_t{1} << 20)
      : fd_(in_fd), out_(out), limit_(reply_limit) {}
  std::string name() const override { return "human"; }
  Expected<Reply, ProviderError> decide(const context::Conversation& conversation) override;
  //! The messages typed with "say ": give it to EpisodeOptions::operator_channel.
  context::OperatorChannel& operator_messages() { return messages_; }

 private:
  enum class LineEnd { line, end_of_input, interrupted, error };
  //! One line without its newline; more than limit_ bytes are read on and dropped.
  LineEnd read_line(std::string& line);
  int fd_;
  std::ostream& out_;
  std::size_t limit_;
  std::string pending_;  //!< bytes read past the last newline
  context::QueueOperatorChannel messages_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace gptpolicy::providers
