// Any byte string as an Anthropic Messages response body: a Reply or bad_response, never a crash,
// a throw or undefined behaviour; a reply keeps its own invariants.
#include <cstddef>
#include <cstdint>

#include "gptpolicy/providers/reply_parsers.hpp"
#include "reply_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return fuzz_response_body(data, size, gptpolicy::providers::parse_anthropic);
}
