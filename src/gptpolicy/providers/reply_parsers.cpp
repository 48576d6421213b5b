#include "gptpolicy/providers/reply_parsers.hpp"

#include "gptpolicy/providers/json_fields.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

namespace {

Unexpected<ProviderError> bad_response(const std::string& api, const std::string& why) {
  // Retryable: the runner re-observes and never repeats motion, and a garbled body from a
  // proxy or a sampling glitch is usually not there the next time.
  return unexpected(
      ProviderError{ProviderErrorCode::bad_response, api + ": " + why, true, std::nullopt, 0});
}

// Far deeper than any response shape or tool schema; keeps recursive readers off the stack's end.
constexpr int kMaxDepth = 64;

//! Tool arguments as the API gave them: a JSON-encoded string, or an object (local servers).
bool arguments_shape_ok(const json& a) { return a.is_string() || a.is_object(); }

}  // namespace

void set_reply_text(Reply& r, const std::string& text) {
  r.text =
      r.tool_name ? json{{"name", *r.tool_name}, {"arguments", r.tool_arguments}}.dump() : text;
}

Expected<Reply, ProviderError> parse_openai_responses(const json& body) {
  const std::string api = "openai-responses";
  JsonFields f;
  if (!body.is_object()) return bad_response(api, "the body is not a JSON object");
  if (!JsonFields::within_depth(body, kMaxDepth))
    return bad_response(api, "the body nests deeper than " + std::to_string(kMaxDepth) + " levels");
  if (!JsonFields::find(body, "output")) return bad_response(api, "the response has no output");
  if (f.string(body, "status", "response") == "failed")
    return bad_response(api, "the response failed: " +
                                 f.string(f.object(body, "error", "response"), "message", "error"));
  Reply r;
  std::string text;
  json reasoning = json::array();
  const json& output = f.array(body, "output", "response");
  for (size_t i = 0; i < output.size() && f.ok(); ++i) {
    const json& item = output[i];
    const std::string where = "output[" + std::to_string(i) + "]";
    if (!f.require_object(item, where)) break;
    const std::string type = f.string(item, "type", where);
    if (type == "function_call") {
      const std::string name = f.string(item, "name", where);
      const json* args = JsonFields::find(item, "arguments");
      if (args && !arguments_shape_ok(*args))
        f.fail(where + ".arguments is " + args->type_name() + ", not a string");
      std::string call_id = f.string(item, "call_id", where);
      if (call_id.empty()) call_id = f.string(item, "id", where);
      if (++r.tool_calls == 1 && f.ok()) {
        r.tool_name = name;
        r.tool_arguments = args ? *args : json("{}");
        r.call_id = call_id;
        r.api_items = reasoning;  // the reasoning that led to the call goes back before it
      }
    } else if (type == "message") {
      const json& content = f.array(item, "content", where);
      for (size_t k = 0; k < content.size() && f.ok(); ++k) {
        const std::string part_at = where + ".content[" + std::to_string(k) + "]";
        if (!f.require_object(content[k], part_at)) break;
        const std::string part_type = f.string(content[k], "type", part_at);
        if (part_type == "output_text")
          text += f.string(content[k], "text", part_at);
        else if (part_type == "refusal")
          text += f.string(content[k], "refusal", part_at);
      }
    } else if (type == "reasoning") {
      reasoning.push_back(item);
    }
  }
  const json& u = f.object(body, "usage", "response");
  const json& in_details = f.object(u, "input_tokens_details", "usage");
  const json& out_details = f.object(u, "output_tokens_details", "usage");
  r.usage = {
      {"input_tokens", f.count(u, "input_tokens", "usage")},
      {"cached_tokens", f.count(in_details, "cached_tokens", "usage.input_tokens_details")},
      {"cache_creation_tokens", 0},
      {"output_tokens", f.count(u, "output_tokens", "usage")},
      {"reasoning_tokens", f.count(out_details, "reasoning_tokens", "usage.output_tokens_details")},
      {"usage_reported", JsonFields::find(body, "usage") != nullptr}};
  if (!f.ok()) return bad_response(api, f.error());
  set_reply_text(r, text);
  return r;
}

Expected<Reply, ProviderError> parse_openai_chat(const json& body) {
  const std::string api = "openai-chat";
  JsonFields f;
  if (!body.is_object()) return bad_response(api, "the body is not a JSON object");
  if (!JsonFields::within_depth(body, kMaxDepth))
    return bad_response(api, "the body nests deeper than " + std::to_string(kMaxDepth) + " levels");
  const json& choices = f.array(body, "choices", "response");
  if (!f.ok()) return bad_response(api, f.error());
  if (choices.empty()) return bad_response(api, "the response has no choices");
  if (!f.require_object(choices[0], "choices[0]")) return bad_response(api, f.error());
  const json* msg = JsonFields::find(choices[0], "message");
  if (!msg) return bad_response(api, "choices[0] has no message");
  if (!f.require_object(*msg, "choices[0].message")) return bad_response(api, f.error());
  Reply r;
  const json& calls = f.array(*msg, "tool_calls", "message");
  for (size_t i = 0; i < calls.size() && f.ok(); ++i) {
    const std::string where = "message.tool_calls[" + std::to_string(i) + "]";
    if (!f.require_object(calls[i], where)) break;
    const json& fn = f.object(calls[i], "function", where);
    const std::string name = f.string(fn, "name", where + ".function");
    const json* args = JsonFields::find(fn, "arguments");
    if (args && !arguments_shape_ok(*args))
      f.fail(where + ".function.arguments is " + args->type_name() + ", not a string");
    std::string call_id = f.string(calls[i], "id", where);
    // Local servers may leave the call id out.
    if (call_id.empty()) call_id = "call_gptpolicy_" + std::to_string(i);
    if (++r.tool_calls == 1 && f.ok()) {
      r.tool_name = name;
      r.tool_arguments = args ? *args : json::object();
      r.call_id = call_id;
    }
  }
  // content: a string or null in the specification; some servers send text parts.
  std::string text;
  if (const json* content = JsonFields::find(*msg, "content")) {
    if (content->is_string()) {
      text = content->get_ref<const std::string&>();
    } else if (content->is_array()) {
      for (size_t k = 0; k < content->size() && f.ok(); ++k) {
        const std::string part_at = "message.content[" + std::to_string(k) + "]";
        if (!f.require_object((*content)[k], part_at)) break;
        if (f.string((*content)[k], "type", part_at) == "text")
          text += f.string((*content)[k], "text", part_at);
      }
    } else {
      f.fail(std::string("message.content is ") + content->type_name() + ", not a string");
    }
  }
  const std::string refusal = f.string(*msg, "refusal", "message");
  if (text.empty()) text = refusal;
  const json& u = f.object(body, "usage", "response");
  const json& in_details = f.object(u, "prompt_tokens_details", "usage");
  const json& out_details = f.object(u, "completion_tokens_details", "usage");
  r.usage = {{"input_tokens", f.count(u, "prompt_tokens", "usage")},
             {"cached_tokens", f.count(in_details, "cached_tokens", "usage.prompt_tokens_details")},
             {"cache_creation_tokens", 0},
             {"output_tokens", f.count(u, "completion_tokens", "usage")},
             {"reasoning_tokens",
              f.count(out_details, "reasoning_tokens", "usage.completion_tokens_details")},
             {"usage_reported", JsonFields::find(body, "usage") != nullptr}};
  if (!f.ok()) return bad_response(api, f.error());
  set_reply_text(r, text);
  return r;
}

Expected<Reply, ProviderError> parse_anthropic(const json& body) {
  const std::string api = "anthropic";
  JsonFields f;
  if (!body.is_object()) return bad_response(api, "the body is not a JSON object");
  if (!JsonFields::within_depth(body, kMaxDepth))
    return bad_response(api, "the body nests deeper than " + std::to_string(kMaxDepth) + " levels");
  if (!JsonFields::find(body, "content")) return bad_response(api, "the response has no content");
  Reply r;
  std::string text;
  json thinking = json::array();
  const json& content = f.array(body, "content", "response");
  for (size_t i = 0; i < content.size() && f.ok(); ++i) {
    const json& block = content[i];
    const std::string where = "content[" + std::to_string(i) + "]";
    if (!f.require_object(block, where)) break;
    const std::string type = f.string(block, "type", where);
    if (type == "tool_use") {
      const std::string name = f.string(block, "name", where);
      const json& input = f.object(block, "input", where);
      const std::string id = f.string(block, "id", where);
      if (++r.tool_calls == 1 && f.ok()) {
        r.tool_name = name;
        r.tool_arguments = input;
        r.call_id = id;
        r.api_items = thinking;  // thinking blocks go back before the tool_use they led to
      }
    } else if (type == "text") {
      text += f.string(block, "text", where);
    } else if (type == "thinking" || type == "redacted_thinking") {
      thinking.push_back(block);
    }
  }
  // input_tokens excludes both cache counts; recorded input_tokens is the total, as OpenAI counts.
  const json& u = f.object(body, "usage", "response");
  const std::int64_t input = f.count(u, "input_tokens", "usage");
  const std::int64_t read = f.count(u, "cache_read_input_tokens", "usage");
  const std::int64_t created = f.count(u, "cache_creation_input_tokens", "usage");
  r.usage = {{"input_tokens", input + read + created},
             {"cached_tokens", read},
             {"cache_creation_tokens", created},
             {"output_tokens", f.count(u, "output_tokens", "usage")},
             {"reasoning_tokens", 0},
             {"usage_reported", JsonFields::find(body, "usage") != nullptr}};
  if (!f.ok()) return bad_response(api, f.error());
  set_reply_text(r, text);
  return r;
}

}  // namespace gptpolicy::providers
