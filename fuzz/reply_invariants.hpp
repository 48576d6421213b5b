// Invariants every parsed Reply keeps, shared by the response fuzzers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "gptpolicy/providers/provider.hpp"

inline void fuzz_check_reply(const gptpolicy::providers::Reply& r) {
  // A call is counted exactly when one was taken; its text is the call as JSON.
  if (r.tool_name.has_value() != (r.tool_calls > 0)) __builtin_trap();
  if (r.tool_name) {
    const auto again = nlohmann::json::parse(r.text, nullptr, false);
    if (!again.is_object() || again["name"] != *r.tool_name) __builtin_trap();
    if (!r.tool_arguments.is_string() && !r.tool_arguments.is_object()) __builtin_trap();
  }
  for (const char* k : {"input_tokens", "cached_tokens", "cache_creation_tokens", "output_tokens",
                        "reasoning_tokens"}) {
    const auto it = r.usage.find(k);
    if (it == r.usage.end() || !it->is_number_integer() || it->get<long long>() < 0)
      __builtin_trap();
  }
  if (!r.api_items.is_array()) __builtin_trap();
}

//! One fuzz input as a response body for parse: a Reply that keeps its invariants, or
//! bad_response; any other error code traps.
template <class Parse>
int fuzz_response_body(const uint8_t* data, size_t size, Parse parse) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json body = nlohmann::json::parse(text, nullptr, false);
  if (body.is_discarded()) return 0;
  const auto reply = parse(body);
  if (!reply) {
    if (reply.error().code != gptpolicy::providers::ProviderErrorCode::bad_response)
      __builtin_trap();
    return 0;
  }
  fuzz_check_reply(*reply);
  return 0;
}
