#include "gptpolicy/providers/anthropic.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

std::string AnthropicProvider::path() const { return "/v1/messages"; }

std::vector<std::pair<std::string, std::string>> AnthropicProvider::auth_headers() const {
  return {{"x-api-key", options_.api_key}, {"anthropic-version", "2023-06-01"}};
}

json AnthropicProvider::build_body(const context::Conversation& c) const {
  // Messages alternate user / assistant: consecutive user content (tool results, then the fresh
  // observation) is merged into one user message, tool_result blocks first.
  json messages = json::array();
  auto append = [&](const std::string& role, json blocks) {
    if (blocks.empty()) return;
    if (!messages.empty() && messages.back()["role"] == role)
      for (auto& b : blocks) messages.back()["content"].push_back(std::move(b));
    else
      messages.push_back({{"role", role}, {"content", std::move(blocks)}});
  };
  bool last_native = false;
  for (const auto& t : c.turns) {
    if (t.role == context::Turn::Role::user) {
      json blocks = json::array();
      for (const auto& b : t.blocks) {
        if (b.kind == context::Block::Kind::text) {
          if (!b.text.empty()) blocks.push_back({{"type", "text"}, {"text", b.text}});
        } else {
          blocks.push_back({{"type", "text"}, {"text", image_caption(b)}});
          blocks.push_back({{"type", "image"},
                            {"source", {{"type", "base64"}, {"media_type", "image/jpeg"},
                                        {"data", jpeg_data_url(b).substr(23)}}}});
        }
      }
      append("user", blocks);
    } else if (t.role == context::Turn::Role::assistant) {
      last_native = !t.tool_name.empty();
      if (last_native) {
        json input = t.tool_arguments;
        if (input.is_string()) input = json::parse(input.get<std::string>(), nullptr, false);
        if (!input.is_object()) input = json::object();
        append("assistant", json::array({{{"type", "tool_use"}, {"id", t.call_id}, {"name", t.tool_name}, {"input", input}}}));
      } else {
        const std::string text = t.blocks.empty() || t.blocks[0].text.empty() ? "(empty reply)" : t.blocks[0].text;
        append("assistant", json::array({{{"type", "text"}, {"text", text}}}));
      }
    } else {
      const std::string text = t.blocks.empty() ? "" : t.blocks[0].text;
      if (last_native && !t.call_id.empty())
        append("user", json::array({{{"type", "tool_result"}, {"tool_use_id", t.call_id},
                                     {"content", text}, {"is_error", t.is_error}}}));
      else
        append("user", json::array({{{"type", "text"}, {"text", "Result of your previous reply: " + text}}}));
    }
  }
  json body = {{"model", options_.model}, {"max_tokens", options_.max_output_tokens},
               {"system", system_text(c)}, {"messages", messages}};
  if (options_.tool_mode != "json" && !c.tools.empty()) {
    json tools = json::array();
    for (const auto& tool : c.tools)
      tools.push_back({{"name", tool["name"]}, {"description", tool["description"]}, {"input_schema", tool["parameters"]}});
    body["tools"] = tools;
    body["tool_choice"] = {{"type", "any"}};
  }
  return body;
}

Expected<Reply, ProviderError> AnthropicProvider::parse(const json& body) const {
  Reply r;
  std::string text;
  for (const auto& block : body.value("content", json::array())) {
    const std::string type = block.value("type", "");
    if (type == "tool_use") {
      if (++r.tool_calls == 1) {
        r.tool_name = block.value("name", "");
        r.tool_arguments = block.value("input", json::object());
        r.call_id = block.value("id", "");
      }
    } else if (type == "text") {
      text += block.value("text", "");
    }
  }
  set_reply_text(r, text);
  const json u = body.value("usage", json::object());
  r.usage = {{"input_tokens", u.value("input_tokens", 0)},
             {"cached_tokens", u.value("cache_read_input_tokens", 0)},
             {"cache_creation_tokens", u.value("cache_creation_input_tokens", 0)},
             {"output_tokens", u.value("output_tokens", 0)},
             {"reasoning_tokens", 0},
             {"usage_reported", body.contains("usage")}};
  return r;
}

}  // namespace gptpolicy::providers
