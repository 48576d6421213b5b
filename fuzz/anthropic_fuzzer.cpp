// Any byte string as an Anthropic Messages response body: a Reply or bad_response, never a crash,
// a throw or undefined behaviour; a reply keeps its own invariants.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

#include "gptpolicy/providers/reply_parsers.hpp"
#include "reply_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json body = nlohmann::json::parse(text, nullptr, false);
  if (body.is_discarded()) return 0;
  const auto reply = gptpolicy::providers::parse_anthropic(body);
  if (!reply) {
    if (reply.error().code != gptpolicy::providers::ProviderErrorCode::bad_response)
      __builtin_trap();
    return 0;
  }
  fuzz_check_reply(*reply);
  return 0;
}
