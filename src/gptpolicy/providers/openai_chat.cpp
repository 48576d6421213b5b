#include "gptpolicy/providers/openai_chat.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

std::string OpenAiChatProvider::path() const { return "/chat/completions"; }

std::vector<std::pair<std::string, std::string>> OpenAiChatProvider::auth_headers() const {
  // Local servers often need no key; an empty key sends no Authorization header.
  if (options_.api_key.empty()) return {};
  return {{"Authorization", "Bearer " + options_.api_key}};
}

json OpenAiChatProvider::build_body(const context::Conversation& c) const {
  json messages = json::array({{{"role", "system"}, {"content", system_text(c)}}});
  bool last_native = false;
  for (const auto& t : c.turns) {
    if (t.role == context::Turn::Role::user) {
      json parts = json::array();
      for (const auto& b : t.blocks) {
        if (b.kind == context::Block::Kind::text) {
          parts.push_back({{"type", "text"}, {"text", b.text}});
        } else {
          parts.push_back({{"type", "text"}, {"text", image_caption(b)}});
          parts.push_back({{"type", "image_url"}, {"image_url", {{"url", jpeg_data_url(b)}, {"detail", options_.image_detail}}}});
        }
      }
      messages.push_back({{"role", "user"}, {"content", parts}});
    } else if (t.role == context::Turn::Role::assistant) {
      last_native = !t.tool_name.empty();
      if (last_native) {
        const json& a = t.tool_arguments;
        messages.push_back({{"role", "assistant"}, {"content", nullptr},
                            {"tool_calls", {{{"id", t.call_id}, {"type", "function"},
                                             {"function", {{"name", t.tool_name},
                                                           {"arguments", a.is_string() ? a.get<std::string>() : a.dump()}}}}}}});
      } else {
        messages.push_back({{"role", "assistant"}, {"content", t.blocks.empty() ? "" : t.blocks[0].text}});
      }
    } else {
      const std::string text = t.blocks.empty() ? "" : t.blocks[0].text;
      // Tool messages carry text only; the fresh images follow in the next user message.
      if (last_native && !t.call_id.empty())
        messages.push_back({{"role", "tool"}, {"tool_call_id", t.call_id}, {"content", text}});
      else
        messages.push_back({{"role", "user"}, {"content", "Result of your previous reply: " + text}});
    }
  }
  json body = {{"model", options_.model}, {"messages", messages}, {"max_tokens", options_.max_output_tokens}};
  if (options_.tool_mode != "json" && !c.tools.empty()) {
    json tools = json::array();
    // OpenAI itself takes strict function schemas; local servers are sent plain ones.
    const bool openai = options_.base_url.find("api.openai.com") != std::string::npos;
    for (const auto& tool : c.tools) {
      json fn = {{"name", tool["name"]}, {"description", tool["description"]}, {"parameters", tool["parameters"]}};
      if (openai && strict_compatible(tool["parameters"])) {
        fn["parameters"] = strict_schema(tool["parameters"]);
        fn["strict"] = true;
      }
      tools.push_back({{"type", "function"}, {"function", fn}});
    }
    body["tools"] = tools;
    body["tool_choice"] = "auto";  // "required" is not understood by every local server
  }
  return body;
}

Expected<Reply, ProviderError> OpenAiChatProvider::parse(const json& body) const {
  const json choices = body.value("choices", json::array());
  if (!choices.is_array() || choices.empty())
    return unexpected(ProviderError{"bad_response", "openai-chat: the response has no choices", true, std::nullopt, 200});
  const json& msg = choices[0].value("message", json::object());
  Reply r;
  const json calls = msg.value("tool_calls", json::array());
  if (calls.is_array())
    for (size_t i = 0; i < calls.size(); ++i) {
      if (++r.tool_calls > 1) continue;
      const json fn = calls[i].value("function", json::object());
      r.tool_name = fn.value("name", "");
      // Local servers may give the arguments as an object, or no call id.
      r.tool_arguments = fn.contains("arguments") ? fn["arguments"] : json::object();
      r.call_id = calls[i].value("id", "");
      if (r.call_id.empty()) r.call_id = "call_gptpolicy_" + std::to_string(i);
    }
  const json content = msg.value("content", json());
  const std::string text = content.is_string() ? content.get<std::string>() : "";
  set_reply_text(r, text);
  r.usage = openai_usage(body, "prompt_tokens", "completion_tokens");
  return r;
}

}  // namespace gptpolicy::providers
