#include "gptpolicy/providers/openai_chat.hpp"
#include "gptpolicy/providers/usage.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

namespace {

// Chat Completions messages (openai-openapi: ChatCompletionRequestUserMessage,
// ...AssistantMessage with tool_calls, ...ToolMessage).
class ChatShapes : public TurnShapes {
 public:
  explicit ChatShapes(const ModelApiOptions& o) : options_(o) {}
  json text_part(const std::string& text) const override {
    return {{"type", "text"}, {"text", text}};
  }
  json image_part(const context::Block& b) const override {
    return {{"type", "image_url"},
            {"image_url", {{"url", jpeg_data_url(b)}, {"detail", image_detail_for(options_.image_detail, b)}}}};
  }
  void user(json parts) override {
    messages.push_back({{"role", "user"}, {"content", std::move(parts)}});
  }
  void assistant_text(const std::string& text) override {
    messages.push_back({{"role", "assistant"}, {"content", text}});
  }
  void assistant_call(const context::Turn& t) override {
    messages.push_back(
        {{"role", "assistant"},
         {"content", nullptr},
         {"tool_calls",
          {{{"id", t.call_id},
            {"type", "function"},
            {"function",
             {{"name", t.tool_name}, {"arguments", arguments_string(t.tool_arguments)}}}}}}});
  }
  void tool_result(const context::Turn& t, const std::string& text) override {
    // Tool messages carry text only; the fresh images follow in the next user message.
    messages.push_back({{"role", "tool"}, {"tool_call_id", t.call_id}, {"content", text}});
  }
  json messages = json::array();

 private:
  const ModelApiOptions& options_;
};

}  // namespace

std::string OpenAiChatProvider::path() const { return "/chat/completions"; }

std::vector<std::pair<std::string, std::string>> OpenAiChatProvider::auth_headers() const {
  // Local servers often need no key; an empty key sends no Authorization header.
  if (options_.api_key.empty()) return {};
  return {{"Authorization", "Bearer " + options_.api_key}};
}

json OpenAiChatProvider::build_body(const context::Conversation& c) const {
  ChatShapes shapes(options_);
  shapes.messages.push_back({{"role", "system"}, {"content", system_text(c)}});
  map_turns(c, shapes);
  json body = {{"model", options_.model}, {"messages", std::move(shapes.messages)}};
  // max_completion_tokens by the specification; max_tokens for servers that know only that.
  body[options_.max_tokens_field.empty() ? "max_completion_tokens" : options_.max_tokens_field] =
      options_.max_output_tokens;
  if (options_.tool_mode != "json" && c.tools.is_array() && !c.tools.empty()) {
    json tools = json::array();
    // OpenAI itself takes strict function schemas; local servers are sent plain ones.
    const bool openai = options_.base_url.find("api.openai.com") != std::string::npos;
    for (const auto& tool : c.tools) {
      json fn = {{"name", tool["name"]},
                 {"description", tool["description"]},
                 {"parameters", tool["parameters"]}};
      if (openai && strict_compatible(tool["parameters"])) {
        fn["parameters"] = strict_schema(tool["parameters"]);
        fn["strict"] = true;
      }
      tools.push_back({{"type", "function"}, {"function", fn}});
    }
    body["tools"] = tools;
    body["tool_choice"] = "auto";  // "required" is not understood by every local server
    body["parallel_tool_calls"] = false;
  }
  return body;
}

Expected<Reply, ProviderError> OpenAiChatProvider::parse(const json& body) const {
  return parse_openai_chat(body);
}

}  // namespace gptpolicy::providers
