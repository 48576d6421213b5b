// Any byte string up to the size limit: no crash, hang, or unbounded memory in reply handling.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gptpolicy/protocol/request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gptpolicy::protocol;
  static const ToolCatalog& bimanual = ToolCatalog::builtin(Embodiment::bimanual);
  static const ToolCatalog& single = ToolCatalog::builtin(Embodiment::single);
  // The optional wait tool enabled (--tools +wait).
  static const ToolCatalog& with_wait = ToolCatalog::builtin(Embodiment::bimanual, {"wait"});
  // The mobile body's tools (a kino profile's "tools": move_base, turn_head, move_waist).
  static const ToolCatalog& mobile =
      ToolCatalog::builtin(Embodiment::bimanual, ToolCatalog::builtin_embodiment_tools());
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto& catalog = size > 0 && (data[0] & 1)   ? single
                        : size > 0 && (data[0] & 4) ? mobile
                        : size > 0 && (data[0] & 2) ? with_wait
                                                    : bimanual;
  auto call = normalize_reply(text, catalog);
  // Every refusal carries a real reason code and a message.
  if (!call &&
      (!reason_from_string(to_string(call.error().reason)) || call.error().message.empty()))
    __builtin_trap();
  if (call) {
    // The normalized call must serialize and normalize again to itself.
    const std::string again = call->to_json().dump();
    auto second = normalize_reply(again, catalog);
    if (!second || second->to_json() != call->to_json()) __builtin_trap();
  }
  return 0;
}
