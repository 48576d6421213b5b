// The Provider interface: one decision from a conversation, with usage. Offline providers
// (scripted, noop, replay, human) and HTTP model APIs implement it.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/expected.hpp"

namespace gptpolicy::providers {

struct Reply {
  std::string text;                      //!< the model's text (a JSON object in tool mode json)
  std::optional<std::string> tool_name;  //!< a native tool call, when the API returned one
  nlohmann::json tool_arguments;         //!< its arguments (object or JSON-encoded string)
  std::string call_id;
  int tool_calls = 0;  //!< native tool calls in the reply (more than one is a protocol error)
  nlohmann::json usage = nlohmann::json::object();  //!< tokens as reported, latency_s, retries
};

struct ProviderError {
  std::string code;  //!< replay_exhausted, interrupted, unauthorized, bad_request, unavailable...
  std::string message;
  bool retryable = false;
  std::optional<double> retry_after_s{};  //!< the server's requested delay
  long http_status{0};
};

class Provider {
 public:
  virtual ~Provider() = default;
  virtual std::string name() const = 0;
  virtual Expected<Reply, ProviderError> decide(const context::Conversation& conversation) = 0;
};

}  // namespace gptpolicy::providers
