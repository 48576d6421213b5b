#include "gptpolicy/providers/offline.hpp"

#include <fstream>
#include <stdexcept>

namespace gptpolicy::providers {

Expected<Reply, ProviderError> ScriptedProvider::decide(const context::Conversation&) {
  Reply r;
  r.text = oracle_();
  return r;
}

Expected<Reply, ProviderError> NoopProvider::decide(const context::Conversation&) {
  Reply r;
  r.text = R"({"name": "done", "arguments": {"summary": "noop policy: no action taken", "hindsight": ""}})";
  return r;
}

ReplayProvider::ReplayProvider(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("replay: cannot open " + path);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines_.push_back(line);
  }
}

Expected<Reply, ProviderError> ReplayProvider::decide(const context::Conversation&) {
  if (next_ >= lines_.size())
    return unexpected(ProviderError{"replay_exhausted", "the replay file has no more replies", false});
  const std::string& line = lines_[next_++];
  // Every line goes as it was recorded: a JSON object line is that object's text, and fenced,
  // broken or prose lines are the raw text a model might send.
  Reply r;
  r.text = line;
  return r;
}

Expected<Reply, ProviderError> HumanProvider::decide(const context::Conversation& conversation) {
  out_ << "\n--- step " << conversation.step << ": type one tool call as JSON on one line "
       << "(empty line or end of input stops) ---\n";
  if (!conversation.turns.empty())
    for (const auto& b : conversation.turns.back().blocks)
      if (b.kind == context::Block::Kind::text) out_ << b.text.substr(0, 2000) << "\n";
  out_ << "> " << std::flush;
  std::string line;
  if (!std::getline(in_, line) || line.empty())
    return unexpected(ProviderError{"interrupted", "the operator ended the episode", false});
  Reply r;
  r.text = line;
  return r;
}

}  // namespace gptpolicy::providers
