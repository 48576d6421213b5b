#include "gptpolicy/providers/openai_responses.hpp"
#include "gptpolicy/providers/usage.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

namespace {

// Input items of the Responses API (openai-openapi: EasyInputMessage, FunctionToolCall,
// FunctionCallOutputItemParam, ReasoningItem).
class ResponsesShapes : public TurnShapes {
 public:
  ResponsesShapes(const ModelApiOptions& o, bool reasoning) : options_(o), reasoning_(reasoning) {}
  json text_part(const std::string& text) const override {
    return {{"type", "input_text"}, {"text", text}};
  }
  json image_part(const context::Block& b) const override {
    return {{"type", "input_image"},
            {"image_url", jpeg_data_url(b)},
            {"detail", image_detail_for(options_.image_detail, b)}};
  }
  void user(json parts) override {
    input.push_back({{"type", "message"}, {"role", "user"}, {"content", std::move(parts)}});
  }
  void assistant_text(const std::string& text) override {
    // An EasyInputMessage with string content: input messages may not carry output_text parts.
    input.push_back({{"type", "message"}, {"role", "assistant"}, {"content", text}});
  }
  void assistant_call(const context::Turn& t) override {
    // Reasoning items go back as received, before their call; without encrypted content they
    // only name server-side state, which store: false does not keep.
    if (reasoning_ && t.api_items.is_array())
      for (const auto& item : t.api_items)
        if (item.is_object() && item.contains("encrypted_content")) input.push_back(item);
    input.push_back({{"type", "function_call"},
                     {"call_id", t.call_id},
                     {"name", t.tool_name},
                     {"arguments", arguments_string(t.tool_arguments)}});
  }
  void tool_result(const context::Turn& t, const std::string& text) override {
    input.push_back({{"type", "function_call_output"}, {"call_id", t.call_id}, {"output", text}});
  }
  json input = json::array();

 private:
  const ModelApiOptions& options_;
  bool reasoning_;
};

}  // namespace

std::string OpenAiResponsesProvider::path() const { return "/responses"; }

std::vector<std::pair<std::string, std::string>> OpenAiResponsesProvider::auth_headers() const {
  return {{"Authorization", "Bearer " + options_.api_key}};
}

json OpenAiResponsesProvider::build_body(const context::Conversation& c) const {
  const bool reasoning = wants_reasoning_items(options_);
  ResponsesShapes shapes(options_, reasoning);
  map_turns(c, shapes);
  json body = {{"model", options_.model},
               {"instructions", system_text(c)},
               {"input", std::move(shapes.input)},
               {"max_output_tokens", options_.max_output_tokens},
               {"store", false}};
  if (reasoning) body["include"] = json::array({"reasoning.encrypted_content"});
  if (options_.tool_mode != "json" && c.tools.is_array() && !c.tools.empty()) {
    json tools = json::array();
    for (const auto& tool : c.tools) {
      const bool strict = strict_compatible(tool["parameters"]);
      tools.push_back(
          {{"type", "function"},
           {"name", tool["name"]},
           {"description", tool["description"]},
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
  return parse_openai_responses(body);
}

}  // namespace gptpolicy::providers
