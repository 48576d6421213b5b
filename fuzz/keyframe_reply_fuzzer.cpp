// Any byte string: the keyframe selector's reply parser never crashes, and what it accepts obeys
// the rules it was given (supplied indices only, increasing, within the limit, required kept).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gptpolicy/context/keyframe_selection.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gptpolicy::context;
  // The first byte picks the rules so that limits and required frames vary too.
  const int shape = size > 0 ? data[0] : 0;
  ReplyRules rules;
  for (int i = 0; i < 30; i += 1 + (shape & 3)) rules.allowed.push_back(i);
  rules.max_keyframes = 1 + (shape >> 4);
  if (shape & 8) rules.required = {rules.allowed.front(), rules.allowed.back()};
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = parse_selection_reply(text, rules);
  if (!r) {
    if (r.error().message.empty()) __builtin_trap();
    return 0;
  }
  const auto& k = r->keyframes;
  if (k.empty() || static_cast<int>(k.size()) > rules.max_keyframes) __builtin_trap();
  for (std::size_t i = 0; i < k.size(); ++i) {
    if (!std::binary_search(rules.allowed.begin(), rules.allowed.end(), k[i].candidate))
      __builtin_trap();
    if (i > 0 && k[i].candidate <= k[i - 1].candidate) __builtin_trap();
  }
  for (int req : rules.required)
    if (std::none_of(k.begin(), k.end(), [req](const auto& x) { return x.candidate == req; }))
      __builtin_trap();
  // What was accepted serializes and parses again to the same selection.
  auto again = parse_selection_reply(to_json(*r).dump(), rules);
  if (!again || to_json(*again) != to_json(*r)) __builtin_trap();
  return 0;
}
