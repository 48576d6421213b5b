// The three APIs' response bodies turned into a Reply, without HTTP (the fuzzers call these).
// A body that leaves the vendor's shape anywhere we read is bad_response, never an exception.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "gptpolicy/providers/provider.hpp"

namespace gptpolicy::providers {

//! OpenAI Responses: output items function_call, message (output_text, refusal), reasoning.
Expected<Reply, ProviderError> parse_openai_responses(const nlohmann::json& body);
//! OpenAI Chat Completions and compatible servers: choices[0].message content / tool_calls.
Expected<Reply, ProviderError> parse_openai_chat(const nlohmann::json& body);
//! Anthropic Messages: content blocks tool_use, text, thinking, redacted_thinking.
Expected<Reply, ProviderError> parse_anthropic(const nlohmann::json& body);

//! Sets reply.text: the native call as {"name", "arguments"}, or the model's text.
void set_reply_text(Reply& reply, const std::string& text);

}  // namespace gptpolicy::providers
