// Providers that need no network: scripted oracle, noop, replay of recorded replies, and a human
// typing replies in the terminal.
#pragma once

#include <functional>
#include <istream>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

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
//! other line (fenced, broken, prose) raw text. The end of the file is the error
//! replay_exhausted.
class ReplayProvider : public Provider {
 public:
  //! Throws std::runtime_error when the file cannot be read.
  explicit ReplayProvider(const std::string& path);
  std::string name() const override { return "replay"; }
  Expected<Reply, ProviderError> decide(const context::Conversation&) override;
  size_t remaining() const { return lines_.size() - next_; }

 private:
  std::vector<std::string> lines_;
  size_t next_ = 0;
};

//! The operator types each reply (one line) after seeing the observation summary.
class HumanProvider : public Provider {
 public:
  HumanProvider(std::istream& in, std::ostream& out) : in_(in), out_(out) {}
  std::string name() const override { return "human"; }
  Expected<Reply, ProviderError> decide(const context::Conversation& conversation) override;

 private:
  std::istream& in_;
  std::ostream& out_;
};

}  // namespace gptpolicy::providers
