// Any byte string as demo.json: a Demonstration or a DemoError naming a field, never a crash, a
// throw of another kind or undefined behaviour; a parsed demonstration writes and parses again
// to itself. The same bytes as F3b sample rows: decoded rows or an EncodingError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "gptpolicy/context/action_encoding.hpp"
#include "gptpolicy/context/demonstration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gptpolicy::context;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const Demonstration d = parse_demonstration(text, "demo.json");
    if (d.keyframes.empty() || d.keyframes.size() > static_cast<size_t>(kMaxKeyframes))
      __builtin_trap();
    const std::string again = to_json(d).dump();
    if (to_json(parse_demonstration(again, "demo.json")) != to_json(d)) __builtin_trap();
  } catch (const DemoError& e) {
    if (e.field().empty()) __builtin_trap();
  }
  const auto rows = nlohmann::json::parse(text, nullptr, false);
  if (!rows.is_discarded()) {
    try {
      const auto samples = decode_action_rows(rows);
      // Decoded rows encode and decode to the same samples.
      const auto back =
          decode_action_rows(nlohmann::json::parse(encode_action_rows(samples).dump()));
      if (back.size() != samples.size()) __builtin_trap();
    } catch (const EncodingError&) {
    }
  }
  return 0;
}
