#include "gptpolicy/providers/anthropic.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

namespace {

// Messages API blocks (anthropic-sdk-typescript: TextBlockParam, ImageBlockParam,
// ToolUseBlockParam, ToolResultBlockParam). Messages alternate user / assistant: consecutive
// user content (tool results, then the fresh observation) is merged, tool_result blocks first.
class AnthropicShapes : public TurnShapes {
 public:
  json text_part(const std::string& text) const override {
    return {{"type", "text"}, {"text", text}};
  }
  json image_part(const context::Block& b) const override {
    return {
        {"type", "image"},
        {"source", {{"type", "base64"}, {"media_type", "image/jpeg"}, {"data", jpeg_base64(b)}}}};
  }
  void user(json parts) override { append("user", std::move(parts)); }
  void assistant_text(const std::string& text) override {
    append("assistant", json::array({text_part(text)}));
  }
  void assistant_call(const context::Turn& t) override {
    json blocks = json::array();
    // Thinking blocks go back unchanged before the tool_use they led to.
    if (t.api_items.is_array())
      for (const auto& item : t.api_items)
        if (item.is_object()) blocks.push_back(item);
    blocks.push_back({{"type", "tool_use"},
                      {"id", t.call_id},
                      {"name", t.tool_name},
                      {"input", arguments_object(t.tool_arguments)}});
    append("assistant", std::move(blocks));
  }
  void tool_result(const context::Turn& t, const std::string& text) override {
    append("user", json::array({{{"type", "tool_result"},
                                 {"tool_use_id", t.call_id},
                                 {"content", text},
                                 {"is_error", t.is_error}}}));
  }
  json messages = json::array();

 private:
  void append(const std::string& role, json blocks) {
    if (blocks.empty()) return;
    if (!messages.empty() && messages.back()["role"] == role)
      for (auto& b : blocks) messages.back()["content"].push_back(std::move(b));
    else
      messages.push_back({{"role", role}, {"content", std::move(blocks)}});
  }
};

}  // namespace

std::string AnthropicProvider::path() const { return "/v1/messages"; }

std::vector<std::pair<std::string, std::string>> AnthropicProvider::auth_headers() const {
  return {{"x-api-key", options_.api_key}, {"anthropic-version", "2023-06-01"}};
}

json AnthropicProvider::build_body(const context::Conversation& c) const {
  AnthropicShapes shapes;
  map_turns(c, shapes);
  json body = {{"model", options_.model},
               {"max_tokens", options_.max_output_tokens},
               {"system", system_text(c)},
               {"messages", std::move(shapes.messages)}};
  if (options_.tool_mode != "json" && c.tools.is_array() && !c.tools.empty()) {
    json tools = json::array();
    for (const auto& tool : c.tools)
      tools.push_back({{"name", tool["name"]},
                       {"description", tool["description"]},
                       {"input_schema", tool["parameters"]}});
    body["tools"] = tools;
    body["tool_choice"] = {{"type", "any"}, {"disable_parallel_tool_use", true}};
  }
  return body;
}

Expected<Reply, ProviderError> AnthropicProvider::parse(const json& body) const {
  return parse_anthropic(body);
}

}  // namespace gptpolicy::providers
