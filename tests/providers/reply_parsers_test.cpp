// The three response parsers on bodies shaped like the vendors' examples, and on valid JSON of
// types the specifications do not allow: the latter are bad_response, never an exception.
#include "gptpolicy/providers/reply_parsers.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::providers {
namespace {

using nlohmann::json;

json responses_example() {
  return json::parse(
      R"({"id": "resp_1", "object": "response", "status": "completed", "model": "o4-mini",
    "output": [
      {"type": "reasoning", "id": "rs_1", "summary": [{"type": "summary_text", "text": "Plan."}],
       "encrypted_content": "gAAAAABo-enc"},
      {"type": "function_call", "id": "fc_1", "call_id": "call_1", "name": "done",
       "arguments": "{\"summary\": \"s\", \"hindsight\": \"\"}", "status": "completed"}],
    "usage": {"input_tokens": 1200, "input_tokens_details": {"cached_tokens": 1024},
              "output_tokens": 300, "output_tokens_details": {"reasoning_tokens": 256}, "total_tokens": 1500}})");
}

json chat_example() {
  return json::parse(R"({"id": "chatcmpl-1", "object": "chat.completion", "model": "qwen",
    "choices": [{"index": 0, "finish_reason": "tool_calls",
      "message": {"role": "assistant", "content": null, "refusal": null,
        "tool_calls": [{"id": "call_1", "type": "function",
          "function": {"name": "done", "arguments": "{\"summary\": \"s\", \"hindsight\": \"\"}"}}]}}],
    "usage": {"prompt_tokens": 900, "completion_tokens": 30, "total_tokens": 930,
              "prompt_tokens_details": null, "completion_tokens_details": null}})");
}

json anthropic_example() {
  return json::parse(R"({"id": "msg_1", "type": "message", "role": "assistant", "model": "claude",
    "content": [{"type": "thinking", "thinking": "Left of target.", "signature": "EqQBsig"},
                {"type": "text", "text": "Moving."},
                {"type": "tool_use", "id": "toolu_1", "name": "done", "input": {"summary": "s", "hindsight": ""}}],
    "stop_reason": "tool_use",
    "usage": {"input_tokens": 12, "cache_creation_input_tokens": null, "cache_read_input_tokens": 4800,
              "output_tokens": 415}})");
}

TEST(ReplyParsers, ResponsesReasoningBeforeTheCallIsKeptForTheNextTurn) {
  const auto r = parse_openai_responses(responses_example());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(*r->tool_name, "done");
  EXPECT_EQ(r->call_id, "call_1");
  ASSERT_EQ(r->api_items.size(), 1u);
  EXPECT_EQ(r->api_items[0]["encrypted_content"], "gAAAAABo-enc");
  EXPECT_EQ(r->usage["input_tokens"], 1200);
  EXPECT_EQ(r->usage["cached_tokens"], 1024);
  EXPECT_EQ(r->usage["reasoning_tokens"], 256);
  EXPECT_EQ(json::parse(r->text)["arguments"], "{\"summary\": \"s\", \"hindsight\": \"\"}");
}

TEST(ReplyParsers, ResponsesTextAndRefusalAreTheReplyText) {
  const auto r =
      parse_openai_responses(json::parse(R"({"output": [{"type": "message", "role": "assistant",
      "content": [{"type": "output_text", "text": "{\"name\": \"done\"}", "annotations": []},
                  {"type": "refusal", "refusal": " no"}]}], "usage": null})"));
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->tool_name);
  EXPECT_EQ(r->text, "{\"name\": \"done\"} no");
  EXPECT_EQ(r->usage["usage_reported"], false);
}

TEST(ReplyParsers, ChatContentNullWithToolCallsAndNullUsageDetails) {
  const auto r = parse_openai_chat(chat_example());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(*r->tool_name, "done");
  EXPECT_EQ(r->usage["input_tokens"], 900);
  EXPECT_EQ(r->usage["cached_tokens"], 0);
  EXPECT_EQ(r->usage["usage_reported"], true);
}

TEST(ReplyParsers, AnthropicThinkingGoesBackAndCacheCountsAddUp) {
  const auto r = parse_anthropic(anthropic_example());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(*r->tool_name, "done");
  ASSERT_EQ(r->api_items.size(), 1u);
  EXPECT_EQ(r->api_items[0]["signature"], "EqQBsig");
  // Anthropic's input_tokens excludes the cache counts; the recorded input is all of it.
  EXPECT_EQ(r->usage["input_tokens"], 12 + 4800);
  EXPECT_EQ(r->usage["cached_tokens"], 4800);
  EXPECT_EQ(r->usage["cache_creation_tokens"], 0);
}

struct Bad {
  const char* name;
  json (*base)();
  const char* pointer;  // JSON pointer of the replaced value
  json value;
};

class WrongTypes : public ::testing::TestWithParam<Bad> {};

TEST_P(WrongTypes, AreBadResponsesNotExceptions) {
  const Bad& b = GetParam();
  json body = b.base();
  body[json::json_pointer(b.pointer)] = b.value;
  Expected<Reply, ProviderError> r = unexpected(ProviderError{});
  if (b.base == responses_example)
    r = parse_openai_responses(body);
  else if (b.base == chat_example)
    r = parse_openai_chat(body);
  else
    r = parse_anthropic(body);
  ASSERT_FALSE(r) << b.name;
  EXPECT_EQ(r.error().code, ProviderErrorCode::bad_response) << b.name;
  EXPECT_TRUE(r.error().retryable);
  EXPECT_FALSE(r.error().message.empty());
}

INSTANTIATE_TEST_SUITE_P(
    Bodies, WrongTypes,
    ::testing::Values(
        Bad{"responses_usage_string", responses_example, "/usage", "x"},
        Bad{"responses_output_object", responses_example, "/output", json::object()},
        Bad{"responses_output_null", responses_example, "/output", nullptr},
        Bad{"responses_item_number", responses_example, "/output/0", 5},
        Bad{"responses_arguments_number", responses_example, "/output/1/arguments", 5},
        Bad{"responses_name_array", responses_example, "/output/1/name", json::array()},
        Bad{"responses_tokens_negative", responses_example, "/usage/input_tokens", -1},
        Bad{"responses_tokens_float", responses_example, "/usage/output_tokens", 1.5},
        Bad{"responses_details_string", responses_example, "/usage/input_tokens_details", "x"},
        Bad{"chat_usage_string", chat_example, "/usage", "x"},
        Bad{"chat_choices_object", chat_example, "/choices", json::object()},
        Bad{"chat_choices_empty", chat_example, "/choices", json::array()},
        Bad{"chat_message_null", chat_example, "/choices/0/message", nullptr},
        Bad{"chat_content_number", chat_example, "/choices/0/message/content", 5},
        Bad{"chat_arguments_number", chat_example,
            "/choices/0/message/tool_calls/0/function/arguments", 5},
        Bad{"chat_tool_calls_string", chat_example, "/choices/0/message/tool_calls", "x"},
        Bad{"chat_function_string", chat_example, "/choices/0/message/tool_calls/0/function", "f"},
        Bad{"chat_prompt_tokens_string", chat_example, "/usage/prompt_tokens", "900"},
        Bad{"anthropic_content_number", anthropic_example, "/content", 5},
        Bad{"anthropic_usage_string", anthropic_example, "/usage", "x"},
        Bad{"anthropic_input_number", anthropic_example, "/content/2/input", 5},
        Bad{"anthropic_text_number", anthropic_example, "/content/1/text", 5},
        Bad{"anthropic_cache_read_string", anthropic_example, "/usage/cache_read_input_tokens",
            "4800"},
        Bad{"anthropic_block_string", anthropic_example, "/content/0", "x"},
        Bad{"anthropic_tokens_huge", anthropic_example, "/usage/input_tokens",
            9223372036854775807LL}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ReplyParsers, NullsTheTypesAllowAreAbsentValues) {
  json a = anthropic_example();
  a["usage"]["cache_read_input_tokens"] = nullptr;
  a["usage"]["output_tokens"] = nullptr;
  ASSERT_TRUE(parse_anthropic(a));
  a["usage"] = nullptr;
  const auto r = parse_anthropic(a);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->usage["usage_reported"], false);
  json c = chat_example();
  c["choices"][0]["message"]["tool_calls"] = nullptr;
  c["choices"][0]["message"]["content"] = "text";
  c["usage"] = nullptr;
  const auto t = parse_openai_chat(c);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->text, "text");
  json o = responses_example();
  o["output"][1]["status"] = nullptr;
  o["usage"]["output_tokens_details"] = nullptr;
  EXPECT_TRUE(parse_openai_responses(o));
}

TEST(ReplyParsers, DeeplyNestedBodiesAreRefusedBeforeAnyRecursiveRead) {
  json deep = json::object();
  for (int i = 0; i < 10000; ++i) deep = json{{"a", std::move(deep)}};
  json body = anthropic_example();
  body["content"][2]["input"] = std::move(deep);
  const auto r = parse_anthropic(body);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ProviderErrorCode::bad_response);
}

}  // namespace
}  // namespace gptpolicy::providers
