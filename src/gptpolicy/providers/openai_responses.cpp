#include "gptpolicy/providers/openai_responses.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

std::string OpenAiResponsesProvider::path() const { return "/responses"; }

std::vector<std::pair<std::string, std::string>> OpenAiResponsesProvider::auth_headers() const {
  return {{"Authorization", "Bearer " + options_.api_key}};
}

json OpenAiResponsesProvider::build_body(const context::Conversation& c) const {
  json input = json::array();
  bool last_native = false;
  for (const auto& t : c.turns) {
    if (t.role == context::Turn::Role::user) {
      json parts = json::array();
      for (const auto& b : t.blocks) {
        if (b.kind == context::Block::Kind::text) {
          parts.push_back({{"type", "input_text"}, {"text", b.text}});
        } else {
          parts.push_back({{"type", "input_text"}, {"text", image_caption(b)}});
          parts.push_back({{"type", "input_image"}, {"image_url", jpeg_data_url(b)}, {"detail", options_.image_detail}});
        }
      }
      input.push_back({{"role", "user"}, {"content", parts}});
    } else if (t.role == context::Turn::Role::assistant) {
      last_native = !t.tool_name.empty();
      if (last_native) {
        const json& a = t.tool_arguments;
        input.push_back({{"type", "function_call"}, {"call_id", t.call_id}, {"name", t.tool_name},
                         {"arguments", a.is_string() ? a.get<std::string>() : a.dump()}});
      } else {
        input.push_back({{"role", "assistant"},
                         {"content", {{{"type", "output_text"}, {"text", t.blocks.empty() ? "" : t.blocks[0].text}}}}});
      }
    } else {
      const std::string text = t.blocks.empty() ? "" : t.blocks[0].text;
      if (last_native && !t.call_id.empty())
        input.push_back({{"type", "function_call_output"}, {"call_id", t.call_id}, {"output", text}});
      else
        input.push_back({{"role", "user"}, {"content", {{{"type", "input_text"}, {"text", "Result of your previous reply: " + text}}}}});
    }
  }
  json body = {{"model", options_.model}, {"instructions", system_text(c)}, {"input", input},
               {"max_output_tokens", options_.max_output_tokens}, {"store", false}};
  if (options_.tool_mode != "json" && !c.tools.empty()) {
    json tools = json::array();
    for (const auto& tool : c.tools) {
      const bool strict = strict_compatible(tool["parameters"]);
      tools.push_back({{"type", "function"}, {"name", tool["name"]}, {"description", tool["description"]},
                       {"parameters", strict ? strict_schema(tool["parameters"]) : tool["parameters"]},
                       {"strict", strict}});
    }
    body["tools"] = tools;
    body["tool_choice"] = "required";
    body["parallel_tool_calls"] = false;
  }
  return body;
}

Expected<Reply, ProviderError> OpenAiResponsesProvider::parse(const json& body) const {
  Reply r;
  std::string text;
  for (const auto& item : body.value("output", json::array())) {
    const std::string type = item.value("type", "");
    if (type == "function_call") {
      if (++r.tool_calls == 1) {
        r.tool_name = item.value("name", "");
        r.tool_arguments = item.value("arguments", json("{}"));
        r.call_id = item.value("call_id", item.value("id", ""));
      }
    } else if (type == "message") {
      for (const auto& part : item.value("content", json::array()))
        if (part.value("type", "") == "output_text") text += part.value("text", "");
    }
  }
  set_reply_text(r, text);
  r.usage = openai_usage(body, "input_tokens", "output_tokens");
  return r;
}

}  // namespace gptpolicy::providers
