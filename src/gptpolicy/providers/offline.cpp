#include "gptpolicy/providers/offline.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/interrupt.hpp"

namespace gptpolicy::providers {

Expected<Reply, ProviderError> ScriptedProvider::decide(const context::Conversation&) {
  Reply r;
  r.text = oracle_();
  return r;
}

Expected<Reply, ProviderError> NoopProvider::decide(const context::Conversation&) {
  Reply r;
  r.text =
      R"({"name": "done", "arguments": {"summary": "noop policy: no action taken", "hindsight": ""}})";
  return r;
}

ReplayProvider::ReplayProvider(const std::string& path, std::size_t reply_limit,
                               std::size_t max_file_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("replay: cannot open " + path);
  const BoundedRead file = read_bounded(in, max_file_bytes);
  if (file.too_large)
    throw std::runtime_error("replay: " + path + " is larger than " +
                             std::to_string(max_file_bytes) +
                             " bytes; split it or replay fewer decisions");
  if (in.bad()) throw std::runtime_error("replay: cannot read " + path);
  std::size_t at = 0;
  while (at < file.bytes.size()) {
    std::size_t end = file.bytes.find('\n', at);
    if (end == std::string::npos) end = file.bytes.size();
    std::size_t len = end - at;
    if (len > 0 && file.bytes[at + len - 1] == '\r') --len;
    // limit + 1 bytes are enough for the protocol to refuse the line as too_large.
    lines_.push_back(file.bytes.substr(at, std::min(len, reply_limit + 1)));
    at = end + 1;
  }
}

Expected<Reply, ProviderError> ReplayProvider::decide(const context::Conversation&) {
  if (next_ >= lines_.size())
    return unexpected(ProviderError{ProviderErrorCode::replay_exhausted,
                                    "the replay file has no more replies", false});
  // Every line goes as it was recorded: a JSON object line is that object's text, and fenced,
  // broken or prose lines are the raw text a model might send.
  Reply r;
  r.text = lines_[next_++];
  return r;
}

HumanProvider::LineEnd HumanProvider::read_line(std::string& line) {
  line.clear();
  bool dropping = false;
  for (;;) {
    const std::size_t nl = pending_.find('\n');
    const std::size_t take = nl == std::string::npos ? pending_.size() : nl;
    if (!dropping) {
      line.append(pending_, 0, std::min(take, limit_ + 1 - line.size()));
      dropping = line.size() > limit_;
    }
    if (nl != std::string::npos) {
      pending_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return LineEnd::line;
    }
    pending_.clear();
    if (!interrupt::wait_readable(fd_, -1))
      return interrupt::requested() ? LineEnd::interrupted : LineEnd::error;
    char buf[4096];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) return LineEnd::error;
    if (n == 0) return line.empty() ? LineEnd::end_of_input : LineEnd::line;
    pending_.assign(buf, static_cast<std::size_t>(n));
  }
}

Expected<Reply, ProviderError> HumanProvider::decide(const context::Conversation& conversation) {
  out_ << "\n--- step " << conversation.step << ": type one tool call as JSON on one line, or "
       << "\"say TEXT\" for an operator message (empty line or end of input stops) ---\n";
  if (!conversation.turns.empty())
    for (const auto& b : conversation.turns.back().blocks)
      if (b.kind == context::Block::Kind::text) out_ << b.text.substr(0, 2000) << "\n";
  std::string line;
  for (;;) {
    out_ << "> " << std::flush;
    switch (read_line(line)) {
      case LineEnd::interrupted:
        return unexpected(ProviderError{ProviderErrorCode::interrupted,
                                        "interrupted while waiting for the operator", false});
      case LineEnd::error:
        return unexpected(ProviderError{
            ProviderErrorCode::interrupted,
            std::string("the operator's input failed: ") + std::strerror(errno), false});
      case LineEnd::end_of_input:
        return unexpected(
            ProviderError{ProviderErrorCode::interrupted, "the operator ended the episode", false});
      case LineEnd::line:
        break;
    }
    // A tool call is a JSON object, so "say " never starts a reply.
    const std::size_t prefix = std::strlen(kSayPrefix);
    if (line != "say" && line.rfind(kSayPrefix, 0) != 0) break;
    const std::string text =
        context::clean_message_text(line.size() > prefix ? line.substr(prefix) : "");
    if (text.empty()) {
      out_ << "(say what? \"say TEXT\" sends TEXT as an operator message)\n";
      continue;
    }
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    messages_.push({"terminal", text, t});
    out_ << "(operator message kept for the next decision; now the reply for step "
         << conversation.step << ")\n";
  }
  if (line.empty())
    return unexpected(
        ProviderError{ProviderErrorCode::interrupted, "the operator ended the episode", false});
  Reply r;
  r.text = std::move(line);
  return r;
}

}  // namespace gptpolicy::providers
